// entrap robots: the controller in real time against E-puck2 robots.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "entrap/robots/bridge.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "options.hpp"

namespace entrap::app {

namespace {
struct RobotsOptions : SceneOptions {
  RobotsOptions() { scenario = "epuck-arena"; }
  std::string robots;
  std::string out;
  double duration = 0.0;
  bool until_entrapped = false;
  double speedup = 1.0;
  bool quiet = false;
};
}  // namespace

std::function<int()> add_robots(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "robots", "Drive real E-puck2 robots with a controller: poses in over UDP, wheel commands out over Wi-Fi (docs/guides/robots.md)");
  auto o = std::make_shared<RobotsOptions>();
  add_scene_options(cmd, *o, set_help, "Scenario (arena, controller, drive, metrics) - file or built-in name");
  cmd->add_option("--robots", o->robots, "Robots file: robots (id, address, marker), targets (marker), mocap, safety")->required();
  cmd->add_option("--out", o->out, "Log folder (default: runs/robots-SCENARIO)");
  cmd->add_option("--duration", o->duration, "Seconds of control after start-up (default: until Ctrl-C)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--until-entrapped", o->until_entrapped, "Stop once every target is entrapped at once");
  cmd->add_option("--speedup", o->speedup, "Run the clock this many times faster (tests with fake robots only)")
      ->check(CLI::PositiveNumber)
      ->group("Testing");
  add_quiet_option(cmd, o->quiet, "Print warnings only");
  return [o] {
    const LoadedScenario l = load_scenario(o->scenario, o->sets, o->overlays);
    const RobotsFile robots = load_robots_file(o->robots);
    BridgeOptions b;
    b.duration = o->duration;
    b.until_entrapped = o->until_entrapped;
    b.speedup = o->speedup;
    b.out = o->out.empty() ? "runs/robots-" + safe_folder_name(l.scene->name) : o->out;
    catch_interrupts();
    const bool quiet = o->quiet;
    const BridgeResult r = run_bridge(
        l, robots, b,
        [quiet](const BridgeEvent& e) {
          if (quiet && !e.warning) return;
          std::fprintf(stderr, "[%8.2f s] %s%s%s%s%s\n", e.time, e.warning ? "warning: " : "", e.robot.empty() ? "" : "robot ",
                       e.robot.c_str(), e.robot.empty() ? "" : ": ", e.what.c_str());
        },
        [] { return interrupted(); });
    if (!quiet)
      std::printf(
          "entrap robots: %lld control periods, %lld commands (%lld stops), %lld poses, %lld reconnects, %lld malformed datagrams, "
          "%lld malformed and %lld truncated replies; wrote %s/\n",
          static_cast<long long>(r.ticks), static_cast<long long>(r.commands_sent), static_cast<long long>(r.stop_commands_sent),
          static_cast<long long>(r.poses_received), static_cast<long long>(r.reconnects), static_cast<long long>(r.malformed_datagrams),
          static_cast<long long>(r.malformed_replies), static_cast<long long>(r.truncated_replies), r.out.string().c_str());
    // (Why it stopped was printed as the last event, once.)
    return r.exit_code;
  };
}

}  // namespace entrap::app
