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
// bin's sector is the one atan2 gives (docs/reference/indicators.md).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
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
  // --- A run of slots at once (the step's census; up to 64 sectors) ---
  // The occupied sectors as bits (instead of `occupied`; `filled` is
  // set by finish_bits()).
  std::uint64_t bits = 0;
  static constexpr int most_bits = 64;
  // The agents in slots [q0, q1) of positions x, y and committed targets
  // tag (arrays of `slots` entries), for the target `target` at p: counted
  // as point() counts them, their sectors set as flush() finds them, and
  // those closer than sqrt(cr2b) (m^2) added to `count`. Four at a time
  // without branches (lanes past q1 masked; GCC's vector types, one
  // register where the caller's clone has AVX, the same correctly rounded
  // operations as bin_of), each sector from the table (bin 1, sector 0
  // for every S up to 64, stands in for offsets outside the sector
  // circle). Only for S <= most_bits, without point().
  [[gnu::always_inline]] void run(const double* x, const double* y, const std::int32_t* tag, int q0, int q1, int slots, Vec2 p,
                                  std::int32_t target, double cr2b, std::int32_t& count) {
    const std::uint64_t full = S == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << S) - 1;
    std::uint64_t m = bits;
    // One point: its counts and, when within the sector circle, its sector.
    auto one = [&](int q) {
      const Vec2 d{x[q] - p.x, y[q] - p.y};
      const double d2 = norm2(d);
      count += d2 < cr2b;
      const int is_near = d2 < cr2;
      near += is_near;
      both += is_near & static_cast<int>(tag[q] == target);
      const bool within = d2 < sr2 && d2 > 0.0;
      int sec = table[within ? bin_of(d, bins) : 1];
      if (sec < 0) [[unlikely]]
        sec = indicator_sector(d, S);
      m |= static_cast<std::uint64_t>(within) << sec;
    };
    int q = q0;
#if defined(__GNUC__)
    using v4 = double __attribute__((vector_size(32)));
    using m4 = long long __attribute__((vector_size(32)));
    using i4 = int __attribute__((vector_size(16)));
    const v4 px = {p.x, p.x, p.x, p.x}, py = {p.y, p.y, p.y, p.y};
    const v4 c2 = {cr2, cr2, cr2, cr2}, s2 = {sr2, sr2, sr2, sr2}, cb = {cr2b, cr2b, cr2b, cr2b};
    const v4 zero = {0.0, 0.0, 0.0, 0.0}, one_v = {1.0, 1.0, 1.0, 1.0}, bins_v = {bins, bins, bins, bins};
    const i4 me = {target, target, target, target};
    const m4 lane = {0, 1, 2, 3};
    m4 n_count = {0, 0, 0, 0}, n_near = n_count, n_both = n_count;
    for (; q < q1 && q + 4 <= slots; q += 4) {
      v4 vx, vy;
      i4 vt;
      std::memcpy(&vx, x + q, sizeof(vx));
      std::memcpy(&vy, y + q, sizeof(vy));
      std::memcpy(&vt, tag + q, sizeof(vt));
      const long long left = q1 - q;
      const m4 live = lane < m4{left, left, left, left};
      const v4 dx = vx - px, dy = vy - py;
      const v4 d2 = dx * dx + dy * dy;
      const m4 is_near = (d2 < c2) & live;
      n_count -= (d2 < cb) & live;
      n_near -= is_near;
      n_both -= is_near & __builtin_convertvector(vt == me, m4);
      if (m == full) continue;  // (all sectors occupied: only the counts)
      const m4 within = (d2 < s2) & (d2 > zero) & live;
      // bin_of, lane by lane.
      const m4 magnitude = {~(1LL << 63), ~(1LL << 63), ~(1LL << 63), ~(1LL << 63)};
      const v4 ax = (v4)((m4)dx & magnitude), ay = (v4)((m4)dy & magnitude);
      const m4 xpos = dx >= zero, ypos = dy >= zero;
      const v4 quadrant = ypos ? (xpos ? zero : one_v) : (xpos ? v4{3.0, 3.0, 3.0, 3.0} : v4{2.0, 2.0, 2.0, 2.0});
      const v4 share = (xpos == ypos ? ay : ax) / (ax + ay);
      const v4 P = (quadrant + share) * bins_v;
      // (Lanes outside the circle, whose P may be anything, read bin 1.)
      const v4 safe = within ? P : v4{1.0, 1.0, 1.0, 1.0};
      const i4 b = __builtin_convertvector(safe, i4);
      for (int j = 0; j < 4; ++j) {
        int sec = table[b[j]];
        if (sec < 0) [[unlikely]]
          sec = indicator_sector({dx[j], dy[j]}, S);
        m |= static_cast<std::uint64_t>(within[j] != 0) << sec;
      }
    }
    count += static_cast<std::int32_t>(n_count[0] + n_count[1] + n_count[2] + n_count[3]);
    near += static_cast<int>(n_near[0] + n_near[1] + n_near[2] + n_near[3]);
    both += static_cast<int>(n_both[0] + n_both[1] + n_both[2] + n_both[3]);
#endif
    for (; q < q1; ++q) one(q);
    bits = m;
  }
  // The occupied sectors' count after run().
  void finish_bits() { filled = std::popcount(bits); }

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
