#include "entrap/grn.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <numbers>

#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"

using namespace entrap;

namespace {

Scene open_scene(double w = 400, double h = 400) {
  Scene s;
  s.arena = {w, h};
  s.finalize();
  return s;
}

ImplicitFunction pattern(const GrnParams& P, const Scene& scene, const std::vector<TargetView>& targets) {
  ImplicitFunction f;
  EXPECT_TRUE(f.fit(grn_feature_points(P, scene, targets)));
  return f;
}

// Radius at which s changes sign along the ray from c at angle th (bisection
// between r_in, where s > 0, and r_out, where s < 0).
double crossing(const ImplicitFunction& f, Vec2 c, double th, double r_in, double r_out) {
  const Vec2 d{std::cos(th), std::sin(th)};
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (r_in + r_out);
    (f.value(c + d * mid) > 0 ? r_in : r_out) = mid;
  }
  return 0.5 * (r_in + r_out);
}

}  // namespace

TEST(ImplicitFunction, InterpolatesEveryFeaturePoint) {
  const GrnParams P;
  const Scene scene = open_scene();
  const std::vector<TargetView> targets = {{0, {150, 200}, {}, 0, 0, 0}, {1, {260, 180}, {}, 0, 0, 0}};
  const auto pts = grn_feature_points(P, scene, targets);
  ImplicitFunction f;
  ASSERT_TRUE(f.fit(pts));
  int targets_seen = 0, boundary_seen = 0;
  for (const auto& q : pts) {
    EXPECT_NEAR(f.value(q.c), q.h, 1e-8);
    targets_seen += q.h == 1.0;
    boundary_seen += q.h == 0.0;
  }
  EXPECT_GE(targets_seen, 2);
  EXPECT_GE(boundary_seen, 2 * P.n_boundary);
}

TEST(GrnPattern, IsolatedTargetGivesAClosedCurveAtTheEntrappingRadius) {
  const GrnParams P;  // R_entrap 20
  const Scene scene = open_scene();
  const Vec2 c{200, 200};
  const auto f = pattern(P, scene, {{0, c, {}, 0, 0, 0}});
  // Closed: on every one of 360 rays, s > 0 inside and < 0 outside, with one
  // crossing within 3 % of R_entrap.
  for (int k = 0; k < 360; ++k) {
    const double th = 2 * std::numbers::pi * k / 360;
    const Vec2 d{std::cos(th), std::sin(th)};
    ASSERT_GT(f.value(c + d * (0.5 * P.R_entrap)), 0.0) << k;
    ASSERT_LT(f.value(c + d * (1.5 * P.R_entrap)), 0.0) << k;
    EXPECT_NEAR(crossing(f, c, th, 0.5 * P.R_entrap, 1.5 * P.R_entrap), P.R_entrap, 0.03 * P.R_entrap) << k;
  }
}

TEST(GrnPattern, GradientOfSSquaredPointsAwayFromTheCurveOnBothSides) {
  const GrnParams P;
  const Scene scene = open_scene();
  const Vec2 c{200, 200};
  const auto f = pattern(P, scene, {{0, c, {}, 0, 0, 0}});
  for (int k = 0; k < 72; ++k) {
    const double th = 2 * std::numbers::pi * k / 72;
    const Vec2 d{std::cos(th), std::sin(th)};
    for (const double r : {0.6, 0.8, 1.2, 1.5}) {
      Vec2 g;
      const double s = f.value_and_gradient(c + d * (r * P.R_entrap), g);
      const double z_radial = dot(g * (2 * s), d);
      // grad(s^2) points inward inside the curve and outward outside it.
      if (r < 1.0) {
        EXPECT_LT(z_radial, 0.0) << k << " r " << r;
      } else {
        EXPECT_GT(z_radial, 0.0) << k << " r " << r;
      }
    }
  }
}

TEST(GrnPattern, ObstacleBendsTheCurveAway) {
  const GrnParams P;
  const LoadedScenario l = parse_scenario("obstacles: [{circle: {center: [145, 125], radius: 10}}]\n", "o.yaml");
  const Vec2 c{125, 125};
  const auto f = pattern(P, *l.scene, {{0, c, {}, 0, 0, 0}});
  // Without the obstacle the curve would cross it (20 m from the target);
  // with it, the function is negative throughout the obstacle.
  for (double x = 136; x <= 154; x += 1)
    for (double y = 116; y <= 134; y += 1)
      if (inside(l.scene->obstacles[0], {x, y})) {
        EXPECT_LT(f.value({x, y}), 0.0) << x << "," << y;
      }
  // Toward the obstacle the curve lies before it; away from it, near R_entrap.
  EXPECT_LT(crossing(f, c, 0.0, 1.0, 10.0), 10.0);
  EXPECT_NEAR(crossing(f, c, std::numbers::pi, 10.0, 30.0), P.R_entrap, 0.1 * P.R_entrap);
}

TEST(GrnPattern, CloseTargetsShareOneCurveFarTargetsGetTwo) {
  const GrnParams P;  // group_distance 60
  const Scene scene = open_scene();
  const auto close = pattern(P, scene, {{0, {170, 200}, {}, 0, 0, 0}, {1, {215, 200}, {}, 0, 0, 0}});
  EXPECT_GT(close.value({192.5, 200}), 0.0);  // between them: inside the one curve
  const auto far = pattern(P, scene, {{0, {100, 200}, {}, 0, 0, 0}, {1, {300, 200}, {}, 0, 0, 0}});
  EXPECT_LT(far.value({200, 200}), 0.0);  // between them: outside both curves
  EXPECT_GT(far.value({100, 200}), 0.0);
  EXPECT_GT(far.value({300, 200}), 0.0);
}

namespace {

struct RingStats {
  double mean_distance;
  int sectors;
  int within;
};

RingStats ring(const State& s, Vec2 c) {
  RingStats r{0, 0, 0};
  bool occupied[6] = {};
  for (int i = 0; i < s.agent_count(); ++i) {
    const Vec2 d = s.position_of(i) - c;
    const double dist = norm(d);
    if (dist >= 32.0) continue;
    ++r.within;
    r.mean_distance += dist;
    double a = std::atan2(d.y, d.x);
    if (a < 0) a += 2 * std::numbers::pi;
    occupied[std::min(5, static_cast<int>(a / (std::numbers::pi / 3)))] = true;
  }
  if (r.within) r.mean_distance /= r.within;
  for (const bool o : occupied) r.sectors += o;
  return r;
}

const char* grn_base =
    "arena: {width: 250, height: 250}\n"
    "agents: {count: 12, region: {min: [10, 10], max: [90, 90]}, min_spacing: 6, a_max: 8}\n"
    "";

}  // namespace

TEST(GrnBehaviour, TwelveAgentsSettleOnTheCurveAroundAStaticTarget) {
  // Over 10 seeds: after 300 steps every agent is within 32 m, their mean
  // distance is within 10 % of R_entrap (20 m), and all 6 sectors are occupied.
  // Twelve agents on one 20 m ring are 10.5 m apart, so the neighbour range
  // d_n is 10 m here (the default, 25 m, is tuned for 6 agents per target).
  const auto scene = parse_scenario(std::string(grn_base) +
                                        "targets: {positions: [[150, 150]], motion: stationary}\n"
                                        "controller: {name: grn, grn: {dynamics: {d_n: 10}}}\n",
                                    "g.yaml")
                         .scene;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation sim(scene, seed);
    sim.run(300);
    const RingStats r = ring(sim.state(), {150, 150});
    EXPECT_EQ(r.within, 12) << seed;
    EXPECT_NEAR(r.mean_distance, 20.0, 2.0) << seed;
    EXPECT_EQ(r.sectors, 6) << seed;
  }
}

TEST(GrnBehaviour, TwoFarTargetsGetTwoGroups) {
  const auto scene = parse_scenario(std::string(grn_base) +
                                        "targets: {positions: [[60, 180], [190, 70]], motion: stationary}\n"
                                        "controller: {name: grn}\n",
                                    "g.yaml")
                         .scene;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation sim(scene, seed);
    sim.run(400);
    const RingStats a = ring(sim.state(), {60, 180}), b = ring(sim.state(), {190, 70});
    // Separate groups at both, all agents placed; GRN does not balance the
    // split (docs/reference/grn.md gives the measured counts).
    EXPECT_GE(a.within, 2) << seed;
    EXPECT_GE(b.within, 2) << seed;
    EXPECT_EQ(a.within + b.within, 12) << seed;
  }
}

TEST(GrnBehaviour, ObstacleNextToTheTargetIsNeverEntered) {
  const auto scene = parse_scenario(std::string(grn_base) +
                                        "obstacles: [{circle: {center: [170, 150], radius: 10}}]\n"
                                        "targets: {positions: [[150, 150]], motion: stationary}\n"
                                        "controller: {name: grn}\n",
                                    "g.yaml")
                         .scene;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation sim(scene, seed);
    for (int k = 0; k < 400; ++k) {
      sim.step();
      for (int i = 0; i < sim.state().agent_count(); ++i) ASSERT_TRUE(scene->is_free(sim.state().position(i)));
    }
    EXPECT_EQ(sim.state().contacts, 0) << seed;
    EXPECT_GE(ring(sim.state(), {150, 150}).within, 10) << seed;
  }
}

TEST(GrnInvariants, BuiltinsHoldLimitsAndConstantSpeed) {
  // GRN in constant-speed mode needs a_max >= 2 speed to turn in one step.
  for (const char* name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena"}) {
    const auto scene = load_scenario(name, {"controller.name=grn", "agents.a_max=8"}).scene;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      Simulation sim(scene, seed);
      for (int k = 0; k < 1000; ++k) {
        const std::int64_t contacts = sim.state().contacts;
        sim.step();
        const State& s = sim.state();
        // Exactly 3.6 m/step, but for moves stopped at a wall this step
        // (their velocity is the shorter displacement made).
        std::int64_t slower = 0;
        for (int i = 0; i < s.agent_count(); ++i) {
          const Vec2 p = s.position(i), v = s.velocity(i);
          ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(v.x) && std::isfinite(v.y));
          ASSERT_TRUE(scene->is_free(p)) << name << " seed " << seed << " step " << k;
          ASSERT_LE(norm(v), 3.6 + 1e-9) << name << " seed " << seed << " step " << k;
          slower += std::abs(norm(v) - 3.6) > 1e-9;
        }
        ASSERT_LE(slower, s.contacts - contacts) << name << " seed " << seed << " step " << k;
      }
      EXPECT_EQ(sim.state().numeric_warnings, 0);
    }
  }
}

TEST(GrnInvariants, DeterministicAndGridEqualsAllPairs) {
  const auto scene = load_scenario("scene1-obstacles", {"controller.name=grn", "agents.count=100", "agents.a_max=8",
                                                        "agents.region={min: [5, 5], max: [245, 245]}"})
                         .scene;
  auto run = [&](SimulationOptions o) {
    Simulation sim(scene, 2, o);
    sim.run(200);
    return state_hash(sim.state());
  };
  const auto ref = run({1, NeighbourSearch::all_pairs});
  EXPECT_EQ(run({1, NeighbourSearch::grid}), ref);
  EXPECT_EQ(run({2, NeighbourSearch::grid}), ref);
}

TEST(GrnInvariants, SameTargetsAsAgentOnTheSameSeed) {
  const auto agent = load_scenario("paper-two-targets").scene;
  const auto grn = load_scenario("paper-two-targets", {"controller.name=grn", "agents.a_max=8"}).scene;
  Simulation a(agent, 9), g(grn, 9);
  for (int k = 0; k < 1000; ++k) {
    a.step();
    g.step();
    for (size_t t = 0; t < a.state().targets.size(); ++t) {
      ASSERT_EQ(a.state().targets[t].position, g.state().targets[t].position) << k;
      ASSERT_EQ(a.state().targets[t].velocity, g.state().targets[t].velocity) << k;
    }
  }
}

TEST(GrnParams, ReadAndRejected) {
  const auto l = parse_scenario("controller: {name: grn, grn: {speed: 1.6, pattern: {R_entrap: 18}}}\n", "g.yaml");
  const auto* c = dynamic_cast<const GrnController*>(l.scene->controller.get());
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->params().speed, 1.6);
  EXPECT_EQ(c->params().R_entrap, 18.0);
  EXPECT_EQ(l.resolved["controller"]["grn"]["dynamics"]["c"], 77.8411);
  try {
    parse_scenario("controller: {name: grn, grn: {speed: 5}}\n", "g.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.grn.speed: must not exceed agents.v_limit"), std::string::npos) << e.what();
  }
  try {
    parse_scenario("controller: {name: grn, grn: {dynamics: {cc: 5}}}\n", "g.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.grn.dynamics.cc: unknown key; did you mean 'c'?"), std::string::npos) << e.what();
  }
}
