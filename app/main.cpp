// entrap: simulate swarms that group themselves and entrap moving targets.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <utility>
#include <vector>

#include "cluster.hpp"
#include "commands.hpp"
#include "entrap/params.hpp"
#include "entrap/state.hpp"
#include "entrap/version.hpp"

namespace entrap::app {

namespace {
std::atomic<bool> interrupt_flag{false};
extern "C" void on_interrupt(int) { interrupt_flag = true; }
}  // namespace

void catch_interrupts() {
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::signal(SIGHUP, on_interrupt);
}

bool interrupted() { return interrupt_flag; }

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ScenarioError& e) {
    std::cerr << "entrap: " << e.what() << '\n';
    return bad_input;
  } catch (const PlacementError& e) {
    std::cerr << "entrap: " << e.what() << '\n';
    return bad_input;
  } catch (const std::exception& e) {
    std::cerr << "entrap: " << e.what() << '\n';
    return internal_error;
  }
}

}  // namespace entrap::app

namespace {

int command(int argc, char** argv) {
  using namespace entrap::app;
  CLI::App app{
      "entrap: swarms that split into groups and entrap moving targets (AGENT method)\n"
      "Run `entrap list` for the built-in scenarios, `entrap run` for the paper's two-target experiment."};
  app.set_version_flag("--version", std::string("entrap ") + entrap::version);
  app.require_subcommand(1);
  // The subcommands, each registered once; the one given runs.
  const std::pair<const char*, std::function<int()> (*)(CLI::App&)> table[] = {
      {"run", add_run},       {"validate", add_validate}, {"list", add_list},   {"compare", add_compare},
      {"render", add_render}, {"robots", add_robots},     {"tune", add_tune},   {"sweep", add_sweep}};
  std::vector<std::pair<std::string, std::function<int()>>> actions;
  for (const auto& [name, add] : table) actions.emplace_back(name, add(app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // The help to read: the subcommand's, when one was named.
    std::string help = "entrap --help";
    for (const auto* sub : app.get_subcommands()) help = "entrap " + sub->get_name() + " --help";
    std::cerr << "entrap: " << e.what() << " (see " << help << ")\n";
    return bad_input;
  }
  for (const auto& [name, action] : actions)
    if (app.got_subcommand(name)) return guarded(action);
  return bad_input;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace entrap::app;
  // controller.name: python (every rank may load such a scenario).
  register_python_controller_entry();
  // Under mpirun every rank but 0 only serves runs (cluster.hpp).
  std::optional<int> exit_now;
  Cluster::start(argc, argv, &exit_now);
  if (exit_now) return *exit_now;
  const int status = command(argc, argv);
  Cluster::finish();
  return status;
}
