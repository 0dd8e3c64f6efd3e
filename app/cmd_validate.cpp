#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "entrap/scenario.hpp"
#include "entrap/state.hpp"

namespace entrap::app {

std::function<int()> add_validate(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("validate", "Check a scenario (file or built-in name) without running it");
  auto scenario = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto overlays = std::make_shared<std::vector<std::string>>();
  cmd->add_option("scenario", *scenario, "Scenario file or built-in name")->required();
  cmd->add_option("--set", *sets, "Override a field: key.path=value (repeatable)")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  add_overlay_option(cmd, *overlays);
  return [=] {
    const LoadedScenario l = load_scenario(*scenario, *sets, *overlays);
    // Placement is part of validity: try it with the scenario's seed.
    const State s = l.initial_state_checked(l.scene->seed);
    std::printf("%s: valid (%d agents, %d targets, %zu obstacles, %lld steps, controller %s)\n", l.source.c_str(), s.agent_count(),
                static_cast<int>(s.targets.size()), l.scene->obstacles.size(), static_cast<long long>(l.scene->steps),
                l.resolved["controller"]["name"].get<std::string>().c_str());
    return 0;
  };
}

}  // namespace entrap::app
