// entrap sweep: comparisons at every point of a grid of scenario values
// (Cartesian, or zipped), one table of runs, aggregates and tests per
// point, written as it goes and resumable; spread over MPI ranks under
// mpirun.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "cluster.hpp"
#include "commands.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"
#include "entrap/version.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "util.hpp"

namespace entrap::app {

namespace fs = std::filesystem;

namespace {

struct SweepOptions : BatchOptions {
  std::vector<std::string> vary;
  bool zip = false;
  std::string controllers = "agent,grn";
};

Json options_json(const SweepOptions& o) {
  return {{"scenario", o.scenario}, {"vary", o.vary},         {"zip", o.zip},     {"controllers", o.controllers},
          {"sets", o.sets},         {"overlays", o.overlays}, {"seeds", o.seeds}, {"first_seed", o.first_seed},
          {"steps", o.steps}};
}

SweepOptions options_from_json(const Json& j) {
  SweepOptions o;
  o.scenario = j.at("scenario").get<std::string>();
  o.vary = j.at("vary").get<std::vector<std::string>>();
  o.zip = j.at("zip").get<bool>();
  o.controllers = j.at("controllers").get<std::string>();
  o.sets = j.at("sets").get<std::vector<std::string>>();
  o.overlays = j.at("overlays").get<std::vector<std::string>>();
  o.seeds = j.at("seeds").get<std::int64_t>();
  o.first_seed = j.at("first_seed").get<std::int64_t>();
  o.steps = j.at("steps").get<std::int64_t>();
  return o;
}

// A varied key and its values, as given.
struct Varied {
  std::string key;
  std::vector<std::string> values;
};

// "key.path=V1,V2,...": commas inside [] or {} belong to a value.
Varied parse_vary(const std::string& spec) {
  const auto bad = [&](const std::string& what) { return ScenarioError("--vary " + spec, 0, 0, "", what); };
  const KeyAssignment given = parse_key_assignment("--vary", spec, "V1,V2,...", "agents.count=6,12,24");
  Varied v;
  v.key = given.path;
  const std::string& list = given.value;
  if (list.find_first_not_of(' ') == std::string::npos) throw bad("the list of values is empty");
  int depth = 0;
  std::string cur;
  for (size_t i = 0; i <= list.size(); ++i) {
    const char c = i < list.size() ? list[i] : ',';
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c != ',' || depth > 0) {
      cur += c;
      continue;
    }
    const size_t a = cur.find_first_not_of(' '), b = cur.find_last_not_of(' ');
    if (a == std::string::npos) throw bad("an empty value in the list");
    v.values.push_back(cur.substr(a, b - a + 1));
    cur.clear();
  }
  if (v.values.empty()) throw bad("the list of values is empty");
  return v;
}

// The scenario of one controller at one point: the common sets, the
// controller's own ("grn:key=value"), the point's values, the controller.
std::vector<std::string> sets_for(const SweepOptions& o, const std::string& controller, const std::vector<Varied>& varied,
                                  const std::vector<std::string>& values) {
  std::vector<std::string> sets = controller_sets(o.sets, controller);
  for (size_t i = 0; i < varied.size(); ++i) sets.push_back(varied[i].key + "=" + values[i]);
  sets.push_back("controller.name=" + controller);
  if (o.steps > 0) sets.push_back("steps=" + std::to_string(o.steps));
  return sets;
}

// A CSV cell for a value as given (quoted when it holds a comma or a quote).
std::string cell(const std::string& v) {
  if (v.find_first_of(",\"\n") == std::string::npos) return v;
  std::string q = "\"";
  for (const char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// --resume: the sweep is the folder's (its sweep.json); only how it runs
// may change. Returns the folder.
fs::path resumed_options(SweepOptions& o, const std::function<bool(const std::string&)>& given) {
  fs::path dir;
  for (const char* opt :
       {"scenario", "--vary", "--zip", "--controllers", "--set", "--overlay", "--seeds", "--first-seed", "--steps", "--out"})
    if (given(opt))
      throw ScenarioError("--resume " + o.resume, 0, 0, "",
                          std::string("the sweep is the folder's (sweep.json); ") + opt + " cannot be changed (only --threads, --quiet)");
  dir = o.resume;
  if (!fs::exists(dir / "sweep.json")) throw ScenarioError(o.resume, 0, 0, "", "not a sweep folder (no sweep.json)");
  try {
    std::ifstream in(dir / "sweep.json", std::ios::binary);
    SweepOptions from = options_from_json(Json::parse(in).at("options"));
    from.threads = o.threads;
    from.quiet = o.quiet;
    from.resume = o.resume;
    o = from;
  } catch (const Json::exception& e) {
    throw ScenarioError((dir / "sweep.json").string(), 0, 0, "", std::string("unreadable: ") + e.what());
  }
  return dir;
}

// The varied keys and their lists, checked (each key once; zipped lists as
// long as each other).
std::vector<Varied> varied_keys(const SweepOptions& o) {
  if (o.vary.empty()) throw ScenarioError("entrap sweep", 0, 0, "", "give at least one --vary key.path=V1,V2,...");
  std::vector<Varied> varied;
  for (const auto& v : o.vary) {
    varied.push_back(parse_vary(v));
    for (size_t i = 0; i + 1 < varied.size(); ++i)
      if (varied[i].key == varied.back().key) throw ScenarioError("--vary " + v, 0, 0, "", "the key is varied twice; give it once");
  }
  if (o.zip)
    for (const auto& v : varied)
      if (v.values.size() != varied[0].values.size())
        throw ScenarioError("--zip", 0, 0, "",
                            "--vary " + v.key + " has " + std::to_string(v.values.size()) + " values and " + varied[0].key + " has " +
                                std::to_string(varied[0].values.size()) + "; zipped lists must be as long");
  return varied;
}

// The points of the grid, the first --vary slowest (or the lists zipped).
std::vector<std::vector<std::string>> grid_points(const SweepOptions& o, const std::vector<Varied>& varied) {
  std::vector<std::vector<std::string>> points;
  if (o.zip) {
    for (size_t i = 0; i < varied[0].values.size(); ++i) {
      std::vector<std::string> p;
      for (const auto& v : varied) p.push_back(v.values[i]);
      points.push_back(p);
    }
  } else {
    points.emplace_back();
    for (const auto& v : varied) {
      std::vector<std::vector<std::string>> next;
      for (const auto& p : points)
        for (const auto& value : v.values) {
          next.push_back(p);
          next.back().push_back(value);
        }
      points = std::move(next);
    }
  }
  return points;
}

// The scenario at every point for every controller, each checked with its
// placement; an error at a varied key names its --vary and the value.
std::vector<LoadedScenario> load_scenes(const SweepOptions& o, const std::vector<std::string>& names, const std::vector<Varied>& varied,
                                        const std::vector<std::vector<std::string>>& points) {
  std::vector<LoadedScenario> scenes;
  for (const auto& p : points)
    for (const auto& n : names) {
      try {
        scenes.push_back(load_scenario(o.scenario, sets_for(o, n, varied, p), o.overlays));
        (void)scenes.back().initial_state_checked(scenes.back().scene->seed);
      } catch (const ScenarioError& e) {
        // An error at a varied key names its --vary and the value.
        for (size_t i = 0; i < varied.size(); ++i)
          if (e.file() == "--set" &&
              (e.path() == varied[i].key || e.path().rfind(varied[i].key + ".", 0) == 0 || varied[i].key.rfind(e.path() + ".", 0) == 0))
            throw ScenarioError("--vary " + varied[i].key + "=" + p[i], 0, 0, "", e.message());
        throw;
      }
    }
  return scenes;
}

// The tables, in point, controller, seed order: runs.csv, aggregate.csv, tests.csv.
void write_tables(const fs::path& dir, const SweepOptions& o, const std::vector<std::string>& names, const std::vector<Varied>& varied,
                  const std::vector<std::vector<std::string>>& points, const std::vector<LoadedScenario>& scenes,
                  const std::vector<Json>& results) {
  const int nc = static_cast<int>(names.size());
  const std::vector<Json>* runs = &results;
  const std::vector<IndicatorColumn> columns =
      compared_indicators(scenes[0].scene->control_period > 0.0, scenes[0].scene->failures.active());
  std::string keys;
  for (const auto& v : varied) keys += cell(v.key) + ",";
  std::string runs_csv = keys + "controller,seed";
  for (const auto& c : columns) runs_csv.append(",").append(c.key);
  runs_csv += "\n";
  std::string agg = keys + "indicator,controller,runs_with_value,runs,mean,median,ci95_lo,ci95_hi\n";
  std::string tests = keys + "indicator,controller_a,controller_b,u,z,p_two_sided\n";
  for (size_t p = 0; p < points.size(); ++p) {
    std::string at;
    for (const auto& v : points[p]) at += cell(v) + ",";
    const std::vector<Json> slice(runs->begin() + static_cast<std::int64_t>(p) * nc * o.seeds,
                                  runs->begin() + static_cast<std::int64_t>(p + 1) * nc * o.seeds);
    for (std::int64_t j = 0; j < nc * o.seeds; ++j) {
      runs_csv += at + names[j / o.seeds] + "," + std::to_string(o.first_seed + j % o.seeds);
      for (const auto& c : columns) {
        const Json& v = slice[j].contains(c.key) ? slice[j][c.key] : Json();
        runs_csv += ",";
        runs_csv += (v.is_number() ? csv_number(v.get<double>()) : std::string());
      }
      runs_csv += "\n";
    }
    for (const IndicatorComparison& ic : compare_runs(slice, nc, o.seeds, columns)) {
      for (int c = 0; c < nc; ++c) {
        agg += at + ic.column.key + "," + names[c] + "," + std::to_string(ic.values[c].size()) + "," + std::to_string(o.seeds);
        if (ic.aggregate[c]) {
          const auto& a = *ic.aggregate[c];
          for (const double x : {a.mean, a.median, a.ci95.lo, a.ci95.hi}) {
            agg += ",";
            agg += csv_number(x);
          }
        } else {
          agg += ",,,,";
        }
        agg += "\n";
      }
      for (const auto& t : ic.tests)
        tests += at + ic.column.key + "," + names[t.a] + "," + names[t.b] + "," + csv_number(t.result.u) + "," + csv_number(t.result.z) +
                 "," + csv_number(t.result.p) + "\n";
    }
  }
  write_file(dir / "runs.csv", runs_csv);
  write_file(dir / "aggregate.csv", agg);
  write_file(dir / "tests.csv", tests);
}

int sweep(SweepOptions o, const std::function<bool(const std::string&)>& given) {
  const bool resume = !o.resume.empty();
  fs::path dir = resume ? resumed_options(o, given) : fs::path();
  if (o.threads > 0) o.threads = usable_threads(o.threads);
  // Everything is checked before any run: the lists, the controllers, and
  // the scenario at every point for every controller.
  const std::vector<Varied> varied = varied_keys(o);
  const std::vector<std::string> names = split(o.controllers, ',');
  if (names.empty()) throw ScenarioError("--controllers", 0, 0, "", "name at least one controller (see `entrap list`)");
  for (const auto& n : names) check_controller(n, "--controllers");
  check_distinct(names, "--controllers");
  const std::vector<std::vector<std::string>> points = grid_points(o, varied);
  const std::vector<LoadedScenario> scenes = load_scenes(o, names, varied, points);
  const int nc = static_cast<int>(names.size());
  const std::string name = scenes[0].scene->name;
  if (!resume) {
    dir = o.out.empty() ? "runs/sweep-" + safe_folder_name(name) : o.out;
    new_output_folder(dir, "entrap sweep --resume");
    Json j;
    j["entrap_version"] = version;
    j["options"] = options_json(o);
    write_file(dir / "sweep.json", j.dump(2) + "\n");
  }

  // The runs done so far (resume): the journal (RunJournal).
  const std::int64_t total = static_cast<std::int64_t>(scenes.size()) * o.seeds;
  RunJournal log(dir / "runs.journal", total, resume);

  catch_interrupts();
  Progress progress("sweep " + name + " (" + std::to_string(points.size()) + " points)", total, "run");
  const std::optional<std::vector<Json>> runs = journaled_runs(scenes, o.first_seed, o.seeds, o.threads, log, progress, o.quiet);
  if (!runs) {
    std::cerr << "entrap: interrupted; " << dir.string() << " keeps the finished runs; `entrap sweep --resume " << dir.string()
              << "` continues\n";
    return 130;
  }

  write_tables(dir, o, names, varied, points, scenes, *runs);
  // The journal served its purpose; the folder is now the same whoever ran it.
  fs::remove(dir / "runs.journal");
  if (!o.quiet)
    std::printf("entrap sweep: %s, %zu points x %d controllers x %lld seeds = %lld runs\nwrote %s/ (runs.csv, aggregate.csv, tests.csv)\n",
                name.c_str(), points.size(), nc, static_cast<long long>(o.seeds), static_cast<long long>(total), dir.string().c_str());
  return ok;
}

}  // namespace

std::function<int()> add_sweep(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("sweep", "Compare controllers at every point of a grid of scenario values");
  auto o = std::make_shared<SweepOptions>();
  add_batch_options(cmd, *o,
                    {"Seeds per point and controller", "First seed", "Output folder (default: runs/sweep-NAME); it must be new or empty",
                     "Continue the interrupted sweep in this folder, without redoing finished runs",
                     "Runs in parallel (0: all cores, shared among the MPI ranks of a node); results do not depend on it"});
  add_repeatable(cmd, "--vary", o->vary, "A varied key and its values: key.path=V1,V2,... (repeatable; the first varies slowest)");
  cmd->add_flag("--zip", o->zip, "Take the --vary lists together (point i: the i-th value of each) instead of their product");
  cmd->add_option("--controllers", o->controllers, "Comma-separated controller names")->capture_default_str();
  return [o, cmd] { return sweep(*o, [cmd](const std::string& opt) { return cmd->count(opt) > 0; }); };
}

}  // namespace entrap::app
