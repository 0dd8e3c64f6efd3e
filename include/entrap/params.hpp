// Reading scenario parameters with precise errors. Every value read is also
// recorded (default or given) into a JSON tree, so a run can write the fully
// resolved scenario. Errors name file, line and column, the key path, what is
// wrong and what is allowed.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Bad input: one line, "file:line:col: key.path: what is wrong (allowed ...)".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, int line, int column, std::string path, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }      // 1-based, 0 when unknown
  int column() const { return column_; }  // 1-based, 0 when unknown
  const std::string& path() const { return path_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string path_;
  std::string message_;
};

// An allowed interval of numbers; open or closed at each end.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range any() { return {}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

// The closest of `candidates` to `word` by edit distance, or "" when none is close.
std::string closest_word(std::string_view word, const std::vector<std::string>& candidates);

// Reads one map of parameters (a controller's block of a scenario, say),
// recording every value read, given or default, into the resolved scenario.
// The front end behind it (YAML files, --set overrides) is private: a
// controller's factory sees only this interface. Errors are ScenarioError
// lines with file, line and column, the key path, what is wrong and what is
// allowed.
class ParamReader {
 public:
  struct Impl;  // the front end's node and bookkeeping (src/io/param_front.hpp)
  explicit ParamReader(std::unique_ptr<Impl> impl);
  ~ParamReader();
  ParamReader(ParamReader&&) noexcept;
  ParamReader& operator=(ParamReader&&) noexcept;

  // A number in `range`; `def` when absent. Non-finite numbers are rejected.
  double number(std::string_view key, double def, Range range);
  // A required number.
  double number(std::string_view key, Range range);
  // An integer in [lo, hi]; `def` when absent.
  std::int64_t integer(std::string_view key, std::int64_t def, std::int64_t lo, std::int64_t hi);
  bool boolean(std::string_view key, bool def);
  std::string text(std::string_view key, std::string def);
  // One of `allowed`; `def` when absent.
  std::string choice(std::string_view key, std::string def, const std::vector<std::string>& allowed);
  // A point [x, y] in metres.
  Vec2 point(std::string_view key);
  // A list of points [[x, y], ...].
  std::vector<Vec2> points(std::string_view key);
  // A list of numbers in `range`.
  std::vector<double> numbers(std::string_view key, Range range);
  // A list of words, each one of `allowed` (empty when absent).
  std::vector<std::string> words(std::string_view key, const std::vector<std::string>& allowed);

  // True when the key is present; the key counts as known either way.
  bool has(std::string_view key);
  // The map at `key` (an empty map when absent).
  ParamReader child(std::string_view key);
  // The list of maps at `key` (empty when absent).
  std::vector<ParamReader> children(std::string_view key);
  // Declare a key as known without reading it (read elsewhere or ignored).
  void allow(std::string_view key);

  // Rejects every key that no call above asked for, suggesting the closest.
  void finish();

  // Throws ScenarioError at `key` (or at this map when key is empty).
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  // The full key path of `key`.
  std::string path_of(std::string_view key) const;

 private:
  std::unique_ptr<Impl> impl_;
};

// One "key.path=value" as the command line gives it (--set, --vary,
// --param): the key path, its keys (cut at the dots) and the value's text.
// Throws ScenarioError naming `option`: "OPTION SPEC: expected
// key.path=FORM (for example EXAMPLE)" without an '=' or a key before it,
// "OPTION PATH: PATH: empty key in the path" for a path like "a..b".
struct KeyAssignment {
  std::string path;
  std::vector<std::string> keys;
  std::string value;
};
KeyAssignment parse_key_assignment(const std::string& option, const std::string& spec, const std::string& form, const std::string& example);

}  // namespace entrap

ENTRAP_PUBLIC_END
