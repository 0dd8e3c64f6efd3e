// The paper's six indicators (section 4.2), plus decision switches, computed
// step by step from states: online during a run, or from a trace read back
// (the same code either way). Units: metres, steps.
#pragma once

#include "entrap/export.hpp"

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "entrap/geometry.hpp"
#include "entrap/indicator_params.hpp"
#include "entrap/json.hpp"
#include "entrap/params.hpp"
#include "entrap/simulation.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

class ThreadTeam;  // (internal: the threads of a step)

// The world-fixed sector (0 .. sectors - 1) of an agent at `offset`
// metres from a target (offset not zero): sector k spans the angles
// [k, k + 1) * 2 pi / sectors, counted from the x axis toward y; exactly
// min(sectors - 1, int(a / (2 pi / sectors))) with a = atan2 in [0, 2 pi).
int indicator_sector(Vec2 offset, int sectors);
// The same sector for each of offsets[0 .. n - 1] (metres, none zero),
// written to out[0 .. n - 1], as the indicators find it: from a table of
// pseudo-angle bins built once per sector count (1 to 360), two at a time
// where there are vector lanes (docs/reference/indicators.md).
void indicator_sectors(const Vec2* offsets, int n, int sectors, int* out);

// What one step shows.
struct StepIndicators {
  std::int64_t step = 0;
  std::vector<int> near;                   // per target: agents within count_radius
  std::vector<int> committed;              // per target: agents committed to it
  std::vector<int> near_committed;         // per target: both
  std::vector<int> occupied;               // per target: occupied sectors
  double min_distance = 0.0;               // smallest inter-agent distance, metres (inf with < 2 agents)
  int collisions = 0;                      // agent pairs closer than 2 body_radius
  double mean_velocity_correlation = 1.0;  // over working agents, from step 1 on
  int working = 0;                         // agents that work (all without failures)
};

// Accumulates the indicators over a run. Feed it the state at step 0, then
// after every step.
class Indicators {
 public:
  Indicators(IndicatorParams params, int agents, int targets);
  ~Indicators();
  Indicators(Indicators&&) noexcept;
  Indicators& operator=(Indicators&&) noexcept;

  // Adds the state of the next step (steps must come in order, from 0).
  // Costs O(agents + targets) per step (buckets of agents, no sort; the
  // buffers are kept, so after the first steps nothing is allocated).
  void add(const State& state);
  // The same, with what a step's phase 1 knows of the state
  // (Simulation::step(before_move), called with this state and its census):
  // when the census is exact and for this state's step and touch distance,
  // the smallest distance and the collisions come from it, and the
  // targets' queries read the step's cells when it has them, or the
  // step's per-target counts when it took them for these indicators'
  // radii and sectors (ask_target_census; the same values, not computed
  // again); else as add(state).
  void add(const State& state, const StepCensus& pairs);
  // The distance under which two agents collide (twice body_radius), metres:
  // the touch of the pair census these indicators can use.
  double touch_distance() const;
  // Asks `sim` for the per-target counts these indicators take
  // (Simulation::set_target_census with their radii and sectors), so that
  // add(state, census) reads them from the step's own pass over the agents
  // near each target instead of counting again (the same values).
  void ask_target_census(Simulation& sim) const;
  // The states added so far (the last one's step is last().step).
  std::int64_t states_added() const;
  // Threads add() may use (default 1); the values do not depend on it.
  void set_threads(int threads);
  int threads() const;
  // Runs the threads on `team` (the simulation's, so that one team serves
  // both; IndicatorFeed does it) instead of a team of their own.
  void share_team(std::shared_ptr<ThreadTeam> team);

  // Per-step values of the last state added.
  const StepIndicators& last() const;
  // Velocity correlation of each agent (by id) at the last step: cos of the
  // angle between v(t) and v(t-1); 1 when both are zero, 0 when one is.
  const std::vector<double>& velocity_correlation() const;

  // First step at which some target had all sectors occupied.
  std::optional<std::int64_t> first_one() const;
  // First step at which all targets had all sectors occupied at once.
  std::optional<std::int64_t> first_all() const;
  // First step at which each target was entrapped (per target).
  const std::vector<std::optional<std::int64_t>>& first_each() const;
  // First step by which every target had been entrapped at least once.
  std::optional<std::int64_t> first_all_each() const;
  // Mean path length of the agents (all of them, failed ones too) from step
  // 0 to first_all(), metres.
  std::optional<double> distance_to_entrap() const;

  // The run's summary (metrics.json): "never" where a run never entrapped.
  Json summary() const;
  // The per-step CSV header and one row for the last step.
  std::string csv_header() const;
  std::string csv_row() const;

 private:
  struct Impl;  // (src/metrics/indicators_impl.hpp)
  std::unique_ptr<Impl> impl_;
};

// Feeds a run's states to its indicators: each state during the step that
// follows it, with that step's census (the closest pair, the collisions
// and the cells around the targets then come from the step), and the last
// one when asked. The values are those of Indicators::add on each state.
// Step the simulation through the feed: a state stepped past otherwise is
// not added (the indicators then see a gap, as with `every`).
//   IndicatorFeed feed(sim, ind);
//   for (k = 0; k < steps; ++k) if (feed.step()) ... ind.last() ...;
//   if (feed.finish()) ... ind.last() ...;
class IndicatorFeed {
 public:
  // States whose step is a multiple of `every` (1 or more) are added, and
  // the one finish() is called on; sim's pair census is turned on.
  IndicatorFeed(Simulation& sim, Indicators& indicators, std::int64_t every = 1);
  // One step of the simulation, adding the state before it when that is
  // due and not added yet; true when it was added (last() shows it).
  bool step();
  // Adds the simulation's current state unless it is added already (the
  // run's last state); true when it was added.
  bool finish();

 private:
  Simulation& sim_;
  Indicators& ind_;
  std::int64_t every_;
  std::int64_t added_ = -1;  // the step of the last state added (-1: none)
  int threads_ = 1;          // the indicators' threads when the feed began
};

// metrics.json of a run: the indicators' summary and the contact counters
// of its final state (contact_counters, run_folder.hpp).
Json metrics_json(const Indicators& indicators, const State& final_state);

}  // namespace entrap

ENTRAP_PUBLIC_END
