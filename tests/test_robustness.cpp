// Failures (agents.failures) and local information (sensing.target_range,
// comm_range): issue 20's promises, each tested where it can fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <mutex>
#include <sstream>

#include "entrap/controller.hpp"
#include "entrap/indicators.hpp"
#include "entrap/params.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "helpers.hpp"
#include "invariants.hpp"
#include "sim/events.hpp"

using namespace entrap;
using entrap::test::final_hash;

namespace {

// The trace of a run: every agent's and target's bits, step by step.
std::string trace_of(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps) {
  Simulation sim(scene, seed);
  std::ostringstream text;
  TraceWriter trace(text);
  trace.write(sim.state());
  for (int k = 0; k < steps; ++k) {
    sim.step();
    trace.write(sim.state());
  }
  return text.str();
}

// A controller that records what every agent observed (the last step's)
// and drives each agent slowly toward the first target it sees.
struct Seen {
  std::int32_t id;
  std::vector<std::int32_t> neighbours;
  std::vector<TargetView> targets;
};
std::mutex seen_mutex;
std::vector<Seen> seen_log;

class SpyController final : public Controller {
 public:
  std::string_view name() const override { return "spy"; }
  double sensing_range() const override { return 1000.0; }
  double count_radius() const override { return 32.0; }
  Command command(const Observation& obs, std::span<double>) const override {
    Seen s{obs.id, {}, {obs.targets.begin(), obs.targets.end()}};
    for (const auto& n : obs.neighbours) s.neighbours.push_back(n.id);
    {
      std::lock_guard<std::mutex> lock(seen_mutex);
      seen_log.push_back(std::move(s));
    }
    if (obs.targets.empty()) return {{}, -1};
    const Vec2 d = obs.targets[0].position - obs.position;
    return {norm(d) > 20.0 ? d / norm(d) * 0.5 : Vec2{}, obs.targets[0].id};
  }
};

// Registers test controller C (no parameters) under `name`.
template <class C>
bool register_test_controller(const char* name, const char* summary) {
  register_controller({name, summary, [](ParamReader& r, const Scene&) {
                         r.finish();
                         return std::make_unique<C>();
                       }});
  return true;
}

const bool spy_registered = register_test_controller<SpyController>("spy", "records observations (tests)");

}  // namespace

TEST(Failures, AStoppedAgentNeverMovesAgainAndOthersKeepClear) {
  // A quarter of the paper's swarm stops at step 100; the working agents
  // still entrap, and none touches a stopped body.
  const auto l = load_scenario("paper-two-targets", {"agents.failures={mode: stop, fraction: 0.25, at_step: 100}"});
  int close_calls = 0;  // working agents that came within r_arep of a stopped one (they saw it)
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Simulation sim(l.scene, seed);
    std::vector<Vec2> at_failure;
    std::vector<int> stopped;
    for (int k = 0; k < 600; ++k) {
      sim.step();
      const State& s = sim.state();
      if (s.step == 100) {
        for (int i = 0; i < s.agent_count(); ++i)
          if (!s.working(i)) stopped.push_back(i);
        ASSERT_EQ(stopped.size(), 3u);
        for (const int i : stopped) at_failure.push_back(s.position_of(i));
      }
      if (s.step < 100) {
        for (int i = 0; i < s.agent_count(); ++i) ASSERT_TRUE(s.working(i));
        continue;
      }
      for (size_t j = 0; j < stopped.size(); ++j) {
        const int i = stopped[j];
        ASSERT_EQ(s.position_of(i), at_failure[j]) << "seed " << seed << " step " << s.step;
        ASSERT_EQ(s.velocity_of(i), Vec2{}) << "seed " << seed;
        ASSERT_EQ(s.target_of(i), -1) << "seed " << seed;
        for (int o = 0; o < s.agent_count(); ++o) {
          if (!s.working(o)) continue;
          const double d = norm(s.position_of(o) - at_failure[j]);
          EXPECT_GT(d, 2 * l.scene->agent.radius) << "seed " << seed << " step " << s.step;
          close_calls += d < 22.0;
        }
      }
    }
  }
  EXPECT_GT(close_calls, 100);
}

TEST(Failures, AVanishedAgentIsInNoObservationCountOrIndicator) {
  const auto l = load_scenario("paper-two-targets", {"controller.name=spy", "agents.failures={mode: vanish, ids: [2, 5], at_step: 10}",
                                                     "targets.motion=stationary"});
  Simulation sim(l.scene, 3);
  Indicators ind(l.indicators, l.scene->agent_count(), l.scene->target_count());
  ind.add(sim.state());
  for (int k = 0; k < 40; ++k) {
    const State before = sim.state();
    seen_log.clear();
    sim.step();
    ind.add(sim.state());
    const int working = before.step >= 10 ? 10 : 12;
    EXPECT_EQ(static_cast<int>(seen_log.size()), working) << "only working agents are asked for a command";
    for (const Seen& o : seen_log) {
      EXPECT_TRUE(before.working(o.id));
      for (const int j : o.neighbours) EXPECT_TRUE(before.working(j)) << "step " << before.step << ": agent " << o.id << " sees " << j;
      EXPECT_EQ(static_cast<int>(o.neighbours.size()), working - 1);
      // The counts are over the working agents only.
      for (const TargetView& t : o.targets) {
        int nearby = 0, committed = 0;
        for (int i = 0; i < before.agent_count(); ++i) {
          if (!before.working(i)) continue;
          const Vec2 d = before.position_of(i) - t.position;
          nearby += d.x * d.x + d.y * d.y < 32.0 * 32.0;
          committed += before.target_of(i) == t.id;
        }
        EXPECT_EQ(t.nearby, nearby);
        EXPECT_EQ(t.committed, committed);
      }
    }
    if (sim.state().step >= 10) {
      EXPECT_EQ(ind.last().working, 10);
      int committed = 0;
      for (const int c : ind.last().committed) committed += c;
      EXPECT_LE(committed, 10);
    }
  }
  const Json summary = ind.summary();
  EXPECT_EQ(summary["agents_failed"], 2);
  EXPECT_EQ(summary["failures"][0]["id"], 2);
  EXPECT_EQ(summary["failures"][0]["step"], 10);
  EXPECT_EQ(summary["failures"][1]["id"], 5);
}

TEST(Failures, TheTraceGivesTheSameIndicatorsAsTheRun) {
  // Online and from the trace read back: the same summary, failures included.
  for (const std::string mode : {"stop", "vanish"}) {
    const auto l = load_scenario("paper-two-targets", {"agents.failures={mode: " + mode + ", probability: 0.002}"});
    Simulation sim(l.scene, 7);
    Indicators online(l.indicators, l.scene->agent_count(), l.scene->target_count());
    std::ostringstream text;
    TraceWriter trace(text);
    online.add(sim.state());
    trace.write(sim.state());
    for (int k = 0; k < 500; ++k) {
      sim.step();
      online.add(sim.state());
      trace.write(sim.state());
    }
    const auto file = test::scratch("entrap_robust_", "trace_" + mode) / "trace.csv";
    std::ofstream(file, std::ios::binary) << text.str();
    Indicators offline(l.indicators, l.scene->agent_count(), l.scene->target_count());
    read_trace(file.string(), l.scene->agent_count(), l.scene->target_count(), [&](const State& s) { offline.add(s); });
    EXPECT_EQ(online.summary().dump(), offline.summary().dump()) << mode;
    EXPECT_GT(online.summary()["agents_failed"].get<int>(), 0) << mode;
  }
}

TEST(Failures, ProbabilityDrawsAreTheRunsOwnAndThreadIndependent) {
  const auto l = load_scenario("open-arena", {"agents.count=600", "arena.width=600", "arena.height=600", "agents.min_spacing=2",
                                              "agents.failures={mode: stop, probability: 0.001}", "sensing.comm_range=40",
                                              "sensing.target_range=150"});
  const auto one = final_hash(l.scene, 5, 200, {1, NeighbourSearch::grid});
  EXPECT_EQ(final_hash(l.scene, 5, 200, {2, NeighbourSearch::grid}), one);
  EXPECT_EQ(final_hash(l.scene, 5, 200, {1, NeighbourSearch::all_pairs}), one);
  EXPECT_NE(final_hash(l.scene, 6, 200), one);
  // About 600 * 200 * 0.001 = 120 failures (binomial, sd about 11).
  Simulation sim(l.scene, 5);
  sim.run(200);
  int failed = 0;
  for (int i = 0; i < 600; ++i) failed += !sim.state().working(i);
  EXPECT_GT(failed, 75);
  EXPECT_LT(failed, 165);
}

TEST(Failures, AFailuresBlockThatFailsNobodyIsTodaysRun) {
  // fraction 0 (a study's baseline) takes the agent-by-agent path: the same bits.
  for (const std::string controller : {"agent", "grn"}) {
    const auto none = load_scenario("open-arena", {"controller.name=" + controller});
    const auto zero = load_scenario("open-arena", {"controller.name=" + controller, "agents.failures={fraction: 0, at_step: 10}"});
    ASSERT_TRUE(zero.scene->failures.active());
    EXPECT_EQ(trace_of(zero.scene, 2, 300), trace_of(none.scene, 2, 300)) << controller;
  }
}

TEST(LocalSensing, InfiniteRangesAreTodaysRunBitForBit) {
  // Huge finite ranges take the local path; they must give the global bits.
  for (const std::string name : {"paper-two-targets", "open-arena", "scene1-obstacles"})
    for (const std::string controller : {"agent", "grn"}) {
      const auto global = load_scenario(name, {"controller.name=" + controller});
      const auto local = load_scenario(name, {"controller.name=" + controller, "sensing.target_range=1e7", "sensing.comm_range=1e7",
                                              "sensing.hops=2"});
      ASSERT_TRUE(local.scene->sensing.local());
      // (The state hash also covers the search fields: compare the traces.)
      for (std::uint64_t seed = 1; seed <= 3; ++seed)
        EXPECT_EQ(trace_of(local.scene, seed, 300), trace_of(global.scene, seed, 300)) << name << " " << controller;
    }
}

TEST(LocalSensing, CountsComeFromTheAgentsWithinHopsOfCommRange) {
  // Agents 0-1-2 in a chain 8 m apart (comm_range 10), agent 3 alone.
  const std::string text =
      "arena: {width: 200, height: 200}\n"
      "agents: {positions: [[10, 10], [18, 10], [26, 10], [60, 60]]}\n"
      "targets: {positions: [[20, 14], [100, 100]], motion: stationary}\n"
      "sensing: {target_range: 50, comm_range: 10, hops: HOPS}\n";
  for (const int hops : {1, 2}) {
    std::string t = text;
    t.replace(t.find("HOPS"), 4, std::to_string(hops));
    const auto l = parse_scenario(t, "hand.yaml");
    State s = initial_state(*l.scene, 1);
    s.target[s.slot[1]] = 0;  // agent 1 committed to target 0
    s.target[s.slot[3]] = 0;  // agent 3 too (agent 0 never hears it)
    const CommLinks links = comm_links(*l.scene, s);
    std::vector<TargetView> known;
    std::vector<std::int32_t> scratch;
    known_targets(*l.scene, s, links, 0, 32.0, known, scratch);
    ASSERT_EQ(known.size(), 1u) << "target 1 is 127 m away";
    EXPECT_EQ(known[0].id, 0);
    // Within 32 m of target 0: agents 0 (10.8 m), 1 (4.5 m), 2 (7.2 m); 3 is 61 m off.
    EXPECT_EQ(known[0].nearby, hops == 1 ? 2 : 3) << hops;
    EXPECT_EQ(known[0].committed, 1) << hops;
    // Agent 2 hears 1 (and 0 with two hops): agent 1's commitment either way.
    known_targets(*l.scene, s, links, 2, 32.0, known, scratch);
    ASSERT_EQ(known.size(), 1u);
    EXPECT_EQ(known[0].nearby, hops == 1 ? 2 : 3);
    EXPECT_EQ(known[0].committed, 1);
    // Agent 3 knows no target (61 m and 57 m, beyond 50).
    known_targets(*l.scene, s, links, 3, 32.0, known, scratch);
    EXPECT_TRUE(known.empty());
  }
  // Infinite comm_range: the step's counts (every working agent).
  const auto g = parse_scenario(
      "agents: {positions: [[10, 10], [18, 10], [26, 10], [60, 60]]}\ntargets: {positions: [[20, 14], [100, 100]]}\n"
      "sensing: {target_range: 50}\n",
      "hand2.yaml");
  State s = initial_state(*g.scene, 1);
  s.target[s.slot[3]] = 0;
  std::vector<TargetView> known;
  std::vector<std::int32_t> scratch;
  known_targets(*g.scene, s, comm_links(*g.scene, s), 0, 32.0, known, scratch);
  ASSERT_EQ(known.size(), 1u);
  EXPECT_EQ(known[0].nearby, 3);
  EXPECT_EQ(known[0].committed, 1);
}

TEST(LocalSensing, AnAgentThatKnowsNoTargetSearches) {
  // One agent far from a stationary target it cannot see: it heads for the
  // last known position first, then walks and finds the target.
  const auto l = parse_scenario(
      "steps: 4000\narena: {width: 200, height: 200}\nagents: {positions: [[50, 100]]}\n"
      "targets: {positions: [[170, 170]], motion: stationary}\nsensing: {target_range: 30}\n",
      "search.yaml");
  Simulation sim(l.scene, 1);
  State st = sim.state();
  st.search_kind[0] = search_none;  // it had a target, last seen at (150, 100)
  st.search_goal[0] = {150, 100};
  sim.set_state(st);
  sim.run(5);
  EXPECT_GT(sim.state().velocity_of(0).x, 0.0);
  EXPECT_NEAR(sim.state().velocity_of(0).y, 0.0, 1e-12);
  EXPECT_EQ(sim.state().search_kind[0], search_last_known);
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation s(l.scene, seed);
    for (int k = 0; k < 4000 && s.state().target_of(0) < 0; ++k) s.step();
    found += s.state().target_of(0) == 0;
    EXPECT_EQ(test::first_violation(l.scene, seed, 500, false), "");
  }
  EXPECT_GE(found, 8) << "a Levy walk finds a target 30 m wide in a 200 m arena";
}

TEST(Robustness, EveryInvariantHoldsWithEachFeatureOn) {
  const std::vector<std::vector<std::string>> features = {
      {"agents.failures={mode: stop, fraction: 0.3, at_step: 50}"},
      {"agents.failures={mode: vanish, probability: 0.002}"},
      {"sensing.target_range=40", "sensing.comm_range=30"},
      {"sensing.target_range=60", "sensing.comm_range=25", "sensing.hops=3", "agents.failures={mode: stop, probability: 0.001}"},
      {"targets.motion=evade", "sensing.target_range=50"},
  };
  for (const std::string name : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "epuck-arena"})
    for (const std::string controller : {"agent", "grn"})
      for (const auto& f : features) {
        std::vector<std::string> sets = f;
        sets.push_back("controller.name=" + controller);
        if (controller == "grn" && name != "epuck-arena") sets.push_back("agents.a_max=8");
        if (controller == "grn" && name == "epuck-arena") sets.push_back("controller.grn.speed=0.0115");
        if (name == "epuck-arena") {
          // A 3 m arena: ranges in centimetres; without the tracker model
          // (which these features do not combine with yet).
          for (auto& s : sets)
            if (s.find("_range=") != std::string::npos) s += "e-2";
          for (const char* k : {"sensing.position_noise=0", "sensing.heading_noise=0", "sensing.latency=0", "sensing.loss=0"})
            sets.push_back(k);
        }
        const auto l = load_scenario(name, sets);
        for (std::uint64_t seed = 1; seed <= 20; ++seed) EXPECT_EQ(test::first_violation(l.scene, seed, 150, false), "") << f[0];
      }
}

TEST(Failures, TheResolvedScenarioReadsBackToItself) {
  // run.json's scenario is read again by render and replay: every failure
  // and sensing block must resolve to the same keys (a probability alone
  // once recorded ids and then needed at_step).
  for (const std::string block :
       {"agents.failures={probability: 0.01}", "agents.failures={fraction: 0.2, at_step: 5}", "agents.failures={ids: [1, 2]}",
        "agents.failures={mode: vanish, ids: [1], probability: 0.1, at_step: 3}", "sensing.comm_range=20", "sensing.target_range=30"}) {
    const auto l = load_scenario("paper-two-targets", {block});
    const auto again = parse_scenario(l.resolved.dump(), "run.json");
    EXPECT_EQ(again.resolved.dump(), l.resolved.dump()) << block;
  }
}

namespace {

// A controller that stands still and records the targets' counts that
// agent 0 observes (the step's per-target reductions), with cells much
// smaller than the count radius.
std::mutex counts_mutex;
std::vector<TargetView> counts_seen;

class CountSpy final : public Controller {
 public:
  std::string_view name() const override { return "count-spy"; }
  double sensing_range() const override { return 3.0; }
  double count_radius() const override { return 7.5; }
  Command command(const Observation& obs, std::span<double>) const override {
    if (obs.id == 0) {
      std::lock_guard<std::mutex> lock(counts_mutex);
      counts_seen.assign(obs.targets.begin(), obs.targets.end());
    }
    return {{}, -1};
  }
};

const bool count_spy_registered = register_test_controller<CountSpy>("count-spy", "records the targets' counts (tests)");

}  // namespace

TEST(TargetCounts, TheGridsRowsMissNoAgentWithinTheCountRadius) {
  // 80 targets at uneven places, each with 120 agents on its count circle
  // (7.5 m, every 3 degrees, the axes included) a few ulps either side of
  // it, amid a random crowd; cells of a few metres. Every target's nearby
  // count (1 thread, and 2, where the targets are split between them)
  // equals the count over all agents. (A row's range 1 % short fails it.)
  Rng rng(97);
  std::ostringstream y;
  y.precision(17);
  y << "name: counts\nsteps: 3\nseed: 1\narena: {width: 400, height: 400}\ncontroller: {name: count-spy}\n";
  y << "targets: {motion: stationary, positions: [";
  std::vector<Vec2> targets;
  for (int t = 0; t < 80; ++t) {
    const Vec2 p{20.0 + 45.0 * (t % 8) + rng.uniform(0, 5), 20.0 + 36.0 * (t / 8) + rng.uniform(0, 5)};
    targets.push_back(p);
    y << (t ? ", " : "") << "[" << p.x << ", " << p.y << "]";
  }
  y << "]}\nagents: {radius: 0.05, positions: [";
  std::vector<Vec2> placed;
  for (const Vec2 t : targets)
    for (int k = 0; k < 120; ++k) {
      // (Every 3 degrees, jittered except on the axes.)
      const double a = k * std::numbers::pi / 60 + (k % 30 ? rng.uniform(-0.01, 0.01) : 0.0);
      double r = 7.5;
      for (int u = static_cast<int>(rng.uniform(-3, 4)); u != 0; u += u > 0 ? -1 : 1) r = std::nextafter(r, u > 0 ? 10.0 : 0.0);
      placed.push_back({t.x + r * std::cos(a), t.y + r * std::sin(a)});
    }
  // A crowd, none overlapping another.
  while (placed.size() < 80 * 120 + 600) {
    const Vec2 p{rng.uniform(1, 399), rng.uniform(1, 399)};
    if (std::all_of(placed.begin(), placed.end(), [&](Vec2 q) { return norm(q - p) > 0.2; })) placed.push_back(p);
  }
  for (size_t i = 0; i < placed.size(); ++i) y << (i ? ", " : "") << "[" << placed[i].x << ", " << placed[i].y << "]";
  y << "]}\n";
  const LoadedScenario l = parse_scenario(y.str(), "counts.yaml");
  for (const int threads : {1, 2}) {
    Simulation sim(l.scene, 1, SimulationOptions{threads, NeighbourSearch::grid});
    sim.step();
    const State& s = sim.state();
    ASSERT_EQ(counts_seen.size(), targets.size());
    int on_edge = 0;
    for (const TargetView& t : counts_seen) {
      int nearby = 0;
      for (int i = 0; i < s.agent_count(); ++i) {
        const Vec2 d = s.position_of(i) - t.position;
        nearby += d.x * d.x + d.y * d.y < 7.5 * 7.5;
        on_edge += std::abs(norm(d) - 7.5) < 1e-12;
      }
      EXPECT_EQ(t.nearby, nearby) << "target " << t.id << ", " << threads << " thread(s)";
    }
    EXPECT_GT(on_edge, 8000);
  }
}
