// The run: its construction and the step, which calls the stages in order
// (src/sim/step_context.hpp lists them: grid and neighbours, census,
// sensing, phase 1, phase 2; the threads are sim/parallel.hpp and
// thread_team.cpp).
#include "entrap/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "internal/thread_team.hpp"
#include "sim/step_context.hpp"

namespace entrap {

struct Simulation::Workspace : stage::StepWorkspace {};

int resolve_threads(int requested) { return std::max(1, requested <= 0 ? available_cores().usable : std::min(requested, 255)); }

Simulation::Simulation(std::shared_ptr<const Scene> scene, std::uint64_t seed, SimulationOptions options)
    : scene_(std::move(scene)), options_(options), state_(initial_state(*scene_, seed)), work_(std::make_unique<Workspace>()) {
  const int n = state_.agent_count();
  Workspace& w = *work_;
  w.threads = resolve_threads(options_.threads);
  w.full_threads = w.threads;
  w.governor.configure(w.threads, options_.adapt_threads);
  w.team = std::make_shared<ThreadTeam>(w.threads);
  if (w.governor.adaptive()) w.team->wake();  // (started now, ready by the first probe)
  w.balance.configure(w.threads);
  w.desired.resize(n);
  w.next_target.resize(n);
  w.next_memory.resize(state_.memory.size());
  w.seen_heading.resize(state_.heading.size());
  w.next_age.resize(state_.pose_age.size());
  w.targets.resize(state_.targets.size());
  w.step_values.resize(scene_->controller->step_values_size(static_cast<int>(state_.targets.size())));
  w.neighbours.resize(w.threads);
  for (auto& b : w.neighbours) b.resize(64);
  w.keys.resize(w.threads);
  w.contacts.resize(w.threads);
  w.held.resize(w.threads);
  w.penetration.resize(w.threads);
  w.warnings.resize(w.threads);
  w.pair_tally.resize(w.threads);
  w.known.resize(w.threads);
  w.known_cache.resize(w.threads);
  w.scratch.resize(w.threads);
  if (n > stage::small_swarm) {
    // The grid also defines the canonical neighbour order, so the all-pairs
    // reference needs it too (it never re-sorts the slots).
    w.grid.configure(scene_->arena, scene_->controller->sensing_range(), n);
    stage::Reorder& r = w.reorder;
    for (auto* v : {&r.x, &r.y, &r.vx, &r.vy}) v->resize(n);
    r.target.resize(n);
    r.id.resize(n);
    r.memory.resize(state_.memory.size());
    r.heading.resize(state_.heading.size());
  }
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::set_state(State state) {
  if (state.agent_count() != state_.agent_count() || state.targets.size() != state_.targets.size() ||
      state.memory.size() != state_.memory.size() || state.id.size() != state_.id.size() || state.slot.size() != state_.slot.size() ||
      state.heading.size() != state_.heading.size() || state.sensed.size() != state_.sensed.size() ||
      state.pose_age.size() != state_.pose_age.size() || state.failed_at.size() != state_.failed_at.size() ||
      state.search_goal.size() != state_.search_goal.size() || state.search_kind.size() != state_.search_kind.size() ||
      state.search_until.size() != state_.search_until.size())
    throw std::invalid_argument("Simulation::set_state: the state does not fit this scene");
  const int nt = static_cast<int>(state.targets.size());
  for (const std::int32_t t : state.target)
    if (t < -1 || t >= nt) throw std::invalid_argument("Simulation::set_state: an agent is committed to a target that does not exist");
  state_ = std::move(state);
  work_->grid.cells_known = false;
}

void Simulation::set_target_census(double count_radius, double sector_radius, int sectors) {
  const bool on = count_radius > 0.0 && std::isfinite(count_radius) && sector_radius >= 0.0 && std::isfinite(sector_radius) &&
                  sectors >= 1 && sectors <= 360;
  census_count_radius_ = on ? count_radius : 0.0;
  census_sector_radius_ = on ? sector_radius : 0.0;
  census_sectors_ = on ? sectors : 0;
}

void Simulation::step() { step({}); }

void Simulation::step(const std::function<void(const State&, const StepCensus&)>& before_move) {
  Workspace& w = *work_;
  if (!w.governor.adaptive()) return step_on_team(before_move);
  // The team for this step, and its time for the next choice; a team not
  // in use sleeps at once between regions.
  w.threads = w.governor.team();
  if (w.governor.parked()) w.team->park(true);
  const auto start = std::chrono::steady_clock::now();
  step_on_team(before_move);
  w.governor.record(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  w.threads = w.full_threads;
  if (w.governor.probing_full_next()) w.team->wake();
}

int Simulation::team() const { return work_->governor.team(); }

std::shared_ptr<ThreadTeam> Simulation::thread_team() const { return work_->team; }

ExecutionReport Simulation::execution() const {
  const Workspace& w = *work_;
  return {w.full_threads, std::chrono::duration<double, std::micro>(ThreadTeam::spin_limit()).count(), w.governor.adaptive(),
          w.governor.steps(), w.governor.one_thread_steps()};
}

void Simulation::step_on_team(const std::function<void(const State&, const StepCensus&)>& before_move) {
  using namespace stage;
  const Scene& scene = *scene_;
  const Controller& controller = *scene.controller;
  State& s = state_;
  Workspace& w = *work_;
  const int n = s.agent_count();
  const double range = controller.sensing_range();
  // Small swarms are scanned pair by pair even in grid mode: it is faster,
  // and both searches give the same neighbours in the same order.
  const StepContext c{
      scene,
      controller,
      s,
      w,
      n,
      static_cast<int>(s.targets.size()),
      controller.memory_per_agent(),
      range * range,
      options_.search == NeighbourSearch::grid && n > small_swarm,
      n > small_swarm,
      !s.sensed.empty(),
      scene.agent.kind == AgentKind::differential,
      !s.failed_at.empty(),
      census_touch_ > 0.0 && before_move && s.failed_at.empty() && s.sensed.empty() && n >= 2,
      census_count_radius_,
      census_sector_radius_,
      census_count_radius_ > 0.0 && before_move && s.failed_at.empty() && options_.search == NeighbourSearch::grid && n > small_swarm
          ? census_sectors_
          : 0};
  const VelocityChain chain{c, scene.agent.v_limit, scene.agent.a_max};

  // The stages (src/sim/step_context.hpp lists them with their files).
  if (c.use_grid) sort_slots(*w.team, s, w.grid, w.reorder, c.mem, w.threads, w.balance, command_batch);  // 1: slots by grid cell
  count_targets(c);                                          // 2: committed and nearby agents per target
  controller.prepare_step(scene, w.targets, w.step_values);  //    the controller's per-step values
  if (c.sensing) record_packet(scene, s);                    // 3: this step's packet of measured poses
  clear_counters(w);
  if (c.census) start_pair_census(w, census_touch_);
  compute_commands(c, chain);                                      // 4: phase 1, commands from the frozen snapshot
  if (before_move) before_move(s, step_census(c, census_touch_));  //    what the indicators read of this snapshot
  move_agents(c, chain);                                           // 5: phase 2, the swept moves
  add_counters(w, s);
  s.target.swap(w.next_target);
  s.memory.swap(w.next_memory);
  if (c.sensing) s.pose_age.swap(w.next_age);
  // Then the targets (evasive ones see the agents where they now are).
  for (auto& t : s.targets) move_target(scene, t, s);
  ++s.step;
  apply_failures(scene, s);  // those failing from this state on
}

}  // namespace entrap
