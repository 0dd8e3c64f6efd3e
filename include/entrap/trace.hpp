// The per-step trace of a run (CSV) and the run folder it lives in.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>

#include "entrap/params.hpp"
#include "entrap/state.hpp"

namespace entrap {

// Writes "step,kind,id,x,y,vx,vy,target" rows: one per agent, then one per
// target, for each step written. Numbers in shortest round-trip form, so a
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

// Appends the shortest decimal text that reads back as exactly `v`.
void append_number(std::string& out, double v);

// A run folder written atomically: files go into a temporary sibling folder
// that replaces `final_dir` only on commit(). Without commit (an error, an
// exception) the temporary folder is removed and `final_dir` is untouched.
class RunFolder {
 public:
  // Throws std::runtime_error when `final_dir` exists and is neither empty
  // nor an earlier output of the same kind (no `marker` file in it), so that
  // nothing but an earlier run is replaced.
  explicit RunFolder(std::filesystem::path final_dir, const std::string& marker = "run.json");
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  // Path of a file inside the temporary folder.
  std::filesystem::path file(const std::string& name) const { return tmp_ / name; }
  // Moves the temporary folder into place (replacing an earlier run there).
  void commit();
  const std::filesystem::path& final_dir() const { return final_; }

 private:
  std::filesystem::path final_;
  std::filesystem::path tmp_;
  bool committed_ = false;
};

// The integrator's contact counters of a run so far, as written to
// run.json, metrics.json and compared by `entrap compare`: "contacts"
// (moves that met a wall or an obstacle), "held_moves", "shortened_moves"
// and "max_penetration_m" (metres), see State.
Json contact_counters(const State& state);

// Writes `json` to `path` with 2-space indentation and a final newline.
void write_json(const std::filesystem::path& path, const Json& json);

}  // namespace entrap
