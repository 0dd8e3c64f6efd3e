// Stage 3 of the step: sensing. The sensing model's packets of measured
// poses (and a command computed from one, which the robot bridge uses
// too), the step values of what an agent knows under local information, and
// the search of an agent that knows no target (docs/guides/robustness.md).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/step_context.hpp"

namespace entrap {

namespace stage {

// The sensing model's packet of this step: every pose as the tracker
// measures it now (noise from the step's own stream, agents in id order,
// then targets).
void record_packet(const Scene& scene, State& s) {
  const SensingModel& m = scene.sensing;
  PoseSnapshot& p = s.sensed[static_cast<size_t>(s.step) % s.sensed.size()];
  const int n = s.agent_count();
  const int nt = static_cast<int>(s.targets.size());
  for (auto* v : {&p.x, &p.y, &p.vx, &p.vy}) v->resize(n);
  p.target.resize(n);
  p.heading.resize(s.heading.size());
  Rng rng = event_rng(s.seed, stream_pose_noise, 0, s.step);
  const double sd = m.position_noise, hd = m.heading_noise;
  for (int i = 0; i < n; ++i) {
    const int k = s.slot[i];
    p.x[i] = s.x[k] + (sd > 0.0 ? sd * rng.normal() : 0.0);
    p.y[i] = s.y[k] + (sd > 0.0 ? sd * rng.normal() : 0.0);
    p.vx[i] = s.vx[k];
    p.vy[i] = s.vy[k];
    p.target[i] = s.target[k];
    if (!s.heading.empty()) p.heading[i] = wrap_angle(s.heading[k] + (hd > 0.0 ? hd * rng.normal() : 0.0));
  }
  p.targets.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const Vec2 c = s.targets[t].position + (sd > 0.0 ? Vec2{sd * rng.normal(), sd * rng.normal()} : Vec2{});
    p.targets[t] = {t, c, s.targets[t].velocity, scene.target_placement.targets[t].priority, 0, 0};
  }
  complete_packet(scene, p);
}

// The step values of `known` for this step, from the thread's cache of the
// last lists met this step (agents near the same targets know the same;
// a bounded cache, so that agents that all know different counts cost one
// prepare_step each and no more).
std::span<const double> known_values(const StepContext& c, StepWorkspace::KnownCache& cache, const std::vector<TargetView>& known) {
  if (cache.step != c.s.step) {
    cache.step = c.s.step;
    cache.lists.clear();
    cache.next = 0;
  }
  auto same = [](const std::vector<TargetView>& a, const std::vector<TargetView>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].id != b[i].id || a[i].committed != b[i].committed || a[i].nearby != b[i].nearby) return false;
    return true;
  };
  for (size_t i = 0; i < cache.lists.size(); ++i)
    if (same(cache.lists[i], known)) return cache.values[i];
  size_t i = cache.lists.size();
  if (i < StepWorkspace::KnownCache::size) {
    cache.lists.push_back(known);
  } else {
    i = cache.next;
    cache.next = (cache.next + 1) % StepWorkspace::KnownCache::size;
    cache.lists[i] = known;
  }
  if (cache.values.size() <= i) cache.values.resize(i + 1);
  cache.values[i].assign(c.controller.step_values_size(static_cast<int>(known.size())), 0.0);
  c.controller.prepare_step(c.scene, known, cache.values[i]);
  return cache.values[i];
}

// A searching agent's next goal and the drive toward it (m/step), for an
// agent that knows no target this step (docs/guides/robustness.md): the last known
// position of its target until it is there, then legs of a Levy walk (the
// targets' beta and flight scale, from its own stream), each given up when
// reached or after twice its travel time.
Vec2 search_drive(const StepContext& c, int k) {
  State& s = c.s;
  const Scene& scene = c.scene;
  const int id = s.id[k];
  const Vec2 p = s.position(k);
  const double v_limit = scene.agent.v_limit;
  const double speed = scene.sensing.search_speed > 0.0 ? scene.sensing.search_speed : 0.5 * v_limit;
  std::int8_t& kind = s.search_kind[id];
  Vec2& goal = s.search_goal[id];
  if (kind == search_none) kind = search_last_known;
  const bool there = norm(goal - p) <= v_limit;
  if (kind == search_last_known && !there) return clip_norm(goal - p, speed);
  if (kind == search_last_known || there || s.step >= s.search_until[id]) {
    Rng rng = event_rng(s.seed, stream_search, static_cast<std::uint64_t>(id), s.step);
    const TargetMotion& m = scene.target_motion;
    const double angle = 2.0 * std::numbers::pi * rng.uniform();
    const double longest = std::hypot(scene.arena.width, scene.arena.height);
    const double length = std::clamp(m.flight_scale * std::abs(mantegna_step(rng, m.beta, m.sigma_u)), v_limit, longest);
    const double margin = std::min({scene.agent.radius, 0.5 * scene.arena.width, 0.5 * scene.arena.height});
    goal = {std::clamp(p.x + length * std::cos(angle), margin, scene.arena.width - margin),
            std::clamp(p.y + length * std::sin(angle), margin, scene.arena.height - margin)};
    kind = search_levy;
    s.search_until[id] = s.step + 1 + static_cast<std::int64_t>(std::ceil(2.0 * norm(goal - p) / speed));
  }
  return clip_norm(goal - p, speed);
}

}  // namespace stage

void complete_packet(const Scene& scene, PoseSnapshot& p) {
  const Controller& controller = *scene.controller;
  const int n = static_cast<int>(p.x.size());
  const int nt = static_cast<int>(p.targets.size());
  const double cr2 = controller.count_radius() * controller.count_radius();
  for (int t = 0; t < nt; ++t) {
    TargetView& v = p.targets[t];
    v.committed = v.nearby = 0;
    for (int i = 0; i < n; ++i) {
      v.committed += p.target[i] == t;
      if (cr2 > 0.0) v.nearby += norm2(Vec2{p.x[i], p.y[i]} - v.position) < cr2;
    }
  }
  p.step_values.resize(controller.step_values_size(nt));
  controller.prepare_step(scene, p.targets, p.step_values);
}

Command command_from_packet(const Scene& scene, const PoseSnapshot& pk, int self, int own_target, std::span<const double> memory,
                            std::span<double> next_memory, std::vector<NeighbourView>& buffer) {
  const Controller& controller = *scene.controller;
  const int n = static_cast<int>(pk.x.size());
  const double range = controller.sensing_range();
  const double range2 = range * range;
  const Vec2 p{pk.x[self], pk.y[self]};
  if (buffer.size() < static_cast<size_t>(n)) buffer.resize(n);
  size_t m = 0;
  for (int j = 0; j < n; ++j) {
    const Vec2 q{pk.x[j], pk.y[j]};
    if (j == self || !(norm2(q - p) < range2)) continue;
    buffer[m++] = {q, {pk.vx[j], pk.vy[j]}, j, pk.target[j]};
  }
  const Observation obs{self,
                        p,
                        {pk.vx[self], pk.vy[self]},
                        own_target,
                        std::span<const NeighbourView>(buffer.data(), m),
                        pk.targets,
                        &scene,
                        memory,
                        pk.step_values};
  Command cmd = controller.command(obs, next_memory);
  if (cmd.target < 0 || cmd.target >= static_cast<int>(pk.targets.size())) cmd.target = -1;
  return cmd;
}

}  // namespace entrap
