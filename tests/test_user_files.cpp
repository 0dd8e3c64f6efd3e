// Nothing a user has is lost (issue 38, docs/journal/reliability.md): entrap never
// deletes or overwrites a file it did not write, takes any spelling of an
// output folder, makes default folder names safe, refuses odd inputs up
// front with one line, and keeps interrupted work.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include "entrap/run_folder.hpp"
#include "helpers.hpp"

namespace fs = std::filesystem;

namespace {

using entrap::test::CliResult;
using entrap::test::contains;
using entrap::test::run_cli;
using entrap::test::shell;
using entrap::test::slurp;

fs::path scratch(const std::string& name) { return entrap::test::scratch("entrap_files_", name); }

// The entrap command run in folder `cwd`.
CliResult run_in(const fs::path& cwd, const std::string& args) {
  return shell("cd '" + cwd.string() + "' && " + std::string(ENTRAP_BIN) + " " + args);
}

// Every regular file under `dir`, by path relative to it, with its bytes.
std::map<std::string, std::string> files_under(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

// A user's files: notes, a report folder, and a real-robot log.
std::map<std::string, std::string> seed_user_files(const fs::path& dir) {
  fs::create_directories(dir / "report");
  fs::create_directories(dir / "robots-log");
  std::ofstream(dir / "notes.txt") << "seed 3 looked odd; check the corner\n";
  std::ofstream(dir / "report" / "index.html") << "<html>my report</html>\n";
  std::ofstream(dir / "robots-log" / "robots.json") << "{\"status\": \"finished\", \"poses_received\": 13944, \"commands_sent\": 2030}\n";
  std::ofstream(dir / "robots-log" / "poses.csv") << "received_s,marker,x,y,heading,time\n0.1,1,0.5,0.5,0,0\n";
  return files_under(dir);
}

// A bad-input answer: exit 2 and one line holding `expected`.
void expect_refused(const CliResult& r, const std::string& expected, const std::string& what) {
  EXPECT_EQ(r.status, 2) << what << ": " << r.output;
  EXPECT_TRUE(contains(r.output, expected)) << what << ": " << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << what << ": " << r.output;
}

}  // namespace

TEST(UserFiles, EverySubcommandLeavesAUsersFilesAsTheyWere) {
  const fs::path dir = scratch("every");
  const auto before = seed_user_files(dir);
  // Each subcommand, its default folders inside the user's folder.
  for (const std::string args : {"list", "validate paper-two-targets", "run --steps 20 -q", "run --steps 20 -q",
                                 "compare --seeds 2 --steps 20 -q", "compare --seeds 2 --steps 20 -q",
                                 "sweep --vary agents.count=6,8 --seeds 1 --steps 20 -q",
                                 "tune --param controller.agent.v_f=0.5:2 --minimize 'mean(min_inter_agent_distance_m)' --seeds 1 --steps 20 "
                                 "--population 5 --budget 5 --holdout 1 -q",
                                 "render runs/paper-two-targets-seed1 --steps 0,5",
                                 "render runs/paper-two-targets-seed1 --video runs/v.gif --every 5 --width 200"}) {
    const CliResult r = run_in(dir, args);
    if (contains(args, "--video") && r.status != 0 && contains(r.output, "ffmpeg")) continue;  // (no ffmpeg here)
    EXPECT_EQ(r.status, 0) << args << ": " << r.output;
  }
  // Each subcommand pointed at the user's own folders: refused, nothing touched.
  for (const std::string args : {"run --steps 20 -q --out .", "run --steps 20 -q --out report", "compare --seeds 2 --steps 20 -q --out report",
                                 "sweep --vary agents.count=6,8 --seeds 1 --steps 20 -q --out report",
                                 "tune --param controller.agent.v_f=0.5:2 --minimize 'mean(min_inter_agent_distance_m)' --seeds 1 "
                                 "--steps 20 --population 5 --budget 5 --out report -q",
                                 "render report --steps 0"}) {
    const CliResult r = run_in(dir, args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
  }
  const auto after = files_under(dir);
  for (const auto& [path, bytes] : before) {
    ASSERT_TRUE(after.count(path)) << path << " is gone";
    EXPECT_EQ(after.at(path), bytes) << path << " changed";
  }
}

TEST(UserFiles, ARerunKeepsWhatEntrapDidNotWrite) {
  const fs::path dir = scratch("rerun");
  for (const std::string kind : {"run", "compare"}) {
    const fs::path out = dir / kind;
    const std::string args = kind == "run" ? "run --steps 20 -q --out " + out.string() : "compare --seeds 2 --steps 20 -q --out " + out.string();
    ASSERT_EQ(run_cli(args).status, 0);
    if (kind == "run") ASSERT_EQ(run_cli("render " + out.string() + " --steps 0,5").status, 0);
    const auto user = seed_user_files(out);
    // A second run replaces what entrap wrote, and only that.
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.status, 0) << r.output;
    const auto after = files_under(out);
    for (const auto& [path, bytes] : user) {
      if (!contains(path, "notes") && !contains(path, "report") && !contains(path, "robots-log") && !contains(path, "snapshots-")) continue;
      ASSERT_TRUE(after.count(path)) << kind << ": " << path << " is gone";
      EXPECT_EQ(after.at(path), bytes) << kind << ": " << path;
    }
    EXPECT_TRUE(fs::exists(out / entrap::RunFolder::manifest));
    // The manifest lists entrap's files, not the user's.
    const std::string manifest = slurp(out / entrap::RunFolder::manifest);
    EXPECT_FALSE(contains(manifest, "notes.txt")) << manifest;
    EXPECT_TRUE(contains(manifest, kind == "run" ? "run.json" : "compare.json")) << manifest;
  }
  // A folder written before the manifest: entrap's names are its, the rest the user's.
  const fs::path legacy = dir / "legacy";
  ASSERT_EQ(run_cli("run --steps 20 -q --out " + legacy.string()).status, 0);
  fs::remove(legacy / entrap::RunFolder::manifest);
  std::ofstream(legacy / "notes.txt") << "mine";
  ASSERT_EQ(run_cli("run --steps 20 -q --out " + legacy.string()).status, 0);
  EXPECT_EQ(slurp(legacy / "notes.txt"), "mine");
  EXPECT_FALSE(contains(slurp(legacy / entrap::RunFolder::manifest), "notes.txt"));
  // A file of the user's under a name entrap writes: refused before any work.
  const fs::path run = dir / "run";
  fs::remove(run / "snapshot.png");
  ASSERT_EQ(run_cli("run --steps 20 -q --no-render --out " + run.string()).status, 0);
  std::ofstream(run / "snapshot.png") << "my picture";
  expect_refused(run_cli("run --steps 20 -q --out " + run.string()), "snapshot.png was not written by entrap", "clash");
  EXPECT_EQ(slurp(run / "snapshot.png"), "my picture");
}

TEST(UserFiles, AnySpellingOfTheOutputFolder) {
  const fs::path dir = scratch("spell");
  ASSERT_EQ(run_in(dir, "run --steps 20 -q --out plain").status, 0);
  const std::string trace = slurp(dir / "plain" / "trace.csv");
  fs::create_directories(dir / "sub");
  fs::create_directory_symlink(dir / "real", dir / "link");
  fs::create_directories(dir / "real");
  for (const std::string out : std::vector<std::string>{"x/", "./y", "sub/../z", "link", "link/", dir.string() + "/w//"}) {
    const CliResult r = run_in(dir, "run --steps 20 -q --out " + out);
    ASSERT_EQ(r.status, 0) << out << ": " << r.output;
  }
  for (const std::string name : {"x", "y", "z", "real", "w"}) EXPECT_EQ(slurp(dir / name / "trace.csv"), trace) << name;
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  // Twice into the same folder, through the slash.
  ASSERT_EQ(run_in(dir, "compare --seeds 2 --steps 20 -q --out c/").status, 0);
  ASSERT_EQ(run_in(dir, "compare --seeds 2 --steps 20 -q --out c/").status, 0);
  // The current folder cannot be replaced: said before any work.
  expect_refused(run_in(dir / "plain", "run --steps 20 -q --out ."), "is the current folder", "dot");
  expect_refused(run_in(dir / "plain", "run --steps 20 -q --out ../plain"), "is the current folder", "dot-dot");
  EXPECT_EQ(slurp(dir / "plain" / "trace.csv"), trace);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(contains(e.path().filename().string(), ".tmp-")) << e.path();
}

TEST(UserFiles, DefaultFolderNamesAreSafeAndNameTheController) {
  const fs::path dir = scratch("names");
  fs::create_directories(dir / "in");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"../../e", "runs/e-seed1"},      {"/tmp/x", "runs/tmp_x-seed1"}, {"my scene \xf0\x9f\x99\x82", "runs/my-scene-seed1"},
      {"..", "runs/scenario-seed1"},    {std::string(200, 'a'), "runs/" + std::string(80, 'a') + "-seed1"}};
  for (const auto& [name, folder] : cases) {
    std::ofstream(dir / "in" / "s.yaml") << "name: \"" << name << "\"\nsteps: 5\n";
    const CliResult r = run_in(dir / "in", "run s.yaml -q");
    ASSERT_EQ(r.status, 0) << name << ": " << r.output;
    ASSERT_TRUE(fs::exists(dir / "in" / folder / "run.json")) << name;
    // run.json keeps the name as given.
    EXPECT_EQ(entrap::test::read_json(dir / "in" / folder / "run.json")["scenario"]["name"].get<std::string>(), name);
  }
  // Nothing was written outside runs/.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_TRUE(e.path().filename() == "in") << e.path();
  // Another controller than the scenario's: its own folder.
  ASSERT_EQ(run_in(dir, "run --steps 5 -q").status, 0);
  ASSERT_EQ(run_in(dir, "run --steps 5 -q --set controller.name=grn").status, 0);
  EXPECT_TRUE(fs::exists(dir / "runs" / "paper-two-targets-seed1" / "run.json"));
  EXPECT_TRUE(fs::exists(dir / "runs" / "paper-two-targets-grn-seed1" / "run.json"));
  EXPECT_EQ(entrap::test::read_json(dir / "runs" / "paper-two-targets-seed1" / "run.json")["scenario"]["controller"]["name"], "agent");
  ASSERT_EQ(run_in(dir, "compare --controllers grn --seeds 1 --steps 5 -q").status, 0);
  EXPECT_TRUE(fs::exists(dir / "runs" / "compare-paper-two-targets-grn" / "compare.json"));
  EXPECT_EQ(entrap::safe_folder_name("a/b\\c"), "a_b_c");
  EXPECT_EQ(entrap::safe_folder_name("...hidden"), "hidden");
  EXPECT_EQ(entrap::safe_folder_name("x\n\ty"), "x_y");
}

TEST(UserFiles, OddInputsAreRefusedUpFrontInOneLine) {
  const fs::path dir = scratch("odd");
  std::ofstream(dir / "quote.yaml") << "name: \"abc\nsteps: 10\n";
  std::ofstream(dir / "quote1.yaml") << "description: 'it''s\nsteps: 10\n";
  std::ofstream(dir / "fine.yaml") << "name: \"abc\"  # a \"comment\nsteps: 10\ndescription: it's fine\nnotes: |\n  a \"block\n  of text\n";
  {
    std::ofstream big(dir / "big.yaml");
    big << "name: big\ndescription: \"";
    big << std::string(17 * 1024 * 1024, 'a') << "\"\n";
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run " + dir.string(), "is a folder, not a scenario file"},
      {"validate " + dir.string(), "is a folder, not a scenario file"},
      {"run --overlay " + dir.string(), "is a folder, not an overlay file"},
      {"run " + (dir / "quote.yaml").string(), "quote.yaml:1:7: the quoted value opened here does not end on this line"},
      {"validate " + (dir / "quote1.yaml").string(), "quote1.yaml:1:14: the quoted value"},
      {"run --set 'name=\"abc'", "--set name"},
      {"run " + (dir / "big.yaml").string(), "big.yaml: is 17 MiB; scenario files are limited to 16 MiB"},
      {"run --set agents.count=100000000 --set arena.width=1000000 --set arena.height=1000000", "needs about"},
      {"run --steps 0", "--steps: '0' is out of range: it must be a whole number from 1 to 1000000000"},
      {"run --seed 99999999999999999999", "--seed: '99999999999999999999' is too large"},
      {"run --seed -3", "--seed"},
      {"run --threads 2.5", "is not a whole number"},
      {"compare --seeds 0", "--seeds: '0' is out of range"},
      {"compare --controllers agent,agent", "--controllers: names 'agent' twice"},
      {"sweep --vary agents.count=6,8 --controllers grn,grn", "--controllers: names 'grn' twice"},
  };
  for (const auto& [args, expected] : cases) {
    const fs::path out = dir / "out";
    const CliResult r = run_cli(args.rfind("validate", 0) == 0 ? args : args + " --out " + out.string());
    expect_refused(r, expected, args);
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // Quotes that do end, comments and block text are fine.
  EXPECT_EQ(run_cli("validate " + (dir / "fine.yaml").string()).status, 2);  // (notes is not a key)
  EXPECT_TRUE(contains(run_cli("validate " + (dir / "fine.yaml").string()).output, "notes: unknown key"));
  // More threads than cores: capped, with one warning, the same bytes.
  const CliResult many = run_cli("run --steps 20 -q --threads 100000 --out " + (dir / "t").string());
  ASSERT_EQ(many.status, 0) << many.output;
  EXPECT_TRUE(contains(many.output, "warning: --threads 100000 is more than the")) << many.output;
  ASSERT_EQ(run_cli("run --steps 20 -q --out " + (dir / "t1").string()).status, 0);
  EXPECT_EQ(slurp(dir / "t" / "trace.csv"), slurp(dir / "t1" / "trace.csv"));
}

TEST(UserFiles, AnInterruptedCompareResumesToTheSameBytes) {
  const fs::path dir = scratch("resume");
  // (Fewer seeds under the sanitizers, which run every step several times slower.)
  const bool sanitized = std::getenv("ASAN_OPTIONS") != nullptr;
  const std::string args = std::string("compare --seeds ") + (sanitized ? "100" : "400") + " --steps 300 --no-replay -q";
  ASSERT_EQ(run_cli(args + " --threads 2 --out " + (dir / "whole").string()).status, 0);
  // Stopped by a signal (the finished runs kept), then killed outright.
  const fs::path out = dir / "cut";
  const std::string cmd = std::string(ENTRAP_BIN) + " " + args + " --threads 1 --out " + out.string() +
                          " > /dev/null 2>&1 & pid=$!; sleep 1; kill -TERM $pid; wait $pid; exit $?";
  const int st = std::system(("bash -c '" + cmd + "'").c_str());
  ASSERT_EQ(WEXITSTATUS(st), 130);
  ASSERT_TRUE(fs::exists(out / "compare.journal"));
  // A new compare into it is refused (it would lose the finished runs).
  expect_refused(run_cli(args + " --out " + out.string()), "holds an interrupted compare", "new compare");
  expect_refused(run_cli("compare --resume " + out.string() + " --seeds 3"), "--seeds cannot be changed", "changed option");
  const std::string kill9 = std::string(ENTRAP_BIN) + " compare --resume " + out.string() +
                            " --threads 2 > /dev/null 2>&1 & pid=$!; sleep 1; kill -KILL $pid; wait $pid; exit 0";
  ASSERT_EQ(std::system(("bash -c '" + kill9 + "'").c_str()), 0);
  // The resume finishes it, removing the killed command's temporary folder.
  const CliResult r = run_cli("compare --resume " + out.string() + " --threads 2 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "compare.journal"));
  for (const std::string f : {"runs.csv", "aggregate.csv", "tests.csv"}) EXPECT_EQ(slurp(out / f), slurp(dir / "whole" / f)) << f;
  auto j1 = entrap::test::read_json(out / "compare.json"), j2 = entrap::test::read_json(dir / "whole" / "compare.json");
  EXPECT_EQ(j1["aggregate"], j2["aggregate"]);
  EXPECT_EQ(j1["tests"], j2["tests"]);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(contains(e.path().filename().string(), ".tmp-")) << e.path();
}

TEST(UserFiles, AStaleTemporaryFolderIsCleanedByTheNextCommand) {
  const fs::path dir = scratch("stale");
  // A folder of entrap's naming whose process is gone (pid 1 never is; a
  // child that has exited is).
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  const fs::path stale = dir / (".r.tmp-" + std::to_string(child));
  fs::create_directories(stale);
  std::ofstream(stale / "trace.csv") << "step,kind\n";
  std::ofstream(stale / entrap::RunFolder::temporary).flush();
  // A user's folder of the same naming, without entrap's marker: left alone.
  const fs::path mine = dir / (".mine.tmp-" + std::to_string(child));
  fs::create_directories(mine);
  std::ofstream(mine / "trace.csv") << "my data\n";
  const fs::path alive = dir / ".q.tmp-1";
  fs::create_directories(alive);
  const CliResult r = run_cli("run --steps 5 -q --out " + (dir / "r").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(contains(r.output, "left by an entrap command that was killed")) << r.output;
  EXPECT_TRUE(fs::exists(alive));  // (its process runs)
  EXPECT_EQ(slurp(mine / "trace.csv"), "my data\n");
  EXPECT_FALSE(fs::exists(dir / "r" / entrap::RunFolder::temporary));
}

TEST(UserFiles, AFailedRobotsStartNeverReplacesALogWithData) {
  const fs::path dir = scratch("robots");
  const fs::path log = dir / "log";
  const auto before = seed_user_files(dir);
  fs::create_directories(log);
  std::ofstream(log / "robots.json") << "{\"status\": \"finished\", \"poses_received\": 13944, \"commands_sent\": 2030}\n";
  std::ofstream(log / "poses.csv") << "received_s,marker,x,y,heading,time\n0.1,1,0.5,0.5,0,0\n";
  const auto log_before = files_under(log);
  // Robots on a port nobody listens on: start-up fails after 1 s.
  std::ofstream(dir / "robots.yaml") << "robots:\n  - {id: a, address: \"127.0.0.1:9\", marker: 1}\ntargets: [{marker: 2}]\n"
                                        "mocap: {bind: 127.0.0.1, port: 47123}\nsafety: {startup_timeout: 1}\n";
  const std::string base = "robots epuck-arena --set agents.count=1 --set targets.count=1 --robots " + (dir / "robots.yaml").string();
  CliResult r = run_cli(base + " --out " + log.string());
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_EQ(files_under(log), log_before);
  EXPECT_TRUE(fs::exists(dir / "log-2" / "robots.json")) << r.output;
  // The reason is said once.
  const std::string why = "start-up failed";
  EXPECT_EQ(r.output.find(why), r.output.rfind(why)) << r.output;
  // A second failure replaces the log without data (log-2), not the first.
  r = run_cli(base + " --out " + log.string());
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_EQ(files_under(log), log_before);
  EXPECT_FALSE(fs::exists(dir / "log-3"));
  // A host that does not resolve: said at once, exit 2.
  std::ofstream(dir / "bad.yaml") << "robots:\n  - {id: a, address: \"no-such-robot.invalid\", marker: 1}\ntargets: [{marker: 2}]\n";
  r = run_cli("robots epuck-arena --set agents.count=1 --set targets.count=1 --robots " + (dir / "bad.yaml").string() + " --out " +
              (dir / "log3").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "cannot resolve host 'no-such-robot.invalid'")) << r.output;
  for (const auto& [path, bytes] : before) EXPECT_EQ(slurp(dir / path), bytes) << path;
}

TEST(UserFiles, TuneSaysWhenTheDefaultsAreBetterOnHeldOutSeeds) {
  const fs::path dir = scratch("tune");
  // A range far from the default (v_f 1): the best of it is worse on seeds it never saw.
  const CliResult r = run_cli(
      "tune --param controller.agent.v_f=0.01:0.02 --maximize 'mean(mean_sector_occupancy)' --seeds 1 --steps 300 --population 5 --budget 5 "
      "--holdout 3 --out " +
      (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "warning: on the held-out seeds the scenario's own values are better")) << r.output;
  EXPECT_EQ(entrap::test::read_json(dir / "t" / "result.json")["holdout_better"], "defaults");
}

TEST(UserFiles, AResumedCompareRefusesAScenarioEditedSinceItBegan) {
  const fs::path dir = scratch("edited");
  std::ofstream(dir / "s.yaml") << "name: s\nsteps: 300\n";
  const fs::path out = dir / "c";
  const std::string cmd = std::string(ENTRAP_BIN) + " compare " + (dir / "s.yaml").string() + " --seeds 400 --threads 1 --no-replay -q --out " +
                          out.string() + " > /dev/null 2>&1 & pid=$!; sleep 1; kill -TERM $pid; wait $pid; exit $?";
  ASSERT_EQ(WEXITSTATUS(std::system(("bash -c '" + cmd + "'").c_str())), 130);
  std::ofstream(dir / "s.yaml") << "name: s\nsteps: 300\nagents: {count: 10}\n";
  expect_refused(run_cli("compare --resume " + out.string()), "is not the one the compare began with", "edited");
  EXPECT_TRUE(fs::exists(out / "compare.journal"));
  std::ofstream(dir / "s.yaml") << "name: s\nsteps: 300\n";
  EXPECT_EQ(run_cli("compare --resume " + out.string() + " -q").status, 0);
}
