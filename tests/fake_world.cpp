// A fake E-puck2 world for the loopback tests of `entrap robots`: N fake
// robots that speak the Wi-Fi protocol on 127.0.0.1 (decode commands,
// integrate the differential drive, answer sensor packets), targets moving
// by the scenario's Levy flight, and a fake motion-capture sender of entrap's
// pose datagrams. Faults can be injected (see usage()). At exit it writes a
// JSON report of what every robot received.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "entrap/diff_drive.hpp"
#include "entrap/random.hpp"
#include "entrap/robots/epuck.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"
#include "entrap/state.hpp"

using namespace entrap;

namespace {

volatile std::sig_atomic_t stop_flag = 0;
extern "C" void on_signal(int) { stop_flag = 1; }

void usage() {
  std::cerr << "usage: fake_world --ports P1,P2,... --mocap-port M [--scenario S] [--seed N] [--speedup K]\n"
               "  [--ready FILE] [--report FILE] [--duration WALL_S] [--pose-hz HZ]\n"
               "  faults: [--drop I@T] [--stop-poses-at T] [--silent I] [--absent I] [--garbage-every N]\n"
               "          [--bad-reply I@T] [--truncate I@T]   (I robot index, T seconds of world time)\n"
               "  chaos:  [--chaos SEED] [--chaos-until T] [--pose-timeout S]: from 2 s to T, every 0.3 to 1.2 s a random\n"
               "          fault: a dropped link, a robot refusing connections for a while, the pose stream or one robot's\n"
               "          poses paused, a corrupt datagram or reply, a robot's replies delayed\n"
               "robot i is marker i+1; target k is marker 101+k\n";
}

struct Fault {
  int robot = -1;
  double time = -1.0;
  bool done = false;
};

Fault parse_fault(const std::string& s) {
  const size_t at = s.find('@');
  Fault f;
  f.robot = std::stoi(s.substr(0, at));
  f.time = at == std::string::npos ? 0.0 : std::stod(s.substr(at + 1));
  return f;
}

struct FakeRobot {
  int listen_fd = -1;
  int fd = -1;
  Pose pose;
  double left = 0.0, right = 0.0;  // steps/s being driven
  double steps_left = 0.0, steps_right = 0.0;
  std::vector<std::uint8_t> in;
  // What it saw.
  int accepts = 0;
  std::int64_t commands = 0, nonzero = 0, malformed = 0, bumps = 0;
  double last_command_time = -1.0, last_nonzero_time = -1.0, first_zero_after_pose_stop = -1.0;
  int max_abs_speed = 0;
  bool silent = false, absent = false;
  // Chaos: every command received, in order; the last pose sent of it; motion
  // commands that came when its last pose sent was older than the timeout.
  std::vector<std::pair<int, int>> received;
  double last_pose_sent = -1.0;
  std::int64_t stale_nonzero = 0;
  double worst_stale_age = 0.0;
  double refuse_until = -1.0, hide_until = -1.0, delay_until = -1.0, delay = 0.0;
  int port = 0;
  std::vector<std::pair<double, std::vector<std::uint8_t>>> held;  // delayed replies and when they go
};

int listen_on(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(fd, 4) != 0) {
    std::cerr << "fake_world: cannot listen on port " << port << ": " << std::strerror(errno) << '\n';
    std::exit(1);
  }
  fcntl(fd, F_SETFL, O_NONBLOCK);
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ports;
  int mocap_port = 0;
  std::string scenario = "epuck-arena", ready, report;
  std::uint64_t seed = 1;
  double speedup = 1.0, duration = 600.0, pose_hz = 50.0, stop_poses_at = -1.0;
  int garbage_every = 0;
  std::vector<Fault> drops, bad_replies, truncates;
  // Links being closed after a truncated reply: their end is sent (FIN)
  // and what the bridge still sends is read and dropped until it closes
  // its end (or 5 s of world time), so that the close sends no reset
  // that could overtake the cut reply.
  std::vector<std::pair<int, double>> closing;
  std::vector<int> silent, absent;
  std::int64_t chaos_seed = -1;
  double chaos_until = 0.0, pose_timeout = 0.5;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&]() -> std::string {
      if (k + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++k];
    };
    if (a == "--ports") {
      std::stringstream ss(next());
      for (std::string p; std::getline(ss, p, ',');) ports.push_back(std::stoi(p));
    } else if (a == "--mocap-port")
      mocap_port = std::stoi(next());
    else if (a == "--scenario")
      scenario = next();
    else if (a == "--seed")
      seed = std::stoull(next());
    else if (a == "--speedup")
      speedup = std::stod(next());
    else if (a == "--ready")
      ready = next();
    else if (a == "--report")
      report = next();
    else if (a == "--duration")
      duration = std::stod(next());
    else if (a == "--pose-hz")
      pose_hz = std::stod(next());
    else if (a == "--drop")
      drops.push_back(parse_fault(next()));
    else if (a == "--stop-poses-at")
      stop_poses_at = std::stod(next());
    else if (a == "--silent")
      silent.push_back(std::stoi(next()));
    else if (a == "--absent")
      absent.push_back(std::stoi(next()));
    else if (a == "--garbage-every")
      garbage_every = std::stoi(next());
    else if (a == "--bad-reply")
      bad_replies.push_back(parse_fault(next()));
    else if (a == "--chaos")
      chaos_seed = std::stoll(next());
    else if (a == "--chaos-until")
      chaos_until = std::stod(next());
    else if (a == "--pose-timeout")
      pose_timeout = std::stod(next());
    else if (a == "--truncate")
      truncates.push_back(parse_fault(next()));
    else {
      usage();
      return 2;
    }
  }
  if (ports.empty() || mocap_port == 0) {
    usage();
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGPIPE, SIG_IGN);

  const LoadedScenario l = load_scenario(scenario, {"agents.count=" + std::to_string(ports.size())});
  const Scene& scene = *l.scene;
  const DiffDriveParams& drive = scene.agent.drive;
  State init = initial_state(scene, seed);
  std::vector<FakeRobot> robots(ports.size());
  for (size_t i = 0; i < robots.size(); ++i) {
    robots[i].pose = {init.position_of(static_cast<int>(i)), init.heading[init.slot[i]]};
    robots[i].silent = std::find(silent.begin(), silent.end(), static_cast<int>(i)) != silent.end();
    robots[i].absent = std::find(absent.begin(), absent.end(), static_cast<int>(i)) != absent.end();
    robots[i].port = ports[i];
    if (!robots[i].absent) robots[i].listen_fd = listen_on(ports[i]);
  }
  std::vector<TargetState> targets = init.targets;

  const int udp = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(mocap_port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (!ready.empty()) std::ofstream(ready) << "ready\n";

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto world_time = [&] { return std::chrono::duration<double>(Clock::now() - t0).count() * speedup; };
  const double dt = 0.002;  // s of world time per integration step
  const double period = scene.control_period;
  double t_sim = 0.0, next_pose = 0.0, next_target = period;
  std::int64_t frames = 0, poses_sent = 0;
  Rng chaos(static_cast<std::uint64_t>(chaos_seed < 0 ? 0 : chaos_seed));
  double next_chaos = 2.0, poses_paused_until = -1.0;
  Json chaos_log = Json::array();
  std::vector<std::pair<double, int>> datagrams;  // the good pose datagrams sent: time, records
  bool ever_all_connected = false;
  double idle_since = -1.0;

  while (!stop_flag) {
    const double t = world_time();
    if (t / speedup > duration) break;
    // Integrate up to now.
    while (t_sim + dt <= t) {
      t_sim += dt;
      for (FakeRobot& r : robots) {
        const Pose next = integrate(r.pose, twist_of(drive, r.left, r.right), dt);
        r.steps_left += r.left * dt;
        r.steps_right += r.right * dt;
        if (scene.is_free(next.position))
          r.pose = next;
        else {
          r.pose.heading = next.heading;
          ++r.bumps;
        }
      }
      if (t_sim >= next_target) {
        for (TargetState& tg : targets) move_target(scene, tg);
        next_target += period;
      }
    }
    // The pose stream.
    if (t >= next_pose) {
      next_pose += 1.0 / pose_hz;
      ++frames;
      if ((stop_poses_at < 0.0 || t < stop_poses_at) && t >= poses_paused_until) {
        std::string d;
        for (size_t i = 0; i < robots.size(); ++i) {
          if (t < robots[i].hide_until) continue;
          d += format_pose_line({static_cast<std::int64_t>(i + 1), robots[i].pose.position, robots[i].pose.heading, t});
          robots[i].last_pose_sent = t;
          ++poses_sent;
        }
        poses_sent += static_cast<std::int64_t>(targets.size());
        datagrams.emplace_back(t, static_cast<int>(std::count(d.begin(), d.end(), '\n')) + static_cast<int>(targets.size()));
        for (size_t k = 0; k < targets.size(); ++k)
          d += format_pose_line({static_cast<std::int64_t>(101 + k), targets[k].position, 0.0, t});
        sendto(udp, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
        if (garbage_every > 0 && frames % garbage_every == 0) {
          // Three kinds of bad datagram: wrong field count, a word for a number, binary bytes.
          const std::string bad[] = {"1 0.5 0.5\n", "2 x 0.5 0 1\n", std::string("\x01\x02\x03\x00\xff", 5)};
          const std::string& b = bad[(frames / garbage_every) % 3];
          sendto(udp, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
        }
      }
    }
    // Chaos: one random fault at a time.
    if (chaos_seed >= 0 && t >= next_chaos && t < chaos_until) {
      next_chaos = t + chaos.uniform(0.3, 1.2);
      const int kind = static_cast<int>(chaos.uniform() * 6) % 6;
      const int i = static_cast<int>(chaos.uniform() * static_cast<double>(robots.size())) % static_cast<int>(robots.size());
      FakeRobot& r = robots[i];
      const double span = chaos.uniform(0.2, 2.0);
      static const char* names[] = {"drop", "refuse", "pause_poses", "hide_robot", "corrupt", "delay"};
      chaos_log.push_back({{"t", t}, {"fault", names[kind]}, {"robot", i}, {"span", span}});
      if (kind == 0 && r.fd >= 0) {
        close(r.fd);
        r.fd = -1;
        r.left = r.right = 0.0;
      } else if (kind == 1) {
        // Off the network for a while: the link drops and connecting fails until it is back.
        if (r.fd >= 0) close(r.fd);
        r.fd = -1;
        r.left = r.right = 0.0;
        if (r.listen_fd >= 0) close(r.listen_fd);
        r.listen_fd = -1;
        r.refuse_until = t + span;
      } else if (kind == 2) {
        poses_paused_until = t + span;
      } else if (kind == 3) {
        r.hide_until = t + span;
      } else if (kind == 4) {
        if (chaos.uniform() < 0.5) {
          const std::string bad = "9 nan-ish 1\n";
          sendto(udp, bad.data(), bad.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
        } else if (r.fd >= 0) {
          const std::uint8_t b = 0x7f;
          send(r.fd, &b, 1, MSG_NOSIGNAL);
        }
      } else if (kind == 5) {
        r.delay_until = t + span;
        r.delay = chaos.uniform(0.1, 1.5);
      }
    }
    for (FakeRobot& r : robots) {
      if (r.listen_fd < 0 && r.refuse_until >= 0.0 && t >= r.refuse_until && !r.absent) {
        r.listen_fd = listen_on(r.port);
        r.refuse_until = -1.0;
      }
      // Delayed replies whose time has come.
      while (!r.held.empty() && r.held.front().first <= t) {
        if (r.fd >= 0) send(r.fd, r.held.front().second.data(), r.held.front().second.size(), MSG_NOSIGNAL);
        r.held.erase(r.held.begin());
      }
    }
    // Faults at their time.
    for (Fault& f : drops)
      if (!f.done && t >= f.time && robots[f.robot].fd >= 0) {
        close(robots[f.robot].fd);
        robots[f.robot].fd = -1;
        robots[f.robot].left = robots[f.robot].right = 0.0;  // a robot that lost its link stops
        f.done = true;
      }
    for (Fault& f : bad_replies)
      if (!f.done && t >= f.time && robots[f.robot].fd >= 0) {
        const std::uint8_t b = 0x7f;
        send(robots[f.robot].fd, &b, 1, MSG_NOSIGNAL);
        f.done = true;
      }
    for (Fault& f : truncates)
      if (!f.done && t >= f.time && robots[f.robot].fd >= 0) {
        std::uint8_t b[51] = {epuck_reply_sensors};
        send(robots[f.robot].fd, b, sizeof b, MSG_NOSIGNAL);
        shutdown(robots[f.robot].fd, SHUT_WR);
        closing.emplace_back(robots[f.robot].fd, t + 5.0);
        robots[f.robot].fd = -1;
        f.done = true;
      }
    for (size_t c = 0; c < closing.size();) {
      char sink[512];
      ssize_t got;
      while ((got = recv(closing[c].first, sink, sizeof sink, MSG_DONTWAIT)) > 0) {
      }
      const bool ended = got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
      if (ended || t >= closing[c].second) {
        close(closing[c].first);
        closing.erase(closing.begin() + static_cast<std::ptrdiff_t>(c));
      } else {
        ++c;
      }
    }
    // Sockets.
    std::vector<pollfd> fds;
    std::vector<int> owner;
    for (size_t i = 0; i < robots.size(); ++i) {
      if (robots[i].listen_fd >= 0) {
        fds.push_back({robots[i].listen_fd, POLLIN, 0});
        owner.push_back(static_cast<int>(i));
      }
      if (robots[i].fd >= 0) {
        fds.push_back({robots[i].fd, POLLIN, 0});
        owner.push_back(static_cast<int>(i));
      }
    }
    poll(fds.data(), fds.size(), 1);
    for (size_t j = 0; j < fds.size(); ++j) {
      if (!fds[j].revents) continue;
      FakeRobot& r = robots[owner[j]];
      if (fds[j].fd == r.listen_fd) {
        const int c = accept(r.listen_fd, nullptr, nullptr);
        if (c < 0) continue;
        if (r.fd >= 0) close(r.fd);  // the newest connection wins, as on the robot
        r.fd = c;
        r.held.clear();
        fcntl(c, F_SETFL, O_NONBLOCK);
        const int one = 1;
        setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        r.in.clear();
        ++r.accepts;
        continue;
      }
      std::uint8_t buf[1024];
      const ssize_t got = recv(r.fd, buf, sizeof buf, 0);
      if (got <= 0) {
        if (got == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) {
          close(r.fd);
          r.fd = -1;
          r.left = r.right = 0.0;
        }
        continue;
      }
      r.in.insert(r.in.end(), buf, buf + got);
      while (r.in.size() >= epuck_command_size) {
        const auto cmd = decode_command(std::span<const std::uint8_t>(r.in.data(), epuck_command_size));
        if (!cmd) {
          ++r.malformed;
          r.in.erase(r.in.begin());
          continue;
        }
        r.in.erase(r.in.begin(), r.in.begin() + epuck_command_size);
        ++r.commands;
        r.left = cmd->left;
        r.right = cmd->right;
        r.received.emplace_back(cmd->left, cmd->right);
        // A motion command on a pose older than the timeout (plus one 0.1 s
        // control period and 0.4 s of scheduling slack, as the pose test).
        if ((cmd->left != 0 || cmd->right != 0) && r.last_pose_sent >= 0.0) {
          const double age = t - r.last_pose_sent;
          if (age > pose_timeout + 0.1 + 0.4) ++r.stale_nonzero;
          r.worst_stale_age = std::max(r.worst_stale_age, age);
        }
        r.max_abs_speed = std::max({r.max_abs_speed, std::abs(static_cast<int>(cmd->left)), std::abs(static_cast<int>(cmd->right))});
        r.last_command_time = t;
        if (cmd->left != 0 || cmd->right != 0) {
          ++r.nonzero;
          r.last_nonzero_time = t;
        } else if (stop_poses_at >= 0.0 && t >= stop_poses_at && r.first_zero_after_pose_stop < 0.0) {
          r.first_zero_after_pose_stop = t;
        }
        if (r.silent) continue;
        if (cmd->request_sensors) {
          EpuckSensors s;
          s.left_steps = static_cast<std::int16_t>(static_cast<std::int64_t>(r.steps_left) & 0x7fff);
          s.right_steps = static_cast<std::int16_t>(static_cast<std::int64_t>(r.steps_right) & 0x7fff);
          s.battery_raw = 3700;
          const auto payload = encode_sensors(s);
          std::vector<std::uint8_t> out(1 + epuck_sensor_size);
          out[0] = epuck_reply_sensors;
          std::memcpy(out.data() + 1, payload.data(), payload.size());
          if (t < r.delay_until || !r.held.empty())
            r.held.emplace_back(t + r.delay, std::move(out));
          else
            send(r.fd, out.data(), out.size(), MSG_NOSIGNAL);
        } else {
          const std::uint8_t e = epuck_reply_empty;
          if (t < r.delay_until || !r.held.empty())
            r.held.emplace_back(t + r.delay, std::vector<std::uint8_t>{e});
          else
            send(r.fd, &e, 1, MSG_NOSIGNAL);
        }
      }
    }
    // Done when the bridge has let go of every robot it had.
    bool all = true, none = true;
    for (const FakeRobot& r : robots) {
      if (r.absent || r.silent) continue;
      all = all && r.fd >= 0;
      none = none && r.fd < 0;
    }
    ever_all_connected = ever_all_connected || all;
    if (ever_all_connected && none) {
      if (idle_since < 0.0) idle_since = t;
      if ((t - idle_since) / speedup > 0.5) break;
    } else {
      idle_since = -1.0;
    }
  }

  if (!report.empty()) {
    Json j;
    j["world_time_s"] = world_time();
    j["frames"] = frames;
    j["poses_sent"] = poses_sent;
    j["chaos"] = chaos_log;
    j["datagrams"] = datagrams;
    for (const FakeRobot& r : robots)
      j["robots"].push_back({{"accepts", r.accepts},
                             {"commands", r.commands},
                             {"nonzero", r.nonzero},
                             {"malformed", r.malformed},
                             {"bumps", r.bumps},
                             {"max_abs_speed", r.max_abs_speed},
                             {"last_command_time", r.last_command_time},
                             {"last_nonzero_time", r.last_nonzero_time},
                             {"first_zero_after_pose_stop", r.first_zero_after_pose_stop},
                             {"final_speeds", {r.left, r.right}},
                             {"received", r.received},
                             {"stale_nonzero", r.stale_nonzero},
                             {"worst_stale_age", r.worst_stale_age},
                             {"x", r.pose.position.x},
                             {"y", r.pose.position.y}});
    write_json(report, j);
  }
  return 0;
}
