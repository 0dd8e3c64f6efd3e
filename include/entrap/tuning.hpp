// Tuning: scenario keys searched between bounds, objectives and constraints
// that are statistics of an indicator over many seeds, and the evaluation
// of one set of parameter values. `entrap tune` drives an optimiser (pagmo2)
// over this; the library itself holds no optimiser.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "entrap/json.hpp"
#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// A tuned scenario key, searched between lo and hi (in the key's units).
struct TuneParameter {
  std::string key;        // a map key path, "controller.agent.v_f"
  double lo = 0, hi = 0;  // lo < hi
  bool log = false;       // searched on a log scale (lo > 0)
  bool integer = false;   // rounded to the nearest integer
  // The optimiser's coordinate range: [lo, hi], or [ln lo, ln hi] on a log scale.
  double coordinate_lo() const;
  double coordinate_hi() const;
  // The key's value at optimiser coordinate u (clamped into the bounds, rounded when integer).
  double value(double u) const;
  // The value as written to --set and to best.yaml: the shortest text that reads back as it.
  std::string text(double value) const;
};

// Parses "key.path=LO:HI", optionally followed by ":log" and/or ":int".
// Throws ScenarioError naming "--param" (format, numbers, bounds reversed,
// a log scale through zero, a key through a list).
TuneParameter parse_tune_parameter(const std::string& spec);

// A statistic of one indicator over the runs of an evaluation.
struct RunStatistic {
  enum class Kind { mean, median, quantile, min, max } kind = Kind::mean;
  double q = 0.5;                                      // for quantile: pNN is q = NN / 100
  std::string indicator;                               // a key of compared_indicators()
  std::string text;                                    // as written: "mean(mean_sector_occupancy)"
  double of(const std::vector<double>& values) const;  // values non-empty
};

// Parses "mean(X)", "median(X)", "pNN(X)" (0 <= NN <= 100), "min(X)" or
// "max(X)", X one of `known`. Throws ScenarioError naming `option`.
RunStatistic parse_run_statistic(const std::string& text, const std::vector<IndicatorColumn>& known, const std::string& option);

struct TuneObjective {
  RunStatistic of;
  bool maximize = false;
};

// "STAT(X) >= BOUND" or "STAT(X) <= BOUND".
struct TuneConstraint {
  RunStatistic of;
  bool at_least = true;  // >= (else <=)
  double bound = 0;
  // How far `value` is on the wrong side (0 when it holds): pagmo's c <= 0 form is value - bound or bound - value.
  double violation(double value) const;
  bool holds(double value) const { return violation(value) <= 0.0; }
};
TuneConstraint parse_tune_constraint(const std::string& text, const std::vector<IndicatorColumn>& known);

// What a tuning is: the scenario and its changes, the searched keys, what
// is optimised over which seeds.
struct TuneSpec {
  std::string scenario = "paper-two-targets";  // built-in name or file
  // More scenarios, each with the same overlays, sets and tuned keys: every
  // objective and constraint is then its statistic in each scenario,
  // aggregated across them (`across`).
  std::vector<std::string> more_scenarios;
  enum class Across {
    mean,   // the mean over the scenarios
    worst,  // the worst scenario's (the largest for a minimised objective or a <= constraint)
  } across = Across::mean;
  std::vector<std::string> overlays;           // merged before `sets`
  std::vector<std::string> sets;               // key.path=value, before the tuned keys
  std::string controller;                      // controller.name
  std::vector<TuneParameter> parameters;
  std::vector<TuneObjective> objectives;  // at least one
  std::vector<TuneConstraint> constraints;
  // The value an indicator counts as in a run where it has none (it never
  // happened), given with --never; see TuneProblem::never_value.
  std::map<std::string, double> never;
  std::int64_t first_seed = 1, seeds = 20;
};

// One set of parameter values measured over some seeds.
struct TuneEvaluation {
  std::vector<double> values;       // per parameter, in its units
  std::vector<double> objectives;   // per objective, the statistic (not negated)
  std::vector<double> constraints;  // per constraint, the statistic
  bool feasible = true;             // every constraint holds
  std::vector<Json> runs;           // per scenario and seed (scenario-major), the run's summary (run_many)
};

class TuneProblem {
 public:
  // Checks the spec: the scenario loads with every parameter at its lower
  // and at its upper bound (so an unknown key or an out-of-range bound is
  // an error now, not in the middle of a tuning), and an indicator that can
  // lack a value without a stated --never value. Throws ScenarioError.
  explicit TuneProblem(TuneSpec spec);
  const TuneSpec& spec() const { return spec_; }
  // The scenario with the parameters at `values` (nothing tuned when empty).
  LoadedScenario scenario(const std::vector<double>& values) const;
  // Every scenario (the first, then more_scenarios) at `values`.
  std::vector<LoadedScenario> scenarios(const std::vector<double>& values) const;
  // Runs of an evaluation come scenario by scenario, `seeds` each.
  // Runs the scenario at `values` (empty: the scenario's own values) on
  // seeds first_seed .. first_seed + seeds - 1, on `threads` threads (the
  // result does not depend on it). Nothing when options.stop said so.
  std::optional<TuneEvaluation> evaluate(const std::vector<double>& values, std::int64_t first_seed, std::int64_t seeds,
                                         const ManyRunsOptions& options = {}) const;
  // The value of `indicator` in a run where it has none: --never's value;
  // else for the first_step_* indicators the run's steps + 1, for the
  // first_time_*_s ones that times the control period. Throws
  // std::runtime_error for any other indicator.
  double never_value(const std::string& indicator, const Scene& scene) const;

 private:
  TuneSpec spec_;
};

// The indicators a tuning can name: compared_indicators(true).
std::vector<IndicatorColumn> tunable_indicators();

}  // namespace entrap

ENTRAP_PUBLIC_END
