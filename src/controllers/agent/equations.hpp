// AGENT's equations as the command computes them (Eqs. 2, 4, 5, 6, with
// the braking curve of Eq. 1 at hand): inline, so that the batched command
// (batch.cpp, flattened) and the scalar forms of equations.cpp share one
// formula each.
#pragma once

#include <algorithm>
#include <cmath>

#include "entrap/agent.hpp"
#include "entrap/geometry.hpp"

namespace entrap::agent_detail {

constexpr double golden_angle = 2.399963229728653;

// A fixed direction for a degenerate pair (same point), from ids alone.
[[gnu::cold]] inline Vec2 tie_direction(int a, int b) {
  const double angle = golden_angle * static_cast<double>(a * 7919 + b);
  return {std::cos(angle), std::sin(angle)};
}

// Adds a term unless it is zero, so that skipping an inactive term and
// adding it give the same bits (no -0 + 0 differences).
inline void add_term(Vec2& sum, Vec2 term) {
  if (term.x != 0.0 || term.y != 0.0) sum += term;
}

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

// The braking form's limit with the curve's constants at hand.
inline Vec2 brake_with(const VirtualAgentParams& V, const BrakingCurve& curve, const BoundaryPoint& b, double body_radius, Vec2 v) {
  const double toward = -dot(v, b.outward);  // m/step toward the boundary
  const double allowed = curve(b.distance - body_radius - V.r_wall);
  if (!(toward > allowed)) return v;
  return v + b.outward * (toward - allowed);
}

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

}  // namespace entrap::agent_detail
