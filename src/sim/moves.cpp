// Stage 5 of the step, phase 2: every agent's move, and the per-thread
// counters of contacts and warnings.
#include <algorithm>

#include "entrap/diff_drive.hpp"
#include "sim/step_context.hpp"

namespace entrap::stage {

// Phase 2: every agent's move, its body (a disc of agents.radius; its
// centre with agents.extent point) swept
// against walls and obstacles (it stops at the first contact and slides;
// after a contact the velocity is the displacement actually made). Each
// slot touches only its own entries.
void move_agents(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const Scene& scene = c.scene;
  const bool track_cells = c.use_grid;
  const double swept_radius = scene.agent.swept_radius();
  auto settle = [&](int k, int tid, Vec2 p, Vec2 p_new, Vec2 v_new) __attribute__((always_inline)) {
    const SweptMove m = scene.sweep(p, p_new, swept_radius);
    if (m.contact) {
      ++w.contacts[tid];
      w.held[tid] += m.end == p;
      w.penetration[tid] = std::max(w.penetration[tid], m.penetration);
      v_new = m.end - p;
    }
    s.x[k] = m.end.x;
    s.y[k] = m.end.y;
    s.vx[k] = v_new.x;
    s.vy[k] = v_new.y;
    // The next step's sort starts from these cells.
    if (track_cells) w.grid.cell_of[k] = w.grid.cell(m.end.x, m.end.y);
  };
  if (c.differential) {
    const DiffDriveParams& drive = scene.agent.drive;
    const double dt = scene.control_period;
    parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
      const Vec2 want = chain.wish(k, tid);
      const Vec2 p = s.position(k);
      // Wheels from the heading the robot knows (measured, with sensing);
      // the true pose moves.
      const double known = c.sensing ? w.seen_heading[k] : s.heading[k];
      const WheelSpeeds ws = wheels_for(drive, twist_for(drive, want, known, dt));
      double left = ws.left, right = ws.right;
      if (drive.wheel_noise > 0.0) {
        Rng rng = event_rng(s.seed, stream_wheel_noise, s.id[k], s.step);
        left *= 1.0 + drive.wheel_noise * rng.normal();
        right *= 1.0 + drive.wheel_noise * rng.normal();
      }
      const Pose next = integrate({p, s.heading[k]}, twist_of(drive, left, right), dt);
      s.heading[k] = next.heading;
      settle(k, tid, p, next.position, next.position - p);
    });
  } else {
    // The velocities came from phase 1: the moves.
    parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
      const Vec2 p = s.position(k);
      settle(k, tid, p, p + w.desired[k], w.desired[k]);
    });
  }
  w.grid.cells_known = track_cells;
}

// The per-thread counters, zeroed before a step and summed into the state after it.
void clear_counters(StepWorkspace& w) {
  std::fill(w.contacts.begin(), w.contacts.end(), 0);
  std::fill(w.held.begin(), w.held.end(), 0);
  std::fill(w.penetration.begin(), w.penetration.end(), 0.0);
  std::fill(w.warnings.begin(), w.warnings.end(), 0);
}
void add_counters(const StepWorkspace& w, State& s) {
  for (int t = 0; t < w.threads; ++t) {
    s.contacts += w.contacts[t];
    s.held_moves += w.held[t];
    s.shortened_moves += w.contacts[t] - w.held[t];
    s.max_penetration = std::max(s.max_penetration, w.penetration[t]);
    s.numeric_warnings += w.warnings[t];
  }
}

}  // namespace entrap::stage
