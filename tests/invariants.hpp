// The invariants every run must keep, checked step by step: shared by the
// property tests and the soak (scripts/soak.sh).
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "entrap/scene.hpp"
#include "entrap/simulation.hpp"

namespace entrap::test {

// The state hash after `steps` steps of `scene` from `seed`.
inline std::uint64_t final_hash(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, SimulationOptions o = {}) {
  Simulation sim(scene, seed, o);
  sim.run(steps);
  return state_hash(sim.state());
}

// Runs `steps` steps of `scene` from `seed` and returns the first broken
// invariant ("" when none): finite poses in free space, no move segment that
// touches a wall or an obstacle (exactly: the segment against every polygon
// edge and circle), bodies (discs of agents.radius) that never overlap a
// wall or an obstacle at a step's end or on the way, speed within v_limit, the velocity change within a_max
// except for moves that met a boundary (at most as many per step as the
// step's contacts), targets in free space and never through a boundary, the
// contact counters consistent, no numeric warning; a failed agent halts
// and never moves again. With `no_contacts`, also
// that the integrator's safety net never acted. `each`, when given, sees
// the state after every step (and before the first).
inline std::string first_violation(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, bool no_contacts,
                                   const std::function<void(const State&)>& each = {}) {
  Simulation sim(scene, seed);
  const bool differential = scene->agent.kind == AgentKind::differential;
  // A differential robot moves at most its top wheel speed per period (six
  // standard deviations of wheel noise allowed); it has no a_max.
  const DiffDriveParams& d = scene->agent.drive;
  const double v_limit = differential ? d.max_forward_speed() * scene->control_period * (1 + 6 * d.wheel_noise) : scene->agent.v_limit;
  const double a_max = differential ? 2 * v_limit : scene->agent.a_max;
  const double body_radius = scene->agent.swept_radius();
  std::vector<double> vx(sim.state().vx), vy(sim.state().vy);  // by agent id (all zero at the start)
  std::vector<Vec2> was(sim.state().agent_count()), target_was;
  for (int i = 0; i < sim.state().agent_count(); ++i) was[i] = sim.state().position_of(i);
  for (const auto& t : sim.state().targets) target_was.push_back(t.position);
  if (each) each(sim.state());
  const auto at = [&](int k, const std::string& what) {
    std::ostringstream os;
    os << scene->name << " seed " << seed << " step " << k << ": " << what;
    return os.str();
  };
  for (int k = 0; k < steps; ++k) {
    const std::int64_t contacts_before = sim.state().contacts;
    sim.step();
    const State& s = sim.state();
    if (each) each(s);
    std::int64_t jolts = 0;  // velocity changes above a_max this step
    for (int i = 0; i < s.agent_count(); ++i) {
      const std::string agent = "agent " + std::to_string(i) + " ";
      if (s.id[s.slot[i]] != i) return at(k, agent + "has lost its slot");
      const Vec2 p = s.position_of(i), v = s.velocity_of(i);
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(v.x) && std::isfinite(v.y))) return at(k, agent + "is not finite");
      if (!scene->arena.contains(p)) return at(k, agent + "is outside the arena");
      if (!scene->is_free(p)) return at(k, agent + "is inside an obstacle");
      if (!scene->segment_clear(was[i], p)) return at(k, agent + "moved through a boundary");
      // The body, a disc of agents.radius, never overlaps a wall or an
      // obstacle: at the step's end (closest boundary points, independent of
      // the sweep's geometry) and along the way.
      if (scene->clearance(p) < body_radius) return at(k, agent + "'s body overlaps a wall or an obstacle");
      if (!scene->body_path_clear(was[i], p, body_radius)) return at(k, agent + "'s body touched a wall or an obstacle on its way");
      if (norm(v) > v_limit * (1 + 1e-12)) return at(k, agent + "is faster than v_limit");
      // A failed agent halts at once (agents.failures) and never moves again.
      if (!s.working(i)) {
        if (v != Vec2{} || (s.failed_at[i] < s.step && p != was[i])) return at(k, agent + "moved after it failed");
      } else {
        jolts += norm(v - Vec2{vx[i], vy[i]}) > a_max * (1 + 1e-12);
      }
      vx[i] = v.x;
      vy[i] = v.y;
      was[i] = p;
    }
    if (jolts > s.contacts - contacts_before) return at(k, "a_max broken without a contact");
    for (size_t t = 0; t < s.targets.size(); ++t) {
      if (!scene->is_free(s.targets[t].position)) return at(k, "target " + std::to_string(t) + " is inside an obstacle");
      if (!scene->segment_clear(target_was[t], s.targets[t].position))
        return at(k, "target " + std::to_string(t) + " moved through a boundary");
      target_was[t] = s.targets[t].position;
    }
  }
  const State& s = sim.state();
  if (s.contacts != s.held_moves + s.shortened_moves) return at(steps, "contacts != held + shortened moves");
  // The part of a move past a boundary is never longer than the move.
  if (s.max_penetration > v_limit * (1 + 1e-12)) return at(steps, "a penetration longer than a move");
  if (no_contacts && (s.contacts != 0 || s.max_penetration != 0.0)) return at(steps, "the integrator had to stop a move");
  if (s.numeric_warnings != 0) return at(steps, "numeric warnings");
  return "";
}

}  // namespace entrap::test
