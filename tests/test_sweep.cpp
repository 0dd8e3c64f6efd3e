// End-to-end tests of `entrap sweep`, and of compare, sweep and tune under
// mpirun: what a user runs and what it writes.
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
using entrap::test::shell;

fs::path scratch(const std::string& name) { return entrap::test::scratch("entrap_sweep_", name); }
std::string read(const fs::path& p) { return entrap::test::slurp(p); }

std::vector<std::vector<std::string>> csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(read(p));
  for (std::string line; std::getline(ss, line);) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

// 2 keys x 2 values x 2 controllers x 3 seeds.
const std::string small =
    "sweep paper-two-targets --vary agents.count=6,10 --vary targets.speed=1.2,1.8 --controllers agent,grn --set grn:agents.a_max=8 "
    "--seeds 3 --steps 120 -q";

// mpirun as CI can run it (as root, more ranks than cores).
std::string mpirun(int ranks) {
  return "mpirun --oversubscribe --allow-run-as-root -np " + std::to_string(ranks) + " " + std::string(ENTRAP_BIN) + " ";
}

bool have_mpi() {
  return std::system("command -v mpirun > /dev/null 2>&1") == 0 && shell(std::string(ENTRAP_BIN) + " --version").status == 0 &&
         shell("mpirun --oversubscribe --allow-run-as-root -np 2 " + std::string(ENTRAP_BIN) + " --version").status == 0;
}

}  // namespace

TEST(Sweep, RowsEqualSingleRunsOfTheSameSettings) {
  const fs::path dir = scratch("small");
  const Result r = run_cli(small + " --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = csv(dir / "s" / "runs.csv");
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 2 * 3);
  EXPECT_EQ(rows[0][0], "agents.count");
  EXPECT_EQ(rows[0][1], "targets.speed");
  EXPECT_EQ(rows[0][2], "controller");
  EXPECT_EQ(rows[0][3], "seed");
  // The order: the first key slowest, then the controllers, then the seeds.
  EXPECT_EQ(rows[1][0], "6");
  EXPECT_EQ(rows[1][1], "1.2");
  EXPECT_EQ(rows[1][2], "agent");
  EXPECT_EQ(rows[4][2], "grn");
  EXPECT_EQ(rows[7][1], "1.8");
  EXPECT_EQ(rows[13][0], "10");
  // Every fifth row against a single run with the same settings.
  for (size_t i = 1; i < rows.size(); i += 5) {
    const auto& row = rows[i];
    std::string args = "run paper-two-targets --steps 120 --no-trace --no-render -q --seed " + row[3] + " --set agents.count=" + row[0] +
                       " --set targets.speed=" + row[1] + " --set controller.name=" + row[2];
    if (row[2] == "grn") args += " --set agents.a_max=8";
    const fs::path out = dir / ("run" + std::to_string(i));
    ASSERT_EQ(run_cli(args + " --out " + out.string()).status, 0);
    const auto m = nlohmann::json::parse(read(out / "metrics.json"));
    for (size_t c = 4; c < rows[0].size(); ++c) {
      const auto& v = m[rows[0][c]];
      if (row[c].empty()) {
        EXPECT_TRUE(v.is_null() || v == "never") << rows[0][c];
      } else {
        EXPECT_EQ(std::stod(row[c]), v.get<double>()) << rows[0][c] << " row " << i;
      }
    }
  }
  // Aggregates: per point, indicator and controller; tests per point and indicator.
  const auto agg = csv(dir / "s" / "aggregate.csv");
  EXPECT_EQ(agg[0][2], "indicator");
  EXPECT_EQ(agg.size(), 1u + 4 * 15 * 2);
  const auto tests = csv(dir / "s" / "tests.csv");
  EXPECT_GT(tests.size(), 4u);
  EXPECT_FALSE(fs::exists(dir / "s" / "runs.journal"));
  // --zip takes the lists together.
  const Result z = run_cli(
      "sweep paper-two-targets --vary agents.count=6,10 --vary targets.speed=1.2,1.8 --zip --controllers agent "
      "--seeds 2 --steps 50 -q --out " +
      (dir / "z").string());
  ASSERT_EQ(z.status, 0) << z.output;
  const auto zr = csv(dir / "z" / "runs.csv");
  ASSERT_EQ(zr.size(), 1u + 2 * 2);
  EXPECT_EQ(zr[3][0], "10");
  EXPECT_EQ(zr[3][1], "1.8");
}

TEST(Sweep, ResumeAfterAKillGivesTheSameFiles) {
  const fs::path dir = scratch("resume");
  const std::string args =
      "sweep paper-two-targets --vary agents.count=6,12,24 --vary targets.speed=1,1.8 --controllers agent,grn "
      "--set grn:agents.a_max=8 --seeds 8 --steps 400 -q";
  ASSERT_EQ(run_cli(args + " --out " + (dir / "whole").string()).status, 0);
  const std::vector<std::string> files = {"runs.csv", "aggregate.csv", "tests.csv", "sweep.json"};
  // SIGTERM once some runs are in the journal.
  const fs::path out = dir / "term";
  std::ofstream(dir / "kill.sh") << ENTRAP_BIN << " " << args << " --out " << out.string() << " > /dev/null 2>&1 & pid=$!\n"
                                 << "while [ $(cat " << (out / "runs.journal").string()
                                 << " 2>/dev/null | wc -l) -lt 10 ]; do sleep 0.01; done\n"
                                 << "kill -TERM $pid; wait $pid; exit $?\n";
  const int code = WEXITSTATUS(std::system(("bash " + (dir / "kill.sh").string()).c_str()));
  EXPECT_TRUE(code == 130 || code == 0) << code;
  if (code == 130) {
    EXPECT_FALSE(fs::exists(out / "runs.csv"));
    EXPECT_TRUE(fs::exists(out / "runs.journal"));
    // A kill may also cut the journal's last line.
    std::ofstream(out / "runs.journal", std::ios::app) << "{\"job\": 3, \"summ";
  }
  const Result r = run_cli("sweep --resume " + out.string() + " -q");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& f : files) EXPECT_EQ(read(dir / "whole" / f), read(out / f)) << f;
  const Result changed = run_cli("sweep --resume " + out.string() + " --seeds 2");
  EXPECT_EQ(changed.status, 2);
  EXPECT_NE(changed.output.find("--seeds cannot be changed"), std::string::npos) << changed.output;
}

TEST(Sweep, BadVaryOneLineExitTwoBeforeAnyRun) {
  const fs::path dir = scratch("bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--vary agents.cuont=6,12", "--vary agents.cuont=6: unknown key; did you mean 'count'?"},
      {"--vary nope.x=1,2", "--vary nope.x=1: unknown key"},
      {"--vary agents.count=", "the list of values is empty"},
      {"--vary agents.count=6,,12", "an empty value in the list"},
      {"--vary agents.count", "expected key.path=V1,V2,..."},
      {"--vary agents.count=6,twelve", "--vary agents.count=twelve: expected an integer"},
      {"--vary agents.count=6,-3", "--vary agents.count=-3: must be an integer in [1, 100000000], got -3"},
      {"--vary targets.speed=1,fast", "--vary targets.speed=fast: expected a number"},
      {"--vary agents.count=6,12 --vary agents.count=3", "the key is varied twice"},
      {"--vary agents.count=6,12 --vary targets.speed=1 --zip", "zipped lists must be as long"},
      {"--vary agents.count=6 --controllers agnet", "unknown controller 'agnet'; did you mean 'agent'?"},
      {"--vary agents.count=6 --controllers ,", "name at least one controller"},
      {"", "give at least one --vary"},
      {"--vary agents.count=6 --set agents.a_max=-1", "--set: agents.a_max: must be > 0"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = dir / "out";
    entrap::test::expect_bad_input(run_cli("sweep paper-two-targets " + args + " --seeds 2 --out " + out.string()), expected, args);
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const Result none = run_cli("sweep --resume " + (dir / "nothing").string());
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.output.find("not a sweep folder (no sweep.json)"), std::string::npos) << none.output;
}

TEST(Mpi, CompareSweepAndTuneGiveTheSameBytesOnAnyNumberOfRanks) {
  if (!have_mpi()) GTEST_SKIP() << "mpirun not installed, or entrap built without MPI";
  const fs::path dir = scratch("mpi");
  const std::string sweep = small + " --out ";
  const std::string compare = "compare paper-two-targets --seeds 7 --steps 150 --set grn:agents.a_max=8 --no-replay -q --out ";
  const std::string tune =
      "tune paper-two-targets --param controller.agent.v_f=0.2:2 --minimize 'mean(first_step_one_target_entrapped)' "
      "--seeds 5 --steps 100 --budget 24 --population 8 --holdout 3 -q --out ";
  ASSERT_EQ(run_cli(sweep + (dir / "sweep0").string()).status, 0);
  ASSERT_EQ(run_cli(compare + (dir / "compare0").string()).status, 0);
  ASSERT_EQ(run_cli(tune + (dir / "tune0").string()).status, 0);
  // (Across scenes, the share rule's keys: issue 36.)
  const std::string across =
      "tune paper-two-targets --scene open-arena --param controller.agent.decision.share_hold=0:6 "
      "--maximize 'mean(fraction_of_steps_all_targets_entrapped)' --seeds 3 --steps 100 --budget 16 "
      "--population 8 --holdout 2 -q --out ";
  ASSERT_EQ(run_cli(across + (dir / "across0").string()).status, 0);
  for (const int k : {2, 3}) {
    const std::string n = std::to_string(k);
    Result r = shell(mpirun(k) + sweep + (dir / ("sweep" + n)).string());
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f : {"runs.csv", "aggregate.csv", "tests.csv", "sweep.json"})
      EXPECT_EQ(read(dir / "sweep0" / f), read(dir / ("sweep" + n) / f)) << f << " at " << k << " ranks";
    r = shell(mpirun(k) + compare + (dir / ("compare" + n)).string());
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f : {"runs.csv", "aggregate.csv", "tests.csv", "compare.json"})
      EXPECT_EQ(read(dir / "compare0" / f), read(dir / ("compare" + n) / f)) << f << " at " << k << " ranks";
    r = shell(mpirun(k) + tune + (dir / ("tune" + n)).string());
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f : {"evaluations.csv", "runs.csv", "best.yaml", "holdout.csv", "result.json"})
      EXPECT_EQ(read(dir / "tune0" / f), read(dir / ("tune" + n) / f)) << f << " at " << k << " ranks";
    r = shell(mpirun(k) + across + (dir / ("across" + n)).string());
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f : {"evaluations.csv", "runs.csv", "best.yaml", "holdout.csv", "result.json"})
      EXPECT_EQ(read(dir / "across0" / f), read(dir / ("across" + n) / f)) << f << " across scenes at " << k << " ranks";
  }
  // Bad input under mpirun: one line from rank 0, exit 2, the workers released.
  const Result bad = shell(mpirun(2) + "sweep --vary agents.cuont=1 --out " + (dir / "bad").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("unknown key; did you mean 'count'?"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}
