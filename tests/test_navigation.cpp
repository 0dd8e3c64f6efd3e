// Geodesic navigation (issue 16): path lengths against shortest paths
// worked out by hand, unreachable targets, and the invariants of every
// built-in scene with AGENT's geodesic mode.
#include "entrap/navigation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "entrap/agent.hpp"
#include "entrap/scenario.hpp"
#include "entrap/scene_spec.hpp"
#include "entrap/simulation.hpp"
#include "invariants.hpp"

using namespace entrap;

namespace {

LoadedScenario scene_with(const std::string& obstacles, const std::string& extra = "") {
  return parse_scenario("arena: {width: 100, height: 100}\nobstacles:\n" + obstacles +
                            "agents: {positions: [[5, 5]]}\ntargets: {positions: [[95, 95]], motion: stationary, clearance: 1}\n"
                            "controller: {name: agent, agent: {navigation: geodesic, navigation_clearance: 1}}\n" +
                            extra,
                        "nav.yaml");
}

double length(const std::vector<Vec2>& path) {
  double d = 0;
  for (size_t k = 1; k < path.size(); ++k) d += norm(path[k] - path[k - 1]);
  return d;
}

// The way's length as AGENT sees it (the target's field, the agent's visibility).
double way_length(const Scene& scene, Vec2 from, Vec2 to) {
  const NavigationGraph& g = *agent_navigation(scene);
  std::vector<double> field(g.size());
  g.target_field(scene, to, field);
  std::vector<char> visible;
  g.visible_from(scene, from, visible);
  return g.way(scene, from, to, field, visible).length;
}

}  // namespace

TEST(Navigation, AroundASingleSquare) {
  // Square [40, 60]^2, clearance 1: the nodes sit at (39, 61), (61, 61), ...
  const auto l = scene_with("  - polygon: [[40, 40], [60, 40], [60, 60], [40, 60]]\n");
  ASSERT_TRUE(agent_navigation(*l.scene));
  const NavigationGraph& g = *agent_navigation(*l.scene);
  EXPECT_EQ(g.size(), 4);
  // From (20, 50) to (80, 50): over (39, 61) and (61, 61) (or the mirror below).
  const double expected = 2 * std::hypot(19.0, 11.0) + 22.0;
  EXPECT_NEAR(way_length(*l.scene, {20, 50}, {80, 50}), expected, 1e-9);
  const auto path = g.path(*l.scene, {20, 50}, {80, 50});
  ASSERT_EQ(path.size(), 4u);
  EXPECT_NEAR(length(path), expected, 1e-9);
  EXPECT_NEAR(std::abs(path[1].y - 50.0), 11.0, 1e-9);
  // In sight: the straight line.
  EXPECT_NEAR(way_length(*l.scene, {20, 20}, {80, 20}), 60.0, 1e-12);
  // Every leg of the path is clear.
  for (size_t k = 1; k < path.size(); ++k) EXPECT_TRUE(l.scene->segment_clear(path[k - 1], path[k]));
}

TEST(Navigation, ThroughADoor) {
  // A wall across x in [49, 51] with a door for y in (40, 60).
  const auto l =
      scene_with("  - polygon: [[49, 0], [51, 0], [51, 40], [49, 40]]\n  - polygon: [[49, 60], [51, 60], [51, 100], [49, 100]]\n");
  // From (20, 80) to (80, 80): under the upper wall's corners, nodes (48, 59) and (52, 59).
  EXPECT_NEAR(way_length(*l.scene, {20, 80}, {80, 80}), 2 * std::hypot(28.0, 21.0) + 4.0, 1e-9);
  // From (20, 50) the door is in sight of the target (80, 50).
  EXPECT_NEAR(way_length(*l.scene, {20, 50}, {80, 50}), 60.0, 1e-12);
}

TEST(Navigation, AroundAU) {
  // A cup open downward: base y in [60, 62], x in [30, 70]; arms x in [30, 32] and [68, 70], y in [20, 60].
  const auto l = scene_with(
      "  - polygon: [[30, 60], [70, 60], [70, 62], [30, 62]]\n  - polygon: [[30, 20], [32, 20], [32, 60], [30, 60]]\n"
      "  - polygon: [[68, 20], [70, 20], [70, 60], [68, 60]]\n");
  // From inside the cup (50, 40) to above it (50, 80): down and out under an
  // arm's foot, up its outside, over the base's corner. Left side: nodes
  // (33, 19) [inner foot of the left arm], (29, 19) [outer foot], (29, 63)
  // [the base's upper-left corner]; the right side is the mirror.
  const double expected = std::hypot(17.0, 21.0) + 4.0 + 44.0 + std::hypot(21.0, 17.0);
  EXPECT_NEAR(way_length(*l.scene, {50, 40}, {50, 80}), expected, 1e-9);
  EXPECT_NEAR(length(agent_navigation(*l.scene)->path(*l.scene, {50, 40}, {50, 80})), expected, 1e-9);
}

TEST(Navigation, AClosedRoomIsUnreachableAndNeverChosen) {
  // The target is shut in a box; the agent outside commits to nothing, without NaN.
  const auto l = parse_scenario(
      "arena: {width: 100, height: 100}\nobstacles:\n"
      "  - polygon: [[60, 60], [90, 60], [90, 62], [60, 62]]\n  - polygon: [[60, 88], [90, 88], [90, 90], [60, 90]]\n"
      "  - polygon: [[60, 62], [62, 62], [62, 88], [60, 88]]\n  - polygon: [[88, 62], [90, 62], [90, 88], [88, 88]]\n"
      "agents: {positions: [[10, 10], [20, 10]]}\ntargets: {positions: [[75, 75]], motion: stationary, clearance: 1}\n"
      "controller: {name: agent, agent: {navigation: geodesic, navigation_clearance: 1}}\n",
      "closed.yaml");
  EXPECT_FALSE(std::isfinite(way_length(*l.scene, {10, 10}, {75, 75})));
  EXPECT_TRUE(agent_navigation(*l.scene)->path(*l.scene, {10, 10}, {75, 75}).empty());
  Simulation sim(l.scene, 1);
  for (int k = 0; k < 50; ++k) {
    sim.step();
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(sim.state().target_of(i), -1);
      EXPECT_TRUE(std::isfinite(sim.state().velocity_of(i).x));
    }
  }
  EXPECT_EQ(sim.state().numeric_warnings, 0);
}

TEST(Navigation, TheOpenSceneIsTheDirectMode) {
  // No obstacle: every target in sight, the same bits as the paper's mode.
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Simulation direct(load_scenario("paper-two-targets").scene, seed);
    Simulation geodesic(load_scenario("paper-two-targets", {"controller.agent.navigation=geodesic"}).scene, seed);
    direct.run(400);
    geodesic.run(400);
    EXPECT_EQ(state_hash(direct.state()), state_hash(geodesic.state())) << seed;
  }
}

TEST(Navigation, GeodesicKeepsEveryInvariantOnEveryBuiltin) {
  for (const std::string name :
       {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "maze-serpentine", "maze-rooms", "maze-u-trap"}) {
    const auto l = load_scenario(name, {"controller.agent.navigation=geodesic"});
    for (std::uint64_t seed = 1; seed <= 20; ++seed) EXPECT_EQ(test::first_violation(l.scene, seed, 300, false), "") << name;
  }
  // The E-puck2 arena (metres): a clearance of a few body radii.
  const auto e = load_scenario("epuck-arena", {"controller.agent.navigation=geodesic", "controller.agent.navigation_clearance=0.06"});
  for (std::uint64_t seed = 1; seed <= 20; ++seed) EXPECT_EQ(test::first_violation(e.scene, seed, 300, false), "");
}

TEST(Navigation, ThreadsAndTheNeighbourSearchDoNotChangeTheBits) {
  const auto l =
      load_scenario("maze-serpentine", {"agents.count=600", "agents.min_spacing=2.5", "agents.region={min: [5, 5], max: [295, 68]}"});
  auto hash = [&](SimulationOptions o) { return test::final_hash(l.scene, 4, 100, o); };
  const auto one = hash({1, NeighbourSearch::grid});
  EXPECT_EQ(hash({2, NeighbourSearch::grid}), one);
  EXPECT_EQ(hash({1, NeighbourSearch::all_pairs}), one);
}

TEST(Navigation, SnapshotAndReplayShowThePaths) {
  // `entrap render --paths` draws a path per committed agent; the replay
  // page carries them (with its "paths" toggle) only for geodesic runs.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "entrap_nav_render";
  fs::remove_all(dir);
  for (const std::string nav : {"geodesic", "direct"}) {
    const std::string out = (dir / nav).string();
    ASSERT_EQ(std::system((std::string(ENTRAP_BIN) + " run maze-serpentine --steps 40 --set controller.agent.navigation=" + nav +
                           " --out " + out + " > /dev/null")
                              .c_str()),
              0);
    ASSERT_EQ(std::system((std::string(ENTRAP_BIN) + " render " + out + " --paths > /dev/null").c_str()), 0);
    std::ifstream svg(out + "/snapshot.svg"), page(out + "/replay.html");
    const std::string s((std::istreambuf_iterator<char>(svg)), {}), p((std::istreambuf_iterator<char>(page)), {});
    const auto paths = [&] {
      size_t n = 0;
      for (size_t at = s.find("class=\"path\""); at != std::string::npos; at = s.find("class=\"path\"", at + 1)) ++n;
      return n;
    }();
    if (nav == "geodesic") {
      EXPECT_EQ(paths, 12u) << "every agent committed at step 40";
      EXPECT_NE(p.find("\"paths\":[["), std::string::npos);
    } else {
      EXPECT_EQ(paths, 0u);
      EXPECT_EQ(p.find("\"paths\":[["), std::string::npos);
    }
  }
}

TEST(Navigation, TooManyCornersIsOneClearError) {
  std::string text = "arena: {width: 1000, height: 1000}\nobstacles:\n";
  for (int k = 0; k < 251; ++k)
    text += "  - circle: {center: [" + std::to_string(20 + 60 * (k % 16)) + ", " + std::to_string(20 + 60 * (k / 16)) + "], radius: 2}\n";
  // The default (geodesic) is direct in such a scene, and says so.
  const LoadedScenario many = parse_scenario(text, "many.yaml");
  EXPECT_EQ(many.resolved["controller"]["agent"]["navigation"], "direct");
  try {
    parse_scenario(text + "controller: {agent: {navigation: geodesic}}\n", "many.yaml");
    FAIL() << "accepted 2008 corners";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.agent.navigation: geodesic navigation handles scenes of up to 2000 obstacle corners"),
              std::string::npos)
        << e.what();
  }
}

TEST(Navigation, AControllerMadeInCodeWithoutTheBoundIsOneClearError) {
  // A program that builds AGENT itself for a geodesic scene must pass
  // navigation_corner_bound(scene): without it the first step says so.
  const auto l = load_scenario("maze-u-trap");
  AgentParams P = std::dynamic_pointer_cast<const AgentController>(l.scene->controller)->params();
  SceneSpec spec;
  spec.arena = l.scene->arena;
  for (const auto& o : l.scene->obstacles) spec.obstacles.push_back(o.shape);
  spec.agent_placement = l.scene->agent_placement;
  spec.target_placement = l.scene->target_placement;
  spec.target_motion = l.scene->target_motion;
  spec.controller = std::make_shared<AgentController>(P);  // no bound
  Simulation bad(compile_scene(spec), 1);
  EXPECT_THROW(bad.step(), std::invalid_argument);
  spec.controller = std::make_shared<AgentController>(P, navigation_corner_bound(*l.scene));
  Simulation good(compile_scene(spec), 1);
  EXPECT_NO_THROW(good.run(20));
}
