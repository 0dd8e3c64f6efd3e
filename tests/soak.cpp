// The soak: every built-in scenario x every controller x N seeds, and N
// random scenes (random obstacles, counts, speeds, sensing effects), each
// run checked step by step against the invariants of the property tests
// (tests/invariants.hpp) and its indicators computed twice, online and from
// its trace, which must agree. Not a test of the suite (it takes minutes):
// scripts/soak.sh N runs it and prints the tally; docs/journal/reliability.md keeps
// the last result.
// Usage: entrap_soak SEEDS [STEPS] [THREADS]
#include <unistd.h>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/indicators.hpp"
#include "entrap/random.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "invariants.hpp"

using namespace entrap;

namespace {

// A random scene made to break things: star-shaped polygons with thin
// spikes and small circles, 5 to 60 agents at 1 to 15 m/step, 1 to 4
// targets (Levy, stationary or evasive), sometimes noisy, late or lossy
// sensing, AGENT or GRN.
std::string random_scene(std::uint64_t seed, int steps) {
  Rng r(seed * 7919 + 17);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * r.uniform(); };
  const auto pick = [&](int n) { return static_cast<int>(std::min<double>(n - 1, std::floor(r.uniform() * n))); };
  std::ostringstream y;
  y.precision(17);
  y << "name: random-" << seed << "\nsteps: " << steps << "\narena: {width: 200, height: 200}\nobstacles:\n";
  const int obstacles = 2 + pick(12);
  for (int o = 0; o < obstacles; ++o) {
    const double cx = uniform(30, 170), cy = uniform(30, 170);
    if (r.uniform() < 0.3) {
      y << "  - circle: {center: [" << cx << ", " << cy << "], radius: " << uniform(0.05, 8) << "}\n";
      continue;
    }
    const int n = 4 + pick(6);
    y << "  - polygon: [";
    for (int k = 0; k < n; ++k) {
      const double a = 2 * 3.14159265358979 * (k + uniform(-0.4, 0.4)) / n, d = uniform(0.3, 20);
      y << (k ? ", " : "") << "[" << cx + d * std::cos(a) << ", " << cy + d * std::sin(a) << "]";
    }
    y << "]\n";
  }
  const double v = std::vector<double>{1, 4, 8, 15}[pick(4)];
  const std::string controller = pick(2) ? "grn" : "agent";
  y << "agents: {count: " << 5 + pick(56) << ", clearance: 0.5, v_limit: " << v << ", a_max: " << uniform(0.5, 30);
  // A quarter of the scenes with failing agents (and, below, without the tracker model).
  const bool failures = pick(4) == 0;
  if (failures)
    y << ", failures: {mode: " << (pick(2) ? "stop" : "vanish") << ", fraction: " << uniform(0, 0.6) << ", at_step: " << pick(steps)
      << ", probability: " << uniform(0, 0.01) << "}";
  y << "}\n";
  // Levy, stationary or evasive targets (fleeing the agents it sees).
  const int motion = pick(4);
  // A fifth of AGENT's scenes with 48 to 80 targets: the targets' grid.
  const bool many = controller == "agent" && pick(5) == 0;
  y << "targets: {count: " << (many ? 48 + pick(33) : 1 + pick(4)) << ", clearance: 8, speed: " << uniform(0, 2)
    << (motion == 0   ? ", motion: stationary"
        : motion == 1 ? ", motion: evade, evade: {perception_radius: "
                      : ", motion: levy");
  if (motion == 1) y << uniform(5, 60) << "}";
  y << "}\n";
  // The tracker model, or local information (a quarter), or neither.
  const int sensing = pick(4);
  if (sensing == 0 && !failures)
    y << "sensing: {position_noise: " << uniform(0, 0.5) << ", latency: " << pick(4) << ", loss: " << uniform(0, 0.3) << "}\n";
  if (sensing == 1)
    y << "sensing: {target_range: " << uniform(5, 150) << ", comm_range: " << uniform(3, 100) << ", hops: " << 1 + pick(3) << "}\n";
  y << "controller: {name: " << controller;
  if (controller == "grn") y << ", grn: {speed: " << 0.9 * v << "}";
  // A third of AGENT's scenes with geodesic navigation (issue 16).
  if (controller == "agent" && pick(3) == 0) y << ", agent: {navigation: geodesic, navigation_clearance: " << uniform(0.05, 6) << "}";
  y << "}\n";
  return y.str();
}

struct Tally {
  std::atomic<std::int64_t> runs{0}, steps{0}, unplaceable{0}, contacts{0};
  std::mutex m;
  std::vector<std::string> violations;
  void fail(const std::string& what) {
    const std::lock_guard<std::mutex> lock(m);
    violations.push_back(what);
  }
};

// One run: the invariants every step, the indicators online and from the trace.
void soak_one(const LoadedScenario& l, std::uint64_t seed, int steps, Tally& tally) {
  const std::string where = l.scene->name + " (" + l.resolved["controller"]["name"].get<std::string>() + ") seed " + std::to_string(seed);
  std::ostringstream trace_text;
  TraceWriter trace(trace_text);
  std::unique_ptr<Indicators> online;
  State last;
  std::string broken;
  try {
    broken = test::first_violation(l.scene, seed, steps, false, [&](const State& s) {
      if (!online) online = std::make_unique<Indicators>(l.indicators, s.agent_count(), static_cast<int>(s.targets.size()));
      online->add(s);
      trace.write(s);
      last = s;
    });
  } catch (const PlacementError&) {
    ++tally.unplaceable;
    return;
  } catch (const std::exception& e) {
    tally.fail(where + ": threw " + e.what());
    return;
  }
  ++tally.runs;
  tally.steps += steps;
  tally.contacts += last.contacts;
  if (!broken.empty()) {
    tally.fail(where + ": " + broken);
    return;
  }
  // The same indicators from the trace as a reader sees it.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("entrap_soak_" + std::to_string(::getpid()) + "_" + std::to_string(seed) + "_" +
                                                std::to_string(std::hash<std::string>{}(where)) + ".csv");
  std::ofstream(file, std::ios::binary) << trace_text.str();
  Indicators offline(l.indicators, last.agent_count(), static_cast<int>(last.targets.size()));
  try {
    read_trace(file.string(), last.agent_count(), static_cast<int>(last.targets.size()), [&](const State& s) { offline.add(s); });
  } catch (const std::exception& e) {
    tally.fail(where + ": its trace does not read back: " + e.what());
  }
  std::filesystem::remove(file);
  if (online->summary() != offline.summary()) tally.fail(where + ": the online and the trace-based indicators differ");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: entrap_soak SEEDS [STEPS] [THREADS]\n");
    return 2;
  }
  const std::int64_t seeds = std::atoll(argv[1]);
  const int steps = argc > 2 ? std::atoi(argv[2]) : 300;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 0;
  const auto start = std::chrono::steady_clock::now();
  // The jobs: (scenario text or built-in, controller) x seeds, then the random scenes.
  std::vector<LoadedScenario> scenes;
  for (const auto& b : builtin_scenarios())
    for (const auto& c : controller_registry()) {
      std::vector<std::string> sets = {"controller.name=" + c.name, "steps=" + std::to_string(steps)};
      // GRN runs at a_max 8 everywhere here (docs/results/experiments.md), except on the robots.
      if (c.name == "grn" && b.name != "epuck-arena") sets.push_back("agents.a_max=8");
      // On the robots GRN's constant speed must stay under their top speed (12.9 mm per period).
      if (c.name == "grn" && b.name == "epuck-arena") sets.push_back("controller.grn.speed=0.0115");
      scenes.push_back(parse_scenario(std::string(b.text), "builtin:" + b.name, sets));
    }
  const std::int64_t fixed = static_cast<std::int64_t>(scenes.size()) * seeds, jobs = fixed + seeds;
  Tally tally;
  std::atomic<std::int64_t> done{0};
#pragma omp parallel for schedule(dynamic) num_threads(resolve_threads(threads))
  for (std::int64_t j = 0; j < jobs; ++j) {
    if (j < fixed) {
      soak_one(scenes[j / seeds], static_cast<std::uint64_t>(1 + j % seeds), steps, tally);
    } else {
      const std::uint64_t seed = static_cast<std::uint64_t>(1 + j - fixed);
      try {
        soak_one(parse_scenario(random_scene(seed, steps), "random-" + std::to_string(seed) + ".yaml"), seed, steps, tally);
      } catch (const ScenarioError&) {
        ++tally.unplaceable;  // a random scene that does not validate (an obstacle over the border, ...)
      }
    }
    const std::int64_t d = ++done;
    if (d % 500 == 0) std::fprintf(stderr, "soak: %lld of %lld runs\n", static_cast<long long>(d), static_cast<long long>(jobs));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("soak: %lld seeds, %zu built-in scenario x controller pairs and %lld random scenes, %d steps each\n",
              static_cast<long long>(seeds), scenes.size(), static_cast<long long>(seeds), steps);
  std::printf("soak: %lld runs checked (%lld steps), %lld skipped as unplaceable or invalid, %lld contacts, %zu violations, %.1f s\n",
              static_cast<long long>(tally.runs.load()), static_cast<long long>(tally.steps.load()),
              static_cast<long long>(tally.unplaceable.load()), static_cast<long long>(tally.contacts.load()), tally.violations.size(),
              seconds);
  for (size_t i = 0; i < tally.violations.size() && i < 50; ++i) std::printf("  %s\n", tally.violations[i].c_str());
  return tally.violations.empty() ? 0 : 1;
}
