// The learned Seq decision (decision.model: mlp, issue 41): a network that
// is the linear rule gives the linear rule's bytes; the factors'
// normalisation; the tie rule; the same bytes at any thread count; bad
// networks are one line naming the key.
#include "controllers/agent/network.hpp"

#include <gtest/gtest.h>
#include <string>
#include <vector>

#include "entrap/agent.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "helpers.hpp"
#include "invariants.hpp"

using namespace entrap;
using namespace entrap::agent_detail;

namespace {

const std::string model = "controller.agent.decision.model=mlp";

// A network with no hidden layer whose weights are Eq. 10's a x count_radius
// and b x 8 (count_radius 32 m, a power of two): a r + b N exactly.
const std::string linear_net = "controller.agent.decision.mlp={factors: [distance, count], weights: [32, 160, 0]}";

// What agent 1 at p, committed to target `own`, observes of `targets`
// with the step's values.
Observation observed(const Scene& scene, std::span<const TargetView> targets, std::span<const double> values, Vec2 p, int own) {
  Observation o{};
  o.id = 1;
  o.position = p;
  o.target = own;
  o.targets = targets;
  o.scene = &scene;
  o.step_values = values;
  return o;
}

}  // namespace

TEST(SeqNetwork, TheLinearRuleAsANetworkGivesItsBytes) {
  // Open (the Seq scan), many targets (the targets' grids: the network
  // scans them all), a maze with geodesic path lengths, committed counts.
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"paper-two-targets", {}},
      {"maze-rooms", {}},
      {std::string(ENTRAP_SOURCE_DIR) + "/bench/crowd-200-10.yaml", {}},
      {"paper-two-targets", {"controller.agent.decision.count_mode=committed"}},
      {"paper-two-targets", {"preset=paper"}},
  };
  for (const auto& [scene, keys] : cases) {
    std::vector<std::string> net = keys;
    net.push_back(model);
    net.push_back(linear_net);
    const auto linear = load_scenario(scene, keys).scene, network = load_scenario(scene, net).scene;
    for (std::uint64_t seed = 1; seed <= 2; ++seed)
      EXPECT_EQ(test::final_hash(linear, seed, 400), test::final_hash(network, seed, 400)) << scene << " seed " << seed;
  }
}

TEST(SeqNetwork, FactorsAreNormalisedAsDocumented) {
  AgentParams P;
  P.count_radius = 40.0;
  P.network.factors = seq_network_factors();
  // One factor at a time: weight 1 on it, 0 elsewhere, no hidden layer.
  TargetView targets[2] = {{0, {100, 0}, {}, 2.0, 7, 3}, {1, {0, 30}, {}, 0.5, 4, 9}};
  Observation o{};
  o.id = 3;
  o.position = {0, 0};
  o.target = 0;
  o.targets = std::span<const TargetView>(targets, 2);
  const int own = 0;
  for (int f = 0; f < network_factor_count; ++f) {
    P.network.weights.assign(P.network.size(), 0.0);
    P.network.weights[f] = 1.0;
    const NetworkPlan N = plan_network(P);
    // Target 1, 30 m away: inside the count radius, so the agent is among
    // its 9 nearby and counts 8 others; committed elsewhere, so all 4
    // committed are others (need 6: deficit 2).
    const double s = network_score(N, network_inputs(P, o, own, 1, 30.0, 6));
    const double expected[network_factor_count] = {30.0 / 40.0, 8.0 / 8.0, (6.0 - 4.0) / 8.0, -0.5, 0.0};
    EXPECT_DOUBLE_EQ(s, expected[f]) << seq_network_factors()[f];
    // Target 0, its own: itself left out of the committed count; 100 m is
    // beyond the count radius, so the nearby count is all 3.
    const double s0 = network_score(N, network_inputs(P, o, own, 0, 100.0, 6));
    const double expected0[network_factor_count] = {100.0 / 40.0, 3.0 / 8.0, (6.0 - 6.0) / 8.0, -2.0, 1.0};
    EXPECT_DOUBLE_EQ(s0, expected0[f]) << seq_network_factors()[f];
  }
  // A hidden layer: relu and tanh.
  P.network.factors = {"own"};
  P.network.hidden = {1};
  P.network.weights = {-2.0, 0.5, 3.0, 1.0};  // hidden = act(-2 x own + 0.5), out = 3 hidden + 1
  EXPECT_DOUBLE_EQ(network_score(plan_network(P), network_inputs(P, o, own, 0, 1.0, 0)), 1.0);          // relu(-1.5) = 0
  EXPECT_DOUBLE_EQ(network_score(plan_network(P), network_inputs(P, o, own, 1, 1.0, 0)), 3 * 0.5 + 1);  // relu(0.5)
  P.network.tanh = true;
  EXPECT_DOUBLE_EQ(network_score(plan_network(P), network_inputs(P, o, own, 0, 1.0, 0)), 3 * std::tanh(-1.5) + 1);
}

TEST(SeqNetwork, TiesGoToTheLowestTargetAndThreadsDoNotMatter) {
  // Every target scores 0: every agent takes target 0 (the Seq decision's
  // tie rule), with the Seq decision alone.
  const auto flat = load_scenario("paper-two-targets", {"controller.agent.decision.allocation=seq", model,
                                                        "controller.agent.decision.mlp={factors: [distance], weights: [0, 0]}"})
                        .scene;
  Simulation sim(flat, 1);
  sim.step();
  for (int i = 0; i < sim.state().agent_count(); ++i) EXPECT_EQ(sim.state().target_of(i), 0) << i;
  // A network with two hidden layers on 200 agents and 10 targets: the
  // same bytes at 1 and 2 threads.
  std::string w;
  for (int k = 0; k < 5 * 6 + 6 + 6 * 4 + 4 + 4 + 1; ++k) w += (k ? ", " : "") + std::to_string(((k * 37) % 19 - 9) / 10.0);
  const auto l = load_scenario(std::string(ENTRAP_SOURCE_DIR) + "/bench/crowd-200-10.yaml",
                               {model, "controller.agent.decision.mlp={hidden: [6, 4], activation: tanh, weights: [" + w + "]}"});
  EXPECT_EQ(test::final_hash(l.scene, 2, 200, {1}), test::final_hash(l.scene, 2, 200, {2}));
}

TEST(SeqNetwork, BadNetworksAreOneLineNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"controller.agent.decision.mlp={factors: [distance], weights: [1, 2, 3]}",
       "controller.agent.decision.mlp.weights: expected 2 weights for the layers 1 -> 1"},
      {"controller.agent.decision.mlp={factors: [distance], weights: [1, .nan]}", "controller.agent.decision.mlp.weights[1]"},
      {"controller.agent.decision.mlp={factors: [distnace], weights: [1, 0]}", "unknown value 'distnace'; did you mean 'distance'?"},
      {"controller.agent.decision.mlp={factors: [own, own], weights: [1, 0, 0]}", "the factor 'own' is given twice"},
      {"controller.agent.decision.mlp={factors: [own], hidden: [2.5], weights: [1, 0]}", "controller.agent.decision.mlp.hidden"},
      {"controller.agent.decision.mlp={factors: [own], hidden: [1, 1, 1, 1, 1], weights: [1]}", "at most 4 hidden layers"},
      {"controller.agent.decision.mlp={factors: [own]}", "controller.agent.decision.mlp.weights: is required"},
      {"controller.agent.decision.mlp={factors: [own], weights: [1, 0], depth: 3}", "controller.agent.decision.mlp.depth"},
  };
  for (const auto& [set, expected] : cases) {
    const std::string e = test::scenario_error([&] { load_scenario("paper-two-targets", {model, set}); });
    EXPECT_NE(e.find(expected), std::string::npos) << set << "\n" << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  const std::string e = test::scenario_error(
      [&] { load_scenario("paper-two-targets", {"controller.agent.decision.mlp={factors: [own], weights: [1, 0]}"}); });
  EXPECT_NE(e.find("controller.agent.decision.mlp: applies to model: mlp only"), std::string::npos) << e;
}

TEST(SeqNetwork, TheStepsPrefixScoresAsTheWholeNetwork) {
  // With hidden layers, a target other than the agent's own is scored from
  // the first layer's target-only sums that prepare_step leaves in the step
  // values: the same score as the whole network, up to the order of the
  // sums' roundings, the agent counted at the target or not.
  std::string w;
  for (int k = 0; k < 5 * 4 + 4 + 4 * 3 + 3 + 3 + 1; ++k) w += (k ? ", " : "") + std::to_string(((k * 29) % 17 - 8) / 7.0);
  const auto l =
      load_scenario("paper-two-targets",
                    {"targets.count=6", model, "controller.agent.decision.mlp={hidden: [4, 3], activation: tanh, weights: [" + w + "]}"});
  const Scene& scene = *l.scene;
  const auto& ctl = dynamic_cast<const AgentController&>(*scene.controller);
  const NetworkPlan N = plan_network(ctl.params());
  const std::span<const int> need = agent_share_needs(scene);
  ASSERT_EQ(need.size(), 6u);
  std::vector<TargetView> targets;
  for (int t = 0; t < 6; ++t) targets.push_back({t, {40.0 + 30 * t, 100.0 + 7 * t}, {}, 0.5 * t, t % 3, (t * 5) % 4});
  std::vector<double> values(ctl.step_values_size(6));
  ctl.prepare_step(scene, targets, values);
  for (const Vec2 p : {Vec2{50, 110}, Vec2{120, 90}, Vec2{200, 140}}) {
    const Observation o = observed(scene, targets, values, p, 2);
    for (int t = 0; t < 6; ++t) {
      const double r = norm(targets[t].position - p);
      const double whole = network_score(N, network_inputs(ctl.params(), o, 2, t, r, need[t]));
      EXPECT_NEAR(network_score_of(ctl.params(), N, o, 2, t, r, need, 0), whole, 1e-12 * (1 + std::abs(whole))) << t;
    }
  }
}

TEST(SeqNetwork, TheBatchsBlocksScoreAsTargetAfterTarget) {
  // One relu hidden layer: the batch scores network_lanes targets a lane
  // each (network_block), with the sums of network_score_of in its order:
  // the same doubles, for the agent's own target, one it counts itself at
  // and the rest, with radius and committed counts; and the whole network's
  // scores up to rounding.
  std::string w;
  for (int k = 0; k < 5 * 6 + 6 + 6 + 1; ++k) w += (k ? ", " : "") + std::to_string(((k * 31) % 23 - 11) / 6.0);
  for (const std::string mode : {"radius", "committed"}) {
    const auto l = load_scenario("paper-two-targets", {"targets.count=7", model, "controller.agent.decision.count_mode=" + mode,
                                                       "controller.agent.decision.mlp={hidden: [6], weights: [" + w + "]}"});
    const Scene& scene = *l.scene;
    const auto& ctl = dynamic_cast<const AgentController&>(*scene.controller);
    const NetworkPlan N = plan_network(ctl.params());
    ASSERT_TRUE(N.single_relu);
    const std::span<const int> need = agent_share_needs(scene);
    std::vector<TargetView> targets;
    for (int t = 0; t < 7; ++t) targets.push_back({t, {40.0 + 25 * t, 100.0 + 9 * t}, {}, 0.5 * t, t % 4, (t * 3) % 5});
    std::vector<double> values(ctl.step_values_size(7));
    ctl.prepare_step(scene, targets, values);
    const std::size_t stride = network_stride(7);
    const double* rows = values.data() + network_offset(7, 0);
    // (At target 3, its own; 22 m from target 4; far from every target.)
    for (const Vec2 p : {Vec2{115, 127}, Vec2{150, 116}, Vec2{300, 20}}) {
      const Observation o = observed(scene, targets, values, p, 3);
      double r2[8], score[8];
      network_block<2>(ctl.params(), N, rows, stride, 0, p, 3, r2, score);
      for (int t = 0; t < 7; ++t) {
        const double r = norm(targets[t].position - p);
        EXPECT_EQ(score[t], network_score_of(ctl.params(), N, o, 3, t, r, need, 0)) << mode << " " << t;
        // (And the whole network's score, computed apart, up to the order of the sums.)
        const double whole = network_score(N, network_inputs(ctl.params(), o, 3, t, r, need[t]));
        EXPECT_NEAR(score[t], whole, 1e-12 * (1 + std::abs(whole))) << mode << " " << t;
      }
    }
  }
}
