#include "entrap/runner.hpp"

#include <atomic>
#include <mutex>
#include <stdexcept>

#include "entrap/indicators.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/simulation.hpp"

namespace entrap {

std::vector<IndicatorColumn> compared_indicators(bool seconds, bool failures) {
  std::vector<IndicatorColumn> c = {
      {"first_step_one_target_entrapped", "step"},
      {"first_step_all_targets_entrapped_at_once", "step"},
      {"first_step_every_target_entrapped_at_least_once", "step"},
      {"mean_distance_to_entrap_all_m", "m"},
      {"fraction_of_steps_all_targets_entrapped", ""},
      {"mean_sector_occupancy", ""},
      {"mean_grouping_imbalance", "agents"},
      {"min_inter_agent_distance_m", "m"},
      {"collision_pair_steps", "pair-steps"},
      {"mean_velocity_correlation", ""},
      {"decision_switches_per_agent_per_100_steps", ""},
      {"contacts", "moves"},
      {"shortened_moves", "moves"},
      {"held_moves", "moves"},
      {"max_penetration_m", "m"},
  };
  if (seconds)
    c.insert(c.begin() + 3, {{"first_time_one_target_entrapped_s", "s"},
                             {"first_time_all_targets_entrapped_at_once_s", "s"},
                             {"first_time_every_target_entrapped_at_least_once_s", "s"}});
  if (failures) c.insert(c.end(), {{"agents_failed", "agents"}, {"mean_working_agents", "agents"}});
  return c;
}

Json run_one(const LoadedScenario& l, std::uint64_t seed) {
  Simulation sim(l.scene, seed, {1, NeighbourSearch::grid});
  Indicators ind(l.indicators, sim.state().agent_count(), static_cast<int>(sim.state().targets.size()));
  // (Each state added during the next step, with its pair census.)
  IndicatorFeed feed(sim, ind);
  for (std::int64_t k = 0; k < l.scene->steps; ++k) {
    try {
      feed.step();
    } catch (const std::exception& e) {
      throw std::runtime_error("step " + std::to_string(k) + ": " + e.what());
    }
  }
  feed.finish();
  return metrics_json(ind, sim.state());
}

std::optional<std::vector<Json>> run_many(const std::vector<LoadedScenario>& scenarios, std::int64_t first_seed, std::int64_t seeds,
                                          const ManyRunsOptions& options) {
  if (options.execute) return options.execute(scenarios, first_seed, seeds, options);
  const std::int64_t jobs = static_cast<std::int64_t>(scenarios.size()) * seeds;
  std::vector<Json> results(jobs);
  std::vector<std::string> errors(jobs);
  std::atomic<std::int64_t> done{0};
  std::atomic<bool> stopped{false};
  std::mutex report;
  const int threads = resolve_threads(options.threads);
  // Each run writes only its own result slot.
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (std::int64_t j = 0; j < jobs; ++j) {
    std::optional<Json> known = options.cached ? options.cached(j) : std::nullopt;
    if (!known && (stopped || (options.stop && options.stop()))) {
      stopped = true;
      continue;
    }
    const LoadedScenario& l = scenarios[j / seeds];
    const std::uint64_t seed = static_cast<std::uint64_t>(first_seed + j % seeds);
    if (known) {
      results[j] = std::move(*known);
    } else {
      try {
        results[j] = run_one(l, seed);
      } catch (const std::exception& e) {
        errors[j] = e.what();
      }
    }
    const std::int64_t finished = ++done;
    if (options.progress || (options.finished && !known && errors[j].empty())) {
      const std::lock_guard<std::mutex> lock(report);
      if (options.finished && !known && errors[j].empty()) options.finished(j, results[j]);
      if (options.progress) options.progress(finished, jobs);
    }
  }
  if (stopped) return std::nullopt;
  for (std::int64_t j = 0; j < jobs; ++j)
    if (!errors[j].empty())
      throw ScenarioError(scenarios[j / seeds].source, 0, 0, "", "seed " + std::to_string(first_seed + j % seeds) + ": " + errors[j]);
  return results;
}

std::vector<IndicatorComparison> compare_runs(const std::vector<Json>& runs, int controllers, std::int64_t seeds,
                                              const std::vector<IndicatorColumn>& columns) {
  std::vector<IndicatorComparison> out;
  for (const IndicatorColumn& col : columns) {
    IndicatorComparison ic;
    ic.column = col;
    ic.values.resize(controllers);
    for (std::int64_t j = 0; j < static_cast<std::int64_t>(runs.size()); ++j) {
      const Json& v = runs[j].contains(col.key) ? runs[j][col.key] : Json();
      if (v.is_number()) ic.values[j / seeds].push_back(v.get<double>());  // "never" has no value
    }
    for (int c = 0; c < controllers; ++c) {
      const auto& v = ic.values[c];
      if (v.empty()) {
        ic.aggregate.emplace_back();
        continue;
      }
      ic.aggregate.push_back(IndicatorComparison::Aggregate{mean(v), median(v), bootstrap_mean_ci(v, 2000, 1)});
    }
    for (int a = 0; a < controllers; ++a)
      for (int b = a + 1; b < controllers; ++b)
        if (!ic.values[a].empty() && !ic.values[b].empty()) ic.tests.push_back({a, b, mann_whitney(ic.values[a], ic.values[b])});
    out.push_back(std::move(ic));
  }
  return out;
}

}  // namespace entrap
