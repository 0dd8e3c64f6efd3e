// entrap_indicator_time: in a whole run of one bench scene (from placement,
// never restored), the time of the step and the time of Indicators::add
// beside it, each summed over the run; then the same run without the
// indicators. A run with them and one without alternate REPS times, so a
// shared machine's changes of speed reach both alike.
//
// Usage: entrap_indicator_time SCENE STEPS THREADS [REPS [KEY=VALUE ...]]
//   e.g. entrap_indicator_time swarm_100k 50 1 3
//        entrap_indicator_time swarm_10k 100 1 3 targets.count=1000
// Prints per repetition, in ns per agent-step: the step with the
// indicators, the indicators, their share of the step, and the step
// without them. Step 0's add (the first, which sizes the buffers) is not
// counted.
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "entrap/indicators.hpp"
#include "entrap/simulation.hpp"
#include "scenes.hpp"

int main(int argc, char** argv) {
  using namespace entrap;
  using Clock = std::chrono::steady_clock;
  if (argc < 4) {
    std::fprintf(stderr, "usage: entrap_indicator_time SCENE STEPS THREADS [REPS [KEY=VALUE ...]]\n");
    return 2;
  }
  try {
    const std::string name = argv[1];
    // A positive integer, all of the argument (0 otherwise).
    auto count = [](const char* a) {
      int v = 0;
      const char* end = a + std::strlen(a);
      const auto [at, ec] = std::from_chars(a, end, v);
      return ec == std::errc() && at == end && v > 0 ? v : 0;
    };
    const int steps = count(argv[2]), threads = count(argv[3]), reps = argc > 4 ? count(argv[4]) : 3;
    if (steps < 1 || threads < 1 || reps < 1) {
      std::fprintf(stderr, "entrap_indicator_time: STEPS, THREADS and REPS must be positive integers\n");
      return 2;
    }
    const std::vector<std::string> sets(argv + std::min(argc, 5), argv + argc);
    const LoadedScenario l = bench::make_bench_scene(name, sets);
    const int n = l.scene->agent_count(), nt = l.scene->target_count();
    const double agent_steps = static_cast<double>(n) * steps;
    auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("%s, %d agents, %d targets, %d steps, %d thread(s); ns per agent-step\n", name.c_str(), n, nt, steps, threads);
    std::printf("rep  step(with)  indicators  share  step(without)\n");
    for (int r = 0; r < reps; ++r) {
      double with_step = 0.0, with_add = 0.0, without = 0.0;
      for (const bool on : {true, false}) {
        bench::WholeRunStart run = bench::start_whole_run(l, threads, on);
        // (The indicators as entrap run feeds them: each state during the
        // next step, the last after the loop; their time taken apart.)
        if (run.indicators) {
          run.sim->set_pair_census(run.indicators->touch_distance());
          run.indicators->ask_target_census(*run.sim);
        }
        for (int k = 0; k < steps; ++k) {
          double add = 0.0;
          const auto a = Clock::now();
          run.sim->step([&](const State& s, const StepCensus& census) {
            if (!run.indicators) return;
            const auto b = Clock::now();
            run.indicators->add(s, census);
            add += seconds(b, Clock::now());
          });
          const auto c = Clock::now();
          (on ? with_step : without) += seconds(a, c) - add;
          with_add += add;
        }
        if (run.indicators) {
          const auto b = Clock::now();
          run.indicators->add(run.sim->state());
          with_add += seconds(b, Clock::now());
        }
      }
      std::printf("%3d  %10.1f  %10.1f  %4.1f %%  %13.1f\n", r + 1, with_step / agent_steps * 1e9, with_add / agent_steps * 1e9,
                  100.0 * with_add / with_step, without / agent_steps * 1e9);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "entrap_indicator_time: %s\n", e.what());
    return 1;
  }
  return 0;
}
