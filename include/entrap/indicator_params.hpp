// What the indicators are computed with: the scenario's `metrics` block
// (docs/reference/indicators.md). Its own header, so that reading a scenario does not
// need the indicators themselves.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct IndicatorParams {
  double count_radius = 32.0;     // R_count: "agents near a target", metres
  int sectors = 6;                // world-fixed sectors around each target (1 to 360)
  double sector_radius = 32.0;    // radius of the sector circle, metres
  double body_radius = 0.5;       // collisions: two agents closer than twice this, metres
  double seconds_per_step = 0.0;  // the scene's control period (0: no times in seconds)
  // The scene has failures: only working agents are counted, and the
  // summary says who failed when (agents_failed, failures).
  bool failures = false;
  // The states added are every `every` steps apart (entrap run
  // --indicators-every): recorded in the summary's params when above 1.
  std::int64_t every = 1;
};

}  // namespace entrap

ENTRAP_PUBLIC_END
