#include "scenes.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "entrap/random.hpp"

namespace entrap::bench {

namespace {

// A square arena with `agents` agents at one per area_per_agent m^2, 10 Levy
// targets, and `obstacles` obstacles (alternating circles of radius 6 m and
// 10 m squares) at fixed random places.
std::string swarm_yaml(int agents, int obstacles) {
  const double side = std::sqrt(area_per_agent * agents);
  std::ostringstream y;
  y.precision(17);
  y << "name: bench\nsteps: 1000\nseed: 1\n";
  y << "arena: {width: " << side << ", height: " << side << "}\n";
  y << "agents: {count: " << agents << ", min_spacing: 6}\n";
  y << "targets: {count: 10, speed: 1.8}\n";
  y << "obstacles:\n";
  Rng rng(12345);
  for (int k = 0; k < obstacles; ++k) {
    const double x = rng.uniform(20, side - 20), yy = rng.uniform(20, side - 20);
    if (k % 2 == 0) {
      y << "  - circle: {center: [" << x << ", " << yy << "], radius: 6}\n";
    } else {
      y << "  - polygon: [[" << x - 5 << ", " << yy - 5 << "], [" << x + 5 << ", " << yy - 5 << "], [" << x + 5 << ", " << yy + 5 << "], ["
        << x - 5 << ", " << yy + 5 << "]]\n";
    }
  }
  if (obstacles == 0) y << "  []\n";
  return y.str();
}

}  // namespace

const std::vector<BenchScene>& bench_scenes() {
  static const std::vector<BenchScene> scenes = {
      {"paper", "paper-two-targets: 12 agents, 2 targets, 250 m x 250 m", true},
      {"swarm_1k", "1,000 agents, 10 targets, 10 obstacles", true},
      {"swarm_10k", "10,000 agents, 10 targets, 100 obstacles", true},
      {"swarm_100k", "100,000 agents, 10 targets, 1,000 obstacles", false},
      {"swarm_1m", "1,000,000 agents, 10 targets, 10,000 obstacles", false},
      {"obstacles_1k", "1,000 agents, 10 targets, 1,000 obstacles (10x denser)", true},
      // Geodesic navigation (docs/guides/navigation.md): its cost on the open scene
      // and on a maze, against the direct mode.
      {"paper_geodesic", "paper-two-targets, AGENT geodesic navigation", false},
      {"maze_direct", "maze-serpentine: 12 agents, 2 Levy targets, AGENT direct", false},
      {"maze_geodesic", "maze-serpentine: 12 agents, 2 Levy targets, AGENT geodesic", false},
      // The learned decision (issue 41) against the linear rule it replaces:
      // bench/crowd-200-10.yaml with the Seq decision alone.
      {"crowd_linear", "crowd-200-10: 200 agents, 10 targets, the Seq decision alone (linear)", false},
      {"crowd_mlp", "crowd-200-10 with decision.model mlp: five factors, 8 relu neurons, deciding as crowd_linear", false},
      // ... and at five times the targets and agents (where the linear rule
      // searches the targets' grids and the network scores every target).
      {"crowd50_linear", "scenarios/allocation/crowd-1000-50.yaml: 1000 agents, 50 targets, the Seq decision alone", false},
      {"crowd50_mlp", "crowd-1000-50 with the network of crowd_mlp, deciding as crowd50_linear", false},
  };
  return scenes;
}

LoadedScenario make_bench_scene(const std::string& name, const std::vector<std::string>& overrides) {
  if (name == "paper") return load_scenario("paper-two-targets", overrides);
  if (name == "swarm_1k") return parse_scenario(swarm_yaml(1000, 10), name, overrides);
  if (name == "swarm_10k") return parse_scenario(swarm_yaml(10000, 100), name, overrides);
  if (name == "swarm_100k") return parse_scenario(swarm_yaml(100000, 1000), name, overrides);
  if (name == "swarm_1m") return parse_scenario(swarm_yaml(1000000, 10000), name, overrides);
  if (name == "obstacles_1k") return parse_scenario(swarm_yaml(1000, 1000), name, overrides);
  auto with = [&](std::vector<std::string> sets) {
    sets.insert(sets.end(), overrides.begin(), overrides.end());
    return sets;
  };
  if (name == "paper_geodesic") return load_scenario("paper-two-targets", with({"controller.agent.navigation=geodesic"}));
  if (name == "maze_direct") return load_scenario("maze-serpentine", with({"controller.agent.navigation=direct"}));
  if (name == "maze_geodesic") return load_scenario("maze-serpentine", with({"controller.agent.navigation=geodesic"}));
  const std::string crowd = ENTRAP_BENCH_DIR "/crowd-200-10.yaml";
  const std::string crowd50 = ENTRAP_BENCH_DIR "/../scenarios/allocation/crowd-1000-50.yaml";
  const bool at50 = name == "crowd50_linear" || name == "crowd50_mlp";
  if (name == "crowd_linear" || name == "crowd50_linear")
    return load_scenario(at50 ? crowd50 : crowd, with({"controller.agent.decision.allocation=seq"}));
  if (name == "crowd_mlp" || name == "crowd50_mlp") {
    // A network that decides as the linear rule (a r + b N, a = 1, b = 20)
    // does, so that both runs move alike and the difference is the
    // decision's cost: neuron 0 is 1000 + a r + b N (32 x r / 32, 160 x
    // N / 8), the output that neuron less 1000; the other seven neurons are
    // computed and weighted 0. 5 x 8 + 8 + 8 + 1 = 57 weights.
    std::vector<double> w(57, 0.0);
    w[0] = 32.0, w[1] = 160.0, w[40] = 1000.0, w[48] = 1.0, w[56] = -1000.0;
    for (int k = 5; k < 40; ++k) w[k] = (k % 7 - 3) / 4.0;
    std::string list;
    for (const double v : w) list += (list.empty() ? "" : ", ") + std::to_string(v);
    return load_scenario(at50 ? crowd50 : crowd, with({"controller.agent.decision.allocation=seq", "controller.agent.decision.model=mlp",
                                                       "controller.agent.decision.mlp={hidden: [8], weights: [" + list + "]}"}));
  }
  std::string allowed;
  for (const BenchScene& b : bench_scenes()) allowed.append(allowed.empty() ? "" : ", ").append(b.name);
  throw std::runtime_error(std::string("unknown bench scene '").append(name).append("' (allowed: ").append(allowed).append(")"));
}

WholeRunStart start_whole_run(const LoadedScenario& scenario, int threads, bool indicators) {
  WholeRunStart w;
  w.sim = std::make_unique<Simulation>(scenario.scene, 1, SimulationOptions{threads, NeighbourSearch::grid});
  if (indicators) {
    w.indicators.emplace(scenario.indicators, scenario.scene->agent_count(), scenario.scene->target_count());
    w.indicators->set_threads(threads);
  }
  return w;
}

}  // namespace entrap::bench
