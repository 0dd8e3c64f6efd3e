// The benchmark's named fixed scenes, shared by the benchmark program.
#pragma once

#include <string>
#include <vector>

#include "entrap/scenario.hpp"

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

// Density of the swarm scenes: one agent per this many square metres.
inline constexpr double area_per_agent = 400.0;

}  // namespace entrap::bench
