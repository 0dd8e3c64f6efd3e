// The learned Seq decision's network (decision.model: mlp): its factors,
// its size, and the plan the batched command runs (network.hpp).
#include "controllers/agent/network.hpp"

namespace entrap {

const std::vector<std::string>& seq_network_factors() {
  static const std::vector<std::string> names = {"distance", "count", "deficit", "priority", "own"};
  return names;
}

std::size_t SeqNetwork::size() const {
  std::size_t n = 0, in = factors.size();
  for (const int h : hidden) {
    n += in * static_cast<std::size_t>(h) + static_cast<std::size_t>(h);
    in = static_cast<std::size_t>(h);
  }
  return n + in + 1;
}

namespace agent_detail {

NetworkPlan plan_network(const AgentParams& P) {
  NetworkPlan N;
  const SeqNetwork& net = P.network;
  const auto& names = seq_network_factors();
  for (const std::string& f : net.factors) {
    const int k = static_cast<int>(std::find(names.begin(), names.end(), f) - names.begin());
    if (k == nf_distance) N.distance_input = N.input_count;
    N.inputs[N.input_count++] = k;
  }
  N.widths[0] = N.input_count;
  for (const int h : net.hidden) N.widths[++N.layers] = h;
  N.widths[++N.layers] = 1;
  N.weights = net.weights.data();
  N.tanh = net.tanh;
  N.inv_distance = 1.0 / P.count_radius;
  if (N.layers >= 2) {
    const int ni = N.widths[0], h = N.widths[1];
    auto weight = [&](int j, int factor) {
      for (int i = 0; i < ni; ++i)
        if (N.inputs[i] == factor) return N.weights[static_cast<std::size_t>(j) * ni + i];
      return 0.0;
    };
    for (int j = 0; j < h; ++j) {
      N.distance_w[j] = weight(j, nf_distance);
      N.counted_w[j] = -0.125 * weight(j, nf_count);
      N.own_w[j] = 0.125 * weight(j, nf_deficit) + weight(j, nf_own);
    }
    N.single_relu = N.layers == 2 && !N.tanh;
    if (N.single_relu) {
      for (int j = 0; j < h; ++j) N.out_w[j] = N.weights[static_cast<std::size_t>(ni) * h + h + j];
      N.out_b = N.weights[static_cast<std::size_t>(ni) * h + 2 * h];
    }
  }
  return N;
}

}  // namespace agent_detail

}  // namespace entrap
