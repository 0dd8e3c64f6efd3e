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
#include "entrap/json.hpp"
#include "entrap/large_pages.hpp"
#include "entrap/params.hpp"
#include "entrap/simulation.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

class ThreadTeam;  // (internal: the threads of a step)

struct IndicatorParams {
  double count_radius = 32.0;     // R_count: "agents near a target", metres
  int sectors = 6;                // world-fixed sectors around each target (1 to 360)
  double sector_radius = 32.0;    // radius of the sector circle, metres
  double body_radius = 0.5;       // collisions: two agents closer than twice this, metres
  double seconds_per_step = 0.0;  // the scene's control period (0: no times in seconds)
  // The scene has failures: only working agents are counted, and the
  // summary says who failed when (agents_failed, failures).
  bool failures = false;
  // The states added are every `every` steps apart (entrap run
  // --indicators-every): recorded in the summary's params when above 1.
  std::int64_t every = 1;
};

// The world-fixed sector (0 .. sectors - 1) of an agent at `offset`
// metres from a target (offset not zero): sector k spans the angles
// [k, k + 1) * 2 pi / sectors, counted from the x axis toward y; exactly
// min(sectors - 1, int(a / (2 pi / sectors))) with a = atan2 in [0, 2 pi).
int indicator_sector(Vec2 offset, int sectors);
// The same sector for each of offsets[0 .. n - 1] (metres, none zero),
// written to out[0 .. n - 1], as the indicators find it: from a table of
// pseudo-angle bins built once per sector count (1 to 360), two at a time
// where there are vector lanes (docs/indicators.md).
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
  double touch_distance() const { return 2.0 * params_.body_radius; }
  // Asks `sim` for the per-target counts these indicators take
  // (Simulation::set_target_census with their radii and sectors), so that
  // add(state, census) reads them from the step's own pass over the agents
  // near each target instead of counting again (the same values).
  void ask_target_census(Simulation& sim) const;
  // The states added so far (the last one's step is last().step).
  std::int64_t states_added() const { return steps_seen_; }
  // Threads add() may use (default 1); the values do not depend on it.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }
  // Runs the threads on `team` (the simulation's, so that one team serves
  // both; IndicatorFeed does it) instead of a team of their own.
  void share_team(std::shared_ptr<ThreadTeam> team) { team_ = std::move(team); }

  // Per-step values of the last state added.
  const StepIndicators& last() const { return last_; }
  // Velocity correlation of each agent (by id) at the last step: cos of the
  // angle between v(t) and v(t-1); 1 when both are zero, 0 when one is.
  const std::vector<double>& velocity_correlation() const { return corr_; }

  // First step at which some target had all sectors occupied.
  std::optional<std::int64_t> first_one() const { return first_one_; }
  // First step at which all targets had all sectors occupied at once.
  std::optional<std::int64_t> first_all() const { return first_all_; }
  // First step at which each target was entrapped (per target).
  const std::vector<std::optional<std::int64_t>>& first_each() const { return first_each_; }
  // First step by which every target had been entrapped at least once.
  std::optional<std::int64_t> first_all_each() const;
  // Mean path length of the agents (all of them, failed ones too) from step
  // 0 to first_all(), metres.
  std::optional<double> distance_to_entrap() const { return distance_to_entrap_; }

  // The run's summary (metrics.json): "never" where a run never entrapped.
  Json summary() const;
  // The per-step CSV header and one row for the last step.
  std::string csv_header() const;
  std::string csv_row() const;

 private:
  void add_state(const State& state, const StepCensus* pairs, const StepCensus* cells, const StepCensus* targets);
  IndicatorParams params_;
  int agents_, targets_;
  std::int64_t steps_seen_ = 0;
  StepIndicators last_;
  // Each agent's last step, together (one cache line per agent).
  struct Previous {
    double x = 0, y = 0, vx = 0, vy = 0, travelled = 0;
    int target = -1;
  };
  // (The per-agent arrays in large pages: docs/performance.md, "Whole runs".)
  LargeVector<Previous> prev_, prev_next_;  // by the last step's slot
  LargeVector<std::int32_t> last_slot_;     // by agent id: its slot in prev_ (-1: none yet)
  std::vector<double> corr_;                // by id
  LargeVector<double> corr_slot_;           // by this step's slot
  std::optional<std::int64_t> first_one_, first_all_;
  std::vector<std::optional<std::int64_t>> first_each_;
  std::optional<double> distance_to_entrap_;
  // Running sums for the summary.
  std::vector<double> sum_near_, sum_committed_, sum_occupancy_;
  std::vector<std::int64_t> steps_entrapped_;
  std::int64_t steps_all_entrapped_ = 0;
  double sum_imbalance_ = 0.0;
  double overall_min_distance_;
  std::int64_t total_collisions_ = 0;
  double sum_corr_ = 0.0;
  std::int64_t corr_count_ = 0;
  std::int64_t switches_ = 0;
  std::vector<std::int64_t> failed_step_;  // by agent id: the first step it was seen failed (-1: never)
  std::int64_t working_steps_ = 0;         // agent-steps of working agents from step 1 on
 public:
  // Points (the counted agents) sorted into square cells, for the queries
  // of add(): agents near a target, pairs of close agents.
  struct Buckets {
    Vec2 lo;
    double cell = 1.0, inv = 1.0;
    int nx = 1, ny = 1;
    LargeVector<std::int32_t> start;  // nx * ny + 1 offsets into items
    LargeVector<std::int32_t> items;  // point indices, ascending within a cell
    LargeVector<Vec2> sorted;         // the points in the order of items
    LargeVector<std::int32_t> sorted_cx, sorted_cy;  // their cells' column and row
    LargeVector<std::int32_t> sorted_tag;            // their tags (when built with tags)
    // Cells of at least `cell` metres over the bounding box of the n points
    // (x[i], y[i]), no more than about max(cells_per_point * n, 1024) of
    // them (larger cells then); with `tag`, each point's tag[i] kept in
    // the points' order too.
    // With `threads` of `team` (both needed for more than one thread).
    void build(const double* x, const double* y, int n, double cell, double cells_per_point, int threads = 1,
               const std::int32_t* tag = nullptr, ThreadTeam* team = nullptr);
    LargeVector<std::int32_t> counts;  // per thread and cell (the build's)
    std::vector<std::int32_t> runs;    // per thread: points before its cells (the build's)
    std::vector<int> span_lo, span_hi; // per thread: the cells its points are in (the build's)
    std::vector<Vec2> lows, highs;     // per thread: its points' bounding box (the build's)
    int cx(double x) const { return clamp_cell((x - lo.x) * inv, nx); }
    int cy(double y) const { return clamp_cell((y - lo.y) * inv, ny); }
  };

 private:
  int threads_ = 1;
  std::shared_ptr<ThreadTeam> team_;  // at least threads_ threads (made when first needed)
  ThreadTeam& team();
  std::vector<char> works_;          // by agent id, this step
  // The counted agents' positions and committed targets, in slot order,
  // when some have failed (else the state's own arrays are read).
  std::vector<double> xs_, ys_;
  std::vector<std::int32_t> tgt_;
  std::vector<Vec2> sweep_;          // the sweep's copy of the positions (rarely needed)
  std::vector<int> committed_tally_;
  Buckets near_cells_, pair_cells_;
  double pair_guess_ = 0.0;  // the last step's closest distance: this step's pair cells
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

}  // namespace entrap

ENTRAP_PUBLIC_END
