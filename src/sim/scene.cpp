#include "entrap/scene.hpp"

#include <algorithm>
#include <cmath>

#include "entrap/controller.hpp"
#include "entrap/navigation.hpp"
#include "entrap/random.hpp"

namespace entrap {

BoundaryPoint closest_boundary_point(const Obstacle& o, Vec2 p) {
  return std::visit([&](const auto& s) { return closest_boundary_point(s, p); }, o.shape);
}

bool inside(const Obstacle& o, Vec2 p) {
  if (!o.box.contains(p)) return false;
  return std::visit([&](const auto& s) { return inside(s, p); }, o.shape);
}

std::optional<SegmentHit> first_contact(const Obstacle& o, Vec2 a, Vec2 b) {
  return std::visit([&](const auto& s) { return first_contact(s, a, b); }, o.shape);
}

std::optional<SegmentHit> first_contact(const Obstacle& o, Vec2 a, Vec2 b, double r) {
  return std::visit([&](const auto& s) { return first_contact(s, a, b, r); }, o.shape);
}

double segment_distance(const Obstacle& o, Vec2 a, Vec2 b) {
  return std::visit([&](const auto& s) { return segment_distance(s, a, b); }, o.shape);
}

bool segment_touches(const Obstacle& o, Vec2 a, Vec2 b) {
  if (!o.box.overlaps(segment_box(a, b))) return false;
  return std::visit([&](const auto& s) { return segment_touches(s, a, b); }, o.shape);
}

void ObstacleIndex::build(const Arena& arena, const std::vector<Obstacle>& obstacles, double reach) {
  reach_ = reach;
  count_ = obstacles.size();
  // Cells half as large as the reach (tighter lists), at most about 2^20 of them.
  double cell = std::isfinite(reach) ? std::max(0.5 * reach, 1e-3) : std::max(arena.width, arena.height);
  const double min_cell = std::sqrt(arena.width * arena.height / double(1 << 20));
  cell = std::max({cell, min_cell, 1e-3});
  inv_cell_ = 1.0 / cell;
  nx_ = std::max(1, static_cast<int>(std::ceil(arena.width * inv_cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(arena.height * inv_cell_)));
  auto cells_of = [&](const Obstacle& o, auto&& visit) {
    const double r = std::isfinite(reach) ? reach : 0.0;
    const bool all = !std::isfinite(reach);
    const int x0 = all ? 0 : std::clamp(static_cast<int>((o.box.lo.x - r) * inv_cell_), 0, nx_ - 1);
    const int x1 = all ? nx_ - 1 : std::clamp(static_cast<int>((o.box.hi.x + r) * inv_cell_), 0, nx_ - 1);
    const int y0 = all ? 0 : std::clamp(static_cast<int>((o.box.lo.y - r) * inv_cell_), 0, ny_ - 1);
    const int y1 = all ? ny_ - 1 : std::clamp(static_cast<int>((o.box.hi.y + r) * inv_cell_), 0, ny_ - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) visit(y * nx_ + x);
  };
  // Two passes (count, then fill) give each cell its ids in increasing order.
  start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (const Obstacle& o : obstacles) cells_of(o, [&](int c) { ++start_[c + 1]; });
  for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  ids_.resize(start_.back());
  std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t k = 0; k < obstacles.size(); ++k) cells_of(obstacles[k], [&](int c) { ids_[fill[c]++] = static_cast<std::int32_t>(k); });
}

void Scene::finalize() {
  target_motion.sigma_u = mantegna_sigma(target_motion.beta);
  // The index must answer the controller's, the placement's and the targets' queries.
  double reach = std::max(agent_placement.clearance, target_motion.clearance);
  if (controller) reach = std::max(reach, controller->obstacle_range());
  obstacle_index.build(arena, obstacles, reach);
  controller_data = controller ? controller->prepare_scene(*this) : nullptr;
}

bool Scene::segment_clear(Vec2 a, Vec2 b) const {
  if (!arena.contains(a) || !arena.contains(b)) return false;  // the arena is convex
  bool clear = true;
  for_each_obstacle_along(a, b, [&](const Obstacle& o) { clear = clear && !segment_touches(o, a, b); });
  return clear;
}

bool Scene::body_path_clear(Vec2 a, Vec2 b, double radius) const {
  if (radius == 0.0) return segment_clear(a, b);
  // The shrunk arena is convex too.
  auto in = [&](Vec2 p) { return p.x >= radius && p.x <= arena.width - radius && p.y >= radius && p.y <= arena.height - radius; };
  if (!in(a) || !in(b)) return false;
  Box seg = segment_box(a, b);
  seg.lo = seg.lo - Vec2{radius, radius};
  seg.hi = seg.hi + Vec2{radius, radius};
  bool clear = true;
  for_each_obstacle_along(
      a, b, [&](const Obstacle& o) { clear = clear && (!o.box.overlaps(seg) || segment_distance(o, a, b) >= radius); }, radius);
  return clear;
}

SweptMove Scene::sweep_with_contacts(Vec2 p, Vec2 q, double radius) const {
  SweptMove out{p, false, 0.0};
  Vec2 at = p, rest = q - p;
  for (int leg = 0; leg <= max_slides; ++leg) {
    if (!(norm2(rest) > 0.0)) break;
    // (The first leg ends at q itself, not at p + (q - p).)
    const Vec2 to = leg == 0 ? q : at + rest;
    // The first boundary on the way: a wall (the arena, from inside) ...
    SegmentHit hit;
    bool met = false;
    auto wall = [&](double from, double step, double bound, Vec2 normal) {
      const double t = (bound - from) / step;
      if (!met || t < hit.t) {
        hit = {std::max(t, 0.0), normal};
        met = true;
      }
    };
    // (the centre's walls: the arena shrunk by the radius) ...
    const double x0 = radius, x1 = arena.width - radius, y0 = radius, y1 = arena.height - radius;
    if (to.x < x0) wall(at.x, rest.x, x0, {1.0, 0.0});
    if (to.x > x1) wall(at.x, rest.x, x1, {-1.0, 0.0});
    if (to.y < y0) wall(at.y, rest.y, y0, {0.0, 1.0});
    if (to.y > y1) wall(at.y, rest.y, y1, {0.0, -1.0});
    // ... or an obstacle grown by the radius, whichever comes first (ties: the lower id).
    Box seg = segment_box(at, to);
    seg.lo = seg.lo - Vec2{radius, radius};
    seg.hi = seg.hi + Vec2{radius, radius};
    for_each_obstacle_along(
        at, to,
        [&](const Obstacle& o) {
          if (!o.box.overlaps(seg)) return;
          const std::optional<SegmentHit> h = first_contact(o, at, to, radius);
          if (h && (!met || h->t < hit.t)) {
            hit = *h;
            met = true;
          }
        },
        radius);
    if (!met) {
      // A free leg, checked exactly (a hair past a vertex is no gap) as
      // the chord from the move's start: a run records where the mover
      // was at each step, and a slide around a corner must not make that
      // straight line cut through the obstacle.
      if (body_path_clear(p, to, radius))
        at = to;
      else
        out.contact = true;
      break;
    }
    out.contact = true;
    // Stop contact_margin off the boundary, measured along its normal.
    const double len = norm(rest);
    const double into = -dot(rest, hit.normal);  // > 0: the move's speed into the boundary
    out.penetration = std::max(out.penetration, (1.0 - hit.t) * std::max(into, 0.0));
    const double back = into > 0.0 ? contact_margin * len / into : len;
    double t_stop = std::max(0.0, hit.t - back / len);
    Vec2 stop = at + rest * t_stop;
    // Rounding must not carry the mover onto the boundary (nor the chord
    // from the move's start through it): else it holds where it is.
    if (t_stop > 0.0 && !body_path_clear(p, stop, radius)) {
      t_stop = 0.0;
      stop = at;
    }
    // The rest of the move along the boundary's tangent.
    const Vec2 left = rest * (1.0 - t_stop);
    rest = left - hit.normal * dot(left, hit.normal);
    at = stop;
    if (leg == max_slides) break;
  }
  out.end = at;
  return out;
}

bool Scene::has_clearance(Vec2 p, double c) const {
  if (!(p.x >= c && p.x <= arena.width - c && p.y >= c && p.y <= arena.height - c)) return false;
  auto clear_of = [&](const Obstacle& o) { return o.box.distance(p) >= c || closest_boundary_point(o, p).distance >= c; };
  if (c <= obstacle_index.reach() && obstacle_index.size() == obstacles.size()) {
    for (const std::int32_t k : obstacle_index.near(p))
      if (!clear_of(obstacles[k])) return false;
    return true;
  }
  return std::all_of(obstacles.begin(), obstacles.end(), clear_of);
}

double Scene::clearance(Vec2 p) const {
  double d = std::min({p.x, arena.width - p.x, p.y, arena.height - p.y});
  for (const auto& o : obstacles) {
    if (o.box.distance(p) >= d) continue;
    d = std::min(d, closest_boundary_point(o, p).distance);
  }
  return d;
}

}  // namespace entrap
