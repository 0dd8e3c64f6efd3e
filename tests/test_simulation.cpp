#include "entrap/simulation.hpp"

#include <gtest/gtest.h>
#include <cmath>

#include "entrap/agent.hpp"
#include "entrap/controller.hpp"
#include "entrap/navigation.hpp"
#include "entrap/scenario.hpp"
#include "internal/format.hpp"
#include "invariants.hpp"

using namespace entrap;
using entrap::test::final_hash;

namespace {

// The invariants of tests/invariants.hpp, as a test failure.
void check_invariants(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, bool no_contacts = true) {
  EXPECT_EQ(test::first_violation(scene, seed, steps, no_contacts), "");
}

}  // namespace

class BuiltinProperties : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltinProperties, TwentySeedsOfAThousandSteps) {
  // AGENT never needs the integrator's safety net (it brakes before every
  // boundary); GRN does, but its bodies stay clear all the same.
  const LoadedScenario l = load_scenario(GetParam());
  for (std::uint64_t seed = 1; seed <= 20; ++seed) check_invariants(l.scene, seed, 1000);
  std::vector<std::string> to_grn{"controller.name=grn"};
  if (GetParam() == "epuck-arena") to_grn.push_back("controller.grn.speed=0.012");  // (within the robots' 0.0129 m/period)
  const LoadedScenario grn = load_scenario(GetParam(), to_grn);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) check_invariants(grn.scene, seed, 1000, false);
}

INSTANTIATE_TEST_SUITE_P(AllBuiltins, BuiltinProperties,
                         ::testing::Values("paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "epuck-arena",
                                           "maze-rooms", "maze-serpentine", "maze-u-trap"),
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
  // acts, see docs/reference/agent.md), so only the hard invariants are checked.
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
  // A commitment to a target the scene does not have.
  for (const int t : {-2, static_cast<int>(saved.targets.size())}) {
    State bad = saved;
    bad.target[7] = t;
    EXPECT_THROW(sim.set_state(bad), std::invalid_argument);
  }
  // The rejected states changed nothing.
  sim.set_state(saved);
  sim.run(50);
  EXPECT_EQ(state_hash(sim.state()), h);
}

TEST(Determinism, RecordedFinalStateHashes) {
  // Recorded constants: a change here is a change of the simulation's
  // results. preset paper: the published form, these bytes since session 19.
  const std::vector<std::string> paper{"preset=paper"};
  EXPECT_EQ(final_hash(load_scenario("paper-two-targets", paper).scene, 1, 1000), 0xadcbc35b67d86fb5ull);
  EXPECT_EQ(final_hash(load_scenario("scene1-obstacles", paper).scene, 3, 500), 0x8681b17c580a27bdull);
  EXPECT_EQ(final_hash(load_scenario("epuck-arena", paper).scene, 2, 600), 0x1a08474eb0cc9f12ull);
  // The defaults (preset entrap; the share rule and the queues to the way's next point since issue 36).
  EXPECT_EQ(final_hash(load_scenario("paper-two-targets").scene, 1, 1000), 0xb8df23370d9edc50ull);
  EXPECT_EQ(final_hash(load_scenario("scene1-obstacles").scene, 3, 500), 0xd9d877461683f530ull);
  EXPECT_EQ(final_hash(load_scenario("epuck-arena").scene, 2, 600), 0x313b362789b3df41ull);
  EXPECT_EQ(final_hash(load_scenario("maze-rooms").scene, 1, 800), 0xdde559b7de81e63ull);
}

TEST(Determinism, DifferentialAndSensingDoNotDependOnThreadsOrSearch) {
  // 600 E-puck2-like robots with every sensing effect, in a 6 m arena: the
  // parallel path runs, and both searches and all thread counts agree.
  const std::string text =
      "time: {control_rate: 10}\narena: {width: 6, height: 6}\n"
      "agents: {model: differential, count: 600, min_spacing: 0.12, drive: {wheel_noise: 0.05}}\n"
      "sensing: {position_noise: 0.003, heading_noise: 0.02, latency: 2, loss: 0.1}\n"
      "targets: {count: 3, speed: 0.005, flight_scale: 0.3, clearance: 0.2}\n"
      "controller: {agent: {R_entrap: 0.2, r_arep: 0.25, r_trep: 0.22, v_f: 0.003, a_t: 0.0004, p_t: 0.05,"
      " wall: {r_wall: 0.1, a_d: 0.0007, p_d: 0.1, v_shill: 0.0129}, decision: {count_radius: 0.4, weights: {count: 0.24}}}}\n";
  const auto scene = parse_scenario(text, "robots.yaml").scene;
  const auto ref = final_hash(scene, 7, 60, {1, NeighbourSearch::all_pairs});
  EXPECT_EQ(final_hash(scene, 7, 60, {1, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 7, 60, {2, NeighbourSearch::grid}), ref);
  EXPECT_EQ(final_hash(scene, 7, 60, {3, NeighbourSearch::grid}), ref);
  // Without the sensing model the grid path runs; it too agrees.
  const auto plain = parse_scenario(text, "robots.yaml", {"sensing={}"}).scene;
  const auto ref2 = final_hash(plain, 7, 60, {1, NeighbourSearch::all_pairs});
  EXPECT_EQ(final_hash(plain, 7, 60, {2, NeighbourSearch::grid}), ref2);
  EXPECT_NE(ref2, ref);
}

namespace {
// A test controller that stands still and remembers what it observed: its
// own position and the first target's.
class Recorder final : public Controller {
 public:
  std::string_view name() const override { return "recorder"; }
  double sensing_range() const override { return 1e9; }
  int memory_per_agent() const override { return 4; }
  Command command(const Observation& obs, std::span<double> next) const override {
    next[0] = obs.position.x;
    next[1] = obs.position.y;
    next[2] = obs.targets[0].position.x;
    next[3] = static_cast<double>(obs.neighbours.size());
    return {{0.01, 0.0}, -1};
  }
};

std::shared_ptr<Scene> recorder_scene(const std::string& sensing) {
  auto l = parse_scenario(
      "arena: {width: 100, height: 100}\nagents: {count: 5, v_limit: 0.5, a_max: 0.5}\n"
      "targets: {count: 1, speed: 1, clearance: 1}\nsensing: " +
          sensing + "\n",
      "rec.yaml");
  auto scene = std::make_shared<Scene>(*l.scene);
  scene->controller = std::make_shared<Recorder>();
  scene->finalize();
  return scene;
}
}  // namespace

TEST(Sensing, LatencyShowsTheStateOfEarlierSteps) {
  const auto scene = recorder_scene("{latency: 3}");
  Simulation sim(scene, 1);
  std::vector<State> past{sim.state()};
  for (int k = 0; k < 20; ++k) {
    sim.step();
    past.push_back(sim.state());
    const State& s = sim.state();
    // Memory after step k holds what was observed during step k: the state
    // of step max(0, k - 3).
    const State& seen = past[std::max(0, k - 3)];
    for (int i = 0; i < s.agent_count(); ++i) {
      const double* m = &s.memory[static_cast<size_t>(s.slot[i]) * 4];
      ASSERT_EQ(m[0], seen.position_of(i).x) << "step " << k;
      ASSERT_EQ(m[1], seen.position_of(i).y) << "step " << k;
      ASSERT_EQ(m[2], seen.targets[0].position.x) << "step " << k;
      ASSERT_EQ(m[3], 4.0);
    }
  }
}

TEST(Sensing, LostPacketsMakeTheViewOlder) {
  // Every packet lost but the first: the agents keep the step-0 view.
  const auto scene = recorder_scene("{loss: 0.999999999}");
  Simulation sim(scene, 1);
  const State start = sim.state();
  sim.run(10);
  const State& s = sim.state();
  for (int i = 0; i < s.agent_count(); ++i) {
    EXPECT_EQ(s.memory[static_cast<size_t>(s.slot[i]) * 4], start.position_of(i).x);
    EXPECT_EQ(s.pose_age[i], 10);
  }
  // With 30 % loss about 30 % of the agent-steps use an older packet.
  const auto lossy = recorder_scene("{loss: 0.3}");
  Simulation sim2(lossy, 2);
  int older = 0, total = 0;
  for (int k = 0; k < 400; ++k) {
    sim2.step();
    for (const int a : sim2.state().pose_age) {
      older += a > 0;
      ++total;
    }
  }
  EXPECT_NEAR(static_cast<double>(older) / total, 0.3, 0.04);
}

TEST(Sensing, EveryControllerRunsOnDelayedNoisyPoses) {
  // The sensing model sits below the controller interface: GRN runs on it
  // too, and the hard invariants hold for both on the paper's scene.
  for (const char* controller : {"agent", "grn"}) {
    const auto scene = load_scenario("paper-two-targets", {std::string("controller.name=") + controller, "agents.a_max=8",
                                                           "sensing={position_noise: 0.5, latency: 2, loss: 0.1}"})
                           .scene;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) check_invariants(scene, seed, 500, false);
  }
}

TEST(Sensing, PositionNoiseHasTheStatedSpread) {
  const auto scene = recorder_scene("{position_noise: 0.25}");
  Simulation sim(scene, 3);
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 400; ++k) {
    const State before = sim.state();
    sim.step();
    const State& s = sim.state();
    for (int i = 0; i < s.agent_count(); ++i) {
      const double e = s.memory[static_cast<size_t>(s.slot[i]) * 4] - before.position_of(i).x;
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.25, 0.02);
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
  const auto scene =
      parse_scenario("arena: {width: 150, height: 150}\nagents: {count: 600, min_spacing: 3}\ntargets: {count: 4}\n", "dense.yaml").scene;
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

namespace {

// A test controller that rams: every agent wants full speed (any command
// above v_limit is clipped to it) in a direction that turns by a golden
// angle every 15 steps, different for every agent, so that walls are met
// head on, at a slant and grazing.
class Ram : public Controller {
 public:
  std::string_view name() const override { return "ram"; }
  double sensing_range() const override { return 0.0; }
  double obstacle_range() const override { return 8.0; }
  int memory_per_agent() const override { return 1; }
  Command command(const Observation& o, std::span<double> next) const override {
    next[0] = o.memory[0] + 1.0;
    const double angle = 2.399963 * o.id + 0.7 * std::floor(o.memory[0] / 15.0) + 0.1 * std::sin(o.memory[0]);
    return {Vec2{std::cos(angle), std::sin(angle)} * 1e3, -1};
  }
};

// Four straight walls of the given thicknesses (scaled by `s`), a thin
// U-shaped wall (non-convex, notch open upward), and small and large
// circles, in an arena of 100 s x 100 s.
std::string thin_walls_yaml(double s) {
  auto m = [&](double v) { return format_number(v * s); };
  std::string y = "arena: {width: " + m(100) + ", height: " + m(100) + "}\nobstacles:\n";
  const double thick[] = {0.5, 1, 3, 6}, at[] = {20, 40, 60, 80};
  for (int k = 0; k < 4; ++k)
    y += "  - polygon: [[" + m(5) + ", " + m(at[k]) + "], [" + m(70) + ", " + m(at[k]) + "], [" + m(70) + ", " + m(at[k] + thick[k]) +
         "], [" + m(5) + ", " + m(at[k] + thick[k]) + "]]\n";
  y += "  - polygon: [[" + m(80) + ", " + m(10) + "], [" + m(95) + ", " + m(10) + "], [" + m(95) + ", " + m(30) + "], [" + m(94.5) + ", " +
       m(30) + "], [" + m(94.5) + ", " + m(10.5) + "], [" + m(80.5) + ", " + m(10.5) + "], [" + m(80.5) + ", " + m(30) + "], [" + m(80) +
       ", " + m(30) + "]]\n";
  y += "  - circle: {center: [" + m(85) + ", " + m(60) + "], radius: " + m(0.25) + "}\n";
  y += "  - circle: {center: [" + m(85) + ", " + m(85) + "], radius: " + m(5) + "}\n";
  y += "targets: {positions: [[" + m(50) + ", " + m(95) + "]], motion: stationary, clearance: " + m(1) + "}\n";
  return y;
}

std::shared_ptr<const Scene> with_ram(const std::shared_ptr<const Scene>& loaded) {
  auto scene = std::make_shared<Scene>(*loaded);
  scene->controller = std::make_shared<Ram>();
  scene->finalize();
  return scene;
}

}  // namespace

TEST(SweptMoves, NoMoveCrossesThinWallsAtFullSpeed) {
  // Holonomic agents at 4 m/step (AGENT's limit) and 3.6 (GRN's), with an
  // a_max that reaches full speed at once, against walls 0.5 to 6 m thick.
  for (const char* v : {"4", "3.6"}) {
    const auto scene = with_ram(
        parse_scenario(thin_walls_yaml(1.0) + "agents: {count: 60, clearance: 0.5, v_limit: " + v + ", a_max: 8}\n", "thin.yaml").scene);
    std::int64_t contacts = 0, shortened = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      check_invariants(scene, seed, 300, false);
      Simulation sim(scene, seed);
      sim.run(300);
      contacts += sim.state().contacts;
      shortened += sim.state().shortened_moves;
      // Walls thinner than a step were met by moves that would have gone
      // past their far side.
      EXPECT_GT(sim.state().max_penetration, 0.5) << seed;
    }
    // The test scene does test something: thousands of moves met a wall.
    EXPECT_GT(contacts, 5000) << v;
    EXPECT_GT(shortened, contacts / 2) << v;
  }
}

TEST(SweptMoves, DifferentialRobotsAtTopSpeedDoNotCrossThinWalls) {
  // E-puck2 robots (top speed about 0.013 m per 10 Hz period, with wheel
  // noise) against the same walls at a hundredth of the size: 5 to 60 mm.
  const auto scene =
      with_ram(parse_scenario(thin_walls_yaml(0.01) + "time: {control_rate: 10}\n"
                                                      "agents: {model: differential, count: 16, drive: {wheel_noise: 0.05}}\n",
                              "thin-epuck.yaml")
                   .scene);
  std::int64_t contacts = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    check_invariants(scene, seed, 400, false);
    Simulation sim(scene, seed);
    sim.run(400);
    contacts += sim.state().contacts;
  }
  EXPECT_GT(contacts, 1000);
}

TEST(Properties, GrnOnEveryBuiltinNeverCrossesABoundary) {
  // GRN at its tuned a_max presses on walls (the safety net acts), so the
  // hard invariants only, swept moves among them.
  for (const char* name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "epuck-arena"}) {
    std::vector<std::string> set{"controller.name=grn"};
    // (On the E-puck2 scene GRN runs at 90 % of the robots' top speed.)
    if (std::string(name) != "epuck-arena")
      set.push_back("agents.a_max=8");
    else
      set.push_back("controller.grn.speed=0.0116");
    const auto scene = load_scenario(name, set).scene;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check_invariants(scene, seed, 1000, false);
  }
}

TEST(Properties, DenseSixHundredAgentsAmongObstacles) {
  // 600 agents in scene2-passages: the grid path, crowds pressing on walls.
  for (const char* controller : {"agent", "grn"}) {
    const auto scene = load_scenario("scene2-passages", {std::string("controller.name=") + controller, "agents.a_max=8", "agents.count=600",
                                                         "agents.min_spacing=2", "agents.region={min: [2, 2], max: [248, 248]}"})
                           .scene;
    for (std::uint64_t seed = 1; seed <= 2; ++seed) check_invariants(scene, seed, 300, false);
  }
}

TEST(Determinism, SweptMovesDoNotDependOnThreadsOrSearch) {
  // 600 GRN agents pressing on the walls of scene2-passages: thousands of
  // stopped and slid moves, the same bits on 1 to 4 threads and both searches.
  const auto scene = load_scenario("scene2-passages", {"controller.name=grn", "agents.a_max=8", "agents.count=600", "agents.min_spacing=2",
                                                       "agents.region={min: [2, 2], max: [248, 248]}"})
                         .scene;
  Simulation probe(scene, 4);
  probe.run(150);
  ASSERT_GT(probe.state().contacts, 1000);
  const auto ref = final_hash(scene, 4, 150, {1, NeighbourSearch::all_pairs});
  EXPECT_EQ(state_hash(probe.state()), ref);
  for (const int t : {1, 2, 3, 4}) EXPECT_EQ(final_hash(scene, 4, 150, {t, NeighbourSearch::grid}), ref) << t << " threads";
}

TEST(SweptMoves, SlidesAroundCornersKeepTheChordClear) {
  // Each leg of a slide was clear, but the straight line from one step's
  // position to the next cut a spike: the chord is what a run records.
  const auto scene = load_scenario(std::string(ENTRAP_SOURCE_DIR) + "/tests/data/random-obstacles-43.yaml").scene;
  check_invariants(scene, 43, 300, false);
  Simulation sim(scene, 43);
  sim.run(300);
  EXPECT_GT(sim.state().contacts, 100);
}

TEST(EvasiveTargets, MoveAwayFromAnApproachingAgentAndKeepClear) {
  // One agent 40 m from a target that sees 30 m: a Levy flight until the
  // agent comes within 30 m, then every step away from it.
  const auto l = parse_scenario(
      "steps: 80\narena: {width: 200, height: 200}\nagents: {positions: [[60, 100]], v_limit: 2, a_max: 2}\n"
      "targets: {positions: [[100, 100]], motion: evade, speed: 1, evade: {perception_radius: 30}}\ncontroller: {name: agent}\n",
      "evade.yaml");
  Simulation sim(l.scene, 1);
  int fleeing = 0;
  for (int k = 0; k < 80; ++k) {
    const Vec2 agent = sim.state().position_of(0), before = sim.state().targets[0].position;
    sim.step();
    const Vec2 seen = sim.state().position_of(0);  // the target reacts to the agent after its move
    const Vec2 moved = sim.state().targets[0].position - before;
    if (norm(before - seen) < 30.0) {
      ++fleeing;
      EXPECT_GT(dot(moved, before - seen), 0.0) << "step " << k;
      EXPECT_NEAR(norm(moved), 1.0, 1e-12) << "step " << k;
    }
    (void)agent;
  }
  EXPECT_GT(fleeing, 40);
  // Cornered against a wall, it slides along it instead of stopping.
  const auto corner = parse_scenario(
      "steps: 40\narena: {width: 100, height: 100}\nagents: {positions: [[50, 80]], v_limit: 2, a_max: 2}\n"
      "targets: {positions: [[50, 94]], motion: evade, speed: 1, clearance: 5, evade: {perception_radius: 30}}\n"
      "controller: {name: agent}\n",
      "corner.yaml");
  Simulation c(corner.scene, 1);
  c.run(40);
  const Vec2 end = c.state().targets[0].position;
  EXPECT_GT(std::abs(end.x - 50.0), 5.0) << "slid along the wall";
  EXPECT_LE(end.y, 95.0 + 1e-9) << "kept its clearance";
}

TEST(EvasiveTargets, EveryInvariantHoldsOnEveryBuiltin) {
  for (const std::string name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "epuck-arena"}) {
    for (const std::string controller : {"agent", "grn"}) {
      std::vector<std::string> sets = {"targets.motion=evade", "controller.name=" + controller};
      if (controller == "grn" && name != "epuck-arena") sets.push_back("agents.a_max=8");
      if (controller == "grn" && name == "epuck-arena") sets.push_back("controller.grn.speed=0.0115");
      const auto l = load_scenario(name, sets);
      for (std::uint64_t seed = 1; seed <= 20; ++seed) check_invariants(l.scene, seed, 200, false);
    }
  }
}

namespace {
// A controller that keeps per-scene data (its prepare_scene) and reads it
// back in every command: the obstacle count of the scene it was prepared for.
struct ObstacleCount final : ControllerSceneData {
  explicit ObstacleCount(double n) : count(n) {}
  double count;
};
class SceneKeeper final : public Controller {
 public:
  std::string_view name() const override { return "keeper"; }
  double sensing_range() const override { return 10.0; }
  int memory_per_agent() const override { return 1; }
  std::shared_ptr<const ControllerSceneData> prepare_scene(const Scene& scene) const override {
    ++prepared;
    return std::make_shared<const ObstacleCount>(static_cast<double>(scene.obstacles.size()));
  }
  Command command(const Observation& obs, std::span<double> next) const override {
    const auto* data = dynamic_cast<const ObstacleCount*>(obs.scene->controller_data.get());
    next[0] = data ? data->count : -1.0;
    return {{0.0, 0.0}, -1};
  }
  mutable int prepared = 0;
};
}  // namespace

// A controller's per-scene data is built once, when the scene is complete,
// and every command sees it through the observation's scene.
TEST(Controllers, PrepareSceneDataReachesEveryCommand) {
  const auto l = load_scenario("scene1-obstacles", {"agents.count=6"});
  auto scene = std::make_shared<Scene>(*l.scene);
  auto keeper = std::make_shared<SceneKeeper>();
  scene->controller = keeper;
  scene->finalize();
  EXPECT_EQ(keeper->prepared, 1);
  Simulation sim(scene, 3);
  sim.run(2);
  EXPECT_EQ(keeper->prepared, 1);
  for (int k = 0; k < sim.state().agent_count(); ++k) EXPECT_EQ(sim.state().memory[k], 7.0);  // scene1's 7 obstacles
  EXPECT_FALSE(keeper->plans_paths(*scene));
  EXPECT_TRUE(keeper->path(*scene, {1, 1}, {2, 2}).empty());
}

// AGENT keeps its navigation graph only with geodesic navigation, and then
// shows the paths it plans; GRN plans none.
TEST(Controllers, OnlyGeodesicAgentPlansPaths) {
  const auto direct = load_scenario("maze-serpentine", {"controller.agent.navigation=direct"});
  const auto geodesic = load_scenario("maze-serpentine", {"controller.agent.navigation=geodesic"});
  const auto grn = load_scenario("maze-serpentine", {"controller.name=grn"});
  EXPECT_EQ(agent_navigation(*direct.scene), nullptr);
  EXPECT_FALSE(direct.scene->controller->plans_paths(*direct.scene));
  EXPECT_FALSE(grn.scene->controller->plans_paths(*grn.scene));
  ASSERT_NE(agent_navigation(*geodesic.scene), nullptr);
  ASSERT_TRUE(geodesic.scene->controller->plans_paths(*geodesic.scene));
  const Scene& g = *geodesic.scene;
  // Two points on either side of a wall of the maze: the path bends.
  const State s = initial_state(g, 1);
  const Vec2 from = s.position_of(0), to = s.targets[0].position;
  const std::vector<Vec2> way = g.controller->path(g, from, to);
  ASSERT_FALSE(way.empty());
  EXPECT_EQ(way.back().x, to.x);
  EXPECT_EQ(way.back().y, to.y);
  EXPECT_EQ(way, agent_navigation(g)->path(g, from, to));
}
