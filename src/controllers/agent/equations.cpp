// AGENT's equations in their scalar, public form (include/entrap/agent.hpp):
// the braking curve (Eq. 1), target approach (Eq. 2), target and agent
// repulsion (Eqs. 4, 5) and the virtual agent of walls and obstacles (Eq. 6).
#include "controllers/agent/equations.hpp"

namespace entrap {

using namespace agent_detail;

double braking_curve(double r, double a, double p) { return BrakingCurve(a, p)(r); }

double braking_distance(double v, double a, double p) { return BrakingCurve(a, p).distance(v); }

Vec2 target_approach(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id) {
  return approach_with(P, BrakingCurve(P.a_t, P.p_t), pos, target, agent_id);
}

Vec2 agent_repulsion(const AgentParams& P, Vec2 pi, Vec2 pj, int i, int j) { return repel_agent(P, pi, pj, i, j); }

Vec2 target_repulsion(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id) { return repel_target(P, pos, target, agent_id); }

Vec2 virtual_agent_term(const VirtualAgentParams& V, WallForm form, const BoundaryPoint& b, Vec2 v) {
  return virtual_term_with(V, BrakingCurve(V.a, V.p), form, b, v);
}

Vec2 brake_toward_boundary(const VirtualAgentParams& V, const BoundaryPoint& b, double body_radius, Vec2 v) {
  return brake_with(V, BrakingCurve(V.a, V.p), b, body_radius, v);
}

double virtual_agent_range(const VirtualAgentParams& V, WallForm form, double v_limit, double body_radius) {
  if (form == WallForm::literal) return V.r_wall;
  // No command is faster than v_limit toward a boundary, which D allows at this gap.
  if (form == WallForm::braking) return body_radius + V.r_wall + braking_distance(v_limit, V.a, V.p);
  // |v_i - v_d| <= v_limit + v_shill; past the distance where D reaches it, nothing acts.
  return V.r_wall + braking_distance(v_limit + V.v_shill, V.a, V.p);
}

}  // namespace entrap
