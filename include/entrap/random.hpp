// Seeded random streams: the same seed gives the same numbers on every build.
// One stream per purpose (placement, each target's motion), never the clock.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// SplitMix64 step: a well-mixed 64-bit value from x (used to derive seeds).
std::uint64_t splitmix64(std::uint64_t x);

// Seed of the stream named `stream` (and `index`) derived from a run's seed.
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index = 0);

// xoshiro256** generator; its state is plain data so a State can copy it.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0);
  std::uint64_t next_u64();
  // Uniform in [0, 1).
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Marsaglia polar method, no cached spare so state is simple).
  double normal();

  bool operator==(const Rng&) const = default;
  std::uint64_t s[4];
};

// Mantegna's sigma_u for the Levy index beta (0.6966 for beta = 1.5).
double mantegna_sigma(double beta);

// One Mantegna step u / |v|^(1/beta), u ~ N(0, sigma_u^2), v ~ N(0, 1);
// signed, dimensionless. `sigma_u` from mantegna_sigma(beta).
double mantegna_step(Rng& rng, double beta, double sigma_u);

}  // namespace entrap

ENTRAP_PUBLIC_END
