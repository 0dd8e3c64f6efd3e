// The run folder format, written and read here only: trace.csv (the
// per-step trace), run.json (version, seed, hash, counters, the resolved
// scenario), metrics.json and metrics.csv (the indicators), and the atomic
// folder they are written into.
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "entrap/json.hpp"
#include "entrap/params.hpp"
#include "entrap/scenario.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Writes "step,kind,id,x,y,vx,vy,target" rows: one per agent (kind agent,
// or failed from the step it failed on), then one per target (kind
// target), for each step written. Numbers in shortest round-trip form, so a
// trace read back gives the exact doubles. `target` is the agent's committed
// target (-1 for none) and is empty for target rows.
class TraceWriter {
 public:
  explicit TraceWriter(std::ostream& out);
  // Rows for the state's current step.
  void write(const State& state);

 private:
  std::ostream& out_;
  std::string buf_;
};

// A run folder written atomically: files go into a temporary sibling folder
// (.NAME.tmp-PID) that replaces `final_dir` only on commit(). Without commit
// (an error, an exception) the temporary folder is removed and `final_dir`
// is untouched.
//
// Nothing entrap did not write is ever deleted: an existing `final_dir` is
// replaced only when it is empty or an earlier output of the same kind (its
// `marker` file there); whatever else it holds (a user's notes, a report/
// folder, render's snapshots: every entry not listed in the folder's
// manifest .entrap-written, or in an older folder without a manifest, not
// one of the names entrap's run and compare write) is moved into the new
// folder unchanged. The manifest lists the entries the commit wrote.
class RunFolder {
 public:
  // `final_dir` may be spelled in any way (relative, trailing slash, ".",
  // through a symlink). Throws std::runtime_error, before anything is
  // written, when it exists and is not a folder, is neither empty nor an
  // earlier output of the same kind (no `marker` file in it), holds a file
  // of its own under a name the run may write, or is (or holds) the current
  // working folder. Removes stale temporary folders of entrap's naming left
  // beside it by killed commands (see cleaned()).
  explicit RunFolder(std::filesystem::path final_dir, const std::string& marker = "run.json");
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  // Path of a file inside the temporary folder.
  std::filesystem::path file(const std::string& name) const { return tmp_ / name; }
  // Moves the temporary folder into place (replacing an earlier run there),
  // with the entries of the old folder that entrap did not write.
  void commit();
  // The output folder as the caller named it (without a trailing slash).
  const std::filesystem::path& final_dir() const { return shown_; }
  // Stale temporary folders removed by the constructor (entrap's, of
  // processes that no longer run), and ones kept because they hold files
  // that are not entrap's (a replace that was killed half-way): the caller
  // reports them. Folders of that naming without entrap's marker are left.
  const std::vector<std::filesystem::path>& cleaned() const { return cleaned_; }
  const std::vector<std::filesystem::path>& kept_stale() const { return kept_stale_; }

  // The name of the manifest file in every committed folder, and of the
  // marker in every temporary one (so that a stale one is known as entrap's).
  static constexpr const char* manifest = ".entrap-written";
  static constexpr const char* temporary = ".entrap-temporary";

 private:
  std::filesystem::path shown_;  // as given
  std::filesystem::path final_;  // absolute, normal
  std::filesystem::path tmp_;
  bool committed_ = false;
  std::vector<std::filesystem::path> cleaned_, kept_stale_;
};

// An output path as the user wrote it, made usable: a trailing separator
// dropped ("x/" is "x"), "." and ".." resolved against the current folder.
std::filesystem::path output_path(const std::filesystem::path& given);

// The entries of folder `dir` that entrap did not write: those not in its
// manifest (RunFolder::manifest), or, without a manifest, not among the
// names entrap's run and compare write. Names, sorted.
std::vector<std::string> foreign_entries(const std::filesystem::path& dir);

// `name` made safe as one folder name: letters, digits, '.', '-', '_' and
// '+' kept, spaces to '-', anything else (separators, control characters,
// non-ASCII) to '_', no "..", no leading or trailing '.', '-' or '_', at most
// 80 bytes; "scenario" if nothing is left.
std::string safe_folder_name(const std::string& name);

// The integrator's contact counters of a run so far, as written to
// run.json, metrics.json and compared by `entrap compare`: "contacts"
// (moves that met a wall or an obstacle), "held_moves", "shortened_moves"
// and "max_penetration_m" (metres), see State.
Json contact_counters(const State& state);

// Reads a trace written by TraceWriter back into states, one per step, and
// calls fn(state) for each in order. Throws std::runtime_error naming the
// file and line on a malformed row.
void read_trace(const std::string& path, int agents, int targets, const std::function<void(const State&)>& fn);

// run.json of a run of `scenario` with `seed` that ended in `final_state`
// (its step is the number of steps run), listing `files` written beside it.
Json make_run_json(const LoadedScenario& scenario, std::uint64_t seed, const State& final_state, const std::vector<std::string>& files);
// run.json of the run folder `dir`, checked to hold a scenario. Throws
// std::runtime_error naming the file.
Json read_run_json(const std::filesystem::path& dir);
// The resolved scenario of the run folder `dir`, loaded again (throws
// ScenarioError naming run.json, std::runtime_error as read_run_json).
LoadedScenario read_run_scenario(const std::filesystem::path& dir);

// Writes `json` to `path` with 2-space indentation and a final newline.
void write_json(const std::filesystem::path& path, const Json& json);

}  // namespace entrap

ENTRAP_PUBLIC_END
