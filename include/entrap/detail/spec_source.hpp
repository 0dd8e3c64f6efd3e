// Detail of SceneSpec and LoadedScenario: where a scenario's values came
// from, so that errors found after reading still name the file, line and
// column. Made by load_scenario; a program that builds a SceneSpec itself
// leaves it null.
#pragma once

#include "entrap/export.hpp"

#include <map>
#include <set>
#include <string>
#include <utility>

#include "entrap/params.hpp"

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

}  // namespace entrap

ENTRAP_PUBLIC_END
