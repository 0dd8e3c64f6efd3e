// One run: a scene, a state, and the two-phase step.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/scene.hpp"
#include "entrap/state.hpp"

namespace entrap {

struct SimulationOptions {
  int threads = 1;  // threads for phase 1 (0: all cores); results never depend on it
  NeighbourSearch search = NeighbourSearch::grid;  // all_pairs is the reference
};

class Simulation {
 public:
  // Places agents and targets for `seed` (throws PlacementError).
  Simulation(std::shared_ptr<const Scene> scene, std::uint64_t seed, SimulationOptions options = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // Advances one step:
  //  phase 1: every agent's command from the frozen snapshot (in parallel);
  //  phase 2: speed and acceleration limits, agents move, targets move.
  void step();
  // Advances n steps.
  void run(std::int64_t n) {
    for (std::int64_t k = 0; k < n; ++k) step();
  }

  const State& state() const { return state_; }
  // Replaces the state (a copy of this run's, for example, to replay from
  // it); it must have the scene's agent and target counts.
  void set_state(State state);
  const Scene& scene() const { return *scene_; }
  std::shared_ptr<const Scene> scene_ptr() const { return scene_; }

 private:
  struct Workspace;
  std::shared_ptr<const Scene> scene_;
  SimulationOptions options_;
  State state_;
  std::unique_ptr<Workspace> work_;
};

}  // namespace entrap
