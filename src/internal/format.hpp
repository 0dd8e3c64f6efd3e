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

}  // namespace entrap
