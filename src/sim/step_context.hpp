// What every stage of the step reads and writes: the workspace kept between
// steps, the step's context, the velocity chain, and the stages themselves,
// each with the file that holds it. Simulation::step_on_team
// (simulation.cpp) calls them in order; docs/architecture.md has the map.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/scene.hpp"
#include "entrap/simulation.hpp"
#include "entrap/state.hpp"
#include "internal/lanes.hpp"
#include "internal/team_governor.hpp"
#include "sim/events.hpp"
#include "sim/neighbours.hpp"
#include "sim/parallel.hpp"

namespace entrap::stage {

// Agents whose commands are asked of the controller at once.
constexpr int command_batch = 16;

// What the step keeps between steps so that it allocates nothing: per-slot
// scratch, per-thread buffers and counters, the grid and the balance.
struct StepWorkspace {
  LargeVector<Vec2> desired;              // by slot
  std::vector<std::int32_t> next_target;  // by slot (swapped with the state's)
  std::vector<double> next_memory;        // by slot
  std::vector<double> seen_heading;       // by slot: the measured heading (differential model with sensing)
  std::vector<std::int32_t> next_age;     // by id: packet ages (sensing model)
  std::vector<TargetView> targets;
  std::vector<double> step_values;                     // the controller's prepare_step() output
  std::vector<std::int32_t> tally;                     // committed-agent counts per target
  std::vector<std::vector<NeighbourView>> neighbours;  // one buffer per thread
  std::vector<std::vector<std::uint64_t>> keys;        // per thread: order keys of the all-pairs reference
  std::vector<std::int64_t> contacts, held, warnings;  // one counter per thread
  std::vector<double> penetration;                     // per thread: the largest avoided, m
  std::vector<PairTally> pair_tally;                   // per thread: the pair census (when taken)
  std::vector<std::int32_t> census_near, census_both, census_occupied, census_committed;  // per target: the target census (when taken)
  // Local information and failures (commands_extended): the step's
  // communication links, and per thread the targets an agent knows, their
  // step values (cached for the lists met this step) and BFS scratch.
  CommLinks links;
  struct KnownCache {
    static constexpr size_t size = 16;  // lists kept (then the oldest is replaced)
    std::int64_t step = -1;
    size_t next = 0;  // the entry replaced next once full
    std::vector<std::vector<TargetView>> lists;
    std::vector<std::vector<double>> values;
  };
  std::vector<std::vector<TargetView>> known;
  std::vector<KnownCache> known_cache;
  std::vector<std::vector<std::int32_t>> scratch;
  AgentGrid grid;
  Reorder reorder;
  Balance balance;
  int threads = 1;  // this step's team (governor.team(), at most the threads asked for)
  int full_threads = 1;
  TeamGovernor governor;
  std::shared_ptr<ThreadTeam> team;  // full_threads threads, shared with the indicators (IndicatorFeed)
};

// One step's view of the run: what every stage reads.
struct StepContext {
  const Scene& scene;
  const Controller& controller;
  State& s;
  StepWorkspace& w;
  int n, nt, mem;
  double range2;      // the controller's sensing range, squared
  bool use_grid;      // neighbours through the grid (else every slot)
  bool keyed;         // neighbours in (cell, id) order (else id order)
  bool sensing;       // agents act on the sensing model's packets
  bool differential;  // the differential-drive model
  bool failures;      // the scene has failures (some agents may not work)
  bool census;        // phase 1 takes the pair census
  // The target census (count_targets takes it when sectors > 0).
  double census_cr, census_sr;  // m
  int census_sectors;
};

// The velocity limits that need only the agent's own command and velocity
// (phase 1 applies them as soon as a command is known).
struct VelocityChain {
  const StepContext& c;
  double v_limit, a_max;
  // The wish, finite (else zero, and counted) ...
  [[gnu::always_inline]] Vec2 finite_wish(int k, int tid) const {
    const Vec2 want = c.w.desired[k];
    if (std::isfinite(want.x) && std::isfinite(want.y)) return want;
    ++c.w.warnings[tid];
    return Vec2{};
  }
  // ... and within the speed limit.
  [[gnu::always_inline]] Vec2 wish(int k, int tid) const { return clip_norm(finite_wish(k, tid), v_limit); }
  // Holonomic agents: the new velocity (acceleration, then speed limit),
  // written over the wish it came from.
  [[gnu::always_inline]] void accelerate(int k, int tid) const {
    c.w.desired[k] = c.scene.agent.accelerate(c.s.velocity(k), finite_wish(k, tid));
  }
  // The same for the batch's slots [k0, k1): a short loop of chains (three
  // roots and divisions each), which the processor overlaps.
  void accelerate_batch(int k0, int k1, int tid) const {
    int k = k0;
#if defined(__SSE2__)
    // Two agents per register: the velocity chain's roots and divisions
    // are what the processor is short of.
    const __m128d vl = _mm_set1_pd(v_limit), am = _mm_set1_pd(a_max);
    for (; k + 1 < k1; k += 2) {
      const Vec2 want0 = finite_wish(k, tid), want1 = finite_wish(k + 1, tid);
      __m128d x = _mm_set_pd(want1.x, want0.x), y = _mm_set_pd(want1.y, want0.y);
      lanes::clip_norm(x, y, vl);
      const __m128d vx = _mm_loadu_pd(c.s.vx.data() + k), vy = _mm_loadu_pd(c.s.vy.data() + k);
      __m128d dx = _mm_sub_pd(x, vx), dy = _mm_sub_pd(y, vy);
      lanes::clip_norm(dx, dy, am);
      x = _mm_add_pd(vx, dx);
      y = _mm_add_pd(vy, dy);
      lanes::clip_norm(x, y, vl);
      _mm_storeu_pd(&c.w.desired[k].x, lanes::first_of(x, y));
      _mm_storeu_pd(&c.w.desired[k + 1].x, lanes::second_of(x, y));
    }
#endif
    for (; k < k1; ++k) accelerate(k, tid);
  }
};

// ---- The stages, in the order the step runs them ----

// Stage 1, the grid (neighbours.cpp): sort_slots, declared in neighbours.hpp.

// Stage 2, the census (census.cpp): the step's per-target reductions,
// committed agents and agents within the controller's count radius (and
// the indicators' target census when it is asked for) ...
void count_targets(const StepContext& c);
// ... the pair tallies zeroed before phase 1 (touch in metres) ...
void start_pair_census(StepWorkspace& w, double touch);
// ... and after phase 1, what before_move is shown: the closest pairs, the
// target census and the step's cells.
StepCensus step_census(const StepContext& c, double touch);

// Stage 3, sensing (sensing.cpp): this step's packet of measured poses
// (the sensing model) ...
void record_packet(const Scene& scene, State& s);
// ... the step values of the targets an agent knows (local information),
// cached per thread ...
std::span<const double> known_values(const StepContext& c, StepWorkspace::KnownCache& cache, const std::vector<TargetView>& known);
// ... and the drive of an agent that knows no target (m/step).
Vec2 search_drive(const StepContext& c, int k);

// Stage 4, phase 1 (commands.cpp): every agent's command from the frozen
// snapshot, with the velocity chain, by the path the scene needs.
void compute_commands(const StepContext& c, const VelocityChain& chain);

// Stage 5, phase 2 (moves.cpp): every agent's swept move, and the step's
// per-thread counters.
void move_agents(const StepContext& c, const VelocityChain& chain);
void clear_counters(StepWorkspace& w);
void add_counters(const StepWorkspace& w, State& s);

}  // namespace entrap::stage
