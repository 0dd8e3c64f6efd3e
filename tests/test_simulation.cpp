#include "entrap/simulation.hpp"

#include <cmath>
#include <gtest/gtest.h>

#include "entrap/scenario.hpp"

using namespace entrap;

namespace {

// Runs `steps` steps and checks the invariants after each one; with
// `no_contacts`, also that the integrator's safety net never acted.
void check_invariants(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, bool no_contacts = true) {
  Simulation sim(scene, seed);
  const double v_limit = scene->agent.v_limit, a_max = scene->agent.a_max;
  std::vector<double> vx(sim.state().vx), vy(sim.state().vy);  // by agent id (all zero at the start)
  for (int k = 0; k < steps; ++k) {
    sim.step();
    const State& s = sim.state();
    for (int i = 0; i < s.agent_count(); ++i) {
      ASSERT_EQ(s.id[s.slot[i]], i);
      const Vec2 p = s.position_of(i), v = s.velocity_of(i);
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(v.x) && std::isfinite(v.y))
          << scene->name << " seed " << seed << " step " << k << " agent " << i;
      ASSERT_TRUE(scene->arena.contains(p)) << scene->name << " seed " << seed << " step " << k << " agent " << i;
      ASSERT_TRUE(scene->is_free(p)) << scene->name << " seed " << seed << " step " << k << " agent " << i;
      ASSERT_LE(norm(v), v_limit * (1 + 1e-12)) << scene->name << " seed " << seed << " step " << k;
      ASSERT_LE(norm(v - Vec2{vx[i], vy[i]}), a_max * (1 + 1e-12)) << scene->name << " seed " << seed << " step " << k;
      vx[i] = v.x;
      vy[i] = v.y;
    }
    for (const auto& t : s.targets) ASSERT_TRUE(scene->is_free(t.position));
  }
  // The controller itself keeps agents out of obstacles: the integrator's
  // safety net never had to hold an agent back.
  if (no_contacts) {
    EXPECT_EQ(sim.state().contacts, 0) << scene->name << " seed " << seed;
  }
  EXPECT_EQ(sim.state().numeric_warnings, 0);
}

std::uint64_t final_hash(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, SimulationOptions o = {}) {
  Simulation sim(scene, seed, o);
  sim.run(steps);
  return state_hash(sim.state());
}

}  // namespace

class BuiltinProperties : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltinProperties, TwentySeedsOfAThousandSteps) {
  const LoadedScenario l = load_scenario(GetParam());
  for (std::uint64_t seed = 1; seed <= 20; ++seed) check_invariants(l.scene, seed, 1000);
}

INSTANTIATE_TEST_SUITE_P(AllBuiltins, BuiltinProperties,
                         ::testing::Values("paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           for (auto& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(Properties, GridSizedSwarmsAmongObstacles) {
  // The built-in scenes are small enough for the pair-by-pair path; these
  // swarms go through the grid and the slot re-sorting. A hundred agents
  // crowding one target among obstacles do press on them (the safety net
  // acts, see docs/agent.md), so only the hard invariants are checked.
  for (const char* name : {"scene1-obstacles", "scene2-passages"}) {
    const LoadedScenario l = load_scenario(name, {"agents.count=100", "agents.region={min: [5, 5], max: [245, 245]}"});
    for (std::uint64_t seed = 1; seed <= 3; ++seed) check_invariants(l.scene, seed, 400, false);
  }
}

TEST(Simulation, SetStateReplaysExactly) {
  const auto scene = load_scenario("scene1-obstacles", {"agents.count=100", "agents.region={min: [5, 5], max: [245, 245]}"}).scene;
  Simulation sim(scene, 4);
  sim.run(50);
  const State saved = sim.state();
  sim.run(50);
  const auto h = state_hash(sim.state());
  sim.set_state(saved);
  sim.run(50);
  EXPECT_EQ(state_hash(sim.state()), h);
  State wrong = saved;
  wrong.x.pop_back();
  EXPECT_THROW(sim.set_state(wrong), std::invalid_argument);
}

TEST(Determinism, RecordedFinalStateHashes) {
  // Recorded constants: a change here is a change of the simulation's results.
  EXPECT_EQ(final_hash(load_scenario("paper-two-targets").scene, 1, 1000), 0xadcbc35b67d86fb5ull);
  EXPECT_EQ(final_hash(load_scenario("scene1-obstacles").scene, 3, 500), 0x8681b17c580a27bdull);
}

TEST(Determinism, GridEqualsAllPairsAndThreadCountDoesNotMatter) {
  for (const char* name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena"}) {
    const auto scene = load_scenario(name).scene;
    const auto ref = final_hash(scene, 5, 400, {1, NeighbourSearch::all_pairs});
    EXPECT_EQ(final_hash(scene, 5, 400, {1, NeighbourSearch::grid}), ref) << name;
    EXPECT_EQ(final_hash(scene, 5, 400, {2, NeighbourSearch::grid}), ref) << name;
    EXPECT_EQ(final_hash(scene, 5, 400, {4, NeighbourSearch::grid}), ref) << name;
  }
}

TEST(Determinism, GridSizedBuiltinEqualsAllPairs) {
  const auto scene = load_scenario("scene2-passages", {"agents.count=150", "agents.region={min: [5, 5], max: [75, 245]}"}).scene;
  const auto ref = final_hash(scene, 3, 300, {1, NeighbourSearch::all_pairs});
  EXPECT_EQ(final_hash(scene, 3, 300, {1, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 3, 300, {2, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 3, 300, {4, NeighbourSearch::grid}), ref);
}

TEST(Determinism, DenseRandomSceneGridEqualsAllPairs) {
  // 600 agents packed in a small arena: many neighbours per cell.
  const auto scene = parse_scenario("arena: {width: 150, height: 150}\nagents: {count: 600, min_spacing: 3}\ntargets: {count: 4}\n",
                                    "dense.yaml")
                         .scene;
  const auto ref = final_hash(scene, 2, 150, {1, NeighbourSearch::all_pairs});
  EXPECT_EQ(final_hash(scene, 2, 150, {1, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 2, 150, {2, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 2, 150, {3, NeighbourSearch::grid}), ref);
}

TEST(Simulation, AgentsGroupAroundBothTargets) {
  // Behaviour check of the paper's experiment: after 1000 steps both targets
  // have agents committed to them and near them, on most seeds.
  const auto scene = load_scenario("paper-two-targets").scene;
  int both = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation sim(scene, seed);
    sim.run(1000);
    const State& s = sim.state();
    int near0 = 0, near1 = 0;
    for (int i = 0; i < s.agent_count(); ++i) {
      near0 += norm(s.position_of(i) - s.targets[0].position) < 32.0 && s.target_of(i) == 0;
      near1 += norm(s.position_of(i) - s.targets[1].position) < 32.0 && s.target_of(i) == 1;
    }
    both += near0 >= 4 && near1 >= 4;
  }
  EXPECT_GE(both, 8);
}
