// End-to-end tests of `entrap tune` and of --overlay: what a user runs and
// what it writes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include "helpers.hpp"

namespace fs = std::filesystem;

namespace {

using Result = entrap::test::CliResult;
using entrap::test::run_cli;

fs::path scratch(const std::string& name) { return entrap::test::scratch("entrap_tune_", name); }
std::string read(const fs::path& p) { return entrap::test::slurp(p); }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

// A small tuning of the AGENT's v_f on a short paper run: the mean sector
// occupancy rises with v_f over [0.1, 2] (a sweep at 0.1, 0.2, 0.4, 0.8,
// 1.1, 1.4, 1.7, 2.0 with `entrap compare --seeds 2 --steps 300`: 0.632,
// 0.629, 0.635, 0.638, 0.656, 0.662, 0.680, 0.682): the better region is
// v_f above 1, noisy within it.
std::string small_tune(int seeds = 2, int budget = 48) {
  return "tune paper-two-targets --controller agent --param controller.agent.v_f=0.1:2 --maximize 'mean(mean_sector_occupancy)' "
         "--constraint 'mean(min_inter_agent_distance_m) >= 1' --steps 300 --holdout 4 -q --seeds " +
         std::to_string(seeds) + " --budget " + std::to_string(budget);
}

// A tuning folder as an interrupted run leaves it: `from` copied to `to`
// with the header and the first `evaluations` rows of evaluations.csv, the
// header and the first `runs` rows of runs.csv, and no result files.
void cut_tuning(const fs::path& from, const fs::path& to, size_t evaluations, size_t runs) {
  fs::copy(from, to);
  const auto ev = lines(read(to / "evaluations.csv"));
  const auto rows = lines(read(to / "runs.csv"));
  std::ofstream e(to / "evaluations.csv", std::ios::binary | std::ios::trunc);
  for (size_t i = 0; i <= evaluations; ++i) e << ev[i] << '\n';
  std::ofstream r(to / "runs.csv", std::ios::binary | std::ios::trunc);
  for (size_t i = 0; i <= runs; ++i) r << rows[i] << '\n';
  for (const char* f : {"best.yaml", "holdout.csv", "holdout-runs.csv", "result.json"}) fs::remove(to / f);
}

}  // namespace

TEST(Tune, FindsTheKnownBetterRegionAndItsOverlayRuns) {
  const fs::path dir = scratch("small");
  const Result r = run_cli(small_tune() + " --out " + (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto result = nlohmann::json::parse(read(dir / "t" / "result.json"));
  EXPECT_EQ(result["evaluations"], 48);
  const double v_f = result["best"]["parameters"]["controller.agent.v_f"];
  EXPECT_GT(v_f, 1.0) << "the occupancy is higher above v_f = 1";
  const double best = result["best"]["objectives"]["mean(mean_sector_occupancy)"];
  EXPECT_GT(best, 0.66);
  // evaluations.csv: a header and one row per evaluation; runs.csv: one row per run.
  EXPECT_EQ(lines(read(dir / "t" / "evaluations.csv")).size(), 49u);
  EXPECT_EQ(lines(read(dir / "t" / "runs.csv")).size(), 1u + 48 * 2);
  EXPECT_EQ(lines(read(dir / "t" / "holdout.csv")).size(), 3u);
  EXPECT_TRUE(result["holdout"].contains("best"));
  EXPECT_EQ(result["holdout_seeds"][0], 1001);
  // best.yaml is an overlay: a run with it uses the tuned value.
  const Result run = run_cli("run paper-two-targets --steps 5 --no-trace -q --overlay " + (dir / "t" / "best.yaml").string() + " --out " +
                             (dir / "run").string());
  ASSERT_EQ(run.status, 0) << run.output;
  const auto run_json = nlohmann::json::parse(read(dir / "run" / "run.json"));
  EXPECT_DOUBLE_EQ(run_json["scenario"]["controller"]["agent"]["v_f"].get<double>(), v_f);
  // --set still wins over the overlay.
  const Result over =
      run_cli("validate paper-two-targets --overlay " + (dir / "t" / "best.yaml").string() + " --set controller.agent.v_f=-1");
  EXPECT_EQ(over.status, 2);
  EXPECT_NE(over.output.find("--set: controller.agent.v_f: must be >= 0"), std::string::npos) << over.output;
}

TEST(Tune, SameSeedSameBytesAtOneAndTwoThreads) {
  const fs::path dir = scratch("threads");
  const std::string args =
      "tune paper-two-targets --controller grn --set agents.a_max=8 --param controller.grn.dynamics.d_obs=2:20 "
      "--param agents.count=8:16:int --minimize 'median(first_step_one_target_entrapped)' --maximize 'p25(mean_sector_occupancy)' "
      "--seeds 3 --steps 120 --budget 40 --population 8 --holdout 2 -q";
  ASSERT_EQ(run_cli(args + " --threads 1 --out " + (dir / "one").string()).status, 0);
  ASSERT_EQ(run_cli(args + " --threads 2 --out " + (dir / "two").string()).status, 0);
  for (const char* f : {"evaluations.csv", "runs.csv", "pareto.csv", "best.yaml", "holdout.csv", "result.json"})
    EXPECT_EQ(read(dir / "one" / f), read(dir / "two" / f)) << f;
  // Integer parameters are written as integers; the front is non-empty.
  EXPECT_GT(lines(read(dir / "one" / "pareto.csv")).size(), 1u);
  EXPECT_NE(read(dir / "one" / "best.yaml").find("  count: "), std::string::npos);
}

TEST(Tune, ReportDrawsConvergenceAndFronts) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) GTEST_SKIP() << "python3-matplotlib not installed";
  const fs::path dir = scratch("report");
  const std::string args =
      "tune paper-two-targets --param controller.agent.v_f=0.2:2 --minimize 'mean(first_step_one_target_entrapped)' "
      "--maximize 'mean(mean_sector_occupancy)' --seeds 2 --steps 100 --budget 32 --population 8 --holdout 2 -q --out ";
  ASSERT_EQ(run_cli(args + (dir / "a").string()).status, 0);
  ASSERT_EQ(run_cli(args + (dir / "b").string() + " --seed 7").status, 0);
  const std::string cmd = "/usr/bin/python3 " + std::string(ENTRAP_SOURCE_DIR) + "/experiments/report.py " + (dir / "a").string() + " " +
                          (dir / "b").string() + " --out " + (dir / "rep").string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const char* f : {"tune_convergence.png", "tune_front.png"}) {
    const std::string png = read(dir / "rep" / f);
    ASSERT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(1, 3), "PNG") << f;
  }
  const std::string md = read(dir / "rep" / "report.md");
  EXPECT_NE(md.find("| controller.agent.v_f | "), std::string::npos) << md;
  EXPECT_NE(md.find("held-out seeds 1001 to 1002"), std::string::npos) << md;
}

TEST(Tune, ResumeAfterAKillGivesTheUninterruptedResult) {
  const fs::path dir = scratch("resume");
  const std::string args = small_tune(6, 160);
  ASSERT_EQ(run_cli(args + " --out " + (dir / "whole").string()).status, 0);
  const std::vector<std::string> files = {"evaluations.csv",  "runs.csv",    "best.yaml", "holdout.csv",
                                          "holdout-runs.csv", "result.json", "tune.json"};

  // A kill in the middle of writing: the evaluation being written is cut
  // (its runs partly written, its row missing or cut).
  fs::copy(dir / "whole", dir / "cut");
  {
    const auto ev = lines(read(dir / "cut" / "evaluations.csv"));
    const auto runs = lines(read(dir / "cut" / "runs.csv"));
    std::ofstream e(dir / "cut" / "evaluations.csv", std::ios::binary | std::ios::trunc);
    for (size_t i = 0; i <= 70; ++i) e << ev[i] << '\n';
    e << ev[71].substr(0, 7);
    std::ofstream r(dir / "cut" / "runs.csv", std::ios::binary | std::ios::trunc);
    for (size_t i = 0; i <= 70 * 6 + 3; ++i) r << runs[i] << '\n';
    r << runs[70 * 6 + 4].substr(0, 5);
    for (const char* f : {"best.yaml", "holdout.csv", "holdout-runs.csv", "result.json"}) fs::remove(dir / "cut" / f);
  }
  const Result resumed = run_cli("tune --resume " + (dir / "cut").string() + " -q");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  for (const auto& f : files) EXPECT_EQ(read(dir / "whole" / f), read(dir / "cut" / f)) << f;

  // A real interruption (SIGTERM) once some evaluations are written: exit
  // 130, a resumable folder, and the same result after --resume.
  const fs::path out = dir / "term";
  const std::string cmd = std::string(ENTRAP_BIN) + " " + args + " --out " + out.string() + " > /dev/null 2>&1 & pid=$!; " +
                          "while [ $(cat " + (out / "evaluations.csv").string() +
                          " 2>/dev/null | wc -l) -lt 20 ]; do sleep 0.01; done; kill -TERM $pid; wait $pid; exit $?";
  std::ofstream(dir / "kill.sh") << cmd << "\n";
  const int st = std::system(("bash " + (dir / "kill.sh").string()).c_str());
  const int code = WEXITSTATUS(st);
  EXPECT_TRUE(code == 130 || code == 0) << code;
  if (code == 130) EXPECT_FALSE(fs::exists(out / "result.json"));
  ASSERT_EQ(run_cli("tune --resume " + out.string() + " -q").status, 0);
  for (const auto& f : files) EXPECT_EQ(read(dir / "whole" / f), read(out / f)) << f;

  // A longer budget on resume continues from where the tuning stood.
  const Result longer = run_cli("tune --resume " + out.string() + " --budget 176 -q");
  ASSERT_EQ(longer.status, 0) << longer.output;
  EXPECT_EQ(lines(read(out / "evaluations.csv")).size(), 177u);
  const auto ev_whole = lines(read(dir / "whole" / "evaluations.csv"));
  const auto ev_longer = lines(read(out / "evaluations.csv"));
  EXPECT_TRUE(std::equal(ev_whole.begin(), ev_whole.end(), ev_longer.begin()));
}

TEST(Tune, BadArgumentsOneLineExitTwoNothingWritten) {
  const fs::path dir = scratch("bad");
  const std::string ok = "--param controller.agent.v_f=0.5:2 --minimize 'mean(first_step_one_target_entrapped)'";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--param controller.agent.nope=1:2 --minimize 'mean(mean_sector_occupancy)'", "--param controller.agent.nope: unknown key"},
      {"--param nope.v_f=1:2 --minimize 'mean(mean_sector_occupancy)'", "--param nope.v_f: unknown key"},
      {"--param controller.agent.v_f=2:1 --minimize 'mean(mean_sector_occupancy)'", "the bounds are reversed or equal"},
      {"--param controller.agent.v_f=1:1 --minimize 'mean(mean_sector_occupancy)'", "the bounds are reversed or equal"},
      {"--param controller.agent.v_f=-1:2 --minimize 'mean(mean_sector_occupancy)'", "--param controller.agent.v_f: must be >= 0, got -1"},
      {"--param controller.agent.v_f=0:2:log --minimize 'mean(mean_sector_occupancy)'", "a log scale needs a lower bound above zero"},
      {"--param controller.agent.v_f=0.5:2:cubic --minimize 'mean(mean_sector_occupancy)'", "unknown flag 'cubic'"},
      {"--param controller.agent.v_f --minimize 'mean(mean_sector_occupancy)'", "expected key.path=LO:HI"},
      {"--param controller.agent.v_f=a:2 --minimize 'mean(mean_sector_occupancy)'", "the lower bound 'a' is not a finite number"},
      {"--param obstacles.0.radius=1:2 --minimize 'mean(mean_sector_occupancy)'", "'0' is a list index"},
      {"--param controller.agent.v_f=0.5:2 --minimize 'mean(mean_sector_occupanc)'",
       "unknown indicator 'mean_sector_occupanc'; did you mean 'mean_sector_occupancy'?"},
      {"--param controller.agent.v_f=0.5:2 --minimize 'avg(mean_sector_occupancy)'", "unknown statistic 'avg'"},
      {"--param controller.agent.v_f=0.5:2 --minimize 'mean mean_sector_occupancy'", "expected STAT(indicator)"},
      {"--param controller.agent.v_f=0.5:2 --minimize 'p120(mean_sector_occupancy)'", "a quantile is p0 to p100"},
      {"--param controller.agent.v_f=0.5:2", "give at least one objective"},
      {"--minimize 'mean(mean_sector_occupancy)'", "give at least one --param"},
      {ok + " --constraint 'mean(min_inter_agent_distance_m) = 2'", "expected 'STAT(indicator) >= BOUND'"},
      {ok + " --constraint 'mean(min_inter_agent_distance_m) >= two'", "the bound after the comparison is not a finite number"},
      {ok + " --constraint 'mean(min_distance) >= 2'", "--constraint mean(min_distance): unknown indicator"},
      {"--param controller.agent.v_f=0.5:2 --minimize 'mean(mean_distance_to_entrap_all_m)'",
       "--never mean_distance_to_entrap_all_m=VALUE"},
      {ok + " --never nope=3", "--never nope: unknown indicator"},
      {ok + " --never first_step_one_target_entrapped", "expected indicator=VALUE"},
      {ok + " --param controller.agent.v_f=1:2", "the key is tuned twice"},
      {ok + " --controller agnet", "unknown controller 'agnet'; did you mean 'agent'?"},
      {ok + " --algorithm cma", "unknown algorithm"},
      {ok + " --algorithm nsga2", "needs two or more objectives"},
      {ok + " --maximize 'mean(mean_sector_occupancy)' --algorithm cmaes", "with two or more use nsga2 or moead"},
      {ok + " --maximize 'mean(mean_sector_occupancy)' --population 10", "nsga2 needs a multiple of 4"},
      {ok + " --budget 5", "--budget: must be at least the population (16)"},
      {ok + " --population 4", "cmaes needs at least 5"},
      {ok + " --population 3 --algorithm xnes", "xnes needs at least 4"},
      {ok + " --seeds 20 --holdout-first-seed 10", "overlap the tuning seeds 1 to 20"},
      {ok + " --set agents.count=-2", "--set: agents.count"},
      {ok + " --overlay " + (dir / "missing.yaml").string(), "missing.yaml: cannot read the overlay file"},
      {ok + " --budget 0", "--budget"},
      {"nope.yaml " + ok, "nope.yaml: no such file or built-in scenario"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = dir / "out";
    entrap::test::expect_bad_input(run_cli("tune " + args + " --out " + out.string()), expected, args);
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const Result none = run_cli("tune --resume " + (dir / "nothing").string());
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.output.find("not a tuning folder (no tune.json)"), std::string::npos) << none.output;
  // --resume keeps the tuning's own settings.
  ASSERT_EQ(run_cli("tune " + ok + " --seeds 2 --steps 50 --budget 16 --holdout 0 -q --out " + (dir / "done").string()).status, 0);
  const Result changed = run_cli("tune --resume " + (dir / "done").string() + " --seeds 3");
  EXPECT_EQ(changed.status, 2);
  EXPECT_NE(changed.output.find("--seeds cannot be changed"), std::string::npos) << changed.output;
  // A folder that holds something is not overwritten.
  const Result again = run_cli("tune " + ok + " --seeds 2 --steps 50 --budget 16 -q --out " + (dir / "done").string());
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.output.find("exists and is not empty; `entrap tune --resume"), std::string::npos) << again.output;
}

TEST(Overlay, MergedOverTheScenarioAndItsErrorsNameIt) {
  const fs::path dir = scratch("overlay");
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return (dir / name).string();
  };
  const std::string good = write("good.yaml", "agents:\n  count: 7\ncontroller:\n  agent:\n    v_f: 1.5\n");
  const std::string bad = write("bad.yaml", "agents:\n  count: 7\n  a_max: -2\n");
  const std::string not_map = write("list.yaml", "- 1\n- 2\n");
  const std::string later = write("later.yaml", "agents: {count: 9}\n");
  Result r = run_cli("validate paper-two-targets --overlay " + good);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(7 agents"), std::string::npos) << r.output;
  // Later overlays win over earlier ones, --set over both.
  r = run_cli("validate paper-two-targets --overlay " + good + " --overlay " + later);
  EXPECT_NE(r.output.find("(9 agents"), std::string::npos) << r.output;
  r = run_cli("validate paper-two-targets --overlay " + good + " --set agents.count=5");
  EXPECT_NE(r.output.find("(5 agents"), std::string::npos) << r.output;
  // An error in an overlay names the overlay, at its line and column.
  r = run_cli("validate paper-two-targets --overlay " + bad);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("bad.yaml:3:10: agents.a_max: must be"), std::string::npos) << r.output;
  r = run_cli("validate paper-two-targets --overlay " + not_map);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("list.yaml:1:1: an overlay must be a map of scenario keys"), std::string::npos) << r.output;
  // The overlays kept in the repository still load.
  for (const char* f : {"agent-tuned-paper.yaml", "grn-tuned-paper.yaml"}) {
    const Result v = run_cli("validate paper-two-targets --overlay " + std::string(ENTRAP_SOURCE_DIR) + "/scenarios/overlays/" + f);
    EXPECT_EQ(v.status, 0) << f << "\n" << v.output;
  }
  // compare takes it too.
  r = run_cli("compare --seeds 2 --steps 20 --no-replay -q --overlay " + good + " --out " + (dir / "cmp").string());
  EXPECT_EQ(r.status, 0) << r.output;
  const auto cmp = nlohmann::json::parse(read(dir / "cmp" / "compare.json"));
  EXPECT_EQ(cmp["resolved"]["agent"]["agents"]["count"], 7);
}

// entrap tune over several scenarios: runs.csv says which scenario each
// run is of, result.json names them, --resume keeps them.
TEST(Tune, AcrossScenariosNamesEachRunsScenario) {
  const fs::path dir = entrap::test::scratch("entrap-tune-", "across");
  const std::string common =
      " tune paper-two-targets --scene open-arena --across worst --param controller.agent.v_f=0.5:2 --minimize "
      "'mean(mean_grouping_imbalance)' --seeds 2 --steps 60 --budget 16 --holdout 2 -q --out " +
      (dir / "t").string();
  const entrap::test::CliResult r = entrap::test::shell(std::string(ENTRAP_BIN) + common);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream runs(dir / "t" / "runs.csv");
  std::string header, first;
  std::getline(runs, header);
  std::getline(runs, first);
  EXPECT_EQ(header.rfind("evaluation,scene,seed,", 0), 0u) << header;
  EXPECT_EQ(first.rfind("0,0,1,", 0), 0u) << first;
  const entrap::Json j = entrap::test::read_json(dir / "t" / "result.json");
  EXPECT_EQ(j["scenarios"], entrap::Json::array({"paper-two-targets", "open-arena"}));
  EXPECT_EQ(j["across"], "worst");
  const entrap::test::CliResult again =
      entrap::test::shell(std::string(ENTRAP_BIN) + " tune --resume " + (dir / "t").string() + " --scene open-arena");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.output.find("--scene cannot be changed"), std::string::npos) << again.output;
}

// A tune across scenes (the allocation defaults' kind: several scenarios,
// the share rule's keys) is tested like the single-scene one: the same
// bytes at 1 and 2 threads, and the same result after an interrupted run
// is resumed (under MPI: tests/test_sweep.cpp).
TEST(Tune, AcrossScenesSameBytesAtAnyThreadCountAndAfterResume) {
  const fs::path dir = entrap::test::scratch("entrap-tune-", "across-bytes");
  const std::string still = std::string(ENTRAP_SOURCE_DIR) + "/scenarios/allocation/paper-still.yaml";
  const std::string args = " tune paper-two-targets --scene " + still +
                           " --across mean --param controller.agent.decision.share_rate=0.05:1 "
                           "--param controller.agent.decision.share_hold=0:6 --maximize 'mean(fraction_of_steps_all_targets_entrapped)' "
                           "--seeds 3 --steps 150 --budget 32 --population 8 --holdout 2 -q --out ";
  const std::vector<std::string> files = {"evaluations.csv", "runs.csv", "best.yaml", "holdout.csv", "holdout-runs.csv", "result.json"};
  for (const char* t : {"1", "2"}) {
    const entrap::test::CliResult r = entrap::test::shell(std::string(ENTRAP_BIN) + args + (dir / t).string() + " --threads " + t);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  for (const auto& f : files) EXPECT_EQ(read(dir / "1" / f), read(dir / "2" / f)) << f;
  // Cut after 12 evaluations (each 3 seeds x 2 scenes = 6 runs), then resumed.
  cut_tuning(dir / "1", dir / "cut", 12, 12 * 6 + 2);
  const entrap::test::CliResult resumed = entrap::test::shell(std::string(ENTRAP_BIN) + " tune --resume " + (dir / "cut").string() + " -q");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  for (const auto& f : files) EXPECT_EQ(read(dir / "1" / f), read(dir / "cut" / f)) << f;
}

// --param-vector: every item of a list (a network's weights, issue 41) is a
// tuned value; best.yaml writes the list, which --overlay takes over the
// shape; --resume keeps the vectors; a key without a list is one line.
TEST(Tune, ParamVectorTunesEveryItemOfAList) {
  const fs::path dir = entrap::test::scratch("entrap-tune-", "vector");
  std::ofstream(dir / "shape.yaml") << "controller: {agent: {decision: {allocation: seq, model: mlp, mlp: {factors: [distance, count], "
                                       "hidden: [2], weights: [0, 0, 0, 0, 0, 0, 0, 0, 0]}}}}\n";
  const std::string args = " tune paper-two-targets --overlay " + (dir / "shape.yaml").string() +
                           " --param-vector controller.agent.decision.mlp.weights=-1:1 --maximize "
                           "'mean(fraction_of_steps_all_targets_entrapped)' --seeds 2 --steps 100 --budget 24 --population 8 "
                           "--holdout 2 -q --out ";
  entrap::test::CliResult r = entrap::test::shell(std::string(ENTRAP_BIN) + args + (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string header = lines(read(dir / "t" / "evaluations.csv"))[0];
  EXPECT_NE(header.find("controller.agent.decision.mlp.weights.8"), std::string::npos) << header;
  const std::string best = read(dir / "t" / "best.yaml");
  EXPECT_NE(best.find("weights: ["), std::string::npos) << best;
  r = entrap::test::shell(std::string(ENTRAP_BIN) + " run paper-two-targets --steps 20 -q --overlay " + (dir / "shape.yaml").string() +
                          " --overlay " + (dir / "t" / "best.yaml").string() + " --out " + (dir / "run").string());
  ASSERT_EQ(r.status, 0) << r.output;
  // Cut, then resumed: the same result.
  cut_tuning(dir / "t", dir / "cut", 10, 10 * 2);
  r = entrap::test::shell(std::string(ENTRAP_BIN) + " tune --resume " + (dir / "cut").string() + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"evaluations.csv", "best.yaml", "result.json"}) EXPECT_EQ(read(dir / "t" / f), read(dir / "cut" / f)) << f;
  r = entrap::test::shell(std::string(ENTRAP_BIN) +
                          " tune paper-two-targets --param-vector controller.agent.decision.mlp.weights=-1:1 --maximize "
                          "'mean(fraction_of_steps_all_targets_entrapped)' --out " +
                          (dir / "none").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--param-vector controller.agent.decision.mlp.weights: the scenario holds no list of numbers there"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "none" / "evaluations.csv"));
}

TEST(Tune, StartScenarioBeginsAtTheScenariosValues) {
  // --start scenario: the first population's last individual is the
  // scenario's values (here the overlay's weights, one clamped into the
  // bounds); with a small --sigma every later evaluation stays near the
  // first population's best (where CMA-ES starts); resumed, the same
  // result.
  const fs::path dir = entrap::test::scratch("entrap-tune-", "start");
  std::ofstream(dir / "shape.yaml") << "controller: {agent: {decision: {allocation: seq, model: mlp, mlp: {factors: [distance], "
                                       "weights: [0.25, 3]}}}}\n";
  const std::string args = " tune paper-two-targets --overlay " + (dir / "shape.yaml").string() +
                           " --param-vector controller.agent.decision.mlp.weights=-1:1 --maximize "
                           "'mean(mean_sector_occupancy)' --seeds 1 --steps 60 --budget 14 --population 6 "
                           "--start scenario --sigma 0.01 --holdout 0 -q --out ";
  entrap::test::CliResult r = entrap::test::shell(std::string(ENTRAP_BIN) + args + (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto ev = lines(read(dir / "t" / "evaluations.csv"));
  ASSERT_GE(ev.size(), 8u);
  // (evaluation, feasible, weight 0, weight 1, objective, u 0, u 1)
  auto cells = [](const std::string& line) {
    std::vector<double> v;
    std::stringstream row(line);
    for (std::string c; std::getline(row, c, ',');) v.push_back(std::stod(c));
    return v;
  };
  EXPECT_EQ(cells(ev[6])[2], 0.25) << ev[6];
  EXPECT_EQ(cells(ev[6])[3], 1.0) << ev[6];  // 3, clamped to the bound
  size_t best = 1;
  for (size_t i = 2; i <= 6; ++i)
    if (cells(ev[i])[4] > cells(ev[best])[4]) best = i;
  for (size_t i = 7; i < ev.size(); ++i)
    for (int k : {5, 6}) EXPECT_NEAR(cells(ev[i])[k], cells(ev[best])[k], 0.1) << ev[i];
  cut_tuning(dir / "t", dir / "cut", 7, 7);
  r = entrap::test::shell(std::string(ENTRAP_BIN) + " tune --resume " + (dir / "cut").string() + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"evaluations.csv", "best.yaml"}) EXPECT_EQ(read(dir / "t" / f), read(dir / "cut" / f)) << f;
  // A log-scale key whose value is 0 (hysteresis): one line, exit 2, nothing written.
  r = entrap::test::shell(std::string(ENTRAP_BIN) +
                          " tune paper-two-targets --controller agent --param controller.agent.decision.hysteresis=0.1:5:log --start "
                          "scenario --maximize 'mean(fraction_of_steps_all_targets_entrapped)' --seeds 1 --steps 20 --budget 6 "
                          "--population 5 --out " +
                          (dir / "none").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--start scenario"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("starts from a positive value"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
  EXPECT_FALSE(fs::exists(dir / "none" / "evaluations.csv"));
}
