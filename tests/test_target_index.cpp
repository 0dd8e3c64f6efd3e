// The targets' grid (internal/target_index.hpp): AGENT's Seq decision and
// Eq. 4 and GRN's nearest target over many targets, exactly as the scan of
// every target (issue 14). Each test compares the grid against the scan by
// moving the threshold at which the grid is built.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "entrap/agent.hpp"
#include "entrap/grn.hpp"
#include "entrap/random.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "internal/target_index.hpp"
#include "invariants.hpp"

using namespace entrap;
using entrap::test::final_hash;

namespace {

// Sets the threshold for the scope (1: always the grid; huge: never).
struct Threshold {
  int before;
  explicit Threshold(int t) : before(target_index::threshold().load()) { target_index::threshold() = t; }
  ~Threshold() { target_index::threshold() = before; }
};
constexpr int always = 1, never = 1 << 30;
// The Seq decision's disc search: always, never, or as measured best.
struct DiscMost {
  double before;
  explicit DiscMost(double m) : before(target_index::disc_most().load()) { target_index::disc_most() = m; }
  ~DiscMost() { target_index::disc_most() = before; }
};
constexpr std::array disc_settings{0.0, 32.0, std::numeric_limits<double>::infinity()};

// Target clouds made to break a grid: uniform, clustered (many targets on
// a few points: exact ties), on one vertical line (no extent in x), all on
// one point, spread over 5 km with a few far outliers, and on the points of
// a 10 m lattice (equal distances from lattice points, across cells).
std::vector<TargetView> cloud(int kind, int nt, Rng& rng) {
  std::vector<TargetView> t;
  for (int i = 0; i < nt; ++i) {
    Vec2 p;
    switch (kind) {
      case 0: p = {rng.uniform(0, 400), rng.uniform(0, 400)}; break;
      case 1: p = std::array<Vec2, 3>{Vec2{100, 100}, Vec2{100.5, 300}, Vec2{300, 200}}[static_cast<int>(rng.uniform(0, 3))]; break;
      case 2: p = {200, rng.uniform(0, 400)}; break;
      case 3: p = {123.25, 321.5}; break;
      case 5: p = {10.0 * std::floor(rng.uniform(0, 6)), 10.0 * std::floor(rng.uniform(0, 6))}; break;
      default: p = i % 17 == 0 ? Vec2{rng.uniform(-5000, 5000), rng.uniform(-5000, 5000)} : Vec2{rng.uniform(0, 400), rng.uniform(0, 400)};
    }
    t.push_back({i, p, {}, std::floor(rng.uniform(0, 3)), static_cast<std::int32_t>(rng.uniform(0, 4)),
                 static_cast<std::int32_t>(rng.uniform(0, 4))});
  }
  return t;
}

// A point near the cloud: anywhere, on a target, on a point of the 5 m
// lattice, or far outside.
Vec2 probe(const std::vector<TargetView>& t, Rng& rng) {
  const double u = rng.uniform(0, 1);
  if (u > 0.7) return {5.0 * std::floor(rng.uniform(0, 12)), 5.0 * std::floor(rng.uniform(0, 12))};
  if (u < 0.2) return t[static_cast<size_t>(rng.uniform(0, static_cast<double>(t.size())))].position;
  if (u < 0.3) return {rng.uniform(-3000, 3000), rng.uniform(-3000, 3000)};
  return {rng.uniform(-20, 420), rng.uniform(-20, 420)};
}

std::vector<double> grid_of(const std::vector<TargetView>& t) {
  const int nt = static_cast<int>(t.size());
  std::vector<double> region(target_index::size(nt, 0, 0));
  target_index::build(
      nt, 0, 0, [&](int i) { return t[i].position; }, [](int, int) { return 0.0; }, [](int, int) { return 0.0; }, region);
  return region;
}

// A controller's step values for `targets` without the grid and with it.
std::pair<std::vector<double>, std::vector<double>> step_values_both_ways(const Controller& ctl, const Scene& scene,
                                                                          const std::vector<TargetView>& targets) {
  const int nt = static_cast<int>(targets.size());
  std::pair<std::vector<double>, std::vector<double>> v;
  {
    const Threshold off(never);
    v.first.assign(ctl.step_values_size(nt), 0.0);
    ctl.prepare_step(scene, targets, v.first);
  }
  const Threshold on(always);
  v.second.assign(ctl.step_values_size(nt), 0.0);
  ctl.prepare_step(scene, targets, v.second);
  return v;
}

}  // namespace

TEST(TargetIndex, CellBoundsHoldForEveryTarget) {
  const Threshold on(always);
  Rng rng(41);
  for (int trial = 0; trial < 200; ++trial) {
    const int nt = std::array{1, 2, 7, 50, 333}[trial % 5];
    const auto t = cloud(trial % 6, nt, rng);
    const auto region = grid_of(t);
    const target_index::Grid g = target_index::view(region.data(), nt, 0);
    ASSERT_TRUE(g);
    for (int q = 0; q < 10; ++q) {
      const Vec2 p = probe(t, rng);
      // Each target's squared distance is at least its cell's bound.
      for (int c = 0; c < g.G * g.G; ++c)
        for (int k = g.first(c); k < g.last(c); ++k) {
          const Vec2 d = t[g.index(k)].position - p;
          ASSERT_GE(d.x * d.x + d.y * d.y, g.gap2(c, p)) << "trial " << trial;
        }
    }
  }
}

TEST(TargetIndex, SquareKeyBoundsEveryTargetWithinTheRadius) {
  // The Seq disc's shrinking: the smallest key of the cells that the
  // square around p meets is at most the key of every target closer than
  // r, for every cloud, radii small and large against the cells, and
  // probes on and off the targets.
  const Threshold on(always);
  Rng rng(47);
  int close = 0, sides = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int nt = std::array{1, 2, 7, 50, 333, 4000}[(trial / 6) % 6];  // (4,000: a grid of 15 cells a side, three levels)
    const auto t = cloud(trial % 6, nt, rng);
    std::vector<double> key(nt);
    for (double& k : key) k = rng.uniform(-50.0, 50.0);
    std::vector<double> region(target_index::size(nt, 0, 0));
    target_index::build(
        nt, 0, 0, [&](int i) { return t[i].position; }, [&](int i, int) { return key[i]; }, [](int, int) { return 0.0; }, region);
    const target_index::Grid g = target_index::view(region.data(), nt, 0);
    ASSERT_TRUE(g);
    for (int q = 0; q < 10; ++q) {
      const Vec2 p = q % 3 == 0 ? t[q % nt].position : probe(t, rng);
      const double r = std::array{0.0, 1e-6, 3.0, 40.0, 400.0}[q % 5] + (q % 2 ? g.w : 0.0);
      const double bound = g.square_key(p, r);
      // (The levels' blocks give the cells' own minimum, cell by cell over
      // the square of half side m; also for a negative radius, whose
      // square's columns or rows may come out reversed.)
      auto cells_min = [&](double radius) {
        const double m = target_index::square_reach(radius, g.w, g.x0, g.y0, p);
        double k = std::numeric_limits<double>::infinity();
        for (int y = g.row(p.y - m); y <= g.row(p.y + m); ++y)
          for (int x = g.column(p.x - m); x <= g.column(p.x + m); ++x) k = std::min(k, g.cell_key(y * g.G + x));
        sides = std::max(sides, g.column(p.x + m) - g.column(p.x - m) + 1);
        return k;
      };
      ASSERT_EQ(bound, cells_min(r)) << "trial " << trial << " probe " << q;
      ASSERT_EQ(g.square_key(p, -3.0 * g.w), cells_min(-3.0 * g.w)) << "trial " << trial << " probe " << q;
      for (int i = 0; i < nt; ++i) {
        const double dx = t[i].position.x - p.x, dy = t[i].position.y - p.y;
        if (!(dx * dx + dy * dy < r * r)) continue;
        ++close;
        ASSERT_LE(bound, key[i]) << "trial " << trial << " probe " << q << " target " << i;
      }
    }
  }
  EXPECT_GT(close, 1000);  // (the test meets many targets within the radius)
  EXPECT_GE(sides, 8);     // (and squares of several cells a side: the third level)
}

TEST(TargetIndex, TheRunsHoldEveryTargetWithinTheRadius) {
  // Eq. 4's run grid: the runs around a point hold every target closer
  // than the radius (the scan's test), for every cloud, on and off the
  // lattice's points, with radii small and large against the extent.
  const Threshold on(always);
  Rng rng(43);
  int close = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int nt = std::array{1, 2, 7, 50, 333}[trial % 5];
    const auto t = cloud(trial % 6, nt, rng);
    const double r = std::array{0.5, 5.0, 20.0, 150.0}[(trial / 6) % 4], r2 = r * r;
    std::vector<double> region(target_index::run_size(nt));
    target_index::run_build(nt, r, [&](int i) { return t[i].position; }, region);
    const target_index::RunGrid g = target_index::run_view(region.data(), nt);
    ASSERT_TRUE(g);
    // At most four cells per target (and 16), each at least r wide.
    ASSERT_LE(static_cast<std::size_t>(g.nx) * g.ny, target_index::run_cells(nt));
    ASSERT_GE(g.w, r);
    for (int q = 0; q < 20; ++q) {
      const Vec2 p = probe(t, rng);
      std::vector<int> found;
      int rows = 0;
      g.runs(p, r, [&](int b, int e) {
        ++rows;
        ASSERT_LE(b, e);
        for (int k = b; k < e; ++k) {
          const int i = static_cast<int>(g.index[k]);
          ASSERT_EQ(g.x[k], t[i].position.x);
          ASSERT_EQ(g.y[k], t[i].position.y);
          const double dx = g.x[k] - p.x, dy = g.y[k] - p.y;
          if (dx * dx + dy * dy < r2) found.push_back(i);
        }
      });
      ASSERT_LE(rows, 4);
      std::sort(found.begin(), found.end());
      std::vector<int> all;
      for (int i = 0; i < nt; ++i) {
        const double dx = t[i].position.x - p.x, dy = t[i].position.y - p.y;
        if (dx * dx + dy * dy < r2) all.push_back(i);
      }
      ASSERT_EQ(found, all) << "trial " << trial << " probe " << q;
      close += static_cast<int>(all.size());
    }
  }
  EXPECT_GT(close, 10000);
  // With per-target values: each in its target's place of the cell order;
  // and queries of radii many cells wide (the Seq decision's disc) hold
  // every target within them too.
  for (int trial = 0; trial < 120; ++trial) {
    const int nt = std::array{50, 333, 1000}[trial % 3];
    const auto t = cloud(trial % 6, nt, rng);
    std::vector<double> region(target_index::run_size(nt, 2));
    target_index::run_build(
        nt, 20.0, [&](int i) { return t[i].position; }, 2, [&](int j, int i) { return 10.0 * i + j; }, region);
    const target_index::RunGrid g = target_index::run_view(region.data(), nt, 2);
    ASSERT_TRUE(g);
    for (int k = 0; k < nt; ++k) {
      ASSERT_EQ(g.copy[k], 10.0 * g.index[k]);
      ASSERT_EQ(g.copy[g.stride + k], 10.0 * g.index[k] + 1.0);
    }
    for (int q = 0; q < 20; ++q) {
      const Vec2 p = probe(t, rng);
      const double r = std::array{3.0, 10.0, 40.0}[q % 3] * g.w, r2 = r * r;
      std::vector<int> found, all;
      g.runs(p, r, [&](int b, int e) {
        for (int k = b; k < e; ++k) {
          const double dx = g.x[k] - p.x, dy = g.y[k] - p.y;
          if (dx * dx + dy * dy < r2) found.push_back(static_cast<int>(g.index[k]));
        }
      });
      for (int i = 0; i < nt; ++i) {
        const double dx = t[i].position.x - p.x, dy = t[i].position.y - p.y;
        if (dx * dx + dy * dy < r2) all.push_back(i);
      }
      std::sort(found.begin(), found.end());
      ASSERT_EQ(found, all) << "trial " << trial << " probe " << q;
    }
  }
  // A value that is not finite: no grid.
  {
    const auto t = cloud(0, 60, rng);
    std::vector<double> region(target_index::run_size(60, 1));
    target_index::run_build(
        60, 20.0, [&](int i) { return t[i].position; }, 1, [](int, int i) { return i == 7 ? std::nan("") : 1.0; }, region);
    EXPECT_FALSE(target_index::run_view(region.data(), 60, 1));
  }
  // No grid for a radius that is not positive, nor for an extent past the
  // doubles (the scan then).
  auto t = cloud(0, 60, rng);
  std::vector<double> region(target_index::run_size(60));
  target_index::run_build(60, 0.0, [&](int i) { return t[i].position; }, region);
  EXPECT_FALSE(target_index::run_view(region.data(), 60));
  t[0].position = {-1e308, 0.0};
  t[1].position = {1e308, 0.0};
  target_index::run_build(60, 20.0, [&](int i) { return t[i].position; }, region);
  EXPECT_FALSE(target_index::run_view(region.data(), 60));
  EXPECT_FALSE(target_index::view(grid_of(t).data(), 60, 0));
}

TEST(TargetIndex, RingsBoundEveryFartherTarget) {
  // The distance bound of ring r holds for every target in that ring or beyond.
  const Threshold on(always);
  Rng rng(43);
  for (int trial = 0; trial < 200; ++trial) {
    const int nt = std::array{10, 50, 333}[trial % 3];
    const auto t = cloud(trial % 6, nt, rng);
    const auto region = grid_of(t);
    const target_index::Grid g = target_index::view(region.data(), nt, 0);
    for (int q = 0; q < 10; ++q) {
      const Vec2 p = probe(t, rng);
      const int cx = g.column(p.x), cy = g.row(p.y);
      for (int i = 0; i < nt; ++i) {
        const int ring = std::max(std::abs(g.column(t[i].position.x) - cx), std::abs(g.row(t[i].position.y) - cy));
        for (int r = 0; r <= ring; ++r) ASSERT_LE(g.ring_gap(p, cx, cy, r), norm(t[i].position - p)) << trial << " " << i << " " << r;
      }
      // The rings together visit every cell once.
      std::vector<int> seen(static_cast<size_t>(g.G) * g.G, 0);
      for (int r = 0; r < 2 * g.G; ++r) g.ring(cx, cy, r, [&](int c) { ++seen[c]; });
      ASSERT_EQ(std::count(seen.begin(), seen.end(), 1), g.G * g.G);
    }
  }
}

TEST(TargetIndex, AgentCommandsEqualTheScan) {
  // Every command (velocity bits and target) of AGENT with the grid equals
  // the scan's: both count modes, hysteresis, priorities, a zero or
  // negative distance weight, negative count weights, and clouds with ties.
  const LoadedScenario loaded = load_scenario("scene1-obstacles");
  const Scene& scene = *loaded.scene;
  Rng rng(47);
  int decisions = 0, moved = 0;
  for (int variant = 0; variant < 24; ++variant) {
    // (Each variant with the disc search never, as measured best, always.)
    const DiscMost disc(disc_settings[variant / 8]);
    AgentParams P;
    const int v = variant % 8;
    P.count_mode = v % 2 ? CountMode::committed : CountMode::radius;
    P.hysteresis = v == 2 ? 15.0 : 0.0;
    P.w_priority = v == 3 ? 7.0 : 0.0;
    P.w_distance = v == 4 ? 0.0 : v == 5 ? -1.0 : 1.0;
    P.w_count = v == 6 ? -20.0 : 20.0;
    P.r_trep = v == 7 ? 150.0 : P.r_trep;
    const AgentController ctl{P};
    for (int trial = 0; trial < 40; ++trial) {
      const int nt = std::array{49, 64, 101, 500}[trial % 4];
      const auto targets = cloud(trial % 6, nt, rng);
      const auto [scan_values, grid_values] = step_values_both_ways(ctl, scene, targets);
      ASSERT_GT(grid_values.size(), scan_values.size());
      for (int q = 0; q < 40; ++q) {
        const Vec2 p = probe(targets, rng);
        const int current = static_cast<int>(rng.uniform(-1, nt));
        const Observation a{0, p, {0, 0}, current, {}, targets, &scene, {}, scan_values};
        const Observation b{0, p, {0, 0}, current, {}, targets, &scene, {}, grid_values};
        const Command ca = ctl.command(a, {}), cb = ctl.command(b, {});
        ASSERT_EQ(ca.target, cb.target) << "variant " << variant << " trial " << trial;
        ASSERT_EQ(std::memcmp(&ca.velocity, &cb.velocity, sizeof(Vec2)), 0) << "variant " << variant << " trial " << trial;
        ASSERT_EQ(ca.target, seq_decision(P, a));
        decisions += ca.target >= 0;
        moved += ca.velocity.x != 0.0 || ca.velocity.y != 0.0;
      }
    }
  }
  EXPECT_GT(decisions, 30000);
  EXPECT_GT(moved, 30000);
}

TEST(TargetIndex, GrnNearestEqualsTheScan) {
  const LoadedScenario loaded = load_scenario("scene1-obstacles", {"controller.name=grn"});
  const Scene& scene = *loaded.scene;
  const Controller& ctl = *scene.controller;
  Rng rng(53);
  for (int trial = 0; trial < 30; ++trial) {
    const int nt = std::array{9, 20, 33}[trial % 3];
    const auto targets = cloud(trial % 6, nt, rng);
    const auto [scan_values, grid_values] = step_values_both_ways(ctl, scene, targets);
    std::vector<double> memory(ctl.memory_per_agent(), 0.25), next(ctl.memory_per_agent());
    for (int q = 0; q < 100; ++q) {
      const Vec2 p = probe(targets, rng);
      const Observation a{0, p, {1, 0}, -1, {}, targets, &scene, memory, scan_values};
      const Observation b{0, p, {1, 0}, -1, {}, targets, &scene, memory, grid_values};
      const Command ca = ctl.command(a, next), cb = ctl.command(b, next);
      // The nearest target, lowest id of equally near ones.
      int nearest = 0;
      for (int i = 1; i < nt; ++i)
        if (norm2(targets[i].position - p) < norm2(targets[nearest].position - p)) nearest = i;
      ASSERT_EQ(cb.target, nearest) << trial;
      ASSERT_EQ(ca.target, cb.target);
      ASSERT_EQ(std::memcmp(&ca.velocity, &cb.velocity, sizeof(Vec2)), 0);
    }
  }
}

TEST(TargetIndex, WholeRunsWithManyTargetsAreTheScansBitForBit) {
  // 100 Levy targets and 400 agents (AGENT in both count modes, with local
  // sensing, and GRN with 20 targets): the same state hash with the grid as
  // with the scan, at 1 and 2 threads.
  const std::vector<std::vector<std::string>> cases = {
      {"targets.count=100", "agents.count=400", "arena.width=1000", "arena.height=1000", "agents.region.max=[900, 900]",
       "targets.region.max=[960, 960]"},
      {"targets.count=100", "agents.count=400", "arena.width=1000", "arena.height=1000", "agents.region.max=[900, 900]",
       "targets.region.max=[960, 960]", "controller.agent.decision.count_mode=committed"},
      {"targets.count=100", "agents.count=400", "arena.width=1000", "arena.height=1000", "agents.region.max=[900, 900]",
       "targets.region.max=[960, 960]", "sensing.target_range=150"},
      // (All 100 targets within 20 m of one point: ties and one crowded cell.)
      {"targets.count=100", "agents.count=400", "arena.width=1000", "arena.height=1000", "agents.region.max=[900, 900]",
       "targets.region={min: [480, 480], max: [500, 500]}"},
      {"targets.count=20", "agents.count=200", "arena.width=1000", "arena.height=1000", "agents.region.max=[900, 900]",
       "targets.region.max=[960, 960]", "controller.name=grn"},
  };
  for (const auto& sets : cases) {
    const LoadedScenario l = load_scenario("open-arena", sets);
    std::uint64_t scan = 0;
    {
      const Threshold off(never);
      scan = final_hash(l.scene, 3, 150);
    }
    const Threshold on(always);
    EXPECT_EQ(final_hash(l.scene, 3, 150, {2, NeighbourSearch::grid}), scan) << sets.back();
    // (The Seq decision's disc search as measured best, never, always.)
    for (const double most : disc_settings) {
      const DiscMost disc(most);
      EXPECT_EQ(final_hash(l.scene, 3, 150, {1, NeighbourSearch::grid}), scan) << sets.back() << " disc " << most;
    }
    EXPECT_NE(final_hash(l.scene, 4, 150), scan);
  }
}
