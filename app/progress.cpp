#include "progress.hpp"

#include <unistd.h>
#include <cstdio>

namespace entrap::app {

Progress::Progress(std::string what, std::int64_t total, std::string unit)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      total_(total),
      tty_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(std::int64_t done) {
  if (!tty_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < 1.0 || now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  shown_ = true;
  const double frac = total_ > 0 ? static_cast<double>(done) / total_ : 0.0;
  const double left = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  std::fprintf(stderr, "\r%s: %s %lld/%lld (%3.0f%%), %.1f s elapsed, about %.1f s left%s%s   ", what_.c_str(), unit_.c_str(),
               static_cast<long long>(done), static_cast<long long>(total_), 100.0 * frac, elapsed, left, note_.empty() ? "" : "; ",
               note_.c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (shown_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }
}

}  // namespace entrap::app
