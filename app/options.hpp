// The options the subcommands share, each declared once: a subcommand's
// options struct derives from the parts it takes, and its add_* function
// calls the matching add_*_options below with its own wording where the
// wording differs.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace entrap::app {

// The scene a command runs: the scenario (file or built-in name), the
// overlays merged over it and the --set overrides after them.
struct SceneOptions {
  std::string scenario = "paper-two-targets";
  std::vector<std::string> sets, overlays;
};

// The wording of --set: a plain override, or one that also takes
// "controller:key.path=value" (compare, sweep).
constexpr const char* set_help = "Override a scenario field: key.path=value (repeatable)";
constexpr const char* per_controller_set_help =
    "Override a field for all controllers (key.path=value), or for one (grn:key.path=value); repeatable";

// Adds `scenario` (positional), --overlay and --set.
void add_scene_options(CLI::App* cmd, SceneOptions& o, const char* sets_help = set_help,
                       const char* scenario_help = "Scenario file or built-in name");

// What every batch of runs shares (compare, sweep, tune): how many seeds
// from which, the steps of each run, the runs in parallel, the output
// folder, resuming it, and quiet.
struct BatchOptions : SceneOptions {
  std::int64_t seeds = 20, first_seed = 1;
  std::int64_t steps = -1;  // -1: the scenario's
  int threads = 0;          // runs in parallel (0: every usable core)
  std::string out, resume;
  bool quiet = false;
};

// The wording of a batch command's options where it differs.
struct BatchHelp {
  const char* seeds = "Seeds per controller";
  const char* first_seed = "First seed";
  const char* out = "Output folder";
  const char* resume = "Continue the interrupted command in this folder, without redoing finished runs";
  const char* threads = "Runs in parallel (0: every core this process may use); results do not depend on it";
  const char* sets = per_controller_set_help;
};

// Adds the scene options and --seeds, --first-seed, --steps, --threads,
// --out, --resume and --quiet.
void add_batch_options(CLI::App* cmd, BatchOptions& o, const BatchHelp& help);

// --steps: a run's steps (1 to 10^9; -1 when not given: the scenario's).
void add_steps_option(CLI::App* cmd, std::int64_t& steps, const char* help = "Steps per run (default: the scenario's)");

// --quiet / -q.
void add_quiet_option(CLI::App* cmd, bool& quiet, const char* help = "Print nothing on success");

// --force: run even when the memory estimate exceeds the memory available.
void add_force_option(CLI::App* cmd, bool& force);

// A repeatable option that takes one value each time (--set, --vary, ...).
CLI::Option* add_repeatable(CLI::App* cmd, const std::string& name, std::vector<std::string>& values, const std::string& help);

}  // namespace entrap::app
