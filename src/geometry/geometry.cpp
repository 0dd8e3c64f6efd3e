#include "entrap/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace entrap {

double Box::distance(Vec2 p) const { return std::sqrt(distance2(p)); }

BoundaryPoint closest_boundary_point(const Circle& c, Vec2 p) {
  const Vec2 d = p - c.center;
  const double r = norm(d);
  // At the very centre every direction is nearest: +x, fixed for determinism.
  const Vec2 out = r > 0.0 ? d / r : Vec2{1.0, 0.0};
  return {c.center + out * c.radius, out, r - c.radius};
}

bool inside(const Circle& c, Vec2 p) { return norm2(p - c.center) < c.radius * c.radius; }

bool inside(const Polygon& poly, Vec2 p) {
  // Even-odd crossing test on a horizontal ray; a point on an edge is outside.
  const auto& v = poly.vertices;
  const size_t n = v.size();
  bool in = false;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = v[j];
    const Vec2 b = v[i];
    // On the edge: collinear with it and within its box.
    if (cross(b - a, p - a) == 0.0 && std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
        p.y <= std::max(a.y, b.y))
      return false;
    if ((a.y > p.y) != (b.y > p.y)) {
      const double xc = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < xc) in = !in;
    }
  }
  return in;
}

BoundaryPoint closest_boundary_point(const Polygon& poly, Vec2 p) {
  const auto& v = poly.vertices;
  const size_t n = v.size();
  double best = std::numeric_limits<double>::infinity();
  Vec2 best_point = v[0];
  size_t best_edge = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 q = closest_point_on_segment(v[i], v[(i + 1) % n], p);
    const double d2 = norm2(p - q);
    if (d2 < best) {
      best = d2;
      best_point = q;
      best_edge = i;
    }
  }
  const double dist = std::sqrt(best);
  const bool in = inside(poly, p);
  // Outward direction: away from the boundary point when outside, toward it
  // when inside; on the boundary itself, the edge's outward normal (CCW order).
  Vec2 out;
  if (dist > 0.0) {
    out = (in ? best_point - p : p - best_point) / dist;
  } else {
    const Vec2 e = v[(best_edge + 1) % n] - v[best_edge];
    out = unit_or(Vec2{e.y, -e.x}, Vec2{1.0, 0.0});
  }
  return {best_point, out, in ? -dist : dist};
}

std::optional<SegmentHit> first_contact(const Circle& c, Vec2 a, Vec2 b) {
  const Vec2 d = b - a, f = a - c.center;
  const double dd = norm2(d);
  const double cc = norm2(f) - c.radius * c.radius;
  if (cc < 0.0) return SegmentHit{0.0, unit_or(f, Vec2{1.0, 0.0})};  // started inside: out at once
  const double bq = dot(f, d);
  if (!(dd > 0.0) || bq >= 0.0) return std::nullopt;  // no move, or moving away (tangent included)
  const double disc = bq * bq - dd * cc;
  if (disc < 0.0) return std::nullopt;
  // The smaller root of dd t^2 + 2 bq t + cc = 0, in the form without cancellation.
  const double t = cc / (-bq + std::sqrt(disc));
  if (!(t <= 1.0)) return std::nullopt;
  return SegmentHit{std::max(t, 0.0), unit_or(a + d * t - c.center, unit_or(f, Vec2{1.0, 0.0}))};
}

std::optional<SegmentHit> first_contact(const Polygon& poly, Vec2 a, Vec2 b) {
  const auto& v = poly.vertices;
  const size_t n = v.size();
  const Vec2 d = b - a;
  std::optional<SegmentHit> best;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 p0 = v[i], e = v[(i + 1) % n] - p0;
    // Counter-clockwise: the outward normal is e turned clockwise; the move
    // enters through this edge only when it points against that normal.
    const Vec2 out{e.y, -e.x};
    const double denom = dot(d, out);  // = cross(d, e)
    if (!(denom < 0.0)) continue;
    const Vec2 w = p0 - a;
    const double t = cross(w, e) / denom;
    if (!(t >= 0.0 && t <= 1.0) || (best && t >= best->t)) continue;
    // Where on the edge (a hair past either end still counts: a move
    // through a vertex must meet one of its two edges).
    const double u = cross(w, d) / denom;
    if (!(u >= -1e-9 && u <= 1.0 + 1e-9)) continue;
    best = SegmentHit{t, out / norm(out)};
  }
  return best;
}

namespace {

// A disc of radius R about `centre` met by a centre moving from a to b:
// t = 0 for a start inside that moves in, nothing for one that moves out.
std::optional<SegmentHit> disc_contact(Vec2 centre, double R, Vec2 a, Vec2 b) {
  const Vec2 d = b - a, f = a - centre;
  const double bq = dot(f, d);
  if (!(norm2(d) > 0.0) || bq >= 0.0) return std::nullopt;  // no move, or moving away (tangent included)
  const double cc = norm2(f) - R * R;
  if (cc <= 0.0) return SegmentHit{0.0, unit_or(f, Vec2{1.0, 0.0})};
  const double disc = bq * bq - norm2(d) * cc;
  if (disc < 0.0) return std::nullopt;
  const double t = cc / (-bq + std::sqrt(disc));
  if (!(t <= 1.0)) return std::nullopt;
  return SegmentHit{std::max(t, 0.0), unit_or(a + d * t - centre, unit_or(f, Vec2{1.0, 0.0}))};
}

// Distance between the closed segments [a, b] and [c, d] that do not cross.
double apart(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  return std::sqrt(std::min({norm2(closest_point_on_segment(c, d, a) - a), norm2(closest_point_on_segment(c, d, b) - b),
                             norm2(closest_point_on_segment(a, b, c) - c), norm2(closest_point_on_segment(a, b, d) - d)}));
}

}  // namespace

std::optional<SegmentHit> first_contact(const Circle& c, Vec2 a, Vec2 b, double r) {
  if (r == 0.0) return first_contact(c, a, b);
  return disc_contact(c.center, c.radius + r, a, b);
}

std::optional<SegmentHit> first_contact(const Polygon& poly, Vec2 a, Vec2 b, double r) {
  if (r == 0.0) return first_contact(poly, a, b);
  const auto& v = poly.vertices;
  const size_t n = v.size();
  const Vec2 d = b - a;
  std::optional<SegmentHit> best;
  auto keep = [&](const std::optional<SegmentHit>& h) {
    if (h && (!best || h->t < best->t)) best = h;
  };
  for (size_t i = 0; i < n; ++i) {
    const Vec2 p0 = v[i], e = v[(i + 1) % n] - p0;
    // The edge pushed out by r (counter-clockwise: outward is e turned
    // clockwise), met by a centre moving toward it from its outer side
    // (the grown boundary's straight parts lie only there).
    const double len = norm(e);
    const Vec2 out = Vec2{e.y, -e.x} / len;
    const double s0 = dot(a - p0, out), s1 = dot(b - p0, out);
    if (s0 > 0.0 && s1 < s0 && s1 <= r) {
      const double t = std::max(0.0, (s0 - r) / (s0 - s1));
      const double u = dot(a + d * t - p0, e) / (len * len);
      if (t <= 1.0 && u >= 0.0 && u <= 1.0) keep(SegmentHit{t, out});
    }
    // The rounded corner (every vertex: a reflex one's disc lies inside
    // the grown polygon and is never met first).
    keep(disc_contact(p0, r, a, b));
  }
  return best;
}

double segment_distance(const Circle& c, Vec2 a, Vec2 b) {
  return std::max(0.0, norm(closest_point_on_segment(a, b, c.center) - c.center) - c.radius);
}

double segment_distance(const Polygon& poly, Vec2 a, Vec2 b) {
  if (segment_touches(poly, a, b)) return 0.0;
  const auto& v = poly.vertices;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = v.size(); i < n; ++i) best = std::min(best, apart(a, b, v[i], v[(i + 1) % n]));
  return best;
}

bool segment_touches(const Circle& c, Vec2 a, Vec2 b) {
  return norm2(closest_point_on_segment(a, b, c.center) - c.center) <= c.radius * c.radius;
}

Box bounding_box(const Circle& c) { return {c.center - Vec2{c.radius, c.radius}, c.center + Vec2{c.radius, c.radius}}; }

Box bounding_box(const Polygon& poly) {
  Box b{poly.vertices[0], poly.vertices[0]};
  for (const Vec2 q : poly.vertices) {
    b.lo = {std::min(b.lo.x, q.x), std::min(b.lo.y, q.y)};
    b.hi = {std::max(b.hi.x, q.x), std::max(b.hi.y, q.y)};
  }
  return b;
}

double signed_area(const std::vector<Vec2>& v) {
  double a = 0.0;
  for (size_t i = 0, n = v.size(); i < n; ++i) a += cross(v[i], v[(i + 1) % n]);
  return 0.5 * a;
}

namespace {

// Orientation of c relative to line ab: +1 left, -1 right, 0 collinear.
int orient(Vec2 a, Vec2 b, Vec2 c) {
  const double o = cross(b - a, c - a);
  return (o > 0.0) - (o < 0.0);
}

bool on_segment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y && p.y <= std::max(a.y, b.y);
}

// Closed segments [a,b] and [c,d] share at least one point.
bool segments_touch(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}

}  // namespace

bool segment_touches(const Polygon& poly, Vec2 a, Vec2 b) {
  if (inside(poly, a) || inside(poly, b)) return true;
  const auto& v = poly.vertices;
  for (size_t i = 0, n = v.size(); i < n; ++i)
    if (segments_touch(a, b, v[i], v[(i + 1) % n])) return true;
  return false;
}

std::optional<std::string> polygon_defect(const std::vector<Vec2>& v) {
  const size_t n = v.size();
  if (n < 3) return "a polygon needs at least 3 vertices, got " + std::to_string(n);
  for (size_t i = 0; i < n; ++i) {
    if (v[i] == v[(i + 1) % n]) return "vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n) + " coincide";
  }
  // Crossings of edges that share no vertex first, then a zero area, then
  // neighbouring edges that fold back onto each other.
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = v[i], b = v[(i + 1) % n];
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segments_touch(a, b, v[j], v[(j + 1) % n]))
        return "edges " + std::to_string(i) + " and " + std::to_string(j) + " intersect (self-intersecting polygon)";
    }
  }
  if (std::abs(signed_area(v)) <= 1e-12) return "the polygon has zero area (degenerate)";
  for (size_t k = 0; k < n; ++k) {
    const Vec2 p = v[(k + n - 1) % n], at = v[k], q = v[(k + 1) % n];
    if (orient(p, at, q) == 0 && dot(p - at, q - at) > 0.0)
      return "the two edges at vertex " + std::to_string(k) + " fold back onto each other";
  }
  return std::nullopt;
}

}  // namespace entrap
