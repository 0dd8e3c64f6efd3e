#include "entrap/state.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "entrap/random.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "sim/events.hpp"

using namespace entrap;

namespace {
std::string placement_error(const std::string& text, std::uint64_t seed = 1) {
  const LoadedScenario l = parse_scenario(text, "s.yaml");
  try {
    initial_state(*l.scene, seed);
  } catch (const PlacementError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(Placement, RandomAgentsKeepSpacingAndClearance) {
  const LoadedScenario l = load_scenario("scene1-obstacles", {"agents.count=40", "agents.region={min: [0, 0], max: [250, 250]}"});
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const State s = initial_state(*l.scene, seed);
    ASSERT_EQ(s.agent_count(), 40);
    for (int i = 0; i < 40; ++i) {
      EXPECT_GE(l.scene->clearance(s.position(i)), l.scene->agent_placement.clearance);
      for (int j = i + 1; j < 40; ++j) EXPECT_GE(norm(s.position(i) - s.position(j)), l.scene->agent_placement.min_spacing);
      EXPECT_EQ(s.target[i], -1);
      EXPECT_EQ(s.vx[i], 0.0);
    }
    for (const auto& t : s.targets) EXPECT_GE(l.scene->clearance(t.position), l.scene->target_motion.clearance);
  }
  // agents.clearance 0 still keeps every body off the walls and obstacles.
  const LoadedScenario tight = load_scenario("scene1-obstacles", {"agents.count=200", "agents.clearance=0", "agents.min_spacing=1",
                                                                  "agents.region={min: [0, 0], max: [250, 250]}"});
  double closest = 1e9;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const State s = initial_state(*tight.scene, seed);
    for (int i = 0; i < s.agent_count(); ++i) closest = std::min(closest, tight.scene->clearance(s.position(i)));
  }
  EXPECT_GE(closest, tight.scene->agent.radius);
  EXPECT_LT(closest, 2.0);  // (the clearance 0 was used: closer than the default's 2 m)
}

// Random placement is the draws that keep the spacing and the clearance,
// in order: replayed here with every pair tested, whatever cells the
// placement's grid uses (cells of the spacing, and cells enlarged when the
// spacing is small for the region; a region away from the origin).
TEST(Placement, RandomAgentsAreTheDrawsThatKeepTheSpacing) {
  const std::vector<std::vector<std::string>> cases = {
      {"agents.count=900", "agents.min_spacing=5", "agents.region={min: [2, 2], max: [248, 248]}"},       // cells of the spacing, crowded
      {"agents.count=300", "agents.min_spacing=0.05", "agents.region={min: [37, 41], max: [212, 120]}"},  // enlarged cells
      {"agents.count=400", "agents.min_spacing=7", "agents.region={min: [60, 5], max: [245, 245]}"},
      {"agents.count=50", "agents.min_spacing=0", "agents.region={min: [2, 2], max: [248, 248]}"},
  };
  for (const auto& sets : cases)
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const LoadedScenario l = load_scenario("scene1-obstacles", sets);
      const Scene& scene = *l.scene;
      const State s = initial_state(scene, seed);
      const AgentPlacement& pl = scene.agent_placement;
      Rng rng(stream_seed(seed, stream_agent_placement));
      std::vector<Vec2> expected;
      while (static_cast<int>(expected.size()) < scene.agent_count()) {
        const Vec2 p{rng.uniform(pl.region.lo.x, pl.region.hi.x), rng.uniform(pl.region.lo.y, pl.region.hi.y)};
        if (!scene.has_clearance(p, pl.clearance)) continue;
        if (pl.min_spacing > 0.0 &&
            std::any_of(expected.begin(), expected.end(), [&](Vec2 q) { return norm2(q - p) < pl.min_spacing * pl.min_spacing; }))
          continue;
        expected.push_back(p);
      }
      ASSERT_EQ(s.agent_count(), scene.agent_count());
      for (int i = 0; i < s.agent_count(); ++i) ASSERT_EQ(s.position(i), expected[i]) << "agent " << i << ", seed " << seed;
    }
}

TEST(Placement, ExplicitPositionsAreKept) {
  const LoadedScenario l = parse_scenario("agents: {positions: [[10, 10], [20, 30]]}\ntargets: {positions: [[100, 100]]}\n", "s.yaml");
  const State s = initial_state(*l.scene, 9);
  EXPECT_EQ(s.position(1), (Vec2{20, 30}));
  EXPECT_EQ(s.targets[0].position, (Vec2{100, 100}));
}

TEST(Placement, Errors) {
  EXPECT_EQ(placement_error("agents: {count: 5000, min_spacing: 6}\n"),
            "agents.count: 5000 agents do not fit in the placement region: at min_spacing 6 m it holds about 1209 "
            "(allowed: fewer agents, a larger region or a smaller min_spacing)");
  EXPECT_EQ(placement_error("obstacles: [{circle: {center: [50, 50], radius: 10}}]\nagents: {positions: [[10, 10], [50, 55]]}\n"),
            "agents.positions[1]: point (50, 55) is inside an obstacle");
  // On a boundary: every move from there would touch it.
  EXPECT_EQ(
      placement_error("obstacles: [{polygon: [[40, 40], [60, 40], [60, 60], [40, 60]]}]\nagents: {positions: [[10, 10], [40, 50]]}\n"),
      "agents.positions[1]: point (40, 50) is on an obstacle's boundary (allowed: a point off it, in free space)");
  EXPECT_EQ(placement_error("agents: {positions: [[10, 10], [10.5, 10]]}\n"),
            "agents.positions[1]: agent overlaps an earlier agent (bodies of radius 0.5 m)");
  // The whole body in free space: a centre closer than agents.radius to a
  // wall or an obstacle is refused; exactly a radius away is allowed.
  EXPECT_EQ(placement_error("agents: {positions: [[0.2, 10], [10, 10]]}\n"),
            "agents.positions[0]: the body at (0.2, 10) overlaps a wall or an obstacle (allowed: its centre at least agents.radius, "
            "0.5 m, from every wall and obstacle)");
  EXPECT_EQ(
      placement_error("obstacles: [{circle: {center: [50, 50], radius: 10}}]\nagents: {positions: [[10, 10], [50, 60.3]]}\n").substr(0, 48),
      "agents.positions[1]: the body at (50, 60.3) over");
  EXPECT_EQ(placement_error("agents: {positions: [[0.5, 10], [10, 10]], radius: 0.5}\n"), "no error");
  EXPECT_EQ(placement_error("agents: {positions: [[10, 10], [300, 10]]}\n"), "agents.positions[1]: point (300, 10) is outside the arena");
  EXPECT_EQ(placement_error("targets: {positions: [[2, 2]]}\n"),
            "targets.positions[0]: target must be in the arena and at least 5 m (targets.clearance) from every wall and obstacle");
  EXPECT_EQ(placement_error("targets: {positions: [[260, 100]]}\n").substr(0, 42), "targets.positions[0]: target must be in th");
  // The region is free, but nothing in it is far enough from the big circle.
  EXPECT_NE(placement_error("obstacles: [{circle: {center: [125, 125], radius: 120}}]\n"
                            "agents: {count: 1, region: {min: [0, 0], max: [5, 5]}, clearance: 0}\n"
                            "targets: {region: {min: [100, 100], max: [150, 150]}}\n")
                .find("targets.region: no point of the region"),
            std::string::npos);
}

TEST(LevyTarget, StaysInFreeSpaceAtItsSpeed) {
  const LoadedScenario l = load_scenario("scene2-passages");
  const Scene& scene = *l.scene;
  State s = initial_state(scene, 3);
  TargetState t = s.targets[0];
  int moved = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vec2 before = t.position;
    move_target(scene, t);
    ASSERT_TRUE(scene.arena.contains(t.position));
    ASSERT_GE(scene.clearance(t.position), scene.target_motion.clearance - 1e-9) << k;
    const double step = norm(t.position - before);
    ASSERT_LE(step, scene.target_motion.speed + 1e-9);
    moved += step > 0;
  }
  EXPECT_GT(moved, 19000);  // blocked steps are rare
}

TEST(LevyTarget, TrajectoryDoesNotDependOnAgentsOrController) {
  // Same seed, very different swarms and controller settings: same targets.
  const LoadedScenario a = load_scenario("paper-two-targets");
  const LoadedScenario b = load_scenario(
      "paper-two-targets", {"agents.count=40", "controller.agent.r_arep=5", "controller.agent.decision.count_mode=committed"});
  Simulation sa(a.scene, 11), sb(b.scene, 11);
  for (int k = 0; k < 300; ++k) {
    sa.step();
    sb.step();
    for (size_t j = 0; j < sa.state().targets.size(); ++j) ASSERT_EQ(sa.state().targets[j].position, sb.state().targets[j].position) << k;
  }
}

TEST(ObstacleIndex, ListsEveryObstacleWithinReach) {
  // Random circles and squares; every obstacle within the reach of a point
  // must be among the index's candidates for that point, in increasing order.
  // (preset paper: its wide obstacle reach gives long candidate lists.)
  std::string yaml = "preset: paper\narena: {width: 500, height: 300}\nobstacles:\n";
  Rng rng(5);
  for (int k = 0; k < 80; ++k) {
    const double x = rng.uniform(20, 480), y = rng.uniform(20, 280);
    yaml += k % 2 ? "  - circle: {center: [" + std::to_string(x) + ", " + std::to_string(y) + "], radius: 4}\n"
                  : "  - polygon: [[" + std::to_string(x) + ", " + std::to_string(y) + "], [" + std::to_string(x + 9) + ", " +
                        std::to_string(y) + "], [" + std::to_string(x) + ", " + std::to_string(y + 7) + "]]\n";
  }
  const LoadedScenario l = parse_scenario(yaml, "index.yaml");
  const Scene& scene = *l.scene;
  const double reach = scene.obstacle_index.reach();
  ASSERT_GT(reach, 40.0);
  ASSERT_EQ(scene.obstacle_index.size(), scene.obstacles.size());
  for (int q = 0; q < 4000; ++q) {
    const Vec2 p{rng.uniform(0, 500), rng.uniform(0, 300)};
    const auto near = scene.obstacle_index.near(p);
    ASSERT_TRUE(std::is_sorted(near.begin(), near.end()));
    for (size_t k = 0; k < scene.obstacles.size(); ++k) {
      if (closest_boundary_point(scene.obstacles[k], p).distance < reach) {
        ASSERT_TRUE(std::binary_search(near.begin(), near.end(), static_cast<std::int32_t>(k))) << k;
      }
    }
    // The index-based tests agree with the exact linear ones.
    ASSERT_EQ(scene.has_clearance(p, 5.0), scene.arena.contains(p) && scene.clearance(p) >= 5.0);
    bool free = scene.arena.contains(p);
    for (const auto& o : scene.obstacles) free = free && !inside(o, p);
    ASSERT_EQ(scene.is_free(p), free);
  }
}

TEST(StateHash, ChangesWithAnyBit) {
  const LoadedScenario l = load_scenario("paper-two-targets");
  State s = initial_state(*l.scene, 1);
  const auto h = state_hash(s);
  s.vx[3] = 1e-300;
  EXPECT_NE(state_hash(s), h);
}
