// Fuzz target: scenario text to a validated scene, and placement.
#include <cstddef>
#include <cstdint>
#include <string>

#include "entrap/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const entrap::LoadedScenario l = entrap::parse_scenario(text, "fuzz.yaml");
    // Placement too, for scenes small enough to place quickly.
    if (l.scene->agent_placement.count <= 2000 && l.scene->agent_placement.positions.size() <= 2000 &&
        l.scene->target_placement.targets.size() <= 200)
      (void)l.initial_state_checked(1);
  } catch (const entrap::ScenarioError&) {
  }
  return 0;
}
