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

#include "entrap/detail/spec_source.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Every field a scene is made of, plainly. Units as in Scene: metres,
// steps, m/step. Polygons may be given in either orientation.
struct SceneSpec {
  std::string name = "scene";
  Preset preset = Preset::entrap;  // the defaults of unset keys (scenario key `preset`)
  int sectors = 6;                 // metrics.sectors: the sectors an entrapment fills
  std::int64_t steps = 1000;       // default run length, >= 1
  std::uint64_t seed = 1;          // default seed
  Arena arena;
  std::vector<std::variant<Circle, Polygon>> obstacles;
  double control_period = 0.0;  // s per step (0: unitless steps); the differential model needs it
  AgentModel agent;
  AgentPlacement agent_placement;  // `count` random agents in `region` (an empty region: the arena), or `positions`
  TargetMotion target_motion;
  TargetPlacement target_placement;  // one TargetSpec per target
  SensingModel sensing;
  FailureModel failures;                         // agents that break down (none by default)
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
