// Small helpers the subcommands share.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "entrap/json.hpp"

namespace entrap {
struct LoadedScenario;
struct Scene;
class RunFolder;
class Simulation;
}  // namespace entrap

namespace entrap::app {

class Progress;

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

// `parts` joined with `sep` between them.
std::string join(const std::vector<std::string>& parts, const std::string& sep);

// Throws ScenarioError naming `option` when a name is given twice.
void check_distinct(const std::vector<std::string>& names, const std::string& option);

// A CLI11 check that the option is a whole number from `lo` to `hi`, with a
// message a person reads ("must be a whole number of at least 1").
CLI::Validator whole_number(std::int64_t lo, std::int64_t hi = INT64_MAX);

// The threads to use for --threads `requested` (0: every usable core):
// capped at the cores this process may use (affinity mask, cgroup quota),
// with a one-line warning on stderr when it asked for more.
int usable_threads(int requested);

// Refuses (ScenarioError, exit 2) a scene whose memory estimate, for
// `concurrent` runs at once, exceeds the memory available now
// (MemAvailable), unless `force`: saying the estimate, so that a huge count
// fails in a second instead of after minutes.
void check_memory(const Scene& scene, std::int64_t concurrent, bool force, bool holds_states = false);

// How a run used the machine, for run.json's "execution" (not part of the
// results: the same run on another machine or team writes other values):
// the threads asked for and used, the cores found (affinity mask, cgroup
// quota), how long the team's waits spin before they sleep, and the steps
// the team governor ran on one thread.
Json execution_json(int requested_threads, const Simulation& sim);

// The journal of finished runs that makes compare and sweep resumable: after
// `header_lines` lines of the command's own, one JSON line {"job": j,
// "summary": {...}} per run, in the order the runs finished, flushed as each
// arrives. Reading it back keeps the runs with 0 <= j < total and drops a
// last line cut by a kill; the file is then rewritten without that line.
class RunJournal {
 public:
  // Resuming: reads `path` (if it exists) and keeps its header lines. New:
  // an empty journal at `path` (replaced) with `header` as its header.
  RunJournal(const std::filesystem::path& path, std::int64_t total, bool resume, int header_lines = 0,
             const std::vector<std::string>& header = {});
  const std::vector<std::string>& header() const { return header_; }
  // The runs in the journal: read back, and added since.
  std::int64_t size() const { return static_cast<std::int64_t>(known_.size()) + added_; }
  // The summary of run j when it is in the journal.
  std::optional<Json> cached(std::int64_t j) const;
  // Appends run j (flushed).
  void add(std::int64_t j, const Json& summary);
  void close() { out_.close(); }

 private:
  std::vector<std::string> header_;
  std::map<std::int64_t, Json> known_;
  std::int64_t added_ = 0;
  std::ofstream out_;
};

// Prints one line per stale temporary folder that `folder` removed or kept.
void report_stale(const RunFolder& folder);

// The runs of compare and sweep: every (scenario, seed) pair over the MPI
// ranks and threads (run_many, across_ranks), each finished run kept in
// `log` and the ones it holds skipped, the progress line updated unless
// `quiet`; nothing when interrupted (Ctrl-C).
std::optional<std::vector<Json>> journaled_runs(const std::vector<LoadedScenario>& scenes, std::int64_t first_seed, std::int64_t seeds,
                                                int threads, RunJournal& log, Progress& progress, bool quiet);

}  // namespace entrap::app
