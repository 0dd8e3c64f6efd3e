#include "entrap/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "entrap/random.hpp"

namespace entrap {

double mean(std::span<const double> v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double median(std::span<const double> v) {
  std::vector<double> s(v.begin(), v.end());
  std::sort(s.begin(), s.end());
  const size_t n = s.size();
  return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

double quantile(std::span<const double> v, double q) {
  std::vector<double> s(v.begin(), v.end());
  std::sort(s.begin(), s.end());
  const double h = q * static_cast<double>(s.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= s.size()) return s.back();
  return s[lo] + (h - static_cast<double>(lo)) * (s[lo + 1] - s[lo]);
}

Interval bootstrap_mean_ci(std::span<const double> v, int resamples, std::uint64_t seed) {
  if (v.empty()) return {0.0, 0.0};
  Rng rng(seed);
  std::vector<double> means(resamples);
  const size_t n = v.size();
  for (auto& m : means) {
    double s = 0.0;
    for (size_t k = 0; k < n; ++k) s += v[std::min(n - 1, static_cast<size_t>(rng.uniform() * n))];
    m = s / n;
  }
  std::sort(means.begin(), means.end());
  auto at = [&](double q) { return means[std::min(means.size() - 1, static_cast<size_t>(q * (means.size() - 1) + 0.5))]; };
  return {at(0.025), at(0.975)};
}

MannWhitney mann_whitney(std::span<const double> a, std::span<const double> b) {
  const size_t n1 = a.size(), n2 = b.size(), n = n1 + n2;
  if (n1 == 0 || n2 == 0) return {0.0, 0.0, 1.0};
  // Mid-ranks of the pooled sample, and the tie correction.
  std::vector<std::pair<double, int>> all;
  for (const double x : a) all.emplace_back(x, 0);
  for (const double x : b) all.emplace_back(x, 1);
  std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  double rank_sum_a = 0.0, ties = 0.0;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j < n && all[j].first == all[i].first) ++j;
    const double rank = 0.5 * (i + 1 + j);  // mean of ranks i+1 .. j
    for (size_t k = i; k < j; ++k)
      if (all[k].second == 0) rank_sum_a += rank;
    const double t = static_cast<double>(j - i);
    ties += t * t * t - t;
    i = j;
  }
  const double u = rank_sum_a - n1 * (n1 + 1) / 2.0;
  const double mu = n1 * n2 / 2.0;
  const double var = n1 * n2 / 12.0 * ((n + 1) - ties / (static_cast<double>(n) * (n - 1)));
  if (var <= 0.0) return {u, 0.0, 1.0};
  const double diff = u - mu;
  const double z = (diff == 0.0 ? 0.0 : (diff - std::copysign(0.5, diff))) / std::sqrt(var);
  const double p = std::min(1.0, std::erfc(std::abs(z) / std::sqrt(2.0)));
  return {u, z, p};
}

}  // namespace entrap
