#include <cstdio>

#include "commands.hpp"
#include "entrap/controller.hpp"
#include "entrap/scenario.hpp"

namespace entrap::app {

std::function<int()> add_list(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("list", "List the built-in scenarios and the controllers");
  (void)cmd;
  return [] {
    std::printf("built-in scenarios (entrap run NAME):\n");
    for (const auto& b : builtin_scenarios()) std::printf("  %-22s %s\n", b.name.c_str(), builtin_description(b).c_str());
    std::printf("controllers (controller.name in a scenario):\n");
    for (const auto& c : controller_registry()) std::printf("  %-22s %s\n", c.name.c_str(), c.summary.c_str());
    return 0;
  };
}

}  // namespace entrap::app
