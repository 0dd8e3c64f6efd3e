// AGENT's geodesic navigation (controller.agent.navigation: geodesic): the
// graph of shortest paths among the obstacles that it builds once per scene
// and keeps in Scene::controller_data, and the paths it shows for pictures.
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

std::shared_ptr<const ControllerSceneData> AgentController::prepare_scene(const Scene& scene) const {
  if (params_.navigation != Navigation::geodesic) return nullptr;
  return std::make_shared<const AgentSceneData>(std::make_shared<const NavigationGraph>(scene, params_.navigation_clearance));
}

std::vector<Vec2> AgentController::path(const Scene& scene, Vec2 from, Vec2 to) const {
  const NavigationGraph* g = agent_navigation(scene);
  return g ? g->path(scene, from, to) : std::vector<Vec2>{};
}

}  // namespace entrap
