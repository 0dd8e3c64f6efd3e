#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "entrap/indicators.hpp"
#include "entrap/render/render.hpp"
#include "entrap/render/replay.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "entrap/version.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "util.hpp"

namespace entrap::app {

namespace {

struct RunOptions : SceneOptions {
  std::int64_t seed = -1;
  std::int64_t steps = -1;
  std::string out;
  int threads = 1;
  std::string search = "grid";
  bool no_trace = false;
  bool no_render = false;
  bool quiet = false;
  bool force = false;
  std::int64_t indicators_every = 1;  // steps between the states the indicators see
};

// The run's summary on stdout: the final grouping, the entrapment times,
// safety and the contacts.
void print_summary(const LoadedScenario& l, const State& s, const Indicators& indicators, const Json& metrics, const RunFolder& folder,
                   const RunOptions& o, bool snapshot, double seconds) {
  const Scene& scene = *l.scene;
  const std::uint64_t seed = scene.seed;
  std::printf("entrap %s: %s, seed %llu, %lld steps, %d agents, %zu targets, controller %s\n", version, scene.name.c_str(),
              static_cast<unsigned long long>(seed), static_cast<long long>(scene.steps), s.agent_count(), s.targets.size(),
              l.resolved["controller"]["name"].get<std::string>().c_str());
  // Final grouping, from the indicators of the last step.
  for (size_t k = 0; k < s.targets.size(); ++k)
    std::printf("  target %zu: %d agents committed, %d within %g m at the last step\n", k, indicators.last().committed[k],
                indicators.last().near[k], l.indicators.count_radius);
  auto shown = [&](const char* key) { return metrics[key].is_string() ? metrics[key].get<std::string>() : metrics[key].dump(); };
  std::printf("  entrapped (all %d sectors of %g m occupied): one target first at step %s, all at once first at step %s\n",
              l.indicators.sectors, l.indicators.sector_radius, shown("first_step_one_target_entrapped").c_str(),
              shown("first_step_all_targets_entrapped_at_once").c_str());
  if (metrics.contains("first_time_one_target_entrapped_s"))
    std::printf("  at %g s per step: one target first at %s s, all at once first at %s s\n", scene.control_period,
                shown("first_time_one_target_entrapped_s").c_str(), shown("first_time_all_targets_entrapped_at_once_s").c_str());
  // (null: fewer than two agents, or no working agent, to measure.)
  auto metre_text = [&](const char* key) {
    char b[32];
    if (!metrics[key].is_number()) return std::string("none");
    std::snprintf(b, sizeof b, "%.2f m", metrics[key].get<double>());
    return std::string(b);
  };
  auto plain_text = [&](const char* key) {
    char b[32];
    if (!metrics[key].is_number()) return std::string("none");
    std::snprintf(b, sizeof b, "%.3f", metrics[key].get<double>());
    return std::string(b);
  };
  std::printf("  smallest inter-agent distance %s, mean velocity correlation %s\n", metre_text("min_inter_agent_distance_m").c_str(),
              plain_text("mean_velocity_correlation").c_str());
  if (metrics.contains("agents_failed"))
    std::printf("  agents failed: %lld, %.1f working on average\n", static_cast<long long>(metrics["agents_failed"].get<std::int64_t>()),
                metrics["mean_working_agents"].get<double>());
  std::printf("  moves stopped at a wall or obstacle: %lld (%lld held, %lld shortened), deepest avoided %.3g m\n",
              static_cast<long long>(s.contacts), static_cast<long long>(s.held_moves), static_cast<long long>(s.shortened_moves),
              s.max_penetration);
  std::printf("wrote %s/ (%srun.json, metrics.json, metrics.csv%s) in %.3f s\n", folder.final_dir().string().c_str(),
              o.no_trace ? "" : "trace.csv, ", snapshot ? ", snapshot.png, snapshot.svg, replay.html" : "", seconds);
}

int run(const RunOptions& o) {
  std::vector<std::string> overrides = o.sets;
  if (o.seed >= 0) overrides.push_back("seed=" + std::to_string(o.seed));
  if (o.steps >= 0) overrides.push_back("steps=" + std::to_string(o.steps));
  const LoadedScenario l = load_scenario(o.scenario, overrides, o.overlays);
  const Scene& scene = *l.scene;
  const std::uint64_t seed = scene.seed;
  check_memory(scene, 1, o.force, !o.no_trace && !o.no_render);
  const int threads = usable_threads(o.threads);

  SimulationOptions so;
  so.threads = threads;
  so.search = o.search == "all_pairs" ? NeighbourSearch::all_pairs : NeighbourSearch::grid;
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(l.scene, seed, so);
  } catch (const PlacementError& e) {
    throw l.located(e);
  }

  // Everything is checked; only now is anything written, into a temporary folder.
  // The default folder: the name made safe, with the controller when an
  // override or overlay named it (it is not the scenario's own).
  const std::string controller = l.resolved["controller"]["name"].get<std::string>();
  bool named = false;
  for (const char* k : {"controller", "controller.name"})
    named = named || (l.where && (l.where->overridden.count(k) > 0 || l.where->overlaid.count(k) > 0));
  const std::string out = !o.out.empty() ? o.out
                                         : "runs/" + safe_folder_name(scene.name) + (named ? "-" + safe_folder_name(controller) : "") +
                                               "-seed" + std::to_string(seed);
  std::unique_ptr<RunFolder> folder;
  try {
    folder = std::make_unique<RunFolder>(out);
  } catch (const std::exception& e) {
    std::cerr << "entrap: " << e.what() << '\n';
    return bad_input;
  }
  report_stale(*folder);

  catch_interrupts();
  const auto t0 = std::chrono::steady_clock::now();
  // The indicators, online: metrics.csv per step, metrics.json at the end.
  IndicatorParams ip = l.indicators;
  ip.every = o.indicators_every;
  Indicators indicators(ip, sim->state().agent_count(), static_cast<int>(sim->state().targets.size()));
  indicators.set_threads(threads);
  std::ofstream metrics_csv(folder->file("metrics.csv"), std::ios::binary);
  metrics_csv << indicators.csv_header();
  // (Each state added during the next step, with its pair census; its row
  // written then.)
  IndicatorFeed feed(*sim, indicators, o.indicators_every);
  {
    std::ofstream trace_file;
    std::unique_ptr<TraceWriter> trace;
    std::vector<char> buffer(1 << 20);
    if (!o.no_trace) {
      trace_file.rdbuf()->pubsetbuf(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      trace_file.open(folder->file("trace.csv"), std::ios::binary);
      trace = std::make_unique<TraceWriter>(trace_file);
      trace->write(sim->state());
    }
    Progress progress("run " + scene.name, scene.steps);
    for (std::int64_t k = 1; k <= scene.steps; ++k) {
      // Every `indicators_every` steps, and the last.
      if (feed.step()) metrics_csv << indicators.csv_row();
      if (trace) trace->write(sim->state());
      progress.update(k);
      if (interrupted()) {
        progress.finish();
        std::cerr << "entrap: interrupted at step " << k << "; nothing was written\n";
        return 130;
      }
    }
    if (feed.finish()) metrics_csv << indicators.csv_row();  // the last state
    progress.finish();
    if (trace) {
      trace_file.close();
      if (!trace_file) throw std::runtime_error(folder->file("trace.csv").string() + ": cannot write");
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const State& s = sim->state();
  const std::vector<std::string> files =
      o.no_trace    ? std::vector<std::string>{"metrics.json", "metrics.csv"}
      : o.no_render ? std::vector<std::string>{"trace.csv", "metrics.json", "metrics.csv"}
                    : std::vector<std::string>{"trace.csv", "metrics.json", "metrics.csv", "snapshot.png", "snapshot.svg", "replay.html"};
  Json run_json = make_run_json(l, seed, s, files);
  run_json["execution"] = execution_json(o.threads, *sim);
  metrics_csv.close();
  if (!metrics_csv) throw std::runtime_error(folder->file("metrics.csv").string() + ": cannot write");
  const Json metrics = metrics_json(indicators, s);
  write_json(folder->file("metrics.json"), metrics);
  write_json(folder->file("run.json"), run_json);
  // A snapshot of the last step, drawn from what was just written.
  const bool snapshot = !o.no_trace && !o.no_render;
  if (snapshot) {
    const RunRecord record = load_run(folder->file("run.json").parent_path());
    render_png(record, {}, folder->file("snapshot.png"));
    render_svg(record, {}, folder->file("snapshot.svg"));
    write_replay(record, folder->file("replay.html"));
  }
  folder->commit();

  if (!o.quiet) print_summary(l, s, indicators, metrics, *folder, o, snapshot, seconds);
  if (s.numeric_warnings > 0) {
    // Never silent: the results of such a run are not to be trusted.
    std::fprintf(
        stderr,
        "entrap: warning: %lld controller answers were not finite numbers and were replaced by zero (numeric_warnings in run.json)\n",
        static_cast<long long>(s.numeric_warnings));
    return numeric_trouble;
  }
  return ok;
}

}  // namespace

std::function<int()> add_run(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario (file or built-in name) and write its run folder");
  auto o = std::make_shared<RunOptions>();
  add_scene_options(cmd, *o, set_help, "Scenario file or built-in name (default: the paper's two-target experiment)");
  cmd->add_option("--seed", o->seed, "Seed (default: the scenario's)")->check(whole_number(0));
  add_steps_option(cmd, o->steps, "Number of steps (default: the scenario's)");
  cmd->add_option("--out", o->out, "Output folder (default: runs/NAME-seedS)");
  cmd->add_option("--indicators-every", o->indicators_every,
                  "Compute the indicators every K steps (and at the last): faster for large swarms; first-entrapment steps "
                  "then come in multiples of K (docs/reference/indicators.md)")
      ->capture_default_str()
      ->check(whole_number(1));
  cmd->add_option("--threads", o->threads,
                  "Threads for the step (0: every core this process may use; more are capped there); results do not depend on it")
      ->capture_default_str()
      ->check(whole_number(0, 100000));
  cmd->add_option("--search", o->search, "Neighbour search: grid, or all_pairs (the reference)")
      ->capture_default_str()
      ->check(CLI::IsMember({"grid", "all_pairs"}));
  cmd->add_flag("--no-trace", o->no_trace, "Do not write trace.csv (nor the snapshot, which is drawn from it)");
  cmd->add_flag("--no-render", o->no_render, "Do not draw snapshot.png, snapshot.svg and replay.html");
  add_quiet_option(cmd, o->quiet);
  add_force_option(cmd, o->force);
  return [o] { return run(*o); };
}

}  // namespace entrap::app
