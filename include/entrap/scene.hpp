// The immutable scene: arena, obstacles, agent and target models, the
// controller and its parameters. Built once from a scenario, never changed
// by a run. Units: metres and simulation steps (speeds in m/step).
#pragma once

#include "entrap/export.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "entrap/detail/obstacle_index.hpp"
#include "entrap/diff_drive.hpp"
#include "entrap/geometry.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

class Controller;
struct ControllerSceneData;

// The arena [0, width] x [0, height] in metres, walled on all four sides.
struct Arena {
  double width = 250.0;
  double height = 250.0;
  bool contains(Vec2 p) const { return p.x >= 0.0 && p.x <= width && p.y >= 0.0 && p.y <= height; }
  // The virtual-agent points of the four walls for an agent at p (left,
  // right, bottom, top): the foot of the perpendicular on each wall, its
  // inward normal, and the signed distance (negative beyond the wall).
  std::array<BoundaryPoint, 4> wall_points(Vec2 p) const {
    return {{{{0.0, p.y}, {1.0, 0.0}, p.x},
             {{width, p.y}, {-1.0, 0.0}, width - p.x},
             {{p.x, 0.0}, {0.0, 1.0}, p.y},
             {{p.x, height}, {0.0, -1.0}, height - p.y}}};
  }
};

struct Obstacle {
  std::variant<Circle, Polygon> shape;
  Box box;  // bounding box, metres
};

BoundaryPoint closest_boundary_point(const Obstacle& o, Vec2 p);
bool inside(const Obstacle& o, Vec2 p);
std::optional<SegmentHit> first_contact(const Obstacle& o, Vec2 a, Vec2 b);
// The first contact of a disc of radius r (metres) moving from a to b (geometry.hpp).
std::optional<SegmentHit> first_contact(const Obstacle& o, Vec2 a, Vec2 b, double r);
bool segment_touches(const Obstacle& o, Vec2 a, Vec2 b);
// Distance in metres from the segment [a, b] to the obstacle (0: they touch).
double segment_distance(const Obstacle& o, Vec2 a, Vec2 b);

// A move after the walls and obstacles had their say (Scene::sweep).
struct SweptMove {
  Vec2 end;                  // where the mover is after the move, metres
  bool contact = false;      // the move met a wall or an obstacle
  double penetration = 0.0;  // m: how far past the boundary the blocked part would have gone (largest over the slides)
};

// How far off the boundary a move that meets it stops, metres (along the
// boundary's normal).
inline constexpr double contact_margin = 1e-6;
// Slides along boundaries after the first contact of a move.
inline constexpr int max_slides = 3;

enum class AgentKind {
  holonomic,     // a point that takes any velocity within v_limit and a_max
  differential,  // two driven wheels (E-puck2): turns, then drives (diff_drive.hpp)
};

// What walls and obstacles stop of an agent (agents.extent).
enum class AgentExtent {
  disc,   // its whole body, a disc of the radius (preset entrap)
  point,  // its centre only, as the paper's simulations (preset paper)
};

// How every agent moves, with a body radius.
struct AgentModel {
  AgentKind kind = AgentKind::holonomic;
  double radius = 0.5;  // body radius in metres, used for collision counting and placement
  AgentExtent extent = AgentExtent::disc;
  // The radius the moves are swept with, metres: the body's, or 0 for point agents.
  double swept_radius() const { return extent == AgentExtent::disc ? radius : 0.0; }
  double v_limit = 4.0;   // speed limit in m/step (Eq. 8)
  double a_max = 1.0;     // largest velocity change per step in m/step^2 (holonomic only)
  DiffDriveParams drive;  // wheels, for AgentKind::differential
  // The velocity a holonomic agent at velocity v takes for a wish (m/step):
  // the wish within v_limit, the change within a_max, the result within
  // v_limit (the simulation's phase 1; a controller may anticipate it).
  Vec2 accelerate(Vec2 v, Vec2 wish) const { return clip_norm(v + clip_norm(clip_norm(wish, v_limit) - v, a_max), v_limit); }
};

// What an agent's received poses suffer on their way from the tracker
// (every controller): each step an agent receives one packet with every
// pose, `latency` steps old, lost with probability `loss` (the agent then
// keeps using its last packet, one step older each step); each pose measured
// with Gaussian noise of `position_noise` metres per axis.
struct SensingModel {
  double position_noise = 0.0;  // m, standard deviation per axis
  double heading_noise = 0.0;   // rad, standard deviation of measured headings (differential model)
  int latency = 0;              // steps (control periods)
  double loss = 0.0;            // probability that a step's packet is lost
  // Oldest packet kept: an agent that lost more packets in a row than this
  // uses the oldest one kept.
  static constexpr int max_stale = 32;
  bool active() const { return position_noise > 0.0 || heading_noise > 0.0 || latency > 0 || loss > 0.0; }
  // Local information (docs/guides/robustness.md): an agent knows a target only
  // within target_range metres of it, and learns the targets' counts (N_itn
  // and commitments) only from working agents within `hops` links of
  // comm_range metres (information crosses all `hops` links within the
  // step). Infinite ranges: every agent knows everything (the paper).
  double target_range = std::numeric_limits<double>::infinity();  // m
  double comm_range = std::numeric_limits<double>::infinity();    // m
  int hops = 1;
  // An agent that knows no target searches: it heads for the last known
  // position of the target it was committed to, then makes a Levy walk of
  // its own (the targets' beta and flight_scale), at search_speed m/step,
  // added to its controller's answer (0: half the agents' v_limit).
  double search_speed = 0.0;
  bool local() const {
    return target_range < std::numeric_limits<double>::infinity() || comm_range < std::numeric_limits<double>::infinity();
  }
  // An agent at `agent` knows the target at `target` (metres).
  bool knows(Vec2 agent, Vec2 target) const {
    return !(target_range < std::numeric_limits<double>::infinity()) || norm2(target - agent) < target_range * target_range;
  }
};

// Agents that break down during a run (docs/guides/robustness.md). An agent fails
// at the start of a step: the listed `ids` and a `fraction` of the swarm
// (chosen from the run's own stream) at `at_step`, and every working agent
// with `probability` per step (its own stream). mode stop: it halts where it
// is, commits to no target and stays a body that the others see and avoid;
// mode vanish: it leaves the run (no neighbour, count or indicator sees it).
enum class FailureMode { stop, vanish };
struct FailureModel {
  FailureMode mode = FailureMode::stop;
  std::vector<std::int32_t> ids;  // agent ids failing at at_step
  double fraction = 0.0;          // share of the swarm failing at at_step, [0, 1]
  std::int64_t at_step = 0;       // step
  double probability = 0.0;       // per working agent and step, [0, 1]
  // The scenario has a failures block (even one that fails nobody: the
  // indicators then still say how many failed, 0).
  bool enabled = false;
  bool active() const { return enabled || !ids.empty() || fraction > 0.0 || probability > 0.0; }
};

// Where agents start: explicit positions, or `count` random points in a box
// at least `min_spacing` metres apart and `clearance` metres from obstacles.
struct AgentPlacement {
  std::vector<Vec2> positions;
  int count = 0;
  Box region;
  double min_spacing = 2.0;  // metres (the scenario default for holonomic agents of radius 0.5)
  double clearance = 2.0;    // metres (likewise)
};

// levy: Levy flights; stationary; evade: a Levy flight until agents come
// within perception_radius, then away from them (state.hpp, move_target).
enum class TargetMotionKind { levy, stationary, evade };

// How targets wander: Levy flights (Mantegna) at a constant speed.
struct TargetMotion {
  TargetMotionKind kind = TargetMotionKind::levy;
  double speed = 1.8;               // m/step
  double beta = 1.5;                // Levy index
  double flight_scale = 20.0;       // metres per unit Mantegna step
  double max_flight = 0.0;          // longest flight in metres (0: the arena diagonal)
  double clearance = 5.0;           // metres kept from walls and obstacles
  double sigma_u = 0.6966;          // Mantegna's sigma for beta (set by Scene::finalize)
  double perception_radius = 30.0;  // evade: metres within which a target sees an agent
};

struct TargetSpec {
  std::optional<Vec2> position;  // explicit start, or random in the region
  double priority = 0.0;         // larger means more important
};

struct TargetPlacement {
  std::vector<TargetSpec> targets;
  Box region;
};

enum class NeighbourSearch { grid, all_pairs };

// Which defaults a scenario's unset keys take (the scenario's `preset`):
// entrap, what measured best across scenes (docs/reference/agent.md), or
// paper, the published form exactly (the paper's equations and values,
// direct navigation: docs/results/experiments.md says what differs).
enum class Preset { entrap, paper };

struct Scene {
  std::string name;
  Preset preset = Preset::entrap;  // the defaults the scenario's unset keys took
  int sectors = 6;                 // the sectors an entrapment fills (metrics.sectors), for controllers that aim at them
  Arena arena;
  std::vector<Obstacle> obstacles;
  AgentModel agent;
  AgentPlacement agent_placement;
  TargetMotion target_motion;
  TargetPlacement target_placement;
  std::shared_ptr<const Controller> controller;
  SensingModel sensing;
  FailureModel failures;
  // Seconds per step, the control period (0: steps are unitless, as in the
  // paper's simulations).
  double control_period = 0.0;
  std::int64_t steps = 1000;  // default run length in steps
  std::uint64_t seed = 1;     // default seed

  int agent_count() const {
    return agent_placement.positions.empty() ? agent_placement.count : static_cast<int>(agent_placement.positions.size());
  }
  int target_count() const { return static_cast<int>(target_placement.targets.size()); }

  ObstacleIndex obstacle_index;  // built by finalize()
  // What the scene's controller keeps for this scene (its prepare_scene(),
  // called by finalize(); AGENT's navigation graph), else null.
  std::shared_ptr<const ControllerSceneData> controller_data;

  // Builds the derived data (the obstacle index, the controller's data) once
  // the controller is set.
  void finalize();

  // Calls fn(obstacle) for every obstacle that may lie within
  // obstacle_index.reach() of p, in increasing id order.
  template <class Fn>
  void for_each_obstacle_near(Vec2 p, Fn&& fn) const {
    for_each_listed_or_all(true, p, fn);
  }

  // Calls fn(obstacle) for every obstacle that may lie within r metres of
  // p: the index's list when r is within its reach, else every obstacle,
  // in increasing id order.
  template <class Fn>
  void for_each_obstacle_within(Vec2 p, double r, Fn&& fn) const {
    for_each_listed_or_all(r <= obstacle_index.reach(), p, fn);
  }

  // Point p is in free space: in the arena and outside every obstacle.
  // (Inline: it is called for every agent's move.)
  bool is_free(Vec2 p) const {
    if (!arena.contains(p)) return false;
    bool free = true;
    // The bounding box first, inline: most listed obstacles are not near.
    for_each_obstacle_near(p, [&](const Obstacle& o) { free = free && !(o.box.contains(p) && inside(o, p)); });
    return free;
  }
  // The move of a body, a disc of `radius` metres, whose centre goes from p
  // to q (metres), swept against the walls and every obstacle: if the disc
  // meets a boundary on the way (its centre meets the arena shrunk by the
  // radius or an obstacle grown by it, geometry.hpp), the mover stops at
  // the first contact, contact_margin off that grown boundary on the side
  // it came from, and the rest of the move slides along the boundary's
  // tangent there, itself swept again (up to max_slides times, then it
  // stops). p must be clear (body_clear); the end is then clear and no
  // point of the path to it comes within the radius of an obstacle or a
  // wall. radius 0 sweeps a point: the path touches no obstacle and leaves
  // no wall. (Inline: the free move is the common case and costs a box
  // test per nearby obstacle.)
  SweptMove sweep(Vec2 p, Vec2 q, double radius = 0.0) const {
    if (q.x >= radius && q.x <= arena.width - radius && q.y >= radius && q.y <= arena.height - radius) {
      Box seg = segment_box(p, q);
      seg.lo = seg.lo - Vec2{radius, radius};
      seg.hi = seg.hi + Vec2{radius, radius};
      bool clear = true;
      for_each_obstacle_along(
          p, q, [&](const Obstacle& o) { clear = clear && !o.box.overlaps(seg); }, radius);
      if (clear) return {q, false, 0.0};
    }
    return sweep_with_contacts(p, q, radius);
  }
  // The segment [a, b] stays in the arena and touches no obstacle (closed
  // sets: touching the boundary counts), the exact test of a move.
  bool segment_clear(Vec2 a, Vec2 b) const;
  // A disc of `radius` metres whose centre follows the segment [a, b]
  // stays in the arena and off every obstacle: every point of the segment
  // is at least the radius from every wall and obstacle (touching at
  // exactly the radius is clear). radius 0 is segment_clear.
  bool body_path_clear(Vec2 a, Vec2 b, double radius) const;
  // Calls fn(obstacle) for every obstacle that may come within `radius`
  // metres of the segment [a, b] (through the index when that is within
  // its reach, else all).
  template <class Fn>
  void for_each_obstacle_along(Vec2 a, Vec2 b, Fn&& fn, double radius = 0.0) const {
    const double reach = obstacle_index.reach() - radius;
    for_each_listed_or_all(reach >= 0.0 && norm2(b - a) <= reach * reach, a, fn);
  }

  // p is in the arena and at least `c` metres from every wall and obstacle.
  bool has_clearance(Vec2 p, double c) const;
  // Distance in metres from p to the nearest wall or obstacle boundary
  // (negative when p is inside an obstacle or outside the arena).
  double clearance(Vec2 p) const;

 private:
  // The index's list for p when `listed` (and the index is built), else every obstacle.
  template <class Fn>
  void for_each_listed_or_all(bool listed, Vec2 p, Fn&& fn) const {
    if (listed && obstacle_index.size() == obstacles.size()) {
      for (const std::int32_t k : obstacle_index.near(p)) fn(obstacles[k]);
    } else {
      for (const Obstacle& o : obstacles) fn(o);
    }
  }
  SweptMove sweep_with_contacts(Vec2 p, Vec2 q, double radius) const;
};

}  // namespace entrap

ENTRAP_PUBLIC_END
