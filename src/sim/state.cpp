#include "entrap/state.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>

#include "entrap/controller.hpp"
#include "entrap/geometry.hpp"
#include "internal/format.hpp"
#include "sim/events.hpp"

namespace entrap {

namespace {

// Coverage at which random sequential placement of disks jams (about 0.547).
constexpr double jamming_coverage = 0.547;

// A grid of already placed agents over a box, for the spacing test: cells
// of at least the spacing (so a closer agent lies in one of the nine
// cells around a point), no more than about max(4 n, 1024) of them
// (larger cells then); each cell a list through the points. Points
// outside the box go to its edge cells (the clamp keeps neighbours in
// neighbouring cells). The answers do not depend on the cells.
class SpacingGrid {
 public:
  SpacingGrid(Box box, double spacing, int points) : lo_(box.lo) {
    const double w = std::max(box.hi.x - box.lo.x, 0.0), h = std::max(box.hi.y - box.lo.y, 0.0);
    const double max_cells = std::max(4.0 * points, 1024.0);
    inv_ = 1.0 / cell_side(w, h, std::max(spacing, 1e-3), max_cells);
    nx_ = static_cast<int>(w * inv_) + 1;
    ny_ = static_cast<int>(h * inv_) + 1;
    head_.assign(static_cast<size_t>(nx_) * ny_, -1);
    next_.reserve(points);
    points_.reserve(points);
  }
  bool far_from_all(Vec2 p, double spacing) const {
    const int cx = column(p.x), cy = row(p.y);
    const double s2 = spacing * spacing;
    for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x)
        for (int q = head_[static_cast<size_t>(y) * nx_ + x]; q >= 0; q = next_[q])
          if (norm2(points_[q] - p) < s2) return false;
    return true;
  }
  void add(Vec2 p) {
    std::int32_t& h = head_[static_cast<size_t>(row(p.y)) * nx_ + column(p.x)];
    next_.push_back(h);
    h = static_cast<std::int32_t>(points_.size());
    points_.push_back(p);
  }

 private:
  int column(double x) const { return clamp_cell((x - lo_.x) * inv_, nx_); }
  int row(double y) const { return clamp_cell((y - lo_.y) * inv_, ny_); }
  Vec2 lo_;
  double inv_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<std::int32_t> head_, next_;  // per cell: its last point (-1: none); per point: the one before it in its cell
  std::vector<Vec2> points_;
};

void place_agents(const Scene& scene, std::uint64_t seed, State& s) {
  const AgentPlacement& pl = scene.agent_placement;
  const int n = scene.agent_count();
  std::vector<Vec2> pos;
  pos.reserve(n);
  if (!pl.positions.empty()) {
    // Explicit positions are checked, never moved.
    const double spacing = 2.0 * scene.agent.radius;
    SpacingGrid grid(Box{{0.0, 0.0}, {scene.arena.width, scene.arena.height}}, spacing, n);
    for (int i = 0; i < n; ++i) {
      const Vec2 p = pl.positions[i];
      const std::string key = "agents.positions[" + std::to_string(i) + "]";
      if (!scene.arena.contains(p))
        throw PlacementError(key, "point (" + format_number(p.x) + ", " + format_number(p.y) + ") is outside the arena");
      if (!scene.is_free(p))
        throw PlacementError(key, "point (" + format_number(p.x) + ", " + format_number(p.y) + ") is inside an obstacle");
      // On an obstacle's boundary every move would touch it (and be held).
      if (!scene.segment_clear(p, p))
        throw PlacementError(key, "point (" + format_number(p.x) + ", " + format_number(p.y) +
                                      ") is on an obstacle's boundary (allowed: a point off it, in free space)");
      // The whole body in free space: its centre at least a radius from every wall and obstacle.
      if (!scene.has_clearance(p, scene.agent.radius))
        throw PlacementError(key, "the body at (" + format_number(p.x) + ", " + format_number(p.y) +
                                      ") overlaps a wall or an obstacle (allowed: its centre at least agents.radius, " +
                                      format_number(scene.agent.radius) + " m, from every wall and obstacle)");
      if (!grid.far_from_all(p, spacing))
        throw PlacementError(key, "agent overlaps an earlier agent (bodies of radius " + format_number(scene.agent.radius) + " m)");
      grid.add(p);
      pos.push_back(p);
    }
  } else {
    const Box r = pl.region;
    const double area = (r.hi.x - r.lo.x) * (r.hi.y - r.lo.y);
    const double disk = std::numbers::pi * 0.25 * pl.min_spacing * pl.min_spacing;
    const double holds = std::floor(jamming_coverage * area / std::max(disk, 1e-300));
    if (pl.min_spacing > 0.0 && n > holds)
      throw PlacementError("agents.count", std::to_string(n) + " agents do not fit in the placement region: at min_spacing " +
                                               format_number(pl.min_spacing) + " m it holds about " + format_number(holds) +
                                               " (allowed: fewer agents, a larger region or a smaller min_spacing)");
    Rng rng(stream_seed(seed, stream_agent_placement));
    SpacingGrid grid(r, pl.min_spacing, n);
    // The whole body in free space, whatever agents.clearance says (the same draws when it is at least the radius).
    const double clearance = std::max(pl.clearance, scene.agent.radius);
    const std::int64_t max_tries = 1000 + 200 * static_cast<std::int64_t>(n);
    std::int64_t tries = 0;
    while (static_cast<int>(pos.size()) < n) {
      if (++tries > max_tries)
        throw PlacementError("agents.count", "could place only " + std::to_string(pos.size()) + " of " + std::to_string(n) +
                                                 " agents in the placement region with min_spacing " + format_number(pl.min_spacing) +
                                                 " m and clearance " + format_number(clearance) +
                                                 " m (allowed: fewer agents, a larger or freer region)");
      const Vec2 p{rng.uniform(r.lo.x, r.hi.x), rng.uniform(r.lo.y, r.hi.y)};
      if (!scene.has_clearance(p, clearance)) continue;
      if (pl.min_spacing > 0.0 && !grid.far_from_all(p, pl.min_spacing)) continue;
      grid.add(p);
      pos.push_back(p);
    }
  }
  s.x.resize(n);
  s.y.resize(n);
  for (int i = 0; i < n; ++i) {
    s.x[i] = pos[i].x;
    s.y[i] = pos[i].y;
  }
  s.vx.assign(n, 0.0);
  s.vy.assign(n, 0.0);
  s.target.assign(n, -1);
  s.id.resize(n);
  s.slot.resize(n);
  for (int i = 0; i < n; ++i) s.id[i] = s.slot[i] = i;
}

bool target_may_stand(const Scene& scene, Vec2 p) { return scene.has_clearance(p, scene.target_motion.clearance); }

void place_targets(const Scene& scene, std::uint64_t seed, State& s) {
  const auto& specs = scene.target_placement.targets;
  Rng rng(stream_seed(seed, stream_target_placement));
  const Box r = scene.target_placement.region;
  for (size_t k = 0; k < specs.size(); ++k) {
    TargetState t;
    t.rng = Rng(stream_seed(seed, stream_target_motion, k));
    if (specs[k].position) {
      t.position = *specs[k].position;
      if (!target_may_stand(scene, t.position))
        throw PlacementError("targets.positions[" + std::to_string(k) + "]", "target must be in the arena and at least " +
                                                                                 format_number(scene.target_motion.clearance) +
                                                                                 " m (targets.clearance) from every wall and obstacle");
    } else {
      bool placed = false;
      for (int tries = 0; tries < 100000 && !placed; ++tries) {
        const Vec2 p{rng.uniform(r.lo.x, r.hi.x), rng.uniform(r.lo.y, r.hi.y)};
        if (target_may_stand(scene, p)) {
          t.position = p;
          placed = true;
        }
      }
      if (!placed)
        throw PlacementError("targets.region", "no point of the region is " + format_number(scene.target_motion.clearance) +
                                                   " m (targets.clearance) from walls and obstacles");
    }
    s.targets.push_back(t);
  }
}

}  // namespace

State initial_state(const Scene& scene, std::uint64_t seed) {
  State s;
  place_agents(scene, seed, s);
  place_targets(scene, seed, s);
  const int mem = scene.controller ? scene.controller->memory_per_agent() : 0;
  s.memory.assign(static_cast<size_t>(mem) * s.x.size(), 0.0);
  s.seed = seed;
  if (scene.agent.kind == AgentKind::differential) {
    // Robots are put down facing any way.
    Rng rng(stream_seed(seed, stream_agent_heading));
    s.heading.resize(s.x.size());
    for (double& h : s.heading) h = wrap_angle(2.0 * std::numbers::pi * rng.uniform());
  }
  if (scene.failures.active()) {
    // The scheduled failures are known from the start: the listed ids, and
    // the fraction chosen by a partial shuffle of the ids (its own stream).
    const FailureModel& f = scene.failures;
    const int n = static_cast<int>(s.x.size());
    s.failed_at.assign(n, -1);
    for (const std::int32_t id : f.ids) s.failed_at[id] = f.at_step;
    const int chosen = static_cast<int>(std::floor(f.fraction * n + 0.5));
    if (chosen > 0) {
      std::vector<std::int32_t> order(n);
      for (int i = 0; i < n; ++i) order[i] = i;
      Rng rng(stream_seed(seed, stream_failures, 0));
      for (int i = 0; i < chosen; ++i) {
        const int j = i + static_cast<int>(rng.uniform() * (n - i));
        std::swap(order[i], order[std::min(j, n - 1)]);
        s.failed_at[order[i]] = f.at_step;
      }
    }
  }
  if (scene.sensing.local()) {
    // Nobody has a target yet: a first Levy leg is drawn when needed.
    s.search_goal.assign(s.x.size(), Vec2{});
    s.search_kind.assign(s.x.size(), search_levy);
    s.search_until.assign(s.x.size(), -1);
  }
  if (scene.sensing.active()) {
    // The ring holds latency + max_stale + 1 packets; all start empty.
    s.sensed.resize(static_cast<size_t>(scene.sensing.latency) + SensingModel::max_stale + 1);
    s.pose_age.assign(s.x.size(), 0);
  }
  s.seed = seed;
  apply_failures(scene, s);
  return s;
}

void apply_failures(const Scene& scene, State& s) {
  if (s.failed_at.empty()) return;
  const double p = scene.failures.probability;
  for (int id = 0; id < s.agent_count(); ++id) {
    std::int64_t& at = s.failed_at[id];
    if (at >= 0 && at < s.step) continue;  // failed earlier
    if (at != s.step && p > 0.0 && event_rng(s.seed, stream_failures, static_cast<std::uint64_t>(id) + 1, s.step).uniform() < p)
      at = s.step;
    if (at != s.step) continue;
    // It halts where it is and commits to nothing.
    const int k = s.slot[id];
    s.vx[k] = s.vy[k] = 0.0;
    s.target[k] = -1;
  }
}

CommLinks comm_links(const Scene& scene, const State& s) {
  const int n = s.agent_count();
  CommLinks l;
  l.start.assign(static_cast<size_t>(n) + 1, 0);
  const double r = scene.sensing.comm_range;
  if (!std::isfinite(r)) return l;
  const double r2 = r * r;
  // Every pair, by id: the studies' swarms are small (tens to hundreds).
  std::vector<std::vector<std::int32_t>> adj(n);
  for (int i = 0; i < n; ++i) {
    if (!s.working(i)) continue;
    const Vec2 pi = s.position_of(i);
    for (int j = i + 1; j < n; ++j)
      if (s.working(j) && norm2(s.position_of(j) - pi) < r2) {
        adj[i].push_back(j);
        adj[j].push_back(i);
      }
  }
  for (int i = 0; i < n; ++i) {
    std::sort(adj[i].begin(), adj[i].end());
    l.start[i + 1] = l.start[i] + static_cast<std::int32_t>(adj[i].size());
    l.to.insert(l.to.end(), adj[i].begin(), adj[i].end());
  }
  return l;
}

void known_targets(const Scene& scene, const State& s, const CommLinks& links, int agent, double count_radius, std::vector<TargetView>& out,
                   std::vector<std::int32_t>& scratch) {
  out.clear();
  const int n = s.agent_count();
  const SensingModel& sm = scene.sensing;
  const Vec2 p = s.position_of(agent);
  // The agents it hears from: within `hops` links (breadth first), itself
  // included; everyone working when comm_range is infinite.
  scratch.assign(static_cast<size_t>(2 * n), 0);
  std::int32_t* heard = scratch.data();  // 1 + hops from the agent, 0 unheard
  std::int32_t* queue = heard + n;
  int members = 0;
  if (!std::isfinite(sm.comm_range)) {
    for (int j = 0; j < n; ++j)
      if (s.working(j)) queue[members++] = j;
  } else {
    heard[agent] = 1;
    queue[members++] = agent;
    for (int head = 0; head < members; ++head) {
      const int i = queue[head];
      if (heard[i] > sm.hops) continue;
      for (int e = links.start[i]; e < links.start[i + 1]; ++e) {
        const int j = links.to[e];
        if (heard[j] != 0) continue;
        heard[j] = heard[i] + 1;
        queue[members++] = j;
      }
    }
  }
  const double cr2 = count_radius * count_radius;
  for (int t = 0; t < static_cast<int>(s.targets.size()); ++t) {
    const Vec2 tp = s.targets[t].position;
    if (!sm.knows(p, tp)) continue;
    TargetView v{t, tp, s.targets[t].velocity, scene.target_placement.targets[t].priority, 0, 0};
    for (int m = 0; m < members; ++m) {
      const int k = s.slot[queue[m]];
      v.committed += s.target[k] == t;
      // (As the step's count: agent minus target, squared.)
      const double dx = s.x[k] - tp.x, dy = s.y[k] - tp.y;
      if (cr2 > 0.0) v.nearby += dx * dx + dy * dy < cr2;
    }
    out.push_back(v);
  }
}

Rng event_rng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index, std::int64_t step) {
  return Rng(splitmix64(stream_seed(seed, stream, index) ^ splitmix64(static_cast<std::uint64_t>(step) + 0x51ed27a3ull)));
}

void move_target(const Scene& scene, TargetState& t) {
  const TargetMotion& m = scene.target_motion;
  if (m.kind == TargetMotionKind::stationary || m.speed <= 0.0) {
    t.velocity = {};
    return;
  }
  const double sigma = m.sigma_u;
  // A blocked flight (its next step ends too close to a boundary or
  // crosses one) ends; a new heading and length are drawn (up to 32 times).
  for (int attempt = 0; attempt < 32; ++attempt) {
    if (t.remaining <= 1e-9) {
      const double angle = 2.0 * std::numbers::pi * t.rng.uniform();
      t.heading = {std::cos(angle), std::sin(angle)};
      // (The longest flight found only when one is drawn: hypot is slow.)
      const double longest = m.max_flight > 0.0 ? m.max_flight : std::hypot(scene.arena.width, scene.arena.height);
      t.remaining = std::clamp(m.flight_scale * std::abs(mantegna_step(t.rng, m.beta, sigma)), m.speed, longest);
    }
    const double len = std::min(m.speed, t.remaining);
    const Vec2 next = t.position + t.heading * len;
    // The step's whole segment must be clear, not only where it ends (a
    // target with a small clearance could otherwise jump a thin wall).
    if (target_may_stand(scene, next) && scene.segment_clear(t.position, next)) {
      t.velocity = next - t.position;
      t.position = next;
      t.remaining -= len;
      return;
    }
    t.remaining = 0.0;
  }
  t.velocity = {};
}

void move_target(const Scene& scene, TargetState& t, const State& agents) {
  const TargetMotion& m = scene.target_motion;
  if (m.kind != TargetMotionKind::evade || m.speed <= 0.0) return move_target(scene, t);
  // The pursuers it sees, by agent id (an order that does not depend on slots).
  const double r2 = m.perception_radius * m.perception_radius;
  Vec2 push{};
  bool seen = false;
  const bool vanish = scene.failures.mode == FailureMode::vanish;
  for (int id = 0; id < agents.agent_count(); ++id) {
    if (vanish && !agents.working(id)) continue;  // gone from the run
    const Vec2 d = t.position - agents.position_of(id);
    const double d2 = norm2(d);
    if (d2 >= r2 || d2 <= 0.0) continue;
    push += d / d2;
    seen = true;
  }
  if (!seen || norm2(push) == 0.0) return move_target(scene, t);
  const Vec2 away = push / norm(push);
  t.remaining = 0.0;  // a new flight once it has got away
  for (int turn = 0; turn <= 6; ++turn)
    for (const int side : {1, -1}) {
      if (turn == 0 && side == -1) continue;
      const double a = side * turn * std::numbers::pi / 12.0;
      const Vec2 dir{away.x * std::cos(a) - away.y * std::sin(a), away.x * std::sin(a) + away.y * std::cos(a)};
      const Vec2 next = t.position + dir * m.speed;
      if (target_may_stand(scene, next) && scene.segment_clear(t.position, next)) {
        t.velocity = next - t.position;
        t.position = next;
        return;
      }
    }
  t.velocity = {};
}

std::uint64_t state_hash(const State& s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](std::uint64_t v) {
    for (int b = 0; b < 8; ++b) {
      h ^= (v >> (8 * b)) & 0xff;
      h *= 0x100000001b3ull;
    }
  };
  auto mixd = [&](double d) { mix(std::bit_cast<std::uint64_t>(d)); };
  mix(static_cast<std::uint64_t>(s.step));
  const int n = s.agent_count();
  const size_t mem = n > 0 ? s.memory.size() / n : 0;
  for (int i = 0; i < n; ++i) {
    const int k = s.slot[i];
    mixd(s.x[k]);
    mixd(s.y[k]);
    mixd(s.vx[k]);
    mixd(s.vy[k]);
    mix(static_cast<std::uint64_t>(static_cast<std::int64_t>(s.target[k])));
    for (size_t j = 0; j < mem; ++j) mixd(s.memory[k * mem + j]);
    if (!s.heading.empty()) mixd(s.heading[k]);
    if (!s.pose_age.empty()) mix(static_cast<std::uint64_t>(s.pose_age[i]));
  }
  // Failures and search, when the scene has them (by agent id).
  for (const std::int64_t f : s.failed_at) mix(static_cast<std::uint64_t>(f));
  for (size_t i = 0; i < s.search_kind.size(); ++i) {
    mixd(s.search_goal[i].x);
    mixd(s.search_goal[i].y);
    mix(static_cast<std::uint64_t>(s.search_kind[i]));
    mix(static_cast<std::uint64_t>(s.search_until[i]));
  }
  for (const auto& t : s.targets) {
    mixd(t.position.x);
    mixd(t.position.y);
    mixd(t.velocity.x);
    mixd(t.velocity.y);
  }
  return h;
}

}  // namespace entrap
