#include "entrap/agent.hpp"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "entrap/navigation.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"
#include "internal/lanes.hpp"
#include "internal/target_index.hpp"

namespace entrap {

namespace {

constexpr double golden_angle = 2.399963229728653;

// A fixed direction for a degenerate pair (same point), from ids alone.
[[gnu::cold]] Vec2 tie_direction(int a, int b) {
  const double angle = golden_angle * static_cast<double>(a * 7919 + b);
  return {std::cos(angle), std::sin(angle)};
}

// Adds a term unless it is zero, so that skipping an inactive term and
// adding it give the same bits (no -0 + 0 differences).
inline void add_term(Vec2& sum, Vec2 term) {
  if (term.x != 0.0 || term.y != 0.0) sum += term;
}

}  // namespace

double braking_curve(double r, double a, double p) { return BrakingCurve(a, p)(r); }

double braking_distance(double v, double a, double p) { return BrakingCurve(a, p).distance(v); }

namespace {

// Eq. 2 with the braking curve's constants at hand.
inline Vec2 approach_with(const AgentParams& P, const BrakingCurve& D, Vec2 pos, Vec2 target, int agent_id) {
  const Vec2 d = target - pos;
  const double r = norm(d);
  const Vec2 dir = r > 0.0 ? d / r : tie_direction(agent_id, -1);
  return dir * (P.v_f + P.C_t * D(r - P.R_entrap));
}

// Eq. 6 with the braking curve's constants at hand.
inline Vec2 virtual_term_with(const VirtualAgentParams& V, const BrakingCurve& curve, WallForm form, const BoundaryPoint& b, Vec2 v) {
  // The virtual agent moves away from the boundary at v_shill.
  const Vec2 v_d = b.outward * V.v_shill;
  const Vec2 diff = v_d - v;
  const double v_id = norm(diff);
  const Vec2 u = v_id > 0.0 ? diff / v_id : b.outward;
  if (form == WallForm::literal) {
    if (b.distance >= V.r_wall) return {};
    return u * (V.C * v_id);  // D(r_id - r_wall) is 0 here
  }
  const double D = curve(b.distance - V.r_wall);
  if (v_id <= D) return {};
  return u * (V.C * (v_id - D));
}

}  // namespace

Vec2 target_approach(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id) {
  return approach_with(P, BrakingCurve(P.a_t, P.p_t), pos, target, agent_id);
}

namespace {

// Eqs. 5 and 4, inlined into the batch's loops (a call there would save
// and restore every vector register around it).
[[gnu::always_inline]] inline Vec2 repel_agent(const AgentParams& P, Vec2 pi, Vec2 pj, int i, int j) {
  const Vec2 d = pi - pj;
  const double r = norm(d);
  if (r >= P.r_arep) return {};
  Vec2 dir;
  if (r > 0.0) {
    dir = d / r;
  } else {
    // Same point: the lower id goes one way, the higher the other.
    const Vec2 t = tie_direction(std::min(i, j), std::max(i, j));
    dir = i < j ? t : -t;
  }
  return dir * (P.p_arep * (P.r_arep - r));
}

[[gnu::always_inline]] inline Vec2 repel_target(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id) {
  const Vec2 d = pos - target;
  const double r = norm(d);
  if (r >= P.r_trep) return {};
  const Vec2 dir = r > 0.0 ? d / r : tie_direction(agent_id, -2);
  return dir * (P.p_trep * (P.r_trep - r));
}

}  // namespace

Vec2 agent_repulsion(const AgentParams& P, Vec2 pi, Vec2 pj, int i, int j) { return repel_agent(P, pi, pj, i, j); }

Vec2 target_repulsion(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id) { return repel_target(P, pos, target, agent_id); }

Vec2 virtual_agent_term(const VirtualAgentParams& V, WallForm form, const BoundaryPoint& b, Vec2 v) {
  return virtual_term_with(V, BrakingCurve(V.a, V.p), form, b, v);
}

double virtual_agent_range(const VirtualAgentParams& V, WallForm form, double v_limit) {
  if (form == WallForm::literal) return V.r_wall;
  // |v_i - v_d| <= v_limit + v_shill; past the distance where D reaches it, nothing acts.
  return V.r_wall + braking_distance(v_limit + V.v_shill, V.a, V.p);
}

namespace {

double factor_distance(const AgentParams&, const Observation& obs, const TargetView& t) { return norm(t.position - obs.position); }

double factor_priority(const AgentParams&, const Observation&, const TargetView& t) { return -t.priority; }

}  // namespace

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

SeqWeights seq_weights(const AgentParams& P) {
  return {P.w_distance, P.w_count, P.w_priority, P.count_radius * P.count_radius, P.count_mode == CountMode::committed};
}

namespace {

double factor_count(const AgentParams& P, const Observation& obs, const TargetView& t) {
  const SeqWeights W = seq_weights(P);
  return seq_count(W, t) - (seq_counts_self(W, obs.target, t, norm2(t.position - obs.position)) ? 1 : 0);
}

double seq_one(const AgentParams& P, const Observation& obs, const TargetView& t) {
  return seq_value(seq_weights(P), obs.target, t, norm2(t.position - obs.position));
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
  int decide(const AgentParams& P, int current) const {
    if (P.hysteresis > 0.0 && current >= 0 && best != current && best_seq > current_seq - P.hysteresis) return current;
    return best;
  }
};

}  // namespace

const std::vector<SeqFactor>& seq_factors() {
  static const std::vector<SeqFactor> factors = {{"distance", factor_distance}, {"count", factor_count}, {"priority", factor_priority}};
  return factors;
}

void seq_values(const AgentParams& P, const Observation& obs, std::span<double> out) {
  for (size_t n = 0; n < obs.targets.size(); ++n) out[n] = seq_one(P, obs, obs.targets[n]);
}

int seq_decision(const AgentParams& P, const Observation& obs) {
  SeqChoice c;
  for (const TargetView& t : obs.targets) c.offer(t.id, seq_one(P, obs, t), obs.target);
  return c.decide(P, obs.target);
}

AgentController::AgentController(AgentParams params, int corner_bound)
    : params_(params),
      weights_(seq_weights(params)),
      approach_curve_(params.a_t, params.p_t),
      wall_curve_(params.wall.a, params.wall.p),
      obstacle_curve_(params.obstacle.a, params.obstacle.p),
      wall_range_(virtual_agent_range(params.wall, params.wall_form, params.v_limit)),
      obstacle_range_(virtual_agent_range(params.obstacle, params.wall_form, params.v_limit)) {
  corner_bound_ = params.navigation == Navigation::geodesic ? std::max(0, corner_bound) : 0;
}

// Targets are processed in pairs (one pair per vector register); the step
// values' arrays are padded to a whole pair.
constexpr int target_block = 2;

namespace {

int padded_targets(std::size_t targets) { return static_cast<int>((targets + target_block - 1) / target_block * target_block); }

}  // namespace

// Geodesic navigation adds, per target, its field: the path length from the
// target to each corner of the navigation graph (corner_bound_ each).
// Then, with many targets, the targets' grid (internal/target_index.hpp)
// with the first four arrays copied in its cell order.
namespace {
std::size_t index_offset(int targets, int corner_bound) {
  return 4 * static_cast<std::size_t>(padded_targets(targets)) + static_cast<std::size_t>(targets) * corner_bound;
}
// The grid's copies of the four arrays, one block longer than the
// arrays: a cell's last target may be the first of a pair whose second
// lane lies past the last target (read, never offered).
int copy_stride(int targets) { return padded_targets(targets) + target_block; }
// The grid of an observation's step values (none when they have no room for one).
inline target_index::Grid grid_of(const Observation& o, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  if (nt < target_index::threshold().load(std::memory_order_relaxed)) return {};
  const std::size_t at = index_offset(nt, corner_bound);
  if (o.step_values.size() <= at) return {};
  return target_index::view(o.step_values.data() + at, nt, copy_stride(nt));
}
// The run grid (Eq. 4's targets within r_trep) after the targets' grid.
std::size_t run_offset(int targets, int corner_bound) {
  return index_offset(targets, corner_bound) + target_index::size(targets, 4, copy_stride(targets));
}
inline target_index::RunGrid run_grid_of(const Observation& o, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  if (nt < target_index::threshold().load(std::memory_order_relaxed)) return {};
  const std::size_t at = run_offset(nt, corner_bound);
  if (o.step_values.size() < at + target_index::run_size(nt, 2)) return {};
  return target_index::run_view(o.step_values.data() + at, nt, 2);
}
}  // namespace

std::size_t AgentController::step_values_size(int targets) const {
  return run_offset(targets, corner_bound_) + target_index::run_size(targets, 2);
}

// The step values: four arrays indexed like the targets' span (by target
// id when every target is known), each padded to a whole
// block with infinities: x, y, Seq's base without the agent, and with it
// counted.
void AgentController::prepare_step(const Scene& scene, std::span<const TargetView> targets, std::span<double> values) const {
  const size_t stride = static_cast<size_t>(padded_targets(targets.size()));
  // (Infinity in the arrays' padding and the fields; the arrays' targets
  // and the grids are written whole below, so they are not filled first.)
  const int nt = static_cast<int>(targets.size());
  const double inf = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < 4; ++j) std::fill(values.begin() + j * stride + targets.size(), values.begin() + (j + 1) * stride, inf);
  std::fill(values.begin() + 4 * stride, values.begin() + std::min(values.size(), index_offset(nt, corner_bound_)), inf);
  for (size_t i = 0; i < targets.size(); ++i) {
    const TargetView& t = targets[i];
    const double n = seq_count(weights_, t);
    values[i] = t.position.x;
    values[stride + i] = t.position.y;
    values[2 * stride + i] = seq_base(weights_, n, t.priority);
    values[3 * stride + i] = seq_base(weights_, n - 1, t.priority);
  }
  if (params_.navigation == Navigation::geodesic && scene.navigation) {
    const NavigationGraph& g = *scene.navigation;
    // (A controller made in code must be given the scene's bound.)
    if (g.size() > corner_bound_)
      throw std::invalid_argument("AgentController: geodesic navigation needs corner_bound >= " + std::to_string(g.size()) +
                                  " for this scene (navigation_corner_bound(scene)), got " + std::to_string(corner_bound_));
    for (size_t i = 0; i < targets.size(); ++i)
      g.target_field(scene, targets[i].position, values.subspan(4 * stride + i * corner_bound_, g.size()));
  }
  // The grid: each cell keeps the smallest base without the agent and the
  // smallest of both.
  const double* v = values.data();
  target_index::build(
      nt, 4, copy_stride(nt), [&](int i) { return targets[i].position; },
      [&](int i, int j) { return v[(2 + j) * stride + i]; }, [&](int j, int i) { return v[j * stride + i]; },
      values.subspan(index_offset(nt, corner_bound_), target_index::size(nt, 4, copy_stride(nt))));
  // The run grid, for Eq. 4 and the Seq decision's disc (with the two bases).
  target_index::run_build(
      nt, params_.r_trep, [&](int i) { return targets[i].position; }, 2, [&](int j, int i) { return v[(2 + j) * stride + i]; },
      values.subspan(run_offset(nt, corner_bound_)));
}

namespace {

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
  auto square = [&](double r) {  // (about how many targets the runs of radius r hold)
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

}  // namespace

void AgentController::geodesic_choice(const Observation& obs, int& chosen, Vec2& approach) const {
  const AgentParams& P = params_;
  const SeqWeights& W = weights_;
  const Scene& scene = *obs.scene;
  const NavigationGraph& g = *scene.navigation;
  const int nt = static_cast<int>(obs.targets.size());
  const int stride = padded_targets(obs.targets.size());
  const double* values = obs.step_values.data();
  const int own = own_index(obs);
  thread_local std::vector<char> visible;
  bool looked = false;  // the corners visible from the agent, found once it needs them
  auto way_to = [&](int t) {
    const Vec2 tp = obs.targets[t].position;
    if (scene.segment_clear(obs.position, tp)) return NavigationGraph::Way{norm(tp - obs.position), tp, true};
    if (!looked) g.visible_from(scene, obs.position, visible);
    looked = true;
    return g.via_corners(obs.position, std::span<const double>(values + 4 * stride + static_cast<size_t>(t) * corner_bound_, g.size()),
                         visible);
  };
  SeqChoice c;
  NavigationGraph::Way best;
  for (int t = 0; t < nt; ++t) {
    const NavigationGraph::Way w = way_to(t);
    // A target it cannot reach is never chosen.
    if (!std::isfinite(w.length)) continue;
    // Seq_n with r_itn the path length; the agent counts itself as the
    // step's count does (by its straight distance).
    const double r2 = norm2(obs.targets[t].position - obs.position);
    const bool self = W.committed ? own == t : r2 < W.count_radius2;
    const double seq = (W.distance != 0.0 ? W.distance * w.length : 0.0) + values[(self ? 3 : 2) * stride + t];
    const int before = c.best;
    c.offer(t, seq, own);
    if (c.best != before) best = w;
  }
  chosen = c.decide(P, own);
  approach = {};
  if (chosen < 0) return;
  if (chosen != c.best) best = way_to(chosen);  // kept by the hysteresis
  // Eq. 2 toward the way's first point, at the speed of the whole path's
  // length: the straight approach when the target is in sight.
  const Vec2 aim = best.direct ? best.waypoint : obs.position + unit_or(best.waypoint - obs.position, Vec2{1, 0}) * best.length;
  approach = approach_with(P, approach_curve_, obs.position, aim, obs.id);
  if (P.clip_approach) approach = clip_norm(approach, P.v_limit);
}

Command AgentController::command(const Observation& obs, std::span<double> next_memory) const {
  Command c;
  commands(std::span<const Observation>(&obs, 1), next_memory, std::span<Command>(&c, 1));
  return c;
}

// The agents of a batch go through each stage together, so that the long
// chains of roots and divisions of one agent (the decision, the approach,
// the final clip) overlap those of the next. The terms of each agent are
// summed in the order of the paper's equations: neighbours (Eq. 5), targets'
// repulsion (Eq. 4), approach (Eq. 2), walls and obstacles (Eq. 6); then
// clipped (Eq. 8). Flattened: the per-term functions are inlined.
void AgentController::commands(std::span<const Observation> batch, std::span<double>, std::span<Command> out) const {
  batch_commands(batch, out);
}

// Compiled twice on x86-64 with GCC (the wider instruction set chosen at
// load time); the same correctly rounded operations either way.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(ENTRAP_NO_CLONES)
#define ENTRAP_BATCH_ATTRIBUTES [[gnu::flatten, gnu::target_clones("arch=x86-64-v3", "default")]]
#elif defined(__GNUC__)
#define ENTRAP_BATCH_ATTRIBUTES [[gnu::flatten]]
#else
#define ENTRAP_BATCH_ATTRIBUTES
#endif

ENTRAP_BATCH_ATTRIBUTES void AgentController::batch_commands(std::span<const Observation> batch, std::span<Command> out) const {
  const AgentParams& P = params_;
  const SeqWeights& W = weights_;
  const double r_trep2 = P.r_trep * P.r_trep;
  constexpr int chunk = 16;
  Vec2 approach[chunk];
  double reach[chunk], far2[chunk];
  int chosen[chunk];
  const double disc_most = target_index::disc_most().load(std::memory_order_relaxed);  // (read once a batch)
  for (size_t first = 0; first < batch.size(); first += chunk) {
    const int count = static_cast<int>(std::min<size_t>(chunk, batch.size() - first));
    const Observation* obs = batch.data() + first;
    // Eqs. 9, 10 and 2 along the shortest paths (geodesic navigation).
    const bool geodesic = params_.navigation == Navigation::geodesic && obs[0].scene->navigation;
    if (geodesic)
      for (int i = 0; i < count; ++i) geodesic_choice(obs[i], chosen[i], approach[i]);
    // Eqs. 9, 10: the Seq decisions.
    // (Indices into the targets' span; the own target's index is its id
    // when every target is known, as in the paper.)
    for (int i = 0; i < count && !geodesic; ++i) {
      const int nt = static_cast<int>(obs[i].targets.size());
      const int stride = padded_targets(nt);
      const int own = own_index(obs[i]);
      const target_index::Grid grid = grid_of(obs[i], corner_bound_);
      SeqChoice choice;
      const target_index::RunGrid runs = grid && W.distance > 0.0 ? run_grid_of(obs[i], corner_bound_) : target_index::RunGrid{};
      if (runs && (W.committed ? disc_targets<true>(W, obs[i], own, stride, runs, grid, disc_most, choice)
                               : disc_targets<false>(W, obs[i], own, stride, runs, grid, disc_most, choice))) {
        // (chosen from the disc)
      } else if (grid && W.distance >= 0.0)
        choice = W.committed ? (W.distance != 0.0 ? seek_targets<true, true>(W, obs[i], own, stride, grid)
                                                  : seek_targets<true, false>(W, obs[i], own, stride, grid))
                             : (W.distance != 0.0 ? seek_targets<false, true>(W, obs[i], own, stride, grid)
                                                  : seek_targets<false, false>(W, obs[i], own, stride, grid));
      else
        choice = W.committed ? (W.distance != 0.0 ? scan_targets<true, true>(W, obs[i], own, stride)
                                                  : scan_targets<true, false>(W, obs[i], own, stride))
                             : (W.distance != 0.0 ? scan_targets<false, true>(W, obs[i], own, stride)
                                                  : scan_targets<false, false>(W, obs[i], own, stride));
      chosen[i] = choice.decide(P, own);
    }
    // Eq. 2: the approaches to the chosen targets; two agents per register
    // where there are lanes (both with a target, neither on it).
    int i0 = geodesic ? count : 0;
#if defined(__SSE2__)
    for (; i0 + 1 < count; i0 += 2) {
      if (chosen[i0] < 0 || chosen[i0 + 1] < 0) break;
      const Vec2 t0 = obs[i0].targets[chosen[i0]].position, t1 = obs[i0 + 1].targets[chosen[i0 + 1]].position;
      const __m128d dx = _mm_sub_pd(_mm_set_pd(t1.x, t0.x), _mm_set_pd(obs[i0 + 1].position.x, obs[i0].position.x));
      const __m128d dy = _mm_sub_pd(_mm_set_pd(t1.y, t0.y), _mm_set_pd(obs[i0 + 1].position.y, obs[i0].position.y));
      const __m128d r = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)));
      if (_mm_movemask_pd(_mm_cmpgt_pd(r, _mm_setzero_pd())) != 3) break;
      // The braking curve D(r - R_entrap) of Eq. 1, both of its parts.
      const BrakingCurve& D = approach_curve_;
      const __m128d zero = _mm_setzero_pd();
      const __m128d e = _mm_sub_pd(r, _mm_set1_pd(P.R_entrap));
      const __m128d linear = _mm_mul_pd(e, _mm_set1_pd(D.p));
      const __m128d root = _mm_sqrt_pd(_mm_sub_pd(_mm_mul_pd(_mm_set1_pd(2.0 * D.a), e), _mm_set1_pd(D.offset)));
      const __m128d curve =
          lanes::select(_mm_cmple_pd(e, zero), zero, lanes::select(_mm_cmple_pd(linear, _mm_set1_pd(D.knee)), linear, root));
      const __m128d speed = _mm_add_pd(_mm_set1_pd(P.v_f), _mm_mul_pd(_mm_set1_pd(P.C_t), curve));
      __m128d x = _mm_mul_pd(_mm_div_pd(dx, r), speed), y = _mm_mul_pd(_mm_div_pd(dy, r), speed);
      if (P.clip_approach) lanes::clip_norm(x, y, _mm_set1_pd(P.v_limit));
      _mm_storeu_pd(&approach[i0].x, lanes::first_of(x, y));
      _mm_storeu_pd(&approach[i0 + 1].x, lanes::second_of(x, y));
    }
#endif
    for (int i = i0; i < count; ++i) {
      approach[i] = {};
      if (chosen[i] < 0) continue;
      approach[i] = approach_with(P, approach_curve_, obs[i].position, obs[i].targets[chosen[i]].position, obs[i].id);
      if (P.clip_approach) approach[i] = clip_norm(approach[i], P.v_limit);
    }
    // An obstacle acts only within r_wall + braking_distance(|v_i| + v_shill)
    // (|v_i - v_d| cannot exceed that speed): farther ones are skipped exactly.
    // far2: a squared reach with a margin, for a rootless first test.
    // Walls likewise, from the agent's actual speed (a differential robot
    // with wheel noise can exceed v_limit, for which wall_range_ is made).
    double wall_reach[chunk];
    for (int i = 0; i < count; ++i) {
      const double speed = norm(obs[i].velocity);
      reach[i] =
          P.wall_form == WallForm::literal ? obstacle_range_ : P.obstacle.r_wall + obstacle_curve_.distance(speed + P.obstacle.v_shill);
      far2[i] = reach[i] * reach[i] * (1.0 + 1e-9);
      wall_reach[i] = P.wall_form == WallForm::literal || speed <= P.v_limit ? wall_range_
                                                                             : P.wall.r_wall + wall_curve_.distance(speed + P.wall.v_shill);
    }
    // The sums.
    for (int i = 0; i < count; ++i) {
      const Observation& o = obs[i];
      const Vec2 p = o.position;
      Vec2 v{};
      // Eq. 5, two neighbours per register where there are lanes (neither
      // on the agent's own point), added one after the other.
      size_t j = 0;
      const size_t nn = o.neighbours.size();
#if defined(__SSE2__)
      const __m128d px = _mm_set1_pd(p.x), py = _mm_set1_pd(p.y), r_arep = _mm_set1_pd(P.r_arep);
      for (; j + 1 < nn; j += 2) {
        __m128d qx, qy;
        lanes::split(_mm_loadu_pd(&o.neighbours[j].position.x), _mm_loadu_pd(&o.neighbours[j + 1].position.x), qx, qy);
        const __m128d dx = _mm_sub_pd(px, qx), dy = _mm_sub_pd(py, qy);
        const __m128d r = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)));
        if (_mm_movemask_pd(_mm_cmpgt_pd(r, _mm_setzero_pd())) != 3) break;
        const __m128d near = _mm_cmplt_pd(r, r_arep);
        const __m128d f = _mm_mul_pd(_mm_set1_pd(P.p_arep), _mm_sub_pd(r_arep, r));
        const __m128d x = _mm_and_pd(near, _mm_mul_pd(_mm_div_pd(dx, r), f));
        const __m128d y = _mm_and_pd(near, _mm_mul_pd(_mm_div_pd(dy, r), f));
        double tx[2], ty[2];
        _mm_storeu_pd(tx, x);
        _mm_storeu_pd(ty, y);
        add_term(v, {tx[0], ty[0]});
        add_term(v, {tx[1], ty[1]});
      }
#endif
      for (; j < nn; ++j) add_term(v, repel_agent(P, p, o.neighbours[j].position, o.id, o.neighbours[j].id));
      // Eq. 4 for every target closer than r_trep, in id order.
      const int stride = padded_targets(o.targets.size());
      const double* tx = o.step_values.data();
      if (const target_index::RunGrid grid = run_grid_of(o, corner_bound_)) {
        // (Many targets: those of the run grid's runs around p, tested
        // without branches, then in id order, the same test and sum as
        // the scan below. Each kept as its index and place, on the stack
        // up to 256 tested; more, which takes targets closer together
        // than a body, gathered again into a vector.)
        constexpr int room = 256;
        std::int64_t few[room + 4];  // (a masked lane may write one past the last kept)
        std::vector<std::int64_t> many;
        auto gather = [&](std::int64_t* close, int limit) {
          int found = 0, tested = 0;
          grid.runs(p, P.r_trep, [&](int b, int e) {
            tested += e - b;
            if (tested > limit) return;
            // (Four at a time, lanes past the run's end masked: most runs
            // take one pass, so that the loop's exit repeats from agent
            // to agent. The arrays are padded by four.)
            int k = b;
            do {
              for (int q = k; q < k + 4; ++q) {
                const double dx = grid.x[q] - p.x, dy = grid.y[q] - p.y;
                close[found] = static_cast<std::int64_t>(grid.index[q]) << 32 | q;
                found += static_cast<int>(dx * dx + dy * dy < r_trep2) & static_cast<int>(q < e);
              }
              k += 4;
            } while (k < e);
          });
          return std::pair<int, int>{found, tested};
        };
        std::int64_t* close = few;
        auto [found, tested] = gather(few, room);
        if (tested > room) {
          many.resize(tested + 4);
          close = many.data();
          found = gather(close, tested).first;
        }
        if (found > 1) std::sort(close, close + found);  // (most agents have none or one)
        for (int u = 0; u < found; ++u) {
          const int k = static_cast<int>(close[u] & 0xffffffff);
          add_term(v, repel_target(P, p, {grid.x[k], grid.y[k]}, o.id));
        }
      } else if (r_trep2 > 0.0) {
        for (int t = 0; t < static_cast<int>(o.targets.size()); ++t) {
          const double dx = tx[t] - p.x, dy = tx[stride + t] - p.y;
          if (dx * dx + dy * dy < r_trep2) add_term(v, repel_target(P, p, o.targets[t].position, o.id));
        }
      }
      add_term(v, approach[i]);
      const Arena& arena = o.scene->arena;
      if (std::min({p.x, arena.width - p.x, p.y, arena.height - p.y}) < wall_reach[i])
        for (const BoundaryPoint& b : arena.wall_points(p))
          if (b.distance < wall_reach[i]) add_term(v, virtual_term_with(P.wall, wall_curve_, P.wall_form, b, o.velocity));
      o.scene->for_each_obstacle_within(p, reach[i], [&](const Obstacle& ob) {
        // Far boxes first without a root (the margin keeps the test exact).
        if (ob.box.distance2(p) > far2[i] || ob.box.distance(p) >= reach[i]) return;
        const BoundaryPoint b = closest_boundary_point(ob, p);
        if (b.distance < reach[i]) add_term(v, virtual_term_with(P.obstacle, obstacle_curve_, P.wall_form, b, o.velocity));
      });
      out[first + i].velocity = v;
      out[first + i].target = chosen[i] < 0 ? -1 : o.targets[chosen[i]].id;
    }
    // Eq. 8: clip the speed, keep the direction (two agents per register
    // where there are lanes).
    int i = 0;
#if defined(__SSE2__)
    const __m128d limit = _mm_set1_pd(P.v_limit);
    for (; i + 1 < count; i += 2) {
      __m128d x, y;
      lanes::split(_mm_loadu_pd(&out[first + i].velocity.x), _mm_loadu_pd(&out[first + i + 1].velocity.x), x, y);
      lanes::clip_norm(x, y, limit);
      _mm_storeu_pd(&out[first + i].velocity.x, lanes::first_of(x, y));
      _mm_storeu_pd(&out[first + i + 1].velocity.x, lanes::second_of(x, y));
    }
#endif
    for (; i < count; ++i) out[first + i].velocity = clip_norm(out[first + i].velocity, P.v_limit);
  }
}

namespace {

VirtualAgentParams read_virtual(ParamReader r, const VirtualAgentParams& d) {
  VirtualAgentParams v;
  v.r_wall = r.number("r_wall", d.r_wall, Range::non_negative());
  v.C = r.number("C_d", d.C, Range::non_negative());
  v.a = r.number("a_d", d.a, Range::positive());
  v.p = r.number("p_d", d.p, Range::positive());
  v.v_shill = r.number("v_shill", d.v_shill, Range::non_negative());
  r.finish();
  return v;
}

}  // namespace

AgentParams read_agent_params(ParamReader& r, double v_limit) {
  AgentParams P;
  P.v_limit = v_limit;
  P.v_f = r.number("v_f", P.v_f, Range::non_negative());
  P.C_t = r.number("C_t", P.C_t, Range::non_negative());
  P.a_t = r.number("a_t", P.a_t, Range::positive());
  P.p_t = r.number("p_t", P.p_t, Range::positive());
  P.R_entrap = r.number("R_entrap", P.R_entrap, Range::non_negative());
  P.clip_approach = r.boolean("clip_approach", P.clip_approach);
  P.r_arep = r.number("r_arep", P.r_arep, Range::non_negative());
  P.p_arep = r.number("p_arep", P.p_arep, Range::non_negative());
  P.r_trep = r.number("r_trep", P.r_trep, Range::non_negative());
  P.p_trep = r.number("p_trep", P.p_trep, Range::non_negative());
  P.wall_form = r.choice("wall_form", P.wall_form == WallForm::literal ? "literal" : "vasarhelyi", {"vasarhelyi", "literal"}) == "literal"
                    ? WallForm::literal
                    : WallForm::vasarhelyi;
  P.wall = read_virtual(r.child("wall"), P.wall);
  P.obstacle = read_virtual(r.child("obstacle"), P.wall);
  ParamReader d = r.child("decision");
  ParamReader w = d.child("weights");
  P.w_distance = w.number("distance", P.w_distance, Range::any());
  P.w_count = w.number("count", P.w_count, Range::any());
  P.w_priority = w.number("priority", P.w_priority, Range::any());
  w.finish();
  P.count_mode = d.choice("count_mode", P.count_mode == CountMode::radius ? "radius" : "committed", {"committed", "radius"}) == "radius"
                     ? CountMode::radius
                     : CountMode::committed;
  P.count_radius = d.number("count_radius", P.count_radius, Range::positive());
  P.hysteresis = d.number("hysteresis", P.hysteresis, Range::non_negative());
  d.finish();
  P.navigation = r.choice("navigation", "direct", {"direct", "geodesic"}) == "geodesic" ? Navigation::geodesic : Navigation::direct;
  if (P.navigation == Navigation::geodesic)
    // (> 0: with 0 the nodes sit on the corners, touch the obstacles and are dropped.)
    P.navigation_clearance = r.number("navigation_clearance", P.navigation_clearance, Range::positive());
  else if (r.has("navigation_clearance"))
    r.fail("navigation_clearance", "applies to navigation: geodesic only");
  r.finish();
  return P;
}

}  // namespace entrap
