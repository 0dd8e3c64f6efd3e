// Small helpers the subcommands share.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace entrap::app {

// `s` cut at every `sep`, empty parts dropped.
std::vector<std::string> split(const std::string& s, char sep);

// Throws ScenarioError naming `option` unless `name` is a registered
// controller (with the nearest name as a suggestion).
void check_controller(const std::string& name, const std::string& option);

// The --set strings that apply to `controller`: every plain one, and the
// ones written "controller:key.path=value" for it (without the prefix).
std::vector<std::string> controller_sets(const std::vector<std::string>& sets, const std::string& controller);

// A number as entrap writes it in CSV: the shortest text that reads back as it.
std::string csv_number(double v);

// Writes `text` to `path` whole or not at all (a temporary file renamed).
void write_file(const std::filesystem::path& path, const std::string& text);

// The rows of a CSV that entrap wrote (no quoting); a last line without its
// newline, cut by a kill, is dropped. `header` gets the first line.
std::vector<std::vector<std::string>> read_rows(const std::filesystem::path& path, std::string& header);

// A folder for output written as it goes: created, and refused (ScenarioError)
// when it exists and is not empty, naming the command that resumes it.
void new_output_folder(const std::filesystem::path& dir, const std::string& resume_command);

}  // namespace entrap::app
