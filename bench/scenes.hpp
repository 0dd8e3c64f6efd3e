// The benchmark's named fixed scenes, shared by the benchmark program.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "entrap/indicators.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"

namespace entrap::bench {

struct BenchScene {
  std::string name;
  std::string description;
  bool reference = false;  // also timed with the all-pairs reference
};

// Every named scene, in table order.
const std::vector<BenchScene>& bench_scenes();

// Builds the scene `name` (swarm_1k ... swarm_1m, obstacles_1k, paper).
LoadedScenario make_bench_scene(const std::string& name, const std::vector<std::string>& overrides = {});

// A whole run from placement (seed 1, the grid search), with the
// indicators (on `threads` threads, nothing added yet: an IndicatorFeed
// adds step 0 during the first step) when asked for.
struct WholeRunStart {
  std::unique_ptr<Simulation> sim;
  std::optional<Indicators> indicators;
};
WholeRunStart start_whole_run(const LoadedScenario& scenario, int threads, bool indicators);

// Density of the swarm scenes: one agent per this many square metres.
inline constexpr double area_per_agent = 400.0;

}  // namespace entrap::bench
