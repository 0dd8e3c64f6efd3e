// Loopback runs of `entrap robots` against fake_world: ten fake E-puck2
// robots on 127.0.0.1 and a fake motion-capture sender, all running ten
// times faster than the wall clock (both sides get --speedup 10).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "helpers.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "entrap/controller.hpp"
#include "entrap/params.hpp"
#include "entrap/robots/bridge.hpp"
#include "entrap/scenario.hpp"

extern char** environ;

namespace fs = std::filesystem;
using entrap::Json;

namespace {

constexpr int robots = 10;
constexpr const char* speedup = "10";

// Free TCP/UDP ports on the loopback interface (bound to 0, read, released).
std::vector<int> free_ports(int n) {
  std::vector<int> fds, ports;
  for (int k = 0; k < n; ++k) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ports.push_back(ntohs(a.sin_port));
    fds.push_back(fd);
  }
  for (const int fd : fds) close(fd);
  return ports;
}

pid_t spawn(const std::vector<std::string>& args, const fs::path& out, const fs::path& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  EXPECT_EQ(rc, 0) << args[0];
  return pid;
}

// Waits for a child; kills it after `seconds`. Returns its exit code (-1 when killed).
int wait_for(pid_t pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

using entrap::test::read_json;
using entrap::test::slurp;

// One loopback run: fake_world with `faults`, then `entrap robots` with `args`.
struct Loopback {
  fs::path dir;
  std::vector<int> ports;
  int mocap = 0;
  int bridge_exit = -99;
  Json report, log;
  std::string bridge_err;

  std::string safety;

  // Unless a test sets them, start-up gets 60 s of scene time (6 s of wall
  // time) and a reply 3 s: the defaults, 5 s and 1 s, are half and a tenth
  // of a wall second at this speedup. CI's sanitizer build once missed
  // them: every reply came late, every link was dropped, and start-up
  // failed.
  explicit Loopback(const std::string& name, const std::string& safety_yaml = "") : safety(with_defaults(safety_yaml)) {
    std::string leaf = "entrap-robots-";
    leaf.append(name).append("-").append(std::to_string(getpid()));
    dir = fs::temp_directory_path() / leaf;
    fs::remove_all(dir);
    fs::create_directories(dir);
    write_robots_file();
  }

  static std::string with_defaults(const std::string& yaml) {
    std::string keys = yaml.empty() ? "" : yaml.substr(1, yaml.size() - 2);
    for (const char* d : {"startup_timeout: 60", "reply_timeout: 3"}) {
      const std::string key(d, std::string_view(d).find(':'));
      if (keys.find(key) == std::string::npos) keys = keys.empty() ? d : keys + ", " + d;
    }
    return "{" + keys + "}";
  }

  // Fresh free ports, and the robots file that names them.
  void write_robots_file() {
    ports = free_ports(robots + 1);
    mocap = ports.back();
    ports.pop_back();
    std::ofstream f(dir / "robots.yaml");
    f << "robots:\n";
    for (int i = 0; i < robots; ++i) f << "  - {id: r" << i << ", address: \"127.0.0.1:" << ports[i] << "\", marker: " << i + 1 << "}\n";
    f << "targets:\n  - {marker: 101}\n  - {marker: 102}\n";
    f << "mocap: {bind: 127.0.0.1, port: " << mocap << "}\n";
    if (!safety.empty()) f << "safety: " << safety << "\n";
  }
  ~Loopback() { fs::remove_all(dir); }

  // Starts fake_world; if a port was taken meanwhile (it exits before it is
  // ready), tries again with other ports.
  pid_t start_world(const std::vector<std::string>& faults) {
    for (int attempt = 0;; ++attempt) {
      std::string list;
      for (const int p : ports) {
        if (!list.empty()) list += ',';
        list += std::to_string(p);
      }
      std::vector<std::string> args{FAKE_WORLD_BIN,
                                    "--ports",
                                    list,
                                    "--mocap-port",
                                    std::to_string(mocap),
                                    "--speedup",
                                    speedup,
                                    "--report",
                                    (dir / "report.json").string(),
                                    "--ready",
                                    (dir / "ready").string(),
                                    "--duration",
                                    "120"};
      args.insert(args.end(), faults.begin(), faults.end());
      const pid_t pid = spawn(args, dir / "world.out", dir / "world.err");
      int status = 0;
      bool exited = false;
      for (int k = 0; k < 500 && !fs::exists(dir / "ready") && !exited; ++k) {
        exited = waitpid(pid, &status, WNOHANG) == pid;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (fs::exists(dir / "ready")) return pid;
      if (!exited || attempt == 2) {
        ADD_FAILURE() << "fake_world did not start: " << slurp(dir / "world.err");
        return pid;
      }
      write_robots_file();
    }
  }

  std::vector<std::string> bridge_args(const std::vector<std::string>& extra) const {
    std::vector<std::string> args{ENTRAP_BIN,  "robots", "--robots", (dir / "robots.yaml").string(),
                                  "--speedup", speedup,  "--out",    (dir / "log").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  void finish(pid_t world) {
    EXPECT_EQ(wait_for(world, 60), 0) << slurp(dir / "world.err");
    bridge_err = slurp(dir / "bridge.err");
    if (fs::exists(dir / "report.json")) report = read_json(dir / "report.json");
    if (fs::exists(dir / "log" / "robots.json")) log = read_json(dir / "log" / "robots.json");
  }

  // Runs both, the bridge to its end.
  void run(const std::vector<std::string>& faults, const std::vector<std::string>& extra) {
    const pid_t world = start_world(faults);
    const pid_t bridge = spawn(bridge_args(extra), dir / "bridge.out", dir / "bridge.err");
    bridge_exit = wait_for(bridge, 120);
    finish(world);
  }

  // Every robot's last command was a stop.
  void expect_all_stopped() const {
    ASSERT_EQ(report["robots"].size(), static_cast<size_t>(robots));
    for (int i = 0; i < robots; ++i) {
      const Json& r = report["robots"][i];
      EXPECT_EQ(r["final_speeds"][0].get<double>(), 0.0) << "robot " << i;
      EXPECT_EQ(r["final_speeds"][1].get<double>(), 0.0) << "robot " << i;
      EXPECT_LE(r["max_abs_speed"].get<int>(), 1000) << "robot " << i;
      EXPECT_EQ(r["malformed"].get<int>(), 0) << "robot " << i;
    }
  }
};

}  // namespace

TEST(RobotsLoopback, TenFakeRobotsEntrapBothTargets) {
  Loopback lb("entrap");
  lb.run({}, {"--until-entrapped", "--duration", "400"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  EXPECT_TRUE(lb.log["entrapped"].get<bool>());
  EXPECT_EQ(lb.log["message"], "every target entrapped; every robot stopped");
  EXPECT_EQ(lb.log["malformed_datagrams"], 0);
  EXPECT_EQ(lb.log["reconnects"], 0);
  EXPECT_EQ(lb.log["wall_holds"], 0);  // AGENT brakes before walls: the guard never acts
  const Json metrics = read_json(lb.dir / "log" / "metrics.json");
  EXPECT_TRUE(metrics["first_time_all_targets_entrapped_at_once_s"].is_number());
  for (int i = 0; i < robots; ++i) {
    EXPECT_GT(lb.report["robots"][i]["nonzero"].get<int>(), 50) << "robot " << i;
    EXPECT_EQ(lb.report["robots"][i]["accepts"].get<int>(), 1) << "robot " << i;
  }
  lb.expect_all_stopped();
  // The log is a run folder: `entrap render` draws it.
  std::string cmd = ENTRAP_BIN;
  cmd.append(" render ").append((lb.dir / "log").string()).append(" > /dev/null");
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(lb.dir / "log" / "snapshot.png"));
  // Every command sent is in the log.
  std::ifstream in(lb.dir / "log" / "commands.csv");
  std::int64_t rows = -1;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, lb.log["commands_sent"].get<std::int64_t>());
}

TEST(RobotsLoopback, BodyGuardHoldsMovesThatWouldTouchAWall) {
  // GRN drives the robots' centres up to the walls; the guard holds those
  // moves (turning in place) and says so in the log.
  Loopback lb("guard");
  lb.run({}, {"--duration", "60", "--set", "controller.name=grn", "--set", "controller.grn.speed=0.012"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  EXPECT_GT(lb.log["wall_holds"].get<int>(), 0);
  std::ifstream in(lb.dir / "log" / "commands.csv");
  std::int64_t held = 0;
  for (std::string line; std::getline(in, line);) held += line.find(",held-at-wall") != std::string::npos;
  EXPECT_EQ(held, lb.log["wall_holds"].get<std::int64_t>());
  std::ifstream ev(lb.dir / "log" / "events.csv");
  const std::string events((std::istreambuf_iterator<char>(ev)), std::istreambuf_iterator<char>());
  EXPECT_NE(events.find("forward motion held"), std::string::npos);
}

TEST(RobotsLoopback, DroppedRobotIsReconnectedWhileTheOthersGoOn) {
  Loopback lb("drop");
  lb.run({"--drop", "3@12"}, {"--duration", "30"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  EXPECT_GE(lb.log["reconnects"].get<int>(), 1);
  EXPECT_GE(lb.report["robots"][3]["accepts"].get<int>(), 2);
  EXPECT_TRUE(lb.bridge_err.find("robot r3: link lost") != std::string::npos) << lb.bridge_err;
  EXPECT_TRUE(lb.bridge_err.find("robot r3: reconnected") != std::string::npos) << lb.bridge_err;
  // The others kept being driven, and robot 3 was driven again after it came back.
  for (int i = 0; i < robots; ++i) EXPECT_GT(lb.report["robots"][i]["last_nonzero_time"].get<double>(), 20.0) << "robot " << i;
  lb.expect_all_stopped();
}

TEST(RobotsLoopback, PoseStreamStopsEveryRobotWithinTheTimeout) {
  Loopback lb("poses", "{pose_timeout: 0.5}");
  lb.run({"--stop-poses-at", "15"}, {"--duration", "25"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  EXPECT_GT(lb.log["stale_stops"].get<int>(), 0);
  // Poses end at 15 s: within the 0.5 s timeout plus one 0.1 s control
  // period (and 0.4 s of scheduling slack: 40 ms of wall time at 10x) each robot gets a stop and
  // no further motion command.
  for (int i = 0; i < robots; ++i) {
    const Json& r = lb.report["robots"][i];
    EXPECT_GT(r["first_zero_after_pose_stop"].get<double>(), 15.0) << "robot " << i;
    EXPECT_LE(r["first_zero_after_pose_stop"].get<double>(), 15.0 + 0.5 + 0.1 + 0.4) << "robot " << i;
    EXPECT_LE(r["last_nonzero_time"].get<double>(), 15.0 + 0.5 + 0.1 + 0.4) << "robot " << i;
  }
  EXPECT_TRUE(lb.bridge_err.find("pose older than 0.5 s: stopped") != std::string::npos) << lb.bridge_err;
  lb.expect_all_stopped();
}

TEST(RobotsLoopback, ChaosNeverMovesARobotOnStalePosesAndTheLogMissesNothing) {
  // 40 s of world time (4 s of wall time at 10x) of random faults, one every
  // 0.3 to 1.2 s: links dropped, robots refusing connections for up to 2 s,
  // the pose stream or one robot's poses paused, corrupt datagrams and
  // replies, replies delayed up to 1.5 s (fake_world --chaos).
  // (The default 1 s reply timeout: replies delayed 1.5 s are faults here.)
  Loopback lb("chaos", "{pose_timeout: 0.5, reply_timeout: 1}");
  lb.run({"--chaos", "7", "--chaos-until", "40", "--pose-timeout", "0.5"}, {"--duration", "45"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  std::set<std::string> kinds;
  for (const Json& f : lb.report["chaos"]) kinds.insert(f["fault"].get<std::string>());
  EXPECT_EQ(kinds.size(), 6u) << lb.report["chaos"].dump();
  EXPECT_GT(lb.report["chaos"].size(), 30u);
  EXPECT_GT(lb.log["reconnects"].get<int>(), 0);
  EXPECT_GT(lb.log["stale_stops"].get<int>(), 0);
  // No robot received a motion command when its last pose sent was older
  // than the timeout (plus a control period and scheduling slack).
  for (int i = 0; i < robots; ++i)
    EXPECT_EQ(lb.report["robots"][i]["stale_nonzero"].get<int>(), 0)
        << "robot " << i << " worst pose age " << lb.report["robots"][i]["worst_stale_age"].get<double>();
  // Every command a robot received is in the log, in order (the log also
  // has the ones sent into a link that was dropped).
  std::map<std::string, std::vector<std::pair<int, int>>> logged;
  {
    std::ifstream in(lb.dir / "log" / "commands.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string t, id, left, right;
      std::getline(ss, t, ',');
      std::getline(ss, id, ',');
      std::getline(ss, left, ',');
      std::getline(ss, right, ',');
      logged[id].emplace_back(std::stoi(left), std::stoi(right));
    }
  }
  for (int i = 0; i < robots; ++i) {
    const auto& got = lb.report["robots"][i]["received"];
    const auto& sent = logged["r" + std::to_string(i)];
    size_t k = 0;
    for (const Json& c : got) {
      const std::pair<int, int> cmd{c[0].get<int>(), c[1].get<int>()};
      while (k < sent.size() && sent[k] != cmd) ++k;
      ASSERT_LT(k, sent.size()) << "robot " << i << " received a command that is not in the log";
      ++k;
    }
    EXPECT_GT(got.size(), 100u) << "robot " << i;
  }
  // Every pose the bridge took in is a row of poses.csv, and between its
  // first and its last pose it took in the poses sent (loopback UDP loses
  // almost none).
  std::int64_t rows = 0;
  double first = 1e300, last = -1e300;
  {
    std::ifstream in(lb.dir / "log" / "poses.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      ++rows;
      const double time = std::stod(line.substr(line.find_last_of(',') + 1));
      first = std::min(first, time);
      last = std::max(last, time);
    }
  }
  EXPECT_EQ(rows, lb.log["poses_received"].get<std::int64_t>());
  std::int64_t sent = 0;
  for (const Json& d : lb.report["datagrams"])
    if (d[0].get<double>() >= first && d[0].get<double>() <= last) sent += d[1].get<std::int64_t>();
  EXPECT_LE(rows, sent);
  EXPECT_GE(rows, sent * 99 / 100);
  lb.expect_all_stopped();
}

TEST(RobotsLoopback, MalformedAndTruncatedPacketsAreRejectedAndCounted) {
  Loopback lb("malformed");
  lb.run({"--garbage-every", "4", "--bad-reply", "2@10", "--truncate", "4@14"}, {"--duration", "25"});
  ASSERT_EQ(lb.bridge_exit, 0) << lb.bridge_err;
  EXPECT_GT(lb.log["malformed_datagrams"].get<int>(), 50) << lb.bridge_err;
  EXPECT_EQ(lb.log["malformed_replies"].get<int>(), 1) << lb.bridge_err;
  EXPECT_EQ(lb.log["truncated_replies"].get<int>(), 1) << lb.bridge_err;
  EXPECT_GE(lb.log["reconnects"].get<int>(), 2) << lb.bridge_err;
  EXPECT_TRUE(lb.bridge_err.find("pose datagram rejected") != std::string::npos);
  EXPECT_TRUE(lb.bridge_err.find("malformed reply (header 0x7f") != std::string::npos) << lb.bridge_err;
  EXPECT_TRUE(lb.bridge_err.find("reply cut short: 51 bytes") != std::string::npos) << lb.bridge_err;
  // Both robots were driven again afterwards.
  EXPECT_GT(lb.report["robots"][2]["last_nonzero_time"].get<double>(), 18.0) << lb.bridge_err;
  EXPECT_GT(lb.report["robots"][4]["last_nonzero_time"].get<double>(), 18.0) << lb.bridge_err;
  lb.expect_all_stopped();
}

namespace {
// Start-up with one robot faulty: exit 3 with a message naming it and its
// last error, and nobody moved.
void expect_startup_failure(const std::string& fault, int robot, const std::string& reason) {
  Loopback lb(fault.substr(2), "{startup_timeout: 10}");
  lb.run({fault, std::to_string(robot)}, {"--duration", "20"});
  EXPECT_EQ(lb.bridge_exit, 3);
  std::string want = "robot r" + std::to_string(robot);
  want.append(" (127.0.0.1:").append(std::to_string(lb.ports[robot])).append(") did not answer: ").append(reason);
  EXPECT_TRUE(lb.bridge_err.find(want) != std::string::npos) << lb.bridge_err;
  EXPECT_EQ(read_json(lb.dir / "log" / "robots.json")["exit_code"], 3);
  for (int i = 0; i < robots; ++i) EXPECT_EQ(lb.report["robots"][i]["nonzero"].get<int>(), 0) << "robot " << i;
  lb.expect_all_stopped();
}
}  // namespace

// (A silent robot is dropped after the 1 s reply timeout and connected
// again, so start-up ends on "no reply within 1 s" or on "no reply yet".)
TEST(RobotsLoopback, RobotThatNeverAnswersIsNamed) { expect_startup_failure("--silent", 5, "connected, but no reply"); }

TEST(RobotsLoopback, RobotThatIsNotThereIsNamed) { expect_startup_failure("--absent", 7, "Connection refused"); }

TEST(RobotsLoopback, InterruptStopsEveryRobot) {
  Loopback lb("interrupt");
  const pid_t world = lb.start_world({});
  const pid_t bridge = spawn(lb.bridge_args({"--duration", "300"}), lb.dir / "bridge.out", lb.dir / "bridge.err");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(bridge, SIGINT);
  lb.bridge_exit = wait_for(bridge, 30);
  lb.finish(world);
  EXPECT_EQ(lb.bridge_exit, 130) << lb.bridge_err;
  EXPECT_TRUE(lb.bridge_err.find("interrupted; every robot stopped") != std::string::npos) << lb.bridge_err;
  for (int i = 0; i < robots; ++i) EXPECT_GT(lb.report["robots"][i]["nonzero"].get<int>(), 0) << "robot " << i;
  lb.expect_all_stopped();
}

namespace {
// The scenario's controller, failing from its 200th command on.
class Failing final : public entrap::Controller {
 public:
  explicit Failing(std::shared_ptr<const entrap::Controller> inner) : inner_(std::move(inner)) {}
  std::string_view name() const override { return "failing"; }
  double sensing_range() const override { return inner_->sensing_range(); }
  double count_radius() const override { return inner_->count_radius(); }
  int memory_per_agent() const override { return inner_->memory_per_agent(); }
  std::size_t step_values_size(int t) const override { return inner_->step_values_size(t); }
  void prepare_step(const entrap::Scene& s, std::span<const entrap::TargetView> t, std::span<double> v) const override {
    inner_->prepare_step(s, t, v);
  }
  entrap::Command command(const entrap::Observation& obs, std::span<double> next) const override {
    if (++calls_ >= 200) throw std::runtime_error("test failure at command 200");
    return inner_->command(obs, next);
  }

 private:
  std::shared_ptr<const entrap::Controller> inner_;
  mutable int calls_ = 0;
};
}  // namespace

TEST(RobotsLoopback, ControllerFailureStopsEveryRobot) {
  Loopback lb("failure");
  entrap::LoadedScenario l = entrap::load_scenario("epuck-arena");
  auto scene = std::make_shared<entrap::Scene>(*l.scene);
  scene->controller = std::make_shared<Failing>(l.scene->controller);
  l.scene = scene;
  // (The robots file is read after the world has started: start_world
  // writes it again, with other ports, when a port was taken meanwhile.)
  const pid_t world = lb.start_world({});
  const entrap::RobotsFile file = entrap::load_robots_file((lb.dir / "robots.yaml").string());
  entrap::BridgeOptions o;
  o.duration = 60;
  o.speedup = 10;
  o.out = lb.dir / "log";
  std::vector<std::string> events;
  const entrap::BridgeResult r = entrap::run_bridge(
      l, file, o, [&](const entrap::BridgeEvent& e) { events.push_back(e.what); }, [] { return false; });
  lb.finish(world);
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(r.message, "controller failed: test failure at command 200; every robot stopped");
  EXPECT_EQ(events.back(), r.message);
  // 199 commands: 19 full periods and 9 robots of the 20th were driven, or
  // more periods when a loaded machine delays poses (a robot on a stale pose
  // is stopped, not driven: no command counted; seen once, 22, with three
  // builds running beside the test).
  EXPECT_GE(r.ticks, 19);
  lb.expect_all_stopped();
}

TEST(RobotsCli, BadInput) {
  Loopback lb("cli");
  auto run = [&](const std::string& args) {
    std::string cmd = ENTRAP_BIN;
    cmd.append(" robots ").append(args).append(" > ").append((lb.dir / "o").string()).append(" 2> ").append((lb.dir / "e").string());
    const int rc = std::system(cmd.c_str());
    return std::make_pair(WEXITSTATUS(rc), slurp(lb.dir / "e"));
  };
  std::string robots = "--robots ";
  robots.append((lb.dir / "robots.yaml").string()).append(" --out ").append((lb.dir / "never").string());
  auto [rc1, e1] = run("paper-two-targets " + robots);
  EXPECT_EQ(rc1, 2);
  EXPECT_TRUE(e1.find("agents.model: entrap robots drives differential robots") != std::string::npos) << e1;
  auto [rc2, e2] = run("epuck-arena --set targets.count=3 " + robots);
  EXPECT_EQ(rc2, 2);
  EXPECT_TRUE(e2.find("the scenario has 3 targets but the robots file tracks 2") != std::string::npos) << e2;
  auto [rc3, e3] = run("--robots " + (lb.dir / "missing.yaml").string());
  EXPECT_EQ(rc3, 2);
  EXPECT_TRUE(e3.find("missing.yaml: cannot open the robots file") != std::string::npos) << e3;
  EXPECT_FALSE(fs::exists(lb.dir / "never"));
  // A folder that is not an earlier robots log is never replaced.
  fs::create_directories(lb.dir / "keep");
  std::ofstream(lb.dir / "keep" / "notes.txt") << "mine\n";
  std::string keep = "--robots ";
  keep.append((lb.dir / "robots.yaml").string()).append(" --out ").append((lb.dir / "keep").string());
  auto [rc4, e4] = run(keep);
  EXPECT_NE(rc4, 0);
  EXPECT_TRUE(e4.find("is not an earlier `entrap robots` log") != std::string::npos) << e4;
  EXPECT_TRUE(fs::exists(lb.dir / "keep" / "notes.txt"));
}
