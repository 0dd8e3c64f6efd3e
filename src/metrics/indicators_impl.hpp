// The indicators' state between steps and the work of each step: the
// private side of Indicators (include/entrap/indicators.hpp), kept here so
// that the public header shows only what users call.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "entrap/indicators.hpp"
#include "internal/large_pages.hpp"
#include "internal/thread_team.hpp"

namespace entrap {

// Points (the counted agents) sorted into square cells, for the queries
// of add(): agents near a target, pairs of close agents.
struct IndicatorBuckets {
  Vec2 lo;
  double cell = 1.0, inv = 1.0;
  int nx = 1, ny = 1;
  LargeVector<std::int32_t> start;                 // nx * ny + 1 offsets into items
  LargeVector<std::int32_t> items;                 // point indices, ascending within a cell
  LargeVector<Vec2> sorted;                        // the points in the order of items
  LargeVector<std::int32_t> sorted_cx, sorted_cy;  // their cells' column and row
  LargeVector<std::int32_t> sorted_tag;            // their tags (when built with tags)
  // Cells of at least `cell` metres over the bounding box of the n points
  // (x[i], y[i]), no more than about max(cells_per_point * n, 1024) of
  // them (larger cells then); with `tag`, each point's tag[i] kept in
  // the points' order too.
  // With `threads` of `team` (both needed for more than one thread).
  void build(const double* x, const double* y, int n, double cell, double cells_per_point, int threads = 1,
             const std::int32_t* tag = nullptr, ThreadTeam* team = nullptr);
  LargeVector<std::int32_t> counts;   // per thread and cell (the build's)
  std::vector<std::int32_t> runs;     // per thread: points before its cells (the build's)
  std::vector<int> span_lo, span_hi;  // per thread: the cells its points are in (the build's)
  std::vector<Vec2> lows, highs;      // per thread: its points' bounding box (the build's)
  int cx(double x) const { return clamp_cell((x - lo.x) * inv, nx); }
  int cy(double y) const { return clamp_cell((y - lo.y) * inv, ny); }
};

struct Indicators::Impl {
  Impl(IndicatorParams params, int agents, int targets);

  void add(const State& s, const StepCensus& census);
  // One state: the census' closest pairs, the step's cells and its target
  // counts where they may be used (else null: computed here).
  void add_state(const State& state, const StepCensus* pairs, const StepCensus* cells, const StepCensus* targets);
  // Its steps, in order (indicators.cpp).
  struct Counted {
    const double *px, *py;   // positions of the counted agents, m
    const std::int32_t* pt;  // their committed targets
    int counted, working;    // agents counted (the working ones), of agents_
    bool all_work;           // no failures
  };
  Counted count_agents(const State& s);
  void count_targets(const State& s, const Counted& c, const StepCensus* census, const StepCensus* grid, const StepCensus* counted_targets);
  void follow_agents(const State& s, const Counted& c);
  void closest_pairs_of(const Counted& c, const StepCensus* census);
  double touch_distance() const { return 2.0 * params_.body_radius; }
  std::optional<std::int64_t> first_all_each() const;
  Json summary() const;
  std::string csv_header() const;
  std::string csv_row() const;

  IndicatorParams params_;
  int agents_, targets_;
  std::int64_t steps_seen_ = 0;
  StepIndicators last_;
  // Each agent's last step, together (one cache line per agent).
  struct Previous {
    double x = 0, y = 0, vx = 0, vy = 0, travelled = 0;
    int target = -1;
  };
  // (The per-agent arrays in large pages: docs/journal/performance.md, "Whole runs".)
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

  int threads_ = 1;
  std::shared_ptr<ThreadTeam> team_;  // at least threads_ threads (made when first needed)
  ThreadTeam& team();
  std::vector<char> works_;  // by agent id, this step
  // The counted agents' positions and committed targets, in slot order,
  // when some have failed (else the state's own arrays are read).
  std::vector<double> xs_, ys_;
  std::vector<std::int32_t> tgt_;
  std::vector<Vec2> sweep_;  // the sweep's copy of the positions (rarely needed)
  std::vector<int> committed_tally_;
  IndicatorBuckets near_cells_, pair_cells_;
  double pair_guess_ = 0.0;  // the last step's closest distance: this step's pair cells
};

}  // namespace entrap
