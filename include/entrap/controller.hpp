// The controller plug-in interface. A controller is created once from its
// scenario parameters, is immutable, and is asked for one agent's command
// from that agent's observation (a frozen snapshot), so that every agent of
// a step can be computed in any order and on any number of threads.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct Scene;
class ParamReader;

// Another agent as agent i sees it.
struct NeighbourView {
  Vec2 position;  // m
  Vec2 velocity;  // m/step
  std::int32_t id;
  std::int32_t target;  // the target it has committed to (broadcast), -1 for none
};

// A target as every agent sees it, with the step's per-target reductions.
struct TargetView {
  std::int32_t id;
  Vec2 position;           // m
  Vec2 velocity;           // m/step
  double priority;         // larger is more important
  std::int32_t committed;  // agents whose committed target is this one (all agents)
  std::int32_t nearby;     // agents within the controller's count_radius() of it
};

// What agent `id` observes at the start of a step.
struct Observation {
  std::int32_t id;
  Vec2 position;        // m
  Vec2 velocity;        // m/step
  std::int32_t target;  // its own committed target from the last step, -1 at the start
  // Other agents closer than sensing_range(), in the step's canonical order
  // (by grid cell, then id; by id for swarms of 64 or fewer and for the
  // sensing model's packets): the same for every search and thread count.
  std::span<const NeighbourView> neighbours;
  std::span<const TargetView> targets;
  // The walls and obstacles (geometry is known to every agent).
  const Scene* scene;
  // This agent's controller memory from the last step (memory_per_agent() values).
  std::span<const double> memory;
  // What the controller's prepare_step() computed for this step (the same for
  // every agent: derived from the targets all agents observe).
  std::span<const double> step_values;
};

// What a controller answers for one agent.
struct Command {
  Vec2 velocity;        // desired velocity, m/step
  std::int32_t target;  // committed target, -1 for none
};

// The base of what a controller keeps per scene (Controller::prepare_scene).
struct ControllerSceneData {
  virtual ~ControllerSceneData() = default;
};

class Controller {
 public:
  virtual ~Controller() = default;
  // The registry name ("agent", ...).
  virtual std::string_view name() const = 0;
  // The neighbour radius: other agents closer than this many metres appear
  // in Observation::neighbours (and the step's neighbour grid has cells of
  // this height, so a large radius costs time).
  virtual double sensing_range() const = 0;
  // Obstacles farther than this many metres never change a command (the
  // scene's obstacle index is built for it; infinite: every obstacle matters).
  virtual double obstacle_range() const { return std::numeric_limits<double>::infinity(); }
  // What the controller computes once per scene and keeps beside it (AGENT:
  // its navigation graph): called by Scene::finalize once the scene is
  // complete, kept in Scene::controller_data, read back through
  // Observation::scene. Null: nothing.
  virtual std::shared_ptr<const ControllerSceneData> prepare_scene(const Scene& /*scene*/) const { return nullptr; }
  // Whether the controller plans ways around obstacles in `scene`, and the
  // way it would take from `from` to `to` (waypoints in metres, ending at
  // `to`; empty when there is none), for pictures (render --paths, replay).
  virtual bool plans_paths(const Scene& /*scene*/) const { return false; }
  virtual std::vector<Vec2> path(const Scene& /*scene*/, Vec2 /*from*/, Vec2 /*to*/) const { return {}; }
  // Agents within this many metres of a target are counted in TargetView::nearby
  // (0: not needed, not counted).
  virtual double count_radius() const { return 0.0; }
  // Number of doubles of per-agent memory kept in the state between steps.
  virtual int memory_per_agent() const { return 0; }
  // Number of doubles that prepare_step() fills once per step, for a scene
  // with `targets` targets.
  virtual std::size_t step_values_size(int /*targets*/) const { return 0; }
  // Computes, once per step and before any command, values that every
  // agent's command would otherwise recompute from what all agents observe
  // alike (the targets, the scene's geometry).
  virtual void prepare_step(const Scene& /*scene*/, std::span<const TargetView> /*targets*/, std::span<double> /*values*/) const {}
  // The command for one agent; writes its next memory to `next_memory`.
  virtual Command command(const Observation& obs, std::span<double> next_memory) const = 0;
  // The commands of several agents at once: out[i] is command(batch[i]),
  // with the agents' next memories one after another in `next_memory`
  // (memory_per_agent() values each). A controller may override it to
  // overlap the agents' work (long chains of roots and divisions); the
  // results must be command()'s, bit for bit.
  // True when the controller wants every agent of a step in one commands()
  // call, on the calling thread (a controller written in another language,
  // for which each call costs much). The results must not depend on it.
  virtual bool whole_step() const { return false; }
  virtual void commands(std::span<const Observation> batch, std::span<double> next_memory, std::span<Command> out) const {
    const std::size_t mem = static_cast<std::size_t>(memory_per_agent());
    for (std::size_t i = 0; i < batch.size(); ++i) out[i] = command(batch[i], next_memory.subspan(i * mem, mem));
  }
};

// A controller factory: reads its parameters (rejecting bad ones through the
// reader, which records every value for the resolved scenario) for the
// given scene's agent model. The scene is complete but for its controller
// and derived data (Scene::finalize runs after the factory).
using ControllerFactory = std::function<std::unique_ptr<Controller>(ParamReader& params, const Scene& scene)>;

struct ControllerEntry {
  std::string name;
  std::string summary;
  ControllerFactory create;
};

// Adds a controller that scenario files then name (`controller.name`), with
// its parameters in the block `controller.<name>`. The built-in ones
// ("agent", "grn") are always there. Throws std::invalid_argument when the
// name is empty, is not made of lowercase letters, digits, '_' and '-', or
// is taken. Safe to call from any thread; register before the scenarios
// that name it are loaded.
void register_controller(ControllerEntry entry);
// Every registered controller, in registration order (a copy).
std::vector<ControllerEntry> controller_registry();
// The entry named `name`, or nullptr (entries are never removed or moved).
const ControllerEntry* find_controller(std::string_view name);

}  // namespace entrap

ENTRAP_PUBLIC_END
