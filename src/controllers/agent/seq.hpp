// The Seq decision (Eqs. 9, 10) as the command computes it: Seq's parts,
// the choice with its tie rule and hysteresis, the layout of the step
// values that prepare_step writes (seq.cpp), and the three searches over
// the targets (every target; the targets' grid; the run grid's disc).
// Inline, for the batched command (batch.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "entrap/agent.hpp"
#include "entrap/random.hpp"
#include "internal/lanes.hpp"
#include "internal/target_index.hpp"

namespace entrap::agent_detail {

// The decision's weights, flattened for the per-target loop.
struct SeqWeights {
  double distance;       // a, per metre
  double count;          // b, per agent
  double priority;       // c, per unit of priority
  double count_radius2;  // m^2, radius counting
  bool committed;        // CountMode::committed
};
inline SeqWeights seq_weights(const AgentParams& P) {
  return {P.w_distance, P.w_count, P.w_priority, P.count_radius * P.count_radius, P.count_mode == CountMode::committed};
}

// The part of Seq_n (Eq. 10) that does not depend on the agent's distance:
// b N_itn + c (-P_n), with N_itn the other agents around the target.
inline double seq_base(const SeqWeights& W, double others, double priority) {
  double s = 0.0;
  if (W.count != 0.0) s += W.count * others;
  if (W.priority != 0.0) s += W.priority * -priority;
  return s;
}

// The number of agents around target t that the count factor starts from,
// before the agent removes itself.
inline double seq_count(const SeqWeights& W, const TargetView& t) { return W.committed ? t.committed : t.nearby; }

// Whether the agent itself is among t's counted agents (r2: its squared
// distance to t, exactly as the simulation's nearby count computes it).
inline bool seq_counts_self(const SeqWeights& W, int self_target, const TargetView& t, double r2) {
  return W.committed ? self_target == t.id : r2 < W.count_radius2;
}

// Seq_n = a r_itn + (b N_itn + c (-P_n)); the one formula behind seq_values,
// seq_decision and the command (which takes the base from prepare_step).
inline double seq_value(const SeqWeights& W, int self_target, const TargetView& t, double r2) {
  const bool self = seq_counts_self(W, self_target, t, r2);
  const double base = seq_base(W, seq_count(W, t) - (self ? 1 : 0), t.priority);
  return (W.distance != 0.0 ? W.distance * std::sqrt(r2) : 0.0) + base;
}

// Picks the smallest Seq, lowest id on ties, kept within the hysteresis margin.
struct SeqChoice {
  int best = -1;
  double best_seq = std::numeric_limits<double>::infinity();
  double current_seq = std::numeric_limits<double>::infinity();
  void offer(int id, double s, int current) {
    if (id == current) current_seq = s;
    if (best < 0 || s < best_seq) {
      best = id;
      best_seq = s;
    }
  }
  int decide(const AgentParams& P, int current) const { return decide(P.hysteresis, current); }
  int decide(double hysteresis, int current) const {
    if (hysteresis > 0.0 && current >= 0 && best != current && best_seq > current_seq - hysteresis) return current;
    return best;
  }
};

// Whether the agent of `o`, committed to target index `own`, reconsiders
// its target this step (decision.redecide below 1; always at 1, the paper,
// and when it has no known target). The draw is a hash of what the agent
// observes of itself and of its target (its id, position, velocity, its
// target's position and counts), in the frozen snapshot: the same at any
// thread count, new whenever any of them changes, and uniform in [0, 1).
// A uniform draw in [0, 1) from the agent's observation of itself and of
// target t, `start` for the hash's first word and `counts` for its last.
inline double observation_draw(const Observation& o, const TargetView& t, std::uint64_t start, std::uint64_t counts) {
  std::uint64_t h = start;
  for (const double v : {o.position.x, o.position.y, o.velocity.x, o.velocity.y, t.position.x, t.position.y}) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    h = splitmix64(h ^ b);
  }
  h = splitmix64(h ^ counts);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

inline bool reconsiders(const AgentParams& P, const Observation& o, int own) {
  if (!(P.redecide < 1.0) || own < 0) return true;
  const TargetView& t = o.targets[own];
  const std::uint64_t counts =
      static_cast<std::uint64_t>(static_cast<std::uint32_t>(t.committed)) << 32 | static_cast<std::uint32_t>(t.nearby);
  return observation_draw(o, t, static_cast<std::uint64_t>(o.id) * 0x9e3779b97f4a7c15ull, counts) < P.redecide;
}

// Target id's entry of `need` (0 for an id it does not hold: an observation
// made in code may name targets the scene has not).
inline int need_of(std::span<const int> need, int id) { return id >= 0 && static_cast<std::size_t>(id) < need.size() ? need[id] : 0; }

// The index of the target nearest the agent of `o` among those `which`
// accepts (lowest index on ties; -1: none).
template <typename Which>
inline int nearest_target(const Observation& o, Which which) {
  int best = -1;
  double best_d2 = 0.0;
  for (int k = 0; k < static_cast<int>(o.targets.size()); ++k) {
    if (!which(o.targets[k])) continue;
    const double d2 = norm2(o.targets[k].position - o.position);
    if (best < 0 || d2 < best_d2) {
      best = k;
      best_d2 = d2;
    }
  }
  return best;
}

// The share rule's answer for the agent of `o`, committed to target index
// `own`, with the scene's needs by target id (agent_share_needs; empty: no
// share rule): the target index it commits to, or -1 when the Seq decision
// chooses (no target yet, or released with no target short). The release
// draw hashes what reconsiders() hashes, with another salt.
inline int share_choice(const AgentParams& P, std::span<const int> need, const Observation& o, int own) {
  if (need.empty() || own < 0) return -1;
  const TargetView& t = o.targets[own];
  if (t.committed <= need_of(need, t.id)) return P.share_hold > 0.0 ? -1 : own;  // needed here (held, or the Seq with share_hold)
  const double u = observation_draw(o, t, static_cast<std::uint64_t>(o.id) * 0xd1b54a32d192ed03ull ^ 0x5bd1e995ull,
                                    static_cast<std::uint32_t>(t.committed));
  if (!(u < P.share_rate * (t.committed - need_of(need, t.id)) / t.committed)) return own;  // stays this step
  // Released: to the nearest target that is short.
  return nearest_target(o, [&](const TargetView& k) { return k.committed < need_of(need, k.id); });
}

// The Seq margin an agent's choice must beat its own target by: the
// hysteresis, or share_hold agents' worth of Seq (share_hold x the count
// weight) for an agent its target needs (share rule).
inline double decision_margin(const AgentParams& P, std::span<const int> need, const Observation& o, int own) {
  if (need.empty() || !(P.share_hold > 0.0) || own < 0) return P.hysteresis;
  const TargetView& t = o.targets[own];
  return t.committed <= need_of(need, t.id) ? std::max(P.hysteresis, P.share_hold * std::abs(P.w_count)) : P.hysteresis;
}

// The share rule on a Seq choice `chosen` of the agent of `o` (committed
// to index `own`): a target the rule gives no agents (need 0: fewer agents
// than sectors over all targets) is not taken; the agent keeps its own, or
// without one takes the nearest target that needs agents (lowest index on
// ties).
inline int share_filter(const AgentParams& P, std::span<const int> need, const Observation& o, int own, int chosen) {
  if (need.empty() || chosen < 0 || chosen == own) return chosen;
  if (own >= 0 && o.targets[own].committed <= need_of(need, o.targets[own].id)) {
    const double local = P.R_entrap + P.r_arep;
    if (norm2(o.targets[chosen].position - o.position) > local * local) return own;
  }
  if (need_of(need, o.targets[chosen].id) > 0) return chosen;
  if (own >= 0) return own;
  const int needed = nearest_target(o, [&](const TargetView& k) { return need_of(need, k.id) > 0; });
  return needed >= 0 ? needed : chosen;
}

// Damped switching (decision.damping > 0): the target `chosen` (an index
// into the targets' span) after an agent's Seq choice `c`, committed to
// index `own`, has picked `chosen`. A switch is taken with probability
// min(1, damping x g / N), g the gain in agents ((Seq of the own target -
// best Seq) / |count weight|; 1 without a count weight) and N the agents
// committed to the own target, so that a herd that reads the same counts
// sends about damping x g of its agents, whatever its size, instead of
// all of them (docs/reference/agent.md, "Damped switching"). The draw
// hashes what reconsiders() hashes, with its own salt.
inline int damped(const AgentParams& P, const Observation& o, int own, const SeqChoice& c, int chosen) {
  if (!(P.damping > 0.0) || own < 0 || chosen < 0 || chosen == own) return chosen;
  const TargetView& t = o.targets[own];
  const double gain = P.w_count != 0.0 ? (c.current_seq - c.best_seq) / std::abs(P.w_count) : 1.0;
  const double n = std::max(1, t.committed);
  const double u = observation_draw(o, t, static_cast<std::uint64_t>(o.id) * 0x94d049bb133111ebull ^ 0x2545f491ull,
                                    static_cast<std::uint32_t>(t.committed));
  return u < P.damping * gain / n ? chosen : own;
}

// The Seq choice `c` of the agent of `o` (own target index `own`) made
// final: the margin (hysteresis, or the share rule's for a needed agent),
// damped switching, then the share rule's filter.
inline int settle(const AgentParams& P, std::span<const int> need, const Observation& o, int own, const SeqChoice& c) {
  return share_filter(P, need, o, own, damped(P, o, own, c, c.decide(decision_margin(P, need, o, own), own)));
}

// Targets are processed in pairs (one pair per vector register); the step
// values' arrays are padded to a whole pair.
constexpr int target_block = 2;

inline int padded_targets(std::size_t targets) { return static_cast<int>((targets + target_block - 1) / target_block * target_block); }

// Geodesic navigation adds, per target, its field: the path length from the
// target to each corner of the navigation graph (corner_bound_ each).
// Then, with many targets, the targets' grid (internal/target_index.hpp)
// with the first four arrays copied in its cell order.
inline std::size_t index_offset(int targets, int corner_bound) {
  return 4 * static_cast<std::size_t>(padded_targets(targets)) + static_cast<std::size_t>(targets) * corner_bound;
}
// The grid's copies of the four arrays, one block longer than the
// arrays: a cell's last target may be the first of a pair whose second
// lane lies past the last target (read, never offered).
inline int copy_stride(int targets) { return padded_targets(targets) + target_block; }
// The grid of an observation's step values (none when they have no room for one).
inline target_index::Grid grid_of(const Observation& o, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  if (nt < target_index::threshold().load(std::memory_order_relaxed)) return {};
  const std::size_t at = index_offset(nt, corner_bound);
  if (o.step_values.size() <= at) return {};
  return target_index::view(o.step_values.data() + at, nt, copy_stride(nt));
}
// The run grid (Eq. 4's targets within r_trep) after the targets' grid.
inline std::size_t run_offset(int targets, int corner_bound) {
  return index_offset(targets, corner_bound) + target_index::size(targets, 4, copy_stride(targets));
}
inline target_index::RunGrid run_grid_of(const Observation& o, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  if (nt < target_index::threshold().load(std::memory_order_relaxed)) return {};
  const std::size_t at = run_offset(nt, corner_bound);
  if (o.step_values.size() < at + target_index::run_size(nt, 2)) return {};
  return target_index::run_view(o.step_values.data() + at, nt, 2);
}

#if defined(__SSE2__)
// The squared distances from p of targets `first` and `first` + 1 (x at
// tx, y, the base without the agent and the base with it each `stride`
// further) and the bases their Seq takes, the agent counted in a lane
// when it is within the count radius (or, committed, the lane is `self`).
template <bool Committed>
inline void pair_terms(const SeqWeights& W, const double* tx, std::size_t stride, int first, Vec2 p, int self, __m128d& d2, __m128d& base) {
  const double *ty = tx + stride, *base_out = ty + stride, *base_in = base_out + stride;
  const __m128d dx = _mm_sub_pd(_mm_loadu_pd(tx), _mm_set1_pd(p.x));
  const __m128d dy = _mm_sub_pd(_mm_loadu_pd(ty), _mm_set1_pd(p.y));
  d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
  __m128d in;
  if constexpr (Committed)
    in = _mm_castsi128_pd(_mm_set_epi64x(self == first + 1 ? -1 : 0, self == first ? -1 : 0));
  else
    in = _mm_cmplt_pd(d2, _mm_set1_pd(W.count_radius2));
  base = lanes::select(in, _mm_loadu_pd(base_in), _mm_loadu_pd(base_out));
}
#endif

// Seq_n (Eq. 10) of targets `first` and `first` + 1, from the step values
// (x, y, and the two bases, `stride` apart). Two lanes at once where the compiler has SSE2: the same correctly
// rounded operations, half the square-root unit's time.
template <bool Committed, bool Distance>
inline void seq_pair(const SeqWeights& W, const double* values, int stride, int first, Vec2 p, int self_target, double* seq) {
  const double* tx = values + first;
#if defined(__SSE2__)
  __m128d d2, base;
  pair_terms<Committed>(W, tx, stride, first, p, self_target, d2, base);
  const __m128d dist = Distance ? _mm_mul_pd(_mm_set1_pd(W.distance), _mm_sqrt_pd(d2)) : _mm_setzero_pd();
  _mm_storeu_pd(seq, _mm_add_pd(dist, base));
#else
  const double *ty = tx + stride, *base_out = ty + stride, *base_in = base_out + stride;
  for (int j = 0; j < 2; ++j) {
    const double dx = tx[j] - p.x, dy = ty[j] - p.y;
    const double r2 = dx * dx + dy * dy;
    const bool self_in = Committed ? self_target == first + j : r2 < W.count_radius2;
    seq[j] = (Distance ? W.distance * std::sqrt(r2) : 0.0) + (self_in ? base_in[j] : base_out[j]);
  }
#endif
}

// Seq_n of the target at place k of the grid's cell order, as seq_pair's
// lane computes it (the same operations, the same bits).
template <bool Committed, bool Distance>
inline double seq_at(const SeqWeights& W, const target_index::Grid& g, int k, Vec2 p, int own_place) {
  const std::size_t stride = static_cast<std::size_t>(g.stride);
  const double dx = g.copy[k] - p.x, dy = g.copy[stride + k] - p.y;
  const double r2 = dx * dx + dy * dy;
  const bool self_in = Committed ? k == own_place : r2 < W.count_radius2;
  return (Distance ? W.distance * std::sqrt(r2) : 0.0) + g.copy[(self_in ? 3 : 2) * stride + k];
}

// Which of the targets at places k and k + 1 may have a Seq not above
// `best` (bits 0 and 1), without a root: a target whose base exceeds best
// cannot (a distance term is never negative, and rounding is monotonic);
// of the others, one farther than (best - base) / a cannot, tested on the
// squares with margins (1e-12 of |best| on the difference, 1e-9 on
// inv_a = 1 / a) far above the few roundings of Seq, so that none that
// may win is left out. The margins only let a few more be computed.
template <bool Committed, bool Distance>
inline int may_win(const SeqWeights& W, const target_index::Grid& g, int k, Vec2 p, int own_place, double best, double inv_a) {
  const std::size_t stride = static_cast<std::size_t>(g.stride);
  const double* tx = g.copy + k;
  const double slack = 1e-12 * std::abs(best) + 1e-300;
#if defined(__SSE2__)
  __m128d d2, base;
  pair_terms<Committed>(W, tx, stride, k, p, own_place, d2, base);
  const __m128d B = _mm_set1_pd(best);
  __m128d ok = _mm_cmple_pd(base, B);
  if constexpr (Distance) {
    const __m128d q = _mm_mul_pd(_mm_add_pd(_mm_sub_pd(B, base), _mm_set1_pd(slack)), _mm_set1_pd(inv_a));
    ok = _mm_and_pd(ok, _mm_cmple_pd(d2, _mm_mul_pd(q, q)));
  }
  return _mm_movemask_pd(ok);
#else
  const double *ty = tx + stride, *base_out = ty + stride, *base_in = base_out + stride;
  int may = 0;
  for (int j = 0; j < 2; ++j) {
    const double dx = tx[j] - p.x, dy = ty[j] - p.y;
    const double r2 = dx * dx + dy * dy;
    const bool self_in = Committed ? own_place == k + j : r2 < W.count_radius2;
    const double base = self_in ? base_in[j] : base_out[j];
    bool ok = base <= best;
    if (Distance) {
      const double q = (best - base + slack) * inv_a;
      ok = ok && r2 <= q * q;
    }
    may |= static_cast<int>(ok) << j;
  }
  return may;
#endif
}

// The Seq decision in the command: Seq (Eqs. 9, 10) for every target, the
// smallest kept (lowest id on ties). The padding's infinite positions and
// bases never win.
template <bool Committed, bool Distance>
SeqChoice scan_targets(const SeqWeights& W, const Observation& obs, int own, int stride) {
  SeqChoice c;
  const int nt = static_cast<int>(obs.targets.size());
  if (nt == 0) return c;
  const double* values = obs.step_values.data();
  double seq[target_block];
  for (int first = 0; first < nt; first += target_block) {
    seq_pair<Committed, Distance>(W, values, stride, first, obs.position, own, seq);
    if (first == 0) {
      c.best = 0;
      c.best_seq = seq[0];
    }
    for (int j = 0; j < target_block; ++j) {
      const int better = -static_cast<int>(seq[j] < c.best_seq);
      c.best ^= (c.best ^ (first + j)) & better;
      c.best_seq = seq[j] < c.best_seq ? seq[j] : c.best_seq;
    }
    const int mine = own - first;
    if (mine >= 0 && mine < target_block) c.current_seq = seq[mine];
  }
  return c;
}

// The same choice from the targets' grid (many targets): the own target
// first, then the cells ring by ring around the agent, each skipped when
// the lower bound of its Seq (its box's distance, its smallest base)
// exceeds the best so far, and the search ended when no farther ring can
// win. Every Seq offered is computed as the scan computes it (seq_pair,
// lane by lane the same bits), and ties go to the lowest index, so the
// choice is the scan's. Needs W.distance >= 0. The bounds need not hold
// for the own target (offered first): so with committed counting every
// other target's base is the one without the agent, and with radius
// counting so is that of every target farther than the count radius.
template <bool Committed, bool Distance>
SeqChoice seek_targets(const SeqWeights& W, const Observation& obs, int own, int stride, const target_index::Grid& g) {
  SeqChoice c;
  const double* values = obs.step_values.data();
  const Vec2 p = obs.position;
  double seq[target_block];
  // (Without branches: whether an offer wins does not repeat from one
  // agent to the next. No index yet: the largest int.)
  constexpr int none = std::numeric_limits<int>::max();
  int best = none;
  double& best_seq = c.best_seq;
  auto offer = [&](int index, double s) {
    const bool wins = s < best_seq || (s == best_seq && index < best);
    best = wins ? index : best;
    best_seq = std::min(best_seq, s);  // (s when it wins, else the best)
  };
  if (own >= 0) {
    seq_pair<Committed, Distance>(W, values, stride, own - (own & 1), p, own, seq);
    c.current_seq = seq[own & 1];
    offer(own, c.current_seq);
  }
  const int own_place = own >= 0 ? static_cast<int>(g.place[own]) : -1;
  // (1 / a, a little larger: see may_win.)
  const double inv_a = Distance ? 1.0 / W.distance * (1.0 + 1e-9) : 0.0;
  auto visit = [&](int cell) {
    const int b = g.first(cell), e = g.last(cell);
    if (b == e) return;
    const double gap2 = g.gap2(cell, p);
    const bool beyond = Committed || gap2 >= W.count_radius2;  // (every target but the own one without the agent)
    const double dist = Distance ? W.distance * std::sqrt(gap2) : 0.0;
    if (dist + (beyond ? g.cell_key(cell) : g.cell_keys(cell)) > c.best_seq) return;
    // (The cell's targets by their base without the agent: beyond the
    // count radius, the first whose bound does not win ends the cell.
    // Two at a time, Seq only for those that may win.)
    const double* base_out = g.copy + 2 * static_cast<std::size_t>(g.stride);
    for (int k = b; k < e; k += target_block) {
      if (beyond && dist + base_out[k] > c.best_seq) break;
      const int may = may_win<Committed, Distance>(W, g, k, p, own_place, c.best_seq, inv_a);
      if (may == 0) continue;
      if (may & 1) offer(g.index(k), seq_at<Committed, Distance>(W, g, k, p, own_place));
      // (The second lane may be the next cell's first target, exact too:
      // offered; not the padding past the last.)
      if ((may & 2) && k + 1 < g.targets) offer(g.index(k + 1), seq_at<Committed, Distance>(W, g, k + 1, p, own_place));
    }
  };
  const int cx = g.column(p.x), cy = g.row(p.y);
  for (int r = 0;; ++r) {
    const double gap = g.ring_gap(p, cx, cy, r);
    if (!(gap < std::numeric_limits<double>::infinity())) break;
    const double key = Committed || gap * gap > W.count_radius2 ? g.key_min : g.keys_min;
    if ((Distance ? W.distance * gap : 0.0) + key > c.best_seq) break;
    g.ring(cx, cy, r, visit);
  }
  c.best = best == none ? -1 : best;
  return c;
}

// The same choice from the run grid (many targets, a > 0, an own target):
// the own target's Seq U first; then every target of the runs of the disc
// around the agent that holds all whose Seq may not exceed U (a target
// farther than the count radius takes its base without the agent, at least
// the smallest such base, g.key_min, so none farther than (U - key_min) / a,
// with margins far above Seq's few roundings, can; a large disc is shrunk
// with the smallest base of grid g's cells near the agent, below; with
// radius counting the disc is at least the count radius), each Seq
// computed as seq_pair's lane computes it, four at a time without a
// branch, the smallest kept (lowest index on ties), so the choice is the
// scan's. False (nothing chosen) when the square around the disc holds
// more than `most` targets on average (the grid's search then), or without
// an own target.
template <bool Committed>
bool disc_targets(const SeqWeights& W, const Observation& obs, int own, int stride, const target_index::RunGrid& rg,
                  const target_index::Grid& g, double most, SeqChoice& c) {
  if (own < 0) return false;
  const Vec2 p = obs.position;
  double seq[target_block];
  seq_pair<Committed, true>(W, obs.step_values.data(), stride, own - (own & 1), p, own, seq);
  const double U = seq[own & 1];
  const double slack = 1e-12 * (std::abs(U) + std::abs(g.key_min)) + 1e-300;
  const double inv_a1 = 1.0 / W.distance * (1.0 + 1e-9);
  double R = (U - g.key_min + slack) * inv_a1;
  const double per_cell = static_cast<double>(obs.targets.size()) / (static_cast<double>(rg.nx) * rg.ny);
  auto square = [&](double r) {                  // (about how many targets the runs of radius r hold)
    const double side = 2.0 * r * rg.inv + 2.0;  // (cells a side)
    return side * side * per_cell;
  };
  // A large disc shrunk by the bases near the agent, twice: every target
  // in it takes at least the smallest base of the grid's cells that its
  // square meets, so none farther than (U - that base) / a can beat U.
  // (Below about 48 targets the cells cost more than they save: measured.)
  for (int pass = 0; pass < 2 && square(R) > 48.0; ++pass) {
    const double r = std::max(0.0, (U - g.square_key(p, R) + slack) * inv_a1);
    if (!(r < R)) break;
    R = r;
  }
  if (!Committed) R = std::max(R, std::sqrt(W.count_radius2) * (1.0 + 1e-9));
  if (!(square(R) <= most)) return false;
  c.current_seq = U;
#if defined(__GNUC__)
  // Four lanes (one register where the clone has AVX, two otherwise): per
  // lane the best Seq and its index (exact integers as doubles).
  using v4 = double __attribute__((vector_size(32)));
  using m4 = long long __attribute__((vector_size(32)));
  // (No function takes or returns a vector: the clones' ABIs differ.)
#define ENTRAP_LOAD4(v, at) std::memcpy(&(v), (at), sizeof(v))
  const double inf = std::numeric_limits<double>::infinity();
  v4 bs = {inf, inf, inf, inf}, bi = bs;
  const v4 px = {p.x, p.x, p.x, p.x}, py = {p.y, p.y, p.y, p.y};
  const double dist_w = W.distance, c2 = W.count_radius2, me = own;
  const v4 a = {dist_w, dist_w, dist_w, dist_w}, cr2 = {c2, c2, c2, c2}, self = {me, me, me, me};
  const v4 lane = {0.0, 1.0, 2.0, 3.0};
  const double *base_out = rg.copy, *base_in = rg.copy + rg.stride;
  rg.runs(p, R, [&](int b, int e) {
    // (Four whatever the run's length, lanes past its end masked, so that
    // the loop's exit repeats from row to row; more when longer. The
    // arrays are padded by four.)
    const double last = e;
    const v4 end = {last, last, last, last};
    int q = b;
    do {
      v4 x, y, idx, b_in, b_out;
      ENTRAP_LOAD4(x, rg.x + q);
      ENTRAP_LOAD4(y, rg.y + q);
      ENTRAP_LOAD4(idx, rg.index + q);
      ENTRAP_LOAD4(b_in, base_in + q);
      ENTRAP_LOAD4(b_out, base_out + q);
      const v4 dx = x - px, dy = y - py;
      const v4 d2 = dx * dx + dy * dy;
      const m4 in = Committed ? idx == self : d2 < cr2;
      const v4 base = in ? b_in : b_out;
      v4 root;
      for (int j = 0; j < 4; ++j) root[j] = std::sqrt(d2[j]);
      const v4 sq = a * root + base;
      const double first = q;
      const v4 at = v4{first, first, first, first} + lane;
      const m4 wins = (at < end) & ((sq < bs) | ((sq == bs) & (idx < bi)));
      bs = wins ? sq : bs;
      bi = wins ? idx : bi;
      q += 4;
    } while (q < e);
  });
  double ls[4], li[4];
  for (int j = 0; j < 4; ++j) {
    ls[j] = bs[j];
    li[j] = bi[j];
  }
  constexpr int lanes_kept = 4;
#undef ENTRAP_LOAD4
#else
  double ls[1] = {std::numeric_limits<double>::infinity()}, li[1] = {ls[0]};
  const double *base_out = rg.copy, *base_in = rg.copy + rg.stride;
  rg.runs(p, R, [&](int b, int e) {
    for (int q = b; q < e; ++q) {
      const double dx = rg.x[q] - p.x, dy = rg.y[q] - p.y;
      const double d2 = dx * dx + dy * dy;
      const bool in = Committed ? rg.index[q] == own : d2 < W.count_radius2;
      const double s = W.distance * std::sqrt(d2) + (in ? base_in[q] : base_out[q]);
      if (s < ls[0] || (s == ls[0] && rg.index[q] < li[0])) {
        ls[0] = s;
        li[0] = rg.index[q];
      }
    }
  });
  constexpr int lanes_kept = 1;
#endif
  // The lanes and the own target, smallest Seq, then lowest index.
  double best_seq = U, best = own;
  for (int j = 0; j < lanes_kept; ++j)
    if (ls[j] < best_seq || (ls[j] == best_seq && li[j] < best)) {
      best_seq = ls[j];
      best = li[j];
    }
  c.best_seq = best_seq;
  c.best = static_cast<int>(best);
  return true;
}

// The index of the agent's own target in its targets' span (-1: none, or
// a target it does not know now).
inline int own_index(const Observation& obs) {
  const int t = obs.target;
  if (t < 0) return -1;
  if (t < static_cast<int>(obs.targets.size()) && obs.targets[t].id == t) return t;
  for (size_t i = 0; i < obs.targets.size(); ++i)
    if (obs.targets[i].id == t) return static_cast<int>(i);
  return -1;
}

}  // namespace entrap::agent_detail
