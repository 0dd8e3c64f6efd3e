// entrap_bench --busy K: entrap on a busy machine (issue 40).
//
//   build/bench/entrap_bench --busy K [--reps N] [--markdown FILE] [--only REGEX] [--command 'CMD' ...]
//
// Times, idle and then beside K spinning processes (each a busy loop, killed
// at the end and bounded by an alarm if this program dies), the median over
// N repetitions (1 and 2 threads alternating within each) of:
//   - a whole 1000-step run of the crowd scene (bench/crowd-200-10.yaml: 200
//     agents, 10 Levy targets; indicators on, as `entrap run --no-trace --no-render`), at 1 thread, at
//     2 threads with the team governor (the default) and at 2 threads
//     without it (SimulationOptions::adapt_threads false: OpenMP's waits
//     alone, what entrap did before);
//   - a 100-seed compare of paper-two-targets, AGENT and GRN (run_many),
//     at 1 and 2 threads;
//   - the --commands, run by the shell (for example mpirun ... entrap compare),
//     as one case.
// Prints a Markdown table: idle and busy medians, and each variant's busy
// median over the first variant's of its case (1 thread, or the first
// command).
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "entrap/indicators.hpp"
#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"
#include "entrap/statistics.hpp"

namespace entrap::bench {

namespace {

// K children that spin until killed (at most 15 minutes).
std::vector<pid_t> start_spinners(int k) {
  std::vector<pid_t> pids;
  for (int i = 0; i < k; ++i) {
    const pid_t p = fork();
    if (p == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      alarm(900);
      volatile std::uint64_t x = 0;
      for (;;) x = x + 1;
    }
    if (p > 0) pids.push_back(p);
  }
  return pids;
}

void stop_spinners(const std::vector<pid_t>& pids) {
  for (const pid_t p : pids) kill(p, SIGKILL);
  for (const pid_t p : pids) waitpid(p, nullptr, 0);
}

double seconds_of(const std::function<void()>& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A whole run as `entrap run --no-trace --no-render` does it.
void crowd_run(const LoadedScenario& l, int threads, bool adapt) {
  SimulationOptions so;
  so.threads = threads;
  so.adapt_threads = adapt;
  Simulation sim(l.scene, l.scene->seed, so);
  Indicators ind(l.indicators, sim.state().agent_count(), static_cast<int>(sim.state().targets.size()));
  ind.set_threads(threads);
  IndicatorFeed feed(sim, ind);
  for (std::int64_t k = 0; k < l.scene->steps; ++k) feed.step();
  feed.finish();
}

struct Case {
  std::string name;
  std::vector<std::pair<std::string, std::function<void()>>> variants;  // the first is the 1-thread one
};

}  // namespace

int busy_main(int spinners, int reps, const std::string& markdown, const std::vector<std::string>& commands, const std::string& only) {
  const std::regex only_re(only);
  const LoadedScenario crowd = load_scenario(ENTRAP_BENCH_DIR "/crowd-200-10.yaml");
  std::vector<LoadedScenario> paper;
  for (const char* c : {"agent", "grn"}) paper.push_back(load_scenario("paper-two-targets", {std::string("controller.name=") + c}));
  std::vector<Case> cases;
  cases.push_back({"crowd 200 agents x 10 targets, 1000 steps",
                   {{"1 thread", [&] { crowd_run(crowd, 1, true); }},
                    {"2 threads", [&] { crowd_run(crowd, 2, true); }},
                    {"2 threads, no governor", [&] { crowd_run(crowd, 2, false); }}}});
  auto compare = [&](int threads) {
    ManyRunsOptions mo;
    mo.threads = threads;
    (void)run_many(paper, 1, 100, mo);
  };
  cases.push_back({"compare paper-two-targets, 100 seeds x 2 controllers",
                   {{"1 thread", [&] { compare(1); }}, {"2 threads", [&] { compare(2); }}}});
  // The commands: one case, each a variant (the ratios to the first).
  if (!commands.empty()) {
    Case k{"commands", {}};
    for (const auto& c : commands)
      k.variants.push_back({"`" + c + "`", [c] {
                              if (std::system(c.c_str()) != 0) std::fprintf(stderr, "entrap_bench: failed: %s\n", c.c_str());
                            }});
    cases.push_back(k);
  }

  std::string table = "| case | variant | idle median s | busy median s (" + std::to_string(spinners) +
                      " spinning) | busy / busy first variant |\n|---|---|---|---|---|\n";
  for (const Case& c : cases) {
    if (!std::regex_search(c.name, only_re)) continue;
    std::vector<double> idle_median, busy_median;
    for (int phase = 0; phase < 2; ++phase) {
      const int load = phase == 0 ? 0 : spinners;
      const std::vector<pid_t> pids = start_spinners(load);
      std::vector<std::vector<double>> times(c.variants.size());
      for (int r = 0; r < reps; ++r)
        for (size_t v = 0; v < c.variants.size(); ++v) {
          // The order alternates from one repetition to the next.
          const size_t i = r % 2 == 0 ? v : c.variants.size() - 1 - v;
          times[i].push_back(seconds_of(c.variants[i].second));
        }
      stop_spinners(pids);
      for (auto& t : times) (phase == 0 ? idle_median : busy_median).push_back(median(t));
      std::fprintf(stderr, "%s, %d spinning: done\n", c.name.c_str(), load);
    }
    for (size_t v = 0; v < c.variants.size(); ++v) {
      char row[512];
      std::snprintf(row, sizeof row, "| %s | %s | %.3f | %.3f | %.2f |\n", v == 0 ? c.name.c_str() : "", c.variants[v].first.c_str(),
                    idle_median[v], busy_median[v], busy_median[v] / busy_median[0]);
      table += row;
    }
  }
  std::printf("%s", table.c_str());
  if (!markdown.empty()) std::ofstream(markdown) << table;
  return 0;
}

}  // namespace entrap::bench
