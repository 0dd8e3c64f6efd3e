// entrap tune: controller (or any scenario) parameters optimised over many
// seeds with pagmo2's algorithms; every evaluation written as it goes, so a
// killed tuning resumes; the best parameters as an overlay; the result
// measured again on held-out seeds.
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/gaco.hpp>
#include <pagmo/algorithms/moead.hpp>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/problems/unconstrain.hpp>
#include <pagmo/utils/multi_objective.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "cluster.hpp"
#include "commands.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/tuning.hpp"
#include "entrap/version.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "util.hpp"

namespace entrap::app {

namespace fs = std::filesystem;

namespace {

// The command line as given (what tune.json keeps, so --resume can rebuild it).
struct TuneOptions : BatchOptions {
  std::vector<std::string> scenes;  // more scenarios (--scene)
  std::string across = "mean";      // mean or worst
  std::string controller;
  std::vector<std::string> params, minimize, maximize, constraints, never;
  std::vector<std::string> param_vectors;  // --param-vector: every item of a list
  std::int64_t budget = 200;
  std::string algorithm;  // "" : cmaes for one objective, nsga2 for more
  std::int64_t population = 0;
  std::int64_t seed = 1;
  std::int64_t holdout = 100, holdout_first_seed = 1001;
  std::string constraint_method = "weighted";
  double penalty_weight = 1000;
  std::string start = "random";  // the first population: random, or one at the scenario's values
  double sigma = 0.3;            // cmaes and xnes: the first step, a fraction of each key's range
};

struct Interrupted {};
struct BudgetReached {};

const std::vector<std::string> single_objective = {"cmaes", "xnes", "pso", "sade", "gaco"};
const std::vector<std::string> multi_objective = {"nsga2", "moead"};

bool contains(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

Json options_json(const TuneOptions& o) {
  return {{"scenario", o.scenario},
          {"scenes", o.scenes},
          {"across", o.across},
          {"controller", o.controller},
          {"params", o.params},
          {"param_vectors", o.param_vectors},
          {"minimize", o.minimize},
          {"maximize", o.maximize},
          {"constraints", o.constraints},
          {"never", o.never},
          {"sets", o.sets},
          {"overlays", o.overlays},
          {"seeds", o.seeds},
          {"first_seed", o.first_seed},
          {"steps", o.steps},
          {"budget", o.budget},
          {"algorithm", o.algorithm},
          {"population", o.population},
          {"seed", o.seed},
          {"holdout", o.holdout},
          {"holdout_first_seed", o.holdout_first_seed},
          {"constraint_method", o.constraint_method},
          {"penalty_weight", o.penalty_weight},
          {"start", o.start},
          {"sigma", o.sigma}};
}

TuneOptions options_from_json(const Json& j) {
  TuneOptions o;
  o.scenario = j.at("scenario").get<std::string>();
  // (Folders from before --scene have neither.)
  o.scenes = j.value("scenes", std::vector<std::string>{});
  o.across = j.value("across", std::string("mean"));
  o.controller = j.at("controller").get<std::string>();
  o.param_vectors = j.value("param_vectors", std::vector<std::string>{});
  for (auto [key, field] : {std::pair{"params", &o.params},
                            {"minimize", &o.minimize},
                            {"maximize", &o.maximize},
                            {"constraints", &o.constraints},
                            {"never", &o.never},
                            {"sets", &o.sets},
                            {"overlays", &o.overlays}})
    *field = j.at(key).get<std::vector<std::string>>();
  for (auto [key, field] : {std::pair{"seeds", &o.seeds},
                            {"first_seed", &o.first_seed},
                            {"steps", &o.steps},
                            {"budget", &o.budget},
                            {"population", &o.population},
                            {"seed", &o.seed},
                            {"holdout", &o.holdout},
                            {"holdout_first_seed", &o.holdout_first_seed}})
    *field = j.at(key).get<std::int64_t>();
  o.algorithm = j.at("algorithm").get<std::string>();
  o.constraint_method = j.at("constraint_method").get<std::string>();
  o.penalty_weight = j.at("penalty_weight").get<double>();
  // (Folders from before --start have none.)
  o.start = j.value("start", std::string("random"));
  o.sigma = j.value("sigma", 0.3);
  return o;
}

// The value a resolved scenario holds at a key path ("a.b.c"; a list's
// items by their index, "weights.3"), or null.
const Json* value_at(const Json& resolved, const std::string& key) {
  const Json* at = &resolved;
  std::stringstream keys(key);
  for (std::string k; std::getline(keys, k, '.') && at;) {
    if (at->is_object())
      at = at->contains(k) ? &(*at)[k] : nullptr;
    else if (at->is_array() && !k.empty() && std::all_of(k.begin(), k.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
             std::stoul(k) < at->size())
      at = &(*at)[std::stoul(k)];
    else
      at = nullptr;
  }
  return at;
}

// The spec from the options; every argument checked (ScenarioError).
TuneSpec make_spec(const TuneOptions& o) {
  TuneSpec s;
  s.scenario = o.scenario;
  s.more_scenarios = o.scenes;
  if (o.across != "mean" && o.across != "worst")
    throw ScenarioError("--across " + o.across, 0, 0, "", "unknown aggregate (allowed: mean, worst)");
  s.across = o.across == "worst" ? TuneSpec::Across::worst : TuneSpec::Across::mean;
  s.overlays = o.overlays;
  s.sets = o.sets;
  if (o.steps > 0) s.sets.push_back("steps=" + std::to_string(o.steps));
  s.controller = o.controller;
  if (!o.controller.empty()) check_controller(o.controller, "--controller");
  for (const auto& p : o.params) s.parameters.push_back(parse_tune_parameter(p));
  // --param-vector KEY=LO:HI: one parameter per item of the list of numbers
  // the scenario (with its overlays and sets) holds at KEY.
  for (const auto& v : o.param_vectors) {
    const TuneParameter base = parse_tune_parameter(v);
    std::vector<std::string> sets = s.sets;
    if (!s.controller.empty()) sets.push_back("controller.name=" + s.controller);
    const LoadedScenario l = load_scenario(o.scenario, sets, o.overlays);
    const Json* at = value_at(l.resolved, base.key);
    if (!at || !at->is_array() || at->empty() || !std::all_of(at->begin(), at->end(), [](const Json& x) { return x.is_number(); }))
      throw ScenarioError("--param-vector " + base.key, 0, 0, "",
                          "the scenario holds no list of numbers there; give the list (its length is the number of tuned values), "
                          "for example with --overlay");
    for (size_t i = 0; i < at->size(); ++i) {
      TuneParameter p = base;
      p.key = base.key + "." + std::to_string(i);
      s.parameters.push_back(p);
    }
  }
  const auto known = tunable_indicators();
  for (const auto& m : o.minimize) s.objectives.push_back({parse_run_statistic(m, known, "--minimize"), false});
  for (const auto& m : o.maximize) s.objectives.push_back({parse_run_statistic(m, known, "--maximize"), true});
  for (const auto& c : o.constraints) s.constraints.push_back(parse_tune_constraint(c, known));
  for (const auto& n : o.never) {
    const size_t eq = n.find('=');
    double v = 0;
    char* end = nullptr;
    if (eq == std::string::npos || eq == 0 || eq + 1 == n.size() || (v = std::strtod(n.c_str() + eq + 1, &end), *end != '\0') ||
        !std::isfinite(v))
      throw ScenarioError("--never " + n, 0, 0, "", "expected indicator=VALUE, VALUE a finite number");
    s.never[n.substr(0, eq)] = v;
  }
  s.first_seed = o.first_seed;
  s.seeds = o.seeds;
  return s;
}

std::string algorithm_of(const TuneOptions& o, size_t objectives) {
  const std::string a = o.algorithm.empty() ? (objectives > 1 ? "nsga2" : "cmaes") : o.algorithm;
  if (!contains(single_objective, a) && !contains(multi_objective, a))
    throw ScenarioError("--algorithm " + a, 0, 0, "",
                        "unknown algorithm (one objective: cmaes, xnes, pso, sade, gaco; two or more: nsga2, moead)");
  if (objectives > 1 && !contains(multi_objective, a))
    throw ScenarioError("--algorithm " + a, 0, 0, "", "optimises one objective; with two or more use nsga2 or moead");
  if (objectives == 1 && !contains(single_objective, a))
    throw ScenarioError("--algorithm " + a, 0, 0, "", "needs two or more objectives; with one use cmaes, xnes, pso, sade or gaco");
  return a;
}

std::int64_t population_of(const TuneOptions& o, const std::string& algorithm) {
  if (o.population == 0) return contains(multi_objective, algorithm) ? 32 : 16;
  if (algorithm == "nsga2" && (o.population % 4 != 0 || o.population < 8))
    throw ScenarioError("--population", 0, 0, "", "nsga2 needs a multiple of 4, at least 8");
  if (algorithm == "moead" && o.population < 8) throw ScenarioError("--population", 0, 0, "", "moead needs at least 8");
  if (algorithm == "sade" && o.population < 7) throw ScenarioError("--population", 0, 0, "", "sade needs at least 7");
  if (algorithm == "cmaes" && o.population < 5) throw ScenarioError("--population", 0, 0, "", "cmaes needs at least 5");
  if (algorithm == "xnes" && o.population < 4) throw ScenarioError("--population", 0, 0, "", "xnes needs at least 4");
  if (o.population < 2) throw ScenarioError("--population", 0, 0, "", "needs at least 2");
  return o.population;
}

pagmo::algorithm make_algorithm(const std::string& a, std::int64_t population, double sigma, unsigned seed) {
  // One generation per evolve call, keeping the adapted state between calls
  // (memory), so the loop can count evaluations; tolerances that never stop
  // a noisy search early.
  const double tol = 1e-12;
  if (a == "cmaes") return pagmo::algorithm{pagmo::cmaes(1, -1, -1, -1, -1, sigma, tol, tol, true, true, seed)};
  if (a == "xnes") return pagmo::algorithm{pagmo::xnes(1, -1, -1, -1, sigma, tol, tol, true, true, seed)};
  if (a == "pso") return pagmo::algorithm{pagmo::pso(1, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, true, seed)};
  if (a == "sade") return pagmo::algorithm{pagmo::sade(1, 2u, 1u, tol, tol, true, seed)};
  if (a == "gaco")
    return pagmo::algorithm{pagmo::gaco(1, static_cast<unsigned>(population), 1.0, 0., 0.01, 1u, 7u, 100000u, 100000u, 0., true, seed)};
  if (a == "nsga2") return pagmo::algorithm{pagmo::nsga2(1, 0.95, 10., 0.01, 50., seed)};
  return pagmo::algorithm{pagmo::moead(1, "low discrepancy", "tchebycheff",
                                       static_cast<pagmo::population::size_type>(std::min<std::int64_t>(20, population - 1)), 1.0, 0.5, 20.,
                                       0.9, 2u, true, seed)};
}

// The evaluations of one tuning: computed, or replayed from the folder of
// an earlier, interrupted one; written as they come, each with its runs.
class Evaluator {
 public:
  Evaluator(const TuneProblem& problem, const TuneOptions& o, fs::path dir, Progress* progress)
      : problem_(problem), o_(o), dir_(std::move(dir)), progress_(progress), columns_(compared_indicators(false)) {}

  // Loads the evaluations already in the folder (resume) and opens the files for appending.
  void open(bool resume) {
    const auto& spec = problem_.spec();
    std::string eval_header = "evaluation,feasible";
    for (const auto& p : spec.parameters) eval_header.append(",").append(p.key);
    for (const auto& ob : spec.objectives) eval_header.append(",").append(ob.of.text);
    for (size_t i = 0; i < spec.constraints.size(); ++i) eval_header.append(",").append(o_.constraints[i]);
    for (const auto& p : spec.parameters) eval_header.append(",u:").append(p.key);
    std::string runs_header = spec.more_scenarios.empty() ? "evaluation,seed" : "evaluation,scene,seed";
    for (const auto& c : columns_) runs_header.append(",").append(c.key);
    std::vector<std::string> kept_runs;
    if (resume) {
      std::string h;
      const auto rows = read_rows(dir_ / "evaluations.csv", h);
      if (h != eval_header) throw ScenarioError((dir_ / "evaluations.csv").string(), 1, 1, "", "the header does not match tune.json");
      const size_t np = spec.parameters.size(), no = spec.objectives.size(), nc = spec.constraints.size();
      for (const auto& r : rows) {
        if (r.size() != 2 + 2 * np + no + nc || r[0] != std::to_string(cached_.size())) break;
        Cached c;
        for (size_t i = 0; i < no; ++i) c.objectives.push_back(std::strtod(r[2 + np + i].c_str(), nullptr));
        for (size_t i = 0; i < nc; ++i) c.constraints.push_back(std::strtod(r[2 + np + no + i].c_str(), nullptr));
        for (size_t i = 0; i < np; ++i) c.x.push_back(std::strtod(r[2 + np + no + nc + i].c_str(), nullptr));
        std::string line = r[0];
        for (size_t i = 1; i < r.size(); ++i) line.append(",").append(r[i]);
        c.line = line;
        cached_.push_back(std::move(c));
      }
      std::string rh;
      for (const auto& r : read_rows(dir_ / "runs.csv", rh)) {
        if (r.empty() || r[0].empty() || std::strtoll(r[0].c_str(), nullptr, 10) >= static_cast<long long>(cached_.size())) continue;
        std::string line = r[0];
        for (size_t i = 1; i < r.size(); ++i) line.append(",").append(r[i]);
        kept_runs.push_back(line);
      }
    }
    // Rewritten from what was kept: a row cut by a kill is gone.
    evals_.open(dir_ / "evaluations.csv", std::ios::binary | std::ios::trunc);
    evals_ << eval_header << '\n';
    for (const auto& c : cached_) evals_ << c.line << '\n';
    runs_.open(dir_ / "runs.csv", std::ios::binary | std::ios::trunc);
    runs_ << runs_header << '\n';
    for (const auto& l : kept_runs) runs_ << l << '\n';
    evals_.flush();
    runs_.flush();
    if (!evals_ || !runs_) throw std::runtime_error("cannot write in " + dir_.string());
  }

  std::int64_t replayed() const { return static_cast<std::int64_t>(cached_.size()); }
  std::int64_t count() const { return count_; }

  // The fitness pagmo sees for decision vector x in [0, 1]^n: objectives
  // (negated when maximised), then constraints as c <= 0.
  pagmo::vector_double fitness(const pagmo::vector_double& x) {
    if (count_ >= o_.budget) throw BudgetReached{};
    if (interrupted()) throw Interrupted{};
    const auto& spec = problem_.spec();
    Record r;
    r.x = x;
    const std::int64_t index = count_;
    if (index < replayed()) {
      const Cached& c = cached_[index];
      if (c.x != x)
        throw std::runtime_error("evaluation " + std::to_string(index) + " in " + (dir_ / "evaluations.csv").string() +
                                 " is not where this tuning goes (a different entrap version or an edited folder); start a new --out");
      r.objectives = c.objectives;
      r.constraints = c.constraints;
    } else {
      std::vector<double> values;
      for (size_t i = 0; i < x.size(); ++i) {
        const TuneParameter& p = spec.parameters[i];
        values.push_back(p.value(p.coordinate_lo() + x[i] * (p.coordinate_hi() - p.coordinate_lo())));
      }
      ManyRunsOptions mo;
      mo.threads = o_.threads;
      mo.stop = [] { return interrupted(); };
      const std::optional<TuneEvaluation> e = problem_.evaluate(values, spec.first_seed, spec.seeds, across_ranks(mo));
      if (!e) throw Interrupted{};
      r.objectives = e->objectives;
      r.constraints = e->constraints;
      write(index, *e, x);
    }
    r.feasible = true;
    for (size_t i = 0; i < spec.constraints.size(); ++i) r.feasible = r.feasible && spec.constraints[i].holds(r.constraints[i]);
    records_.push_back(r);
    ++count_;
    note_best();
    if (progress_) progress_->update(count_);
    pagmo::vector_double f;
    for (size_t i = 0; i < spec.objectives.size(); ++i) f.push_back(spec.objectives[i].maximize ? -r.objectives[i] : r.objectives[i]);
    for (size_t i = 0; i < spec.constraints.size(); ++i) f.push_back(spec.constraints[i].violation(r.constraints[i]));
    return f;
  }

  struct Record {
    pagmo::vector_double x;
    std::vector<double> objectives, constraints;
    bool feasible = true;
  };
  const std::vector<Record>& records() const { return records_; }

  // The parameter values of decision vector x.
  std::vector<double> values_of(const pagmo::vector_double& x) const {
    std::vector<double> v;
    for (size_t i = 0; i < x.size(); ++i) {
      const TuneParameter& p = problem_.spec().parameters[i];
      v.push_back(p.value(p.coordinate_lo() + x[i] * (p.coordinate_hi() - p.coordinate_lo())));
    }
    return v;
  }

  // The index of the best feasible evaluation by the first objective (then
  // the next ones, then the earliest), or -1.
  std::int64_t best() const {
    const auto& obj = problem_.spec().objectives;
    std::int64_t b = -1;
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(records_.size()); ++i) {
      if (!records_[i].feasible) continue;
      if (b < 0 || better(records_[i], records_[b], obj)) b = i;
    }
    return b;
  }

 private:
  struct Cached {
    std::vector<double> x, objectives, constraints;
    std::string line;
  };

  static bool better(const Record& a, const Record& b, const std::vector<TuneObjective>& obj) {
    for (size_t i = 0; i < obj.size(); ++i) {
      const double fa = obj[i].maximize ? -a.objectives[i] : a.objectives[i];
      const double fb = obj[i].maximize ? -b.objectives[i] : b.objectives[i];
      if (fa != fb) return fa < fb;
    }
    return false;
  }

  void write(std::int64_t index, const TuneEvaluation& e, const pagmo::vector_double& x) {
    const auto& spec = problem_.spec();
    for (size_t k = 0; k < e.runs.size(); ++k) {
      const std::int64_t scene = static_cast<std::int64_t>(k) / spec.seeds,
                         seed = spec.first_seed + static_cast<std::int64_t>(k) % spec.seeds;
      runs_ << index;
      if (!spec.more_scenarios.empty()) runs_ << ',' << scene;
      runs_ << ',' << seed;
      for (const auto& c : columns_) {
        const Json& v = e.runs[k].contains(c.key) ? e.runs[k][c.key] : Json();
        runs_ << ',' << (v.is_number() ? csv_number(v.get<double>()) : "");
      }
      runs_ << '\n';
    }
    runs_.flush();
    // The evaluation's row only once its runs are in: a kill never leaves a row without them.
    evals_ << index << ',' << (e.feasible ? 1 : 0);
    for (size_t i = 0; i < e.values.size(); ++i) evals_ << ',' << spec.parameters[i].text(e.values[i]);
    for (const double v : e.objectives) evals_ << ',' << csv_number(v);
    for (const double v : e.constraints) evals_ << ',' << csv_number(v);
    for (const double u : x) evals_ << ',' << csv_number(u);
    evals_ << '\n';
    evals_.flush();
    if (!evals_ || !runs_) throw std::runtime_error("cannot write in " + dir_.string());
  }

  void note_best() {
    if (!progress_) return;
    const std::int64_t b = best();
    const auto& ob = problem_.spec().objectives[0];
    progress_->note(b < 0
                        ? "no evaluation meets the constraints yet"
                        : "best " + ob.of.text + " " + format_value(records_[b].objectives[0]) + " (evaluation " + std::to_string(b) + ")");
  }

  static std::string format_value(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
  }

  const TuneProblem& problem_;
  const TuneOptions& o_;
  fs::path dir_;
  Progress* progress_;
  std::vector<IndicatorColumn> columns_;
  std::vector<Cached> cached_;
  std::vector<Record> records_;
  std::int64_t count_ = 0;
  std::ofstream evals_, runs_;
};

// The problem as pagmo sees it: the unit box, the objectives and constraints.
struct TuneUdp {
  std::shared_ptr<Evaluator> evaluator;
  size_t dims = 1, objectives = 1, constraints = 0;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return evaluator->fitness(x); }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(dims, 0.0), pagmo::vector_double(dims, 1.0)};
  }
  pagmo::vector_double::size_type get_nobj() const { return objectives; }
  pagmo::vector_double::size_type get_nic() const { return constraints; }
  pagmo::thread_safety get_thread_safety() const { return pagmo::thread_safety::none; }
  std::string get_name() const { return "entrap tune"; }
};

// best.yaml: the parameters as a nested map of scenario keys.
std::string overlay_text(const std::vector<std::pair<std::string, std::string>>& entries, const std::string& comment) {
  // Nested maps from the key paths, in the order given.
  struct Node {
    std::vector<std::pair<std::string, Node>> children;
    std::string value;
  };
  Node root;
  for (const auto& [key, value] : entries) {
    Node* n = &root;
    std::stringstream ss(key);
    for (std::string k; std::getline(ss, k, '.');) {
      auto it = std::find_if(n->children.begin(), n->children.end(), [&](const auto& c) { return c.first == k; });
      if (it == n->children.end()) {
        n->children.emplace_back(k, Node{});
        it = n->children.end() - 1;
      }
      n = &it->second;
    }
    n->value = value;
  }
  std::string out = comment;
  // (A node whose keys are 0, 1, ... in order: a list, from --param-vector.)
  const auto is_list = [](const Node& n) {
    if (n.children.empty()) return false;
    for (size_t i = 0; i < n.children.size(); ++i)
      if (n.children[i].first != std::to_string(i) || !n.children[i].second.children.empty()) return false;
    return true;
  };
  std::function<void(const Node&, int)> emit = [&](const Node& n, int depth) {
    for (const auto& [k, c] : n.children) {
      out += std::string(2 * depth, ' ') + k + ":";
      if (is_list(c)) {
        out += " [";
        for (size_t i = 0; i < c.children.size(); ++i) out += (i ? ", " : "") + c.children[i].second.value;
        out += "]\n";
      } else if (c.children.empty()) {
        out += " ";
        out += c.value + "\n";
      } else {
        out += "\n";
        emit(c, depth + 1);
      }
    }
  };
  emit(root, 0);
  return out;
}

// What the steps of one tuning share.
struct TuneRun {
  TuneOptions o;
  TuneSpec spec;
  std::vector<double> start;  // --start scenario: the first individual's coordinates
  std::string algorithm;
  std::int64_t population = 0;
  fs::path dir;
  std::string name, controller;
};

// --resume: the tuning is the folder's (its tune.json); only the budget,
// threads and quiet may change. Returns the folder.
fs::path resumed_options(TuneOptions& o, const std::function<bool(const std::string&)>& given) {
  fs::path dir;
  for (const char* opt : {"scenario",
                          "--controller",
                          "--param",
                          "--minimize",
                          "--maximize",
                          "--constraint",
                          "--never",
                          "--set",
                          "--overlay",
                          "--seeds",
                          "--first-seed",
                          "--steps",
                          "--algorithm",
                          "--population",
                          "--seed",
                          "--holdout",
                          "--holdout-first-seed",
                          "--out",
                          "--constraint-method",
                          "--penalty-weight",
                          "--scene",
                          "--across",
                          "--param-vector",
                          "--start",
                          "--sigma"})
    if (given(opt))
      throw ScenarioError(
          std::string("--resume ") + o.resume, 0, 0, "",
          std::string("the tuning is the folder's (tune.json); ") + opt + " cannot be changed (only --budget, --threads, --quiet)");
  dir = o.resume;
  if (!fs::exists(dir / "tune.json")) throw ScenarioError(o.resume, 0, 0, "", "not a tuning folder (no tune.json)");
  Json saved;
  try {
    std::ifstream in(dir / "tune.json", std::ios::binary);
    saved = Json::parse(in);
    TuneOptions from = options_from_json(saved.at("options"));
    from.threads = o.threads;
    from.quiet = o.quiet;
    if (given("--budget")) from.budget = o.budget;
    from.resume = o.resume;
    o = from;
  } catch (const Json::exception& e) {
    throw ScenarioError((dir / "tune.json").string(), 0, 0, "", std::string("unreadable: ") + e.what());
  }
  return dir;
}

// --start scenario: the optimiser's coordinates (0 to 1 between a key's
// bounds) of the values the scenario (with its overlays and sets) holds at
// the tuned keys, clamped into the bounds.
std::vector<double> start_coordinates(const TuneSpec& spec, const Json& resolved) {
  std::vector<double> x;
  for (const TuneParameter& p : spec.parameters) {
    const Json* at = value_at(resolved, p.key);
    if (!at || !at->is_number())
      throw ScenarioError("--start scenario", 0, 0, p.key,
                          "the scenario holds no number here to start from (give one with --set or --overlay)");
    const double v = at->get<double>();
    if (p.log && !(v > 0.0))
      throw ScenarioError("--start scenario", 0, 0, p.key,
                          "is " + p.text(v) + "; a key searched on a log scale starts from a positive value");
    // (The optimiser's coordinates: 0 at the low bound, 1 at the high one.)
    const double c = p.log ? std::log(v) : v;
    x.push_back(std::clamp((c - p.coordinate_lo()) / (p.coordinate_hi() - p.coordinate_lo()), 0.0, 1.0));
  }
  return x;
}

// The options' checks that need the spec: the algorithm, the population
// within the budget, held-out seeds apart from the tuning seeds, the
// constraint method.
void check_options(const TuneOptions& o, std::int64_t population) {
  if (o.budget < population)
    throw ScenarioError("--budget", 0, 0, "", "must be at least the population (" + std::to_string(population) + ")");
  if (o.holdout > 0 && o.holdout_first_seed < o.first_seed + o.seeds && o.first_seed < o.holdout_first_seed + o.holdout)
    throw ScenarioError("--holdout-first-seed", 0, 0, "",
                        "the held-out seeds " + std::to_string(o.holdout_first_seed) + " to " +
                            std::to_string(o.holdout_first_seed + o.holdout - 1) + " overlap the tuning seeds " +
                            std::to_string(o.first_seed) + " to " + std::to_string(o.first_seed + o.seeds - 1));
  if (o.constraint_method != "weighted" && o.constraint_method != "kuri" && o.constraint_method != "death")
    throw ScenarioError("--constraint-method " + o.constraint_method, 0, 0, "", "unknown method (allowed: weighted, kuri, death)");
  if (!(o.penalty_weight > 0) || !std::isfinite(o.penalty_weight))
    throw ScenarioError("--penalty-weight", 0, 0, "", "must be a finite number above zero");
}

// A new tuning's folder and its tune.json (what --resume reads back).
void open_folder(TuneRun& t, const LoadedScenario& base) {
  const TuneOptions& o = t.o;
  fs::path& dir = t.dir;
  dir = o.out.empty() ? "runs/tune-" + safe_folder_name(t.name) + "-" + safe_folder_name(t.controller) : o.out;
  if (fs::exists(dir) && !fs::is_empty(dir))
    throw ScenarioError(
        dir.string(), 0, 0, "",
        "exists and is not empty; `entrap tune --resume " + dir.string() + "` continues a tuning there, or choose another --out");
  fs::create_directories(dir);
  Json j;
  j["entrap_version"] = version;
  j["options"] = options_json(o);
  j["resolved_defaults"] = base.resolved;
  write_file(dir / "tune.json", j.dump(2) + "\n");
}

// The optimiser: pagmo's algorithm on the unit box, one generation at a
// time until the budget is spent (or it converges). Returns the exit status
// when it stopped early (an optimiser's error, an interrupt), else nothing;
// `converged` when a generation asked for no new evaluation.
std::optional<int> optimise(const TuneRun& t, const std::shared_ptr<Evaluator>& evaluator, Progress& progress, bool& converged) {
  const TuneOptions& o = t.o;
  const TuneSpec& spec = t.spec;
  const std::string& algorithm = t.algorithm;
  const std::int64_t population = t.population;
  const fs::path& dir = t.dir;
  // Algorithms without constraint handling (all but gaco) see the constraints through pagmo's
  // unconstrain meta-problem (docs/guides/tuning.md); the best and the front are
  // chosen among the evaluations that meet them, whatever the method.
  TuneUdp udp{evaluator, spec.parameters.size(), spec.objectives.size(), spec.constraints.size()};
  const bool native_constraints = algorithm == "gaco";
  pagmo::problem prob{udp};
  if (!spec.constraints.empty() && !native_constraints) {
    const std::string method = o.constraint_method == "death" ? "death penalty" : o.constraint_method;
    const pagmo::vector_double weights =
        method == "weighted" ? pagmo::vector_double(spec.constraints.size(), o.penalty_weight) : pagmo::vector_double{};
    prob = pagmo::problem{pagmo::unconstrain{udp, method, weights}};
  }
  try {
    // (--start scenario: the scenario's values, then the rest at random.)
    const std::int64_t drawn = population - (t.start.empty() ? 0 : 1);
    pagmo::population pop{prob, static_cast<pagmo::population::size_type>(drawn), static_cast<unsigned>(o.seed)};
    if (!t.start.empty()) pop.push_back(t.start);
    pagmo::algorithm algo = make_algorithm(algorithm, population, o.sigma, static_cast<unsigned>(o.seed) + 1u);
    for (;;) {
      const std::int64_t before = evaluator->count();
      pop = algo.evolve(pop);
      if (evaluator->count() == before) {
        converged = true;
        break;
      }
    }
  } catch (const BudgetReached&) {
  } catch (const std::invalid_argument& e) {
    // pagmo's own checks: its message is several lines; the "what:" one says it.
    std::string what = e.what();
    const size_t at = what.find("what: ");
    what = at == std::string::npos ? what : what.substr(at + 6);
    what = what.substr(0, what.find('\n'));
    progress.finish();
    std::cerr << "entrap: pagmo (" << algorithm << "): " << what << "\n";
    return internal_error;
  } catch (const Interrupted&) {
    progress.finish();
    std::cerr << "entrap: interrupted; " << dir.string() << " holds " << evaluator->count() << " evaluations; `entrap tune --resume "
              << dir.string() << "` continues\n";
    return 130;
  }
  return std::nullopt;
}

// The result's best feasible evaluation, written as best.yaml; its values
// (empty when no evaluation met the constraints).
std::vector<double> record_best(const TuneRun& t, const Evaluator& evaluator, Json& result) {
  const TuneOptions& o = t.o;
  const TuneSpec& spec = t.spec;
  const std::string &name = t.name, &controller = t.controller, &algorithm = t.algorithm;
  const fs::path& dir = t.dir;
  const auto& records = evaluator.records();
  const std::int64_t best = evaluator.best();
  std::vector<double> best_values;
  if (best >= 0) {
    best_values = evaluator.values_of(records[best].x);
    Json b;
    b["evaluation"] = best;
    for (size_t i = 0; i < best_values.size(); ++i) b["parameters"][spec.parameters[i].key] = best_values[i];
    for (size_t i = 0; i < spec.objectives.size(); ++i) b["objectives"][spec.objectives[i].of.text] = records[best].objectives[i];
    for (size_t i = 0; i < spec.constraints.size(); ++i) b["constraints"][o.constraints[i]] = records[best].constraints[i];
    result["best"] = b;
    std::string comment = "# entrap tune: best of " + std::to_string(records.size()) + " evaluations (evaluation " + std::to_string(best) +
                          ") of " + name + ", controller " + controller + ", " + algorithm + ", seeds " + std::to_string(o.first_seed) +
                          " to " + std::to_string(o.first_seed + o.seeds - 1) +
                          "\n# Use: entrap run|compare|tune SCENARIO --overlay best.yaml\n";
    std::vector<std::pair<std::string, std::string>> entries;
    for (size_t i = 0; i < best_values.size(); ++i) entries.emplace_back(spec.parameters[i].key, spec.parameters[i].text(best_values[i]));
    // The controller is part of what was tuned.
    if (!o.controller.empty()) entries.emplace_back("controller.name", controller);
    write_file(dir / "best.yaml", overlay_text(entries, comment));
  } else {
    result["best"] = nullptr;
  }
  return best_values;
}

// Several objectives: the non-dominated feasible evaluations, pareto.csv.
void write_front(const TuneRun& t, const Evaluator& evaluator, Json& result) {
  const TuneSpec& spec = t.spec;
  const fs::path& dir = t.dir;
  const auto& records = evaluator.records();
  // Non-dominated feasible evaluations (pagmo's non-dominated sorting), in evaluation order.
  std::vector<std::int64_t> feasible;
  std::vector<pagmo::vector_double> points;
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(records.size()); ++i) {
    if (!records[i].feasible) continue;
    feasible.push_back(i);
    pagmo::vector_double f;
    for (size_t k = 0; k < spec.objectives.size(); ++k)
      f.push_back(spec.objectives[k].maximize ? -records[i].objectives[k] : records[i].objectives[k]);
    points.push_back(f);
  }
  std::vector<std::int64_t> front;
  if (!points.empty()) {
    const auto fronts = std::get<0>(pagmo::fast_non_dominated_sorting(points));
    for (const auto idx : fronts[0]) front.push_back(feasible[idx]);
    std::sort(front.begin(), front.end());
  }
  std::string csv = "evaluation";
  for (const auto& p : spec.parameters) csv.append(",").append(p.key);
  for (const auto& ob : spec.objectives) csv.append(",").append(ob.of.text);
  csv += "\n";
  for (const std::int64_t i : front) {
    csv += std::to_string(i);
    for (const double v : evaluator.values_of(records[i].x)) {
      csv += ",";
      csv += csv_number(v);
    }
    for (const double v : records[i].objectives) {
      csv += ",";
      csv += csv_number(v);
    }
    csv += "\n";
  }
  write_file(dir / "pareto.csv", csv);
  result["pareto_size"] = front.size();
}

// Held out: the scenario's own values and the best, on seeds not tuned on
// (holdout.csv, holdout-runs.csv, and whether the best beats the defaults).
// False when interrupted.
bool hold_out(const TuneRun& t, const TuneProblem& problem, std::int64_t best, const std::vector<double>& best_values, Json& result) {
  const TuneOptions& o = t.o;
  const TuneSpec& spec = t.spec;
  const fs::path& dir = t.dir;
  std::string csv = "which,first_seed,seeds,feasible";
  for (const auto& ob : spec.objectives) csv.append(",").append(ob.of.text);
  for (const auto& c : o.constraints) csv.append(",").append(c);
  csv += "\n";
  const bool several = !spec.more_scenarios.empty();
  std::string runs_csv = several ? "which,scene,seed" : "which,seed";
  const auto columns = compared_indicators(false);
  for (const auto& c : columns) runs_csv.append(",").append(c.key);
  runs_csv += "\n";
  Progress hp("held-out seeds", 2 * o.holdout, "run");
  std::int64_t done = 0;
  std::vector<std::pair<std::string, std::vector<double>>> which = {{"defaults", {}}};
  if (best >= 0) which.emplace_back("best", best_values);
  for (const auto& [label, values] : which) {
    ManyRunsOptions mo;
    mo.threads = o.threads;
    mo.stop = [] { return interrupted(); };
    mo.progress = [&, base_done = done](std::int64_t f, std::int64_t) {
      if (!o.quiet) hp.update(base_done + f);
    };
    const auto e = problem.evaluate(values, o.holdout_first_seed, o.holdout, across_ranks(mo));
    if (!e) {
      hp.finish();
      std::cerr << "entrap: interrupted during the held-out runs; the tuning's evaluations are in " << dir.string() << "\n";
      return 130;
    }
    done += o.holdout;
    csv += label + "," + std::to_string(o.holdout_first_seed) + "," + std::to_string(o.holdout) + "," + (e->feasible ? "1" : "0");
    Json h;
    for (size_t i = 0; i < e->objectives.size(); ++i) {
      csv += ",";
      csv += csv_number(e->objectives[i]);
      h["objectives"][spec.objectives[i].of.text] = e->objectives[i];
    }
    for (size_t i = 0; i < e->constraints.size(); ++i) {
      csv += ",";
      csv += csv_number(e->constraints[i]);
      h["constraints"][o.constraints[i]] = e->constraints[i];
    }
    h["feasible"] = e->feasible;
    result["holdout"][label] = h;
    csv += "\n";
    for (size_t k = 0; k < e->runs.size(); ++k) {
      runs_csv += label + ",";
      if (several) runs_csv += std::to_string(static_cast<std::int64_t>(k) / o.holdout) + ",";
      runs_csv += std::to_string(o.holdout_first_seed + static_cast<std::int64_t>(k) % o.holdout);
      for (const auto& c : columns) {
        const Json& v = e->runs[k].contains(c.key) ? e->runs[k][c.key] : Json();
        runs_csv += ",";
        runs_csv += (v.is_number() ? csv_number(v.get<double>()) : std::string());
      }
      runs_csv += "\n";
    }
  }
  hp.finish();
  result["holdout_seeds"] = {o.holdout_first_seed, o.holdout_first_seed + o.holdout - 1};
  // Whether the best beats the scenario's own values on seeds it never saw:
  // feasibility first, then every objective at least as good and one better.
  if (result["holdout"].contains("best")) {
    const Json& hb = result["holdout"]["best"];
    const Json& hd = result["holdout"]["defaults"];
    bool defaults_better = false;
    if (hd["feasible"].get<bool>() != hb["feasible"].get<bool>()) {
      defaults_better = hd["feasible"].get<bool>();
    } else {
      bool no_worse = true, better = false;
      for (const auto& ob : spec.objectives) {
        const double d = hd["objectives"][ob.of.text].get<double>(), b = hb["objectives"][ob.of.text].get<double>();
        const double gain = ob.maximize ? d - b : b - d;  // > 0: the defaults are better
        no_worse = no_worse && gain >= 0.0;
        better = better || gain > 0.0;
      }
      defaults_better = no_worse && better;
    }
    result["holdout_better"] = defaults_better ? "defaults" : "best";
  }
  write_file(dir / "holdout.csv", csv);
  write_file(dir / "holdout-runs.csv", runs_csv);
  return true;
}

// The summary on stdout.
void print_summary(const TuneRun& t, std::size_t evaluations, bool converged, double seconds, std::int64_t best,
                   const std::vector<double>& best_values, const Json& result) {
  const TuneOptions& o = t.o;
  const TuneSpec& spec = t.spec;
  const std::string &name = t.name, &controller = t.controller, &algorithm = t.algorithm;
  const fs::path& dir = t.dir;
  std::printf("entrap tune: %s, controller %s, %s, %zu evaluations of %lld seeds (%lld to %lld)%s in %.1f s\n", name.c_str(),
              controller.c_str(), algorithm.c_str(), evaluations, static_cast<long long>(o.seeds), static_cast<long long>(o.first_seed),
              static_cast<long long>(o.first_seed + o.seeds - 1), converged ? ", converged" : "", seconds);
  if (best < 0) {
    std::printf("  no evaluation met the constraints: no best.yaml\n");
  } else {
    std::printf("  best: evaluation %lld\n", static_cast<long long>(best));
    for (size_t i = 0; i < best_values.size(); ++i)
      std::printf("    %s = %s\n", spec.parameters[i].key.c_str(), spec.parameters[i].text(best_values[i]).c_str());
    const auto show = [&](const char* label, const Json& h) {
      std::printf("  %s:", label);
      for (size_t i = 0; i < spec.objectives.size(); ++i)
        std::printf(" %s %.4g;", spec.objectives[i].of.text.c_str(), h["objectives"][spec.objectives[i].of.text].get<double>());
      for (const auto& c : o.constraints) std::printf(" %s: %.4g;", c.c_str(), h["constraints"][c].get<double>());
      std::printf("\n");
    };
    show("on the tuning seeds", result["best"]);
    if (result.contains("holdout")) {
      char label[96];
      std::snprintf(label, sizeof label, "held-out seeds %lld to %lld, best", static_cast<long long>(o.holdout_first_seed),
                    static_cast<long long>(o.holdout_first_seed + o.holdout - 1));
      show(label, result["holdout"]["best"]);
      std::snprintf(label, sizeof label, "held-out seeds, the scenario's own values");
      show(label, result["holdout"]["defaults"]);
    }
  }
  if (spec.objectives.size() > 1) std::printf("  front: %zu evaluations in pareto.csv\n", result["pareto_size"].get<size_t>());
  std::printf("wrote %s/ (evaluations.csv, runs.csv%s%s%s, result.json)\n", dir.string().c_str(), best >= 0 ? ", best.yaml" : "",
              spec.objectives.size() > 1 ? ", pareto.csv" : "", o.holdout > 0 ? ", holdout.csv" : "");
}

int tune(TuneOptions o, const std::function<bool(const std::string&)>& given) {
  const bool resume = !o.resume.empty();
  TuneRun t;
  if (resume) t.dir = resumed_options(o, given);
  if (o.threads > 0) o.threads = usable_threads(o.threads);
  t.spec = make_spec(o);
  t.algorithm = algorithm_of(o, t.spec.objectives.size());
  t.population = population_of(o, t.algorithm);
  check_options(o, t.population);
  t.o = o;
  const TuneProblem problem(t.spec);
  const LoadedScenario base = problem.scenario({});
  t.name = base.scene->name;
  t.controller = base.resolved["controller"]["name"].get<std::string>();
  if (o.start == "scenario") t.start = start_coordinates(t.spec, base.resolved);
  if (!resume) open_folder(t, base);

  catch_interrupts();
  Progress progress("tune " + t.name + " (" + t.controller + ", " + t.algorithm + ")", o.budget, "evaluation");
  auto evaluator = std::make_shared<Evaluator>(problem, o, t.dir, o.quiet ? nullptr : &progress);
  evaluator->open(resume);
  const auto started = std::chrono::steady_clock::now();
  bool converged = false;
  if (const auto stopped = optimise(t, evaluator, progress, converged)) return *stopped;
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  // The result: the best feasible evaluation, the front, the held-out check.
  Json result;
  result["entrap_version"] = version;
  result["algorithm"] = t.algorithm;
  result["population"] = t.population;
  result["evaluations"] = evaluator->records().size();
  result["converged"] = converged;
  result["tuning_seeds"] = {o.first_seed, o.first_seed + o.seeds - 1};
  if (!o.scenes.empty()) {
    // The scenarios, in the order of runs.csv's `scene` column, and how their statistics combine.
    result["scenarios"] = Json::array({o.scenario});
    for (const auto& s : o.scenes) result["scenarios"].push_back(s);
    result["across"] = o.across;
  }
  const std::int64_t best = evaluator->best();
  const std::vector<double> best_values = record_best(t, *evaluator, result);
  if (t.spec.objectives.size() > 1) write_front(t, *evaluator, result);
  if (o.holdout > 0 && !hold_out(t, problem, best, best_values, result)) return 130;
  write_file(t.dir / "result.json", result.dump(2) + "\n");
  if (!o.quiet) print_summary(t, evaluator->records().size(), converged, seconds, best, best_values, result);
  if (result.value("holdout_better", "") == "defaults")
    std::fprintf(stderr,
                 "entrap: warning: on the held-out seeds the scenario's own values are better than the best found (result.json: "
                 "holdout_better); best.yaml is what the tuning seeds liked, not an improvement: keep the defaults, or tune with more "
                 "--seeds\n");
  return ok;
}

}  // namespace

std::function<int()> add_tune(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("tune", "Optimise scenario parameters (a controller's, or any key) over many seeds with pagmo2");
  auto o = std::make_shared<TuneOptions>();
  add_batch_options(
      cmd, *o,
      {"Seeds per evaluation", "First tuning seed", "Output folder (default: runs/tune-NAME-CONTROLLER); it must be new or empty",
       "Continue the interrupted tuning in this folder (same result as uninterrupted)", BatchHelp{}.threads,
       "Override a scenario field before the tuned keys: key.path=value (repeatable)"});
  cmd->add_option("--controller", o->controller, "Controller to tune (default: the scenario's)");
  const auto many = [&](const char* name, std::vector<std::string>& v, const char* help) { add_repeatable(cmd, name, v, help); };
  many("--scene", o->scenes,
       "Another scenario (file or built-in name) the objectives and constraints are also measured on, with the same keys (repeatable)");
  cmd->add_option("--across", o->across, "How the scenarios' statistics combine: mean (default) or worst")
      ->capture_default_str()
      ->check(CLI::IsMember({"mean", "worst"}));
  many("--param", o->params, "A tuned key and its bounds: key.path=LO:HI[:log][:int] (repeatable)");
  many("--param-vector", o->param_vectors,
       "Every item of the list of numbers at key.path, each within LO:HI (the list's length from the scenario; e.g. a network's "
       "weights): key.path=LO:HI (repeatable)");
  many("--minimize", o->minimize, "An objective to minimise: STAT(indicator), STAT mean, median, min, max or pNN (repeatable)");
  many("--maximize", o->maximize, "An objective to maximise, as --minimize (objectives: the --minimize ones, then the --maximize ones)");
  many("--constraint", o->constraints, "'STAT(indicator) >= X' or '<= X' (repeatable)");
  many("--never", o->never, "What an indicator counts as in a run where it never happened: indicator=VALUE (repeatable)");
  cmd->add_option("--budget", o->budget, "Evaluations at most")->capture_default_str()->check(whole_number(1, 1000000000));
  cmd->add_option("--algorithm", o->algorithm, "cmaes (default), xnes, pso, sade, gaco; several objectives: nsga2 (default), moead");
  cmd->add_option("--population", o->population, "Population size (default: 16, or 32 for nsga2 and moead)")
      ->check(whole_number(0, 1000000));
  cmd->add_option("--seed", o->seed, "The optimiser's seed")->capture_default_str()->check(whole_number(0, 2000000000));
  cmd->add_option("--holdout", o->holdout,
                  "Held-out seeds on which the best and the scenario's own values are measured at the end (0: none)")
      ->capture_default_str()
      ->check(whole_number(0, 100000000));
  cmd->add_option("--holdout-first-seed", o->holdout_first_seed, "First held-out seed")->capture_default_str()->check(whole_number(0));
  cmd->add_option("--constraint-method", o->constraint_method,
                  "How an optimiser without constraint handling sees them: weighted (each objective plus weight x violation), kuri, death")
      ->capture_default_str();
  cmd->add_option("--penalty-weight", o->penalty_weight, "The weight of --constraint-method weighted")->capture_default_str();
  cmd->add_option("--start", o->start,
                  "The first population: random (default), or scenario: one individual at the values the scenario (with --overlay and "
                  "--set) holds at the tuned keys, clamped into the bounds, the rest random")
      ->capture_default_str()
      ->check(CLI::IsMember({"random", "scenario"}));
  cmd->add_option("--sigma", o->sigma,
                  "cmaes and xnes: the first step, as a fraction of each key's range (small with --start scenario: a search near the "
                  "scenario's values)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1.0));
  return [o, cmd] { return tune(*o, [cmd](const std::string& opt) { return cmd->count(opt) > 0; }); };
}

}  // namespace entrap::app
