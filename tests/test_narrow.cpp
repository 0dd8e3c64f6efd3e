// Narrow spaces (issue 35): with the defaults AGENT passes doors and
// corridors a few bodies wide, lone and as a swarm, holonomic and as
// E-puck2-sized differential robots, and entraps every target of the
// narrowed mazes; the published form (preset paper) does not, which is
// what these tests would catch coming back. Scenes: scenarios/narrow/.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "invariants.hpp"

using namespace entrap;

namespace {

std::string narrow(const std::string& name) { return std::string(ENTRAP_SOURCE_DIR) + "/scenarios/narrow/" + name + ".yaml"; }

// Agents whose centre is past x after `steps` steps.
int past(const LoadedScenario& l, std::uint64_t seed, int steps, double x) {
  Simulation sim(l.scene, seed);
  sim.run(steps);
  int n = 0;
  for (int i = 0; i < sim.state().agent_count(); ++i) n += sim.state().position_of(i).x > x;
  return n;
}

}  // namespace

TEST(Narrow, LoneAgentPassesASixMetreDoor) {
  // A door of 6 body diameters; the target 58 m behind it.
  const LoadedScenario l = load_scenario(narrow("door-6"), {"agents.count=1"});
  for (std::uint64_t seed = 1; seed <= 10; ++seed) EXPECT_EQ(past(l, seed, 200, 102.0), 1) << "seed " << seed;
  // The published form stops in front of it (the stop radius of Eq. 6: docs/reference/agent.md).
  const LoadedScenario paper = load_scenario(narrow("door-6"), {"agents.count=1", "preset=paper"});
  for (std::uint64_t seed = 1; seed <= 3; ++seed) EXPECT_EQ(past(paper, seed, 1000, 102.0), 0) << "seed " << seed;
}

TEST(Narrow, TwelveAgentsPassEightMetreDoorsAndCorridorsWithoutAStraggler) {
  for (const std::string nav : {"direct", "geodesic"}) {
    const LoadedScenario door = load_scenario(narrow("door-8"), {"controller.agent.navigation=" + nav});
    const LoadedScenario corridor = load_scenario(narrow("corridor-8"), {"controller.agent.navigation=" + nav});
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      EXPECT_EQ(past(door, seed, 600, 102.0), 12) << nav << " door seed " << seed;
      EXPECT_EQ(past(corridor, seed, 600, 140.0), 12) << nav << " corridor seed " << seed;
    }
  }
}

TEST(Narrow, BodiesStayClearAndAgentNeverTouchesInNarrowScenes) {
  // Every invariant, with no contact at all for AGENT (it brakes before
  // walls, bodies included); GRN touches but never overlaps.
  for (const char* name : {"door-4", "door-8", "corridor-4", "corridor-8", "serpentine-8", "rooms-8", "cup"}) {
    const LoadedScenario l = load_scenario(narrow(name));
    const LoadedScenario grn = load_scenario(narrow(name), {"controller.name=grn"});
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      EXPECT_EQ(test::first_violation(l.scene, seed, 600, true), "");
      EXPECT_EQ(test::first_violation(grn.scene, seed, 600, false), "");
    }
  }
}

TEST(Narrow, DifferentialRobotsPassADoorOfSixBodyDiameters) {
  // The door scene at E-puck2 scale (x 0.012, epuck-arena's similarity):
  // 10 robots of radius 0.037 m, a door of 0.444 m, epuck-arena's AGENT
  // and its tracker noise, latency and packet loss.
  std::vector<std::string> o = {"agents.radius=0.037",
                                "arena.width=2.4",
                                "arena.height=1.44",
                                "obstacles=[{polygon: [[1.176, 0], [1.224, 0], [1.224, 0.498], [1.176, 0.498]]}, "
                                "{polygon: [[1.176, 0.942], [1.224, 0.942], [1.224, 1.44], [1.176, 1.44]]}]",
                                "agents.region={min: [0.12, 0.24], max: [0.72, 1.2]}",
                                "targets={positions: [[1.92, 0.72]], motion: stationary, clearance: 0.25}"};
  const LoadedScenario l = load_scenario("epuck-arena", o);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    EXPECT_EQ(past(l, seed, 1500, 1.224), 10) << "seed " << seed;
    EXPECT_EQ(test::first_violation(l.scene, seed, 1500, false), "") << "seed " << seed;
  }
}

TEST(Narrow, NarrowedMazesEntrapEveryTarget) {
  for (const char* name : {"serpentine-8", "rooms-8", "cup"}) {
    const LoadedScenario l = load_scenario(narrow(name));
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const Json m = run_one(l, seed);
      EXPECT_NE(m["first_step_every_target_entrapped_at_least_once"], "never") << name << " seed " << seed;
    }
  }
}
