// entrap: simulate swarms that group themselves and entrap moving targets.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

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

void add_overlay_option(CLI::App* cmd, std::vector<std::string>& overlays) {
  cmd->add_option("--overlay", overlays,
                  "Merge a YAML file of scenario keys over the scenario before --set (repeatable; e.g. tune's best.yaml)")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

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
  std::function<int()> action;
  const auto run = add_run(app);
  const auto validate = add_validate(app);
  const auto list = add_list(app);
  const auto compare = add_compare(app);
  const auto render = add_render(app);
  const auto robots = add_robots(app);
  const auto tune = add_tune(app);
  const auto sweep = add_sweep(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "entrap: " << e.what() << " (see entrap --help)\n";
    return bad_input;
  }
  if (app.got_subcommand("run")) return guarded(run);
  if (app.got_subcommand("validate")) return guarded(validate);
  if (app.got_subcommand("list")) return guarded(list);
  if (app.got_subcommand("compare")) return guarded(compare);
  if (app.got_subcommand("render")) return guarded(render);
  if (app.got_subcommand("robots")) return guarded(robots);
  if (app.got_subcommand("tune")) return guarded(tune);
  if (app.got_subcommand("sweep")) return guarded(sweep);
  return bad_input;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace entrap::app;
  // Under mpirun every rank but 0 only serves runs (cluster.hpp).
  std::optional<int> exit_now;
  Cluster::start(argc, argv, &exit_now);
  if (exit_now) return *exit_now;
  const int status = command(argc, argv);
  Cluster::finish();
  return status;
}
