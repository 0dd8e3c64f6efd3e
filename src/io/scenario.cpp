#include "entrap/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "entrap/controller.hpp"
#include "entrap/scene_spec.hpp"
#include "internal/format.hpp"
#include "internal/param_front.hpp"

namespace entrap {

namespace {

// Applies one "a.b.c=value" override to the YAML tree; returns the key path.
std::string apply_override(YAML::Node& root, const std::string& spec) {
  const KeyAssignment set = parse_key_assignment("--set", spec, "value", "agents.count=20");
  const std::string& path = set.path;
  const std::string& text = set.value;
  const std::vector<std::string>& keys = set.keys;
  YAML::Node value;
  check_quotes(text, "--set " + path);
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--set " + path, 0, 0, path, "the value is not valid YAML: " + e.msg);
  }
  YAML::Node cur = root;
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string& k = keys[i];
    const bool last = i + 1 == keys.size();
    if (cur.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(k.c_str(), &end, 10);
      if (*end != '\0' || idx < 0 || static_cast<size_t>(idx) >= cur.size())
        throw ScenarioError("--set " + path, 0, 0, path,
                            "'" + k + "' is not an index of the list (it has " + std::to_string(cur.size()) + " items)");
      if (last) {
        cur[static_cast<size_t>(idx)] = value;
        return path;
      }
      YAML::Node next = cur[static_cast<size_t>(idx)];
      cur.reset(next);
      continue;
    }
    if (cur.IsScalar()) throw ScenarioError("--set " + path, 0, 0, path, "'" + keys[i - 1] + "' holds a value, not a map of keys");
    if (last) {
      cur[k] = value;
      return path;
    }
    YAML::Node next = cur[k];
    cur.reset(next);
  }
  return path;
}

// Merges the overlay map `overlay` into the map `base`: maps key by key,
// anything else replaced whole; each replaced key path is noted as the
// overlay's (`file`), for messages.
void merge_overlay(YAML::Node base, const YAML::Node& overlay, const std::string& path, const std::string& file, SourceInfo& source) {
  for (auto it = overlay.begin(); it != overlay.end(); ++it) {
    if (!it->first.IsScalar()) {
      const YAML::Mark m = it->first.Mark();
      throw ScenarioError(file, m.line + 1, m.column + 1, path, "a key must be a plain name");
    }
    const std::string key = it->first.Scalar();
    const std::string p = path.empty() ? key : path + "." + key;
    YAML::Node b = base[key];
    if (it->second.IsMap() && b.IsDefined() && b.IsMap()) {
      merge_overlay(b, it->second, p, file, source);
    } else {
      base[key] = it->second;
      source.overlaid[p] = file;
    }
  }
}

// A region {min, max} (checked by compile_scene), or `def` when absent.
Box read_region(ParamReader& parent, const char* key, Box def) {
  if (!parent.has(key)) {
    parent.child(key);  // records nothing read; fill the default below
    return def;
  }
  ParamReader r = parent.child(key);
  const Vec2 lo = r.point("min");
  const Vec2 hi = r.point("max");
  r.finish();
  return {lo, hi};
}

void record_region(Json& out, Box b) { out = {{"min", {b.lo.x, b.lo.y}}, {"max", {b.hi.x, b.hi.y}}}; }

// One obstacle's shape (checked and oriented by compile_scene).
std::variant<Circle, Polygon> read_obstacle(ParamReader& r) {
  const bool circle = r.has("circle");
  const bool polygon = r.has("polygon");
  if (circle == polygon) r.fail("", "an obstacle is exactly one of 'circle: {center: [x, y], radius: r}' or 'polygon: [[x, y], ...]'");
  std::variant<Circle, Polygon> shape;
  if (circle) {
    ParamReader c = r.child("circle");
    shape = Circle{c.point("center"), c.number("radius", Range::positive())};
    c.finish();
  } else {
    shape = Polygon{r.points("polygon")};
  }
  r.finish();
  return shape;
}

// The wheels of the differential model, E-puck2 values by default.
void read_drive(ParamReader r, DiffDriveParams& d) {
  d.wheel_radius = r.number("wheel_radius", d.wheel_radius, Range::positive());
  d.wheel_separation = r.number("wheel_separation", d.wheel_separation, Range::positive());
  d.steps_per_turn = r.number("steps_per_turn", d.steps_per_turn, Range::positive());
  d.max_wheel_speed = r.number("max_wheel_speed", d.max_wheel_speed, {0.0, 32767.0, true, false});
  d.heading_gain = r.number("heading_gain", d.heading_gain, {0.0, 1.0, true, false});
  d.wheel_noise = r.number("wheel_noise", d.wheel_noise, Range::closed(0.0, 1.0));
  r.finish();
}

// Agents that break down: who (ids, fraction) at which step, or a
// probability per step; and what a failed agent becomes.
void read_failures(ParamReader r, FailureModel& f) {
  f.mode = r.choice("mode", "stop", {"stop", "vanish"}) == "vanish" ? FailureMode::vanish : FailureMode::stop;
  // ids and fraction are read (and recorded) only when given, so that the
  // resolved scenario reads back to itself.
  const bool scheduled = r.has("ids") || r.has("fraction");
  if (r.has("ids"))
    for (const double v : r.numbers("ids", Range::non_negative())) {
      if (v != std::floor(v) || v > 1e8) r.fail("ids", "must list whole agent ids, got " + format_number(v));
      f.ids.push_back(static_cast<std::int32_t>(v));
    }
  if (r.has("fraction")) f.fraction = r.number("fraction", f.fraction, Range::closed(0.0, 1.0));
  if (scheduled)
    f.at_step = r.integer("at_step", f.at_step, 0, 1000000000);
  else if (r.has("at_step"))
    r.fail("at_step", "applies to ids and fraction; give one of them, or use probability alone");
  f.probability = r.number("probability", f.probability, Range::closed(0.0, 1.0));
  // (fraction: 0 or probability: 0 is a study's baseline: failures on, none fails.)
  if (!scheduled && !r.has("probability")) r.fail("", "fails no agent: give ids or fraction (with at_step), or probability");
  f.enabled = true;
  r.finish();
}

void read_agents(ParamReader r, SceneSpec& s) {
  AgentModel& m = s.agent;
  const std::string model = r.choice("model", "holonomic", {"holonomic", "differential"});
  m.kind = model == "differential" ? AgentKind::differential : AgentKind::holonomic;
  if (m.kind == AgentKind::differential) {
    // (Without time.control_rate compile_scene rejects the model.)
    if (r.has("a_max"))
      r.fail("a_max", "applies to the holonomic model only (an E-puck2 has no acceleration ramp; remove it or use model: holonomic)");
    read_drive(r.child("drive"), m.drive);
    m.radius = r.number("radius", 0.035, Range::positive());
    // By default the speed limit is what the wheels allow.
    m.v_limit = r.number("v_limit", m.drive.max_forward_speed() * s.control_period, Range::positive());
  } else {
    if (r.has("drive")) r.fail("drive", "applies to model: differential only");
    m.radius = r.number("radius", m.radius, Range::positive());
    m.v_limit = r.number("v_limit", m.v_limit, Range::positive());
    m.a_max = r.number("a_max", m.a_max, Range::positive());
  }
  // What walls stop: the body, or (preset paper) the centre as in the paper.
  m.extent = r.choice("extent", s.preset == Preset::paper ? "point" : "disc", {"disc", "point"}) == "point" ? AgentExtent::point
                                                                                                            : AgentExtent::disc;
  AgentPlacement& pl = s.agent_placement;
  const bool explicit_positions = r.has("positions");
  if (explicit_positions && r.has("count")) r.fail("count", "give either count (random placement) or positions, not both");
  if (explicit_positions) {
    pl.positions = r.points("positions");
    if (pl.positions.empty()) r.fail("positions", "must list at least one agent position");
    r.allow("count");
  } else {
    pl.count = static_cast<int>(r.integer("count", 12, 1, 100000000));
  }
  pl.region = read_region(r, "region", {{0, 0}, {s.arena.width, s.arena.height}});
  // Robot-sized defaults for the differential model (its scenes are metres across).
  const bool robot = m.kind == AgentKind::differential;
  pl.min_spacing = r.number("min_spacing", robot ? 4.0 * m.radius : std::max(2.0, 4.0 * m.radius), Range::non_negative());
  pl.clearance = r.number("clearance", robot ? 2.0 * m.radius : 2.0, Range::non_negative());
  if (r.has("failures")) read_failures(r.child("failures"), s.failures);
  r.finish();
}

void read_targets(ParamReader r, SceneSpec& s, Json& out) {
  TargetMotion& m = s.target_motion;
  TargetPlacement& pl = s.target_placement;
  const std::string motion = r.choice("motion", "levy", {"levy", "stationary", "evade"});
  m.kind = motion == "levy" ? TargetMotionKind::levy : motion == "evade" ? TargetMotionKind::evade : TargetMotionKind::stationary;
  // The fleeing rule's one parameter, read only for evasive targets.
  if (m.kind == TargetMotionKind::evade) {
    ParamReader e = r.child("evade");
    m.perception_radius = e.number("perception_radius", m.perception_radius, Range::positive());
    e.finish();
  } else if (r.has("evade")) {
    r.fail("evade", "is read only with motion: evade");
  }
  m.speed = r.number("speed", m.speed, Range::non_negative());
  m.beta = r.number("beta", m.beta, {0.0, 2.0, true, true});
  m.flight_scale = r.number("flight_scale", m.flight_scale, Range::positive());
  m.max_flight = r.number("max_flight", m.max_flight, Range::non_negative());
  m.clearance = r.number("clearance", m.clearance, Range::non_negative());
  std::vector<Vec2> positions;
  const bool explicit_positions = r.has("positions");
  int count = 0;
  if (explicit_positions && r.has("count")) r.fail("count", "give either count (random placement) or positions, not both");
  if (explicit_positions) {
    positions = r.points("positions");
    if (positions.empty()) r.fail("positions", "must list at least one target position");
    count = static_cast<int>(positions.size());
    r.allow("count");
  } else {
    count = static_cast<int>(r.integer("count", 1, 1, 10000));
  }
  std::vector<double> priorities = r.numbers("priorities", Range::any());
  if (!priorities.empty() && static_cast<int>(priorities.size()) != count)
    r.fail("priorities", "must have one value per target (" + std::to_string(count) + "), got " + std::to_string(priorities.size()));
  if (priorities.empty()) {
    priorities.assign(count, 0.0);
    out["priorities"] = priorities;
  }
  pl.region = read_region(r, "region", {{0, 0}, {s.arena.width, s.arena.height}});
  record_region(out["region"], pl.region);
  r.finish();
  for (int k = 0; k < count; ++k) {
    TargetSpec t;
    if (explicit_positions) t.position = positions[k];
    t.priority = priorities[k];
    pl.targets.push_back(t);
  }
}

void read_controller(ParamReader r, SceneSpec& s) {
  // Factories see the scene read so far (its fields, unchecked).
  const Scene fields = scene_fields(s);
  const std::vector<ControllerEntry> entries = controller_registry();
  std::vector<std::string> names;
  for (const auto& e : entries) names.push_back(e.name);
  const std::string chosen = r.choice("name", "agent", names);
  // Every controller block present is validated; the chosen one is also
  // resolved with all its defaults.
  for (const auto& e : entries) {
    if (e.name != chosen && !r.has(e.name)) continue;
    ParamReader block = r.child(e.name);
    auto c = e.create(block, fields);
    if (e.name == chosen) s.controller = std::move(c);
  }
  r.finish();
}

}  // namespace

LoadedScenario parse_scenario(const std::string& text, const std::string& file, const std::vector<std::string>& overrides,
                              const std::vector<std::string>& overlays) {
  YAML::Node root = parse_yaml(text, file);
  auto source = std::make_shared<SourceInfo>();
  source->file = file;
  // Overlay files first, in order, then the --set overrides.
  for (const auto& path : overlays) {
    const YAML::Node overlay = parse_yaml(read_scenario_text(path, "overlay"), path);
    if (!overlay.IsMap()) throw ScenarioError(path, 1, 1, "", "an overlay must be a map of scenario keys (as in a scenario file)");
    merge_overlay(root, overlay, "", path, *source);
  }
  for (const auto& o : overrides) source->overridden.insert(apply_override(root, o));

  // The file fills a spec (types and ranges checked here, at their line and
  // column); compile_scene checks the rest and builds the scene.
  LoadedScenario out;
  SceneSpec s;
  s.source = source;
  ParamReader top = yaml_reader(root, "", source, &out.resolved);
  s.name = top.text("name", std::filesystem::path(file).stem().string());
  // (Before every block whose defaults it chooses.)
  s.preset = top.choice("preset", "entrap", {"entrap", "paper"}) == "paper" ? Preset::paper : Preset::entrap;
  top.text("description", "");
  s.steps = top.integer("steps", 1000, 1, 1000000000);
  s.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  {
    ParamReader a = top.child("arena");
    // At most 10,000 km a side: squared distances stay far from overflow.
    s.arena.width = a.number("width", 250.0, {0.0, 1e7, true, false});
    s.arena.height = a.number("height", 250.0, {0.0, 1e7, true, false});
    a.finish();
  }
  for (ParamReader& o : top.children("obstacles")) s.obstacles.push_back(read_obstacle(o));
  if (!top.has("obstacles")) out.resolved["obstacles"] = Json::array();
  {
    // Seconds per step: only needed to talk in seconds (and by the wheels).
    ParamReader t = top.child("time");
    if (t.has("control_rate")) s.control_period = 1.0 / t.number("control_rate", Range::positive());
    t.finish();
  }
  {
    ParamReader m = top.child("sensing");
    SensingModel& sm = s.sensing;
    sm.position_noise = m.number("position_noise", sm.position_noise, Range::non_negative());
    sm.heading_noise = m.number("heading_noise", sm.heading_noise, Range::non_negative());
    sm.latency = static_cast<int>(m.integer("latency", sm.latency, 0, 1000));
    sm.loss = m.number("loss", sm.loss, {0.0, 1.0, false, true});
    // Local information: read (and so recorded in the resolved scenario)
    // only when given, so that scenarios without it resolve as before.
    if (m.has("target_range")) sm.target_range = m.number("target_range", Range::positive());
    if (m.has("comm_range")) sm.comm_range = m.number("comm_range", Range::positive());
    if (sm.local()) {
      sm.hops = static_cast<int>(m.integer("hops", sm.hops, 1, 1000));
      sm.search_speed = m.number("search_speed", sm.search_speed, Range::non_negative());
    } else {
      for (const char* key : {"hops", "search_speed"})
        if (m.has(key)) m.fail(key, "is read only with sensing.target_range or sensing.comm_range");
    }
    m.finish();
  }
  read_agents(top.child("agents"), s);
  record_region(out.resolved["agents"]["region"], s.agent_placement.region);
  read_targets(top.child("targets"), s, out.resolved["targets"]);
  // (The metrics before the controller: its share rule aims at the sectors.)
  {
    ParamReader m = top.child("metrics");
    IndicatorParams& ip = out.indicators;
    ip.count_radius = m.number("count_radius", ip.count_radius, Range::positive());
    ip.sectors = static_cast<int>(m.integer("sectors", ip.sectors, 1, 360));
    ip.sector_radius = m.number("sector_radius", ip.sector_radius, Range::positive());
    ip.body_radius = s.agent.radius;
    ip.seconds_per_step = s.control_period;
    ip.failures = s.failures.active();
    m.finish();
  }
  s.sectors = out.indicators.sectors;
  read_controller(top.child("controller"), s);
  top.finish();
  out.scene = compile_scene(s);
  out.source = file;
  out.where = source;
  return out;
}

ScenarioError LoadedScenario::located(const PlacementError& e) const {
  return where ? where->error(e.path(), e.message()) : ScenarioError(source, 0, 0, e.path(), e.message());
}

State LoadedScenario::initial_state_checked(std::uint64_t seed) const {
  try {
    return initial_state(*scene, seed);
  } catch (const PlacementError& e) {
    throw located(e);
  }
}

LoadedScenario load_scenario(const std::string& name_or_path, const std::vector<std::string>& overrides,
                             const std::vector<std::string>& overlays) {
  if (const BuiltinScenario* b = find_builtin(name_or_path))
    return parse_scenario(std::string(b->text), "builtin:" + b->name, overrides, overlays);
  std::error_code ec;
  if (!std::filesystem::exists(name_or_path, ec)) {
    std::vector<std::string> names;
    for (const auto& b : builtin_scenarios()) names.push_back(b.name);
    const std::string near = closest_word(name_or_path, names);
    throw ScenarioError(
        name_or_path, 0, 0, "",
        "no such file or built-in scenario" + (near.empty() ? std::string() : "; did you mean '" + near + "'?") + " (see `entrap list`)");
  }
  return parse_scenario(read_scenario_text(name_or_path, "scenario"), name_or_path, overrides, overlays);
}

std::string read_scenario_text(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw ScenarioError(path, 0, 0, "", "is a folder, not " + std::string(what == "overlay" ? "an " : "a ") + what + " file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > max_scenario_bytes)
    throw ScenarioError(path, 0, 0, "",
                        "is " + std::to_string(size / (1024 * 1024)) + " MiB; " + what + " files are limited to " +
                            std::to_string(max_scenario_bytes / (1024 * 1024)) +
                            " MiB (long lists of positions belong in fewer, larger obstacles or a generated scene)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path, 0, 0, "", "cannot read the " + what + " file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (ss.str().size() > max_scenario_bytes)
    throw ScenarioError(path, 0, 0, "", what + " files are limited to " + std::to_string(max_scenario_bytes / (1024 * 1024)) + " MiB");
  return ss.str();
}

const BuiltinScenario* find_builtin(std::string_view name) {
  for (const auto& b : builtin_scenarios())
    if (b.name == name) return &b;
  return nullptr;
}

std::string builtin_description(const BuiltinScenario& b) {
  try {
    const YAML::Node n = YAML::Load(std::string(b.text));
    if (n["description"]) {
      std::string d = n["description"].Scalar();
      return d.substr(0, d.find('\n'));
    }
  } catch (const YAML::Exception&) {
  }
  return "";
}

}  // namespace entrap
