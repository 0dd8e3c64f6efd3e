// Fuzz target: --set values ("key.path=value") over a built-in scenario.
#include <cstddef>
#include <cstdint>
#include <string>

#include "entrap/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string set(reinterpret_cast<const char*>(data), size);
  static const std::string base(entrap::find_builtin("scene1-obstacles")->text);
  try {
    const entrap::LoadedScenario l = entrap::parse_scenario(base, "builtin:scene1-obstacles", {set});
    if (l.scene->agent_placement.count <= 2000 && l.scene->agent_placement.positions.size() <= 2000 &&
        l.scene->target_placement.targets.size() <= 200)
      (void)l.initial_state_checked(1);
  } catch (const entrap::ScenarioError&) {
  }
  return 0;
}
