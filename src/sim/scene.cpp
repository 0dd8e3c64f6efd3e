#include "entrap/scene.hpp"

#include <algorithm>

namespace entrap {

BoundaryPoint closest_boundary_point(const Obstacle& o, Vec2 p) {
  return std::visit([&](const auto& s) { return closest_boundary_point(s, p); }, o.shape);
}

bool inside(const Obstacle& o, Vec2 p) {
  if (!o.box.contains(p)) return false;
  return std::visit([&](const auto& s) { return inside(s, p); }, o.shape);
}

bool Scene::is_free(Vec2 p) const {
  if (!arena.contains(p)) return false;
  return std::none_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return inside(o, p); });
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
