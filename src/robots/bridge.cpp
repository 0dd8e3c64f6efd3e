#include "entrap/robots/bridge.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <thread>

#include "entrap/controller.hpp"
#include "entrap/indicators.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/simulation.hpp"
#include "entrap/version.hpp"
#include "internal/format.hpp"

namespace entrap {

namespace {

using Clock = std::chrono::steady_clock;

std::string errno_text(int e) { return std::strerror(e); }

std::string format_seconds(double s) { return format_number(s) + " s"; }

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL, 0) | O_NONBLOCK); }

// One robot's Wi-Fi link.
struct Link {
  RobotSpec spec;
  enum class State { idle, connecting, connected } state = State::idle;
  int fd = -1;
  double next_attempt = 0.0;  // control time of the next connection attempt
  double since = 0.0;         // when the current state began
  double last_reply = -1.0;   // control time of the last complete reply
  bool answered = false;      // ever answered a command
  int connections = 0;
  std::vector<std::uint8_t> in;
  std::string last_error = "not tried yet";
  bool stale = false;  // stopped for an old pose (for the event on change)
  bool held = false;   // forward motion held at a wall (for the event on change)
  EpuckSensors sensors;
};

// The latest poses of one marker.
struct Track {
  bool seen = false;
  PoseRecord now, prev;
  double received = -1.0;  // control time
  Vec2 velocity;           // m per control period, from the last two poses
};

class Bridge {
 public:
  Bridge(const LoadedScenario& l, const RobotsFile& f, const BridgeOptions& o, const std::function<void(const BridgeEvent&)>& ev,
         const std::function<bool()>& stop)
      : l_(l), scene_(*l.scene), file_(f), o_(o), on_event_(ev), should_stop_(stop) {}

  BridgeResult run();

 private:
  double now() const { return std::chrono::duration<double>(Clock::now() - t0_).count() * o_.speedup; }
  void event(const std::string& robot, const std::string& what, bool warning = false);
  void open_log();
  void open_mocap();
  void service(double until);  // polls sockets until control time `until`
  void read_mocap();
  void read_link(Link& k);
  bool take_replies(Link& k);
  void start_connect(Link& k);
  void drop(Link& k, const std::string& why, bool warning = true);
  void check_timeouts();
  bool send_command(Link& k, std::int16_t left, std::int16_t right, const char* mode);
  void stop_all(const char* mode);
  void control_tick();
  void finish_log();

  const LoadedScenario& l_;
  const Scene& scene_;
  const RobotsFile& file_;
  BridgeOptions o_;
  const std::function<void(const BridgeEvent&)>& on_event_;
  const std::function<bool()>& should_stop_;
  Clock::time_point t0_;
  BridgeResult r_;
  int udp_ = -1;
  std::vector<Link> links_;
  std::map<std::int64_t, Track> tracks_;
  std::vector<std::int32_t> committed_;  // per robot
  std::vector<double> memory_, next_memory_;
  std::vector<NeighbourView> buffer_;
  PoseSnapshot packet_;
  std::unique_ptr<Indicators> indicators_;
  std::ofstream commands_, poses_, events_, trace_file_, metrics_csv_;
  std::unique_ptr<TraceWriter> trace_;
  State state_;
  std::int64_t tick_ = 0;
  bool stale_targets_ = false;
  std::string datagram_ = std::string(max_pose_datagram + 1, '\0');  // the pose socket's receive buffer
};

void Bridge::event(const std::string& robot, const std::string& what, bool warning) {
  const BridgeEvent e{now(), robot, what, warning};
  if (events_.is_open()) {
    std::string line;
    append_number(line, std::round(e.time * 1e4) / 1e4);
    std::string text = what;
    std::replace(text.begin(), text.end(), '"', '\'');  // keeps the CSV field whole
    events_ << line << ',' << robot << ',' << (warning ? "warning" : "info") << ",\"" << text << "\"\n";
    events_.flush();
  }
  if (on_event_) on_event_(e);
}

// Whether an earlier robots log holds what a session recorded (poses or
// commands), or cannot be read to tell.
bool log_holds_data(const std::filesystem::path& dir) {
  try {
    std::ifstream in(dir / "robots.json");
    const Json j = Json::parse(in);
    return j.value("poses_received", 0) > 0 || j.value("commands_sent", 0) > 0 || j.value("status", "") == "running";
  } catch (const std::exception&) {
    return true;
  }
}

void Bridge::open_log() {
  namespace fs = std::filesystem;
  fs::path dir = output_path(o_.out);
  // An earlier log with data is never replaced: this session's goes beside
  // it (DIR-2, DIR-3, ...). One without data (a start-up that failed) is.
  if (fs::exists(dir) && !fs::is_empty(dir)) {
    if (!fs::exists(dir / "robots.json"))
      throw std::runtime_error(o_.out.string() +
                               ": exists and is not an earlier `entrap robots` log (no robots.json); choose another --out");
    // The first of DIR, DIR-2, DIR-3, ... that is new, or a log without data.
    const fs::path first = dir;
    for (int k = 2; log_holds_data(dir); ++k) {
      dir = first.parent_path() / (first.filename().string() + "-" + std::to_string(k));
      if (!fs::exists(dir) || fs::is_empty(dir)) break;
      // (a folder that is not a log, or a log with data, is not touched)
    }
    if (dir != first) event("", first.string() + " holds an earlier session's log; this one goes to " + dir.string(), false);
    // A log without data: its files are replaced (anything else in it stays).
    if (fs::exists(dir / "robots.json"))
      for (const char* f :
           {"run.json", "robots.json", "commands.csv", "poses.csv", "events.csv", "trace.csv", "metrics.csv", "metrics.json"})
        fs::remove(dir / f);
  }
  o_.out = dir;
  r_.out = dir;
  fs::create_directories(dir);
  // run.json first, so that even a log cut short renders.
  Json run;
  run["entrap_version"] = version;
  run["source"] = l_.source;
  run["kind"] = "robots";
  Json scenario = l_.resolved;
  scenario["agents"].erase("positions");
  scenario["agents"]["count"] = file_.robots.size();
  scenario["steps"] = 1;
  run["scenario"] = scenario;
  run["files"] = Json::array({"trace.csv", "commands.csv", "poses.csv", "events.csv", "metrics.csv", "metrics.json", "robots.json"});
  write_json(dir / "run.json", run);
  Json robots;
  robots["status"] = "running";
  write_json(dir / "robots.json", robots);
  commands_.open(dir / "commands.csv", std::ios::binary);
  commands_ << "time_s,robot,left,right,mode\n";
  poses_.open(dir / "poses.csv", std::ios::binary);
  poses_ << "received_s,marker,x,y,heading,time\n";
  events_.open(dir / "events.csv", std::ios::binary);
  events_ << "time_s,robot,level,event\n";
  trace_file_.open(dir / "trace.csv", std::ios::binary);
  trace_ = std::make_unique<TraceWriter>(trace_file_);
  metrics_csv_.open(dir / "metrics.csv", std::ios::binary);
  if (!commands_ || !poses_ || !events_ || !trace_file_ || !metrics_csv_) throw std::runtime_error(dir.string() + ": cannot write the log");
}

void Bridge::open_mocap() {
  udp_ = socket(AF_INET, SOCK_DGRAM, 0);
  if (udp_ < 0) throw std::runtime_error("pose stream: cannot open a UDP socket: " + errno_text(errno));
  // No SO_REUSEADDR: a second listener on the port is an error, never a
  // silent share of the pose stream.
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(file_.mocap_port);
  if (inet_pton(AF_INET, file_.mocap_bind.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("mocap.bind: '" + file_.mocap_bind + "' is not an IPv4 address");
  if (bind(udp_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("pose stream: cannot listen on UDP " + file_.mocap_bind + ":" + std::to_string(file_.mocap_port) + ": " +
                             errno_text(errno));
  set_nonblocking(udp_);
}

void Bridge::start_connect(Link& k) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(k.spec.port);
  if (getaddrinfo(k.spec.host.c_str(), port.c_str(), &hints, &res) != 0 || !res) {
    drop(k, "cannot resolve host '" + k.spec.host + "'");
    return;
  }
  k.fd = socket(AF_INET, SOCK_STREAM, 0);
  set_nonblocking(k.fd);
  const int one = 1;
  setsockopt(k.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  const int rc = connect(k.fd, res->ai_addr, res->ai_addrlen);
  freeaddrinfo(res);
  k.since = now();
  k.in.clear();
  if (rc == 0 || errno == EINPROGRESS) {
    k.state = Link::State::connecting;
    return;
  }
  drop(k, errno_text(errno));
}

// Closes the link (if open) and schedules the next attempt; `why` becomes
// its last error. Losing a connected link is reported.
void Bridge::drop(Link& k, const std::string& why, bool warning) {
  if (k.fd >= 0) close(k.fd);
  k.fd = -1;
  const bool was_connected = k.state == Link::State::connected;
  k.state = Link::State::idle;
  k.last_error = why;
  k.next_attempt = now() + file_.safety.reconnect_interval;
  k.in.clear();
  if (was_connected) event(k.spec.id, "link lost: " + why + "; retrying every " + format_seconds(file_.safety.reconnect_interval), warning);
}

// Takes the complete replies off the front of the link's buffer, in order.
// False when a malformed reply closed the link.
bool Bridge::take_replies(Link& k) {
  size_t used = 0;
  while (used < k.in.size()) {
    const Reply rep = parse_reply(std::span<const std::uint8_t>(k.in).subspan(used));
    if (rep.status == ReplyStatus::incomplete) break;
    if (rep.status == ReplyStatus::malformed) {
      ++r_.malformed_replies;
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", rep.header);
      drop(k, std::string("malformed reply (header ") + hex + ", expected 0x02 sensors or 0x03 empty); reconnecting to resynchronise");
      return false;
    }
    used += rep.consumed;
    if (rep.sensors) k.sensors = *rep.sensors;
    k.last_reply = now();
    if (!k.answered) {
      k.answered = true;
      event(k.spec.id, "answered (" + k.spec.host + ":" + std::to_string(k.spec.port) + ")");
    }
  }
  k.in.erase(k.in.begin(), k.in.begin() + static_cast<std::ptrdiff_t>(used));
  return true;
}

void Bridge::read_link(Link& k) {
  std::uint8_t chunk[4096];
  for (;;) {
    const ssize_t got = recv(k.fd, chunk, sizeof chunk, 0);
    if (got > 0) {
      k.in.insert(k.in.end(), chunk, chunk + got);
      continue;
    }
    if (got == 0) {
      // What arrived whole before the close still counts.
      if (!take_replies(k)) return;
      if (!k.in.empty()) {
        ++r_.truncated_replies;
        event(k.spec.id, "reply cut short: " + std::to_string(k.in.size()) + " bytes then the link closed", true);
      }
      drop(k, "the robot closed the connection");
      return;
    }
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    if (errno == EINTR) continue;
    drop(k, errno_text(errno));
    return;
  }
  take_replies(k);
}

void Bridge::read_mocap() {
  for (;;) {
    const ssize_t got = recv(udp_, datagram_.data(), datagram_.size(), 0);
    if (got < 0) break;
    const double t = now();
    const PoseParse p = parse_pose_datagram(std::string_view(datagram_.data(), static_cast<size_t>(got)));
    if (!p.error.empty()) {
      ++r_.malformed_datagrams;
      // The first few in full, then one in a hundred.
      if (r_.malformed_datagrams <= 5 || r_.malformed_datagrams % 100 == 0)
        event("", "pose datagram rejected (" + std::to_string(r_.malformed_datagrams) + " so far): " + p.error, true);
      continue;
    }
    for (const PoseRecord& pose : p.poses) {
      auto it = tracks_.find(pose.marker);
      if (it == tracks_.end()) continue;  // a body we do not use
      Track& tr = it->second;
      if (tr.seen && !(pose.time > tr.now.time)) continue;  // old or repeated
      ++r_.poses_received;
      if (tr.seen) {
        tr.prev = tr.now;
        tr.velocity = (pose.position - tr.prev.position) * (scene_.control_period / (pose.time - tr.prev.time));
      }
      tr.now = pose;
      tr.seen = true;
      tr.received = t;
      std::string line;
      append_number(line, std::round(t * 1e4) / 1e4);
      line += ',';
      line += format_pose_line(pose);
      std::replace(line.begin(), line.end(), ' ', ',');
      poses_ << line;
    }
  }
}

void Bridge::service(double until) {
  std::vector<pollfd> fds;
  do {
    fds.clear();
    fds.push_back({udp_, POLLIN, 0});
    for (const Link& k : links_)
      if (k.fd >= 0) fds.push_back({k.fd, static_cast<short>(k.state == Link::State::connecting ? POLLOUT : POLLIN), 0});
    const double left = until - now();
    const int ms = std::clamp(static_cast<int>(std::ceil(left / o_.speedup * 1000.0)), 0, 1000);
    const int rc = poll(fds.data(), fds.size(), ms);
    if (rc < 0 && errno != EINTR) throw std::runtime_error("poll: " + errno_text(errno));
    if (rc > 0) {
      if (fds[0].revents & POLLIN) read_mocap();
      for (Link& k : links_) {
        if (k.fd < 0) continue;
        const auto it = std::find_if(fds.begin() + 1, fds.end(), [&](const pollfd& p) { return p.fd == k.fd; });
        if (it == fds.end() || !it->revents) continue;
        if (k.state == Link::State::connecting) {
          int err = 0;
          socklen_t len = sizeof err;
          getsockopt(k.fd, SOL_SOCKET, SO_ERROR, &err, &len);
          if (err != 0) {
            drop(k, errno_text(err));
            continue;
          }
          k.state = Link::State::connected;
          k.since = now();
          k.last_reply = -1.0;
          if (k.connections++ > 0) {
            ++r_.reconnects;
            event(k.spec.id, "reconnected");
          }
          k.last_error = "connected, but no reply yet";
        } else {
          read_link(k);
        }
      }
    }
    if (should_stop_ && should_stop_()) return;
  } while (now() < until);
}

void Bridge::check_timeouts() {
  const double t = now();
  for (Link& k : links_) {
    if (k.state == Link::State::idle && t >= k.next_attempt) start_connect(k);
    if (k.state == Link::State::connecting && t - k.since > file_.safety.reply_timeout) drop(k, "connection attempt timed out");
    if (k.state == Link::State::connected && t - std::max(k.last_reply, k.since) > file_.safety.reply_timeout)
      drop(k, "connected, but no reply within " + format_seconds(file_.safety.reply_timeout));
  }
}

bool Bridge::send_command(Link& k, std::int16_t left, std::int16_t right, const char* mode) {
  if (k.state != Link::State::connected) return false;
  // Clamped again here, whatever computed them.
  const auto lim = static_cast<std::int16_t>(std::floor(scene_.agent.drive.max_wheel_speed));
  EpuckCommand c;
  c.left = std::clamp<std::int16_t>(left, static_cast<std::int16_t>(-lim), lim);
  c.right = std::clamp<std::int16_t>(right, static_cast<std::int16_t>(-lim), lim);
  const auto bytes = encode_command(c);
  const ssize_t sent = send(k.fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (sent != static_cast<ssize_t>(bytes.size())) {
    if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;  // the reply timeout decides
    drop(k, sent < 0 ? errno_text(errno) : "partial send");
    return false;
  }
  ++r_.commands_sent;
  if (c.left == 0 && c.right == 0) ++r_.stop_commands_sent;
  std::string line;
  append_number(line, std::round(now() * 1e4) / 1e4);
  commands_ << line << ',' << k.spec.id << ',' << c.left << ',' << c.right << ',' << mode << '\n';
  return true;
}

void Bridge::stop_all(const char* mode) {
  for (Link& k : links_) send_command(k, 0, 0, mode);
}

void Bridge::control_tick() {
  const double t = now();
  const int n = static_cast<int>(links_.size());
  const int nt = static_cast<int>(file_.target_markers.size());
  const double dt = scene_.control_period;
  // The packet of measured poses.
  for (int i = 0; i < n; ++i) {
    const Track& tr = tracks_.at(links_[i].spec.marker);
    packet_.x[i] = tr.now.position.x;
    packet_.y[i] = tr.now.position.y;
    packet_.vx[i] = tr.velocity.x;
    packet_.vy[i] = tr.velocity.y;
    packet_.heading[i] = tr.now.heading;
    packet_.target[i] = committed_[i];
  }
  bool targets_fresh = true;
  for (int k = 0; k < nt; ++k) {
    const Track& tr = tracks_.at(file_.target_markers[k]);
    targets_fresh = targets_fresh && t - tr.received <= file_.safety.pose_timeout;
    packet_.targets[k] = {k, tr.now.position, tr.velocity, scene_.target_placement.targets[k].priority, 0, 0};
  }
  complete_packet(scene_, packet_);
  const int mem = scene_.controller->memory_per_agent();
  if (!targets_fresh && !stale_targets_)
    event("", "target poses older than " + format_seconds(file_.safety.pose_timeout) + ": every robot stopped", true);
  if (targets_fresh && stale_targets_) event("", "target poses back: control resumed");
  stale_targets_ = !targets_fresh;
  for (int i = 0; i < n; ++i) {
    Link& k = links_[i];
    const Track& tr = tracks_.at(k.spec.marker);
    const bool fresh = t - tr.received <= file_.safety.pose_timeout;
    if (!fresh) {
      ++r_.stale_stops;
      if (!k.stale) event(k.spec.id, "pose older than " + format_seconds(file_.safety.pose_timeout) + ": stopped", true);
      k.stale = true;
      send_command(k, 0, 0, "stale-pose");
      continue;
    }
    if (k.stale) event(k.spec.id, "pose back: control resumed");
    k.stale = false;
    if (!targets_fresh) {
      send_command(k, 0, 0, "stale-targets");
      continue;
    }
    const Command cmd = command_from_packet(scene_, packet_, i, committed_[i], std::span<const double>(memory_.data() + i * mem, mem),
                                            std::span<double>(next_memory_.data() + i * mem, mem), buffer_);
    if (!std::isfinite(cmd.velocity.x) || !std::isfinite(cmd.velocity.y))
      throw std::runtime_error("the controller answered a non-finite velocity for robot " + k.spec.id);
    committed_[i] = cmd.target;
    WheelSpeeds w =
        wheels_for(scene_.agent.drive, twist_for(scene_.agent.drive, clip_norm(cmd.velocity, scene_.agent.v_limit), tr.now.heading, dt));
    // The body guard: where these wheels take the robot's disc in one
    // period, from its measured pose; a move that would touch a wall or an
    // obstacle keeps only its turn (the robot turns in place, and drives on
    // once its way is clear).
    const Pose next = integrate({tr.now.position, tr.now.heading}, twist_of(scene_.agent.drive, w.left, w.right), dt);
    const bool touches = scene_.sweep(tr.now.position, next.position, scene_.agent.radius).contact;
    if (touches) {
      ++r_.wall_holds;
      const int turn = (w.right - w.left) / 2;
      w = {static_cast<std::int16_t>(-turn), static_cast<std::int16_t>(turn)};
    }
    if (touches != k.held)
      event(k.spec.id, touches ? "its next move would touch a wall or an obstacle: forward motion held" : "way clear: driving on");
    k.held = touches;
    send_command(k, w.left, w.right, touches ? "held-at-wall" : "run");
  }
  memory_.swap(next_memory_);
  // The trace and the indicators see the measured poses.
  state_.step = tick_;
  for (int i = 0; i < n; ++i) {
    state_.x[i] = packet_.x[i];
    state_.y[i] = packet_.y[i];
    state_.vx[i] = packet_.vx[i];
    state_.vy[i] = packet_.vy[i];
    state_.target[i] = committed_[i];
  }
  for (int k = 0; k < nt; ++k) {
    state_.targets[k].position = packet_.targets[k].position;
    state_.targets[k].velocity = packet_.targets[k].velocity;
  }
  trace_->write(state_);
  indicators_->add(state_);
  metrics_csv_ << indicators_->csv_row();
  commands_.flush();
  poses_.flush();
  trace_file_.flush();
  ++tick_;
  r_.ticks = tick_;
}

BridgeResult Bridge::run() {
  t0_ = Clock::now();
  const int n = static_cast<int>(file_.robots.size());
  const int nt = static_cast<int>(file_.target_markers.size());
  open_log();
  open_mocap();
  links_.resize(file_.robots.size());
  for (size_t i = 0; i < links_.size(); ++i) {
    links_[i].spec = file_.robots[i];
    tracks_[file_.robots[i].marker] = Track{};
  }
  for (const auto m : file_.target_markers) tracks_[m] = {};
  committed_.assign(n, -1);
  const int mem = scene_.controller->memory_per_agent();
  memory_.assign(static_cast<size_t>(n) * mem, 0.0);
  next_memory_ = memory_;
  for (auto* v : {&packet_.x, &packet_.y, &packet_.vx, &packet_.vy, &packet_.heading}) v->resize(n);
  packet_.target.resize(n);
  packet_.targets.resize(nt);
  state_.x.resize(n);
  state_.y.resize(n);
  state_.vx.resize(n);
  state_.vy.resize(n);
  state_.target.assign(n, -1);
  state_.id.resize(n);
  state_.slot.resize(n);
  for (int i = 0; i < n; ++i) state_.id[i] = state_.slot[i] = i;
  state_.targets.resize(nt);
  indicators_ = std::make_unique<Indicators>(l_.indicators, n, nt);
  metrics_csv_ << indicators_->csv_header();
  const double dt = scene_.control_period;
  event("", "listening for poses on UDP " + file_.mocap_bind + ":" + std::to_string(file_.mocap_port) + "; connecting to " +
                std::to_string(n) + " robots");

  auto finish = [&](int code, const std::string& why) {
    // Stop every robot, and give the stops a moment to go out and be answered.
    stop_all("final-stop");
    const double until = now() + 0.3 * o_.speedup;
    while (now() < until) {
      bool all = true;
      for (const Link& k : links_) all = all && k.state != Link::State::connected;
      if (all) break;
      service(std::min(until, now() + 0.05 * o_.speedup));
    }
    for (Link& k : links_)
      if (k.fd >= 0) close(k.fd);
    if (udp_ >= 0) close(udp_);
    r_.exit_code = code;
    r_.message = why;
    event("", why, code != 0);
    finish_log();
    return r_;
  };

  // Start-up: every robot answers a stop command, every marker is seen.
  const double startup_end = now() + file_.safety.startup_timeout;
  for (;;) {
    check_timeouts();
    stop_all("startup");
    service(now() + dt);
    if (should_stop_ && should_stop_()) return finish(130, "interrupted during start-up; every robot stopped");
    bool ready = true;
    for (const Link& k : links_) ready = ready && k.answered;
    for (const auto& [m, tr] : tracks_) ready = ready && tr.seen;
    if (ready) break;
    if (now() >= startup_end) {
      std::string why;
      for (const Link& k : links_)
        if (!k.answered) {
          why += why.empty() ? "" : "; ";
          why += "robot " + k.spec.id + " (" + k.spec.host + ":" + std::to_string(k.spec.port) + ") did not answer: " + k.last_error;
        }
      for (const auto& [m, tr] : tracks_)
        if (!tr.seen) {
          why += why.empty() ? "" : "; ";
          why += "no pose of marker " + std::to_string(m) + " arrived";
        }
      return finish(3, "start-up failed within " + format_seconds(file_.safety.startup_timeout) + ": " + why);
    }
  }
  event("", "every robot answered and every marker is tracked: control starts at " + format_number(1.0 / dt) + " Hz");

  // Control: one command per robot per period, on the period's clock.
  const double start = now();
  try {
    for (std::int64_t k = 0;; ++k) {
      check_timeouts();
      control_tick();
      if (indicators_->first_all() && !r_.entrapped) {
        r_.entrapped = true;
        event("", "every target entrapped at once at " + format_seconds(static_cast<double>(*indicators_->first_all()) * dt));
        if (o_.until_entrapped) return finish(0, "every target entrapped; every robot stopped");
      }
      if (o_.duration > 0.0 && now() - start >= o_.duration) return finish(0, "duration reached; every robot stopped");
      service(start + static_cast<double>(k + 1) * dt);
      if (should_stop_ && should_stop_()) return finish(130, "interrupted; every robot stopped");
    }
  } catch (const std::exception& e) {
    return finish(4, std::string("controller failed: ") + e.what() + "; every robot stopped");
  }
}

void Bridge::finish_log() {
  const double dt = scene_.control_period;
  // (No contact counters: real robots' moves are not swept.)
  write_json(o_.out / "metrics.json", indicators_->summary());
  Json robots;
  robots["status"] = r_.exit_code == 0 ? "done" : "stopped";
  robots["exit_code"] = r_.exit_code;
  robots["message"] = r_.message;
  robots["control_periods"] = r_.ticks;
  robots["seconds"] = static_cast<double>(r_.ticks) * dt;
  robots["commands_sent"] = r_.commands_sent;
  robots["stop_commands_sent"] = r_.stop_commands_sent;
  robots["poses_received"] = r_.poses_received;
  robots["malformed_datagrams"] = r_.malformed_datagrams;
  robots["malformed_replies"] = r_.malformed_replies;
  robots["truncated_replies"] = r_.truncated_replies;
  robots["reconnects"] = r_.reconnects;
  robots["stale_stops"] = r_.stale_stops;
  robots["wall_holds"] = r_.wall_holds;
  robots["entrapped"] = r_.entrapped;
  for (const Link& k : links_)
    robots["robots"].push_back({{"id", k.spec.id},
                                {"address", k.spec.host + ":" + std::to_string(k.spec.port)},
                                {"marker", k.spec.marker},
                                {"connections", k.connections},
                                {"battery_raw", k.sensors.battery_raw}});
  // The trace must hold at least one step for `entrap render`; run.json's
  // steps say how many.
  Json run = read_run_json(o_.out);
  if (tick_ == 0) {
    // Start-up never finished: one row of what was known, so the log still renders.
    for (int i = 0; i < static_cast<int>(links_.size()); ++i) {
      const Track& tr = tracks_.at(links_[i].spec.marker);
      state_.x[i] = tr.seen ? tr.now.position.x : 0.0;
      state_.y[i] = tr.seen ? tr.now.position.y : 0.0;
    }
    for (size_t k = 0; k < file_.target_markers.size(); ++k) {
      const Track& tr = tracks_.at(file_.target_markers[k]);
      state_.targets[k].position = tr.seen ? tr.now.position : Vec2{};
    }
    trace_->write(state_);
  }
  run["scenario"]["steps"] = std::max<std::int64_t>(1, tick_ - 1);
  run["steps"] = std::max<std::int64_t>(0, tick_ - 1);
  for (auto* f : {&commands_, &poses_, &events_, &trace_file_, &metrics_csv_}) f->close();
  write_json(o_.out / "run.json", run);
  write_json(o_.out / "robots.json", robots);
}

}  // namespace

BridgeResult run_bridge(const LoadedScenario& scenario, const RobotsFile& robots, const BridgeOptions& options,
                        const std::function<void(const BridgeEvent&)>& on_event, const std::function<bool()>& should_stop) {
  const Scene& s = *scenario.scene;
  if (s.agent.kind != AgentKind::differential)
    throw ScenarioError(scenario.source, 0, 0, "agents.model",
                        "entrap robots drives differential robots: the scenario needs agents.model: differential (see epuck-arena)");
  if (s.target_count() != static_cast<int>(robots.target_markers.size()))
    throw ScenarioError(scenario.source, 0, 0, "targets.count",
                        "the scenario has " + std::to_string(s.target_count()) + " targets but the robots file tracks " +
                            std::to_string(robots.target_markers.size()) + " (they must match)");
  if (!(options.speedup > 0.0)) throw std::invalid_argument("speedup must be positive");
  // Every robot's host resolves before anything starts.
  for (size_t i = 0; i < robots.robots.size(); ++i) {
    const RobotSpec& r = robots.robots[i];
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* res = nullptr;
    if (getaddrinfo(r.host.c_str(), nullptr, &hints, &res) != 0 || !res)
      throw ScenarioError(robots.source, 0, 0, "robots[" + std::to_string(i) + "].address",
                          "robot " + r.id + ": cannot resolve host '" + r.host + "' to an IPv4 address");
    freeaddrinfo(res);
  }
  Bridge b(scenario, robots, options, on_event, should_stop);
  return b.run();
}

}  // namespace entrap
