// The paper's six indicators (section 4.2), plus decision switches, computed
// step by step from states: online during a run, or from a trace read back
// (the same code either way). Units: metres, steps.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "entrap/json.hpp"
#include "entrap/params.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct IndicatorParams {
  double count_radius = 32.0;     // R_count: "agents near a target", metres
  int sectors = 6;                // world-fixed sectors around each target
  double sector_radius = 32.0;    // radius of the sector circle, metres
  double body_radius = 0.5;       // collisions: two agents closer than twice this, metres
  double seconds_per_step = 0.0;  // the scene's control period (0: no times in seconds)
  // The scene has failures: only working agents are counted, and the
  // summary says who failed when (agents_failed, failures).
  bool failures = false;
};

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
  void add(const State& state);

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
  IndicatorParams params_;
  int agents_, targets_;
  std::int64_t steps_seen_ = 0;
  StepIndicators last_;
  std::vector<double> prev_vx_, prev_vy_, prev_x_, prev_y_;
  std::vector<int> prev_target_;
  std::vector<double> travelled_;  // per agent, metres
  std::vector<double> corr_;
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
};

}  // namespace entrap

ENTRAP_PUBLIC_END
