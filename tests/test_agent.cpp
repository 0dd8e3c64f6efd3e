#include "entrap/agent.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

#include "entrap/random.hpp"
#include "entrap/scenario.hpp"
#include "entrap/scene.hpp"
#include "entrap/simulation.hpp"
#include "helpers.hpp"
#include "invariants.hpp"

using namespace entrap;

TEST(BrakingCurve, EveryBranchAndTheJoint) {
  const double a = 0.5, p = 0.2;  // joint at r = a / p^2 = 12.5, where D = a / p = 2.5
  EXPECT_EQ(braking_curve(-3.0, a, p), 0.0);
  EXPECT_EQ(braking_curve(0.0, a, p), 0.0);
  EXPECT_DOUBLE_EQ(braking_curve(5.0, a, p), 1.0);           // linear: r p
  EXPECT_DOUBLE_EQ(braking_curve(12.5, a, p), 2.5);          // joint, linear side
  EXPECT_NEAR(braking_curve(12.5 + 1e-9, a, p), 2.5, 1e-6);  // joint, square-root side: continuous
  EXPECT_DOUBLE_EQ(braking_curve(20.0, a, p), std::sqrt(2 * a * 20.0 - a * a / (p * p)));
  // Monotone, and braking_distance is its inverse.
  double last = 0;
  for (double r = 0; r < 100; r += 0.25) {
    const double d = braking_curve(r, a, p);
    EXPECT_GE(d, last);
    last = d;
  }
  for (const double v : {0.5, 2.5, 4.0, 9.0}) EXPECT_NEAR(braking_curve(braking_distance(v, a, p), a, p), v, 1e-12);
}

namespace {
AgentParams params() { return AgentParams{}; }  // v_f 1, C_t 1, a_t 0.5, p_t 0.2, R_entrap 16
}  // namespace

TEST(TargetApproach, OutsideInsideAndAtTheTarget) {
  const AgentParams P = params();
  // Outside R_entrap: v_f plus the braking curve of the distance to the ring.
  Vec2 v = target_approach(P, {0, 0}, {30, 0}, 0);
  EXPECT_DOUBLE_EQ(v.x, 1.0 + braking_curve(14.0, 0.5, 0.2));
  EXPECT_DOUBLE_EQ(v.y, 0.0);
  // Inside R_entrap only v_f pulls.
  v = target_approach(P, {0, 0}, {0, -10}, 0);
  EXPECT_DOUBLE_EQ(v.x, 0.0);
  EXPECT_DOUBLE_EQ(v.y, -1.0);
  // On the target: a fixed direction, never NaN.
  v = target_approach(P, {3, 3}, {3, 3}, 5);
  EXPECT_NEAR(norm(v), 1.0, 1e-12);
}

TEST(Repulsion, AgentAgentBranchesAndSamePoint) {
  const AgentParams P = params();  // r_arep 22, p_arep 0.5
  Vec2 v = agent_repulsion(P, {0, 0}, {10, 0}, 0, 1);
  EXPECT_DOUBLE_EQ(v.x, -0.5 * 12);
  EXPECT_DOUBLE_EQ(v.y, 0.0);
  EXPECT_EQ(agent_repulsion(P, {0, 0}, {22, 0}, 0, 1), (Vec2{0, 0}));  // at the range: off
  EXPECT_EQ(agent_repulsion(P, {0, 0}, {30, 0}, 0, 1), (Vec2{0, 0}));
  // Two agents at the same point are pushed apart along one fixed axis.
  const Vec2 a = agent_repulsion(P, {5, 5}, {5, 5}, 2, 7);
  const Vec2 b = agent_repulsion(P, {5, 5}, {5, 5}, 7, 2);
  EXPECT_NEAR(norm(a), 0.5 * 22, 1e-12);
  EXPECT_DOUBLE_EQ(a.x, -b.x);
  EXPECT_DOUBLE_EQ(a.y, -b.y);
}

TEST(Repulsion, AgentTarget) {
  const AgentParams P = params();  // r_trep 20, p_trep 0.5
  Vec2 v = target_repulsion(P, {0, 5}, {0, 0}, 0);
  EXPECT_DOUBLE_EQ(v.y, 0.5 * 15);
  EXPECT_DOUBLE_EQ(v.x, 0.0);
  EXPECT_EQ(target_repulsion(P, {0, 20}, {0, 0}, 0), (Vec2{0, 0}));
  v = target_repulsion(P, {1, 1}, {1, 1}, 3);
  EXPECT_NEAR(norm(v), 0.5 * 20, 1e-12);
}

TEST(VirtualAgent, VasarhelyiForm) {
  const VirtualAgentParams V{8.0, 3.0, 0.8, 0.4, 4.0};
  // A wall 20 m ahead (outward normal -x), agent running at it at 4 m/step.
  const BoundaryPoint b{{20, 0}, {-1, 0}, 20.0};
  const Vec2 t = virtual_agent_term(V, WallForm::vasarhelyi, b, {4, 0});
  const double D = braking_curve(12.0, 0.8, 0.4);
  EXPECT_DOUBLE_EQ(t.x, -3.0 * (8.0 - D));
  EXPECT_DOUBLE_EQ(t.y, 0.0);
  // Standing still 40 m away: the velocity difference (4) is under the curve: off.
  EXPECT_EQ(virtual_agent_term(V, WallForm::vasarhelyi, {{40, 0}, {-1, 0}, 40.0}, {0, 0}), (Vec2{0, 0}));
  // Inside r_wall D is 0: the whole velocity difference is cancelled, C (v_d - v_i).
  const Vec2 near = virtual_agent_term(V, WallForm::vasarhelyi, {{2, 0}, {-1, 0}, 2.0}, {1, 1});
  EXPECT_DOUBLE_EQ(near.x, 3.0 * (-4.0 - 1.0));
  EXPECT_DOUBLE_EQ(near.y, 3.0 * (0.0 - 1.0));
}

TEST(VirtualAgent, LiteralForm) {
  const VirtualAgentParams V{8.0, 3.0, 0.8, 0.4, 4.0};
  // Beyond r_wall the literal form does nothing, however fast the agent is.
  EXPECT_EQ(virtual_agent_term(V, WallForm::literal, {{20, 0}, {-1, 0}, 20.0}, {4, 0}), (Vec2{0, 0}));
  const Vec2 t = virtual_agent_term(V, WallForm::literal, {{5, 0}, {-1, 0}, 5.0}, {4, 0});
  EXPECT_DOUBLE_EQ(t.x, -24.0);
  EXPECT_DOUBLE_EQ(t.y, 0.0);
}

TEST(VirtualAgent, RangeIsExactCutoff) {
  const VirtualAgentParams V{8.0, 3.0, 0.8, 0.4, 4.0};
  const double v_limit = 4.0;
  const double range = virtual_agent_range(V, WallForm::vasarhelyi, v_limit);
  EXPECT_DOUBLE_EQ(range, 8.0 + braking_distance(8.0, 0.8, 0.4));
  // The worst case (full speed straight at the wall) is off at the range and on just inside.
  EXPECT_EQ(virtual_agent_term(V, WallForm::vasarhelyi, {{0, 0}, {-1, 0}, range}, {v_limit, 0}), (Vec2{0, 0}));
  EXPECT_NE(virtual_agent_term(V, WallForm::vasarhelyi, {{0, 0}, {-1, 0}, range - 0.01}, {v_limit, 0}), (Vec2{0, 0}));
  EXPECT_DOUBLE_EQ(virtual_agent_range(V, WallForm::literal, v_limit), 8.0);
}

namespace {
struct SeqCase {
  Scene scene;
  std::vector<TargetView> targets;
  Observation obs(Vec2 pos, int current) const { return Observation{0, pos, {0, 0}, current, {}, targets, &scene, {}, {}}; }
};
}  // namespace

TEST(SeqDecision, DistanceFactor) {
  AgentParams P;
  P.w_distance = 1.0;
  P.w_count = 0.0;
  SeqCase c;
  c.targets = {{0, {30, 0}, {}, 0, 0, 0}, {1, {0, 40}, {}, 0, 0, 0}};
  std::vector<double> s(2);
  seq_values(P, c.obs({0, 0}, -1), s);
  EXPECT_DOUBLE_EQ(s[0], 30);
  EXPECT_DOUBLE_EQ(s[1], 40);
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, -1)), 0);
}

TEST(SeqDecision, CountFactorCommittedMode) {
  AgentParams P;  // a = 1, b = 20
  P.count_mode = CountMode::committed;
  SeqCase c;
  // 5 agents committed to target 0 (this agent among them), 2 to target 1.
  c.targets = {{0, {30, 0}, {}, 0, 5, 0}, {1, {0, 60}, {}, 0, 2, 0}};
  std::vector<double> s(2);
  seq_values(P, c.obs({0, 0}, 0), s);
  EXPECT_DOUBLE_EQ(s[0], 30 + 20 * 4);  // itself not counted
  EXPECT_DOUBLE_EQ(s[1], 60 + 20 * 2);
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, 0)), 1);
  // Committed elsewhere, the agent sees all 5 around target 0.
  seq_values(P, c.obs({0, 0}, 1), s);
  EXPECT_DOUBLE_EQ(s[0], 30 + 20 * 5);
  EXPECT_DOUBLE_EQ(s[1], 60 + 20 * 1);
}

TEST(SeqDecision, CountFactorRadiusMode) {
  AgentParams P;  // radius mode, count_radius 32
  ASSERT_EQ(P.count_mode, CountMode::radius);
  SeqCase c;
  // 3 agents within 32 m of target 0 (this agent, at 30 m, among them), 1 near target 1.
  c.targets = {{0, {30, 0}, {}, 0, 0, 3}, {1, {0, 50}, {}, 0, 0, 1}};
  std::vector<double> s(2);
  seq_values(P, c.obs({0, 0}, -1), s);
  EXPECT_DOUBLE_EQ(s[0], 30 + 20 * 2);
  EXPECT_DOUBLE_EQ(s[1], 50 + 20 * 1);
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, -1)), 0);  // a tie at 70: the lower id wins
  c.targets[1].nearby = 0;
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, -1)), 1);  // 50 < 70
}

TEST(SeqDecision, PriorityFactorAndHysteresis) {
  AgentParams P;
  P.w_count = 0.0;
  P.w_priority = 10.0;  // larger priority lowers Seq
  SeqCase c;
  c.targets = {{0, {30, 0}, {}, 0.0, 0, 0}, {1, {0, 50}, {}, 3.0, 0, 0}};
  std::vector<double> s(2);
  seq_values(P, c.obs({0, 0}, -1), s);
  EXPECT_DOUBLE_EQ(s[0], 30);
  EXPECT_DOUBLE_EQ(s[1], 50 - 30);
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, -1)), 1);
  // Committed to 0: 20 < 30 - 5 switches; with a margin of 15 it stays.
  P.hysteresis = 5.0;
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, 0)), 1);
  P.hysteresis = 15.0;
  EXPECT_EQ(seq_decision(P, c.obs({0, 0}, 0)), 0);
  EXPECT_EQ(seq_factors().size(), 3u);
  EXPECT_EQ(seq_factors()[2].name, "priority");
}

TEST(AgentCommand, FarTargetFullSpeedTowardIt) {
  Scene scene;
  scene.arena = {1000, 1000};
  AgentController ctl{AgentParams{}};
  const std::vector<TargetView> targets = {{0, {800, 500}, {}, 0, 0, 0}};
  std::vector<double> step_values(ctl.step_values_size(1));
  ctl.prepare_step(scene, targets, step_values);
  const Observation obs{0, {500, 500}, {0, 0}, -1, {}, targets, &scene, {}, step_values};
  const Command c = ctl.command(obs, {});
  EXPECT_EQ(c.target, 0);
  EXPECT_NEAR(c.velocity.x, 4.0, 1e-12);  // clipped at v_limit (Eq. 8)
  EXPECT_NEAR(c.velocity.y, 0.0, 1e-12);
}

TEST(AgentCommand, WallPushesBack) {
  Scene scene;
  scene.arena = {100, 100};
  AgentController ctl{AgentParams{}};
  // No targets; an agent 1 m from the left wall moving toward it.
  const Observation obs{0, {1, 50}, {-2, 0}, -1, {}, {}, &scene, {}, {}};
  const Command c = ctl.command(obs, {});
  EXPECT_EQ(c.target, -1);
  EXPECT_GT(c.velocity.x, 0.0);
  EXPECT_LE(norm(c.velocity), 4.0 + 1e-12);
}

TEST(AgentCommand, ChoiceEqualsTheSeqDecisionInEveryMode) {
  // The command takes Seq's constant part from prepare_step(); its choice must
  // be seq_decision's, for both counting modes, priorities and hysteresis.
  Scene scene;
  scene.arena = {400, 400};
  Rng rng(3);
  for (const CountMode mode : {CountMode::committed, CountMode::radius}) {
    for (const double hysteresis : {0.0, 15.0, -0.3}) {  // (-0.3: no hysteresis, decision.redecide 0.3)
      AgentParams P;
      P.count_mode = mode;
      P.w_priority = 7.0;
      P.hysteresis = std::max(0.0, hysteresis);
      P.redecide = hysteresis < 0.0 ? -hysteresis : 1.0;
      AgentController ctl{P};
      for (int trial = 0; trial < 500; ++trial) {
        // Odd and even target counts, one pair of the Seq scan and many.
        const int nt = std::array{1, 5, 16, 17, 40}[trial % 5];
        std::vector<TargetView> targets;
        for (int t = 0; t < nt; ++t)
          targets.push_back({t,
                             {rng.uniform(0, 400), rng.uniform(0, 400)},
                             {},
                             std::floor(rng.uniform(0, 3)),
                             static_cast<std::int32_t>(rng.uniform(0, 8)),
                             static_cast<std::int32_t>(rng.uniform(0, 8))});
        std::vector<double> step_values(ctl.step_values_size(static_cast<int>(targets.size())));
        ctl.prepare_step(scene, targets, step_values);
        const Vec2 p{rng.uniform(0, 400), rng.uniform(0, 400)};
        const int current = static_cast<int>(rng.uniform(-1, nt));
        const Observation obs{0, p, {0, 0}, current, {}, targets, &scene, {}, step_values};
        ASSERT_EQ(ctl.command(obs, {}).target, seq_decision(P, obs)) << trial;
      }
    }
  }
}

// Random observations of a scene with walls and obstacles: agents anywhere
// (some near a wall or an obstacle), neighbours in range (one pair on the
// same point), `targets` targets with the controller's step values.
struct RandomObservations {
  std::vector<TargetView> targets;
  std::vector<double> step_values;
  std::vector<std::vector<NeighbourView>> neighbours;
  std::vector<std::vector<double>> memory;
  std::vector<Observation> obs;
  RandomObservations(const Scene& scene, const Controller& ctl, int count, int nt, std::uint64_t seed) {
    Rng rng(seed);
    const double w = scene.arena.width, h = scene.arena.height, range = ctl.sensing_range();
    for (int t = 0; t < nt; ++t)
      targets.push_back({t,
                         {rng.uniform(0, w), rng.uniform(0, h)},
                         {},
                         std::floor(rng.uniform(0, 3)),
                         static_cast<std::int32_t>(rng.uniform(0, 6)),
                         static_cast<std::int32_t>(rng.uniform(0, 6))});
    step_values.resize(ctl.step_values_size(nt));
    ctl.prepare_step(scene, targets, step_values);
    neighbours.resize(count);
    memory.assign(count, std::vector<double>(ctl.memory_per_agent(), 0.5));
    for (int i = 0; i < count; ++i) {
      const Vec2 p{rng.uniform(0, w), rng.uniform(0, h)};
      const int m = static_cast<int>(rng.uniform(0, 9));
      for (int j = 0; j < m; ++j) {
        const double a = rng.uniform(0, 6.283185307179586), r = j == 0 && i % 7 == 0 ? 0.0 : rng.uniform(0, range);
        neighbours[i].push_back({p + Vec2{r * std::cos(a), r * std::sin(a)},
                                 {rng.uniform(-2, 2), rng.uniform(-2, 2)},
                                 count + j,
                                 static_cast<std::int32_t>(rng.uniform(-1, nt))});
      }
      obs.push_back({i,
                     p,
                     {rng.uniform(-4, 4), rng.uniform(-4, 4)},
                     static_cast<std::int32_t>(rng.uniform(-1, nt)),
                     neighbours[i],
                     targets,
                     &scene,
                     memory[i],
                     step_values});
    }
  }
};

TEST(AgentCommand, BatchEqualsOneAtATime) {
  // commands() overlaps the agents of a batch; every agent's command must
  // be command()'s, bit for bit, for batches across its chunks of 16.
  const LoadedScenario loaded = load_scenario("scene1-obstacles");
  const Scene& scene = *loaded.scene;
  const Controller& ctl = *scene.controller;
  for (const int nt : {0, 1, 2, 3, 10, 70}) {
    const RandomObservations r(scene, ctl, 300, nt, 17 + nt);
    for (const size_t batch : {1u, 5u, 16u, 17u, 40u}) {
      for (size_t first = 0; first + batch <= r.obs.size(); first += batch) {
        std::vector<Command> out(batch);
        ctl.commands(std::span<const Observation>(r.obs.data() + first, batch), {}, out);
        for (size_t i = 0; i < batch; ++i) {
          const Command one = ctl.command(r.obs[first + i], {});
          ASSERT_EQ(out[i].target, one.target) << nt << " " << first + i;
          ASSERT_EQ(std::bit_cast<std::uint64_t>(out[i].velocity.x), std::bit_cast<std::uint64_t>(one.velocity.x));
          ASSERT_EQ(std::bit_cast<std::uint64_t>(out[i].velocity.y), std::bit_cast<std::uint64_t>(one.velocity.y));
        }
      }
    }
  }
}

TEST(AgentCommand, RepulsionSumIsTheEquationsInOrder) {
  // The command's sum against the equation functions of agent.hpp added in
  // the paper's order, where no wall or obstacle is in range: the batched,
  // lane-wise code must add the same terms in the same order.
  Scene scene;
  scene.arena = {400, 400};
  AgentParams P;
  AgentController ctl{P};
  int near_target = 0, near_late_target = 0, neighbour_pairs = 0;
  // 7 targets, and 70 (ids past 64, over many pairs of the Seq scan).
  for (const int nt : {7, 70}) {
    const RandomObservations r(scene, ctl, 400, nt, 5);
    for (const Observation& o : r.obs) {
      if (std::min({o.position.x, o.position.y, 400 - o.position.x, 400 - o.position.y}) < 60) continue;
      for (const TargetView& t : o.targets) {
        near_target += norm(t.position - o.position) < P.r_trep;
        near_late_target += t.id >= 64 && norm(t.position - o.position) < P.r_trep;
      }
      neighbour_pairs += o.neighbours.size() >= 2;  // Eq. 5 in lanes, two at a time
      Vec2 v{};
      auto add = [&](Vec2 t) {
        if (t.x != 0.0 || t.y != 0.0) v += t;
      };
      for (const NeighbourView& nb : o.neighbours) add(agent_repulsion(P, o.position, nb.position, o.id, nb.id));
      for (const TargetView& t : o.targets) add(target_repulsion(P, o.position, t.position, o.id));
      const int chosen = seq_decision(P, o);
      ASSERT_GE(chosen, 0);
      add(clip_norm(target_approach(P, o.position, o.targets[chosen].position, o.id), P.v_limit));
      const Command c = ctl.command(o, {});
      EXPECT_EQ(c.target, chosen);
      EXPECT_EQ(c.velocity, clip_norm(v, P.v_limit));
    }
  }
  EXPECT_GT(near_target, 5);  // the targets' repulsion is among the terms
  EXPECT_GT(near_late_target, 0);
  EXPECT_GT(neighbour_pairs, 50);
}

TEST(Controller, DefaultBatchIsOneAtATimeWithEachAgentsMemory) {
  // The GRN controller keeps the interface's commands(): each agent's next
  // memory lands in its own place.
  const LoadedScenario loaded = load_scenario("paper-two-targets", {"controller.name=grn"});
  const Scene& scene = *loaded.scene;
  const Controller& ctl = *scene.controller;
  const int mem = ctl.memory_per_agent();
  ASSERT_GT(mem, 0);
  const RandomObservations r(scene, ctl, 20, 2, 9);
  std::vector<double> batch_memory(20 * mem, -1.0);
  std::vector<Command> out(20);
  ctl.commands(r.obs, batch_memory, out);
  for (int i = 0; i < 20; ++i) {
    std::vector<double> next(mem, -1.0);
    const Command one = ctl.command(r.obs[i], next);
    EXPECT_EQ(out[i].target, one.target);
    EXPECT_EQ(out[i].velocity, one.velocity);
    for (int j = 0; j < mem; ++j) EXPECT_EQ(batch_memory[i * mem + j], next[j]);
  }
}

TEST(AgentCommand, WallActsAtTheAgentsActualSpeedAboveVLimit) {
  // A differential robot with wheel noise can move faster than v_limit:
  // the wall's reach must follow its actual speed, as the obstacles' does.
  Scene scene;
  scene.arena = {100, 100};
  AgentParams P;
  P.v_limit = 1.0;
  AgentController ctl{P};
  const double speed = 4.0;
  const double at_limit = virtual_agent_range(P.wall, P.wall_form, P.v_limit);
  const double at_speed = virtual_agent_range(P.wall, P.wall_form, speed);
  ASSERT_LT(at_limit, at_speed);
  // Between the two reaches, moving at the wall at 4 m/step: pushed back.
  const double d = 0.5 * (at_limit + at_speed);
  const Observation obs{0, {d, 50}, {-speed, 0}, -1, {}, {}, &scene, {}, {}};
  const Command c = ctl.command(obs, {});
  EXPECT_GT(c.velocity.x, 0.0);
  // The term is Eq. 6's, clipped by Eq. 8.
  const Vec2 expected = clip_norm(virtual_agent_term(P.wall, P.wall_form, scene.arena.wall_points({d, 50})[0], {-speed, 0}), P.v_limit);
  EXPECT_NEAR(c.velocity.x, expected.x, 1e-12);
}

// decision.redecide below 1: committed agents reconsider in turn, which ends
// the flip-flop of count_mode committed; the same bits at any thread count;
// 1 is the paper (every step, the recorded hashes); bad values are one line.
TEST(AgentDecision, RedecidingInTurnEndsTheCommittedFlipFlop) {
  auto switches = [](const std::string& redecide) {
    const auto l = load_scenario("paper-two-targets",
                                 {"steps=300", "controller.agent.decision.allocation=seq", "controller.agent.decision.count_mode=committed",
                                  "controller.agent.decision.damping=0", "controller.agent.decision.redecide=" + redecide});
    Simulation sim(l.scene, 4);
    std::int64_t changes = 0;
    std::vector<std::int32_t> last(sim.state().agent_count(), -1);
    for (int k = 0; k < 300; ++k) {
      sim.step();
      for (int i = 0; i < sim.state().agent_count(); ++i) {
        const std::int32_t t = sim.state().target_of(i);
        changes += last[i] >= 0 && t != last[i];
        last[i] = t;
      }
    }
    return changes;
  };
  const std::int64_t every = switches("1"), in_turn = switches("0.5");
  EXPECT_GT(every, 12 * 100);   // about one switch per agent per step (measured: 3,588)
  EXPECT_LT(in_turn, 12 * 20);  // a few per agent in 300 steps (measured: 132)
  EXPECT_LT(10 * in_turn, every);
  const auto l =
      load_scenario("paper-two-targets", {"controller.agent.decision.redecide=0.3", "agents.count=120", "agents.region.max=[120,120]"});
  EXPECT_EQ(entrap::test::final_hash(l.scene, 2, 150, {1}), entrap::test::final_hash(l.scene, 2, 150, {2}));
  for (const char* bad : {"0", "1.5", "-1"}) {
    const std::string e = entrap::test::scenario_error(
        [&] { load_scenario("paper-two-targets", {std::string("controller.agent.decision.redecide=") + bad}); });
    EXPECT_NE(e.find("controller.agent.decision.redecide"), std::string::npos) << e;
  }
}

// The share rule (decision.allocation: share, issue 36).

namespace {

// Committed agents per target after `steps` steps.
std::vector<int> committed_after(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps, int threads = 1) {
  SimulationOptions o;
  o.threads = threads;
  Simulation sim(scene, seed, o);
  sim.run(steps);
  std::vector<int> c(scene->target_count(), 0);
  for (const std::int32_t t : sim.state().target)
    if (t >= 0) ++c[t];
  return c;
}

}  // namespace

TEST(ShareRule, BreaksTheStableSplitOfStillTargets) {
  // paper-two-targets with still targets: the paper's rule leaves stable
  // uneven splits (7/5: five agents cannot fill six sectors); the share
  // rule ends every seed at six each.
  const auto seq = load_scenario("paper-two-targets", {"targets.motion=stationary", "controller.agent.decision.allocation=seq"}).scene;
  const auto share = load_scenario("paper-two-targets", {"targets.motion=stationary", "controller.agent.decision.share_hold=0"}).scene;
  // (The default share_hold: needed agents decide by Seq with a margin of 2.5 agents instead of being held.)
  const auto hold = load_scenario("paper-two-targets", {"targets.motion=stationary"}).scene;
  int uneven = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const std::vector<int> a = committed_after(seq, seed, 400), b = committed_after(share, seed, 400), c = committed_after(hold, seed, 400);
    uneven += a[0] != 6 || a[1] != 6;
    EXPECT_EQ(b, (std::vector<int>{6, 6})) << "seed " << seed;
    EXPECT_EQ(c, (std::vector<int>{6, 6})) << "share_hold, seed " << seed;
  }
  EXPECT_GT(uneven, 0) << "the paper's rule split every seed evenly: the test would not see the share rule's work";
}

TEST(ShareRule, FewerAgentsFillTargetsByPriorityThenId) {
  // 10 agents, 3 still targets of 6 sectors: the most important target
  // gets 6, the next 4, the last none.
  const auto scene =
      load_scenario("paper-two-targets", {"agents.count=10", "targets.count=3", "targets.priorities=[0, 2, 1]", "targets.motion=stationary",
                                          "controller.agent.decision.allocation=share", "controller.agent.decision.weights.priority=20"})
          .scene;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) EXPECT_EQ(committed_after(scene, seed, 600), (std::vector<int>{0, 6, 4})) << seed;
}

TEST(ShareRule, SameBytesAtAnyThreadCount) {
  const auto scene = load_scenario("open-arena", {"agents.count=200", "agents.min_spacing=3", "targets.count=10",
                                                  "controller.agent.decision.allocation=share"})
                         .scene;
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    EXPECT_EQ(test::final_hash(scene, seed, 300), test::final_hash(scene, seed, 300, SimulationOptions{2}));
    EXPECT_EQ(committed_after(scene, seed, 300), committed_after(scene, seed, 300, 2));
  }
}

// Damped switching (decision.damping, issue 36): count_mode committed
// flip-flops because every agent of a crowded target reads the same counts
// and leaves at once; a hysteresis cannot stop a herd (each agent's gain is
// many agents' worth). Damped, a herd sends about damping x gain agents.
namespace {

// Decision switches per agent per 100 steps over `steps` steps.
double switch_rate(const std::shared_ptr<const Scene>& scene, std::uint64_t seed, int steps) {
  Simulation sim(scene, seed);
  std::int64_t changes = 0;
  std::vector<std::int32_t> last(sim.state().agent_count(), -1);
  for (int k = 0; k < steps; ++k) {
    sim.step();
    for (int i = 0; i < sim.state().agent_count(); ++i) {
      const std::int32_t t = sim.state().target_of(i);
      changes += last[i] >= 0 && t != last[i];
      last[i] = t;
    }
  }
  return 100.0 * static_cast<double>(changes) / (static_cast<double>(sim.state().agent_count()) * steps);
}

}  // namespace

TEST(AgentDecision, DampedSwitchingEndsTheCommittedFlipFlop) {
  const std::string committed = "controller.agent.decision.count_mode=committed", hysteresis = "controller.agent.decision.hysteresis=40";
  const std::string seq = "controller.agent.decision.allocation=seq";
  const auto herd = load_scenario("paper-two-targets", {seq, committed, hysteresis, "controller.agent.decision.damping=0"}).scene;
  // (0.5: the default with committed counts.)
  const auto damped = load_scenario("paper-two-targets", {seq, committed, hysteresis}).scene;
  int flip_flops = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    flip_flops += switch_rate(herd, seed, 300) > 50.0;
    // (Measured: 0.05 switches per agent per 100 steps over 1000 steps, 20 seeds.)
    EXPECT_LT(switch_rate(damped, seed, 300), 2.0) << "seed " << seed;
  }
  EXPECT_GE(flip_flops, 15) << "the undamped rule did not flip-flop: the test would not see the damping's work";
  // A crowd: the herd of a target is 20 agents, and the damping needs no
  // other value (redecide did: 0.5 still let 38 switches through).
  const std::vector<std::string> crowd = {"agents.count=200",
                                          "agents.region.max=[200,200]",
                                          "arena.width=500",
                                          "arena.height=500",
                                          "targets.count=10",
                                          "targets.region.min=[100,100]",
                                          "targets.region.max=[400,400]",
                                          seq,
                                          committed};
  const auto l = load_scenario("paper-two-targets", crowd);
  EXPECT_LT(switch_rate(l.scene, 1, 300), 2.0);
  EXPECT_EQ(entrap::test::final_hash(l.scene, 2, 150, {1}), entrap::test::final_hash(l.scene, 2, 150, {2}));
  for (const char* bad : {"-1", "nan", "x"}) {
    const std::string e = entrap::test::scenario_error(
        [&] { load_scenario("paper-two-targets", {std::string("controller.agent.decision.damping=") + bad}); });
    EXPECT_NE(e.find("controller.agent.decision.damping"), std::string::npos) << e;
  }
}

TEST(ShareRule, ChoosesTheFarTargetOnUnevenPaths) {
  // Two still targets 50 m and 180 m from the serpentine maze's last gap:
  // Seq (path length + 20 per agent counted) sends the far one too few
  // agents to fill its six sectors; the share rule gives each its six.
  const std::string scene = std::string(ENTRAP_SOURCE_DIR) + "/scenarios/allocation/serpentine-near-far.yaml";
  const auto seq = load_scenario(scene, {"controller.agent.decision.allocation=seq", "controller.agent.decision.damping=0"}).scene;
  const auto share = load_scenario(scene, {"controller.agent.decision.allocation=share"}).scene;
  int short_far = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    short_far += committed_after(seq, seed, 1500)[1] < 6;
    EXPECT_EQ(committed_after(share, seed, 1500), (std::vector<int>{6, 6})) << "seed " << seed;
  }
  EXPECT_GE(short_far, 7) << "Seq filled the far target: the test would not see the share rule's work";
}

TEST(ShareRule, CrowdSharesStayNearTheEvenShare) {
  // 200 agents, 10 Levy targets (bench/crowd-200-10.yaml): the Seq decision
  // alone lets the committed counts wander far from the even 20 (0 to 40
  // measured); the defaults keep them within 20 +- 4 in most samples
  // (92 % over 100 seeds: experiments/allocation_table.py).
  const std::string scene = std::string(ENTRAP_SOURCE_DIR) + "/bench/crowd-200-10.yaml";
  auto within = [&](const std::vector<std::string>& keys) {
    const auto s = load_scenario(scene, keys).scene;
    int in = 0, all = 0;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Simulation sim(s, seed);
      sim.run(750);
      for (int k = 0; k < 5; ++k) {
        sim.run(50);
        std::vector<int> c(10, 0);
        for (const std::int32_t t : sim.state().target)
          if (t >= 0) ++c[t];
        for (const int n : c) in += n >= 16 && n <= 24;
        all += 10;
      }
    }
    return static_cast<double>(in) / all;
  };
  const double seq = within({"controller.agent.decision.allocation=seq"}), share = within({});
  EXPECT_GE(share, 0.85);
  EXPECT_LT(seq, share - 0.1);
}
