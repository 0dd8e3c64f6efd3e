// A scene as a program describes it, and the one step that checks it and
// builds the immutable Scene (the spec-compile split of MuJoCo's mjSpec).
// The YAML reader (parse_scenario) is one front end: it fills a SceneSpec
// and calls compile_scene, so a scene made in code gets the same checks
// and the same messages as a scenario file.
#pragma once

#include "entrap/export.hpp"

#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "entrap/params.hpp"
#include "entrap/scene.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Where a spec's values came from, for messages: the file, the key paths
// given with --set, and the line and column (1-based) of each key path
// read from the file. Empty but for `file` when a program made the spec.
struct SpecSource {
  std::string file = "scene spec";
  std::set<std::string> overridden;
  // Key paths given by an overlay file (--overlay), with that file's name:
  // errors at them (or below them) name the overlay, at its line and column.
  std::map<std::string, std::string> overlaid;
  std::map<std::string, std::pair<int, int>> marks;
  // The path (or a parent of it) was given with --set, or the path is a
  // map that only --set made (a parent of an overridden path, not in the file).
  bool overrides(const std::string& path) const;
  // The file the value at `path` came from: the overlay that gave it or a
  // parent of it, else `file`.
  std::string file_of(const std::string& path) const;
  // Some key path below `path` has a place in a file.
  bool has_mark_below(const std::string& path) const;
  // The error at `path`: "--set" when the path was overridden; else the
  // file (or the overlay that gave the path), at the line and column of the
  // path or of its nearest parent that has one.
  ScenarioError error(const std::string& path, const std::string& message) const;
  // Throws error(path, message).
  [[noreturn]] void fail(const std::string& path, const std::string& message) const;
};

// Every field a scene is made of, plainly. Units as in Scene: metres,
// steps, m/step. Polygons may be given in either orientation.
struct SceneSpec {
  std::string name = "scene";
  std::int64_t steps = 1000;  // default run length, >= 1
  std::uint64_t seed = 1;     // default seed
  Arena arena;
  std::vector<std::variant<Circle, Polygon>> obstacles;
  double control_period = 0.0;  // s per step (0: unitless steps); the differential model needs it
  AgentModel agent;
  AgentPlacement agent_placement;  // `count` random agents in `region` (an empty region: the arena), or `positions`
  TargetMotion target_motion;
  TargetPlacement target_placement;  // one TargetSpec per target
  SensingModel sensing;
  FailureModel failures;  // agents that break down (none by default)
  std::shared_ptr<const Controller> controller;  // required: a registered factory's or a program's own
  std::shared_ptr<const SpecSource> source;      // for messages (null: "scene spec")
};

// Checks `spec` (every number in its range, polygons simple and non-empty,
// obstacles and regions inside the arena, the differential model's period,
// the targets' clearance against their speed) and returns the immutable
// scene with its derived data: obstacle bounding boxes, counter-clockwise
// polygons, the obstacle index, Mantegna's sigma. Throws ScenarioError
// naming the key path as a scenario file would ("obstacles[2].polygon").
std::shared_ptr<const Scene> compile_scene(const SceneSpec& spec);

// The spec's plain fields copied into a Scene, unchecked and without derived
// data: what a controller factory sees while a scenario file is read.
Scene scene_fields(const SceneSpec& spec);

}  // namespace entrap

ENTRAP_PUBLIC_END
