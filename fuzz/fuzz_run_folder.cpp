// Fuzz target: the run folder readers that `entrap render` and the report
// use: run.json, and trace.csv against the scenario run.json names. The
// input is split at the first NUL byte into run.json and trace.csv.
#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("entrap_fuzz_run_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t cut = in.find('\0');
  std::ofstream(dir / "run.json", std::ios::binary | std::ios::trunc) << in.substr(0, cut);
  std::ofstream(dir / "trace.csv", std::ios::binary | std::ios::trunc) << (cut == std::string::npos ? "" : in.substr(cut + 1));
  try {
    const entrap::LoadedScenario l = entrap::read_run_scenario(dir);
    if (l.scene->agent_placement.count > 2000) return 0;
    const entrap::State s0 = l.initial_state_checked(l.scene->seed);
    entrap::read_trace((dir / "trace.csv").string(), s0.agent_count(), static_cast<int>(s0.targets.size()), [](const entrap::State&) {});
  } catch (const std::exception&) {
    // ScenarioError or std::runtime_error, each one line: what render prints.
  }
  return 0;
}
