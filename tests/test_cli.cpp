// End-to-end tests of the entrap command: what a user sees and what it writes.
#include <gtest/gtest.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <sys/wait.h>
#include <nlohmann/json.hpp>
#include <sstream>
#include "helpers.hpp"

namespace fs = std::filesystem;

namespace {

using Result = entrap::test::CliResult;
using entrap::test::run_cli;

fs::path scratch(const std::string& name) { return entrap::test::scratch("entrap_cli_", name); }
std::string read(const fs::path& p) { return entrap::test::slurp(p); }

// A scenario file with `text`, and the folder a run of it would write.
struct BadCase {
  std::string name;
  std::string text;      // scenario file content ("" to use `args` alone)
  std::string args;      // extra arguments
  std::string expected;  // part of the one-line message
};

}  // namespace

TEST(Cli, ABadModelFileIsOneLineNamingItsFileLineAndKey) {
  // A learned decision's model file given as --overlay (issue 41): wrong
  // shape, non-finite weight, unknown factor; one line, exit 2, nothing
  // written, for run, compare and validate.
  const fs::path dir = scratch("model");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"controller:\n  agent:\n    decision:\n      model: mlp\n      mlp:\n        factors: [distance, count]\n        hidden: [2]\n"
       "        weights: [1, 2, 3]\n",
       "model.yaml:8:18: controller.agent.decision.mlp.weights: expected 9 weights for the layers 2 -> 2 -> 1"},
      {"controller:\n  agent:\n    decision:\n      model: mlp\n      mlp:\n        factors: [distance]\n        weights: [1, .inf]\n",
       "model.yaml:7:22: controller.agent.decision.mlp.weights[1]: must be a finite number"},
      {"controller:\n  agent:\n    decision:\n      model: mlp\n      mlp:\n        factors: [distance, speed]\n        weights: [1, 0, 0]\n",
       "model.yaml:6:29: controller.agent.decision.mlp.factors[1]: unknown value 'speed' (allowed: distance, count, deficit, priority, own)"},
  };
  for (const auto& [text, expected] : cases) {
    std::ofstream(dir / "model.yaml") << text;
    for (const std::string cmd : {"run paper-two-targets", "compare paper-two-targets --seeds 2", "validate paper-two-targets"}) {
      const fs::path out = dir / "out";
      const Result r = run_cli(cmd + " --overlay " + (dir / "model.yaml").string() + (cmd[0] == 'v' ? "" : " --out " + out.string()));
      EXPECT_EQ(r.status, 2) << cmd << ": " << r.output;
      EXPECT_NE(r.output.find(expected), std::string::npos) << cmd << ": " << r.output;
      EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << cmd << ": " << r.output;
      EXPECT_FALSE(fs::exists(out)) << cmd;
    }
  }
}

TEST(Cli, BadInputOneLineExitTwoNothingWritten) {
  const fs::path dir = scratch("bad");
  const std::vector<BadCase> cases = {
      {"missing", "", "run " + (dir / "nope.yaml").string(), "nope.yaml: no such file or built-in scenario"},
      {"syntax", "agents: [1, 2\n", "", "s.yaml:2:1: YAML syntax error"},
      {"unknown", "agents: {cuont: 3}\n", "", "s.yaml:1:10: agents.cuont: unknown key; did you mean 'count'?"},
      {"type", "agents: {count: twelve}\n", "", "s.yaml:1:17: agents.count: expected an integer"},
      {"negative_speed", "targets: {speed: -1.8}\n", "", "s.yaml:1:18: targets.speed: must be >= 0, got -1.8"},
      {"zero_agents", "agents: {count: 0}\n", "", "s.yaml:1:17: agents.count: must be an integer in [1, 100000000], got 0"},
      {"zero_arena", "arena: {width: 250, height: 0}\n", "", "s.yaml:1:29: arena.height: must be in (0, 1e+07], got 0"},
      {"non_finite", "agents: {a_max: .nan}\n", "", "s.yaml:1:17: agents.a_max: must be a finite number > 0, got .nan"},
      {"degenerate", "obstacles:\n  - polygon: [[10, 10], [20, 20], [30, 30]]\n", "",
       "s.yaml:2:14: obstacles[0].polygon: the polygon has zero area"},
      {"self_intersecting", "obstacles:\n  - polygon: [[10, 10], [20, 20], [20, 10], [10, 20]]\n", "",
       "obstacles[0].polygon: edges 0 and 2 intersect (self-intersecting polygon)"},
      {"obstacle_outside", "obstacles:\n  - circle: {center: [10, 10], radius: 20}\n", "",
       "s.yaml:2:13: obstacles[0].circle: the obstacle reaches outside the arena"},
      // Found after reading (placement), still at their line and column.
      {"target_outside", "targets: {positions: [[300, 20]]}\n", "", "s.yaml:1:23: targets.positions[0]: target must be in the arena"},
      {"too_many_agents", "agents: {count: 100, min_spacing: 10, region: {min: [0, 0], max: [50, 50]}}\n", "",
       "s.yaml:1:17: agents.count: 100 agents do not fit in the placement region"},
      {"overlapping_agents", "agents: {positions: [[10, 10], [10.5, 10]]}\n", "",
       "s.yaml:1:32: agents.positions[1]: agent overlaps an earlier agent (bodies of radius 0.5 m)"},
      // Inputs nobody thought of at first (issue 21).
      {"absurd_arena", "arena: {width: 1e308, height: 1e308}\n", "", "s.yaml:1:16: arena.width: must be in (0, 1e+07], got 1e308"},
      {"duplicate_key", "steps: 10\nsteps: 20\n", "", "s.yaml:2:1: steps: the key is given twice (first at line 1); give it once"},
      {"quoted_number", "agents: {count: \"12\"}\n", "",
       "s.yaml:1:17: agents.count: expected an integer in [1, 100000000], got the text '12' (a quoted value is text)"},
      {"nan_point", "obstacles: [{circle: {center: [.nan, 10], radius: 1}}]\n", "",
       "s.yaml:1:32: obstacles[0].circle.center: must be a finite number, got .nan"},
      {"binary", std::string("\xa2\xf3M\x83O\xac\x01\x02 plain words", 20), "",
       "s.yaml:1:1: expected a map of keys, got '\\xa2\\xf3M\\x83O\\xac\\x01\\x02 plain words'"},
      {"evade_block_without_evade", "targets: {evade: {perception_radius: 10}}\n", "",
       "s.yaml:1:18: targets.evade: is read only with motion: evade"},
      {"evade_radius", "targets: {motion: evade, evade: {perception_radius: 0}}\n", "",
       "targets.evade.perception_radius: must be > 0, got 0"},
      // Geodesic navigation (issue 16).
      {"navigation_value", "controller: {agent: {navigation: astar}}\n", "",
       "controller.agent.navigation: unknown value 'astar' (allowed: direct, geodesic)"},
      {"navigation_clearance_direct", "controller: {agent: {navigation: direct, navigation_clearance: 3}}\n", "",
       "controller.agent.navigation_clearance: applies to navigation: geodesic only"},
      {"navigation_clearance_negative", "controller: {agent: {navigation: geodesic, navigation_clearance: -1}}\n", "",
       "controller.agent.navigation_clearance: must be > 0, got -1"},
      {"navigation_clearance_zero", "controller: {agent: {navigation: geodesic, navigation_clearance: 0}}\n", "",
       "controller.agent.navigation_clearance: must be > 0, got 0"},
      // Presets, the braking form and queues (issue 35).
      {"preset_value", "preset: mine\n", "", "s.yaml:1:9: preset: unknown value 'mine' (allowed: entrap, paper)"},
      {"preset_type", "preset: [paper]\n", "", "s.yaml:1:9: preset:"},
      {"wall_form_value", "controller: {agent: {wall_form: brake}}\n", "",
       "controller.agent.wall_form: unknown value 'brake' (allowed: vasarhelyi, literal, braking)"},
      {"extent_value", "agents: {extent: square}\n", "", "agents.extent: unknown value 'square' (allowed: disc, point)"},
      {"allocation_value", "controller: {agent: {decision: {allocation: market}}}\n", "",
       "controller.agent.decision.allocation: unknown value 'market' (allowed: seq, share)"},
      {"share_rate_zero", "controller: {agent: {decision: {allocation: share, share_rate: 0}}}\n", "",
       "controller.agent.decision.share_rate: must be in (0, 1], got 0"},
      {"share_rate_seq", "controller: {agent: {decision: {allocation: seq, share_rate: 0.5}}}\n", "",
       "controller.agent.decision.share_rate: applies to allocation: share only"},
      {"share_hold_negative", "controller: {agent: {decision: {allocation: share, share_hold: -1}}}\n", "",
       "controller.agent.decision.share_hold: must be >= 0, got -1"},
      {"damping_negative", "controller: {agent: {decision: {damping: -0.5}}}\n", "",
       "controller.agent.decision.damping: must be >= 0, got -0.5"},
      {"mlp_shape", "controller: {agent: {decision: {model: mlp, mlp: {factors: [distance], weights: [1, 2, 3]}}}}\n", "",
       "controller.agent.decision.mlp.weights: expected 2 weights for the layers 1 -> 1"},
      {"mlp_factor", "controller: {agent: {decision: {model: mlp, mlp: {factors: [speed], weights: [1, 0]}}}}\n", "",
       "controller.agent.decision.mlp.factors[0]: unknown value 'speed'"},
      // A model file as written by experiments/train_mlp.sh, the weights on their own line.
      {"mlp_nan_line", "controller:\n  agent:\n    decision:\n      model: mlp\n      mlp:\n        factors: [distance]\n        weights: [1, .nan]\n",
       "", "s.yaml:7:22: controller.agent.decision.mlp.weights[1]: must be a finite number, got .nan"},
      {"queue_type", "controller: {agent: {queue: 2}}\n", "", "controller.agent.queue:"},
      {"r_wall_negative", "controller: {agent: {obstacle: {r_wall: -1}}}\n", "", "controller.agent.obstacle.r_wall: must be >= 0, got -1"},
      // Failures and local information (issue 20).
      {"failures_mode", "agents: {failures: {mode: explode, fraction: 0.1}}\n", "",
       "agents.failures.mode: unknown value 'explode' (allowed: stop, vanish)"},
      {"failures_fraction", "agents: {failures: {fraction: 1.5}}\n", "", "agents.failures.fraction: must be in [0, 1], got 1.5"},
      {"failures_probability", "agents: {failures: {probability: -0.1}}\n", "", "agents.failures.probability: must be in [0, 1], got -0.1"},
      {"failures_id_range", "agents: {count: 12, failures: {ids: [3, 12]}}\n", "",
       "agents.failures.ids[1]: must be an agent id in [0, 11], got 12"},
      {"failures_id_twice", "agents: {failures: {ids: [3, 3]}}\n", "", "agents.failures.ids[1]: lists agent 3 twice"},
      {"failures_id_fraction", "agents: {failures: {ids: [2.5]}}\n", "", "agents.failures.ids: must list whole agent ids, got 2.5"},
      {"failures_empty", "agents: {failures: {mode: stop}}\n", "", "agents.failures: fails no agent: give ids or fraction"},
      {"failures_at_step_alone", "agents: {failures: {probability: 0.01, at_step: 5}}\n", "",
       "agents.failures.at_step: applies to ids and fraction"},
      {"failures_at_step_negative", "agents: {failures: {fraction: 0.2, at_step: -5}}\n", "",
       "agents.failures.at_step: must be an integer in"},
      {"failures_unknown", "agents: {failures: {fraction: 0.2, when: 5}}\n", "", "agents.failures.when: unknown key"},
      {"failures_with_tracker", "agents: {failures: {fraction: 0.2}}\nsensing: {latency: 2}\n", "",
       "agents.failures: failures cannot be combined with the tracker model"},
      {"target_range_zero", "sensing: {target_range: 0}\n", "", "sensing.target_range: must be > 0, got 0"},
      {"comm_range_negative", "sensing: {comm_range: -3}\n", "", "sensing.comm_range: must be > 0, got -3"},
      {"hops_without_range", "sensing: {hops: 2}\n", "", "sensing.hops: is read only with sensing.target_range or sensing.comm_range"},
      {"hops_zero", "sensing: {comm_range: 20, hops: 0}\n", "", "sensing.hops: must be an integer in [1, 1000], got 0"},
      {"search_speed_negative", "sensing: {target_range: 20, search_speed: -1}\n", "", "sensing.search_speed: must be >= 0, got -1"},
      {"local_with_tracker", "sensing: {target_range: 20, loss: 0.1}\n", "",
       "local information (target_range, comm_range) cannot be combined with the tracker model"},
      {"bad_set", "", "run paper-two-targets --set agents.count=-3", "--set: agents.count: must be an integer in [1, 100000000], got -3"},
      {"bad_option", "", "run paper-two-targets --threads -1", "--threads"},
      {"unknown_builtin", "", "run paper-two-target", "did you mean 'paper-two-targets'?"},
  };
  for (const auto& c : cases) {
    const fs::path out = dir / ("out_" + c.name);
    std::string args = c.args;
    if (!c.text.empty()) {
      std::ofstream(dir / "s.yaml") << c.text;
      args = "run " + (dir / "s.yaml").string() + " " + c.args;
    }
    const Result r = run_cli(args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.name << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.name;
    // validate gives the same verdict.
    if (!c.text.empty()) {
      EXPECT_EQ(run_cli("validate " + (dir / "s.yaml").string()).status, 2) << c.name;
    }
  }
  // No temporary folders were left behind either.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);
}

TEST(Cli, RunWritesTraceAndRunJsonIdenticallyTwice) {
  const fs::path dir = scratch("run");
  const Result a = run_cli("run paper-two-targets --steps 200 --out " + (dir / "a").string());
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_NE(a.output.find("paper-two-targets, seed 1, 200 steps, 12 agents, 2 targets, controller agent"), std::string::npos);
  const Result b = run_cli("run paper-two-targets --steps 200 --threads 2 --out " + (dir / "b").string());
  ASSERT_EQ(b.status, 0) << b.output;
  const std::string trace = read(dir / "a" / "trace.csv");
  EXPECT_EQ(trace, read(dir / "b" / "trace.csv"));
  // run.json too, but for how each was executed (issue 40).
  nlohmann::json ja = entrap::test::read_json(dir / "a" / "run.json"), jb = entrap::test::read_json(dir / "b" / "run.json");
  EXPECT_EQ(ja["execution"]["threads"], 1);
  EXPECT_EQ(jb["execution"]["threads_requested"], 2);
  EXPECT_EQ(jb["execution"]["threads"], std::min(2, jb["execution"]["cores"]["usable"].get<int>()));
  EXPECT_GE(jb["execution"]["cores"]["usable"].get<int>(), 1);
  EXPECT_LE(jb["execution"]["cores"]["usable"].get<int>(), jb["execution"]["cores"]["affinity"].get<int>());
  EXPECT_GT(jb["execution"]["wait_spin_us"].get<double>(), 0.0);
  EXPECT_LE(jb["execution"]["one_thread_steps"].get<int>(), 200);
  ja.erase("execution");
  jb.erase("execution");
  EXPECT_EQ(ja, jb);
  // 201 steps (0..200) of 12 agents and 2 targets, plus the header.
  EXPECT_EQ(std::count(trace.begin(), trace.end(), '\n'), 1 + 201 * 14);
  // The snapshot of the last step is in the folder.
  EXPECT_EQ(read(dir / "a" / "snapshot.png").substr(1, 3), "PNG");
  EXPECT_NE(read(dir / "a" / "snapshot.svg").find("<svg"), std::string::npos);
  const Result multi = run_cli("render " + (dir / "a").string() + " --steps 0,14,200");
  EXPECT_EQ(multi.status, 0) << multi.output;
  EXPECT_TRUE(fs::exists(dir / "a" / "snapshots-0-14-200.png"));
  const Result beyond = run_cli("render " + (dir / "a").string() + " --steps 0,500");
  EXPECT_EQ(beyond.status, 2);
  EXPECT_NE(beyond.output.find("--steps: step 500 is not in the run (steps 0 to 200)"), std::string::npos) << beyond.output;
  EXPECT_EQ(run_cli("render " + (dir / "nothing-here").string()).status, 2);
  EXPECT_EQ(trace.substr(0, 30), "step,kind,id,x,y,vx,vy,target\n");
  const auto run = nlohmann::json::parse(read(dir / "a" / "run.json"));
  EXPECT_EQ(run["seed"], 1);
  EXPECT_EQ(run["steps"], 200);
  EXPECT_EQ(run["scenario"]["steps"], 200);
  EXPECT_EQ(run["scenario"]["preset"], "entrap");
  EXPECT_EQ(run["scenario"]["controller"]["agent"]["wall_form"], "braking");
  EXPECT_EQ(run["scenario"]["controller"]["agent"]["navigation"], "geodesic");
  // A second run into the same folder replaces the earlier run.
  EXPECT_EQ(run_cli("run paper-two-targets --steps 10 -q --out " + (dir / "a").string()).status, 0);
  EXPECT_EQ(nlohmann::json::parse(read(dir / "a" / "run.json"))["steps"], 10);
}

TEST(Cli, SetBeforeTheScenarioTakesOneValue) {
  const fs::path dir = scratch("setfirst");
  const Result r = run_cli("run --set agents.count=5 --set steps=3 scene1-obstacles --out " + (dir / "o").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("scene1-obstacles, seed 1, 3 steps, 5 agents"), std::string::npos) << r.output;
  const auto run = nlohmann::json::parse(read(dir / "o" / "run.json"));
  EXPECT_EQ(run["scenario"]["agents"]["count"], 5);
}

TEST(Cli, AgentAndGrnTracesHaveTheSameTargetRows) {
  const fs::path dir = scratch("targets");
  ASSERT_EQ(run_cli("run paper-two-targets --seed 4 -q --out " + (dir / "agent").string()).status, 0);
  ASSERT_EQ(
      run_cli("run paper-two-targets --seed 4 -q --set controller.name=grn --set agents.a_max=8 --out " + (dir / "grn").string()).status,
      0);
  auto target_rows = [&](const fs::path& p) {
    std::istringstream in(read(p / "trace.csv"));
    std::string rows, line;
    for (; std::getline(in, line);)
      if (line.find(",target,") != std::string::npos) rows += line + "\n";
    return rows;
  };
  const std::string a = target_rows(dir / "agent"), g = target_rows(dir / "grn");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 2 * 1001);
  EXPECT_EQ(a, g);
  // The agents' rows differ: the controllers do differ.
  EXPECT_NE(read(dir / "agent" / "trace.csv"), read(dir / "grn" / "trace.csv"));
}

TEST(Cli, CompareWritesRowsAggregatesAndTestsWhateverTheThreads) {
  const fs::path dir = scratch("compare");
  const std::string base = "compare paper-two-targets --seeds 3 --steps 200 --set grn:agents.a_max=8 -q";
  ASSERT_EQ(run_cli(base + " --threads 1 --out " + (dir / "one").string()).status, 0);
  ASSERT_EQ(run_cli(base + " --threads 2 --out " + (dir / "two").string()).status, 0);
  for (const char* f : {"runs.csv", "aggregate.csv", "tests.csv", "compare.json"}) {
    ASSERT_TRUE(fs::exists(dir / "one" / f)) << f;
    EXPECT_EQ(read(dir / "one" / f), read(dir / "two" / f)) << f;
  }
  const std::string runs = read(dir / "one" / "runs.csv");
  EXPECT_EQ(std::count(runs.begin(), runs.end(), '\n'), 1 + 2 * 3);
  EXPECT_EQ(runs.rfind("controller,seed,first_step_one_target_entrapped,", 0), 0u);
  EXPECT_NE(runs.find("\ngrn,3,"), std::string::npos);
  const auto summary = nlohmann::json::parse(read(dir / "one" / "compare.json"));
  EXPECT_EQ(summary["resolved"]["grn"]["agents"]["a_max"], 8.0);
  EXPECT_EQ(summary["resolved"]["agent"]["agents"]["a_max"], 1.0);
  EXPECT_TRUE(summary["tests"]["min_inter_agent_distance_m"]["agent vs grn"]["p"].is_number());
  // A second comparison replaces the first; a run folder is not replaced by one.
  EXPECT_EQ(run_cli("compare paper-two-targets --seeds 2 --steps 50 -q --out " + (dir / "one").string()).status, 0);
  const std::string again = read(dir / "one" / "runs.csv");
  EXPECT_EQ(std::count(again.begin(), again.end(), '\n'), 1 + 2 * 2);
  ASSERT_EQ(run_cli("run --steps 3 -q --out " + (dir / "arun").string()).status, 0);
  EXPECT_EQ(run_cli(base + " --out " + (dir / "arun").string()).status, 2);
  const Result bad = run_cli("compare --controllers agent,gnr --seeds 2 --out " + (dir / "bad").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("unknown controller 'gnr'; did you mean 'grn'?"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  const Result bad_set = run_cli("compare --seeds 2 --set grn:agents.a_max=-1 --out " + (dir / "bad2").string());
  EXPECT_EQ(bad_set.status, 2);
  EXPECT_NE(bad_set.output.find("--set: agents.a_max: must be > 0, got -1"), std::string::npos) << bad_set.output;
  EXPECT_FALSE(fs::exists(dir / "bad2"));
}

TEST(Report, FiguresAndReportFromACompareAndTwoRuns) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) GTEST_SKIP() << "python3-matplotlib not installed";
  const fs::path dir = scratch("report");
  ASSERT_EQ(run_cli("compare --seeds 3 --steps 150 -q --set grn:agents.a_max=8 --out " + (dir / "cmp").string()).status, 0);
  ASSERT_EQ(run_cli("run --steps 150 -q --out " + (dir / "a").string()).status, 0);
  ASSERT_EQ(run_cli("run --steps 150 -q --set controller.name=grn --set agents.a_max=8 --out " + (dir / "g").string()).status, 0);
  const std::string cmd = "/usr/bin/python3 " + std::string(ENTRAP_SOURCE_DIR) + "/experiments/report.py " + (dir / "cmp").string() + " " +
                          (dir / "a").string() + " " + (dir / "g").string() + " --out " + (dir / "rep").string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const char* f : {"fig4_agents_per_target.png", "fig5_sector_occupancy.png", "fig6_7_time_distance.png", "fig8_min_distance.png",
                        "fig9_10_velocity_correlation.png"}) {
    const std::string png = read(dir / "rep" / f);
    ASSERT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
  }
  const std::string md = read(dir / "rep" / "report.md");
  EXPECT_NE(md.find("| mean_grouping_imbalance | "), std::string::npos);
  EXPECT_NE(md.find("![Minimum inter-agent distance"), std::string::npos);
}

TEST(Cli, InterruptedCommandsLeaveNothing) {
  // A run stopped by SIGTERM exits 130 and leaves no output folder and no
  // temporary folder; a comparison stopped by SIGHUP exits 130 and leaves
  // only its journal of finished runs (for --resume, test_user_files.cpp).
  const fs::path dir = scratch("interrupt");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run open-arena --steps 1000000 --set agents.count=100 -q", "TERM"},
      {"compare --seeds 5000 -q", "HUP"},
  };
  for (const auto& [args, signal] : cases) {
    const fs::path out = dir / ("out_" + signal);
    const std::string cmd = std::string(ENTRAP_BIN) + " " + args + " --out " + out.string() +
                            " > /dev/null 2>&1 & pid=$!; sleep 1; kill -" + signal + " $pid; wait $pid; exit $?";
    const int st = std::system(("bash -c '" + cmd + "'").c_str());
    EXPECT_EQ(WEXITSTATUS(st), 130) << args;
    if (signal == "HUP") {
      ASSERT_TRUE(fs::exists(out / "compare.journal")) << args;
      EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1) << args;
    } else {
      EXPECT_FALSE(fs::exists(out)) << args;
    }
  }
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Cli, AnimationThroughFfmpeg) {
  if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg not installed";
  const fs::path dir = scratch("video");
  ASSERT_EQ(run_cli("run --steps 30 -q --out " + (dir / "r").string()).status, 0);
  Result r = run_cli("render " + (dir / "r").string() + " --video " + (dir / "a.mp4").string() + " --width 300");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(31 frames at 20 per second)"), std::string::npos) << r.output;
  EXPECT_EQ(read(dir / "a.mp4").substr(4, 4), "ftyp");
  r = run_cli("render " + (dir / "r").string() + " --video " + (dir / "a.gif").string() + " --width 200 --every 3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read(dir / "a.gif").substr(0, 6), "GIF89a");
  r = run_cli("render " + (dir / "r").string() + " --video " + (dir / "a.avi").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--video: the file must end in .mp4 or .gif"), std::string::npos) << r.output;
  // No frame folders or temporary files are left.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
}

TEST(Cli, RefusesToOverwriteAFolderThatIsNotARun) {
  const fs::path dir = scratch("keep");
  std::ofstream(dir / "notes.txt") << "mine";
  const Result r = run_cli("run paper-two-targets --steps 5 --out " + dir.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("is not an entrap output folder (no run.json)"), std::string::npos) << r.output;
  EXPECT_EQ(read(dir / "notes.txt"), "mine");
}

TEST(Cli, ValidateListVersionHelp) {
  Result r = run_cli("validate scene1-obstacles");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("builtin:scene1-obstacles: valid (12 agents, 1 targets, 7 obstacles"), std::string::npos) << r.output;
  r = run_cli("validate " + std::string(ENTRAP_SOURCE_DIR) + "/scenarios/open-arena.yaml");
  EXPECT_EQ(r.status, 0) << r.output;
  r = run_cli("list");
  EXPECT_EQ(r.status, 0);
  for (const char* n : {"paper-two-targets", "scene1-obstacles", "scene2-passages", "open-arena", "agent"})
    EXPECT_NE(r.output.find(n), std::string::npos) << n;
  r = run_cli("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.output.rfind("entrap ", 0), 0u);
  r = run_cli("run --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("--seed"), std::string::npos);
  r = run_cli("");
  EXPECT_EQ(r.status, 2);
}

TEST(Cli, NonFiniteControllerAnswersAreNeverSilent) {
  // A repulsion gain of 1e308 overflows every command: the run finishes and
  // writes its folder, says so on stderr, and exits with status 3.
  const fs::path dir = scratch("nonfinite");
  const Result r = run_cli("run --steps 20 --no-render --set controller.agent.p_arep=1e308 --out " + (dir / "run").string());
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("entrap: warning: 240 controller answers were not finite numbers and were replaced by zero"), std::string::npos)
      << r.output;
  EXPECT_EQ(entrap::test::read_json(dir / "run" / "run.json")["numeric_warnings"], 240);
}

TEST(Cli, CorruptedRunFoldersGetOneLineFromRenderAndReport) {
  const fs::path dir = scratch("corrupt");
  ASSERT_EQ(run_cli("run paper-two-targets --steps 5 --no-render -q --out " + (dir / "good").string()).status, 0);
  ASSERT_EQ(run_cli("run paper-two-targets --steps 5 --seed 2 --no-render -q --out " + (dir / "seed2").string()).status, 0);
  ASSERT_EQ(run_cli("compare --seeds 2 --steps 5 --no-replay -q --out " + (dir / "cmp").string()).status, 0);
  const std::string trace = read(dir / "good" / "trace.csv");
  const std::string run_json = read(dir / "good" / "run.json");
  struct Case {
    std::string name, file, content, render_says, report_says;
  };
  // Each case: a copy of the good folder with one file replaced.
  const size_t two_steps = [&] {
    size_t at = 0;
    for (int line = 0; line < 1 + 2 * 14; ++line) at = trace.find('\n', at) + 1;
    return at;
  }();
  nlohmann::json no_agents = nlohmann::json::parse(run_json);
  no_agents["scenario"].erase("agents");
  const std::vector<Case> cases = {
      {"cut_line", "trace.csv", trace.substr(0, trace.size() / 2), "trace.csv:", "trace.csv:"},
      {"cut_steps", "trace.csv", trace.substr(0, two_steps), "ends at step 1 but run.json says the run had 5",
       "ends at step 1 but run.json says the run had 5"},
      {"missing_key", "run.json", no_agents.dump(), "scenario.agents is missing", "missing key 'agents'"},
      {"cut_json", "run.json", run_json.substr(0, 100), "run.json: not valid JSON", "run.json: not valid JSON"},
      {"other_seed", "trace.csv", read(dir / "seed2" / "trace.csv"), "step 0 is not the placement of run.json's scenario and seed", ""},
      {"garbage", "trace.csv", std::string("\x01\x02\xff garbage\n", 12), "not an entrap trace", "not an entrap trace"},
  };
  for (const auto& c : cases) {
    const fs::path d = dir / c.name;
    fs::copy(dir / "good", d, fs::copy_options::recursive);
    std::ofstream(d / c.file, std::ios::binary | std::ios::trunc) << c.content;
    entrap::test::expect_bad_input(run_cli("render " + d.string() + " --name pic"), c.render_says, c.name);
    EXPECT_FALSE(fs::exists(d / "pic.png")) << c.name;
    if (c.report_says.empty() || std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) continue;
    const Result rep = entrap::test::shell("/usr/bin/python3 " + std::string(ENTRAP_SOURCE_DIR) + "/experiments/report.py " +
                                           (dir / "cmp").string() + " " + d.string() + " --out " + (d / "rep").string());
    entrap::test::expect_bad_input(rep, c.report_says, c.name);
  }
}

TEST(Cli, IndicatorsEveryKSteps) {
  // --indicators-every 1 is the default; K > 1 sees step 0, every K-th and
  // the last, says so in metrics.json, and keeps the run's length.
  const fs::path dir = scratch("every");
  ASSERT_EQ(run_cli("run paper-two-targets --steps 100 --no-render --out " + (dir / "a").string()).status, 0);
  ASSERT_EQ(run_cli("run paper-two-targets --steps 100 --no-render --indicators-every 1 --out " + (dir / "b").string()).status, 0);
  EXPECT_EQ(read(dir / "a" / "metrics.json"), read(dir / "b" / "metrics.json"));
  ASSERT_EQ(run_cli("run paper-two-targets --steps 100 --no-render --indicators-every 7 --out " + (dir / "c").string()).status, 0);
  const std::string csv = read(dir / "c" / "metrics.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 1 + 14 + 1);  // header, step 0, 7..98, 100
  const auto m = nlohmann::json::parse(read(dir / "c" / "metrics.json"));
  EXPECT_EQ(m["steps"], 100);
  EXPECT_EQ(m["params"]["every"], 7);
  EXPECT_EQ(read(dir / "a" / "trace.csv"), read(dir / "c" / "trace.csv")) << "the run itself does not change";
  const Result bad = run_cli("run paper-two-targets --indicators-every 0 --out " + (dir / "d").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "d"));
}

TEST(Cli, ThreadsFollowTheCoresTheProcessMayUse) {
  // Issue 40: --threads 0 and the cap count the affinity mask (here one
  // core, by taskset), and run.json says what was found and used.
  if (std::system("command -v taskset > /dev/null 2>&1") != 0) GTEST_SKIP() << "taskset not installed";
  const fs::path dir = scratch("cores");
  const Result r =
      entrap::test::shell("taskset -c 0 " + std::string(ENTRAP_BIN) + " run --steps 30 -q --threads 2 --out " + (dir / "a").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning: --threads 2 is more than the 1 core this process may use"), std::string::npos) << r.output;
  const nlohmann::json e = entrap::test::read_json(dir / "a" / "run.json")["execution"];
  EXPECT_EQ(e["cores"]["affinity"], 1);
  EXPECT_EQ(e["cores"]["usable"], 1);
  EXPECT_EQ(e["threads_requested"], 2);
  EXPECT_EQ(e["threads"], 1);
  EXPECT_EQ(e["adaptive_team"], false);  // (one thread: nothing to choose)
  const Result all =
      entrap::test::shell("taskset -c 0 " + std::string(ENTRAP_BIN) + " run --steps 30 -q --threads 0 --out " + (dir / "b").string());
  ASSERT_EQ(all.status, 0) << all.output;
  EXPECT_EQ(all.output.find("warning"), std::string::npos) << all.output;
  EXPECT_EQ(entrap::test::read_json(dir / "b" / "run.json")["execution"]["threads"], 1);
  EXPECT_EQ(read(dir / "a" / "trace.csv"), read(dir / "b" / "trace.csv"));
}

// The options compare, sweep and tune share are declared once
// (app/options.hpp): the same option gives the same check and the same line
// in each, and robots and validate take the scene options too.
TEST(Cli, SharedOptionsBehaveAlikeInEveryCommand) {
  for (const char* cmd : {"compare", "sweep --vary agents.count=6,12",
                          "tune --param controller.agent.v_f=0.5:2 --minimize 'mean(first_step_all_targets_entrapped_at_once)'"}) {
    const Result r = run_cli(std::string(cmd) + " --seeds 0");
    EXPECT_EQ(r.status, 2) << cmd;
    EXPECT_NE(r.output.find("--seeds: '0' is out of range: it must be a whole number from 1 to 100000000"), std::string::npos)
        << cmd << ": " << r.output;
    const Result s = run_cli(std::string(cmd) + " --steps 2.5");
    EXPECT_EQ(s.status, 2) << cmd;
    EXPECT_NE(s.output.find("--steps"), std::string::npos) << cmd << ": " << s.output;
    const Result h = run_cli(std::string(cmd) + " --help");
    for (const char* opt : {"--overlay", "--set", "--seeds", "--first-seed", "--steps", "--threads", "--out", "--resume", "--quiet"})
      EXPECT_NE(h.output.find(opt), std::string::npos) << cmd << " lacks " << opt;
  }
  // A missing overlay is one line in validate and robots alike.
  for (const char* cmd : {"validate paper-two-targets", "robots --robots /nonexistent/robots.yaml"}) {
    const Result r = run_cli(std::string(cmd) + " --overlay /nonexistent/over.yaml");
    EXPECT_EQ(r.status, 2) << cmd;
    EXPECT_NE(r.output.find("/nonexistent/over.yaml"), std::string::npos) << cmd << ": " << r.output;
  }
  // validate has no default scenario.
  const Result v = run_cli("validate");
  EXPECT_EQ(v.status, 2);
  EXPECT_NE(v.output.find("scenario is required"), std::string::npos) << v.output;
}

// --set, --vary and --param read key.path=value with one parser.
TEST(Cli, KeyPathsAreReadAlikeBySetVaryAndParam) {
  const struct {
    std::string cmd, expected;
  } cases[] = {
      {"run --set agents..count=3", "--set agents..count: agents..count: empty key in the path"},
      {"sweep --vary agents..count=3,4", "--vary agents..count: agents..count: empty key in the path"},
      {"tune --param controller..v_f=0.5:2 --minimize 'mean(first_step_all_targets_entrapped_at_once)'",
       "--param controller..v_f: controller..v_f: empty key in the path"},
      {"run --set agents.=3", "--set agents.: agents.: empty key in the path"},
      {"sweep --vary =1,2", "--vary =1,2: expected key.path=V1,V2,... (for example agents.count=6,12,24)"},
  };
  for (const auto& c : cases) {
    const Result r = run_cli(c.cmd);
    EXPECT_EQ(r.status, 2) << c.cmd;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.cmd << ": " << r.output;
  }
}

// controller.name: python is known to every build: with Python it asks for
// the module, without it says the build has none; one line, exit 2.
TEST(Cli, PythonControllerNamedInAScenario) {
  const Result r = run_cli("validate paper-two-targets --set controller.name=python");
  EXPECT_EQ(r.status, 2) << r.output;
  const bool asks = r.output.find("controller.python.module: name the Python module") != std::string::npos;
  const bool none = r.output.find("this entrap was built without Python") != std::string::npos;
  EXPECT_TRUE(asks || none) << r.output;
}
