// The step's thread team: a few workers that run one region at a time for
// the thread that owns the team (the simulation, and the indicators fed by
// it), with barriers inside a region. Waits spin briefly (a region follows
// the last within microseconds while a run steps) and then sleep on a futex,
// so that a thread that lost its core does not have the others burn theirs
// (issue 40); a parked team's workers sleep at once.
//
// Not OpenMP: libgomp's waits spin a fixed count (GOMP_SPINCOUNT, 300,000
// by default, 5 ms here) that entrap cannot change once the library is
// loaded, and its pool cannot be told to sleep (docs/journal/performance.md).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace entrap {

class ThreadTeam {
 public:
  // A team of `threads` (1 to 255: the caller and threads - 1 workers,
  // started at the first region that needs them).
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }

  // Runs body(t, n) for t in [0, n) on n threads, n clamped to [1, size()]:
  // the caller is t = 0. Returns when every one has returned. Called from
  // inside a region, it runs body(0, 1) there.
  template <class Body>
  void run(int n, Body&& body) {
    n = n < 1 ? 1 : (n > size_ ? size_ : n);
    if (n == 1 || inside_) {
      const int outer = region_size_;
      region_size_ = 1;  // (its barriers wait for nobody)
      body(0, 1);
      region_size_ = outer;
      return;
    }
    using B = std::remove_reference_t<Body>;
    start(n, [](void* ctx, int t, int m) { (*static_cast<B*>(ctx))(t, m); }, const_cast<void*>(static_cast<const void*>(&body)));
  }

  // Inside run(): every thread of the region waits here until all have come.
  void barrier();

  // Parked: waiting workers sleep at once instead of spinning (the team is
  // not used for a while); any region still runs.
  void park(bool parked) { spin_.store(!parked, std::memory_order_relaxed); }
  // Unparks the team and has sleeping workers spin again, ready for a
  // region soon (a probe of the full team next step: a worker's wake-up
  // from sleep can take milliseconds, and then overlaps this step).
  void wake();

  // How long a wait spins before it sleeps (1 ms unless the environment
  // variable ENTRAP_SPIN_US says otherwise, in microseconds; 0: sleep at
  // once).
  static std::chrono::nanoseconds spin_limit();

 private:
  using Fn = void (*)(void*, int, int);
  void start(int n, Fn fn, void* ctx);
  void add_workers(int count);
  void work(int id, std::uint32_t seen);
  // Waits until `a` differs from `old`: spinning up to the limit, then
  // asleep (counted in `sleepers` so that the writer knows to wake it).
  void wait_change(const std::atomic<std::uint32_t>& a, std::uint32_t old, std::atomic<int>& sleepers) const;
  static void relax() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }

  int size_;
  std::vector<std::thread> workers_;
  Fn fn_ = nullptr;
  void* ctx_ = nullptr;
  // The region's generation and size in one word, (count << 8) | n, so that
  // a worker reads both at once; workers wait on it.
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<int> pending_{0};  // workers of the region not done yet
  std::atomic<std::uint32_t> done_{0};
  std::atomic<int> sleepers_{0}, done_sleepers_{0}, barrier_sleepers_{0};
  std::atomic<int> arrived_{0};
  std::atomic<std::uint32_t> sense_{0};
  std::atomic<bool> stop_{false}, spin_{true};
  static thread_local bool inside_;
  static thread_local int region_size_;  // the threads of the region this thread is in
};

}  // namespace entrap
