// Helpers shared by the test files (header-only; tests only).
#pragma once

#include <sys/wait.h>
#include <algorithm>
#include <array>
#include <cstdio>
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

// What a command printed (stdout and stderr together) and its exit status.
struct CliResult {
  int status;
  std::string output;
};

// Runs `cmd` in the shell.
inline CliResult shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

#ifdef ENTRAP_BIN
// The entrap command with `args`.
inline CliResult run_cli(const std::string& args) { return shell(std::string(ENTRAP_BIN) + " " + args); }
#endif

// A bad-input answer: exit status 2 and one line that holds `expected`.
inline void expect_bad_input(const CliResult& r, const std::string& expected, const std::string& context) {
  EXPECT_EQ(r.status, 2) << context << "\n" << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << context << "\n" << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << context << "\n" << r.output;
}

}  // namespace entrap::test
