// Numbers as they appear in messages: up to 6 significant digits ("%g").
#pragma once

#include <charconv>
#include <cstdio>
#include <string>

namespace entrap {

inline std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Appends the shortest decimal text that reads back as exactly `v` (as
// entrap writes numbers in CSV and traces).
inline void append_number(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

// A value as a message shows it: printable ASCII kept, other bytes as \xHH,
// at most 40 characters (a file of random bytes is not echoed raw).
std::string printable(const std::string& text);

}  // namespace entrap
