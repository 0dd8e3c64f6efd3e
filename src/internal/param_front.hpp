// The YAML front end of ParamReader (private: yaml-cpp is not part of the
// public interface). Scenario files, robots files and --set overrides are
// read through it.
#pragma once

#include <memory>
#include <set>
#include <string>

#include <yaml-cpp/yaml.h>

#include "entrap/json.hpp"
#include "entrap/params.hpp"
#include "entrap/scene_spec.hpp"

namespace entrap {

// Where the nodes being read came from: the file, the --set key paths, and
// (filled as values are read) the line and column of every key path.
using SourceInfo = SpecSource;

// The YAML document in `text` (an empty map when it is empty); a syntax
// error throws ScenarioError at its line and column in `file`.
YAML::Node parse_yaml(const std::string& text, const std::string& file);

// Throws ScenarioError at a quoted value that does not end on the line it
// starts (yaml-cpp would take the following lines into it).
void check_quotes(const std::string& text, const std::string& file);

// A reader of the YAML map `node` found at key path `path` ("" at the top),
// recording resolved values into `*out` (made an object; null: nothing) and
// the place of every key path it reads into `source->marks`.
ParamReader yaml_reader(YAML::Node node, std::string path, std::shared_ptr<SourceInfo> source, Json* out);

}  // namespace entrap
