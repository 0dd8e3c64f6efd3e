#include "entrap/grn.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "entrap/params.hpp"
#include "entrap/scene.hpp"
#include "internal/target_index.hpp"

namespace entrap {

namespace {

// phi(r) = r^2 ln r^2 as a function of r2 = r^2 (0 at the centre).
inline double tps(double r2) { return r2 > 0.0 ? r2 * std::log(r2) : 0.0; }
// d phi / d(r2) * 2, so that grad phi(|u - c|) = tps_slope(r2) * (u - c).
inline double tps_slope(double r2) { return r2 > 0.0 ? 2.0 * (std::log(r2) + 1.0) : 0.0; }

// Solves A x = b in place by Gaussian elimination with partial pivoting;
// false when A is singular. A is n x n, row major.
bool solve(std::vector<double>& A, std::vector<double>& b, int n) {
  for (int col = 0; col < n; ++col) {
    int piv = col;
    for (int r = col + 1; r < n; ++r)
      if (std::abs(A[r * n + col]) > std::abs(A[piv * n + col])) piv = r;
    if (std::abs(A[piv * n + col]) < 1e-12) return false;
    if (piv != col) {
      for (int j = 0; j < n; ++j) std::swap(A[col * n + j], A[piv * n + j]);
      std::swap(b[col], b[piv]);
    }
    for (int r = col + 1; r < n; ++r) {
      const double f = A[r * n + col] / A[col * n + col];
      if (f == 0.0) continue;
      for (int j = col; j < n; ++j) A[r * n + j] -= f * A[col * n + j];
      b[r] -= f * b[col];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double s = b[r];
    for (int j = r + 1; j < n; ++j) s -= A[r * n + j] * b[j];
    b[r] = s / A[r * n + r];
  }
  return true;
}

}  // namespace

bool ImplicitFunction::fit(const std::vector<FeaturePoint>& points) {
  centres_.clear();
  weights_.clear();
  const int n = static_cast<int>(points.size());
  if (n == 0) return false;
  // Shift to the centroid and scale to unit size, for conditioning.
  Vec2 o{};
  for (const auto& q : points) o += q.c;
  o = o / n;
  double sc = 0.0;
  for (const auto& q : points) sc = std::max(sc, norm(q.c - o));
  origin_ = o;
  scale_ = sc > 0.0 ? sc : 1.0;
  std::vector<Vec2> u(n);
  for (int i = 0; i < n; ++i) u[i] = (points[i].c - o) / scale_;
  const int m = n + 3;
  std::vector<double> A(static_cast<size_t>(m) * m, 0.0), rhs(m, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) A[i * m + j] = tps(norm2(u[i] - u[j]));
    const double row[3] = {1.0, u[i].x, u[i].y};
    for (int j = 0; j < 3; ++j) {
      A[i * m + n + j] = row[j];
      A[(n + j) * m + i] = row[j];
    }
    rhs[i] = points[i].h;
  }
  if (!solve(A, rhs, m)) return false;
  centres_ = std::move(u);
  weights_.assign(rhs.begin(), rhs.begin() + n);
  for (int j = 0; j < 3; ++j) a_[j] = rhs[n + j];
  return true;
}

void ImplicitFunction::write(std::span<double> out) const {
  const size_t n = centres_.size();
  out[0] = static_cast<double>(n);
  out[1] = origin_.x;
  out[2] = origin_.y;
  out[3] = scale_;
  for (int j = 0; j < 3; ++j) out[4 + j] = a_[j];
  for (size_t i = 0; i < n; ++i) {
    out[7 + 3 * i] = centres_[i].x;
    out[8 + 3 * i] = centres_[i].y;
    out[9 + 3 * i] = weights_[i];
  }
}

double ImplicitFunction::value_and_gradient(std::span<const double> f, Vec2 x, Vec2& gradient) {
  const size_t n = static_cast<size_t>(f[0]);
  const double scale = f[3];
  const Vec2 u = (x - Vec2{f[1], f[2]}) / scale;
  double s = f[4] + f[5] * u.x + f[6] * u.y;
  Vec2 g{f[5], f[6]};
  for (size_t i = 0; i < n; ++i) {
    const Vec2 d = u - Vec2{f[7 + 3 * i], f[8 + 3 * i]};
    const double r2 = norm2(d);
    const double w = f[9 + 3 * i];
    s += w * tps(r2);
    g += d * (w * tps_slope(r2));
  }
  gradient = g / scale;  // per metre
  return s;
}

double ImplicitFunction::value_and_gradient(Vec2 x, Vec2& gradient) const {
  std::vector<double> f(size_for(centres_.size()));
  write(f);
  return value_and_gradient(f, x, gradient);
}

double ImplicitFunction::value(Vec2 x) const {
  Vec2 g;
  return value_and_gradient(x, g);
}

namespace {

// Targets linked into groups: a minimum spanning forest over the pairs closer
// than group_distance (Kruskal, ties by index, so it is deterministic).
std::vector<std::pair<int, int>> group_links(const GrnParams& P, std::span<const TargetView> targets) {
  const int nt = static_cast<int>(targets.size());
  std::vector<std::tuple<double, int, int>> pairs;
  for (int i = 0; i < nt; ++i)
    for (int j = i + 1; j < nt; ++j) {
      const double d = norm(targets[i].position - targets[j].position);
      if (d < P.group_distance) pairs.emplace_back(d, i, j);
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::vector<std::pair<int, int>> links;
  for (const auto& [d, i, j] : pairs)
    if (root(i) != root(j)) {
      parent[root(i)] = root(j);
      links.emplace_back(i, j);
    }
  return links;
}

// Distance from p to segment [a, b].
double segment_distance(Vec2 a, Vec2 b, Vec2 p) { return norm(p - closest_point_on_segment(a, b, p)); }

}  // namespace

std::vector<FeaturePoint> grn_feature_points(const GrnParams& P, const Scene& scene, std::span<const TargetView> targets) {
  const double R = P.R_entrap;
  const auto links = group_links(P, targets);
  std::vector<FeaturePoint> pts;
  auto add = [&](Vec2 c, double h) {
    for (const auto& q : pts)
      if (norm2(q.c - c) < 1e-6) return;  // a repeated point would make the system singular
    pts.push_back({c, h});
  };
  // Inside a group's capsules (discs of radius R swept along its links; every
  // linked target is an end of a link, so its disc is covered too), not
  // counting the link (own_a, own_b) itself.
  auto in_capsules = [&](Vec2 q, int own_a, int own_b) {
    for (const auto& [i, j] : links) {
      if ((i == own_a && j == own_b) || (i == own_b && j == own_a)) continue;
      if (segment_distance(targets[i].position, targets[j].position, q) < R * (1 - 1e-9)) return true;
    }
    return false;
  };
  // A boundary point must lie in free space with some room.
  auto usable = [&](Vec2 q) { return scene.has_clearance(q, 1.0); };
  for (const TargetView& t : targets) add(t.position, 1.0);
  // Boundary points (h = 0) on each target's circle, except inside its group.
  for (const TargetView& t : targets)
    for (int k = 0; k < P.n_boundary; ++k) {
      const double th = 2.0 * std::numbers::pi * k / P.n_boundary;
      const Vec2 q = t.position + Vec2{std::cos(th), std::sin(th)} * R;
      if (!in_capsules(q, t.id, t.id) && usable(q)) add(q, 0.0);
    }
  // Outer points (h = outer_h) anchor the function below zero around the
  // pattern, except inside another target's outer circle.
  const double outer = P.outer_radius * R;
  for (const TargetView& t : targets)
    for (int k = 0; k < P.n_outer; ++k) {
      const double th = 2.0 * std::numbers::pi * (k + 0.5) / P.n_outer;
      const Vec2 q = t.position + Vec2{std::cos(th), std::sin(th)} * outer;
      bool covered = false;
      for (const TargetView& u : targets)
        if (u.id != t.id && norm(q - u.position) < outer) covered = true;
      if (!covered && scene.arena.contains(q)) add(q, P.outer_h);
    }
  // Grouped targets: the capsule's straight sides (h = 0), its middle (h = 1),
  // and shape points beyond its sides (h = shape_h).
  const double spacing = 2.0 * std::numbers::pi * R / std::max(1, P.n_boundary);
  for (const auto& [i, j] : links) {
    const Vec2 a = targets[i].position, b = targets[j].position;
    const double len = norm(b - a);
    const Vec2 dir = (b - a) / len, perp{-dir.y, dir.x};
    const int pieces = std::max(1, static_cast<int>(std::ceil(len / spacing)));
    for (int k = 1; k < pieces; ++k)
      for (const double side : {1.0, -1.0}) {
        const Vec2 q = a + dir * (len * k / pieces) + perp * (side * R);
        if (!in_capsules(q, i, j) && usable(q)) add(q, 0.0);
      }
    add(a + dir * (0.5 * len), 1.0);
    for (const double side : {1.0, -1.0}) {
      const Vec2 q = a + dir * (0.5 * len) + perp * (side * (R + P.shape_offset));
      if (scene.arena.contains(q) && !in_capsules(q, i, j)) add(q, P.shape_h);
    }
  }
  // Walls and obstacles near a target pull the function down there, so the
  // curve bends away from them (closest points first, at most max_obstacle_points).
  for (const TargetView& t : targets) {
    std::vector<BoundaryPoint> near;
    for (const BoundaryPoint& w : scene.arena.wall_points(t.position))
      if (w.distance < R + P.obstacle_margin) near.push_back(w);
    for (const Obstacle& o : scene.obstacles) {
      if (o.box.distance(t.position) >= R + P.obstacle_margin) continue;
      const BoundaryPoint bp = closest_boundary_point(o, t.position);
      if (bp.distance < R + P.obstacle_margin) near.push_back(bp);
    }
    std::stable_sort(near.begin(), near.end(), [](const auto& x, const auto& y) { return x.distance < y.distance; });
    for (size_t k = 0; k < near.size() && static_cast<int>(k) < P.max_obstacle_points; ++k) add(near[k].point, P.obstacle_h);
  }
  return pts;
}

namespace {

// Doubles of the pattern's implicit function for `targets` targets.
std::size_t pattern_size(const GrnParams& P, int targets) {
  // An upper bound on the feature points: per target its own point, boundary
  // and obstacle points; per link (at most targets - 1) its sides, middle and
  // shape points.
  const double spacing = 2.0 * std::numbers::pi * P.R_entrap / std::max(1, P.n_boundary);
  const int per_link = 2 * (static_cast<int>(std::ceil(P.group_distance / spacing)) + 1) + 3;
  const int points = targets * (1 + P.n_boundary + P.n_outer + P.max_obstacle_points) + std::max(0, targets - 1) * per_link;
  return ImplicitFunction::size_for(static_cast<size_t>(points));
}

// The targets' grid after the pattern (many targets: internal/target_index.hpp),
// for the nearest target; none when the values have no room for one.
target_index::Grid grid_of(const GrnParams& P, const Observation& obs) {
  const int nt = static_cast<int>(obs.targets.size());
  const std::size_t at = pattern_size(P, nt);
  if (obs.step_values.size() <= at) return {};
  return target_index::view(obs.step_values.data() + at, nt, 0);
}

}  // namespace

std::size_t GrnController::step_values_size(int targets) const {
  return pattern_size(params_, targets) + target_index::size(targets, 0, 0);
}

void GrnController::prepare_step(const Scene& scene, std::span<const TargetView> targets, std::span<double> values) const {
  std::fill(values.begin(), values.end(), 0.0);
  ImplicitFunction f;
  const int nt = static_cast<int>(targets.size());
  const std::size_t at = pattern_size(params_, nt);
  if (!targets.empty() && f.fit(grn_feature_points(params_, scene, targets))) f.write(values.first(at));
  target_index::build(
      nt, 0, 0, [&](int i) { return targets[i].position; }, [](int, int) { return 0.0; }, [](int, int) { return 0.0; }, values.subspan(at));
}

Command GrnController::command(const Observation& obs, std::span<double> next_memory) const {
  const GrnParams& P = params_;
  const Vec2 p = obs.position;
  // z = grad(s^2) = 2 s grad s, scaled and clipped per component.
  Vec2 z{};
  int nearest = -1;  // index into obs.targets (the lowest of equally near ones)
  double best = 0.0;
  if (const target_index::Grid g = grid_of(P, obs)) {
    // Many targets: the grid's cells ring by ring, each skipped when its
    // box is farther than the nearest so far (the same squared distances
    // as the scan below, so the same choice).
    auto visit = [&](int cell) {
      if (g.last(cell) == g.first(cell) || (nearest >= 0 && g.gap2(cell, p) > best)) return;
      for (int k = g.first(cell); k < g.last(cell); ++k) {
        const int i = g.index(k);
        const double d2 = norm2(obs.targets[i].position - p);
        if (nearest < 0 || d2 < best || (d2 == best && i < nearest)) {
          nearest = i;
          best = d2;
        }
      }
    };
    const int cx = g.column(p.x), cy = g.row(p.y);
    for (int r = 0;; ++r) {
      const double gap = g.ring_gap(p, cx, cy, r);
      if (!(gap < std::numeric_limits<double>::infinity()) || (nearest >= 0 && gap * gap > best)) break;
      g.ring(cx, cy, r, visit);
    }
  } else {
    for (size_t i = 0; i < obs.targets.size(); ++i) {
      const double d2 = norm2(obs.targets[i].position - p);
      if (nearest < 0 || d2 < best) {
        nearest = static_cast<int>(i);
        best = d2;
      }
    }
  }
  const double far = P.outer_radius * P.R_entrap;
  if (nearest >= 0 && best > far * far) {
    // Far field: descend toward the nearest target's curve.
    const Vec2 away = unit_or(p - obs.targets[nearest].position, Vec2{1, 0});
    z = away * P.z_clip;
  } else if (!obs.step_values.empty() && obs.step_values[0] > 0) {
    Vec2 g;
    const double s = ImplicitFunction::value_and_gradient(obs.step_values, p, g);
    z = g * (2.0 * s * P.z_gain);
    z = {std::clamp(z.x, -P.z_clip, P.z_clip), std::clamp(z.y, -P.z_clip, P.z_clip)};
  }
  // Dn: unit vectors away from neighbours closer than d_n.
  Vec2 dn{};
  for (const NeighbourView& nb : obs.neighbours) {
    const Vec2 d = p - nb.position;
    const double r = norm(d);
    if (r < P.d_n) dn += r > 0.0 ? d / r : Vec2{obs.id < nb.id ? 1.0 : -1.0, 0.0};
  }
  // O: unit vectors away from walls and obstacles closer than d_obs.
  Vec2 o{};
  for (const BoundaryPoint& b : obs.scene->arena.wall_points(p))
    if (b.distance < P.d_obs) o += b.outward;
  obs.scene->for_each_obstacle_near(p, [&](const Obstacle& ob) {
    if (ob.box.distance(p) >= P.d_obs) return;
    const BoundaryPoint b = closest_boundary_point(ob, p);
    if (b.distance < P.d_obs) o += b.outward;
  });
  // dP/dt = -c P + k z + b Dn + d O, integrated exactly over dt (the input is
  // held for the step); dx/dt = -a z + m P.
  const Vec2 P0{obs.memory[0], obs.memory[1]};
  const Vec2 input = z * P.k + dn * P.b + o * P.d;
  const double decay = std::exp(-P.c * P.dt);
  const Vec2 P1 = P0 * decay + input * ((1.0 - decay) / P.c);
  next_memory[0] = P1.x;
  next_memory[1] = P1.y;
  const Vec2 xdot = z * -P.a + P1 * P.m;
  Vec2 v;
  if (P.constant_speed) {
    // Heading from the GRN, speed fixed; with no heading, keep the current one.
    v = unit_or(xdot, unit_or(obs.velocity, Vec2{0, 0})) * P.speed;
  } else {
    v = clip_norm(xdot * P.velocity_gain, P.v_limit);
  }
  // The GRN assigns no target; report the nearest one (for the trace and the indicators).
  return {v, nearest < 0 ? -1 : obs.targets[nearest].id};
}

GrnParams read_grn_params(ParamReader& r, double v_limit) {
  GrnParams P;
  P.v_limit = v_limit;
  ParamReader pat = r.child("pattern");
  P.R_entrap = pat.number("R_entrap", P.R_entrap, Range::positive());
  P.n_boundary = static_cast<int>(pat.integer("n_boundary", P.n_boundary, 4, 256));
  P.group_distance = pat.number("group_distance", P.group_distance, Range::non_negative());
  P.shape_h = pat.number("shape_h", P.shape_h, Range::any());
  P.shape_offset = pat.number("shape_offset", P.shape_offset, Range::non_negative());
  P.obstacle_h = pat.number("obstacle_h", P.obstacle_h, Range::any());
  P.obstacle_margin = pat.number("obstacle_margin", P.obstacle_margin, Range::non_negative());
  P.max_obstacle_points = static_cast<int>(pat.integer("max_obstacle_points", P.max_obstacle_points, 0, 64));
  P.outer_radius = pat.number("outer_radius", P.outer_radius, {1.0, 100.0, true, false});
  P.outer_h = pat.number("outer_h", P.outer_h, Range::any());
  P.n_outer = static_cast<int>(pat.integer("n_outer", P.n_outer, 0, 256));
  pat.finish();
  ParamReader dyn = r.child("dynamics");
  P.a = dyn.number("a", P.a, Range::non_negative());
  P.m = dyn.number("m", P.m, Range::non_negative());
  P.c = dyn.number("c", P.c, Range::positive());
  P.k = dyn.number("k", P.k, Range::any());
  P.b = dyn.number("b", P.b, Range::non_negative());
  P.d = dyn.number("d", P.d, Range::non_negative());
  P.dt = dyn.number("dt", P.dt, Range::positive());
  P.z_gain = dyn.number("z_gain", P.z_gain, Range::positive());
  P.z_clip = dyn.number("z_clip", P.z_clip, Range::positive());
  P.d_n = dyn.number("d_n", P.d_n, Range::non_negative());
  P.d_obs = dyn.number("d_obs", P.d_obs, Range::non_negative());
  dyn.finish();
  P.constant_speed = r.choice("speed_mode", "constant", {"constant", "variable"}) == "constant";
  P.speed = r.number("speed", P.speed, Range::positive());
  if (P.constant_speed && P.speed > v_limit) r.fail("speed", "must not exceed agents.v_limit (" + std::to_string(v_limit) + " m/step)");
  P.velocity_gain = r.number("velocity_gain", P.velocity_gain, Range::positive());
  r.finish();
  return P;
}

std::unique_ptr<Controller> make_grn_controller(ParamReader& r, const Scene& scene) {
  return std::make_unique<GrnController>(read_grn_params(r, scene.agent.v_limit));
}

}  // namespace entrap
