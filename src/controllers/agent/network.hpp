// The learned Seq decision (decision.model: mlp): the factors of one
// target, normalised, through a SeqNetwork to a score. Inline, for the
// batched command (batch.cpp); no allocation (the layers' values live in
// fixed arrays of SeqNetwork::max_width).
#pragma once

#include <algorithm>
#include <cmath>
#include <span>

#include "entrap/agent.hpp"

namespace entrap::agent_detail {

// The factors' indices in seq_network_factors().
enum NetworkFactor { f_distance = 0, f_count = 1, f_deficit = 2, f_priority = 3, f_own = 4, factor_count = 5 };

// A network ready to run: its inputs as factor indices, its layer widths.
struct NetworkPlan {
  int inputs[factor_count] = {};
  int input_count = 0;
  int widths[SeqNetwork::max_layers + 2] = {};  // inputs, hidden..., 1
  int layers = 0;                               // weight layers (hidden + 1)
  const double* weights = nullptr;
  bool tanh = false;
  double inv_distance = 1.0;  // 1 / count_radius
};

NetworkPlan plan_network(const AgentParams& P);

// The raw factor values of target t for the agent of `o` (own: its own
// target's index), r the distance r_itn in metres, need the target's need
// (0 when unknown).
struct NetworkInputs {
  double v[factor_count];
};
inline NetworkInputs network_inputs(const AgentParams& P, const Observation& o, int own, int t, double r, int need) {
  const TargetView& tv = o.targets[t];
  NetworkInputs in;
  const bool self = P.count_mode == CountMode::committed ? own == t : norm2(tv.position - o.position) < P.count_radius * P.count_radius;
  const double counted = (P.count_mode == CountMode::committed ? tv.committed : tv.nearby) - (self ? 1 : 0);
  in.v[f_distance] = r;
  in.v[f_count] = counted;
  in.v[f_deficit] = need - (tv.committed - (own == t ? 1 : 0));
  in.v[f_priority] = -tv.priority;
  in.v[f_own] = own == t ? 1.0 : 0.0;
  return in;
}

// The score of one target: the normalised inputs through the layers. The
// scales are powers of two where they are fixed (8), so a network without
// hidden layers whose weights are a x count_radius and b x 8 scores exactly
// a r + b N when count_radius is a power of two (tested).
inline double network_score(const NetworkPlan& N, const NetworkInputs& raw) {
  double a[SeqNetwork::max_width], b[SeqNetwork::max_width];
  for (int i = 0; i < N.input_count; ++i) {
    const int f = N.inputs[i];
    const double v = raw.v[f];
    a[i] = f == f_distance ? v * N.inv_distance : (f == f_count || f == f_deficit) ? v * 0.125 : v;
  }
  const double* w = N.weights;
  double* in = a;
  double* out = b;
  for (int l = 0; l < N.layers; ++l) {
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

}  // namespace entrap::agent_detail
