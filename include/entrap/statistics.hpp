// Statistics for comparing controllers over many seeds.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <span>
#include <vector>

ENTRAP_PUBLIC_BEGIN

namespace entrap {

double mean(std::span<const double> v);
// Median (mean of the two middle values for an even count); v non-empty.
double median(std::span<const double> v);
// The q-quantile, 0 <= q <= 1, interpolated linearly between order
// statistics (Hyndman and Fan's type 7, as numpy's default); v non-empty.
double quantile(std::span<const double> v, double q);

struct Interval {
  double lo, hi;
};
// 95 % percentile bootstrap interval of the mean, from `resamples` resamples
// drawn with a generator seeded by `seed` (so it is reproducible).
Interval bootstrap_mean_ci(std::span<const double> v, int resamples = 2000, std::uint64_t seed = 1);

struct MannWhitney {
  double u;  // U of the first sample
  double z;  // normal approximation, with tie and continuity corrections
  double p;  // two-sided p-value
};
// Two-sided Mann-Whitney U test of a against b (normal approximation).
MannWhitney mann_whitney(std::span<const double> a, std::span<const double> b);

}  // namespace entrap

ENTRAP_PUBLIC_END
