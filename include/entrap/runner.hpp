// Many runs: every (controller, seed) pair of a comparison, in parallel,
// each measured with the indicators, then aggregated per controller and
// indicator with the statistics of statistics.hpp. This is what `entrap
// compare` does; the command only parses its arguments, prints and writes.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "entrap/json.hpp"
#include "entrap/scenario.hpp"
#include "entrap/statistics.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// A compared indicator: its key in a run's summary (Indicators::summary()
// plus contact_counters()) and its unit ("" when it has none).
struct IndicatorColumn {
  std::string key;
  std::string unit;
};
// The indicators `entrap compare` compares, in its order; with a control
// period, the moments in seconds too; with failures (agents.failures),
// agents_failed and mean_working_agents.
std::vector<IndicatorColumn> compared_indicators(bool seconds, bool failures = false);

// The summary of one run of `scenario` from `seed`: metrics_json of its
// indicators and final state. Throws what the run throws.
Json run_one(const LoadedScenario& scenario, std::uint64_t seed);

struct ManyRunsOptions {
  int threads = 0;  // runs in parallel (0: every core); results never depend on it
  // Called after each finished run with (finished, total), from one thread at a time.
  std::function<void(std::int64_t, std::int64_t)> progress;
  // Polled before each run starts; when it returns true no further run starts.
  std::function<bool()> stop;
  // A result already known for job j (c * seeds + k), for example read back
  // when resuming: the run is not done again. Nothing: run it. Called from
  // several threads at once: it must only read.
  std::function<std::optional<Json>(std::int64_t job)> cached;
  // Called with each newly computed result as it finishes (job, summary),
  // from one thread at a time: to write it down as it goes.
  std::function<void(std::int64_t job, const Json& summary)> finished;
  // When set, run_many hands the whole work to it (for example to spread
  // the runs over MPI ranks) instead of running it on this process's
  // threads; it must return what run_many would.
  std::function<std::optional<std::vector<Json>>(const std::vector<LoadedScenario>&, std::int64_t first_seed, std::int64_t seeds,
                                                 const ManyRunsOptions&)>
      execute;
};

// The summaries of scenarios[c] run on seeds first_seed .. first_seed +
// seeds - 1, at index c * seeds + k (each the indicators' summary with the
// contact counters). Every run uses one thread, so the results are the same
// whatever `threads` is. Nothing when stopped early. A run that fails
// throws ScenarioError naming the scenario and the seed.
std::optional<std::vector<Json>> run_many(const std::vector<LoadedScenario>& scenarios, std::int64_t first_seed, std::int64_t seeds,
                                          const ManyRunsOptions& options = {});

// One indicator over the runs of each controller.
struct IndicatorComparison {
  IndicatorColumn column;
  std::vector<std::vector<double>> values;  // per controller: the runs that have a value, in seed order
  struct Aggregate {
    double mean, median;
    Interval ci95;  // percentile bootstrap of the mean (2000 resamples, seed 1)
  };
  std::vector<std::optional<Aggregate>> aggregate;  // per controller; nothing when no run has a value
  struct Test {
    int a, b;  // controller indices, a < b
    MannWhitney result;
  };
  std::vector<Test> tests;  // every pair of controllers that both have values
};

// The comparison of `runs` (run_many's results for `controllers` x `seeds`)
// on `columns`.
std::vector<IndicatorComparison> compare_runs(const std::vector<Json>& runs, int controllers, std::int64_t seeds,
                                              const std::vector<IndicatorColumn>& columns);

}  // namespace entrap

ENTRAP_PUBLIC_END
