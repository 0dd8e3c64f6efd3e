#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "entrap/scenario.hpp"
#include "entrap/state.hpp"
#include "options.hpp"

namespace entrap::app {

std::function<int()> add_validate(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("validate", "Check a scenario (file or built-in name) without running it");
  auto o = std::make_shared<SceneOptions>();
  o->scenario.clear();  // (no default: validate checks the one it is given)
  add_scene_options(cmd, *o);
  cmd->get_option("scenario")->required();
  return [o] {
    const LoadedScenario l = load_scenario(o->scenario, o->sets, o->overlays);
    // Placement is part of validity: try it with the scenario's seed.
    const State s = l.initial_state_checked(l.scene->seed);
    std::printf("%s: valid (%d agents, %d targets, %zu obstacles, %lld steps, controller %s)\n", l.source.c_str(), s.agent_count(),
                static_cast<int>(s.targets.size()), l.scene->obstacles.size(), static_cast<long long>(l.scene->steps),
                l.resolved["controller"]["name"].get<std::string>().c_str());
    return 0;
  };
}

}  // namespace entrap::app
