// The changing state of a run, kept apart from the immutable Scene.
// Agents are stored as structure of arrays for the step loop.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/random.hpp"
#include "entrap/scene.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Every pose as the tracker measured it at one step (agents by id), with the
// per-target reductions and prepare_step() values computed from it: what an
// agent receives when the sensing model is active.
struct PoseSnapshot {
  std::vector<double> x, y, vx, vy;  // by agent id; m and m/step
  std::vector<std::int32_t> target;  // by agent id
  std::vector<double> heading;       // by agent id, rad (differential model)
  std::vector<TargetView> targets;
  std::vector<double> step_values;
};

struct TargetState {
  Vec2 position;         // m
  Vec2 velocity;         // m/step, the displacement of the last step
  Vec2 heading;          // unit direction of the current Levy flight
  double remaining = 0;  // metres left of the current flight
  Rng rng;               // this target's own motion stream
};

// Agents are stored in slots. The simulation re-sorts the slots by grid cell
// every step, so that neighbours lie close in memory; an agent's id never
// changes. Index the arrays by slot k; find agent `id` at slot[id].
struct State {
  std::int64_t step = 0;
  // Agents, one entry per slot.
  std::vector<double> x, y;          // m
  std::vector<double> vx, vy;        // m/step
  std::vector<std::int32_t> target;  // committed target, -1 for none
  std::vector<double> memory;        // controller memory, memory_per_agent() values per slot
  std::vector<std::int32_t> id;      // agent id of each slot
  std::vector<std::int32_t> slot;    // slot of each agent id
  std::vector<double> heading;       // rad, per slot; the differential model only (empty otherwise)
  // The sensing model's ring of measured poses (empty when it is inactive),
  // and the age in steps of the packet each agent (by id) is using.
  std::vector<PoseSnapshot> sensed;
  std::vector<std::int32_t> pose_age;
  std::uint64_t seed = 0;  // the run's seed (noise streams derive from it)
  std::vector<TargetState> targets;
  // Failures (empty when the scene has none): by agent id, the step from
  // whose state on the agent has failed (-1: working, or not yet drawn).
  std::vector<std::int64_t> failed_at;
  // Search under local information (empty otherwise), by agent id: where
  // the agent is heading while it knows no target, how (search_kind) and
  // until which step a Levy leg lasts.
  std::vector<Vec2> search_goal;            // m
  std::vector<std::int8_t> search_kind;     // SearchKind
  std::vector<std::int64_t> search_until;   // step at which a Levy leg is given up
  // Agent moves whose segment met a wall or an obstacle (Scene::sweep
  // stopped them at the contact and slid the rest): a safety net of the
  // integrator that a good controller keeps at 0. contacts = held_moves +
  // shortened_moves.
  std::int64_t contacts = 0;
  std::int64_t held_moves = 0;       // of those, moves that ended where they began
  std::int64_t shortened_moves = 0;  // of those, moves that went part of the way
  // The largest depth, in metres, that a blocked move would have gone past
  // the boundary it met (along the boundary's normal): how hard the
  // controller pressed.
  double max_penetration = 0.0;
  // Controller answers that were not finite and were replaced by zero.
  std::int64_t numeric_warnings = 0;

  int agent_count() const { return static_cast<int>(x.size()); }
  // By slot k.
  Vec2 position(int k) const { return {x[k], y[k]}; }
  Vec2 velocity(int k) const { return {vx[k], vy[k]}; }
  // By agent id.
  Vec2 position_of(int agent) const { return position(slot[agent]); }
  Vec2 velocity_of(int agent) const { return velocity(slot[agent]); }
  std::int32_t target_of(int agent) const { return target[slot[agent]]; }
  // Agent `agent` (by id) works at this state's step (not failed).
  bool working(int agent) const { return failed_at.empty() || failed_at[agent] < 0 || failed_at[agent] > step; }
};

// What a searching agent (under local information) is heading for.
enum SearchKind : std::int8_t {
  search_none = 0,        // it knows a target (the goal is its last known position)
  search_last_known = 1,  // the last known position of the target it was committed to
  search_levy = 2,        // a leg of its own Levy walk
};

// Placement that cannot be done (too many agents for the region, no free
// spot for a target): bad input, reported at the scenario key `path`.
class PlacementError : public std::runtime_error {
 public:
  PlacementError(std::string path, const std::string& message)
      : std::runtime_error(path + ": " + message), path_(std::move(path)), message_(message) {}
  const std::string& path() const { return path_; }
  const std::string& message() const { return message_; }

 private:
  std::string path_;
  std::string message_;
};

// The state at step 0 for `seed`: agents and targets placed, velocities zero.
// Throws PlacementError when the placement cannot be done.
State initial_state(const Scene& scene, std::uint64_t seed);

// Applies the scene's failures to the state at its current step: agents
// scheduled for this step, and (probability) working agents whose draw of
// this step says so, get failed_at = step, no target and zero velocity.
// initial_state and Simulation::step call it; a no-op without failures.
void apply_failures(const Scene& scene, State& state);

// FNV-1a 64-bit hash of every bit of the state, agents in id order (so it
// does not depend on the slot order), for determinism tests. Headings and
// packet ages are included when present; the pose ring is not (it is
// derived from past states).
std::uint64_t state_hash(const State& state);

// Moves one target by one step of its motion model (Levy flight), never
// leaving the arena or coming nearer than the motion's clearance to a wall or
// obstacle. Depends only on the scene and the target's own stream.
void move_target(const Scene& scene, TargetState& target);
// The same, for evasive targets (motion: evade) seeing the agents of
// `agents`: with agents within perception_radius, the target flees along
// the sum of (target - agent) / distance^2 over them (each pursuer's
// direction weighted by 1 / distance) at `speed`; when that step would
// leave the clearance or cross a boundary, the direction turned by 15, 30,
// ... 90 degrees either way (the first that keeps clear: a slide along the
// wall); with none, it stays. The flight in progress ends. With no agent
// that near, a Levy flight as move_target. Other motions: move_target.
void move_target(const Scene& scene, TargetState& target, const State& agents);

}  // namespace entrap

ENTRAP_PUBLIC_END
