// Stage 4 of the step, phase 1: every agent's command from the frozen
// snapshot (each slot writes only its own entries; neighbours in the
// canonical (cell, id) order, so the grid and the all-pairs scan give the
// same bits), then its velocity chain. Four paths, one per kind of scene.
#include <algorithm>
#include <new>

#include "sim/step_context.hpp"

namespace entrap::stage {

namespace {

// Phase 1 with failures or local information, agent by agent: a failed
// agent halts (no command); a vanished one is nobody's neighbour; under
// local information each agent sees only the targets it knows, with the
// counts of the agents it hears, and searches when it knows none.
void commands_extended(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const Scene& scene = c.scene;
  const SensingModel& sm = scene.sensing;
  const bool local = sm.local();
  const bool vanish = c.failures && scene.failures.mode == FailureMode::vanish;
  const int nt = c.nt, mem = c.mem;
  const double cr = c.controller.count_radius();
  if (local && std::isfinite(sm.comm_range)) w.links = comm_links(scene, s);
  parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
    const int self = s.id[k];
    const std::span<const double> memory(s.memory.data() + static_cast<size_t>(k) * mem, mem);
    const std::span<double> next_memory(w.next_memory.data() + static_cast<size_t>(k) * mem, mem);
    // A failed agent gets no command: a zero wish, which phase 2 turns into
    // no move and a zero velocity (holonomic and differential alike).
    if (!s.working(self)) {
      w.desired[k] = Vec2{};
      w.next_target[k] = -1;
      std::copy(memory.begin(), memory.end(), next_memory.begin());
      return;
    }
    std::vector<NeighbourView>& buffer = w.neighbours[tid];
    size_t m = c.census ? gather_neighbours<true>(s, w.grid, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, 0, &w.pair_tally[tid])
                        : gather_neighbours(s, w.grid, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, 0);
    if (vanish)
      m = static_cast<size_t>(std::remove_if(buffer.begin(), buffer.begin() + m, [&](const NeighbourView& v) { return !s.working(v.id); }) -
                              buffer.begin());
    std::span<const TargetView> targets = w.targets;
    std::span<const double> values = w.step_values;
    std::vector<TargetView>& known = w.known[tid];
    if (local) {
      if (std::isfinite(sm.comm_range)) {
        known_targets(scene, s, w.links, self, cr, known, w.scratch[tid]);
      } else {
        // Everyone hears everyone: the step's counts, for the targets in range.
        known.clear();
        for (const TargetView& t : w.targets)
          if (sm.knows(s.position(k), t.position)) known.push_back(t);
      }
      targets = known;
      values = known_values(c, w.known_cache[tid], known);
    }
    const Observation obs{self,    s.position(k), s.velocity(k), s.target[k], std::span<const NeighbourView>(buffer.data(), m),
                          targets, &scene,        memory,        values};
    Command cmd = c.controller.command(obs, next_memory);
    // A target it does not know is no commitment.
    const auto known_one = std::find_if(targets.begin(), targets.end(), [&](const TargetView& t) { return t.id == cmd.target; });
    if (cmd.target < 0 || cmd.target >= nt || known_one == targets.end()) cmd.target = -1;
    if (local) {
      if (cmd.target >= 0) {
        // Remembered: where it last saw its target.
        s.search_goal[self] = known_one->position;
        s.search_kind[self] = search_none;
      } else if (targets.empty()) {
        cmd.velocity += search_drive(c, k);
      }
    }
    w.desired[k] = cmd.velocity;
    w.next_target[k] = cmd.target;
    if (!c.differential) chain.accelerate(k, tid);
  });
}

// Phase 1 with the sensing model: each agent uses the packet it holds,
// `latency` steps old when this step's arrived, one step older than last
// step's when it was lost.
void commands_from_packets(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const SensingModel& sm = c.scene.sensing;
  const int ring = static_cast<int>(s.sensed.size());
  const int mem = c.mem;
  parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
    const int self = s.id[k];
    const bool received = !(sm.loss > 0.0) || event_rng(s.seed, stream_packet_loss, self, s.step).uniform() >= sm.loss;
    const int age = received ? sm.latency : std::min(s.pose_age[self] + 1, ring - 1);
    w.next_age[self] = age;
    const PoseSnapshot& pk = s.sensed[static_cast<size_t>(std::max<std::int64_t>(0, s.step - age)) % ring];
    const Command cmd =
        command_from_packet(c.scene, pk, self, s.target[k], std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem),
                            std::span<double>(w.next_memory.data() + static_cast<size_t>(k) * mem, mem), w.neighbours[tid]);
    w.desired[k] = cmd.velocity;
    w.next_target[k] = cmd.target;
    if (!w.seen_heading.empty()) w.seen_heading[k] = pk.heading[self];
    if (!c.differential) chain.accelerate(k, tid);
  });
}

// Phase 1 from the true state: agents go to the controller in batches of
// consecutive slots (fixed, whatever the thread count), so that it can
// overlap their work; then the batch's velocity chains.
void commands_in_batches(const StepContext& c, const VelocityChain& chain) {
  const State& s = c.s;
  StepWorkspace& w = c.w;
  const AgentGrid& g = w.grid;
  const int n = c.n, nt = c.nt, mem = c.mem;
  const int batches = (n + command_batch - 1) / command_batch;
  parallel_for(
      *w.team, w.threads, batches, command_batch, w.balance, 1,
      [&](int bi, int tid) {
        const int k0 = bi * command_batch, k1 = std::min(n, k0 + command_batch);
        std::vector<NeighbourView>& buffer = w.neighbours[tid];
        size_t used = 0;
        size_t begin[command_batch + 1];
        for (int k = k0; k < k1; ++k) {
          begin[k - k0] = used;
          used += c.census ? gather_neighbours<true>(s, g, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, used, &w.pair_tally[tid])
                           : gather_neighbours(s, g, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, used);
        }
        begin[k1 - k0] = used;
        // Built in place (no default values written first).
        union Batch {
          Observation obs[command_batch];
          Batch() {}
        } batch;
        Observation* obs = batch.obs;
        for (int k = k0; k < k1; ++k)
          new (obs + (k - k0)) Observation{s.id[k],
                                           s.position(k),
                                           s.velocity(k),
                                           s.target[k],
                                           std::span<const NeighbourView>(buffer.data() + begin[k - k0], begin[k - k0 + 1] - begin[k - k0]),
                                           w.targets,
                                           &c.scene,
                                           std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem),
                                           w.step_values};
        Command cmds[command_batch];
        c.controller.commands(std::span<const Observation>(obs, k1 - k0),
                              std::span<double>(w.next_memory.data() + static_cast<size_t>(k0) * mem, static_cast<size_t>(k1 - k0) * mem),
                              std::span<Command>(cmds, k1 - k0));
        for (int k = k0; k < k1; ++k) {
          const Command& cmd = cmds[k - k0];
          w.desired[k] = cmd.velocity;
          w.next_target[k] = (cmd.target >= 0 && cmd.target < nt) ? cmd.target : -1;
        }
        if (!c.differential) chain.accelerate_batch(k0, k1, tid);
      },
      true);
  w.balance.adapt();
}

// Phase 1 for controllers that take a whole step at once (whole_step()):
// every agent's observation, one commands() call on this thread, then the
// velocity chains in the usual batches (the same results as batch by batch).
void commands_all_at_once(const StepContext& c, const VelocityChain& chain) {
  const State& s = c.s;
  StepWorkspace& w = c.w;
  const int n = c.n, nt = c.nt, mem = c.mem;
  std::vector<NeighbourView>& buffer = w.neighbours[0];
  std::vector<size_t> begin(static_cast<size_t>(n) + 1);
  size_t used = 0;
  for (int k = 0; k < n; ++k) {
    begin[k] = used;
    used += c.census ? gather_neighbours<true>(s, w.grid, w.keys[0], k, c.use_grid, c.keyed, c.range2, buffer, used, &w.pair_tally[0])
                     : gather_neighbours(s, w.grid, w.keys[0], k, c.use_grid, c.keyed, c.range2, buffer, used);
  }
  begin[n] = used;
  std::vector<Observation> obs;
  obs.reserve(n);
  for (int k = 0; k < n; ++k)
    obs.push_back(Observation{s.id[k], s.position(k), s.velocity(k), s.target[k],
                              std::span<const NeighbourView>(buffer.data() + begin[k], begin[k + 1] - begin[k]), w.targets, &c.scene,
                              std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem), w.step_values});
  std::vector<Command> cmds(n);
  c.controller.commands(obs, w.next_memory, cmds);
  for (int k = 0; k < n; ++k) {
    w.desired[k] = cmds[k].velocity;
    w.next_target[k] = (cmds[k].target >= 0 && cmds[k].target < nt) ? cmds[k].target : -1;
  }
  if (!c.differential)
    for (int k0 = 0; k0 < n; k0 += command_batch) chain.accelerate_batch(k0, std::min(n, k0 + command_batch), 0);
}

}  // namespace

void compute_commands(const StepContext& c, const VelocityChain& chain) {
  if (c.sensing)
    commands_from_packets(c, chain);
  else if (c.failures || c.scene.sensing.local())
    commands_extended(c, chain);
  else if (c.controller.whole_step())
    commands_all_at_once(c, chain);
  else
    commands_in_batches(c, chain);
}

}  // namespace entrap::stage
