// Shortest collision-free paths among the walls and obstacles (geodesic
// navigation, docs/guides/navigation.md): a visibility graph over the obstacles'
// corners pushed out by a clearance, with its corner-to-corner shortest
// paths computed once per scene; per target and step only the target's
// own visibility; per agent its visibility. Units: metres.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct Scene;

// The most nodes a NavigationGraph can have for `scene`: its polygons'
// vertices plus 8 per circle (the convex corners in free space are fewer).
int navigation_corner_bound(const Scene& scene);
// Above this bound AGENT's geodesic mode refuses a scene (the graph's
// all-pairs paths take O(nodes^3) once and nodes^2 doubles).
inline constexpr int max_navigation_corners = 2000;

class NavigationGraph {
 public:
  // The graph of `scene`'s obstacles (the scene's geometry must be final:
  // boxes, counter-clockwise polygons, the obstacle index). Each convex
  // polygon corner becomes a node `clearance` metres off both of its edges
  // (at most 3 clearances from the corner, for sharp spikes); each circle
  // the 8 corners of a circumscribed octagon `clearance` outside it. Nodes
  // not in free space are dropped. Two nodes are linked when the segment
  // between them touches no obstacle and stays in the arena.
  NavigationGraph(const Scene& scene, double clearance);

  double clearance() const { return clearance_; }
  int size() const { return static_cast<int>(corners_.size()); }
  const std::vector<Vec2>& corners() const { return corners_; }
  // Shortest path length from corner i to corner j through the graph
  // (infinite when j cannot be reached from i).
  double between(int i, int j) const { return dist_[static_cast<size_t>(i) * corners_.size() + j]; }

  // Fills field[c] (size()) with the shortest path length from `target` to
  // corner c: through the corners visible from the target (infinite when
  // none leads to c).
  void target_field(const Scene& scene, Vec2 target, std::span<double> field) const;
  // Marks in `visible` (size()) the corners visible from p.
  void visible_from(const Scene& scene, Vec2 p, std::vector<char>& visible) const;

  // The way from p to the target at `target` whose field is `field`:
  // `length`, the path length (infinite: unreachable), and `waypoint`, the
  // first point to head for (the target itself when the segment is clear).
  struct Way {
    double length = std::numeric_limits<double>::infinity();
    Vec2 waypoint;
    bool direct = false;  // the straight segment is clear: waypoint is the target
  };
  // `visible`: visible_from(p), computed once for every target of an agent.
  Way way(const Scene& scene, Vec2 p, Vec2 target, std::span<const double> field, const std::vector<char>& visible) const;
  // The same for a target known not to be in sight: through the best
  // visible corner (lowest index on ties).
  Way via_corners(Vec2 p, std::span<const double> field, const std::vector<char>& visible) const;

  // The whole path from p to `target` (p first, the target last; empty when
  // unreachable), for drawing.
  std::vector<Vec2> path(const Scene& scene, Vec2 p, Vec2 target) const;

 private:
  double clearance_;
  std::vector<Vec2> corners_;
  std::vector<double> dist_;        // corners^2, all-pairs shortest paths
  std::vector<std::int32_t> next_;  // corners^2: the next corner on the way from i to j (-1: none)
};

}  // namespace entrap

ENTRAP_PUBLIC_END
