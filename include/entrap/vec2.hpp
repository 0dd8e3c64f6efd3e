// Plane vectors in metres (positions) or metres per step (velocities).
#pragma once

#include "entrap/export.hpp"

#include <cmath>

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  constexpr Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  constexpr Vec2 operator-() const { return {-x, -y}; }
  constexpr Vec2 operator*(double s) const { return {x * s, y * s}; }
  constexpr Vec2 operator/(double s) const { return {x / s, y / s}; }
  constexpr Vec2& operator+=(Vec2 o) {
    x += o.x;
    y += o.y;
    return *this;
  }
  constexpr Vec2& operator-=(Vec2 o) {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  constexpr bool operator==(const Vec2&) const = default;
};

constexpr Vec2 operator*(double s, Vec2 v) { return v * s; }
constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
constexpr double norm2(Vec2 v) { return dot(v, v); }
inline double norm(Vec2 v) { return std::sqrt(norm2(v)); }

// Unit vector of v; `fallback` when v has zero length (never NaN).
inline Vec2 unit_or(Vec2 v, Vec2 fallback) {
  const double n = norm(v);
  return n > 0.0 ? v / n : fallback;
}

// v scaled down to length at most `limit`, direction kept (Eq. 8's clip).
inline Vec2 clip_norm(Vec2 v, double limit) {
  const double n = norm(v);
  return n > limit ? v * (limit / n) : v;
}

}  // namespace entrap

ENTRAP_PUBLIC_END
