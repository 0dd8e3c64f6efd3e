// `entrap robots`: runs a controller in real time against E-puck2 robots.
// Poses come in over UDP (epuck.hpp's datagrams), wheel commands go out over
// each robot's Wi-Fi TCP link, and everything is logged into a folder that
// `entrap render` reads. Safety first (docs/guides/robots.md): wheel speeds are
// clamped to the robot's limit, and every robot is commanded to stop on exit,
// on interrupt, when its pose is older than the pose timeout, when the target
// poses are lost, and when the controller fails. A robot that disconnects is
// retried while the others go on.
//
// The library prints nothing: what happens is reported through `on_event`.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "entrap/robots/epuck.hpp"
#include "entrap/scenario.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct BridgeOptions {
  double duration = 0.0;         // seconds of control after start-up (0: until stopped)
  bool until_entrapped = false;  // stop once every target is entrapped at once
  // Time runs this many times faster than the wall clock (for tests against
  // fake robots that run equally fast; never with real robots).
  double speedup = 1.0;
  std::filesystem::path out;  // the log folder
};

struct BridgeEvent {
  double time = 0.0;  // seconds since start (control time)
  std::string robot;  // robot id, or "" for the whole bridge
  std::string what;
  bool warning = false;
};

// What a bridge run did. Exit codes: 0 done, 3 a robot never answered or a
// pose never came at start-up, 4 the controller failed, 130 interrupted.
struct BridgeResult {
  int exit_code = 0;
  std::string message;     // why it stopped
  std::int64_t ticks = 0;  // control periods run
  std::int64_t commands_sent = 0;
  std::int64_t stop_commands_sent = 0;  // commands of zero speed
  std::int64_t poses_received = 0;
  std::int64_t malformed_datagrams = 0;
  std::int64_t malformed_replies = 0;  // unknown reply headers
  std::int64_t truncated_replies = 0;  // a link closed inside a reply
  std::int64_t reconnects = 0;         // connections after a robot's first
  std::int64_t stale_stops = 0;        // robot-periods stopped for an old pose
  std::int64_t wall_holds = 0;         // robot-periods whose forward motion was held: its body would have touched a wall or obstacle
  bool entrapped = false;              // every target entrapped at once at some period
  std::filesystem::path out;           // the log folder written (BridgeOptions::out, or DIR-2, ... beside it)
};

// Runs until the duration, entrapment, an interrupt (`should_stop` true) or a
// failure. `scenario` gives the arena, the controller and the differential
// drive (it must use agents.model: differential and time.control_rate), and
// must have as many targets as the robots file. Throws ScenarioError when
// the two do not fit, std::runtime_error when the log folder cannot be made.
BridgeResult run_bridge(const LoadedScenario& scenario, const RobotsFile& robots, const BridgeOptions& options,
                        const std::function<void(const BridgeEvent&)>& on_event, const std::function<bool()>& should_stop);

}  // namespace entrap

ENTRAP_PUBLIC_END
