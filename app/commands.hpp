// The entrap command's subcommands, one file each.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace entrap::app {

// Exit statuses of the command.
// 3: the run finished and wrote its folder, but the controller gave
// answers that were not finite (replaced by zero; numeric_warnings).
enum Exit : int { ok = 0, internal_error = 1, bad_input = 2, numeric_trouble = 3 };

// Each subcommand registers itself and returns its action (run after parsing).
std::function<int()> add_run(CLI::App& app);
std::function<int()> add_validate(CLI::App& app);
std::function<int()> add_list(CLI::App& app);
std::function<int()> add_compare(CLI::App& app);
std::function<int()> add_render(CLI::App& app);
std::function<int()> add_robots(CLI::App& app);
std::function<int()> add_tune(CLI::App& app);
std::function<int()> add_sweep(CLI::App& app);

// Registers the "python" controller: a Python class run through an embedded
// interpreter (app/python_controllers.cpp), or one line saying the build has
// no Python.
void register_python_controller_entry();

// Runs `body`, turning bad-input exceptions into one line on stderr and exit 2.
int guarded(const std::function<int()>& body);

// Ctrl-C, SIGTERM and SIGHUP set a flag instead of killing the process, so a
// long command can stop cleanly (its temporary output folder is removed).
void catch_interrupts();
bool interrupted();

}  // namespace entrap::app
