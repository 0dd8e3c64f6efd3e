#include "entrap/run_folder.hpp"

#include <charconv>
#include <fstream>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string_view>

#include "entrap/version.hpp"

namespace entrap {

void append_number(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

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

RunFolder::RunFolder(std::filesystem::path final_dir, const std::string& marker) : final_(std::move(final_dir)) {
  namespace fs = std::filesystem;
  if (fs::exists(final_) && !(fs::is_directory(final_) && (fs::exists(final_ / marker) || fs::is_empty(final_)))) {
    std::string why = final_.string();
    why.append(": exists and is not an entrap output folder (no ").append(marker).append("); choose another --out");
    throw std::runtime_error(why);
  }
  const fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  fs::create_directories(parent);
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "." + string.
    std::string name(".");
    name.append(final_.filename().string()).append(".tmp-").append(std::to_string(rd() % 1000000));
    const fs::path cand = parent / name;
    if (fs::create_directory(cand)) {
      tmp_ = cand;
      return;
    }
  }
  throw std::runtime_error(parent.string() + ": cannot create a temporary folder");
}

RunFolder::~RunFolder() {
  if (!committed_ && !tmp_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(tmp_, ec);
  }
}

void RunFolder::commit() {
  namespace fs = std::filesystem;
  fs::path old;
  if (fs::exists(final_)) {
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

Json metrics_json(const Indicators& indicators, const State& final_state) {
  Json m = indicators.summary();
  m.update(contact_counters(final_state));
  return m;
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
