#include <atomic>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cluster.hpp"
#include "commands.hpp"
#include "entrap/indicators.hpp"
#include "entrap/render/replay.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "entrap/statistics.hpp"
#include "entrap/version.hpp"
#include "internal/format.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "util.hpp"

namespace entrap::app {

namespace {

namespace fs = std::filesystem;

struct CompareOptions : BatchOptions {
  std::string controllers = "agent,grn";
  bool no_replay = false;
  bool force = false;
};

// The options that make a compare what it is (kept in its journal's first
// line, for --resume).
Json options_json(const CompareOptions& o) {
  return {{"scenario", o.scenario},  {"controllers", o.controllers}, {"sets", o.sets},   {"overlays", o.overlays},
          {"seeds", o.seeds},        {"first_seed", o.first_seed},   {"steps", o.steps}, {"out", o.out},
          {"no_replay", o.no_replay}};
}

CompareOptions options_from_json(const Json& j) {
  CompareOptions o;
  o.scenario = j.at("scenario").get<std::string>();
  o.controllers = j.at("controllers").get<std::string>();
  o.sets = j.at("sets").get<std::vector<std::string>>();
  o.overlays = j.at("overlays").get<std::vector<std::string>>();
  o.seeds = j.at("seeds").get<std::int64_t>();
  o.first_seed = j.at("first_seed").get<std::int64_t>();
  o.steps = j.at("steps").get<std::int64_t>();
  o.out = j.at("out").get<std::string>();
  o.no_replay = j.at("no_replay").get<bool>();
  return o;
}

constexpr const char* journal_name = "compare.journal";

// --resume: the compare is the journal's (its first line holds the
// options and the resolved scenarios); only how it runs may change.
// Returns the scenarios the compare began with.
Json resumed_options(CompareOptions& o, const std::function<bool(const std::string&)>& given) {
  Json began;
  for (const char* opt : {"scenario", "--controllers", "--set", "--overlay", "--seeds", "--first-seed", "--steps", "--out", "--no-replay"})
    if (given(opt))
      throw ScenarioError(
          "--resume " + o.resume, 0, 0, "",
          std::string("the compare is the one in the folder's compare.journal; ") + opt + " cannot be changed (only --threads, --quiet)");
  const fs::path journal = fs::path(o.resume) / journal_name;
  std::ifstream in(journal, std::ios::binary);
  if (!in) throw ScenarioError(o.resume, 0, 0, "", std::string("holds no interrupted compare (no ") + journal_name + ")");
  std::string line;
  try {
    std::getline(in, line);
    const Json head = Json::parse(line);
    CompareOptions from = options_from_json(head.at("options"));
    began = head.value("resolved", Json());
    from.threads = o.threads;
    from.quiet = o.quiet;
    from.resume = o.resume;
    from.out = o.resume;
    o = from;
  } catch (const Json::exception& e) {
    throw ScenarioError(journal.string(), 1, 0, "", std::string("unreadable: ") + e.what());
  }
  return began;
}

// Every controller's scenario, loaded and checked before anything runs (a
// resumed compare's against the ones it began with).
std::vector<LoadedScenario> load_scenes(const CompareOptions& o, const std::vector<std::string>& names, const Json& began) {
  std::vector<LoadedScenario> scenes;
  for (const auto& name : names) {
    check_controller(name, "--controllers");
    std::vector<std::string> sets = controller_sets(o.sets, name);
    sets.push_back("controller.name=" + name);
    if (o.steps > 0) sets.push_back("steps=" + std::to_string(o.steps));
    scenes.push_back(load_scenario(o.scenario, sets, o.overlays));
  }
  // A resumed compare must run what it began with (a scenario file edited
  // since would mix two experiments in one table).
  if (!o.resume.empty() && began.is_array())
    for (size_t c = 0; c < names.size(); ++c)
      if (c >= began.size() || began[c] != scenes[c].resolved)
        throw ScenarioError("--resume " + o.resume, 0, 0, "",
                            "the scenario of controller " + names[c] + " is not the one the compare began with (" + o.scenario +
                                " changed?); restore it, or start a new compare in another folder");
  return scenes;
}

// runs.csv: one row per run.
void write_runs_csv(RunFolder& folder, const CompareOptions& o, const std::vector<std::string>& names,
                    const std::vector<IndicatorColumn>& columns, const std::vector<Json>& results) {
  const std::int64_t jobs = static_cast<std::int64_t>(results.size());
  std::ofstream csv(folder.file("runs.csv"), std::ios::binary);
  csv << "controller,seed";
  for (const auto& c : columns) csv << ',' << c.key;
  csv << '\n';
  for (std::int64_t j = 0; j < jobs; ++j) {
    csv << names[j / o.seeds] << ',' << o.first_seed + j % o.seeds;
    for (const auto& c : columns) {
      const Json& v = results[j][c.key];
      std::string cell;
      if (v.is_number()) append_number(cell, v.get<double>());  // "never" stays an empty cell
      csv << ',' << cell;
    }
    csv << '\n';
  }
}

// aggregate.csv and tests.csv (per controller and indicator, and
// Mann-Whitney between controllers), printed unless quiet; the summary of
// compare.json.
Json write_statistics(RunFolder& folder, const CompareOptions& o, const std::vector<std::string>& names,
                      const std::vector<LoadedScenario>& scenes, const std::vector<IndicatorColumn>& columns,
                      const std::vector<Json>& results) {
  const int nc = static_cast<int>(names.size());
  // Aggregates per controller and indicator, and Mann-Whitney between controllers.
  std::ofstream agg(folder.file("aggregate.csv"), std::ios::binary);
  agg << "indicator,controller,runs_with_value,runs,mean,median,ci95_lo,ci95_hi\n";
  std::ofstream tests(folder.file("tests.csv"), std::ios::binary);
  tests << "indicator,controller_a,controller_b,u,z,p_two_sided\n";
  Json summary;
  summary["entrap_version"] = version;
  summary["scenario"] = o.scenario;
  summary["controllers"] = names;
  summary["seeds"] = {o.first_seed, o.first_seed + o.seeds - 1};
  // Evasive targets react to the agents: their paths are the controller's too.
  const bool evasive = scenes[0].scene->target_motion.kind == TargetMotionKind::evade;
  summary["targets_depend_on_controller"] = evasive;
  if (evasive && !o.quiet)
    std::printf("(evasive targets: the same placement and random streams for every controller, but their paths depend on it)\n");
  if (!o.quiet)
    std::printf("entrap compare: %s, %lld seeds (%lld to %lld), %lld steps; mean [95%% bootstrap interval] (runs with a value)\n",
                scenes[0].scene->name.c_str(), static_cast<long long>(o.seeds), static_cast<long long>(o.first_seed),
                static_cast<long long>(o.first_seed + o.seeds - 1), static_cast<long long>(scenes[0].scene->steps));
  for (const IndicatorComparison& ic : compare_runs(results, nc, o.seeds, columns)) {
    const char* key = ic.column.key.c_str();
    const std::string& unit = ic.column.unit;
    if (!o.quiet) std::printf("  %s%s%s%s\n", key, unit.empty() ? "" : " (", unit.c_str(), unit.empty() ? "" : ")");
    for (int c = 0; c < nc; ++c) {
      const size_t have = ic.values[c].size();
      agg << key << ',' << names[c] << ',' << have << ',' << o.seeds;
      if (!ic.aggregate[c]) {
        agg << ",,,,\n";
        summary["aggregate"][key][names[c]] = {{"runs_with_value", 0}};
        if (!o.quiet) std::printf("    %-8s never (0 of %lld runs)\n", names[c].c_str(), static_cast<long long>(o.seeds));
        continue;
      }
      const auto& a = *ic.aggregate[c];
      std::string cells;
      for (const double x : {a.mean, a.median, a.ci95.lo, a.ci95.hi}) {
        cells += ',';
        append_number(cells, x);
      }
      agg << cells << '\n';
      summary["aggregate"][key][names[c]] = {
          {"runs_with_value", have}, {"mean", a.mean}, {"median", a.median}, {"ci95", {a.ci95.lo, a.ci95.hi}}};
      if (!o.quiet)
        std::printf("    %-8s %.4g [%.4g, %.4g] (%zu of %lld)\n", names[c].c_str(), a.mean, a.ci95.lo, a.ci95.hi, have,
                    static_cast<long long>(o.seeds));
    }
    for (const auto& t : ic.tests) {
      const MannWhitney& mw = t.result;
      std::string cells;
      for (const double x : {mw.u, mw.z, mw.p}) {
        cells += ',';
        append_number(cells, x);
      }
      tests << key << ',' << names[t.a] << ',' << names[t.b] << cells << '\n';
      summary["tests"][key][names[t.a] + " vs " + names[t.b]] = {{"u", mw.u}, {"z", mw.z}, {"p", mw.p}};
      if (!o.quiet) std::printf("    Mann-Whitney %s vs %s: p = %.3g\n", names[t.a].c_str(), names[t.b].c_str(), mw.p);
    }
  }
  agg.close();
  tests.close();
  for (int c = 0; c < nc; ++c) summary["resolved"][names[c]] = scenes[c].resolved;
  return summary;
}

// The first seed once more per controller, kept in memory, shown side by
// side; the replay page's file name.
std::string write_side_by_side(RunFolder& folder, const CompareOptions& o, const std::vector<std::string>& names,
                               const std::vector<LoadedScenario>& scenes) {
  const int nc = static_cast<int>(names.size());
  std::vector<RunRecord> records(nc);
  for (int c = 0; c < nc; ++c) {
    Simulation sim(scenes[c].scene, static_cast<std::uint64_t>(o.first_seed), {1, NeighbourSearch::grid});
    records[c] = {scenes[c].scene, scenes[c].indicators, {sim.state()}};
    for (std::int64_t k = 0; k < scenes[c].scene->steps; ++k) {
      sim.step();
      records[c].states.push_back(sim.state());
    }
  }
  std::vector<const RunRecord*> ptrs;
  for (const auto& r : records) ptrs.push_back(&r);
  std::vector<std::string> titles;
  for (const auto& n : names) titles.push_back(n + ", seed " + std::to_string(o.first_seed));
  const std::string replay_name = "replay-seed" + std::to_string(o.first_seed) + ".html";
  write_replay(ptrs, titles, folder.file(replay_name));
  return replay_name;
}

int compare(CompareOptions o, const std::function<bool(const std::string&)>& given) {
  const Json began = o.resume.empty() ? Json() : resumed_options(o, given);
  const std::vector<std::string> names = split(o.controllers, ',');
  if (names.empty()) throw ScenarioError("--controllers", 0, 0, "", "name at least one controller (see `entrap list`)");
  check_distinct(names, "--controllers");
  const std::vector<LoadedScenario> scenes = load_scenes(o, names, began);
  const std::vector<IndicatorColumn> columns =
      compared_indicators(scenes[0].scene->control_period > 0.0, scenes[0].scene->failures.active());
  // The default folder names the controllers when they are not the usual pair.
  const std::string out = !o.out.empty() ? o.out
                          : names == std::vector<std::string>{"agent", "grn"}
                              ? "runs/compare-" + safe_folder_name(scenes[0].scene->name)
                              : "runs/compare-" + safe_folder_name(scenes[0].scene->name) + "-" + safe_folder_name(join(names, "-"));
  o.out = out;
  std::unique_ptr<RunFolder> folder;
  try {
    folder = std::make_unique<RunFolder>(out, "compare.json");
  } catch (const std::exception& e) {
    std::cerr << "entrap: " << e.what() << '\n';
    return bad_input;
  }
  report_stale(*folder);
  const std::int64_t jobs_total = static_cast<std::int64_t>(names.size()) * o.seeds;
  check_memory(*scenes[0].scene, std::min<std::int64_t>(jobs_total, o.threads > 0 ? o.threads : resolve_threads(0)), o.force);
  // The journal of finished runs, in the output folder: what an interrupted
  // compare keeps (for --resume).
  const fs::path journal = output_path(out) / journal_name;
  if (o.resume.empty() && fs::exists(journal))
    throw ScenarioError(out, 0, 0, "",
                        std::string("holds an interrupted compare (") + journal_name + "); `entrap compare --resume " + out +
                            "` finishes it, or delete " + journal.string());
  std::vector<std::string> header;
  if (o.resume.empty()) {
    fs::create_directories(journal.parent_path());
    Json resolved = Json::array();
    for (const auto& l : scenes) resolved.push_back(l.resolved);
    header.push_back(Json{{"entrap_version", version}, {"options", options_json(o)}, {"resolved", resolved}}.dump());
  }
  RunJournal log(journal, jobs_total, !o.resume.empty(), 1, header);

  // All runs, in parallel (the library's runner), with a progress line.
  const int nc = static_cast<int>(names.size());
  catch_interrupts();
  Progress progress("compare " + scenes[0].scene->name, nc * o.seeds, "run");
  const std::optional<std::vector<Json>> runs =
      journaled_runs(scenes, o.first_seed, o.seeds, o.threads > 0 ? usable_threads(o.threads) : o.threads, log, progress, false);
  if (!runs) {
    std::cerr << "entrap: interrupted; " << log.size() << " of " << jobs_total << " runs are kept in " << journal.string()
              << "; `entrap compare --resume " << out << "` finishes the compare\n";
    return 130;
  }
  const std::vector<Json>& results = *runs;
  write_runs_csv(*folder, o, names, columns, results);
  const Json summary = write_statistics(*folder, o, names, scenes, columns, results);
  write_json(folder->file("compare.json"), summary);
  const std::string replay_name = o.no_replay ? std::string() : write_side_by_side(*folder, o, names, scenes);
  folder->commit();  // (the journal goes with the folder it replaces)
  if (!o.quiet)
    std::printf("wrote %s/ (runs.csv, aggregate.csv, tests.csv, compare.json%s%s)\n", folder->final_dir().string().c_str(),
                replay_name.empty() ? "" : ", ", replay_name.c_str());
  return ok;
}

}  // namespace

std::function<int()> add_compare(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("compare", "Run several controllers over many seeds on one scenario and compare the indicators");
  auto o = std::make_shared<CompareOptions>();
  add_batch_options(cmd, *o,
                    {"Number of seeds per controller", "First seed", "Output folder (default: runs/compare-NAME)",
                     "Finish the interrupted compare in this folder (its compare.journal), without redoing finished runs"});
  cmd->add_option("--controllers", o->controllers, "Comma-separated controller names")->capture_default_str();
  cmd->add_flag("--no-replay", o->no_replay, "Do not write the side-by-side replay page of the first seed");
  add_force_option(cmd, o->force);
  return [o, cmd] { return compare(*o, [cmd](const std::string& opt) { return cmd->count(opt) > 0; }); };
}

}  // namespace entrap::app
