// One run: a scene, a state, and the two-phase step.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/scene.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

class ThreadTeam;  // (internal: the threads of a step)

// The cores this process may use: `affinity`, the CPUs in its affinity mask
// (taskset, mpirun's binding, Slurm's); `quota`, its cgroup's CPU quota in
// cores (containers, Slurm; 0 when none); `usable`, the smaller of the two
// (the quota rounded up), at least 1.
struct CoreCount {
  int affinity = 1;
  double quota = 0.0;
  int usable = 1;
};
CoreCount available_cores();

// The threads to use for a request: `requested`, or every usable core
// (available_cores()) for 0 or less; 1 without OpenMP.
int resolve_threads(int requested);

struct SimulationOptions {
  int threads = 1;                                 // threads for phase 1 (0: all cores); results never depend on it
  NeighbourSearch search = NeighbourSearch::grid;  // all_pairs is the reference
  // With more than one thread: run stretches of steps on one thread while
  // the full team is measured slower (a busy machine, where a descheduled
  // thread holds up every barrier); probed again now and then. Never
  // changes a result.
  bool adapt_threads = true;
};

// How a simulation used its threads: the team asked for (resolved), how
// long its waits spin before they sleep (microseconds), whether it adapts,
// the steps run and those run on one thread.
struct ExecutionReport {
  int threads = 1;
  double spin_us = 0.0;
  bool adaptive = false;
  std::int64_t steps = 0;
  std::int64_t one_thread_steps = 0;
};

// Fills a packet's per-target reductions (committed, nearby) and the
// controller's prepare_step() values from its poses (x, y, target and the
// targets' positions must be set).
void complete_packet(const Scene& scene, PoseSnapshot& packet);

// The command of agent `self` (an index of the packet) from a packet of
// measured poses, as phase 1 computes it: neighbours within the sensing
// range in id order. `own_target` is the agent's committed target; memory
// and next_memory its controller memory; `buffer` is scratch space. Used by
// the sensing model and by `entrap robots`.
Command command_from_packet(const Scene& scene, const PoseSnapshot& packet, int self, int own_target, std::span<const double> memory,
                            std::span<double> next_memory, std::vector<NeighbourView>& buffer);

// What a step's phase 1 knows of the state it starts from, for the
// indicators of that state (Simulation::step(before_move); valid during the
// call only).
struct StepCensus {
  std::int64_t step = -1;  // the state's step (-1: none taken)
  // The closest agents, as phase 1 met them: every pair closer than the
  // sensing range is a pair of neighbours there, so the smallest distance
  // is exact when it is below that range (and the pairs closer than `touch`
  // are all counted when touch is not above it).
  double touch = 0.0;  // metres: `touching` counts the pairs closer than this
  bool exact = false;  // min_distance and touching are the state's own
  double min_distance = std::numeric_limits<double>::infinity();  // metres
  int touching = 0;                                                // pairs
  // The step's cells, when it has them: the state's slots sorted by cell
  // (row-major) of the state's own positions, cell (x, y) holding slots
  // [cell_start[y * nx + x], cell_start[y * nx + x + 1]); cells of 1 / inv_w
  // by 1 / inv_h metres from (0, 0), positions outside the grid in its edge
  // cells.
  const std::int32_t* cell_start = nullptr;  // nx * ny + 1 offsets (null: no cells)
  int nx = 1, ny = 1;
  double inv_w = 1.0, inv_h = 1.0;  // 1 / m
  // Per target, when set_target_census() asked for them (null otherwise):
  // the agents within `count_radius` of it, of those the ones committed to
  // it, and the sectors (of `sectors` around it) that agents within
  // `sector_radius` occupy, of the state's own positions (as Indicators
  // counts them: it reads them instead of counting again).
  const std::int32_t* near = nullptr;            // one per target
  const std::int32_t* near_committed = nullptr;  // one per target
  const std::int32_t* occupied = nullptr;        // one per target
  const std::int32_t* committed = nullptr;       // one per target: the agents committed to it, anywhere
  double count_radius = 0.0, sector_radius = 0.0;  // metres
  int sectors = 0;
  int cx(double x) const { return clamp_index(x * inv_w, nx); }
  int cy(double y) const { return clamp_index(y * inv_h, ny); }
  // (The step's own clamp of int(v) to [0, n - 1], compared as doubles
  // first so that far points do not overflow the int.)
  static int clamp_index(double v, int n) {
    if (!(v >= 1.0)) return 0;
    if (v >= n - 1) return n - 1;
    return static_cast<int>(v);
  }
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
  // The same step, calling before_move(state, census) between the two
  // phases: `state` is still the last step's state (its slots re-sorted,
  // nothing else changed) and `census` its closest pairs when set_pair_census()
  // asked for them (not exact with failures or the sensing model: phase 1
  // then meets other poses). Indicators use it (IndicatorFeed).
  void step(const std::function<void(const State&, const StepCensus&)>& before_move);
  // Has phase 1 take the pair census in the steps given a before_move: the
  // smallest distance between two agents of the step's snapshot and the
  // pairs closer than `touch` metres, from the pairs it meets anyway (0:
  // none taken, the default).
  void set_pair_census(double touch) { census_touch_ = touch > 0.0 ? touch : 0.0; }
  // Has the step's per-target counts, in the steps given a before_move,
  // also take the indicators' per-target counts (StepCensus::near and the
  // rest) for these radii (metres) and sectors (1 to 360), in the same
  // pass over the agents near each target; not with failures, nor for
  // swarms of 64 or fewer (no cells). A count radius of 0: none taken (the
  // default).
  void set_target_census(double count_radius, double sector_radius, int sectors);
  // Advances n steps.
  void run(std::int64_t n) {
    for (std::int64_t k = 0; k < n; ++k) step();
  }

  // The team the next step runs on (1 to the threads asked for).
  int team() const;
  // The threads the steps run on (internal: shared with the indicators).
  std::shared_ptr<ThreadTeam> thread_team() const;
  // How the steps so far used their threads.
  ExecutionReport execution() const;

  const State& state() const { return state_; }
  // Replaces the state (a copy of this run's, for example, to replay from
  // it); it must have the scene's agent and target counts.
  void set_state(State state);
  const Scene& scene() const { return *scene_; }
  std::shared_ptr<const Scene> scene_ptr() const { return scene_; }

 private:
  void step_on_team(const std::function<void(const State&, const StepCensus&)>& before_move);
  struct Workspace;
  std::shared_ptr<const Scene> scene_;
  SimulationOptions options_;
  double census_touch_ = 0.0;
  double census_count_radius_ = 0.0, census_sector_radius_ = 0.0;
  int census_sectors_ = 0;
  State state_;
  std::unique_ptr<Workspace> work_;
};

}  // namespace entrap

ENTRAP_PUBLIC_END
