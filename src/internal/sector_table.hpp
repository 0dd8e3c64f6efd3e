#pragma once
// The sectors of offsets from a target by a table (internal; the
// indicators' hot path): indicator_sector's sector, bit for bit, at a
// fraction of its cost.
//
// An offset's "diamond" pseudo-angle P in [0, 4] is its quadrant q plus
// the share of |x| or |y| in |x| + |y| (one division; monotone in the
// angle). The quadrants are cut into `bins` bins each; a bin whose angles,
// widened by 1e-9 rad, lie inside one sector holds that sector, the others
// (one or two at each sector's edge, and those at angle 0) hold -1, and the
// offset's sector then comes from indicator_sector (atan2 when near an
// edge). The computed P is within a few 1e-16 of the offset's own, so a
// bin's sector is the one atan2 gives (docs/indicators.md).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <numbers>
#include <vector>

#include "entrap/indicators.hpp"
#include "entrap/vec2.hpp"
#include "internal/lanes.hpp"

namespace entrap::sector_table {

// Bins per quadrant for S sectors (at least 16 per sector, 1024 at least).
inline double bins_for(int S) { return static_cast<double>(std::max(1024, 16 * S)); }

// The angle (rad) of pseudo-angle P (0 to 4).
inline double angle_of(double P) {
  const double q = std::min(3.0, std::floor(P)), f = P - q;
  return q * 0.5 * std::numbers::pi + std::atan2(f, 1.0 - f);
}

// The table for S sectors (1 to 360) and `bins` bins per quadrant: 4 * bins
// + 2 entries (the last two: -1, for P = 4).
inline std::vector<std::int16_t> build(int S, double bins) {
  constexpr double margin = 1e-9, two_pi = 2.0 * std::numbers::pi;
  const double sector = two_pi / S;
  const int n = static_cast<int>(4 * bins);
  std::vector<std::int16_t> t(static_cast<size_t>(n) + 2, -1);
  for (int b = 0; b < n; ++b) {
    const double lo = angle_of(b / bins) - margin, hi = angle_of((b + 1) / bins) + margin;
    if (!(lo > 0.0) || !(hi < two_pi)) continue;
    const double k = std::floor(lo / sector);
    if (k == std::floor(hi / sector) && k >= 0.0 && k < S) t[b] = static_cast<std::int16_t>(k);
  }
  return t;
}

// The bin of offset d's pseudo-angle (d not 0): 0 to 4 * bins.
inline int bin_of(Vec2 d, double bins) {
  const double ax = std::abs(d.x), ay = std::abs(d.y);
  const bool same = (d.x >= 0.0) == (d.y >= 0.0);  // quadrants 0 and 2: the share of |y|
  const double q = d.y >= 0.0 ? (d.x >= 0.0 ? 0.0 : 1.0) : (d.x < 0.0 ? 2.0 : 3.0);
  return static_cast<int>((q + (same ? ay : ax) / (ax + ay)) * bins);
}

#if defined(__SSE2__)
// bin_of for two offsets at once (x in one register, y in the other), the
// same operations lane by lane.
inline void bins_of(__m128d dx, __m128d dy, double bins, int* b) {
  const __m128d sign = _mm_set1_pd(-0.0), zero = _mm_setzero_pd();
  const __m128d ax = _mm_andnot_pd(sign, dx), ay = _mm_andnot_pd(sign, dy);
  const __m128d xpos = _mm_cmpge_pd(dx, zero), ypos = _mm_cmpge_pd(dy, zero);
  const __m128d same = _mm_xor_pd(_mm_xor_pd(xpos, ypos), _mm_castsi128_pd(_mm_set1_epi32(-1)));
  // q: 0 (y >= 0, x >= 0), 1 (y >= 0, x < 0), 2 (y < 0, x < 0), 3 (y < 0, x >= 0).
  const __m128d q = lanes::select(ypos, _mm_andnot_pd(xpos, _mm_set1_pd(1.0)), lanes::select(xpos, _mm_set1_pd(3.0), _mm_set1_pd(2.0)));
  const __m128d P = _mm_add_pd(q, _mm_div_pd(lanes::select(same, ay, ax), _mm_add_pd(ax, ay)));
  const __m128i k = _mm_cvttpd_epi32(_mm_mul_pd(P, _mm_set1_pd(bins)));
  b[0] = _mm_cvtsi128_si32(k);
  b[1] = _mm_cvtsi128_si32(_mm_shuffle_epi32(k, 1));
}
#endif

// indicator_sector(d[j], S) for j = 0 .. n - 1 (no d[j] 0), from `table`
// (build(S, bins)); two at a time where there are lanes.
inline void sectors(const Vec2* d, int n, const std::int16_t* table, double bins, int S, int* out) {
  int j = 0;
#if defined(__SSE2__)
  for (; j + 1 < n; j += 2) {
    __m128d dx, dy;
    lanes::split(_mm_loadu_pd(&d[j].x), _mm_loadu_pd(&d[j + 1].x), dx, dy);
    int b[2];
    bins_of(dx, dy, bins, b);
    out[j] = table[b[0]];
    out[j + 1] = table[b[1]];
    if (out[j] < 0) out[j] = indicator_sector(d[j], S);
    if (out[j + 1] < 0) out[j + 1] = indicator_sector(d[j + 1], S);
  }
#endif
  for (; j < n; ++j) {
    out[j] = table[bin_of(d[j], bins)];
    if (out[j] < 0) out[j] = indicator_sector(d[j], S);
  }
}

// The table for S sectors (1 to 360), built once per process, from any
// thread.
inline const std::vector<std::int16_t>& table_for(int S) {
  static std::array<std::once_flag, 361> once;
  static std::array<std::vector<std::int16_t>, 361> tables;
  std::call_once(once[S], [S] { tables[S] = build(S, bins_for(S)); });
  return tables[S];
}

// One target's indicator counts from the agents offered to it, in any
// order (the same counts whatever the order): those within the count
// radius, of them those committed to the target, and the sectors occupied
// by those within the sector radius (not on the target). Used by the
// indicators and by the step's census (the same operations, the same
// counts). Counted without branches; the points within the sector radius
// are collected and their sectors found by the table, 64 at most at a time
// (once all are occupied, the rest only count).
struct TargetTally {
  const std::int16_t* table;
  double bins;
  int S;
  double cr2, sr2;  // m^2
  int near = 0, both = 0, filled = 0;
  int waiting = 0;
  static constexpr int room = 64;
  char occupied[360];
  // Offsets from the target (not zeroed first: only the first `waiting`
  // are read).
  union Offsets {
    Vec2 d[room];
    Offsets() {}
  } ahead;

  TargetTally(const std::int16_t* table_, double bins_, int sectors, double cr2_, double sr2_)
      : table(table_), bins(bins_), S(sectors), cr2(cr2_), sr2(sr2_) {
    std::fill(occupied, occupied + S, 0);
  }
  // The sectors of the waiting offsets (eight at a time, while some sector
  // is empty).
  void flush() {
    for (int j = 0; j < waiting && filled < S; j += 8) {
      const int m = std::min(8, waiting - j);
      int sec[8];
      sectors(ahead.d + j, m, table, bins, S, sec);
      for (int u = 0; u < m; ++u) {
        char& o = occupied[sec[u]];
        filled += !o;
        o = 1;
      }
    }
    waiting = 0;
  }
  // An agent at offset d from the target, committed to it when `mine`.
  [[gnu::always_inline]] void point(Vec2 d, bool mine) {
    const double d2 = norm2(d);
    const int is_near = d2 < cr2;
    near += is_near;
    both += is_near & static_cast<int>(mine);
    ahead.d[waiting] = d;
    waiting += static_cast<int>(d2 < sr2) & static_cast<int>(d2 > 0.0);
    if (waiting == room) flush();
  }
};

}  // namespace entrap::sector_table
