// entrap_step_time: the fastest and the median cost of a step of one bench
// scene, over many short samples. On a shared machine the minimum of many
// short samples is the steadiest measure for comparing two builds of the
// code (run both, interleaved); the benchmark program's table is what
// docs/journal/performance.md quotes.
//
// Usage: entrap_step_time [SCENE [SAMPLES [THREADS [ADAPT]]]]
//   (defaults swarm_10k 200 1 1; ADAPT 0 turns the team governor off). Prints "min median" in ns per agent-step.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "entrap/simulation.hpp"
#include "scenes.hpp"

int main(int argc, char** argv) {
  using namespace entrap;
  try {
    const std::string name = argc > 1 ? argv[1] : "swarm_10k";
    const int samples = argc > 2 ? std::atoi(argv[2]) : 200;
    const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
    const bool adapt = argc > 4 ? std::atoi(argv[4]) != 0 : true;
    if (samples < 1 || threads < 1) {
      std::fprintf(stderr, "entrap_step_time: SAMPLES and THREADS must be positive integers\n");
      return 2;
    }
    const LoadedScenario scene = bench::make_bench_scene(name);
    SimulationOptions so{threads, NeighbourSearch::grid};
    so.adapt_threads = adapt;
    Simulation sim(scene.scene, 1, so);
    // As the benchmark program: three warm-up steps, then every sample
    // restarts from the same state and times two steps.
    for (int i = 0; i < 3; ++i) sim.step();
    const State start = sim.state();
    const double agents = start.agent_count();
    std::vector<double> ns;
    for (int k = 0; k < samples; ++k) {
      sim.set_state(start);
      const auto t0 = std::chrono::steady_clock::now();
      sim.step();
      sim.step();
      const auto t1 = std::chrono::steady_clock::now();
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / (2.0 * agents));
    }
    std::sort(ns.begin(), ns.end());
    std::printf("%.1f %.1f\n", ns.front(), ns[ns.size() / 2]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "entrap_step_time: %s\n", e.what());
    return 2;
  }
}
