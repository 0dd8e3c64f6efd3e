// The step's thread team and the governor that sizes it (issue 40): regions,
// barriers, parking and waking; the governor's choices from given step
// times. No timing is asserted.
#include <gtest/gtest.h>

#include <atomic>
#include <numeric>
#include <thread>
#include <vector>

#include "internal/team_governor.hpp"
#include "internal/thread_team.hpp"

using namespace entrap;

TEST(ThreadTeam, EveryThreadRunsItsShareAndBarriersOrderThePhases) {
  ThreadTeam team(3);
  for (int n : {1, 2, 3, 9}) {
    const int m = std::min(n, 3);
    std::vector<int> a(m, -1), b(m, -1);
    for (int round = 0; round < 100; ++round) {
      team.run(n, [&](int t, int tn) {
        ASSERT_EQ(tn, m);
        a[t] = round;
        team.barrier();
        // After the barrier every thread's first phase is visible.
        int sum = 0;
        for (int u = 0; u < tn; ++u) sum += a[u] == round;
        b[t] = sum;
        team.barrier();
      });
      for (int t = 0; t < m; ++t) ASSERT_EQ(b[t], m) << "n " << n << " round " << round;
    }
  }
}

TEST(ThreadTeam, ParkedWorkersStillRunRegionsAndANestedRegionRunsInline) {
  ThreadTeam team(3);
  std::atomic<int> count{0};
  for (int round = 0; round < 100; ++round) {
    team.park(round % 3 == 0);
    if (round % 7 == 0) team.wake();
    team.run(3, [&](int, int) {
      count.fetch_add(1);
      team.run(2, [&](int t, int tn) {
        EXPECT_EQ(t, 0);
        EXPECT_EQ(tn, 1);
        team.barrier();  // (a one-thread region waits for nobody)
      });
    });
    // Long pauses between regions let the workers fall asleep.
    if (round % 10 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  EXPECT_EQ(count.load(), 300);
}

TEST(ThreadTeam, AnExceptionOnTheCallingThreadWaitsForTheOthersThenPropagates) {
  ThreadTeam team(2);
  std::atomic<int> done{0};
  EXPECT_THROW(team.run(2,
                        [&](int t, int) {
                          if (t == 0) throw std::runtime_error("boom");
                          done.fetch_add(1);
                        }),
               std::runtime_error);
  EXPECT_EQ(done.load(), 1);
  team.run(2, [&](int, int) { done.fetch_add(1); });
  EXPECT_EQ(done.load(), 3);
}

namespace {
// Feeds the governor steps that cost `one` seconds on one thread and `full`
// on the full team, and returns the team of the last of `steps` steps and
// how many ran on one thread.
std::pair<int, std::int64_t> govern(double one, double full, int steps, bool adapt = true) {
  TeamGovernor g;
  g.configure(2, adapt);
  int last = 0;
  for (int k = 0; k < steps; ++k) {
    last = g.team();
    g.record(last == 1 ? one : full);
  }
  return {last, g.one_thread_steps()};
}
}  // namespace

TEST(TeamGovernor, ChoosesTheFasterTeamAndProbesRarelyWhenTheOtherIsMuchSlower) {
  // An idle machine: the full team twice as fast, chosen after a few steps.
  auto [team, ones] = govern(100e-6, 50e-6, 1000);
  EXPECT_EQ(team, 2);
  EXPECT_LT(ones, 60);  // the first steps and a few probes of one thread
  // A busy machine: the full team ten times slower.
  std::tie(team, ones) = govern(100e-6, 1e-3, 1000);
  EXPECT_EQ(team, 1);
  EXPECT_GT(ones, 980);  // at most a couple of probes of two steps each
  // Alike: the full team is not 8 % faster, so one thread stays, and the
  // probes (four steps each, ever further apart) stay few.
  std::tie(team, ones) = govern(100e-6, 100e-6, 1000);
  EXPECT_EQ(team, 1);
  EXPECT_LE(1000 - ones, 40);
  // Without adapting: always the full team.
  std::tie(team, ones) = govern(100e-6, 1e-3, 100, false);
  EXPECT_EQ(team, 2);
  EXPECT_EQ(ones, 0);
}

TEST(TeamGovernor, FollowsTheMachineWhenItGetsBusyAndIdleAgain) {
  TeamGovernor g;
  g.configure(2, true);
  auto steps = [&](int count, double one, double full) {
    int last = 0;
    for (int k = 0; k < count; ++k) {
      last = g.team();
      g.record(last == 1 ? one : full);
    }
    return last;
  };
  EXPECT_EQ(steps(200, 100e-6, 50e-6), 2);
  EXPECT_EQ(steps(100, 100e-6, 500e-6), 1);  // busy: back to one thread within a few steps
  EXPECT_EQ(steps(5000, 100e-6, 50e-6), 2);  // idle again: found by a later probe
  // One slow step in a probe is noise, not a verdict.
  TeamGovernor h;
  h.configure(2, true);
  int k = 0, last = 0;
  for (; k < 300; ++k) {
    last = h.team();
    h.record(last == 1 ? 100e-6 : (k == 20 ? 8e-3 : 50e-6));
  }
  EXPECT_EQ(last, 2);
}
