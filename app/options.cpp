#include "options.hpp"

#include "util.hpp"

namespace entrap::app {

CLI::Option* add_repeatable(CLI::App* cmd, const std::string& name, std::vector<std::string>& values, const std::string& help) {
  return cmd->add_option(name, values, help)->allow_extra_args(false)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void add_scene_options(CLI::App* cmd, SceneOptions& o, const char* sets_help, const char* scenario_help) {
  cmd->add_option("scenario", o.scenario, scenario_help)->capture_default_str();
  add_repeatable(cmd, "--overlay", o.overlays,
                 "Merge a YAML file of scenario keys over the scenario before --set (repeatable; e.g. tune's best.yaml)");
  add_repeatable(cmd, "--set", o.sets, sets_help);
}

void add_steps_option(CLI::App* cmd, std::int64_t& steps, const char* help) {
  cmd->add_option("--steps", steps, help)->check(whole_number(1, 1000000000));
}

void add_quiet_option(CLI::App* cmd, bool& quiet, const char* help) { cmd->add_flag("--quiet,-q", quiet, help); }

void add_force_option(CLI::App* cmd, bool& force) {
  cmd->add_flag("--force", force, "Run even when the memory estimate exceeds the memory available");
}

void add_batch_options(CLI::App* cmd, BatchOptions& o, const BatchHelp& help) {
  add_scene_options(cmd, o, help.sets);
  cmd->add_option("--seeds", o.seeds, help.seeds)->capture_default_str()->check(whole_number(1, 100000000));
  cmd->add_option("--first-seed", o.first_seed, help.first_seed)->capture_default_str()->check(whole_number(0));
  add_steps_option(cmd, o.steps);
  cmd->add_option("--threads", o.threads, help.threads)->capture_default_str()->check(whole_number(0, 100000));
  cmd->add_option("--out", o.out, help.out);
  cmd->add_option("--resume", o.resume, help.resume);
  add_quiet_option(cmd, o.quiet);
}

}  // namespace entrap::app
