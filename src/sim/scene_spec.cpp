#include "entrap/scene_spec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "entrap/params.hpp"
#include "internal/format.hpp"

namespace entrap {

bool SpecSource::overrides(const std::string& path) const {
  for (const auto& o : overridden) {
    if (path == o || path.rfind(o + ".", 0) == 0 || path.rfind(o + "[", 0) == 0) return true;
    // A map made only to hold an overridden key ("nope" of --set nope.x=1).
    if (!path.empty() && o.rfind(path + ".", 0) == 0 && !marks.count(path) && file_of(path) == file && !has_mark_below(path)) return true;
  }
  return false;
}

bool SpecSource::has_mark_below(const std::string& path) const {
  const auto it = marks.lower_bound(path + ".");
  return it != marks.end() && it->first.rfind(path + ".", 0) == 0;
}

std::string SpecSource::file_of(const std::string& path) const {
  for (std::string p = path; !p.empty();) {
    if (const auto it = overlaid.find(p); it != overlaid.end()) return it->second;
    const size_t cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
  }
  return file;
}

ScenarioError SpecSource::error(const std::string& path, const std::string& message) const {
  // A value given with --set has no place in the file: name the option instead.
  if (overrides(path)) return ScenarioError("--set", 0, 0, path, message);
  // The path's own place, else its nearest parent's ("a.b[2].c", "a.b[2]", "a.b", "a").
  for (std::string p = path; !p.empty();) {
    if (const auto it = marks.find(p); it != marks.end())
      return ScenarioError(file_of(p), it->second.first, it->second.second, path, message);
    const size_t cut = p.find_last_of(".[");
    p = cut == std::string::npos ? std::string() : p.substr(0, cut);
  }
  return ScenarioError(file_of(path), 0, 0, path, message);
}

void SpecSource::fail(const std::string& path, const std::string& message) const { throw error(path, message); }

Scene scene_fields(const SceneSpec& spec) {
  Scene s;
  s.name = spec.name;
  s.preset = spec.preset;
  s.sectors = spec.sectors;
  s.steps = spec.steps;
  s.seed = spec.seed;
  s.arena = spec.arena;
  s.control_period = spec.control_period;
  s.agent = spec.agent;
  s.agent_placement = spec.agent_placement;
  s.target_motion = spec.target_motion;
  s.target_placement = spec.target_placement;
  s.sensing = spec.sensing;
  s.failures = spec.failures;
  s.controller = spec.controller;
  // The shapes as given (no boxes, either orientation): a factory may size
  // what it keeps per obstacle.
  for (const auto& shape : spec.obstacles) s.obstacles.push_back(Obstacle{shape, Box{}});
  // An empty region means the whole arena.
  const Box whole{{0.0, 0.0}, {s.arena.width, s.arena.height}};
  for (Box* b : {&s.agent_placement.region, &s.target_placement.region})
    if (b->lo == Vec2{} && b->hi == Vec2{}) *b = whole;
  return s;
}

std::shared_ptr<const Scene> compile_scene(const SceneSpec& spec) {
  static const SpecSource made_in_code;
  const SpecSource& src = spec.source ? *spec.source : made_in_code;
  auto fail = [&](const std::string& path, const std::string& message) { src.fail(path, message); };
  // A number in its range, with the scenario reader's wording.
  auto check = [&](const std::string& path, double v, Range range) {
    if (!std::isfinite(v)) fail(path, "must be a finite number " + range.describe() + ", got " + format_number(v));
    if (!range.contains(v)) fail(path, "must be " + range.describe() + ", got " + format_number(v));
  };
  auto point = [&](const std::string& path, Vec2 p) {
    check(path, p.x, Range::any());
    check(path, p.y, Range::any());
  };
  auto scene = std::make_shared<Scene>(scene_fields(spec));
  Scene& s = *scene;
  s.obstacles.clear();  // checked and oriented below
  const std::string arena_text = "[0, " + format_number(s.arena.width) + "] x [0, " + format_number(s.arena.height) + "]";

  if (spec.steps < 1) fail("steps", "must be an integer in [1, 1000000000], got " + std::to_string(spec.steps));
  check("arena.width", s.arena.width, {0.0, 1e7, true, false});
  check("arena.height", s.arena.height, {0.0, 1e7, true, false});

  // Obstacles: simple polygons, stored counter-clockwise; everything inside the arena.
  for (size_t i = 0; i < spec.obstacles.size(); ++i) {
    const std::string at = "obstacles[" + std::to_string(i) + "]";
    Obstacle o;
    if (const Circle* c = std::get_if<Circle>(&spec.obstacles[i])) {
      point(at + ".circle.center", c->center);
      check(at + ".circle.radius", c->radius, Range::positive());
      o.shape = *c;
      o.box = bounding_box(*c);
    } else {
      Polygon p = std::get<Polygon>(spec.obstacles[i]);
      for (size_t k = 0; k < p.vertices.size(); ++k) point(at + ".polygon[" + std::to_string(k) + "]", p.vertices[k]);
      if (const auto defect = polygon_defect(p.vertices)) fail(at + ".polygon", *defect);
      if (signed_area(p.vertices) < 0.0) std::reverse(p.vertices.begin(), p.vertices.end());
      o.box = bounding_box(p);
      o.shape = std::move(p);
    }
    if (o.box.lo.x < 0 || o.box.lo.y < 0 || o.box.hi.x > s.arena.width || o.box.hi.y > s.arena.height)
      fail(at + (std::holds_alternative<Circle>(o.shape) ? ".circle" : ".polygon"), "the obstacle reaches outside the arena " + arena_text);
    s.obstacles.push_back(std::move(o));
  }
  check("time.control_period", s.control_period, Range::non_negative());

  // Sensing.
  check("sensing.position_noise", s.sensing.position_noise, Range::non_negative());
  check("sensing.heading_noise", s.sensing.heading_noise, Range::non_negative());
  if (s.sensing.latency < 0 || s.sensing.latency > 1000)
    fail("sensing.latency", "must be an integer in [0, 1000], got " + std::to_string(s.sensing.latency));
  check("sensing.loss", s.sensing.loss, {0.0, 1.0, false, true});
  // (Infinite: the default, every agent knows every target and count.)
  if (!(s.sensing.target_range > 0.0))
    fail("sensing.target_range", "must be a number > 0 (metres), got " + format_number(s.sensing.target_range));
  if (!(s.sensing.comm_range > 0.0))
    fail("sensing.comm_range", "must be a number > 0 (metres), got " + format_number(s.sensing.comm_range));
  if (s.sensing.hops < 1 || s.sensing.hops > 1000)
    fail("sensing.hops", "must be an integer in [1, 1000], got " + std::to_string(s.sensing.hops));
  check("sensing.search_speed", s.sensing.search_speed, Range::non_negative());
  if (s.sensing.local() && s.sensing.active())
    fail("sensing.target_range",
         "local information (target_range, comm_range) cannot be combined with the tracker model (position_noise, heading_noise, "
         "latency, loss) yet; use one or the other");

  // Agents: the model, then the placement.
  const AgentModel& m = s.agent;
  if (m.kind == AgentKind::differential) {
    if (!(s.control_period > 0.0))
      fail("agents.model", "the differential model needs time.control_rate (Hz), so that wheel speeds in steps/s become metres per step");
    const DiffDriveParams& d = m.drive;
    check("agents.drive.wheel_radius", d.wheel_radius, Range::positive());
    check("agents.drive.wheel_separation", d.wheel_separation, Range::positive());
    check("agents.drive.steps_per_turn", d.steps_per_turn, Range::positive());
    check("agents.drive.max_wheel_speed", d.max_wheel_speed, {0.0, 32767.0, true, false});
    check("agents.drive.heading_gain", d.heading_gain, {0.0, 1.0, true, false});
    check("agents.drive.wheel_noise", d.wheel_noise, Range::closed(0.0, 1.0));
  }
  check("agents.radius", m.radius, Range::positive());
  check("agents.v_limit", m.v_limit, Range::positive());
  check("agents.a_max", m.a_max, Range::positive());
  AgentPlacement& ap = s.agent_placement;
  if (ap.positions.empty() && (ap.count < 1 || ap.count > 100000000))
    fail("agents.count", "must be an integer in [1, 100000000], got " + std::to_string(ap.count));
  for (size_t k = 0; k < ap.positions.size(); ++k) point("agents.positions[" + std::to_string(k) + "]", ap.positions[k]);
  check("agents.min_spacing", ap.min_spacing, Range::non_negative());
  check("agents.clearance", ap.clearance, Range::non_negative());
  // Regions: non-empty, inside the arena.
  auto region = [&](const std::string& at, const Box& b) {
    point(at + ".min", b.lo);
    point(at + ".max", b.hi);
    if (!(b.lo.x < b.hi.x && b.lo.y < b.hi.y)) fail(at + ".max", "must be above and to the right of min (the region is empty)");
    if (b.lo.x < 0 || b.lo.y < 0 || b.hi.x > s.arena.width || b.hi.y > s.arena.height)
      fail(at, "the region must lie inside the arena " + arena_text);
  };
  region("agents.region", ap.region);
  // Failures.
  const FailureModel& fm = s.failures;
  const int agents = ap.positions.empty() ? ap.count : static_cast<int>(ap.positions.size());
  for (size_t k = 0; k < fm.ids.size(); ++k) {
    if (fm.ids[k] < 0 || fm.ids[k] >= agents)
      fail("agents.failures.ids[" + std::to_string(k) + "]",
           "must be an agent id in [0, " + std::to_string(agents - 1) + "], got " + std::to_string(fm.ids[k]));
    for (size_t j = 0; j < k; ++j)
      if (fm.ids[j] == fm.ids[k])
        fail("agents.failures.ids[" + std::to_string(k) + "]", "lists agent " + std::to_string(fm.ids[k]) + " twice");
  }
  check("agents.failures.fraction", fm.fraction, Range::closed(0.0, 1.0));
  check("agents.failures.probability", fm.probability, Range::closed(0.0, 1.0));
  if (fm.at_step < 0) fail("agents.failures.at_step", "must be a step >= 0, got " + std::to_string(fm.at_step));
  if (fm.active() && s.sensing.active())
    fail("agents.failures", "failures cannot be combined with the tracker model (position_noise, heading_noise, latency, loss) yet");

  // Targets: their motion, then their placement.
  const TargetMotion& tm = s.target_motion;
  check("targets.speed", tm.speed, Range::non_negative());
  check("targets.beta", tm.beta, {0.0, 2.0, true, true});
  check("targets.flight_scale", tm.flight_scale, Range::positive());
  check("targets.max_flight", tm.max_flight, Range::non_negative());
  check("targets.clearance", tm.clearance, Range::non_negative());
  if (tm.kind != TargetMotionKind::stationary && tm.clearance < 0.5 * tm.speed)
    fail("targets.clearance", "must be at least half of targets.speed (" + format_number(0.5 * tm.speed) +
                                  " m) so that no step can cross a thin obstacle, got " + format_number(tm.clearance));
  if (tm.max_flight > 0.0 && tm.max_flight < tm.speed)
    fail("targets.max_flight", "must be 0 (the arena diagonal) or at least targets.speed (" + format_number(tm.speed) + " m), got " +
                                   format_number(tm.max_flight));
  const TargetPlacement& tp = s.target_placement;
  if (tp.targets.empty()) fail("targets.count", "must be an integer in [1, 10000], got 0");
  for (size_t k = 0; k < tp.targets.size(); ++k) {
    if (tp.targets[k].position) point("targets.positions[" + std::to_string(k) + "]", *tp.targets[k].position);
    check("targets.priorities[" + std::to_string(k) + "]", tp.targets[k].priority, Range::any());
  }
  region("targets.region", tp.region);

  if (!s.controller) fail("controller", "a scene needs a controller (a registered one's factory, or a program's own)");
  s.finalize();
  return scene;
}

}  // namespace entrap
