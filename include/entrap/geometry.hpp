// Obstacle geometry: circles and simple polygons (convex or not), with exact
// closest-boundary-point and inside tests. Lengths in metres.
#pragma once

#include "entrap/export.hpp"

#include <algorithm>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Axis-aligned box [lo, hi].
struct Box {
  Vec2 lo;
  Vec2 hi;
  bool contains(Vec2 p) const { return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y; }
  // The two closed boxes share a point.
  bool overlaps(const Box& o) const { return lo.x <= o.hi.x && o.lo.x <= hi.x && lo.y <= o.hi.y && o.lo.y <= hi.y; }
  // Distance in metres from p to the box (0 inside).
  double distance(Vec2 p) const;
  // Its square, m^2 (no root: a cheap first test).
  double distance2(Vec2 p) const {
    const double dx = std::max({lo.x - p.x, 0.0, p.x - hi.x});
    const double dy = std::max({lo.y - p.y, 0.0, p.y - hi.y});
    return dx * dx + dy * dy;
  }
};

// Square cells over w x h metres, for grids of points: the side, at least
// min_cell metres (and 1e-9), enlarged by half again while there would be
// more than max_cells cells, metres.
inline double cell_side(double w, double h, double min_cell, double max_cells) {
  double cell = std::max(min_cell, 1e-9);
  while ((w / cell + 1) * (h / cell + 1) > max_cells) cell *= 1.5;
  return cell;
}
// The cell (0 .. n - 1) of a coordinate c measured in cells from the grid's
// low edge: floor(c) clamped (the cast truncates, which is the floor for
// the c > 0 that remain; NaN gives 0).
inline int clamp_cell(double c, int n) { return !(c > 0.0) ? 0 : c >= n - 1 ? n - 1 : static_cast<int>(c); }

struct Circle {
  Vec2 center;
  double radius = 0.0;  // metres, > 0
};

// A simple polygon, stored counter-clockwise once validated.
struct Polygon {
  std::vector<Vec2> vertices;
};

// The answer to "where is the boundary nearest to p".
struct BoundaryPoint {
  Vec2 point;       // closest point on the boundary, metres
  Vec2 outward;     // unit vector from the obstacle into free space at that point
  double distance;  // signed distance in metres: > 0 outside, < 0 inside
};

BoundaryPoint closest_boundary_point(const Circle& c, Vec2 p);
BoundaryPoint closest_boundary_point(const Polygon& poly, Vec2 p);

// True when p lies strictly inside (points on the boundary are outside).
bool inside(const Circle& c, Vec2 p);
bool inside(const Polygon& poly, Vec2 p);

Box bounding_box(const Circle& c);
Box bounding_box(const Polygon& poly);

// Signed area in m^2: > 0 for counter-clockwise vertices.
double signed_area(const std::vector<Vec2>& vertices);

// Why a vertex list is not a usable simple polygon, or nothing when it is:
// fewer than 3 vertices, repeated consecutive vertices, zero area, or two
// edges that cross or touch (other than neighbours at their shared vertex).
std::optional<std::string> polygon_defect(const std::vector<Vec2>& vertices);

// The bounding box of the segment [a, b].
inline Box segment_box(Vec2 a, Vec2 b) { return {{std::min(a.x, b.x), std::min(a.y, b.y)}, {std::max(a.x, b.x), std::max(a.y, b.y)}}; }

// Closest point to p on segment [a, b].
// (Inline: the swept moves call it for every edge they test.)
inline Vec2 closest_point_on_segment(Vec2 a, Vec2 b, Vec2 p) {
  const Vec2 ab = b - a;
  const double len2 = norm2(ab);
  if (len2 <= 0.0) return a;
  const double t = std::clamp(dot(p - a, ab) / len2, 0.0, 1.0);
  return a + ab * t;
}

// Where a move from a to b first meets a boundary: the fraction t of the
// move (0 <= t <= 1) at which the segment a + t (b - a) reaches it, and the
// boundary's outward unit normal there (for a move that grazes a polygon's
// vertex, the normal of the edge it meets first).
struct SegmentHit {
  double t = 1.0;
  Vec2 normal;
};

// The first point of the segment [a, b] on the boundary of c or p, for a
// move that starts outside (a start on the boundary moving in counts at
// t = 0); nothing when the segment never enters. Moves along an edge or
// leaving the obstacle are not contacts.
std::optional<SegmentHit> first_contact(const Circle& c, Vec2 a, Vec2 b);
std::optional<SegmentHit> first_contact(const Polygon& p, Vec2 a, Vec2 b);

// The same for a disc of radius r (metres, >= 0) whose centre moves from a
// to b: the first t at which the disc touches the obstacle, i.e. the centre
// meets the obstacle grown by r (its Minkowski sum with the disc: a circle's
// radius plus r; a polygon's edges pushed out by r along their normals and
// its corners rounded with radius r), and that boundary's outward normal.
// A disc that starts overlapping meets it at t = 0 if it moves in, and not
// at all if it moves out. r = 0 is the point's test above, exactly.
std::optional<SegmentHit> first_contact(const Circle& c, Vec2 a, Vec2 b, double r);
std::optional<SegmentHit> first_contact(const Polygon& p, Vec2 a, Vec2 b, double r);

// Distance in metres from the closed segment [a, b] to the closed obstacle
// (0 when they touch; the distance from a point when a == b).
double segment_distance(const Circle& c, Vec2 a, Vec2 b);
double segment_distance(const Polygon& p, Vec2 a, Vec2 b);

// True when the closed segment [a, b] shares at least one point with the
// closed obstacle (boundary included): the exact test that a move stayed
// clear of it. Orientation signs, no tolerance.
bool segment_touches(const Circle& c, Vec2 a, Vec2 b);
bool segment_touches(const Polygon& p, Vec2 a, Vec2 b);

}  // namespace entrap

ENTRAP_PUBLIC_END
