// A one-line progress display on a terminal, shown only for work that takes
// more than a second.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace entrap::app {

class Progress {
 public:
  // `what` labels the line; `total` is the number of units (steps, runs).
  Progress(std::string what, std::int64_t total, std::string unit = "step");
  ~Progress();
  // Reports that `done` units are finished (cheap; redraws at most 10 times a second).
  void update(std::int64_t done);
  // Text shown after the counts (for example the best value so far).
  void note(std::string text) { note_ = std::move(text); }
  // Clears the line.
  void finish();

 private:
  std::string what_;
  std::string unit_;
  std::string note_;
  std::int64_t total_;
  bool tty_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace entrap::app
