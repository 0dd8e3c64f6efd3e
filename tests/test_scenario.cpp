#include "entrap/scenario.hpp"

#include <gtest/gtest.h>

#include "helpers.hpp"

#include "entrap/agent.hpp"

using namespace entrap;

namespace {
using test::contains;
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  return test::scenario_error([&] { parse_scenario(text, "s.yaml", sets); });
}
}  // namespace

TEST(Scenario, EmptyFileGetsEveryDefault) {
  const LoadedScenario l = parse_scenario("", "empty.yaml");
  EXPECT_EQ(l.scene->name, "empty");
  EXPECT_EQ(l.scene->agent_count(), 12);
  EXPECT_EQ(l.scene->target_count(), 1);
  EXPECT_EQ(l.resolved["controller"]["name"], "agent");
  EXPECT_EQ(l.resolved["controller"]["agent"]["R_entrap"], 16.0);
  EXPECT_EQ(l.resolved["controller"]["agent"]["decision"]["count_mode"], "radius");
  EXPECT_EQ(l.resolved["controller"]["agent"]["obstacle"]["C_d"], 3.0);
  EXPECT_EQ(l.resolved["targets"]["region"]["max"][0], 250.0);
}

TEST(Scenario, EveryBuiltinLoads) {
  ASSERT_GE(builtin_scenarios().size(), 4u);
  for (const auto& b : builtin_scenarios()) {
    const LoadedScenario l = load_scenario(b.name);
    EXPECT_EQ(l.scene->name, b.name);
    EXPECT_FALSE(builtin_description(b).empty()) << b.name;
  }
  const LoadedScenario paper = load_scenario("paper-two-targets");
  EXPECT_EQ(paper.scene->agent_count(), 12);
  EXPECT_EQ(paper.scene->target_count(), 2);
  EXPECT_EQ(paper.scene->steps, 1000);
  EXPECT_EQ(paper.scene->arena.width, 250.0);
}

TEST(Scenario, OverridesApplyAndAreResolved) {
  const LoadedScenario l =
      parse_scenario("agents: {count: 5}\n", "s.yaml",
                     {"agents.count=7", "controller.agent.wall.C_d=2", "obstacles=[{circle: {center: [50, 50], radius: 5}}]"});
  EXPECT_EQ(l.scene->agent_count(), 7);
  EXPECT_EQ(l.resolved["controller"]["agent"]["wall"]["C_d"], 2.0);
  EXPECT_EQ(l.resolved["controller"]["agent"]["obstacle"]["C_d"], 2.0);  // obstacles default to the wall's values
  ASSERT_EQ(l.scene->obstacles.size(), 1u);
  const auto* c = dynamic_cast<const AgentController*>(l.scene->controller.get());
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->params().wall.C, 2.0);
}

TEST(Scenario, PolygonsAreStoredCounterClockwise) {
  const LoadedScenario l = parse_scenario("obstacles:\n  - polygon: [[10, 10], [10, 20], [20, 20], [20, 10]]\n", "s.yaml");
  const auto& poly = std::get<Polygon>(l.scene->obstacles[0].shape);
  EXPECT_GT(signed_area(poly.vertices), 0.0);
}

TEST(ScenarioErrors, DifferentialModel) {
  EXPECT_TRUE(contains(error_of("agents: {model: differential}\n"), "agents.model: the differential model needs time.control_rate"));
  EXPECT_TRUE(contains(error_of("time: {control_rate: 10}\nagents: {model: differential, a_max: 1}\n"),
                       "agents.a_max: applies to the holonomic model only"));
  EXPECT_TRUE(contains(error_of("agents: {drive: {wheel_radius: 0.02}}\n"), "agents.drive: applies to model: differential only"));
  EXPECT_TRUE(contains(error_of("time: {control_rate: 10}\nagents: {model: differential, drive: {heading_gain: 0}}\n"),
                       "agents.drive.heading_gain:"));
  EXPECT_TRUE(contains(error_of("time: {control_rate: 10}\nagents: {model: differential, drive: {max_wheel_speed: 40000}}\n"),
                       "agents.drive.max_wheel_speed:"));
  EXPECT_TRUE(contains(error_of("time: {control_rate: 10}\nagents: {model: differential, drive: {wheel_radus: 1}}\n"),
                       "did you mean 'wheel_radius'?"));
  EXPECT_TRUE(contains(error_of("agents: {model: tank}\n"), "agents.model: unknown value 'tank'"));
  EXPECT_TRUE(contains(error_of("time: {control_rate: 0}\n"), "time.control_rate:"));
  EXPECT_TRUE(contains(error_of("time: {rate: 10}\n"), "time.rate: unknown key"));
}

TEST(ScenarioErrors, SensingModel) {
  EXPECT_TRUE(contains(error_of("sensing: {loss: 1}\n"), "sensing.loss:"));
  EXPECT_TRUE(contains(error_of("sensing: {loss: -0.1}\n"), "sensing.loss:"));
  EXPECT_TRUE(contains(error_of("sensing: {latency: -1}\n"), "sensing.latency:"));
  EXPECT_TRUE(contains(error_of("sensing: {latency: 1.5}\n"), "sensing.latency:"));
  EXPECT_TRUE(contains(error_of("sensing: {position_noise: -1}\n"), "sensing.position_noise:"));
  EXPECT_TRUE(contains(error_of("sensing: {noise: 1}\n"), "sensing.noise: unknown key"));
}

TEST(Scenario, DifferentialDefaults) {
  const LoadedScenario l = parse_scenario("time: {control_rate: 10}\nagents: {model: differential}\n", "s.yaml");
  const AgentModel& m = l.scene->agent;
  EXPECT_EQ(m.kind, AgentKind::differential);
  EXPECT_DOUBLE_EQ(l.scene->control_period, 0.1);
  EXPECT_DOUBLE_EQ(m.radius, 0.035);
  EXPECT_DOUBLE_EQ(m.drive.wheel_radius, 0.0205);
  // The speed limit defaults to what both wheels at 1000 steps/s give in 0.1 s.
  EXPECT_NEAR(m.v_limit, 1000 * 2 * 3.14159265358979 * 0.0205 / 1000 * 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(l.indicators.seconds_per_step, 0.1);
}

TEST(ScenarioErrors, SyntaxError) {
  EXPECT_EQ(error_of("agents: {count: 3\n"), "s.yaml:2:1: YAML syntax error: end of map flow not found");
}

TEST(ScenarioErrors, UnknownKeysWithSuggestion) {
  EXPECT_EQ(error_of("agnets: {}\n"),
            "s.yaml:1:1: agnets: unknown key; did you mean 'agents'? (allowed here: agents, arena, controller, description, "
            "metrics, name, obstacles, preset, seed, sensing, steps, targets, time)");
  EXPECT_TRUE(contains(error_of("controller: {agent: {r_arpe: 3}}\n"), "controller.agent.r_arpe: unknown key; did you mean 'r_arep'?"));
  EXPECT_TRUE(contains(error_of("controller: {name: agnt}\n"), "controller.name: unknown value 'agnt'; did you mean 'agent'?"));
}

TEST(ScenarioErrors, WrongTypesAndRanges) {
  EXPECT_EQ(error_of("agents:\n  count: many\n"), "s.yaml:2:10: agents.count: expected an integer in [1, 100000000], got 'many'");
  EXPECT_EQ(error_of("agents:\n  count: 0\n"), "s.yaml:2:10: agents.count: must be an integer in [1, 100000000], got 0");
  EXPECT_EQ(error_of("targets: {speed: -2}\n"), "s.yaml:1:18: targets.speed: must be >= 0, got -2");
  EXPECT_EQ(error_of("arena: {width: 0}\n"), "s.yaml:1:16: arena.width: must be in (0, 1e+07], got 0");
  EXPECT_EQ(error_of("agents: {v_limit: .inf}\n"), "s.yaml:1:19: agents.v_limit: must be a finite number > 0, got .inf");
  EXPECT_EQ(error_of("steps: 1.5\n"), "s.yaml:1:8: steps: expected an integer in [1, 1000000000], got '1.5'");
  EXPECT_EQ(error_of("arena: 5\n"), "s.yaml:1:8: arena: expected a map of keys, got '5'");
}

TEST(ScenarioErrors, Polygons) {
  EXPECT_TRUE(contains(error_of("obstacles:\n  - polygon: [[0, 0], [10, 10], [10, 0], [0, 10]]\n"),
                       "s.yaml:2:14: obstacles[0].polygon: edges 0 and 2 intersect (self-intersecting polygon)"));
  EXPECT_TRUE(contains(error_of("obstacles:\n  - polygon: [[1, 1], [2, 2], [3, 3]]\n"),
                       "obstacles[0].polygon: the polygon has zero area (degenerate)"));
  EXPECT_TRUE(contains(error_of("obstacles:\n  - polygon: [[1, 1], [2, 2]]\n"), "at least 3 vertices"));
  EXPECT_TRUE(contains(error_of("obstacles:\n  - {}\n"), "obstacles[0]: an obstacle is exactly one of"));
}

TEST(ScenarioErrors, OutsideTheArena) {
  EXPECT_TRUE(contains(error_of("obstacles:\n  - circle: {center: [245, 100], radius: 10}\n"),
                       "s.yaml:2:13: obstacles[0].circle: the obstacle reaches outside the arena [0, 250] x [0, 250]"));
  EXPECT_TRUE(contains(error_of("obstacles:\n  - polygon: [[-1, 0], [10, 0], [10, 10]]\n"), "reaches outside the arena"));
  EXPECT_TRUE(
      contains(error_of("agents: {region: {min: [0, 0], max: [300, 10]}}\n"), "agents.region: the region must lie inside the arena"));
  EXPECT_TRUE(contains(error_of("targets: {region: {min: [50, 50], max: [40, 60]}}\n"),
                       "targets.region.max: must be above and to the right of min"));
}

TEST(ScenarioErrors, ConflictsAndCounts) {
  EXPECT_TRUE(contains(error_of("agents: {count: 2, positions: [[1, 1], [5, 5]]}\n"), "agents.count: give either count"));
  EXPECT_TRUE(
      contains(error_of("targets: {count: 2, priorities: [1]}\n"), "targets.priorities: must have one value per target (2), got 1"));
  EXPECT_TRUE(contains(error_of("targets: {speed: 4, clearance: 1}\n"), "targets.clearance: must be at least half of targets.speed"));
}

TEST(ScenarioErrors, OverrideErrors) {
  EXPECT_EQ(error_of("", {"agents.count=0"}), "--set: agents.count: must be an integer in [1, 100000000], got 0");
  EXPECT_EQ(error_of("", {"agents.cont=3"}).substr(0, 44), "--set: agents.cont: unknown key; did you mea");
  EXPECT_EQ(error_of("", {"novalue"}), "--set novalue: expected key.path=value (for example agents.count=20)");
  EXPECT_EQ(error_of("steps: 3\n", {"steps.x=1"}), "--set steps.x: steps.x: 'steps' holds a value, not a map of keys");
}

TEST(ScenarioErrors, MissingFileSuggestsBuiltin) {
  try {
    load_scenario("paper-two-target");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_STREQ(e.what(), "paper-two-target: no such file or built-in scenario; did you mean 'paper-two-targets'? (see `entrap list`)");
  }
}
