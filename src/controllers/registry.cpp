// The controller registry: the built-in entries (each controller's own
// factory reads its parameters) and the ones programs register.
#include <algorithm>
#include <deque>
#include <mutex>
#include <stdexcept>

#include "entrap/agent.hpp"
#include "entrap/controller.hpp"
#include "entrap/grn.hpp"

namespace entrap {

namespace {

// The registry: built-ins first, then what programs register. A deque, so
// that entries found earlier stay where they are when more are added.
struct Registry {
  std::mutex lock;
  std::deque<ControllerEntry> entries;
  Registry() {
    entries.push_back({"agent", "AGENT: adaptive grouping entrapping (Wang et al. 2022)", make_agent_controller});
    entries.push_back({"grn", "GRN: gene regulatory network entrapping, the paper's baseline (Jin 2012, Peng 2016)", make_grn_controller});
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
