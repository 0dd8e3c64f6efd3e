// Scenario files (YAML) to an immutable Scene, with --set overrides, and the
// scenarios built into the program.
#pragma once

#include "entrap/export.hpp"

#include <memory>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "entrap/indicator_params.hpp"
#include "entrap/json.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"
#include "entrap/scene_spec.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct LoadedScenario {
  std::shared_ptr<const Scene> scene;
  Json resolved;               // the scenario with every default filled in
  IndicatorParams indicators;  // the scenario's `metrics` block
  std::string source;          // file path, or "builtin:NAME"
  // Where each key path is in the source (for errors found after reading).
  std::shared_ptr<const SpecSource> where;
  // The ScenarioError for a placement that failed (PlacementError: its key
  // path placed at its line and column in the source).
  ScenarioError located(const PlacementError& e) const;
  // Places agents and targets for `seed` as a run would: initial_state,
  // with a PlacementError turned into a located ScenarioError.
  State initial_state_checked(std::uint64_t seed) const;
};

// A scenario compiled into the program.
struct BuiltinScenario {
  std::string name;
  std::string_view text;  // the YAML file
};
const std::vector<BuiltinScenario>& builtin_scenarios();
const BuiltinScenario* find_builtin(std::string_view name);
// The `description` of a built-in scenario (first line of it).
std::string builtin_description(const BuiltinScenario& b);

// Parses scenario text. `file` names it in messages; `overlays` are YAML
// files of scenario keys merged over it in order (maps key by key, anything
// else replaced whole; `entrap tune` writes one as best.yaml), then
// `overrides`, "key.path=value" strings, are applied, before validation.
// Throws ScenarioError.
LoadedScenario parse_scenario(const std::string& text, const std::string& file, const std::vector<std::string>& overrides = {},
                              const std::vector<std::string>& overlays = {});

// The largest scenario or overlay file read, in bytes (16 MiB: yaml-cpp
// takes about 0.4 s and 70 MB of memory per MiB of YAML; measured: a list
// of positions of 10 MiB in 4.0 s, 707 MB).
inline constexpr std::uintmax_t max_scenario_bytes = 16u * 1024u * 1024u;

// The text of a scenario or overlay file (`what`: "scenario", "overlay").
// Throws ScenarioError for a folder, a file it cannot read, or one over
// max_scenario_bytes.
std::string read_scenario_text(const std::string& path, const std::string& what);

// Loads a built-in scenario by name, or a file by path, with overlays and
// overrides as parse_scenario. Throws ScenarioError (missing file, YAML
// syntax, validation).
LoadedScenario load_scenario(const std::string& name_or_path, const std::vector<std::string>& overrides = {},
                             const std::vector<std::string>& overlays = {});

}  // namespace entrap

ENTRAP_PUBLIC_END
