#include "entrap/navigation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "entrap/scene.hpp"

namespace entrap {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// The node of a convex corner b (between edges a-b and b-c of a
// counter-clockwise polygon): `clearance` off both edge lines, outside.
bool corner_node(Vec2 a, Vec2 b, Vec2 c, double clearance, Vec2& out) {
  const Vec2 e1 = b - a, e2 = c - b;
  const double l1 = norm(e1), l2 = norm(e2);
  if (!(l1 > 0.0) || !(l2 > 0.0)) return false;
  // Convex (a left turn at b): reflex corners are never on a shortest path.
  if (cross(e1, e2) <= 0.0) return false;
  // Outward normals of a counter-clockwise polygon's edges (right of the edge).
  const Vec2 n1{e1.y / l1, -e1.x / l1}, n2{e2.y / l2, -e2.x / l2};
  const Vec2 sum = n1 + n2;
  const double s = norm(sum);
  if (!(s > 0.0)) return false;
  const Vec2 d = sum / s;
  // Distance along d that is `clearance` from both lines, at most 3 clearances.
  const double along = clearance / std::max(dot(d, n1), 1.0 / 3.0);
  out = b + d * along;
  return true;
}

}  // namespace

int navigation_corner_bound(const Scene& scene) {
  std::size_t n = 0;
  for (const Obstacle& o : scene.obstacles)
    n += std::holds_alternative<Circle>(o.shape) ? 8 : std::get<Polygon>(o.shape).vertices.size();
  return static_cast<int>(std::min<std::size_t>(n, 1u << 30));
}

NavigationGraph::NavigationGraph(const Scene& scene, double clearance) : clearance_(clearance) {
  // The nodes.
  for (const Obstacle& o : scene.obstacles) {
    if (const auto* c = std::get_if<Circle>(&o.shape)) {
      const double r = (c->radius + clearance) / std::cos(std::numbers::pi / 8.0);
      for (int k = 0; k < 8; ++k) {
        const double a = 2.0 * std::numbers::pi * (k + 0.5) / 8.0;
        corners_.push_back(c->center + Vec2{std::cos(a), std::sin(a)} * r);
      }
    } else {
      const auto& v = std::get<Polygon>(o.shape).vertices;
      const size_t n = v.size();
      for (size_t k = 0; k < n; ++k) {
        Vec2 node;
        if (corner_node(v[(k + n - 1) % n], v[k], v[(k + 1) % n], clearance, node)) corners_.push_back(node);
      }
    }
  }
  corners_.erase(std::remove_if(corners_.begin(), corners_.end(), [&](Vec2 p) { return !scene.is_free(p); }), corners_.end());
  // The links and the all-pairs shortest paths (Floyd-Warshall, once per scene).
  const size_t n = corners_.size();
  dist_.assign(n * n, inf);
  next_.assign(n * n, -1);
  for (size_t i = 0; i < n; ++i) {
    dist_[i * n + i] = 0.0;
    next_[i * n + i] = static_cast<std::int32_t>(i);
    for (size_t j = i + 1; j < n; ++j)
      if (scene.segment_clear(corners_[i], corners_[j])) {
        const double d = norm(corners_[j] - corners_[i]);
        dist_[i * n + j] = dist_[j * n + i] = d;
        next_[i * n + j] = static_cast<std::int32_t>(j);
        next_[j * n + i] = static_cast<std::int32_t>(i);
      }
  }
  for (size_t k = 0; k < n; ++k)
    for (size_t i = 0; i < n; ++i) {
      const double ik = dist_[i * n + k];
      if (ik == inf) continue;
      for (size_t j = 0; j < n; ++j) {
        const double d = ik + dist_[k * n + j];
        if (d < dist_[i * n + j]) {
          dist_[i * n + j] = d;
          next_[i * n + j] = next_[i * n + k];
        }
      }
    }
}

void NavigationGraph::visible_from(const Scene& scene, Vec2 p, std::vector<char>& visible) const {
  visible.assign(corners_.size(), 0);
  for (size_t c = 0; c < corners_.size(); ++c) visible[c] = scene.segment_clear(p, corners_[c]);
}

void NavigationGraph::target_field(const Scene& scene, Vec2 target, std::span<double> field) const {
  const size_t n = corners_.size();
  std::fill(field.begin(), field.end(), inf);
  for (size_t v = 0; v < n; ++v) {
    if (!scene.segment_clear(target, corners_[v])) continue;
    const double tv = norm(corners_[v] - target);
    for (size_t c = 0; c < n; ++c) field[c] = std::min(field[c], tv + dist_[v * n + c]);
  }
}

NavigationGraph::Way NavigationGraph::way(const Scene& scene, Vec2 p, Vec2 target, std::span<const double> field,
                                          const std::vector<char>& visible) const {
  if (scene.segment_clear(p, target)) return {norm(target - p), target, true};
  return via_corners(p, field, visible);
}

NavigationGraph::Way NavigationGraph::via_corners(Vec2 p, std::span<const double> field, const std::vector<char>& visible) const {
  Way w;
  for (size_t c = 0; c < corners_.size(); ++c) {
    if (!visible[c] || field[c] == inf) continue;
    const double d = norm(corners_[c] - p) + field[c];
    if (d < w.length) {
      w.length = d;
      w.waypoint = corners_[c];
    }
  }
  return w;
}

std::vector<Vec2> NavigationGraph::path(const Scene& scene, Vec2 p, Vec2 target) const {
  if (scene.segment_clear(p, target)) return {p, target};
  const size_t n = corners_.size();
  std::vector<char> from_p, from_t;
  visible_from(scene, p, from_p);
  visible_from(scene, target, from_t);
  // The best pair (a visible from p, b visible from the target).
  double best = inf;
  int a = -1, b = -1;
  for (size_t i = 0; i < n; ++i) {
    if (!from_p[i]) continue;
    for (size_t j = 0; j < n; ++j) {
      if (!from_t[j]) continue;
      const double d = norm(corners_[i] - p) + dist_[i * n + j] + norm(target - corners_[j]);
      if (d < best) {
        best = d;
        a = static_cast<int>(i);
        b = static_cast<int>(j);
      }
    }
  }
  if (a < 0) return {};
  std::vector<Vec2> out{p};
  for (int c = a; c != b; c = next_[static_cast<size_t>(c) * n + b]) out.push_back(corners_[c]);
  out.push_back(corners_[b]);
  out.push_back(target);
  return out;
}

}  // namespace entrap
