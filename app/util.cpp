#include "util.hpp"

#include <charconv>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "cluster.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "entrap/controller.hpp"
#include "entrap/params.hpp"
#include "entrap/runner.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scene.hpp"
#include "entrap/simulation.hpp"
#include "internal/format.hpp"

namespace entrap::app {

namespace fs = std::filesystem;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, sep);)
    if (!part.empty()) out.push_back(part);
  return out;
}

void check_controller(const std::string& name, const std::string& option) {
  if (find_controller(name)) return;
  std::vector<std::string> all;
  for (const auto& e : controller_registry()) all.push_back(e.name);
  const std::string near = closest_word(name, all);
  throw ScenarioError(
      option, 0, 0, "",
      "unknown controller '" + name + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (see `entrap list`)");
}

std::vector<std::string> controller_sets(const std::vector<std::string>& sets, const std::string& controller) {
  std::vector<std::string> out;
  for (const auto& s : sets) {
    const size_t colon = s.find(':'), eq = s.find('=');
    if (colon == std::string::npos || colon > eq)
      out.push_back(s);
    else if (s.substr(0, colon) == controller)
      out.push_back(s.substr(colon + 1));
  }
  return out;
}

std::string csv_number(double v) {
  std::string s;
  append_number(s, v);
  return s;
}

void write_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::vector<std::vector<std::string>> read_rows(const fs::path& path, std::string& header) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  if (!std::getline(in, header)) return rows;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline after it: cut by a kill
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(std::move(cells));
  }
  return rows;
}

void new_output_folder(const fs::path& dir, const std::string& resume_command) {
  if (fs::exists(dir) && !fs::is_empty(dir))
    throw ScenarioError(
        dir.string(), 0, 0, "",
        "exists and is not empty; `" + resume_command + " " + dir.string() + "` continues the work there, or choose another --out");
  fs::create_directories(dir);
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out.append(i ? sep : "").append(parts[i]);
  return out;
}

void check_distinct(const std::vector<std::string>& names, const std::string& option) {
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (names[i] == names[j]) throw ScenarioError(option, 0, 0, "", "names '" + names[i] + "' twice; give each controller once");
}

CLI::Validator whole_number(std::int64_t lo, std::int64_t hi) {
  std::string range;
  if (hi == INT64_MAX)
    range = lo == 0 ? "zero or more" : "at least " + std::to_string(lo);
  else
    range = "from " + std::to_string(lo) + " to " + std::to_string(hi);
  auto check = [lo, hi, range](std::string& text) -> std::string {
    std::int64_t v = 0;
    const char* end = text.data() + text.size();
    const auto res = std::from_chars(text.data(), end, v);
    if (res.ec == std::errc::result_out_of_range)
      return "'" + text + "' is too large: it must be a whole number " + range +
             (hi == INT64_MAX ? ", and 9223372036854775807 (2^63 - 1) at most" : "");
    if (res.ec != std::errc() || res.ptr != end) return "'" + text + "' is not a whole number (it must be " + range + ")";
    if (v < lo || v > hi) return "'" + text + "' is out of range: it must be a whole number " + range;
    return {};
  };
  return CLI::Validator(check, "INT " + range, "whole_number");
}

int usable_threads(int requested) {
  const CoreCount cores = available_cores();
  if (requested <= 0) return cores.usable;
  if (requested > cores.usable) {
    std::fprintf(stderr, "entrap: warning: --threads %d is more than the %d core%s this process may use (%s); using %d\n", requested,
                 cores.usable, cores.usable == 1 ? "" : "s",
                 cores.quota > 0.0 ? "affinity mask and cgroup CPU quota" : "its affinity mask", cores.usable);
    return cores.usable;
  }
  return requested;
}

namespace {
// MemAvailable from /proc/meminfo, bytes (0 when unknown).
double available_memory() {
  std::ifstream in("/proc/meminfo");
  for (std::string key; in >> key;) {
    double kb = 0;
    in >> kb;
    if (key == "MemAvailable:") return kb * 1024.0;
    in.ignore(1 << 10, '\n');
  }
  return 0.0;
}
}  // namespace

void check_memory(const Scene& scene, std::int64_t concurrent, bool force, bool holds_states) {
  // About 300 bytes per agent at the peak of a run (measured: 77 MB at
  // 100,000 agents, 336 MB at 1,000,000), 400 taken; states kept in memory
  // for the picture and replay add about 90 bytes per agent and step
  // (measured: 10,000 agents, 200 steps, 232 MB against 49 MB without),
  // 100 taken.
  const double agents = static_cast<double>(scene.agent_count()) + static_cast<double>(scene.target_count());
  double per_run = 64e6 + 400.0 * agents;
  if (holds_states) per_run += 100.0 * agents * static_cast<double>(scene.steps + 1);
  const double need = per_run * static_cast<double>(std::max<std::int64_t>(1, concurrent));
  const double have = available_memory();
  if (force || have <= 0.0 || need <= have) return;
  char text[200];
  std::snprintf(text, sizeof text, "needs about %.1f GB of memory and %.1f GB is available; lower the counts, or give --force to try anyway",
                need / 1e9, have / 1e9);
  throw ScenarioError("agents.count", 0, 0, "", text);
}

Json execution_json(int requested_threads, const Simulation& sim) {
  const CoreCount cores = available_cores();
  const ExecutionReport e = sim.execution();
  Json j;
  j["threads_requested"] = requested_threads;
  j["threads"] = e.threads;
  j["cores"] = {{"affinity", cores.affinity}, {"cgroup_quota", cores.quota}, {"usable", cores.usable}};
  j["wait_spin_us"] = e.spin_us;
  j["adaptive_team"] = e.adaptive;
  j["one_thread_steps"] = e.one_thread_steps;
  return j;
}

RunJournal::RunJournal(const fs::path& path, std::int64_t total, bool resume, int header_lines, const std::vector<std::string>& header)
    : header_(header) {
  if (resume) {
    header_.clear();
    std::ifstream in(path, std::ios::binary);
    std::string line;
    for (int k = 0; k < header_lines && std::getline(in, line); ++k) header_.push_back(line);
    while (std::getline(in, line)) {
      if (in.eof()) break;  // (no newline after it: cut by a kill)
      try {
        const Json r = Json::parse(line);
        const std::int64_t j = r.at("job").get<std::int64_t>();
        if (j >= 0 && j < total) known_[j] = r.at("summary");
      } catch (const Json::exception&) {
        break;
      }
    }
  }
  out_.open(path, std::ios::binary | std::ios::trunc);
  for (const auto& h : header_) out_ << h << '\n';
  for (const auto& [j, r] : known_) out_ << Json{{"job", j}, {"summary", r}}.dump() << '\n';
  out_.flush();
  if (!out_) throw std::runtime_error(path.string() + ": cannot write");
}

std::optional<Json> RunJournal::cached(std::int64_t j) const {
  const auto it = known_.find(j);
  if (it == known_.end()) return std::nullopt;
  return it->second;
}

void RunJournal::add(std::int64_t j, const Json& summary) {
  out_ << Json{{"job", j}, {"summary", summary}}.dump() << '\n';
  out_.flush();
  ++added_;
}

void report_stale(const RunFolder& folder) {
  for (const auto& p : folder.cleaned())
    std::fprintf(stderr, "entrap: removed %s, left by an entrap command that was killed\n", p.string().c_str());
  for (const auto& p : folder.kept_stale())
    std::fprintf(stderr, "entrap: warning: %s was left by an entrap command killed while replacing a folder, and holds files that are not entrap's; move them back and delete it\n",
                 p.string().c_str());
}

std::optional<std::vector<Json>> journaled_runs(const std::vector<LoadedScenario>& scenes, std::int64_t first_seed, std::int64_t seeds,
                                                int threads, RunJournal& log, Progress& progress, bool quiet) {
  ManyRunsOptions mo;
  mo.threads = threads;
  mo.progress = [&](std::int64_t finished, std::int64_t) {
    if (!quiet) progress.update(finished);
  };
  mo.stop = [] { return interrupted(); };
  mo.cached = [&](std::int64_t j) { return log.cached(j); };
  mo.finished = [&](std::int64_t j, const Json& r) { log.add(j, r); };
  std::optional<std::vector<Json>> runs = run_many(scenes, first_seed, seeds, across_ranks(mo));
  progress.finish();
  log.close();
  return runs;
}

}  // namespace entrap::app
