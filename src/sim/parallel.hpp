// The step's thread split: which slots each thread of the team takes in a
// parallel stage (src/sim/step.md has the map of the stages).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include "internal/thread_team.hpp"

namespace entrap::stage {

// How the slots are split between the threads: one run of consecutive
// slots each (whole batches of commands), in shares that follow how fast each
// thread went in the last steps' phase 1, since the cores of a shared machine
// need not be equally fast. Only the speed depends on the split: every slot
// writes its own entries, whichever thread computes them.
struct Balance {
  std::vector<double> share;    // per thread; they sum to 1
  std::vector<double> seconds;  // per thread: its last phase 1, s

  void configure(int threads) {
    share.assign(threads, 1.0 / threads);
    seconds.assign(threads, 0.0);
  }
  // The first of thread t's items out of n, items coming in groups of
  // `align` (t = threads gives n).
  int bound(int t, int n, int align) const {
    if (t <= 0) return 0;
    if (t >= static_cast<int>(share.size())) return n;
    double cumulative = 0.0;
    for (int u = 0; u < t; ++u) cumulative += share[u];
    const int groups = (n + align - 1) / align;
    return std::min(n, align * static_cast<int>(groups * cumulative));
  }
  // New shares from the last phase 1's times: in proportion to each
  // thread's speed, halfway from the old ones (timing noise evens out).
  void adapt() {
    const int threads = static_cast<int>(share.size());
    double total = 0.0;  // the threads' speeds, in shares per second
    for (int t = 0; t < threads; ++t) {
      if (!(seconds[t] > 0.0)) return;
      total += share[t] / seconds[t];
    }
    double sum = 0.0;
    for (int t = 0; t < threads; ++t) {
      share[t] = std::clamp(0.5 * share[t] + 0.5 * share[t] / seconds[t] / total, 0.2 / threads, 1.0);
      sum += share[t];
    }
    for (double& v : share) v /= sum;
  }
};

// Runs body(k, thread) for k in [0, n), each k standing for `agents_per_k`
// agents: on the calling thread when threads is 1 or the swarm is small
// (under 256 agents per thread a region costs more than it saves), else on
// `threads` threads of `team`, each over its run of the balance (slots in
// groups of `align`). With `timed`, each thread's time goes to the balance.
template <class Body>
void parallel_for(ThreadTeam& team, int threads, int n, int agents_per_k, Balance& balance, int align, Body&& body, bool timed = false) {
  if (threads <= 1 || static_cast<std::int64_t>(n) * agents_per_k < 256 * threads) {
    for (int k = 0; k < n; ++k) body(k, 0);
    return;
  }
  team.run(threads, [&](int tid, int) {
    const auto start = timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
    const int from = balance.bound(tid, n, align), to = balance.bound(tid + 1, n, align);
    for (int k = from; k < to; ++k) body(k, tid);
    if (timed) balance.seconds[tid] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  });
}

}  // namespace entrap::stage
