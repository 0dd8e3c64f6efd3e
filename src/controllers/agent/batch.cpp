// AGENT's command: the batch of agents through each stage together (the
// Seq decision, the approaches, the reaches, the sums of the terms, the
// clip), and the same along shortest paths (geodesic navigation).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "controllers/agent/equations.hpp"
#include "controllers/agent/network.hpp"
#include "controllers/agent/seq.hpp"
#include "entrap/navigation.hpp"
#include "entrap/scene.hpp"

namespace entrap {

using namespace agent_detail;

void AgentController::geodesic_choice(const NavigationGraph& g, const SeqWeights& W, const NetworkPlan* network,
                                      std::span<const int> network_need, std::span<const int> need, const Observation& obs, int& chosen,
                                      Vec2& approach, Vec2& toward) const {
  const AgentParams& P = params_;
  const Scene& scene = *obs.scene;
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
  // The share rule's target, or not reconsidering this step
  // (decision.redecide): the way to that target, while there is one.
  bool keep = false;
  const int shared = share_choice(P, need, obs, own);
  const int kept = shared >= 0 ? shared : !reconsiders(P, obs, own) ? own : -1;
  if (kept >= 0) {
    best = way_to(kept);
    keep = std::isfinite(best.length);
  }
  for (int t = 0; t < nt && !keep; ++t) {
    const NavigationGraph::Way w = way_to(t);
    // A target it cannot reach is never chosen.
    if (!std::isfinite(w.length)) continue;
    // Seq_n with r_itn the path length; the agent counts itself as the
    // step's count does (by its straight distance).
    const double r2 = norm2(obs.targets[t].position - obs.position);
    const bool self = W.committed ? own == t : r2 < W.count_radius2;
    const double seq = network ? network_score_of(P, *network, obs, own, t, w.length, network_need, corner_bound_)
                               : (W.distance != 0.0 ? W.distance * w.length : 0.0) + values[(self ? 3 : 2) * stride + t];
    const int before = c.best;
    c.offer(t, seq, own);
    if (c.best != before) best = w;
  }
  chosen = keep ? kept : settle(P, need, obs, own, c);
  approach = {};
  if (chosen < 0) return;
  if (!keep && chosen != c.best) best = way_to(chosen);  // kept by the hysteresis
  // Eq. 2 toward the way's first point, at the speed of the whole path's
  // length: the straight approach when the target is in sight.
  const Vec2 aim = best.direct ? best.waypoint : obs.position + unit_or(best.waypoint - obs.position, Vec2{1, 0}) * best.length;
  toward = best.waypoint;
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

namespace {

// What every stage of the batch reads: the parameters and the curves and
// reaches computed from them once (AgentController's members).
struct BatchTerms {
  const AgentParams& P;
  const SeqWeights& W;
  const BrakingCurve& approach_curve;
  const BrakingCurve& wall_curve;
  const BrakingCurve& obstacle_curve;
  double wall_range, obstacle_range;  // m
  int corner_bound;
  double disc_most;                      // target_index::disc_most(), read once a batch
  const NetworkPlan* network = nullptr;  // decision.model mlp
  std::span<const int> network_need;     // its deficit factor's needs
};

// Agents a batch takes through its stages together.
constexpr int chunk = 16;

// The network's choice (decision.model mlp): every target's score, the
// lowest kept (lowest index on ties), as scan_targets keeps Seq. With one
// relu hidden layer and the step's prefixes, up to four blocks
// of network_lanes targets at a time (network_block); the lowest score
// kept without a branch, the lowest index on ties, as SeqChoice::offer
// does. Otherwise target after target (network_score_of).
inline SeqChoice network_scan(const BatchTerms& T, const Observation& o, int own) {
  SeqChoice c;
  const NetworkPlan& N = *T.network;
  const int nt = static_cast<int>(o.targets.size());
  const std::size_t at = network_offset(nt, T.corner_bound);
  if (!N.single_relu || o.step_values.size() < at + network_prefix_size(T.P, nt)) {
    for (int t = 0; t < nt; ++t)
      c.offer(t, network_score_of(T.P, N, o, own, t, norm(o.targets[t].position - o.position), T.network_need, T.corner_bound), own);
    return c;
  }
  const std::size_t stride = network_stride(nt);
  const double* rows = o.step_values.data() + at;
  constexpr int most = 4 * network_lanes;
  double r2[most], score[most];
  for (int t0 = 0; t0 < nt; t0 += most) {
    const int lanes = std::min(most, nt - t0);
    switch ((lanes + network_lanes - 1) / network_lanes) {
      case 1:
        network_block<1>(T.P, N, rows, stride, t0, o.position, own, r2, score);
        break;
      case 2:
        network_block<2>(T.P, N, rows, stride, t0, o.position, own, r2, score);
        break;
      case 3:
        network_block<3>(T.P, N, rows, stride, t0, o.position, own, r2, score);
        break;
      default:
        network_block<4>(T.P, N, rows, stride, t0, o.position, own, r2, score);
        break;
    }
    if (own >= t0 && own < t0 + lanes) c.current_seq = score[own - t0];
    for (int k = 0; k < lanes; ++k) {
      const bool better = c.best < 0 || score[k] < c.best_seq;
      c.best_seq = better ? score[k] : c.best_seq;
      c.best = better ? t0 + k : c.best;
    }
  }
  return c;
}

// Eqs. 9, 10: the Seq decision of each agent of the chunk, as an index into
// its targets' span (-1: none). (The own target's index is its id when
// every target is known, as in the paper.)
inline void decide_all(const BatchTerms& T, std::span<const int> need, const Observation* obs, int count, int* chosen) {
  const SeqWeights& W = T.W;
  for (int i = 0; i < count; ++i) {
    const int nt = static_cast<int>(obs[i].targets.size());
    const int stride = padded_targets(nt);
    const int own = own_index(obs[i]);
    // The share rule's answer, or not reconsidering this step: the search is skipped.
    if (const int shared = share_choice(T.P, need, obs[i], own); shared >= 0) {
      chosen[i] = shared;
      continue;
    }
    if (!reconsiders(T.P, obs[i], own)) {
      chosen[i] = own;
      continue;
    }
    SeqChoice choice;
    if (T.network) {
      choice = network_scan(T, obs[i], own);
      chosen[i] = settle(T.P, need, obs[i], own, choice);
      continue;
    }
    const target_index::Grid grid = grid_of(obs[i], T.corner_bound);
    const target_index::RunGrid runs = grid && W.distance > 0.0 ? run_grid_of(obs[i], T.corner_bound) : target_index::RunGrid{};
    if (runs && (W.committed ? disc_targets<true>(W, obs[i], own, stride, runs, grid, T.disc_most, choice)
                             : disc_targets<false>(W, obs[i], own, stride, runs, grid, T.disc_most, choice))) {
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
    chosen[i] = settle(T.P, need, obs[i], own, choice);
  }
}

// Eq. 2: the approaches to the chosen targets of agents [i0, count); two
// agents per register where there are lanes (both with a target, neither
// on it).
inline void approach_all(const BatchTerms& T, const Observation* obs, int i0, int count, const int* chosen, Vec2* approach) {
  const AgentParams& P = T.P;
#if defined(__SSE2__)
  for (; i0 + 1 < count; i0 += 2) {
    if (chosen[i0] < 0 || chosen[i0 + 1] < 0) break;
    const Vec2 t0 = obs[i0].targets[chosen[i0]].position, t1 = obs[i0 + 1].targets[chosen[i0 + 1]].position;
    const __m128d dx = _mm_sub_pd(_mm_set_pd(t1.x, t0.x), _mm_set_pd(obs[i0 + 1].position.x, obs[i0].position.x));
    const __m128d dy = _mm_sub_pd(_mm_set_pd(t1.y, t0.y), _mm_set_pd(obs[i0 + 1].position.y, obs[i0].position.y));
    const __m128d r = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)));
    if (_mm_movemask_pd(_mm_cmpgt_pd(r, _mm_setzero_pd())) != 3) break;
    // The braking curve D(r - R_entrap) of Eq. 1, both of its parts.
    const BrakingCurve& D = T.approach_curve;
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
    approach[i] = approach_with(P, T.approach_curve, obs[i].position, obs[i].targets[chosen[i]].position, obs[i].id);
    if (P.clip_approach) approach[i] = clip_norm(approach[i], P.v_limit);
  }
}

// How far walls and obstacles act on an agent (m). An obstacle acts only
// within r_wall + braking_distance(|v_i| + v_shill) (|v_i - v_d| cannot
// exceed that speed): farther ones are skipped exactly. far2: a squared
// reach with a margin, for a rootless first test. Walls likewise, from the
// agent's actual speed (a differential robot with wheel noise can exceed
// v_limit, for which wall_range is made).
struct Reach {
  double obstacle, far2, wall;
};
inline Reach reach_of(const BatchTerms& T, const Observation& o) {
  const AgentParams& P = T.P;
  const double speed = norm(o.velocity);
  Reach r;
  r.obstacle =
      P.wall_form == WallForm::literal ? T.obstacle_range : P.obstacle.r_wall + T.obstacle_curve.distance(speed + P.obstacle.v_shill);
  r.far2 = r.obstacle * r.obstacle * (1.0 + 1e-9);
  r.wall =
      P.wall_form == WallForm::literal || speed <= P.v_limit ? T.wall_range : P.wall.r_wall + T.wall_curve.distance(speed + P.wall.v_shill);
  return r;
}

// Eq. 5: the agents' repulsion, two neighbours per register where there
// are lanes (neither on the agent's own point), added one after the other.
inline void add_agent_repulsion(const AgentParams& P, const Observation& o, Vec2& v) {
  const Vec2 p = o.position;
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
}

// The queue rule (AgentParams::queue): Eq. 5 from the neighbours that are
// ahead of the agent (ties: lower ids), one after the other in the
// neighbours' order: nearer its target `t` for one bound there too, nearer
// `way`, the first point of its way, for one bound elsewhere.
inline void add_queue_repulsion(const AgentParams& P, const Observation& o, int target, Vec2 t, Vec2 way, Vec2& v) {
  const Vec2 p = o.position;
  const double own = norm2(t - p), own_way = norm2(way - p);
  for (const NeighbourView& n : o.neighbours) {
    // (A neighbour bound for the same target queues by the distance to it;
    // one bound elsewhere by the distance to the way's next point, which
    // both share in a passage.)
    const bool same = n.target == target;
    const double theirs = norm2((same ? t : way) - n.position), mine = same ? own : own_way;
    if (theirs > mine || (theirs == mine && n.id > o.id)) continue;  // behind in the queue
    add_term(v, repel_agent(P, p, n.position, o.id, n.id));
  }
}

// Eq. 4 for every target closer than r_trep, in id order.
inline void add_target_repulsion(const BatchTerms& T, const Observation& o, Vec2& v) {
  const AgentParams& P = T.P;
  const Vec2 p = o.position;
  const double r_trep2 = P.r_trep * P.r_trep;
  const int stride = padded_targets(o.targets.size());
  const double* tx = o.step_values.data();
  if (const target_index::RunGrid grid = run_grid_of(o, T.corner_bound)) {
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
}

// Eq. 6: the virtual agents of the walls and the obstacles within reach
// (none in the braking form: brake_all limits the command instead).
inline void add_virtual_agents(const BatchTerms& T, const Observation& o, const Reach& reach, Vec2& v) {
  const AgentParams& P = T.P;
  if (P.wall_form == WallForm::braking) return;
  const Vec2 p = o.position;
  const Arena& arena = o.scene->arena;
  if (std::min({p.x, arena.width - p.x, p.y, arena.height - p.y}) < reach.wall)
    for (const BoundaryPoint& b : arena.wall_points(p))
      if (b.distance < reach.wall) add_term(v, virtual_term_with(P.wall, T.wall_curve, P.wall_form, b, o.velocity));
  o.scene->for_each_obstacle_within(p, reach.obstacle, [&](const Obstacle& ob) {
    // Far boxes first without a root (the margin keeps the test exact).
    if (ob.box.distance2(p) > reach.far2 || ob.box.distance(p) >= reach.obstacle) return;
    const BoundaryPoint b = closest_boundary_point(ob, p);
    if (b.distance < reach.obstacle) add_term(v, virtual_term_with(P.obstacle, T.obstacle_curve, P.wall_form, b, o.velocity));
  });
}

// Eq. 8: clip the speed, keep the direction (two agents per register
// where there are lanes).
inline void clip_all(const AgentParams& P, Command* out, int count) {
  int i = 0;
#if defined(__SSE2__)
  const __m128d limit = _mm_set1_pd(P.v_limit);
  for (; i + 1 < count; i += 2) {
    __m128d x, y;
    lanes::split(_mm_loadu_pd(&out[i].velocity.x), _mm_loadu_pd(&out[i + 1].velocity.x), x, y);
    lanes::clip_norm(x, y, limit);
    _mm_storeu_pd(&out[i].velocity.x, lanes::first_of(x, y));
    _mm_storeu_pd(&out[i + 1].velocity.x, lanes::second_of(x, y));
  }
#endif
  for (; i < count; ++i) out[i].velocity = clip_norm(out[i].velocity, P.v_limit);
}

// A wall's or an obstacle's point near an agent (gather_boundaries).
struct Boundary {
  BoundaryPoint point;
  bool wall;
};

// The boundary points within the reach of the walls' and the obstacles'
// terms (wall_range, obstacle_range) of the agent of `o`, appended to
// `near`: the four walls' feet, each circle's closest point and, for a
// polygon, the closest point of every edge that faces the agent (in a
// concave corner both walls count, not only the nearer one). What the
// braking form limits and the queue rule looks for.
inline void gather_boundaries(const BatchTerms& T, const Observation& o, std::vector<Boundary>& near) {
  const Vec2 p = o.position;
  const Arena& arena = o.scene->arena;
  if (std::min({p.x, arena.width - p.x, p.y, arena.height - p.y}) < T.wall_range)
    for (const BoundaryPoint& b : arena.wall_points(p))
      if (b.distance < T.wall_range) near.push_back({b, true});
  const double far2 = T.obstacle_range * T.obstacle_range * (1.0 + 1e-9);
  o.scene->for_each_obstacle_within(p, T.obstacle_range, [&](const Obstacle& ob) {
    if (ob.box.distance2(p) > far2 || ob.box.distance(p) >= T.obstacle_range) return;
    const auto* poly = std::get_if<Polygon>(&ob.shape);
    if (!poly) {
      const BoundaryPoint b = closest_boundary_point(ob, p);
      if (b.distance < T.obstacle_range) near.push_back({b, false});
      return;
    }
    const auto& vs = poly->vertices;
    for (size_t k = 0, n = vs.size(); k < n; ++k) {
      const Vec2 a = vs[k], b = vs[(k + 1) % n];
      if (cross(b - a, p - a) > 0.0) continue;  // behind the edge's line (counter-clockwise: outside is to the right)
      const Vec2 q = closest_point_on_segment(a, b, p);
      const double d = norm(p - q);
      if (d < T.obstacle_range && d > 0.0) near.push_back({BoundaryPoint{q, (p - q) / d, d}, false});
    }
  });
}

// The braking form for one agent of velocity `v0` (m/step) near the
// boundary points `near`: the command's speed toward each cut to the
// braking curve of its gap (walls first, then the obstacles in id order),
// in passes until none cuts (at most four: a cut toward one side of a
// passage can add speed toward the other). For a holonomic agent the
// command is then kept within the velocity change that a_max allows (as
// the agent model will clip it) and cut again, up to eight times, so that
// the model's clip does not undo the braking (alternating projections onto
// the a_max disc, the v_limit disc and the half-planes).
inline Vec2 brake(const BatchTerms& T, const Observation& o, std::span<const Boundary> near, Vec2 command) {
  const AgentParams& P = T.P;
  auto cut = [&](Vec2 v) {
    for (int pass = 0; pass < 4; ++pass) {
      const Vec2 before = v;
      for (const Boundary& b : near)
        v = b.wall ? brake_with(P.wall, T.wall_curve, b.point, P.body_radius, v)
                   : brake_with(P.obstacle, T.obstacle_curve, b.point, P.body_radius, v);
      if (v == before) break;
    }
    return v;
  };
  Vec2 v = cut(command);
  const AgentModel& model = o.scene->agent;
  if (model.kind == AgentKind::holonomic)
    for (int k = 0; k < 8 && norm2(v - o.velocity) > model.a_max * model.a_max; ++k) v = cut(model.accelerate(o.velocity, v));
  return v;
}

}  // namespace

ENTRAP_BATCH_ATTRIBUTES void AgentController::batch_commands(std::span<const Observation> batch, std::span<Command> out) const {
  const SeqWeights W = seq_weights(params_);
  // (The network's plan, once a batch: it points into params_.)
  const bool networked = params_.model == DecisionModel::mlp;
  const NetworkPlan plan = networked ? plan_network(params_) : NetworkPlan{};
  // (The scene's needs: the share rule's, and a network's deficit factor's.)
  const std::span<const int> needs = batch.empty() ? std::span<const int>{} : agent_share_needs(*batch[0].scene);
  const std::span<const int> need = params_.share ? needs : std::span<const int>{};
  const std::span<const int> network_need = networked ? needs : std::span<const int>{};
  const BatchTerms T{params_,
                     W,
                     approach_curve_,
                     wall_curve_,
                     obstacle_curve_,
                     wall_range_,
                     obstacle_range_,
                     corner_bound_,
                     target_index::disc_most().load(std::memory_order_relaxed),
                     networked ? &plan : nullptr,
                     network_need};
  // Queues form only on the way: beyond the ring and the repulsion's reach from the target.
  const double queue_from = params_.R_entrap + params_.r_arep, queue_from2 = queue_from * queue_from;
  const bool braking = params_.wall_form == WallForm::braking, gather = braking || params_.queue;
  thread_local std::vector<Boundary> near;  // the chunk's boundaries, agent after agent (kept between calls)
  std::size_t from[chunk + 1] = {};
  Vec2 approach[chunk];
  Reach reach[chunk];
  int chosen[chunk];
  // Where each agent's queue runs to: the first point of its way (its
  // target, or with geodesic navigation the next corner of its path), so
  // that agents bound for different targets through one passage queue in
  // one order (docs/reference/agent.md, "Queues").
  Vec2 toward[chunk];
  for (size_t first = 0; first < batch.size(); first += chunk) {
    const int count = static_cast<int>(std::min<size_t>(chunk, batch.size() - first));
    const Observation* obs = batch.data() + first;
    // Eqs. 9, 10 and 2: the decisions and the approaches, along the
    // shortest paths with geodesic navigation.
    // (The graph looked up once a chunk: every agent of a batch is in one scene.)
    // (Without obstacles every target is in sight: geodesic is direct, the same bits, at direct's cost.)
    const NavigationGraph* graph =
        params_.navigation == Navigation::geodesic && !obs[0].scene->obstacles.empty() ? agent_navigation(*obs[0].scene) : nullptr;
    const bool geodesic = graph != nullptr;
    if (geodesic) {
      for (int i = 0; i < count; ++i) geodesic_choice(*graph, W, T.network, network_need, need, obs[i], chosen[i], approach[i], toward[i]);
    } else {
      decide_all(T, need, obs, count, chosen);
      approach_all(T, obs, 0, count, chosen, approach);
      for (int i = 0; i < count; ++i)
        if (chosen[i] >= 0) toward[i] = obs[i].targets[chosen[i]].position;
    }
    for (int i = 0; i < count; ++i) reach[i] = reach_of(T, obs[i]);
    // The boundaries near each agent, once, for the braking form and the queues.
    if (gather) {
      near.clear();
      for (int i = 0; i < count; ++i) {
        from[i] = near.size();
        gather_boundaries(T, obs[i], near);
      }
      from[count] = near.size();
    }
    auto near_of = [&](int i) { return std::span<const Boundary>(near.data() + from[i], from[i + 1] - from[i]); };
    // The sums, in the order of the paper's equations.
    for (int i = 0; i < count; ++i) {
      const Observation& o = obs[i];
      Vec2 v{};
      const auto at_obstacle = [&] {
        const auto b = near_of(i);
        return std::any_of(b.begin(), b.end(), [](const Boundary& x) { return !x.wall; });
      };
      if (params_.queue && chosen[i] >= 0 && !o.neighbours.empty() && norm2(o.targets[chosen[i]].position - o.position) > queue_from2 &&
          at_obstacle())
        add_queue_repulsion(params_, o, o.targets[chosen[i]].id, o.targets[chosen[i]].position, toward[i], v);  // Eq. 5, queued
      else
        add_agent_repulsion(params_, o, v);   // Eq. 5
      add_target_repulsion(T, o, v);          // Eq. 4
      add_term(v, approach[i]);               // Eq. 2
      add_virtual_agents(T, o, reach[i], v);  // Eq. 6
      out[first + i].velocity = v;
      out[first + i].target = chosen[i] < 0 ? -1 : o.targets[chosen[i]].id;
    }
    clip_all(params_, out.data() + first, count);  // Eq. 8
    if (braking)
      for (int i = 0; i < count; ++i)
        if (from[i + 1] > from[i]) out[first + i].velocity = brake(T, obs[i], near_of(i), out[first + i].velocity);
  }
}

}  // namespace entrap
