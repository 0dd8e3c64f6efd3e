// The run's random streams and what agents know under local information:
// internal to the step (src/sim/), not part of the public API.
// docs/guides/robustness.md describes the models they serve.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/random.hpp"
#include "entrap/scene.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Random streams derived from a run's seed.
enum Stream : std::uint64_t {
  stream_agent_placement = 1,
  stream_target_placement = 2,
  stream_target_motion = 3,
  stream_agent_heading = 4,  // initial headings (differential model)
  stream_wheel_noise = 5,    // per agent and step
  stream_pose_noise = 6,     // per step
  stream_packet_loss = 7,    // per agent and step
  stream_failures = 8,       // index 0: the fraction's choice; index id + 1: agent id's per-step draws
  stream_search = 9,         // per agent and step: Levy legs of the search
};

// A generator for one (stream, index, step) of a run: counter-based, so that
// draws do not depend on the order in which agents are computed.
Rng event_rng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index, std::int64_t step);

// What agent `agent` (by id) knows of the targets under the scene's local
// information, from the state: the targets within sensing.target_range of
// it, in id order, each with `committed` and `nearby` (agents within
// `count_radius` metres, 0: not counted) counted over the working agents
// within sensing.hops links of sensing.comm_range metres (itself included).
// `links` are the communication links of the step (comm_links). Infinite
// ranges give the global TargetViews (the same counts as the step's).
struct CommLinks {
  std::vector<std::int32_t> start;  // by agent id: offsets into `to` (agents + 1)
  std::vector<std::int32_t> to;     // agent ids, ascending per agent
};
// The links between working agents closer than comm_range (none when infinite: everyone hears everyone).
CommLinks comm_links(const Scene& scene, const State& state);
void known_targets(const Scene& scene, const State& state, const CommLinks& links, int agent, double count_radius,
                   std::vector<TargetView>& out, std::vector<std::int32_t>& scratch);

}  // namespace entrap

ENTRAP_PUBLIC_END
