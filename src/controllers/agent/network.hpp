// The learned Seq decision (decision.model: mlp): the factors of one
// target, normalised, through a SeqNetwork to a score. Inline, for the
// batched command (batch.cpp); no allocation (the layers' values live in
// fixed arrays of SeqNetwork::max_width).
#pragma once

#include <algorithm>
#include <cmath>
#include <span>

#include "controllers/agent/seq.hpp"
#include "entrap/agent.hpp"

namespace entrap::agent_detail {

// The factors' indices in seq_network_factors().
enum NetworkFactor { nf_distance = 0, nf_count = 1, nf_deficit = 2, nf_priority = 3, nf_own = 4, network_factor_count = 5 };

// A network ready to run: its inputs as factor indices, its layer widths.
struct NetworkPlan {
  int inputs[network_factor_count] = {};
  int input_count = 0;
  int widths[SeqNetwork::max_layers + 2] = {};  // inputs, hidden..., 1
  int layers = 0;                               // weight layers (hidden + 1)
  const double* weights = nullptr;
  bool tanh = false;
  double inv_distance = 1.0;  // 1 / count_radius
  int distance_input = -1;    // where distance is among the inputs (-1: not one)
};

NetworkPlan plan_network(const AgentParams& P);

// The raw factor values of target t for the agent of `o` (own: its own
// target's index), r the distance r_itn in metres, need the target's need
// (0 when unknown).
struct NetworkInputs {
  double v[network_factor_count];
};
inline NetworkInputs network_inputs(const AgentParams& P, const Observation& o, int own, int t, double r, int need) {
  const TargetView& tv = o.targets[t];
  NetworkInputs in;
  const bool self = P.count_mode == CountMode::committed ? own == t : norm2(tv.position - o.position) < P.count_radius * P.count_radius;
  const double counted = (P.count_mode == CountMode::committed ? tv.committed : tv.nearby) - (self ? 1 : 0);
  in.v[nf_distance] = r;
  in.v[nf_count] = counted;
  in.v[nf_deficit] = need - (tv.committed - (own == t ? 1 : 0));
  in.v[nf_priority] = -tv.priority;
  in.v[nf_own] = own == t ? 1.0 : 0.0;
  return in;
}

// The normalised value of input i (factor f, raw value v).
inline double network_input(const NetworkPlan& N, int f, double v) {
  return f == nf_distance ? v * N.inv_distance : (f == nf_count || f == nf_deficit) ? v * 0.125 : v;
}

// Layers l0 onward from the values `in` (widths[l0] of them): the score.
inline double network_tail(const NetworkPlan& N, int l0, const double* w, double* in, double* out) {
  for (int l = l0; l < N.layers; ++l) {
    const int ni = N.widths[l], no = N.widths[l + 1];
    const double* bias = w + static_cast<std::size_t>(ni) * no;
    const bool last = l + 1 == N.layers;
    for (int j = 0; j < no; ++j) {
      const double* row = w + static_cast<std::size_t>(j) * ni;
      double s = bias[j];
      for (int i = 0; i < ni; ++i) s += row[i] * in[i];
      out[j] = last ? s : N.tanh ? std::tanh(s) : std::max(s, 0.0);
    }
    w = bias + no;
    std::swap(in, out);
  }
  return in[0];
}

// With hidden layers, the first layer's sums over every input but the
// distance depend on the target only: prepare_step computes them once a
// step for each target, with the agent counted there and without, for an
// agent that is not committed to it (network_prefix); its score is then
// network_score_from (8 multiply-adds for 8 neurons instead of 5 x 8). The
// own target is scored whole (network_score). Where they live in the step
// values: after the run grid, (2 x target + counted) x width + neuron.
inline std::size_t network_offset(int targets, int corner_bound) {
  return run_offset(targets, corner_bound) + target_index::run_size(targets, 2);
}
inline std::size_t network_prefix_size(const AgentParams& P, int targets) {
  return P.model == DecisionModel::mlp && !P.network.hidden.empty() ? 2 * static_cast<std::size_t>(targets) * P.network.hidden[0] : 0;
}
inline void network_prefix(const NetworkPlan& N, const NetworkInputs& raw, double* pre) {
  const int ni = N.widths[0], h = N.widths[1];
  const double* bias = N.weights + static_cast<std::size_t>(ni) * h;
  for (int j = 0; j < h; ++j) {
    const double* row = N.weights + static_cast<std::size_t>(j) * ni;
    double s = bias[j];
    for (int i = 0; i < ni; ++i)
      if (i != N.distance_input) s += row[i] * network_input(N, N.inputs[i], raw.v[N.inputs[i]]);
    pre[j] = s;
  }
}
inline double network_score_from(const NetworkPlan& N, const double* pre, double distance) {
  double a[SeqNetwork::max_width], b[SeqNetwork::max_width];
  const int ni = N.widths[0], h = N.widths[1];
  const double x = distance * N.inv_distance;
  for (int j = 0; j < h; ++j) {
    double s = pre[j];
    if (N.distance_input >= 0) s += N.weights[static_cast<std::size_t>(j) * ni + N.distance_input] * x;
    a[j] = N.tanh ? std::tanh(s) : std::max(s, 0.0);
  }
  return network_tail(N, 1, N.weights + static_cast<std::size_t>(ni) * h + h, a, b);
}

// The score of one target: the normalised inputs through the layers. The
// scales are powers of two where they are fixed (8), so a network without
// hidden layers whose weights are a x count_radius and b x 8 scores exactly
// a r + b N when count_radius is a power of two (tested).
inline double network_score(const NetworkPlan& N, const NetworkInputs& raw) {
  double a[SeqNetwork::max_width], b[SeqNetwork::max_width];
  for (int i = 0; i < N.input_count; ++i) a[i] = network_input(N, N.inputs[i], raw.v[N.inputs[i]]);
  return network_tail(N, 0, N.weights, a, b);
}

// The score of target t for the agent of `o` (own target index `own`), r
// its distance (metres): whole for the own target or without hidden
// layers; else from the step's prefix (the agent counted there when, by
// radius, it is within the count radius).
inline double network_score_of(const AgentParams& P, const NetworkPlan& N, const Observation& o, int own, int t, double r,
                               std::span<const int> need, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  const std::size_t at = network_offset(nt, corner_bound);
  if (t == own || N.layers < 2 || o.step_values.size() < at + network_prefix_size(P, nt))
    return network_score(N, network_inputs(P, o, own, t, r, need_of(need, o.targets[t].id)));
  const bool counted = P.count_mode == CountMode::radius && norm2(o.targets[t].position - o.position) < P.count_radius * P.count_radius;
  return network_score_from(N, o.step_values.data() + at + (2 * static_cast<std::size_t>(t) + (counted ? 1 : 0)) * N.widths[1], r);
}

}  // namespace entrap::agent_detail
