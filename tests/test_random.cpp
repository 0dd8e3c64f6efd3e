#include "entrap/random.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <numbers>

using namespace entrap;

TEST(Rng, SameSeedSameNumbersDifferentSeedDifferent) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
}

TEST(Rng, UniformAndNormalMoments) {
  Rng r(7);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double g = r.normal();
    s += g;
    s2 += g * g;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
}

TEST(Levy, MantegnaSigmaForBeta15) { EXPECT_NEAR(mantegna_sigma(1.5), 0.6966, 5e-5); }

namespace {
// P(|u / |v|^(1/beta)| > x) for u ~ N(0, s^2), v ~ N(0, 1), by quadrature over v:
// 2 * int_0^inf phi(v) * erfc(x v^(1/beta) / (s sqrt 2)) dv.
double mantegna_tail(double x, double beta, double s) {
  const int n = 200000;
  const double vmax = 12.0, h = vmax / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double v = (i + 0.5) * h;
    const double phi = std::exp(-0.5 * v * v) / std::sqrt(2.0 * std::numbers::pi);
    sum += phi * std::erfc(x * std::pow(v, 1.0 / beta) / (s * std::sqrt(2.0)));
  }
  return 2.0 * sum * h;
}
}  // namespace

TEST(Levy, TailFractionMatchesTheLaw) {
  // The fraction of steps longer than x matches the Mantegna law within five
  // binomial standard errors, at thresholds from the body into the heavy tail.
  const double beta = 1.5, sigma = mantegna_sigma(beta);
  Rng r(2024);
  const int n = 400000;
  std::vector<double> steps(n);
  for (auto& s : steps) s = std::abs(mantegna_step(r, beta, sigma));
  for (const double x : {0.5, 2.0, 5.0, 20.0}) {
    const double p = mantegna_tail(x, beta, sigma);
    const double observed = static_cast<double>(std::count_if(steps.begin(), steps.end(), [&](double s) { return s > x; })) / n;
    const double se = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(observed, p, 5 * se) << "x = " << x << ", law " << p;
  }
  // Heavy tail: the far tail decays like x^-beta, much slower than a Gaussian.
  EXPECT_GT(mantegna_tail(20.0, beta, sigma), 0.004);
}
