#include "entrap/statistics.hpp"

#include <gtest/gtest.h>

using namespace entrap;

TEST(Statistics, MeanAndMedian) {
  const std::vector<double> v = {3, 1, 4, 1, 5};
  EXPECT_DOUBLE_EQ(mean(v), 2.8);
  EXPECT_DOUBLE_EQ(median(v), 3.0);
  const std::vector<double> w = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(median(w), 2.5);
}

TEST(Statistics, BootstrapIntervalCoversTheMeanAndIsReproducible) {
  std::vector<double> v;
  for (int k = 0; k < 100; ++k) v.push_back(k % 10);
  const Interval a = bootstrap_mean_ci(v, 2000, 7), b = bootstrap_mean_ci(v, 2000, 7);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, 4.5);
  EXPECT_GT(a.hi, 4.5);
  // About mean +- 1.96 sd / sqrt(n): sd 2.87, so about +- 0.56.
  EXPECT_NEAR(a.hi - a.lo, 2 * 1.96 * 2.872 / 10, 0.15);
  const std::vector<double> constant(20, 3.0);
  EXPECT_EQ(bootstrap_mean_ci(constant).lo, 3.0);
  EXPECT_EQ(bootstrap_mean_ci(constant).hi, 3.0);
}

TEST(Statistics, MannWhitneyKnownValues) {
  // Completely separated samples of 5: U = 0; with continuity correction
  // z = (0 + 0.5 - 12.5) / sqrt(5 * 5 * 11 / 12), two-sided p = 0.01219.
  const std::vector<double> a = {1, 2, 3, 4, 5}, b = {6, 7, 8, 9, 10};
  const MannWhitney r = mann_whitney(a, b);
  EXPECT_EQ(r.u, 0.0);
  EXPECT_NEAR(r.z, -2.5067, 1e-4);
  EXPECT_NEAR(r.p, 0.01219, 1e-4);
  EXPECT_NEAR(mann_whitney(b, a).p, r.p, 1e-12);
  // Identical samples: no evidence of a difference.
  EXPECT_NEAR(mann_whitney(a, a).p, 1.0, 1e-12);
  // With ties: a = {1, 2, 2, 3}, b = {2, 3, 4, 4}: pairs a > b count 1, ties
  // 1/2: 0 + 0.5 + 0.5 + 1.5 = 2.5 (rank sum 12.5 - 4 * 5 / 2).
  const std::vector<double> c = {1, 2, 2, 3}, d = {2, 3, 4, 4};
  EXPECT_DOUBLE_EQ(mann_whitney(c, d).u, 2.5);
  // All values equal: p = 1, never NaN.
  const std::vector<double> e(6, 2.0);
  EXPECT_EQ(mann_whitney(e, e).p, 1.0);
}
