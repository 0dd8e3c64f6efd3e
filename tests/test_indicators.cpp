#include "entrap/indicators.hpp"

#include <gtest/gtest.h>
#include <bit>
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "entrap/random.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "internal/sector_table.hpp"

using namespace entrap;

namespace {

// A state with agents at `pos` (velocities `vel`, committed targets `tgt`)
// and targets at `targets`.
State make_state(std::int64_t step, const std::vector<Vec2>& pos, const std::vector<Vec2>& targets, const std::vector<Vec2>& vel = {},
                 const std::vector<int>& tgt = {}) {
  State s;
  s.step = step;
  for (size_t i = 0; i < pos.size(); ++i) {
    s.x.push_back(pos[i].x);
    s.y.push_back(pos[i].y);
    s.vx.push_back(vel.empty() ? 0.0 : vel[i].x);
    s.vy.push_back(vel.empty() ? 0.0 : vel[i].y);
    s.target.push_back(tgt.empty() ? -1 : tgt[i]);
    s.id.push_back(static_cast<int>(i));
    s.slot.push_back(static_cast<int>(i));
  }
  for (const Vec2 t : targets) {
    TargetState ts;
    ts.position = t;
    s.targets.push_back(ts);
  }
  return s;
}

// n agents at radius r around c, one in the middle of each of n sectors.
std::vector<Vec2> ring(Vec2 c, double r, int n, int skip = -1) {
  std::vector<Vec2> p;
  for (int k = 0; k < n; ++k)
    if (k != skip) {
      const double a = 2 * std::numbers::pi * (k + 0.5) / n;
      p.push_back(c + Vec2{std::cos(a), std::sin(a)} * r);
    }
  return p;
}

}  // namespace

TEST(Indicators, SixAgentsOnePerSectorEntrap) {
  Indicators ind({}, 6, 1);
  ind.add(make_state(0, ring({100, 100}, 20, 6), {{100, 100}}, {}, {0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(ind.last().occupied[0], 6);
  EXPECT_EQ(ind.last().near[0], 6);
  EXPECT_EQ(ind.last().committed[0], 6);
  EXPECT_EQ(ind.first_one(), 0);
  EXPECT_EQ(ind.first_all(), 0);
  EXPECT_EQ(ind.first_all_each(), 0);
  EXPECT_EQ(ind.distance_to_entrap(), 0.0);
  // The ring's chord is 20 m: that is the smallest distance.
  EXPECT_NEAR(ind.last().min_distance, 20.0, 1e-9);
  EXPECT_EQ(ind.last().collisions, 0);
}

TEST(Indicators, OneSectorEmptyNeverEntraps) {
  Indicators ind({}, 5, 1);
  for (int k = 0; k < 3; ++k) ind.add(make_state(k, ring({100, 100}, 20, 6, 2), {{100, 100}}));
  EXPECT_EQ(ind.last().occupied[0], 5);
  EXPECT_FALSE(ind.first_one());
  const Json j = ind.summary();
  EXPECT_EQ(j["first_step_one_target_entrapped"], "never");
  EXPECT_EQ(j["first_step_all_targets_entrapped_at_once"], "never");
  EXPECT_EQ(j["mean_distance_to_entrap_all_m"], "never");
  EXPECT_EQ(j["targets"][0]["first_step_entrapped"], "never");
  EXPECT_EQ(j["targets"][0]["fraction_of_steps_entrapped"], 0.0);
  EXPECT_NEAR(j["targets"][0]["mean_sector_occupancy"].get<double>(), 5.0 / 6.0, 1e-12);
}

TEST(Indicators, OutsideTheCircleDoesNotCountAndSectorCountIsAParameter) {
  IndicatorParams p;
  p.sectors = 5;
  p.sector_radius = 25;
  Indicators ind(p, 5, 1);
  std::vector<Vec2> pos = ring({50, 50}, 20, 5);
  pos[3] = Vec2{50, 50} + (pos[3] - Vec2{50, 50}) * 1.5;  // 30 m out: beyond 25 m
  ind.add(make_state(0, pos, {{50, 50}}));
  EXPECT_EQ(ind.last().occupied[0], 4);
  EXPECT_EQ(ind.last().near[0], 5);  // count_radius is still 32 m
}

TEST(Indicators, TimesForOneAndAllTargets) {
  // Target 0 is surrounded from step 1, target 1 only at step 3 (while 0 still is).
  Indicators ind({}, 12, 2);
  const Vec2 a{100, 100}, b{300, 100};
  auto agents = [&](bool around_b) {
    std::vector<Vec2> p = ring(a, 20, 6);
    for (const Vec2 q : ring(around_b ? b : Vec2{300, 300}, 20, 6)) p.push_back(q);
    return p;
  };
  std::vector<Vec2> far(12, Vec2{500, 500});
  for (int i = 0; i < 12; ++i) far[i].x += 3.0 * i;
  ind.add(make_state(0, far, {a, b}));
  ind.add(make_state(1, agents(false), {a, b}));
  ind.add(make_state(2, agents(false), {a, b}));
  ind.add(make_state(3, agents(true), {a, b}));
  EXPECT_EQ(ind.first_one(), 1);
  EXPECT_EQ(ind.first_all(), 3);
  EXPECT_EQ(ind.first_each()[0], 1);
  EXPECT_EQ(ind.first_each()[1], 3);
  EXPECT_EQ(ind.first_all_each(), 3);
  // Every target at least once, but never together: steps 1 (a) and 2 (b).
  Indicators apart({}, 6, 2);
  apart.add(make_state(0, ring(a, 20, 6), {a, b}));
  apart.add(make_state(1, ring(b, 20, 6), {a, b}));
  EXPECT_FALSE(apart.first_all());
  EXPECT_EQ(apart.first_all_each(), 1);
}

TEST(Indicators, DistanceToEntrapIsTheMeanPathLength) {
  // Two agents walk 3 + 4 m and 0 + 10 m; all targets entrapped at step 2.
  IndicatorParams p;
  p.sectors = 1;  // one sector: entrapped as soon as an agent is within 32 m
  Indicators ind(p, 2, 1);
  ind.add(make_state(0, {{0, 0}, {200, 0}}, {{500, 500}}));
  ind.add(make_state(1, {{3, 0}, {200, 0}}, {{500, 500}}));
  ind.add(make_state(2, {{3, 4}, {210, 0}}, {{20, 20}}));
  ASSERT_EQ(ind.first_all(), 2);
  EXPECT_DOUBLE_EQ(*ind.distance_to_entrap(), (7.0 + 10.0) / 2);
}

TEST(Indicators, VelocityCorrelation) {
  // Agent 0 stands still, 1 goes straight, 2 reverses, 3 turns 90 degrees, 4 starts from rest.
  Indicators ind({}, 5, 1);
  const std::vector<Vec2> pos = {{0, 0}, {10, 0}, {20, 0}, {30, 0}, {40, 0}};
  ind.add(make_state(0, pos, {{500, 500}}, {{0, 0}, {1, 0}, {1, 0}, {1, 0}, {0, 0}}));
  ind.add(make_state(1, pos, {{500, 500}}, {{0, 0}, {2, 0}, {-1, 0}, {0, 3}, {1, 1}}));
  const auto& c = ind.velocity_correlation();
  EXPECT_EQ(c[0], 1.0);
  EXPECT_DOUBLE_EQ(c[1], 1.0);
  EXPECT_DOUBLE_EQ(c[2], -1.0);
  EXPECT_NEAR(c[3], 0.0, 1e-15);
  EXPECT_EQ(c[4], 0.0);
  EXPECT_NEAR(ind.last().mean_velocity_correlation, (1.0 + 1.0 - 1.0 + 0.0 + 0.0) / 5, 1e-15);
}

TEST(Indicators, MinimumDistanceCollisionsAndSwitches) {
  Indicators ind({}, 4, 2);  // body radius 0.5 m: a collision below 1 m
  ind.add(make_state(0, {{0, 0}, {0.8, 0}, {0.8, 0.9}, {50, 50}}, {{500, 500}, {600, 600}}, {}, {0, 0, 1, 1}));
  EXPECT_DOUBLE_EQ(ind.last().min_distance, 0.8);
  EXPECT_EQ(ind.last().collisions, 2);  // 0.8 and 0.9; the third pair is 1.204 m apart
  ind.add(make_state(1, {{0, 0}, {5, 0}, {10, 0}, {50, 50}}, {{500, 500}, {600, 600}}, {}, {1, 0, 1, 0}));
  EXPECT_EQ(ind.last().collisions, 0);
  const Json j = ind.summary();
  EXPECT_EQ(j["collision_pair_steps"], 2);
  // Two switches (agents 0 and 3) in one step of 4 agents.
  EXPECT_DOUBLE_EQ(j["decision_switches_per_agent_per_100_steps"].get<double>(), 100.0 * 2 / 4);
}

TEST(Indicators, OnlineAndFromTheTraceAgree) {
  namespace fs = std::filesystem;
  for (const char* name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena"}) {
    const LoadedScenario l = load_scenario(name, {"steps=400"});
    Simulation sim(l.scene, 3);
    const int n = sim.state().agent_count(), nt = static_cast<int>(sim.state().targets.size());
    const fs::path path = fs::path(::testing::TempDir()) / "entrap_indicators_trace.csv";
    Indicators online(l.indicators, n, nt);
    std::string online_rows;
    {
      std::ofstream out(path, std::ios::binary);
      TraceWriter w(out);
      w.write(sim.state());
      online.add(sim.state());
      online_rows += online.csv_row();
      for (int k = 0; k < 400; ++k) {
        sim.step();
        w.write(sim.state());
        online.add(sim.state());
        online_rows += online.csv_row();
      }
    }
    Indicators from_trace(l.indicators, n, nt);
    std::string trace_rows;
    read_trace(path.string(), n, nt, [&](const State& s) {
      from_trace.add(s);
      trace_rows += from_trace.csv_row();
    });
    EXPECT_EQ(online.summary().dump(), from_trace.summary().dump()) << name;
    EXPECT_EQ(online_rows, trace_rows) << name;
  }
}

TEST(ReadTrace, RejectsMalformedRowsWithTheirLine) {
  namespace fs = std::filesystem;
  const fs::path path = fs::path(::testing::TempDir()) / "entrap_bad_trace.csv";
  std::ofstream(path) << "step,kind,id,x,y,vx,vy,target\n0,agent,0,1,2,0,0,-1\n0,target,0,5,x,0,0,\n";
  try {
    read_trace(path.string(), 1, 1, [](const State&) {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("entrap_bad_trace.csv:3: not a number: 'x'"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "a,b\n";
  EXPECT_THROW(read_trace(path.string(), 1, 1, [](const State&) {}), std::runtime_error);
}

namespace {

// The indicators of one state the plain way (every agent for every target,
// every pair): what the cells and buckets of Indicators::add must equal.
struct Plain {
  std::vector<int> near, committed, both, occupied;
  double min_distance = std::numeric_limits<double>::infinity();
  int collisions = 0;
};
Plain plain(const State& s, const IndicatorParams& p) {
  Plain r;
  const int n = s.agent_count();
  for (size_t k = 0; k < s.targets.size(); ++k) {
    int near = 0, committed = 0, both = 0;
    std::vector<char> occ(p.sectors, 0);
    for (int i = 0; i < n; ++i) {
      const Vec2 d = s.position_of(i) - s.targets[k].position;
      const double d2 = norm2(d);
      const bool is_near = d2 < p.count_radius * p.count_radius, is_committed = s.target_of(i) == static_cast<int>(k);
      near += is_near;
      committed += is_committed;
      both += is_near && is_committed;
      if (d2 < p.sector_radius * p.sector_radius && d2 > 0) {
        double a = std::atan2(d.y, d.x);
        if (a < 0) a += 2 * std::numbers::pi;
        occ[std::min(p.sectors - 1, static_cast<int>(a / (2 * std::numbers::pi / p.sectors)))] = 1;
      }
    }
    r.near.push_back(near);
    r.committed.push_back(committed);
    r.both.push_back(both);
    r.occupied.push_back(static_cast<int>(std::count(occ.begin(), occ.end(), 1)));
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double d = norm(s.position_of(j) - s.position_of(i));
      r.min_distance = std::min(r.min_distance, d);
      r.collisions += d < 2 * p.body_radius;
    }
  return r;
}

}  // namespace

TEST(Indicators, CellsGiveThePlainCountsAndTheExactClosestPair) {
  // Clustered, spread, coincident and lone agents, agents far from every
  // target, a huge arena; each state added twice in a row to one Indicators
  // so that the second sees the first's closest distance as its guess (and
  // a state after a very different one, whose guess misses).
  Rng rng(77);
  IndicatorParams p;
  for (int trial = 0; trial < 60; ++trial) {
    // (Trials 19, 39 and 59: enough agents for the threads to split the work.)
    const int n = trial % 20 == 19 ? 5000 + trial : trial % 10 == 0 ? trial / 10 : 20 + static_cast<int>(rng.uniform() * 600);
    const double side = trial % 3 == 0 ? 5000.0 : trial % 3 == 1 ? 300.0 : 60.0;
    std::vector<Vec2> pos, targets;
    std::vector<int> tgt;
    for (int t = 0; t < 1 + trial % 7; ++t) targets.push_back({rng.uniform() * side, rng.uniform() * side});
    for (int i = 0; i < n; ++i) {
      Vec2 q{rng.uniform() * side, rng.uniform() * side};
      if (i % 3 == 0 && !targets.empty()) q = targets[i % targets.size()] + Vec2{rng.uniform() * 40 - 20, rng.uniform() * 40 - 20};
      if (i % 17 == 5 && !pos.empty()) q = pos.back();  // coincident with the previous agent
      pos.push_back(q);
      tgt.push_back(static_cast<int>(rng.uniform() * (targets.size() + 1)) - 1);
    }
    Indicators ind(p, n, static_cast<int>(targets.size()));
    ind.set_threads(1 + trial % 2);  // (the large trials at 2)
    for (int rep = 0; rep < 3; ++rep) {
      std::vector<Vec2> at = pos;
      if (rep == 2)
        for (auto& q : at) q = q * 0.01;  // everyone much closer: the guess is far too large
      const State s = make_state(rep, at, targets, {}, tgt);
      ind.add(s);
      const Plain want = plain(s, p);
      const StepIndicators& got = ind.last();
      EXPECT_EQ(got.near, want.near) << trial;
      EXPECT_EQ(got.committed, want.committed) << trial;
      EXPECT_EQ(got.near_committed, want.both) << trial;
      EXPECT_EQ(got.occupied, want.occupied) << trial;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(got.min_distance), std::bit_cast<std::uint64_t>(want.min_distance)) << trial << " rep " << rep;
      EXPECT_EQ(got.collisions, want.collisions) << trial << " rep " << rep;
    }
  }
}

TEST(Indicators, TwoThreadsOnALargeSwarmGiveOneThreadsIndicators) {
  // 40,000 agents (enough for the buckets and the correlations to be split
  // between the threads), clustered around 7 targets and spread, some
  // coincident, moving, in slots shuffled and then in slots by y, three
  // states in a row: every value of 2 threads bit for bit that of 1.
  Rng rng(79);
  const int n = 40000;
  std::vector<Vec2> targets, pos;
  std::vector<int> tgt;
  for (int t = 0; t < 7; ++t) targets.push_back({rng.uniform() * 3000, rng.uniform() * 3000});
  for (int i = 0; i < n; ++i) {
    Vec2 q{rng.uniform() * 3000, rng.uniform() * 3000};
    if (i % 2 == 0) q = targets[i % 7] + Vec2{rng.uniform() * 80 - 40, rng.uniform() * 80 - 40};
    if (i % 17 == 5) q = pos.back();
    pos.push_back(q);
    tgt.push_back(static_cast<int>(rng.uniform() * 8) - 1);
  }
  IndicatorParams p;
  Indicators one(p, n, 7), two(p, n, 7);
  two.set_threads(2);
  std::vector<Vec2> vel(n);
  for (int rep = 0; rep < 3; ++rep) {
    for (int i = 0; i < n; ++i) {
      vel[i] = {rng.uniform() - 0.5, rng.uniform() - 0.5};
      pos[i] += vel[i];
    }
    const State by_id = make_state(rep, pos, targets, vel, tgt);
    // (Slot k holds agent order[k].)
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    // (Shuffled, then by y as the simulation's cells order them: each
    // thread's points in a band of rows.)
    for (int i = n - 1; i > 0; --i) std::swap(order[i], order[static_cast<int>(rng.uniform() * (i + 1))]);
    if (rep > 0) std::sort(order.begin(), order.end(), [&](int a, int b) { return by_id.y[a] < by_id.y[b]; });
    State s = by_id;
    for (int k = 0; k < n; ++k) {
      const int i = order[k];
      s.x[k] = by_id.x[i];
      s.y[k] = by_id.y[i];
      s.vx[k] = by_id.vx[i];
      s.vy[k] = by_id.vy[i];
      s.target[k] = by_id.target[i];
      s.id[k] = i;
      s.slot[i] = k;
    }
    one.add(s);
    two.add(s);
    const StepIndicators &a = one.last(), &b = two.last();
    EXPECT_EQ(a.near, b.near);
    EXPECT_EQ(a.committed, b.committed);
    EXPECT_EQ(a.near_committed, b.near_committed);
    EXPECT_EQ(a.occupied, b.occupied);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.min_distance), std::bit_cast<std::uint64_t>(b.min_distance)) << rep;
    EXPECT_EQ(a.collisions, b.collisions);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.mean_velocity_correlation), std::bit_cast<std::uint64_t>(b.mean_velocity_correlation));
  }
  EXPECT_EQ(one.summary().dump(), two.summary().dump());
}

namespace {
// Trial `trial` of the reach tests below: the count radius above, equal
// to or below the sector radius, 1 to 8 sectors; the targets' corner
// (the origin, 1e5, -3e6 or `last_far`, metres) and their number.
struct ReachTrial {
  IndicatorParams p;
  double far;
  int targets;
};
ReachTrial reach_trial(int trial, double last_far) {
  ReachTrial r;
  r.p.count_radius = trial % 3 == 0 ? 32.0 : trial % 3 == 1 ? 10.0 : 50.0;
  r.p.sector_radius = trial % 2 == 0 ? 32.0 : 21.5;
  r.p.sectors = 1 + trial % 8;
  r.far = trial % 4 == 0 ? 0.0 : trial % 4 == 1 ? 1e5 : trial % 4 == 2 ? -3e6 : last_far;
  r.targets = 150 + trial * 20;
  return r;
}
}  // namespace

TEST(Indicators, TheRowsOfATargetsDiscMissNoAgentWithinReach) {
  // Many targets (so each reads its own cells, row by row, clipped to its
  // disc), agents a hair inside and outside the count and sector radii in
  // every direction, far from the origin (where the cells' edges round
  // most), the radii unequal either way; the counts are the plain ones.
  Rng rng(2026);
  for (int trial = 0; trial < 12; ++trial) {
    const auto [p, far, nt] = reach_trial(trial, 1e7);
    std::vector<Vec2> pos, targets;
    std::vector<int> tgt;
    for (int t = 0; t < nt; ++t) targets.push_back(Vec2{far, far} + Vec2{rng.uniform() * 2000, rng.uniform() * 2000});
    for (int t = 0; t < nt; ++t)
      for (int j = 0; j < 6; ++j) {
        // (Inside and outside each radius by a hair, in any direction; inside
        // the larger along the x axis, where a row's run ends; anywhere.)
        const double reach = std::max(p.count_radius, p.sector_radius);
        const double r = j == 4 ? reach * (1.0 - 1e-15)
                                : (j % 2 == 0 ? p.count_radius : p.sector_radius) * (j < 2 ? 1.0 - 1e-15 : j < 4 ? 1.0 + 1e-15 : rng.uniform());
        const double a = j == 4 ? (t % 2) * std::numbers::pi : rng.uniform() * 2 * std::numbers::pi;
        pos.push_back(targets[t] + Vec2{std::cos(a), std::sin(a)} * r);
        tgt.push_back(static_cast<int>(rng.uniform() * nt));
      }
    Indicators ind(p, static_cast<int>(pos.size()), nt);
    ind.set_threads(1 + trial % 2);
    const State s = make_state(0, pos, targets, {}, tgt);
    ind.add(s);
    const Plain want = plain(s, p);
    EXPECT_EQ(ind.last().near, want.near) << trial;
    EXPECT_EQ(ind.last().near_committed, want.both) << trial;
    EXPECT_EQ(ind.last().occupied, want.occupied) << trial;
  }
}

TEST(Indicators, SectorsAreAtan2sEvenAtTheirBoundaries) {
  // Random directions, and directions a few ulps either side of every
  // sector boundary and of the axes, at lengths from 1e-6 to 1e4 m.
  Rng rng(91);
  int near_boundary = 0;
  std::vector<Vec2> offsets;
  for (const int S : {1, 2, 3, 4, 5, 6, 7, 8, 12, 360}) {
    const double sector = 2 * std::numbers::pi / S;
    auto want = [&](Vec2 d) {
      double a = std::atan2(d.y, d.x);
      if (a < 0) a += 2 * std::numbers::pi;
      return std::min(S - 1, static_cast<int>(a / sector));
    };
    for (int i = 0; i < 20000; ++i) {
      const double len = std::pow(10.0, rng.uniform(-6, 4));
      double angle = rng.uniform(0, 2 * std::numbers::pi);
      if (i % 2) {
        angle = sector * std::floor(rng.uniform(0, S + 1));
        for (int u = static_cast<int>(rng.uniform(-4, 5)); u != 0; u += u > 0 ? -1 : 1)
          angle = std::nextafter(angle, u > 0 ? 10.0 : -10.0);
        ++near_boundary;
      }
      const Vec2 d{len * std::cos(angle), len * std::sin(angle)};
      if (d.x == 0 && d.y == 0) continue;
      ASSERT_EQ(indicator_sector(d, S), want(d)) << "S " << S << " angle " << angle;
      offsets.push_back(d);
    }
    const std::vector<Vec2> axes = {Vec2{1, 0},      Vec2{0, 1},      Vec2{-1, 0},         Vec2{0, -1},
                                    Vec2{-1, -0.0},  Vec2{-0.0, 1},   Vec2{1, -1e-300},    Vec2{-1, 1e-300},
                                    Vec2{-0.0, -1},  Vec2{1e-300, 1}, Vec2{-1e-300, -1e-300}, Vec2{3, 3}};
    for (const Vec2 d : axes) {
      ASSERT_EQ(indicator_sector(d, S), want(d)) << "S " << S << " axis " << d.x << " " << d.y;
      offsets.push_back(d);
    }
    // The same offsets many at a time (the indicators' table, two lanes at
    // a time), in runs of every length from 1 to 9, odd and even, so each
    // offset is in either lane.
    std::vector<int> got(offsets.size(), -1);
    for (size_t at = 0, run = 1; at < offsets.size(); at += run, run = run % 9 + 1)
      indicator_sectors(offsets.data() + at, static_cast<int>(std::min(run, offsets.size() - at)), S, got.data() + at);
    for (size_t i = 0; i < offsets.size(); ++i)
      ASSERT_EQ(got[i], want(offsets[i])) << "S " << S << " offset " << offsets[i].x << " " << offsets[i].y;
    // The table built here, with the indicators' bins and with far fewer
    // (more edges decided by atan2, the bins' own edges tested more often).
    for (const double bins : {sector_table::bins_for(S), 7.0}) {
      const std::vector<std::int16_t> table = sector_table::build(S, bins);
      std::fill(got.begin(), got.end(), -1);
      for (size_t at = 0, run = 1; at < offsets.size(); at += run, run = run % 9 + 1)
        sector_table::sectors(offsets.data() + at, static_cast<int>(std::min(run, offsets.size() - at)), table.data(), bins, S,
                              got.data() + at);
      for (size_t i = 0; i < offsets.size(); ++i)
        ASSERT_EQ(got[i], want(offsets[i])) << "S " << S << " bins " << bins << " offset " << offsets[i].x << " " << offsets[i].y;
    }
    offsets.clear();
  }
  EXPECT_GT(near_boundary, 90000);
}

TEST(Indicators, ATallysRunsCountAsItsPointsDo) {
  // TargetTally::run (four slots at a time, the step's census) against
  // point() and flush() on the same slots: random clouds around a target,
  // with offsets on the sector circle's and the count circles' edges, a
  // few ulps off the sectors' boundaries, at the target itself, and runs
  // of every length that start and end anywhere, up to the arrays' end
  // (where the lanes give way to one slot at a time).
  Rng rng(2024);
  int runs = 0, filled = 0, mine = 0;
  for (const int S : {1, 2, 3, 5, 6, 7, 8, 12, 63, 64}) {
    const std::int16_t* table = sector_table::table_for(S).data();
    const double bins = sector_table::bins_for(S);
    const double sector = 2 * std::numbers::pi / S;
    for (int trial = 0; trial < 60; ++trial) {
      const int n = 1 + static_cast<int>(rng.uniform(0, 90));
      const Vec2 p{rng.uniform(-50, 50), rng.uniform(-50, 50)};
      const double cr = rng.uniform(1, 40), sr = trial % 3 == 0 ? cr : rng.uniform(1, 40), cb = rng.uniform(0, 40);
      std::vector<double> x(n), y(n);
      std::vector<std::int32_t> tag(n);
      for (int k = 0; k < n; ++k) {
        double len = rng.uniform(0, 45), angle = rng.uniform(0, 2 * std::numbers::pi);
        const int kind = static_cast<int>(rng.uniform(0, 6));
        if (kind == 0) len = sr;
        if (kind == 1) len = cr;
        if (kind == 2) angle = sector * std::floor(rng.uniform(0, S + 1));
        if (kind == 2)
          for (int u = static_cast<int>(rng.uniform(-3, 4)); u != 0; u += u > 0 ? -1 : 1) angle = std::nextafter(angle, u > 0 ? 10.0 : -10.0);
        x[k] = p.x + len * std::cos(angle);
        y[k] = p.y + len * std::sin(angle);
        if (kind == 3) x[k] = p.x, y[k] = p.y;  // on the target
        if (kind == 4) y[k] = p.y;              // on the axis through it
        tag[k] = static_cast<std::int32_t>(rng.uniform(0, 3));
      }
      const int q0 = static_cast<int>(rng.uniform(0, n)), q1 = q0 + static_cast<int>(rng.uniform(0, n - q0 + 1));
      sector_table::TargetTally one(table, bins, S, cr * cr, sr * sr), lanes(table, bins, S, cr * cr, sr * sr);
      std::int32_t count_one = 0, count_lanes = 0;
      // (Split into two runs at a random slot, as rows are.)
      const int mid = q0 + static_cast<int>(rng.uniform(0, q1 - q0 + 1));
      lanes.run(x.data(), y.data(), tag.data(), q0, mid, n, p, 1, cb * cb, count_lanes);
      lanes.run(x.data(), y.data(), tag.data(), mid, q1, n, p, 1, cb * cb, count_lanes);
      lanes.finish_bits();
      for (int q = q0; q < q1; ++q) {
        const Vec2 d{x[q] - p.x, y[q] - p.y};
        count_one += norm2(d) < cb * cb;
        one.point(d, tag[q] == 1);
      }
      one.flush();
      ASSERT_EQ(lanes.near, one.near) << "S " << S << " trial " << trial;
      ASSERT_EQ(lanes.both, one.both) << "S " << S << " trial " << trial;
      ASSERT_EQ(lanes.filled, one.filled) << "S " << S << " trial " << trial;
      ASSERT_EQ(count_lanes, count_one) << "S " << S << " trial " << trial;
      ++runs;
      filled += one.filled;
      mine += one.both;
    }
  }
  EXPECT_EQ(runs, 600);
  EXPECT_GT(filled, 1000);
  EXPECT_GT(mine, 1000);
}

TEST(Indicators, SectorsOutsideOneTo360AreRefused) {
  for (const int sectors : {0, -1, 361}) {
    IndicatorParams p;
    p.sectors = sectors;
    EXPECT_THROW(Indicators(p, 3, 1), std::invalid_argument) << sectors;
  }
  IndicatorParams p;
  p.sectors = 360;
  EXPECT_NO_THROW(Indicators(p, 3, 1));
}

namespace {

// The per-step rows and the summary of a run with every state added after
// its step (Indicators::add), and the same through an IndicatorFeed (each
// state during the next step, with its pair census), `every` steps apart;
// also how many states the feed took the closest pair from the census.
struct TwoFeeds {
  std::vector<std::string> plain, fed;
  std::string plain_summary, fed_summary;
  int exact = 0, states = 0;
};
TwoFeeds two_feeds(const std::string& scenario, const std::vector<std::string>& sets, int steps, int threads, int every = 1) {
  const LoadedScenario l = load_scenario(scenario, sets);
  TwoFeeds out;
  {
    Simulation sim(l.scene, 3, {threads, NeighbourSearch::grid});
    Indicators ind(l.indicators, sim.state().agent_count(), l.scene->target_count());
    ind.set_threads(threads);
    ind.add(sim.state());
    out.plain.push_back(ind.csv_row());
    for (int k = 1; k <= steps; ++k) {
      sim.step();
      if (k % every == 0 || k == steps) {
        ind.add(sim.state());
        out.plain.push_back(ind.csv_row());
      }
    }
    out.plain_summary = ind.summary().dump();
  }
  Simulation sim(l.scene, 3, {threads, NeighbourSearch::grid});
  Indicators ind(l.indicators, sim.state().agent_count(), l.scene->target_count());
  ind.set_threads(threads);
  IndicatorFeed feed(sim, ind, every);
  for (int k = 1; k <= steps; ++k)
    if (feed.step()) out.fed.push_back(ind.csv_row());
  if (feed.finish()) out.fed.push_back(ind.csv_row());
  out.fed_summary = ind.summary().dump();
  // The census itself, on a third run: exact where it says so, and then the
  // state's own closest distance and collisions (all pairs).
  Simulation third(l.scene, 3, {threads, NeighbourSearch::grid});
  third.set_pair_census(ind.touch_distance());
  for (int k = 1; k <= steps; ++k)
    third.step([&](const State& s, const StepCensus& c) {
      ++out.states;
      EXPECT_EQ(c.step, s.step);
      if (!c.exact) return;
      ++out.exact;
      double low = std::numeric_limits<double>::infinity();
      int touching = 0;
      for (int a = 0; a < s.agent_count(); ++a)
        for (int b = a + 1; b < s.agent_count(); ++b) {
          const double d = std::sqrt(norm2(s.position(a) - s.position(b)));
          low = std::min(low, d);
          touching += d < c.touch;
        }
      EXPECT_EQ(std::bit_cast<std::uint64_t>(c.min_distance), std::bit_cast<std::uint64_t>(low)) << scenario << " step " << s.step;
      EXPECT_EQ(c.touching, touching) << scenario << " step " << s.step;
    });
  return out;
}

}  // namespace

TEST(IndicatorFeed, GivesTheRowsOfAddingEveryStateItself) {
  // Small swarms (every pair met), gridded ones (pairs within the sensing
  // range), the all-pairs search, GRN, crowds with collisions (a large
  // body radius), local sensing, 2 threads, every 4th state; and runs
  // where the census cannot serve (failures, the sensing model's packets,
  // a sensing range below every distance): the same rows bit for bit.
  struct Case {
    std::string scenario;
    std::vector<std::string> sets;
    int steps, threads, every;
    bool census;  // the census is exact at some state
  };
  const std::vector<Case> cases = {
      {"paper-two-targets", {}, 120, 1, 1, true},
      {"paper-two-targets", {"controller.name=grn"}, 120, 1, 1, true},
      {"open-arena", {"agents.count=150"}, 60, 1, 1, true},
      {"open-arena", {"agents.count=150", "agents.radius=2.5"}, 60, 2, 1, true},
      {"open-arena", {"agents.count=150", "controller.name=grn"}, 60, 2, 4, true},
      {"open-arena", {"agents.count=150", "sensing={target_range: 60}"}, 40, 1, 1, true},
      {"scene1-obstacles", {"agents.count=100", "agents.min_spacing=2"}, 60, 1, 1, true},
      {"open-arena", {"agents.count=150", "targets.count=40", "metrics.count_radius=9", "metrics.sector_radius=47", "metrics.sectors=7"},
       50, 2, 1, true},
      {"open-arena", {"agents.count=150", "metrics.count_radius=300", "metrics.sectors=360"}, 30, 1, 1, true},
      {"epuck-arena", {"agents.count=80", "agents.min_spacing=0.05"}, 40, 1, 1, false},
      {"open-arena", {"agents.count=150", "agents.failures={mode: stop, fraction: 0.25, at_step: 10}"}, 40, 1, 1, false},
      {"open-arena", {"agents.count=150", "sensing={position_noise: 0.5, latency: 2, loss: 0.1}"}, 30, 1, 1, false},
      {"open-arena", {"agents.count=150", "controller.agent.r_arep=0.5"}, 10, 1, 1, false},
  };
  for (const Case& c : cases) {
    const TwoFeeds f = two_feeds(c.scenario, c.sets, c.steps, c.threads, c.every);
    const std::string what = c.scenario + (c.sets.empty() ? "" : " " + c.sets.back());
    ASSERT_EQ(f.plain.size(), f.fed.size()) << what;
    for (size_t k = 0; k < f.plain.size(); ++k) EXPECT_EQ(f.plain[k], f.fed[k]) << what << " row " << k;
    EXPECT_EQ(f.plain_summary, f.fed_summary) << what;
    EXPECT_EQ(f.states, c.steps) << what;
    if (c.census)
      EXPECT_GT(f.exact, 0) << what;
    else
      EXPECT_EQ(f.exact, 0) << what;
  }
}

TEST(IndicatorFeed, AddsEachStateOnceAcrossCalls) {
  // A feed over a run whose first state was added already (as the Python
  // binding does), finished after each block of steps: every state once,
  // in order, the same rows as adding each.
  const LoadedScenario l = load_scenario("paper-two-targets");
  Simulation a(l.scene, 5), b(l.scene, 5);
  Indicators ia(l.indicators, a.state().agent_count(), 2), ib(l.indicators, b.state().agent_count(), 2);
  ia.add(a.state());
  ib.add(b.state());
  IndicatorFeed feed(b, ib);
  EXPECT_FALSE(feed.finish());
  for (int block = 0; block < 5; ++block) {
    for (int k = 0; k < 7; ++k) {
      a.step();
      ia.add(a.state());
      EXPECT_EQ(feed.step(), k > 0) << block << " " << k;
    }
    EXPECT_TRUE(feed.finish());
    EXPECT_FALSE(feed.finish());
    EXPECT_EQ(ia.csv_row(), ib.csv_row());
    EXPECT_EQ(ia.states_added(), ib.states_added());
  }
  EXPECT_EQ(ia.summary().dump(), ib.summary().dump());
}

TEST(Indicators, TheStepsCellsMissNoAgentWithinReach) {
  // As above, through a step's cells (StepCensus: the slots sorted by cell
  // from the origin, the points beyond the grid in its edge cells): grids
  // that cover the points, half of them, or none (far from the origin);
  // cells of 11 x 22 m and 40 x 9 m; the counts are the plain ones, and
  // those of adding the state without the cells.
  Rng rng(2027);
  for (int trial = 0; trial < 12; ++trial) {
    const auto [p, far, nt] = reach_trial(trial, 500.0);
    std::vector<Vec2> pos, targets;
    std::vector<int> tgt;
    const double reach = std::max(p.count_radius, p.sector_radius);
    const double w = trial % 2 == 0 ? 11.0 : 40.0, h = trial % 2 == 0 ? 22.0 : 9.0;
    for (int t = 0; t < nt; ++t) {
      Vec2 q = Vec2{far, far} + Vec2{rng.uniform() * 2000, rng.uniform() * 2000};
      // (Half of them placed so that an agent at the reach along an axis is
      // a hair past a cell's edge, on the far side or the near side.)
      const double r = reach * (1.0 - 1e-15), side = t % 4 == 1 ? 1.0 : -1.0;
      if (t % 2 == 1) q = {std::round(q.x / w) * w - side * (r - 1e-7), std::round(q.y / h) * h - side * (r - 1e-7)};
      targets.push_back(q);
    }
    for (int t = 0; t < nt; ++t)
      for (int j = 0; j < 8; ++j) {
        // (Inside and outside each radius by a hair in any direction; at
        // the reach along both axes, both ways.)
        const double r = j >= 4 ? reach * (1.0 - 1e-15)
                                : (j % 2 == 0 ? p.count_radius : p.sector_radius) * (j < 2 ? 1.0 - 1e-15 : 1.0 + 1e-15);
        const double a = j >= 4 ? (j - 4) * 0.5 * std::numbers::pi : rng.uniform() * 2 * std::numbers::pi;
        pos.push_back(targets[t] + Vec2{std::cos(a), std::sin(a)} * r);
        tgt.push_back(static_cast<int>(rng.uniform() * nt));
      }
    const int n = static_cast<int>(pos.size());
    // The grid, and the slots in its cell order.
    StepCensus c;
    c.step = 0;
    const double cover = trial % 3 == 0 ? 2000.0 : 1000.0;  // (from the origin)
    c.inv_w = 1.0 / w;
    c.inv_h = 1.0 / h;
    c.nx = static_cast<int>(std::ceil(cover / w));
    c.ny = static_cast<int>(std::ceil(cover / h));
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    auto cell = [&](int i) { return c.cy(pos[i].y) * c.nx + c.cx(pos[i].x); };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cell(a) < cell(b); });
    std::vector<Vec2> sorted_pos(n);
    std::vector<int> sorted_tgt(n);
    std::vector<std::int32_t> start(static_cast<size_t>(c.nx) * c.ny + 1, 0);
    for (int k = 0; k < n; ++k) {
      sorted_pos[k] = pos[order[k]];
      sorted_tgt[k] = tgt[order[k]];
      ++start[cell(order[k]) + 1];
    }
    for (size_t e = 1; e < start.size(); ++e) start[e] += start[e - 1];
    c.cell_start = start.data();
    const State s = make_state(0, sorted_pos, targets, {}, sorted_tgt);
    Indicators with(p, n, nt), without(p, n, nt);
    with.set_threads(1 + trial % 2);
    with.add(s, c);
    without.add(s);
    const Plain want = plain(s, p);
    EXPECT_EQ(with.last().near, want.near) << trial;
    EXPECT_EQ(with.last().near_committed, want.both) << trial;
    EXPECT_EQ(with.last().occupied, want.occupied) << trial;
    EXPECT_EQ(with.csv_row(), without.csv_row()) << trial;
  }
}

TEST(IndicatorFeed, CoincidentAndTouchingAgentsPlacedByHand) {
  // A state made to break the census: agents put on top of one another,
  // within a hair of the touch distance either way, and on the arena's
  // edges and corners; the census equals the all-pairs values and every
  // row equals adding the state itself.
  const LoadedScenario l = load_scenario("open-arena", {"agents.count=150", "agents.radius=1"});
  for (int variant = 0; variant < 3; ++variant) {
    Simulation a(l.scene, 9), b(l.scene, 9);
    State s = a.state();
    const int n = s.agent_count();
    const double touch = 2.0;
    for (int k = 0; k + 1 < n; k += 5) {
      const int m = s.slot[k + 1], o = s.slot[k];
      const double gap = variant == 0 ? 0.0 : variant == 1 ? touch * (1.0 - 1e-13) : touch * (1.0 + 2e-13);  // (above the ulps at 400 m, within the exact test's 1e-12)
      s.x[m] = s.x[o] + gap;
      s.y[m] = s.y[o];
    }
    const int edge[4] = {2, 3, 4, 8};
    s.x[s.slot[edge[0]]] = 0.0;
    s.y[s.slot[edge[1]]] = 0.0;
    s.x[s.slot[edge[2]]] = 400.0;
    s.x[s.slot[edge[3]]] = 400.0;
    s.y[s.slot[edge[3]]] = 400.0;
    a.set_state(s);
    b.set_state(s);
    Indicators ia(l.indicators, n, l.scene->target_count()), ib(l.indicators, n, l.scene->target_count());
    ib.add(b.state());
    b.set_pair_census(ib.touch_distance());
    int exact = 0;
    b.step([&](const State& st, const StepCensus& c) {
      ASSERT_EQ(c.step, st.step);
      ia.add(st);
      ib.add(st, c);
      exact += c.exact;
      double low = std::numeric_limits<double>::infinity();
      int touching = 0;
      for (int u = 0; u < n; ++u)
        for (int v = u + 1; v < n; ++v) {
          const double d = std::sqrt(norm2(st.position(u) - st.position(v)));
          low = std::min(low, d);
          touching += d < touch;
        }
      EXPECT_EQ(c.exact, true) << variant;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(c.min_distance), std::bit_cast<std::uint64_t>(low)) << variant;
      EXPECT_EQ(c.touching, touching) << variant;
      EXPECT_EQ(touching, variant == 2 ? 0 : (n + 3) / 5) << variant;
    });
    EXPECT_EQ(exact, 1);
    EXPECT_EQ(ia.csv_row(), ib.csv_row()) << variant;
  }
}

TEST(Indicators, TheStepsTargetCensusEqualsTheirOwnCounts) {
  // The per-target counts the step takes for the indicators
  // (ask_target_census) equal those the indicators count themselves, every
  // step: 300 agents and 60 targets, radii below, at and above the
  // controller's count radius, 1 to 360 sectors, committed counting (the
  // controller counts nothing near), 1 and 2 threads; and the census is
  // not taken for other radii or sectors than the indicators' own.
  struct Case {
    std::vector<std::string> sets;
    int threads;
  };
  const std::vector<Case> cases = {
      {{"metrics.count_radius=32", "metrics.sector_radius=32", "metrics.sectors=6"}, 1},
      {{"metrics.count_radius=20", "metrics.sector_radius=45", "metrics.sectors=7"}, 2},
      {{"metrics.count_radius=60", "metrics.sector_radius=10", "metrics.sectors=1"}, 1},
      {{"metrics.count_radius=40", "metrics.sector_radius=40", "metrics.sectors=360",
        "controller.agent.decision.count_mode=committed"},
       2},
  };
  int taken = 0, near = 0, filled = 0;
  for (const Case& c : cases) {
    std::vector<std::string> sets = {"agents.count=300", "targets.count=60", "arena.width=600", "arena.height=600",
                                     "agents.region={min: [10, 10], max: [590, 590]}",
                                     "targets.region={min: [40, 40], max: [560, 560]}"};
    sets.insert(sets.end(), c.sets.begin(), c.sets.end());
    const LoadedScenario l = load_scenario("open-arena", sets);
    Simulation sim(l.scene, 5, SimulationOptions{c.threads, NeighbourSearch::grid});
    const int n = l.scene->agent_count(), nt = l.scene->target_count();
    Indicators own(l.indicators, n, nt), read(l.indicators, n, nt);
    own.set_threads(c.threads);
    read.set_threads(c.threads);
    read.ask_target_census(sim);
    for (int step = 0; step < 60; ++step)
      sim.step([&](const State& st, const StepCensus& census) {
        ASSERT_NE(census.near, nullptr);
        ++taken;
        own.add(st);
        read.add(st, census);
        ASSERT_EQ(own.last().near, read.last().near) << c.sets[0] << " step " << step;
        ASSERT_EQ(own.last().near_committed, read.last().near_committed) << c.sets[0] << " step " << step;
        ASSERT_EQ(own.last().occupied, read.last().occupied) << c.sets[0] << " step " << step;
        ASSERT_EQ(own.last().committed, read.last().committed);
        for (int k = 0; k < nt; ++k) {
          ASSERT_EQ(census.near[k], own.last().near[k]);
          near += census.near[k];
          filled += census.occupied[k];
        }
      });
    EXPECT_EQ(own.summary().dump(), read.summary().dump()) << c.sets[0];
    // Other radii or sectors than the census': counted by the indicators.
    IndicatorParams other = l.indicators;
    other.sectors = other.sectors == 1 ? 2 : 1;
    Indicators mismatched(other, n, nt), alone(other, n, nt);
    sim.step([&](const State& st, const StepCensus& census) {
      mismatched.add(st, census);
      alone.add(st);
      ASSERT_EQ(mismatched.last().occupied, alone.last().occupied);
    });
  }
  EXPECT_EQ(taken, 240);
  EXPECT_GT(near, 20000);
  EXPECT_GT(filled, 2000);
  // Not taken without a request, nor with failures or for small swarms.
  const LoadedScenario small = load_scenario("paper-two-targets");
  Simulation a(small.scene, 1);
  a.set_target_census(32, 32, 6);
  a.step([&](const State&, const StepCensus& census) { EXPECT_EQ(census.near, nullptr); });
  const LoadedScenario big = load_scenario("open-arena", {"agents.count=300", "arena.width=600", "arena.height=600",
                                                          "agents.region={min: [10, 10], max: [590, 590]}"});
  Simulation b(big.scene, 1);
  b.step([&](const State&, const StepCensus& census) { EXPECT_EQ(census.near, nullptr); });
}

// Indicators hold their state behind a pointer (the public header shows
// only what users call): moved, they go on from where they were.
TEST(Indicators, MovedIndicatorsGoOnFromWhereTheyWere) {
  const auto l = load_scenario("paper-two-targets");
  Simulation sim(l.scene, 2);
  Indicators straight(l.indicators, sim.state().agent_count(), l.scene->target_count());
  Indicators first(l.indicators, sim.state().agent_count(), l.scene->target_count());
  for (int k = 0; k < 300; ++k) {
    straight.add(sim.state());
    if (k < 150) first.add(sim.state());
    if (k == 150) {
      Indicators moved(std::move(first));
      first = std::move(moved);
    }
    if (k >= 150) first.add(sim.state());
    sim.step();
  }
  EXPECT_EQ(first.states_added(), 300);
  EXPECT_EQ(first.summary().dump(), straight.summary().dump());
  EXPECT_EQ(first.csv_row(), straight.csv_row());
}
