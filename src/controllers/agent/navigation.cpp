// What AGENT keeps per scene in Scene::controller_data: geodesic
// navigation's graph of shortest paths among the obstacles (and the paths
// it shows for pictures), and the share rule's needs.
// (The Seq decision and the approach along these paths are in batch.cpp.)
#include <algorithm>

#include "entrap/agent.hpp"
#include "entrap/navigation.hpp"
#include "entrap/scene.hpp"

namespace entrap {

const NavigationGraph* agent_navigation(const Scene& scene) {
  const auto* data = dynamic_cast<const AgentSceneData*>(scene.controller_data.get());
  return data ? data->navigation.get() : nullptr;
}

std::span<const int> agent_share_needs(const Scene& scene) {
  const auto* data = dynamic_cast<const AgentSceneData*>(scene.controller_data.get());
  return data ? std::span<const int>(data->share_need) : std::span<const int>{};
}

std::vector<int> share_needs(const Scene& scene) {
  const int nt = scene.target_count(), n = std::max(scene.agent_count(), 0), s = std::max(scene.sectors, 1);
  if (nt == 0) return {};
  if (n >= s * nt) return std::vector<int>(nt, n / nt);
  // Fewer agents than sectors: whole targets first, by priority then id.
  std::vector<int> order(nt), need(nt, 0);
  for (int k = 0; k < nt; ++k) order[k] = k;
  const auto& targets = scene.target_placement.targets;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return targets[a].priority > targets[b].priority; });
  int left = n;
  for (const int k : order) {
    need[k] = std::min(s, left);
    left -= need[k];
  }
  return need;
}

std::shared_ptr<const ControllerSceneData> AgentController::prepare_scene(const Scene& scene) const {
  const bool geodesic = params_.navigation == Navigation::geodesic;
  const bool network = params_.model == DecisionModel::mlp;
  if (!geodesic && !params_.share && !network) return nullptr;
  auto data = std::make_shared<AgentSceneData>();
  if (geodesic) data->navigation = std::make_shared<const NavigationGraph>(scene, params_.navigation_clearance);
  // (One list for the share rule and a network's deficit factor.)
  if (params_.share || network) data->share_need = share_needs(scene);
  return data;
}

std::vector<Vec2> AgentController::path(const Scene& scene, Vec2 from, Vec2 to) const {
  const NavigationGraph* g = agent_navigation(scene);
  return g ? g->path(scene, from, to) : std::vector<Vec2>{};
}

}  // namespace entrap
