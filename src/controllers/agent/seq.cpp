// The Seq decision (Eqs. 9, 10): its named factors, the public scalar
// forms (seq_values, seq_decision), and the step values every agent's
// decision reads (prepare_step: Seq's base per target, the geodesic fields,
// the targets' grids).
#include <stdexcept>
#include <string>

#include "controllers/agent/network.hpp"
#include "controllers/agent/seq.hpp"
#include "entrap/navigation.hpp"
#include "entrap/scene.hpp"

namespace entrap {

using namespace agent_detail;

namespace {

double factor_distance(const AgentParams&, const Observation& obs, const TargetView& t) { return norm(t.position - obs.position); }

double factor_priority(const AgentParams&, const Observation&, const TargetView& t) { return -t.priority; }

}  // namespace

namespace {

double factor_count(const AgentParams& P, const Observation& obs, const TargetView& t) {
  const SeqWeights W = seq_weights(P);
  return seq_count(W, t) - (seq_counts_self(W, obs.target, t, norm2(t.position - obs.position)) ? 1 : 0);
}

double seq_one(const AgentParams& P, const Observation& obs, const TargetView& t) {
  return seq_value(seq_weights(P), obs.target, t, norm2(t.position - obs.position));
}

}  // namespace

const std::vector<SeqFactor>& seq_factors() {
  static const std::vector<SeqFactor> factors = {{"distance", factor_distance}, {"count", factor_count}, {"priority", factor_priority}};
  return factors;
}

void seq_values(const AgentParams& P, const Observation& obs, std::span<double> out) {
  for (size_t n = 0; n < obs.targets.size(); ++n) out[n] = seq_one(P, obs, obs.targets[n]);
}

int seq_decision(const AgentParams& P, const Observation& obs) {
  // (An agent that does not reconsider this step keeps its target.)
  for (size_t i = 0; i < obs.targets.size(); ++i)
    if (obs.targets[i].id == obs.target && !reconsiders(P, obs, static_cast<int>(i))) return obs.target;
  SeqChoice c;
  for (const TargetView& t : obs.targets) c.offer(t.id, seq_one(P, obs, t), obs.target);
  const int chosen = c.decide(P, obs.target);
  // (Damped switching takes indices into the targets' span.)
  const int own = own_index(obs);
  if (own < 0 || chosen == obs.target) return chosen;
  for (size_t i = 0; i < obs.targets.size(); ++i)
    if (obs.targets[i].id == chosen) return obs.targets[damped(P, obs, own, c, static_cast<int>(i))].id;
  return chosen;
}

std::size_t AgentController::step_values_size(int targets) const {
  return network_offset(targets, corner_bound_) + network_prefix_size(params_, targets);
}

// The step values: four arrays indexed like the targets' span (by target
// id when every target is known), each padded to a whole
// block with infinities: x, y, Seq's base without the agent, and with it
// counted.
void AgentController::prepare_step(const Scene& scene, std::span<const TargetView> targets, std::span<double> values) const {
  const size_t stride = static_cast<size_t>(padded_targets(targets.size()));
  const SeqWeights W = seq_weights(params_);
  // (Infinity in the arrays' padding and the fields; the arrays' targets
  // and the grids are written whole below, so they are not filled first.)
  const int nt = static_cast<int>(targets.size());
  const double inf = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < 4; ++j) std::fill(values.begin() + j * stride + targets.size(), values.begin() + (j + 1) * stride, inf);
  std::fill(values.begin() + 4 * stride, values.begin() + std::min(values.size(), index_offset(nt, corner_bound_)), inf);
  for (size_t i = 0; i < targets.size(); ++i) {
    const TargetView& t = targets[i];
    const double n = seq_count(W, t);
    values[i] = t.position.x;
    values[stride + i] = t.position.y;
    values[2 * stride + i] = seq_base(W, n, t.priority);
    values[3 * stride + i] = seq_base(W, n - 1, t.priority);
  }
  const NavigationGraph* graph = params_.navigation == Navigation::geodesic ? agent_navigation(scene) : nullptr;
  if (graph) {
    const NavigationGraph& g = *graph;
    // (A controller made in code must be given the scene's bound.)
    if (g.size() > corner_bound_)
      throw std::invalid_argument("AgentController: geodesic navigation needs corner_bound >= " + std::to_string(g.size()) +
                                  " for this scene (navigation_corner_bound(scene)), got " + std::to_string(corner_bound_));
    for (size_t i = 0; i < targets.size(); ++i)
      g.target_field(scene, targets[i].position, values.subspan(4 * stride + i * corner_bound_, g.size()));
  }
  // The grid: each cell keeps the smallest base without the agent and the
  // smallest of both.
  const double* v = values.data();
  target_index::build(
      nt, 4, copy_stride(nt), [&](int i) { return targets[i].position; }, [&](int i, int j) { return v[(2 + j) * stride + i]; },
      [&](int j, int i) { return v[j * stride + i]; },
      values.subspan(index_offset(nt, corner_bound_), target_index::size(nt, 4, copy_stride(nt))));
  // The run grid, for Eq. 4 and the Seq decision's disc (with the two bases).
  target_index::run_build(
      nt, params_.r_trep, [&](int i) { return targets[i].position; }, 2, [&](int j, int i) { return v[(2 + j) * stride + i]; },
      values.subspan(run_offset(nt, corner_bound_)));
  // A network's rows: the targets' positions and each first-layer neuron's
  // prefix, the target as an agent elsewhere sees it (network.hpp).
  if (network_prefix_size(params_, nt) > 0 && values.size() >= step_values_size(nt)) {
    const NetworkPlan N = plan_network(params_);
    const std::span<const int> need = agent_share_needs(scene);
    double* pre = values.data() + network_offset(nt, corner_bound_);
    const std::size_t lanes = network_stride(nt);
    // (The lanes past the last target: zeros, scored and never offered.)
    std::fill(pre, pre + network_prefix_size(params_, nt), 0.0);
    for (int i = 0; i < nt; ++i) {
      const TargetView& t = targets[i];
      pre[i] = t.position.x;
      pre[lanes + i] = t.position.y;
      network_prefix(N, network_raw(params_, t, false, false, 0.0, need_of(need, t.id)), pre + 2 * lanes + i, lanes);
    }
  }
}

}  // namespace entrap
