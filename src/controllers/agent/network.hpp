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
  // With hidden layers, per first-layer neuron (set up to its width only:
  // a plan is made once a batch): the weight of the distance (0 when it is
  // not an input), what the agent counting itself at the target adds (the
  // count one less: - w_count / 8) and what the target being its own adds
  // (the deficit one more, own 1: w_deficit / 8 + w_own).
  double distance_w[SeqNetwork::max_width];
  double counted_w[SeqNetwork::max_width];
  double own_w[SeqNetwork::max_width];
  // One relu hidden layer (the trained shape): the output weights and bias,
  // for network_block.
  bool single_relu = false;
  double out_w[SeqNetwork::max_width];
  double out_b = 0.0;
};

NetworkPlan plan_network(const AgentParams& P);

// Whether the agent counts itself at a target (own: it is its own; r2 its
// squared distance, m^2): its own target with committed counts, within
// count_radius with radius counts.
inline bool network_counted(const AgentParams& P, bool own, double r2) {
  return P.count_mode == CountMode::committed ? own : r2 < P.count_radius * P.count_radius;
}

// The raw factor values of target `tv` for an agent whose own target it is
// or not (`own`), that counts itself there or not (`counted`), r the
// distance r_itn in metres, need the target's need (0 when unknown).
struct NetworkInputs {
  double v[network_factor_count];
};
inline NetworkInputs network_raw(const AgentParams& P, const TargetView& tv, bool own, bool counted, double r, int need) {
  NetworkInputs in;
  in.v[nf_distance] = r;
  in.v[nf_count] = (P.count_mode == CountMode::committed ? tv.committed : tv.nearby) - (counted ? 1 : 0);
  in.v[nf_deficit] = need - (tv.committed - (own ? 1 : 0));
  in.v[nf_priority] = -tv.priority;
  in.v[nf_own] = own ? 1.0 : 0.0;
  return in;
}
// Target t's for the agent of `o` (own: its own target's index).
inline NetworkInputs network_inputs(const AgentParams& P, const Observation& o, int own, int t, double r, int need) {
  const TargetView& tv = o.targets[t];
  return network_raw(P, tv, own == t, network_counted(P, own == t, norm2(tv.position - o.position)), r, need);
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

// With hidden layers, a first-layer neuron's sum is the sum over the
// target's factors as an agent elsewhere, not committed to it, sees them
// (the prefix), plus what the agent's own facts add: counted (it counts
// itself there: its own target with committed counts, within count_radius
// with radius counts), own, and the distance. prepare_step computes the
// prefixes once a step (network_prefix); a target's score is then
// network_score_from (8 neurons: 8 x 4 multiply-adds instead of 8 x 5, the
// layer's rest as network_tail). Every score of a network with hidden
// layers is computed so (the agent's own target too), with one order of
// sums. Where they live in the step values: after the run grid, rows of
// `stride` values (the targets padded to network_lanes): the targets' x,
// their y, then neuron j's prefixes in row 2 + j, so that consecutive
// targets are consecutive (network_block).
constexpr int network_lanes = 4;
inline std::size_t network_stride(int targets) {
  return static_cast<std::size_t>((targets + network_lanes - 1) / network_lanes * network_lanes);
}
inline std::size_t network_offset(int targets, int corner_bound) {
  return run_offset(targets, corner_bound) + target_index::run_size(targets, 2);
}
inline std::size_t network_prefix_size(const AgentParams& P, int targets) {
  return P.model == DecisionModel::mlp && !P.network.hidden.empty()
             ? (2 + static_cast<std::size_t>(P.network.hidden[0])) * network_stride(targets)
             : 0;
}
// The prefix of one target (raw: its factors with count, deficit and own
// as an agent not committed to it and not counted sees them), written at
// pre[j x stride].
inline void network_prefix(const NetworkPlan& N, const NetworkInputs& raw, double* pre, std::size_t stride) {
  const int ni = N.widths[0], h = N.widths[1];
  const double* bias = N.weights + static_cast<std::size_t>(ni) * h;
  for (int j = 0; j < h; ++j) {
    const double* row = N.weights + static_cast<std::size_t>(j) * ni;
    double s = bias[j];
    for (int i = 0; i < ni; ++i)
      if (i != N.distance_input) s += row[i] * network_input(N, N.inputs[i], raw.v[N.inputs[i]]);
    pre[j * stride] = s;
  }
}
// Neuron j's sum from its prefix: counted and own 0 or 1, x the
// normalised distance.
inline double network_first(const NetworkPlan& N, int j, double pre, double counted, double own, double x) {
  return ((pre + counted * N.counted_w[j]) + own * N.own_w[j]) + N.distance_w[j] * x;
}
inline double network_score_from(const NetworkPlan& N, const double* pre, std::size_t stride, bool counted, bool own, double distance) {
  double a[SeqNetwork::max_width], b[SeqNetwork::max_width];
  const int ni = N.widths[0], h = N.widths[1];
  const double x = distance * N.inv_distance;
  for (int j = 0; j < h; ++j) {
    const double s = network_first(N, j, pre[j * stride], counted ? 1.0 : 0.0, own ? 1.0 : 0.0, x);
    a[j] = N.tanh ? std::tanh(s) : std::max(s, 0.0);
  }
  return network_tail(N, 1, N.weights + static_cast<std::size_t>(ni) * h + h, a, b);
}

// Targets t0 to t0 + Blocks x network_lanes - 1 from the step's rows
// (`rows`, each `stride` long) for an agent at p committed to target index
// `own`, for a plan with single_relu: their squared distances r2 (m^2) and
// scores, the sums of network_score_from in its order, one target per lane
// (the blocks side by side, so that their sums do not wait on each other).
template <int Blocks>
inline void network_block(const AgentParams& P, const NetworkPlan& N, const double* rows, std::size_t stride, int t0, Vec2 p, int own,
                          double* r2, double* score) {
  constexpr int L = Blocks * network_lanes;
  double x[L], counted[L], mine[L], acc[L];
  const double* px = rows + t0;
  const double* py = rows + stride + t0;
  for (int k = 0; k < L; ++k) {
    const double dx = px[k] - p.x, dy = py[k] - p.y;
    r2[k] = dx * dx + dy * dy;
    x[k] = std::sqrt(r2[k]) * N.inv_distance;
    mine[k] = t0 + k == own ? 1.0 : 0.0;
    counted[k] = network_counted(P, t0 + k == own, r2[k]) ? 1.0 : 0.0;
    acc[k] = N.out_b;
  }
  const double* pre = rows + 2 * stride + t0;
  for (int j = 0; j < N.widths[1]; ++j) {
    const double* q = pre + j * stride;
    const double wo = N.out_w[j];
    for (int k = 0; k < L; ++k) {
      const double s = network_first(N, j, q[k], counted[k], mine[k], x[k]);
      acc[k] += wo * (s < 0.0 ? 0.0 : s);
    }
  }
  for (int k = 0; k < L; ++k) score[k] = acc[k];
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
// its distance (metres): from the step's prefix with hidden layers, whole
// without (or without the step's values).
inline double network_score_of(const AgentParams& P, const NetworkPlan& N, const Observation& o, int own, int t, double r,
                               std::span<const int> need, int corner_bound) {
  const int nt = static_cast<int>(o.targets.size());
  const std::size_t at = network_offset(nt, corner_bound);
  if (N.layers < 2 || o.step_values.size() < at + network_prefix_size(P, nt))
    return network_score(N, network_inputs(P, o, own, t, r, need_of(need, o.targets[t].id)));
  const std::size_t stride = network_stride(nt);
  const bool counted = network_counted(P, t == own, norm2(o.targets[t].position - o.position));
  return network_score_from(N, o.step_values.data() + at + 2 * stride + t, stride, counted, t == own, r);
}

}  // namespace entrap::agent_detail
