// Numbers as they appear in messages: up to 6 significant digits ("%g").
#pragma once

#include <cstdio>
#include <string>

namespace entrap {

inline std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A value as a message shows it: printable ASCII kept, other bytes as \xHH,
// at most 40 characters (a file of random bytes is not echoed raw).
std::string printable(const std::string& text);

}  // namespace entrap
