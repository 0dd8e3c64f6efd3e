#include "entrap/trace.hpp"

#include <charconv>
#include <fstream>
#include <random>
#include <stdexcept>

namespace entrap {

void append_number(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

namespace {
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
    row("agent", i, s.x[k], s.y[k], s.vx[k], s.vy[k]);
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

}  // namespace entrap
