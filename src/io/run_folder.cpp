#include "entrap/run_folder.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <fstream>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string_view>

#include "entrap/version.hpp"
#include "internal/format.hpp"

namespace entrap {

namespace {

// Concatenates pieces by appending (GCC 12 warns falsely, -Wrestrict, on
// chains of std::string operator+).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (const auto p : parts) out.append(p);
  return out;
}

void append_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}
}  // namespace

TraceWriter::TraceWriter(std::ostream& out) : out_(out) { out_ << "step,kind,id,x,y,vx,vy,target\n"; }

void TraceWriter::write(const State& s) {
  buf_.clear();
  auto row = [&](const char* kind, int id, double x, double y, double vx, double vy) {
    append_int(buf_, s.step);
    buf_ += ',';
    buf_ += kind;
    buf_ += ',';
    append_int(buf_, id);
    for (const double v : {x, y, vx, vy}) {
      buf_ += ',';
      append_number(buf_, v);
    }
    buf_ += ',';
  };
  // Agents in id order, whatever their slots.
  for (int i = 0; i < s.agent_count(); ++i) {
    const int k = s.slot[i];
    row(s.working(i) ? "agent" : "failed", i, s.x[k], s.y[k], s.vx[k], s.vy[k]);
    append_int(buf_, s.target[k]);
    buf_ += '\n';
  }
  for (size_t k = 0; k < s.targets.size(); ++k) {
    const TargetState& t = s.targets[k];
    row("target", static_cast<int>(k), t.position.x, t.position.y, t.velocity.x, t.velocity.y);
    buf_ += '\n';
  }
  out_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
}

namespace {

namespace fs = std::filesystem;

// The names entrap's run and compare write into their folders (what an
// older folder without a manifest is taken to hold of entrap's).
bool entrap_output_name(const std::string& n) {
  static const char* const names[] = {"run.json",    "trace.csv",     "metrics.json", "metrics.csv", "snapshot.png",
                                      "snapshot.svg", "replay.html",  "runs.csv",     "aggregate.csv", "tests.csv",
                                      "compare.json", "compare.journal"};
  for (const char* k : names)
    if (n == k) return true;
  return n.rfind("replay-seed", 0) == 0 && n.size() > 16 && n.compare(n.size() - 5, 5, ".html") == 0;
}

std::vector<std::string> read_manifest(const fs::path& dir, bool& found) {
  std::vector<std::string> out;
  std::ifstream in(dir / RunFolder::manifest, std::ios::binary);
  found = static_cast<bool>(in);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// The process that made a temporary folder named ".NAME.tmp-PID[-K][.old]",
// or 0 when the name is not of that form.
long temp_owner(const std::string& n) {
  if (n.size() < 8 || n[0] != '.') return 0;
  const size_t at = n.rfind(".tmp-");
  if (at == std::string::npos || at == 0) return 0;
  long pid = 0;
  size_t i = at + 5;
  const size_t digits = i;
  for (; i < n.size() && n[i] >= '0' && n[i] <= '9' && i - digits < 10; ++i) pid = pid * 10 + (n[i] - '0');
  if (i == digits) return 0;
  std::string_view rest(n.c_str() + i);
  if (!rest.empty() && rest[0] == '-') {
    size_t j = 1;
    while (j < rest.size() && rest[j] >= '0' && rest[j] <= '9') ++j;
    if (j == 1) return 0;
    rest.remove_prefix(j);
  }
  return rest.empty() || rest == ".old" ? pid : 0;
}

bool process_gone(long pid) { return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) == -1 && errno == ESRCH; }

}  // namespace

fs::path output_path(const fs::path& given) {
  if (given.empty()) throw std::runtime_error("the output folder's name is empty");
  fs::path p = fs::absolute(given).lexically_normal();
  while (!p.has_filename() && p.has_relative_path()) p = p.parent_path();
  return p;
}

std::vector<std::string> foreign_entries(const fs::path& dir) {
  bool has_manifest = false;
  const std::vector<std::string> listed = read_manifest(dir, has_manifest);
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    // (compare's journal of an unfinished compare goes with the folder it
    // replaces.)
    if (n == RunFolder::manifest || n == RunFolder::temporary || n == "compare.journal") continue;
    const bool ours = has_manifest ? std::find(listed.begin(), listed.end(), n) != listed.end() : entrap_output_name(n);
    if (!ours) out.push_back(n);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string safe_folder_name(const std::string& name) {
  std::string s;
  for (const unsigned char c : name) {
    if (std::isalnum(c) && c < 128)
      s += static_cast<char>(c);
    else if (c == '.' || c == '-' || c == '_' || c == '+')
      s += static_cast<char>(c);
    else if (c == ' ')
      s += '-';
    else if (s.empty() || s.back() != '_')
      s += '_';
  }
  // No "..", no runs of '_', nothing hidden or trailing.
  std::string t;
  for (const char c : s) {
    if ((c == '.' || c == '_') && !t.empty() && t.back() == c) continue;
    t += c;
  }
  auto edge = [](char c) { return c == '.' || c == '-' || c == '_'; };
  size_t a = 0, b = t.size();
  while (a < b && edge(t[a])) ++a;
  while (b > a && edge(t[b - 1])) --b;
  t = t.substr(a, std::min<size_t>(b - a, 80));
  while (!t.empty() && edge(t.back())) t.pop_back();
  return t.empty() ? "scenario" : t;
}

RunFolder::RunFolder(fs::path final_dir, const std::string& marker) {
  std::string shown = final_dir.string();
  while (shown.size() > 1 && shown.back() == '/') shown.pop_back();
  shown_ = shown;
  final_ = fs::weakly_canonical(output_path(final_dir));
  const std::string name = final_.filename().string();
  if (fs::exists(final_)) {
    if (!fs::is_directory(final_)) throw std::runtime_error(shown + ": exists and is not a folder; choose another --out");
    bool only_journal = true;  // (an interrupted compare's folder, or an empty one)
    for (const auto& e : fs::directory_iterator(final_))
      only_journal = only_journal && (e.path().filename() == manifest || e.path().filename() == "compare.journal");
    if (!(fs::exists(final_ / marker) || only_journal))
      throw std::runtime_error(cat({shown, ": exists and is not an entrap output folder (no ", marker, "); choose another --out"}));
    // A file of the user's under a name this run may write.
    for (const std::string& n : foreign_entries(final_))
      if (entrap_output_name(n))
        throw std::runtime_error(cat({shown, "/", n, " was not written by entrap, and the run writes that name; move it away or choose another --out"}));
  }
  {
    std::error_code ec;
    const fs::path here = fs::weakly_canonical(fs::current_path(ec), ec);
    const auto [end, _] = std::mismatch(final_.begin(), final_.end(), here.begin(), here.end());
    if (!ec && end == final_.end())
      throw std::runtime_error(shown + ": is the current folder (or holds it), which cannot be replaced; run from another folder or choose another --out");
  }
  const fs::path parent = final_.parent_path();
  fs::create_directories(parent);
  // Temporary folders of killed commands, beside this one.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string n = e.path().filename().string();
    if (!process_gone(temp_owner(n)) || !e.is_directory(ec)) continue;
    // Only a folder entrap can tell it made: a temporary one (its marker) or
    // a replaced one (.old, its manifest); anything else is not touched.
    if (!fs::exists(e.path() / temporary) && !(n.ends_with(".old") && fs::exists(e.path() / manifest))) continue;
    if (foreign_entries(e.path()).empty()) {
      fs::remove_all(e.path(), ec);
      cleaned_.push_back(e.path());
    } else {
      kept_stale_.push_back(e.path());
    }
  }
  const std::string pid = std::to_string(static_cast<long>(::getpid()));
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string tmp_name = cat({".", name, ".tmp-", pid});
    if (attempt > 0) tmp_name.append("-").append(std::to_string(attempt));
    const fs::path cand = parent / tmp_name;
    if (!fs::exists(cand) && fs::create_directory(cand)) {
      tmp_ = cand;
      std::ofstream(tmp_ / temporary).flush();
      return;
    }
  }
  throw std::runtime_error(parent.string() + ": cannot create a temporary folder");
}

RunFolder::~RunFolder() {
  if (!committed_ && !tmp_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}

void RunFolder::commit() {
  // What this run wrote, so that a later one knows what is not entrap's.
  fs::remove(tmp_ / temporary);
  {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(tmp_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    std::string text;
    for (const auto& n : names) text.append(n).append("\n");
    std::ofstream out(tmp_ / manifest, std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error((tmp_ / manifest).string() + ": cannot write");
  }
  fs::path old;
  if (fs::exists(final_)) {
    // The user's entries move to the new folder before the swap.
    for (const std::string& n : foreign_entries(final_)) {
      if (fs::exists(tmp_ / n))
        throw std::runtime_error(cat({shown_.string(), "/", n, " was not written by entrap, and the run wrote that name; nothing was replaced"}));
      fs::rename(final_ / n, tmp_ / n);
    }
    old = tmp_.string() + ".old";
    fs::rename(final_, old);
  }
  fs::rename(tmp_, final_);
  committed_ = true;
  if (!old.empty()) fs::remove_all(old);
}

void write_json(const std::filesystem::path& path, const Json& json) {
  std::ofstream out(path, std::ios::binary);
  out << json.dump(2) << '\n';
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

Json contact_counters(const State& s) {
  Json j;
  j["contacts"] = s.contacts;
  j["held_moves"] = s.held_moves;
  j["shortened_moves"] = s.shortened_moves;
  j["max_penetration_m"] = s.max_penetration;
  return j;
}

void read_trace(const std::string& path, int agents, int targets, const std::function<void(const State&)>& fn) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(cat({path, ": cannot open"}));
  std::string line;
  if (!std::getline(in, line) || line != "step,kind,id,x,y,vx,vy,target")
    throw std::runtime_error(cat({path, ":1: not an entrap trace (expected the header step,kind,id,x,y,vx,vy,target)"}));
  State s;
  s.x.assign(agents, 0);
  s.y.assign(agents, 0);
  s.vx.assign(agents, 0);
  s.vy.assign(agents, 0);
  s.target.assign(agents, -1);
  s.id.resize(agents);
  s.slot.resize(agents);
  std::iota(s.id.begin(), s.id.end(), 0);
  std::iota(s.slot.begin(), s.slot.end(), 0);
  s.targets.resize(targets);
  const int per_step = agents + targets;
  int rows_in_step = 0;
  std::int64_t lineno = 1;
  std::int64_t step = -1;
  while (std::getline(in, line)) {
    ++lineno;
    auto bad = [&](const std::string& why) { throw std::runtime_error(cat({path, ":", std::to_string(lineno), ": ", why})); };
    // step,kind,id,x,y,vx,vy,target
    std::string_view f[8];
    size_t start = 0;
    int nf = 0;
    for (size_t i = 0; i <= line.size() && nf < 8; ++i)
      if (i == line.size() || line[i] == ',') {
        f[nf++] = std::string_view(line).substr(start, i - start);
        start = i + 1;
      }
    if (nf != 8) bad("expected 8 fields");
    auto num = [&](std::string_view v, auto& out) {
      const auto res = std::from_chars(v.data(), v.data() + v.size(), out);
      if (res.ec != std::errc() || res.ptr != v.data() + v.size()) bad(cat({"not a number: '", v, "'"}));
    };
    std::int64_t st = 0;
    int id = 0;
    double x, y, vx, vy;
    num(f[0], st);
    num(f[2], id);
    num(f[3], x);
    num(f[4], y);
    num(f[5], vx);
    num(f[6], vy);
    if (rows_in_step == 0) {
      if (st != step + 1) bad(cat({"expected step ", std::to_string(step + 1)}));
      step = st;
      s.step = st;
    } else if (st != step) {
      bad(cat({"step ", std::to_string(step), " has ", std::to_string(rows_in_step), " rows, expected ", std::to_string(per_step)}));
    }
    if (f[1] == "agent" || f[1] == "failed") {
      if (id < 0 || id >= agents) bad("agent id out of range");
      // A failed agent (agents.failures) stays failed.
      if (f[1] == "failed" && s.failed_at.empty()) s.failed_at.assign(agents, -1);
      if (f[1] == "failed" && s.failed_at[id] < 0) s.failed_at[id] = st;
      if (f[1] == "agent" && !s.failed_at.empty() && s.failed_at[id] >= 0) bad("an agent that failed works again");
      int target = -1;
      num(f[7], target);
      s.x[id] = x;
      s.y[id] = y;
      s.vx[id] = vx;
      s.vy[id] = vy;
      s.target[id] = target;
    } else if (f[1] == "target") {
      if (id < 0 || id >= targets) bad("target id out of range");
      s.targets[id].position = {x, y};
      s.targets[id].velocity = {vx, vy};
    } else {
      bad("kind must be agent, failed or target");
    }
    if (++rows_in_step == per_step) {
      fn(s);
      rows_in_step = 0;
    }
  }
  if (rows_in_step != 0) throw std::runtime_error(cat({path, ": the last step is incomplete"}));
}

Json make_run_json(const LoadedScenario& scenario, std::uint64_t seed, const State& final_state, const std::vector<std::string>& files) {
  Json run;
  run["entrap_version"] = version;
  run["source"] = scenario.source;
  run["seed"] = seed;
  run["steps"] = final_state.step;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(state_hash(final_state)));
  run["final_state_hash"] = std::string(buf);
  run.update(contact_counters(final_state));
  run["numeric_warnings"] = final_state.numeric_warnings;
  run["files"] = files;
  run["scenario"] = scenario.resolved;
  return run;
}

Json read_run_json(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "run.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open (not a run folder?)");
  Json meta;
  try {
    meta = Json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": not valid JSON: " + e.what());
  }
  if (!meta.is_object() || !meta.contains("scenario") || !meta["scenario"].is_object())
    throw std::runtime_error(path.string() + ": no \"scenario\" object (not an entrap run.json)");
  return meta;
}

LoadedScenario read_run_scenario(const std::filesystem::path& dir) {
  // The resolved scenario is JSON, hence YAML: it loads like any scenario file.
  return parse_scenario(read_run_json(dir)["scenario"].dump(), (dir / "run.json").string());
}

}  // namespace entrap
