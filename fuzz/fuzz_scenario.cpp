// Fuzz target: scenario text to a validated scene (the quote check
// first), and placement; and the text as a scenario name made a folder name.
#include <cstddef>
#include <cstdint>
#include <string>

#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Any name makes a safe folder name: one component, nothing hidden, short.
  const std::string folder = entrap::safe_folder_name(text.substr(0, 300));
  if (folder.empty() || folder.size() > 80 || folder.find('/') != std::string::npos || folder.find("..") != std::string::npos ||
      folder[0] == '.' || folder[0] == '-')
    __builtin_trap();
  for (const char c : folder)
    if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e) __builtin_trap();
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
