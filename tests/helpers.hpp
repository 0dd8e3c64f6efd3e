// Helpers shared by the test files (header-only; tests only).
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "entrap/json.hpp"
#include "entrap/params.hpp"

namespace entrap::test {

// s contains `part`.
inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The message of the ScenarioError that fn throws, or `none` when it throws nothing.
inline std::string scenario_error(const std::function<void()>& fn, const std::string& none = "no error") {
  try {
    fn();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return none;
}

// A fresh folder `prefix` + `name` under the test's temporary folder (made
// empty; created when `create`).
inline std::filesystem::path scratch(const std::string& prefix, const std::string& name, bool create = true) {
  const std::filesystem::path p = std::filesystem::path(::testing::TempDir()) / (prefix + name);
  std::filesystem::remove_all(p);
  if (create) std::filesystem::create_directories(p);
  return p;
}

// The whole file at p ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The JSON file at p.
inline Json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return Json::parse(in);
}

}  // namespace entrap::test
