#include "internal/thread_team.hpp"

#if defined(__linux__)
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <cstdlib>
#include <exception>

namespace entrap {

namespace {

// Sleeps while `a` holds `old`, until woken (a FUTEX_WAKE returns it even
// when `a` did not change: ThreadTeam::wake()).
void sleep_on(const std::atomic<std::uint32_t>& a, std::uint32_t old) {
#if defined(__linux__)
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  syscall(SYS_futex, reinterpret_cast<const std::uint32_t*>(&a), FUTEX_WAIT_PRIVATE, old, nullptr, nullptr, 0);
#else
  a.wait(old);
#endif
}

void wake_all(std::atomic<std::uint32_t>& a) {
#if defined(__linux__)
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&a), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
#else
  a.notify_all();
#endif
}

}  // namespace

thread_local bool ThreadTeam::inside_ = false;
thread_local int ThreadTeam::region_size_ = 1;

ThreadTeam::ThreadTeam(int threads) : size_(std::clamp(threads, 1, 255)) {}

ThreadTeam::~ThreadTeam() {
  if (workers_.empty()) return;
  stop_.store(true);
  generation_.fetch_add(1u << 8);
  wake_all(generation_);
  for (auto& w : workers_) w.join();
}

std::chrono::nanoseconds ThreadTeam::spin_limit() {
  static const std::chrono::nanoseconds limit = [] {
    const char* v = std::getenv("ENTRAP_SPIN_US");
    const long us = v ? std::strtol(v, nullptr, 10) : 1000;
    return std::chrono::nanoseconds(std::max(0L, us) * 1000);
  }();
  return limit;
}

void ThreadTeam::wait_change(const std::atomic<std::uint32_t>& a, std::uint32_t old, std::atomic<int>& sleepers) const {
  const auto limit = spin_limit();
  for (;;) {
    if (limit.count() > 0 && spin_.load(std::memory_order_relaxed)) {
      const auto start = std::chrono::steady_clock::now();
      for (int k = 1;; ++k) {
        if (a.load(std::memory_order_acquire) != old) return;
        relax();
        // (The clock read every 64 turns, about a microsecond.)
        if (k % 64 == 0 && (!spin_.load(std::memory_order_relaxed) || std::chrono::steady_clock::now() - start > limit)) break;
      }
    }
    // Asleep: counted first, so that a writer that changes `a` after this
    // thread's last look sees it and wakes it (both sequentially consistent).
    sleepers.fetch_add(1);
    if (a.load() == old) sleep_on(a, old);
    sleepers.fetch_sub(1);
    if (a.load(std::memory_order_acquire) != old) return;
    // Woken without a change (wake(), or spuriously): spin again if the
    // team is not parked, else sleep again.
  }
}

void ThreadTeam::wake() {
  spin_.store(true, std::memory_order_relaxed);
  add_workers(size_ - 1);
  if (sleepers_.load() > 0) wake_all(generation_);
}

void ThreadTeam::add_workers(int count) {
  // New workers start from the current generation (else one that started
  // late would take the next region's for its first, and wait for another).
  const std::uint32_t g = generation_.load(std::memory_order_relaxed);
  while (static_cast<int>(workers_.size()) < count) {
    const int id = static_cast<int>(workers_.size()) + 1;
    workers_.emplace_back([this, id, g] { work(id, g); });
  }
}

void ThreadTeam::start(int n, Fn fn, void* ctx) {
  add_workers(n - 1);
  fn_ = fn;
  ctx_ = ctx;
  pending_.store(n - 1, std::memory_order_relaxed);
  const std::uint32_t done = done_.load(std::memory_order_relaxed);
  // The new generation, with n in its low byte.
  const std::uint32_t g = generation_.load(std::memory_order_relaxed);
  generation_.store(((g >> 8) + 1) << 8 | static_cast<std::uint32_t>(n));
  if (sleepers_.load() > 0) wake_all(generation_);
  inside_ = true;
  region_size_ = n;
  std::exception_ptr error;
  try {
    fn(ctx, 0, n);
  } catch (...) {
    error = std::current_exception();
  }
  inside_ = false;
  region_size_ = 1;
  wait_change(done_, done, done_sleepers_);
  if (error) std::rethrow_exception(error);
}

void ThreadTeam::work(int id, std::uint32_t seen) {
  inside_ = true;
  for (;;) {
    wait_change(generation_, seen, sleepers_);
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load()) return;
    const int n = static_cast<int>(seen & 0xffu);
    if (id >= n) continue;  // not in this region
    region_size_ = n;
    fn_(ctx_, id, n);       // (an exception here ends the program, as in an OpenMP region)
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      done_.fetch_add(1);
      if (done_sleepers_.load() > 0) wake_all(done_);
    }
  }
}

void ThreadTeam::barrier() {
  const int n = region_size_;
  if (n <= 1) return;
  const std::uint32_t s = sense_.load(std::memory_order_acquire);
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == n) {
    arrived_.store(0, std::memory_order_relaxed);
    sense_.fetch_add(1);
    if (barrier_sleepers_.load() > 0) wake_all(sense_);
  } else {
    wait_change(sense_, s, barrier_sleepers_);
  }
}

}  // namespace entrap
