#include "entrap/tuning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "entrap/run_folder.hpp"
#include "entrap/statistics.hpp"
#include "internal/format.hpp"

namespace entrap {

namespace {

// A whole string as a finite number, or false.
bool read_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return *end == '\0' && std::isfinite(out);
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      out.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  return out;
}

}  // namespace

double TuneParameter::coordinate_lo() const { return log ? std::log(lo) : lo; }
double TuneParameter::coordinate_hi() const { return log ? std::log(hi) : hi; }

double TuneParameter::value(double u) const {
  double v = log ? std::exp(u) : u;
  v = std::clamp(v, lo, hi);
  if (integer) v = std::clamp(std::round(v), std::ceil(lo), std::floor(hi));
  return v;
}

std::string TuneParameter::text(double v) const {
  if (integer) return std::to_string(static_cast<long long>(v));
  std::string s;
  append_number(s, v);
  return s;
}

TuneParameter parse_tune_parameter(const std::string& spec) {
  const auto bad = [&](const std::string& what) { return ScenarioError("--param " + spec, 0, 0, "", what); };
  const KeyAssignment a = parse_key_assignment("--param", spec, "LO:HI[:log][:int]", "controller.agent.v_f=0.5:2");
  TuneParameter p;
  p.key = a.path;
  for (const std::string& k : a.keys) {
    if (k.find_first_not_of("0123456789") == std::string::npos)
      throw bad("'" + k + "' is a list index; a tuned key must be a path of map keys (an overlay cannot replace one list item)");
  }
  const std::vector<std::string> parts = split(a.value, ':');
  if (parts.size() < 2) throw bad("expected LO:HI after '=' (for example 0.5:2)");
  if (!read_number(parts[0], p.lo)) throw bad("the lower bound '" + printable(parts[0]) + "' is not a finite number");
  if (!read_number(parts[1], p.hi)) throw bad("the upper bound '" + printable(parts[1]) + "' is not a finite number");
  for (size_t i = 2; i < parts.size(); ++i) {
    if (parts[i] == "log" && !p.log) {
      p.log = true;
    } else if (parts[i] == "int" && !p.integer) {
      p.integer = true;
    } else {
      throw bad("unknown flag '" + printable(parts[i]) + "' (allowed: log, int, each once)");
    }
  }
  if (!(p.lo < p.hi)) throw bad("the bounds are reversed or equal: the lower bound must be below the upper");
  if (p.log && !(p.lo > 0)) throw bad("a log scale needs a lower bound above zero");
  if (p.integer && std::ceil(p.lo) > std::floor(p.hi)) throw bad("no integer lies between the bounds");
  return p;
}

double RunStatistic::of(const std::vector<double>& v) const {
  switch (kind) {
    case Kind::mean:
      return entrap::mean(v);
    case Kind::median:
      return entrap::median(v);
    case Kind::quantile:
      return entrap::quantile(v, q);
    case Kind::min:
      return *std::min_element(v.begin(), v.end());
    case Kind::max:
      return *std::max_element(v.begin(), v.end());
  }
  return 0.0;
}

RunStatistic parse_run_statistic(const std::string& raw, const std::vector<IndicatorColumn>& known, const std::string& option) {
  const std::string text = trim(raw);
  const auto bad = [&](const std::string& what) { return ScenarioError(option + " " + printable(text), 0, 0, "", what); };
  const size_t open = text.find('(');
  if (open == std::string::npos || text.back() != ')')
    throw bad("expected STAT(indicator), STAT one of mean, median, min, max, pNN (for example mean(mean_sector_occupancy))");
  RunStatistic s;
  s.text = text;
  const std::string stat = trim(text.substr(0, open));
  s.indicator = trim(text.substr(open + 1, text.size() - open - 2));
  if (stat == "mean") {
    s.kind = RunStatistic::Kind::mean;
  } else if (stat == "median") {
    s.kind = RunStatistic::Kind::median;
  } else if (stat == "min") {
    s.kind = RunStatistic::Kind::min;
  } else if (stat == "max") {
    s.kind = RunStatistic::Kind::max;
  } else if (stat.size() >= 2 && stat[0] == 'p' && stat.find_first_not_of("0123456789.", 1) == std::string::npos) {
    double pct = 0;
    if (!read_number(stat.substr(1), pct) || pct < 0 || pct > 100) throw bad("a quantile is p0 to p100 (p90: the 90th percentile)");
    s.kind = RunStatistic::Kind::quantile;
    s.q = pct / 100.0;
  } else {
    throw bad("unknown statistic '" + printable(stat) + "' (allowed: mean, median, min, max, pNN such as p90)");
  }
  std::vector<std::string> names;
  for (const auto& c : known) names.push_back(c.key);
  if (std::find(names.begin(), names.end(), s.indicator) == names.end()) {
    const std::string near = closest_word(s.indicator, names);
    throw bad("unknown indicator '" + printable(s.indicator) + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
              " (the indicators are listed in docs/reference/indicators.md)");
  }
  return s;
}

double TuneConstraint::violation(double value) const { return at_least ? bound - value : value - bound; }

TuneConstraint parse_tune_constraint(const std::string& raw, const std::vector<IndicatorColumn>& known) {
  const std::string text = trim(raw);
  const auto bad = [&](const std::string& what) { return ScenarioError("--constraint " + printable(text), 0, 0, "", what); };
  TuneConstraint c;
  size_t at = text.find(">=");
  if (at != std::string::npos) {
    c.at_least = true;
  } else if ((at = text.find("<=")) != std::string::npos) {
    c.at_least = false;
  } else {
    throw bad("expected 'STAT(indicator) >= BOUND' or 'STAT(indicator) <= BOUND'");
  }
  c.of = parse_run_statistic(text.substr(0, at), known, "--constraint");
  if (!read_number(trim(text.substr(at + 2)), c.bound)) throw bad("the bound after the comparison is not a finite number");
  return c;
}

std::vector<IndicatorColumn> tunable_indicators() { return compared_indicators(true); }

namespace {

bool is_step_indicator(const std::string& k) { return k.rfind("first_step_", 0) == 0; }
bool is_time_indicator(const std::string& k) { return k.rfind("first_time_", 0) == 0; }

}  // namespace

TuneProblem::TuneProblem(TuneSpec spec) : spec_(std::move(spec)) {
  if (spec_.objectives.empty()) throw ScenarioError("entrap tune", 0, 0, "", "give at least one objective (--minimize or --maximize)");
  if (spec_.parameters.empty()) throw ScenarioError("entrap tune", 0, 0, "", "give at least one --param key.path=LO:HI");
  for (size_t i = 0; i < spec_.parameters.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (spec_.parameters[i].key == spec_.parameters[j].key)
        throw ScenarioError("--param " + spec_.parameters[i].key, 0, 0, "", "the key is tuned twice; give it once");
  const auto known = tunable_indicators();
  for (const auto& entry : spec_.never) {
    const std::string& k = entry.first;
    if (std::none_of(known.begin(), known.end(), [&](const IndicatorColumn& c) { return c.key == k; }))
      throw ScenarioError("--never " + printable(k), 0, 0, "", "unknown indicator (the indicators are listed in docs/reference/indicators.md)");
  }
  // Every parameter at both bounds (the others at their lower bound): a key
  // that does not exist, or a bound out of the key's range, fails here.
  // An error at a tuned key names its --param.
  const auto checked = [&](const std::vector<double>& values) {
    try {
      return scenarios(values);
    } catch (const ScenarioError& e) {
      for (const auto& p : spec_.parameters)
        if (e.file() == "--set" && (e.path() == p.key || e.path().rfind(p.key + ".", 0) == 0 || p.key.rfind(e.path() + ".", 0) == 0))
          throw ScenarioError("--param " + p.key, 0, 0, "", e.message());
      throw;
    }
  };
  std::vector<double> at(spec_.parameters.size());
  for (size_t i = 0; i < at.size(); ++i) at[i] = spec_.parameters[i].value(spec_.parameters[i].coordinate_lo());
  const std::vector<LoadedScenario> bases = checked(at);
  for (size_t i = 0; i < at.size(); ++i) {
    std::vector<double> hi = at;
    hi[i] = spec_.parameters[i].value(spec_.parameters[i].coordinate_hi());
    (void)checked(hi);
  }
  // Placement must work too (it can depend on a tuned count).
  for (const LoadedScenario& base : bases) (void)base.initial_state_checked(base.scene->seed);
  // Indicators that can lack a value need a stated one.
  std::vector<const RunStatistic*> used;
  for (const auto& o : spec_.objectives) used.push_back(&o.of);
  for (const auto& c : spec_.constraints) used.push_back(&c.of);
  for (const RunStatistic* s : used) {
    const std::string& k = s->indicator;
    if (k == "mean_distance_to_entrap_all_m" && !spec_.never.count(k))
      throw ScenarioError(
          "entrap tune", 0, 0, "",
          s->text + ": a run that never entraps all targets has no " + k + "; say what it counts as with --never " + k + "=VALUE");
    for (const LoadedScenario& base : bases)
      if (is_time_indicator(k) && base.scene->control_period <= 0 && !spec_.never.count(k))
        throw ScenarioError("entrap tune", 0, 0, "",
                            s->text + ": the scenario " + base.scene->name + " has no time.control_rate, so it has no times in seconds");
  }
}

LoadedScenario TuneProblem::scenario(const std::vector<double>& values) const {
  std::vector<std::string> sets = spec_.sets;
  if (!spec_.controller.empty()) sets.push_back("controller.name=" + spec_.controller);
  for (size_t i = 0; i < values.size() && i < spec_.parameters.size(); ++i)
    sets.push_back(spec_.parameters[i].key + "=" + spec_.parameters[i].text(values[i]));
  return load_scenario(spec_.scenario, sets, spec_.overlays);
}

std::vector<LoadedScenario> TuneProblem::scenarios(const std::vector<double>& values) const {
  std::vector<LoadedScenario> out{scenario(values)};
  if (spec_.more_scenarios.empty()) return out;
  std::vector<std::string> sets = spec_.sets;
  if (!spec_.controller.empty()) sets.push_back("controller.name=" + spec_.controller);
  for (size_t i = 0; i < values.size() && i < spec_.parameters.size(); ++i)
    sets.push_back(spec_.parameters[i].key + "=" + spec_.parameters[i].text(values[i]));
  for (const std::string& name : spec_.more_scenarios) out.push_back(load_scenario(name, sets, spec_.overlays));
  return out;
}

double TuneProblem::never_value(const std::string& indicator, const Scene& scene) const {
  if (const auto it = spec_.never.find(indicator); it != spec_.never.end()) return it->second;
  const double late = static_cast<double>(scene.steps + 1);
  if (is_step_indicator(indicator)) return late;
  if (is_time_indicator(indicator) && scene.control_period > 0) return late * scene.control_period;
  throw std::runtime_error(indicator + " has no value in a run and no --never value was given for it");
}

std::optional<TuneEvaluation> TuneProblem::evaluate(const std::vector<double>& values, std::int64_t first_seed, std::int64_t seeds,
                                                    const ManyRunsOptions& options) const {
  const std::vector<LoadedScenario> scenes = scenarios(values);
  std::optional<std::vector<Json>> runs = run_many(scenes, first_seed, seeds, options);
  if (!runs) return std::nullopt;
  TuneEvaluation e;
  e.values = values;
  e.runs = std::move(*runs);
  // One statistic over each scenario's seeds (a missing value counts as
  // never_value), then across the scenarios: their mean, or the worst
  // (`higher_is_worse`: a minimised objective, a <= constraint). With one
  // scenario, its statistic itself.
  const auto stat = [&](const RunStatistic& s, bool higher_is_worse) {
    double sum = 0.0, worst = 0.0;
    for (size_t k = 0; k < scenes.size(); ++k) {
      std::vector<double> v;
      v.reserve(static_cast<size_t>(seeds));
      for (std::int64_t j = 0; j < seeds; ++j) {
        const Json& r = e.runs[k * static_cast<size_t>(seeds) + static_cast<size_t>(j)];
        const Json& x = r.contains(s.indicator) ? r[s.indicator] : Json();
        v.push_back(x.is_number() ? x.get<double>() : never_value(s.indicator, *scenes[k].scene));
      }
      const double one = s.of(v);
      if (scenes.size() == 1) return one;
      sum += one;
      worst = k == 0 ? one : higher_is_worse ? std::max(worst, one) : std::min(worst, one);
    }
    return spec_.across == TuneSpec::Across::worst ? worst : sum / static_cast<double>(scenes.size());
  };
  for (const auto& o : spec_.objectives) e.objectives.push_back(stat(o.of, !o.maximize));
  for (const auto& c : spec_.constraints) {
    e.constraints.push_back(stat(c.of, !c.at_least));
    e.feasible = e.feasible && c.holds(e.constraints.back());
  }
  return e;
}

}  // namespace entrap
