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
  return N;
}

}  // namespace agent_detail

}  // namespace entrap
