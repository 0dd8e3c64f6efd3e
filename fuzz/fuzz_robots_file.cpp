// Fuzz target: the robots file of `entrap robots`.
#include <cstddef>
#include <cstdint>
#include <string>

#include "entrap/robots/epuck.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)entrap::parse_robots_file(std::string(reinterpret_cast<const char*>(data), size), "robots.yaml");
  } catch (const entrap::ScenarioError&) {
  }
  return 0;
}
