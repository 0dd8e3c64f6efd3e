// compile_scene: a scene made in code gets the scenario file's checks and
// messages, and the same scene (the same run) as the file.
#include "entrap/scene_spec.hpp"

#include <gtest/gtest.h>

#include "entrap/agent.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "helpers.hpp"

using namespace entrap;

namespace {

const char* yaml_text =
    "arena: {width: 200, height: 150}\n"
    "obstacles: [{circle: {center: [100, 75], radius: 10}}, {polygon: [[20, 20], [20, 40], [40, 40], [40, 20]]}]\n"
    "agents: {count: 20, region: {min: [5, 5], max: [60, 60]}}\n"
    "targets: {count: 2, region: {min: [120, 90], max: [190, 140]}}\n";

// The spec of yaml_text, made in code (the polygon clockwise, as given there).
SceneSpec spec_of_text(const std::shared_ptr<const Controller>& controller) {
  SceneSpec s;
  s.arena = {200, 150};
  s.obstacles = {Circle{{100, 75}, 10}, Polygon{{{20, 20}, {20, 40}, {40, 40}, {40, 20}}}};
  s.agent_placement.count = 20;
  s.agent_placement.region = {{5, 5}, {60, 60}};
  s.target_placement.targets.resize(2);
  s.target_placement.region = {{120, 90}, {190, 140}};
  s.controller = controller;
  return s;
}

std::string compile_error(SceneSpec s) {
  return test::scenario_error([&] { compile_scene(s); });
}

}  // namespace

TEST(SceneSpec, CompiledSpecRunsLikeTheFile) {
  const LoadedScenario l = parse_scenario(yaml_text, "s.yaml");
  const auto scene = compile_scene(spec_of_text(l.scene->controller));
  // Derived data: counter-clockwise polygon, boxes, the obstacle index.
  const Polygon& p = std::get<Polygon>(scene->obstacles[1].shape);
  EXPECT_GT(signed_area(p.vertices), 0.0);
  EXPECT_EQ(scene->obstacles[1].box.lo, (Vec2{20, 20}));
  EXPECT_EQ(scene->obstacle_index.size(), 2u);
  Simulation a(l.scene, 5), b(scene, 5);
  a.run(200);
  b.run(200);
  EXPECT_EQ(state_hash(a.state()), state_hash(b.state()));
}

TEST(SceneSpec, EmptyRegionsMeanTheArena) {
  SceneSpec s = spec_of_text(std::make_shared<AgentController>(AgentParams{}));
  s.agent_placement.region = {};
  s.target_placement.region = {};
  const auto scene = compile_scene(s);
  EXPECT_EQ(scene->agent_placement.region.hi, (Vec2{200, 150}));
  EXPECT_EQ(scene->target_placement.region.hi, (Vec2{200, 150}));
}

TEST(SceneSpec, EveryCheckOfTheFileWithItsMessage) {
  const auto ctl = std::make_shared<AgentController>(AgentParams{});
  auto bad = [&](auto change) {
    SceneSpec s = spec_of_text(ctl);
    change(s);
    return compile_error(s);
  };
  EXPECT_EQ(bad([](SceneSpec& s) {
              s.obstacles[1] = Polygon{{{0, 0}, {10, 10}, {10, 0}, {0, 10}}};
            }),
            "scene spec: obstacles[1].polygon: edges 0 and 2 intersect (self-intersecting polygon)");
  EXPECT_EQ(bad([](SceneSpec& s) {
              s.obstacles[0] = Circle{{195, 75}, 10};
            }),
            "scene spec: obstacles[0].circle: the obstacle reaches outside the arena [0, 200] x [0, 150]");
  EXPECT_EQ(bad([](SceneSpec& s) {
              s.obstacles[0] = Circle{{100, 75}, -1};
            }),
            "scene spec: obstacles[0].circle.radius: must be > 0, got -1");
  EXPECT_EQ(bad([](SceneSpec& s) { s.arena.width = 0; }), "scene spec: arena.width: must be in (0, 1e+07], got 0");
  EXPECT_EQ(bad([](SceneSpec& s) {
              s.agent_placement.region = {{5, 5}, {300, 60}};
            }),
            "scene spec: agents.region: the region must lie inside the arena [0, 200] x [0, 150]");
  EXPECT_EQ(bad([](SceneSpec& s) {
              s.agent_placement.region = {{50, 5}, {5, 60}};
            }),
            "scene spec: agents.region.max: must be above and to the right of min (the region is empty)");
  EXPECT_EQ(bad([](SceneSpec& s) { s.agent.v_limit = std::nan(""); }), "scene spec: agents.v_limit: must be a finite number > 0, got nan");
  EXPECT_EQ(bad([](SceneSpec& s) { s.agent.kind = AgentKind::differential; }),
            "scene spec: agents.model: the differential model needs time.control_rate (Hz), so that wheel speeds in steps/s become "
            "metres per step");
  EXPECT_EQ(bad([](SceneSpec& s) { s.agent_placement.count = 0; }),
            "scene spec: agents.count: must be an integer in [1, 100000000], got 0");
  EXPECT_EQ(
      bad([](SceneSpec& s) { s.target_motion.speed = 20; }),
      "scene spec: targets.clearance: must be at least half of targets.speed (10 m) so that no step can cross a thin obstacle, got 5");
  EXPECT_EQ(bad([](SceneSpec& s) { s.target_motion.beta = 2; }), "scene spec: targets.beta: must be in (0, 2), got 2");
  EXPECT_EQ(bad([](SceneSpec& s) { s.target_placement.targets.clear(); }),
            "scene spec: targets.count: must be an integer in [1, 10000], got 0");
  EXPECT_EQ(bad([](SceneSpec& s) { s.sensing.loss = 1; }), "scene spec: sensing.loss: must be in [0, 1), got 1");
  EXPECT_EQ(bad([](SceneSpec& s) { s.controller = nullptr; }),
            "scene spec: controller: a scene needs a controller (a registered one's factory, or a program's own)");
  // A source names the file and places the path at its line, or its parent's.
  SceneSpec s = spec_of_text(ctl);
  auto src = std::make_shared<SpecSource>();
  src->file = "mine.yaml";
  src->marks["agents"] = {3, 9};
  src->marks["targets.region"] = {7, 3};
  s.source = src;
  s.agent.radius = -2;
  EXPECT_EQ(compile_error(s), "mine.yaml:3:9: agents.radius: must be > 0, got -2");
  s.agent.radius = 0.5;
  s.target_placement.region = {{0, 0}, {500, 10}};
  EXPECT_EQ(compile_error(s), "mine.yaml:7:3: targets.region: the region must lie inside the arena [0, 200] x [0, 150]");
  src->overridden.insert("targets.region");
  EXPECT_EQ(compile_error(s), "--set: targets.region: the region must lie inside the arena [0, 200] x [0, 150]");
}
