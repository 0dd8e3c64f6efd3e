#include <algorithm>
#include <deque>
#include <mutex>
#include <stdexcept>

#include "entrap/agent.hpp"
#include "entrap/navigation.hpp"
#include "entrap/scene.hpp"
#include "entrap/controller.hpp"
#include "entrap/grn.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"

namespace entrap {

namespace {

// The registry: built-ins first, then what programs register. A deque, so
// that entries found earlier stay where they are when more are added.
struct Registry {
  std::mutex lock;
  std::deque<ControllerEntry> entries;
  Registry() {
    entries.push_back({"agent", "AGENT: adaptive grouping entrapping (Wang et al. 2022)",
                       [](ParamReader& params, const Scene& scene) -> std::unique_ptr<Controller> {
                         const AgentParams P = read_agent_params(params, scene.agent.v_limit);
                         // The graph is built once per scene, in O(nodes^3): keep it to scenes it suits.
                         const int bound = navigation_corner_bound(scene);
                         if (P.navigation == Navigation::geodesic && bound > max_navigation_corners)
                           params.fail("navigation", "geodesic navigation handles scenes of up to " + std::to_string(max_navigation_corners) +
                                                         " obstacle corners (polygon vertices + 8 per circle); this one has " +
                                                         std::to_string(bound) + " (use navigation: direct)");
                         return std::make_unique<AgentController>(P, bound);
                       }});
    entries.push_back({"grn", "GRN: gene regulatory network entrapping, the paper's baseline (Jin 2012, Peng 2016)",
                       [](ParamReader& params, const Scene& scene) -> std::unique_ptr<Controller> {
                         return std::make_unique<GrnController>(read_grn_params(params, scene.agent.v_limit));
                       }});
  }
};

Registry& registry() {
  static Registry r;
  return r;
}

// Names that work as YAML keys and file names alike.
bool valid_name(const std::string& n) {
  return !n.empty() &&
         std::all_of(n.begin(), n.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'; });
}

}  // namespace

void register_controller(ControllerEntry entry) {
  if (!valid_name(entry.name))
    throw std::invalid_argument("register_controller: '" + entry.name +
                                "' is not a controller name (lowercase letters, digits, '_' and '-')");
  if (!entry.create) throw std::invalid_argument("register_controller: '" + entry.name + "' has no factory");
  Registry& r = registry();
  const std::lock_guard<std::mutex> hold(r.lock);
  for (const auto& e : r.entries)
    if (e.name == entry.name)
      throw std::invalid_argument("register_controller: a controller named '" + entry.name + "' is already registered");
  r.entries.push_back(std::move(entry));
}

std::vector<ControllerEntry> controller_registry() {
  Registry& r = registry();
  const std::lock_guard<std::mutex> hold(r.lock);
  return {r.entries.begin(), r.entries.end()};
}

const ControllerEntry* find_controller(std::string_view name) {
  Registry& r = registry();
  const std::lock_guard<std::mutex> hold(r.lock);
  for (const auto& e : r.entries)
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace entrap
