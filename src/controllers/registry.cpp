#include "entrap/agent.hpp"
#include "entrap/controller.hpp"
#include "entrap/grn.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"

namespace entrap {

// Controllers are added here by name; the scenario's controller.name picks one.
const std::vector<ControllerEntry>& controller_registry() {
  static const std::vector<ControllerEntry> registry = {
      {"agent", "AGENT: adaptive grouping entrapping (Wang et al. 2022)",
       [](ParamReader& params, const Scene& scene) -> std::unique_ptr<Controller> {
         return std::make_unique<AgentController>(read_agent_params(params, scene.agent.v_limit));
       }},
      {"grn", "GRN: gene regulatory network entrapping, the paper's baseline (Jin 2012, Peng 2016)",
       [](ParamReader& params, const Scene& scene) -> std::unique_ptr<Controller> {
         return std::make_unique<GrnController>(read_grn_params(params, scene.agent.v_limit));
       }},
  };
  return registry;
}

const ControllerEntry* find_controller(std::string_view name) {
  for (const auto& e : controller_registry())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace entrap
