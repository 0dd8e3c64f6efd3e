// entrap_bench: speed and memory of the step on named fixed scenes.
//
//   build/bench/entrap_bench [--reps N] [--csv FILE] [--markdown FILE] [--only REGEX] [--whole] [benchmark flags]
//   build/bench/entrap_bench --paired [--reps N] [--markdown FILE]
//   build/bench/entrap_bench --busy K [--reps N] [--markdown FILE] [--command 'CMD' ...]   (bench/busy.cpp)
//
// --whole: instead (or with --only, as well), whole runs from placement
// (never restored, the indicators on and off, 1 and 2 threads) at 1,000,
// 10,000 and 100,000 agents, and 10,000 agents with 10 to 10,000 targets.
// --paired: only the ratios that issue 14's criteria compare, each from
// pairs of whole runs timed back to back (the order alternating), as the
// median over N pairs of the ratio within each pair.
//
// Times steps of each scene from its placed state (median over N repetitions, Google Benchmark,
// the repetitions of all benchmarks interleaved in random order)
// with 1 and 2 threads, and with the all-pairs reference where it is
// affordable; times the paper's whole 1000-step run with and without the
// trace; measures each scene's peak memory in a child process; then writes
// one CSV row per measurement with the derived ratios.
#include <benchmark/benchmark.h>
#include <sched.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <memory>
#include <regex>
#include <sstream>

#include "entrap/run_folder.hpp"
#include "entrap/indicators.hpp"
#include "entrap/simulation.hpp"
#include "entrap/statistics.hpp"
#include "scenes.hpp"

using namespace entrap;
using namespace entrap::bench;

namespace {

const LoadedScenario& scene_of(const std::string& name) {
  static std::map<std::string, LoadedScenario> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, make_bench_scene(name)).first;
  return it->second;
}

// One simulation per configuration and the state it starts every timed
// iteration from, so that the density stays that of the placement (agents
// move at most 4 m per step and steps_per_iteration steps are timed).
struct Prepared {
  std::unique_ptr<Simulation> sim;
  State start;
};
Prepared& prepared_of(const std::string& name, int threads, NeighbourSearch search) {
  static std::map<std::string, Prepared> cache;
  const std::string key = name + "/" + std::to_string(threads) + "/" + std::to_string(static_cast<int>(search));
  auto it = cache.find(key);
  if (it == cache.end()) {
    auto sim = std::make_unique<Simulation>(scene_of(name).scene, 1, SimulationOptions{threads, search});
    for (int k = 0; k < 3; ++k) sim->step();  // warm-up: buffers sized, first decisions made
    State start = sim->state();
    it = cache.emplace(key, Prepared{std::move(sim), std::move(start)}).first;
  }
  return it->second;
}

constexpr int steps_per_iteration = 10;

std::string fmt(double v, int digits = 4);

// Single-thread benchmarks all run on one core, the fastest at start-up:
// the cores of a shared machine can differ in speed by a quarter, and a
// ratio (grid against reference, 2 threads against 1) should not depend on
// where the scheduler put each side.
cpu_set_t all_cores;
int single_core = -1;

void run_on(int core) {
  if (core < 0) {
    sched_setaffinity(0, sizeof all_cores, &all_cores);
    return;
  }
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(core, &one);
  sched_setaffinity(0, sizeof one, &one);
}

// Seconds of 20 steps of `sim` (one thread) on `core`, from `start`.
double core_seconds(int core, Simulation& sim, const State& start) {
  run_on(core);
  sim.set_state(start);
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(20);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Picks single_core (fastest of three rounds over the allowed cores) and
// prints what it measured. The worker threads of a 2-thread run are made
// first, so that they do not inherit a single core.
void choose_single_core(const std::string& warm_scene) {
  sched_getaffinity(0, sizeof all_cores, &all_cores);
  {
    Simulation warm(make_bench_scene(warm_scene).scene, 1, SimulationOptions{2, NeighbourSearch::grid});
    warm.step();
  }
  std::vector<int> cores;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &all_cores)) cores.push_back(c);
  Simulation sim(make_bench_scene(warm_scene).scene, 1, SimulationOptions{1, NeighbourSearch::grid});
  sim.run(3);
  const State start = sim.state();
  std::vector<double> best(cores.size(), 1e300);
  for (int round = 0; round < 5; ++round)
    for (size_t i = 0; i < cores.size(); ++i) best[i] = std::min(best[i], core_seconds(cores[i], sim, start));
  run_on(-1);
  size_t fastest = 0;
  std::cerr << "core speeds (ms for 20 steps of " << warm_scene << ", one thread):";
  for (size_t i = 0; i < cores.size(); ++i) {
    std::cerr << " cpu" << cores[i] << " " << fmt(1e3 * best[i], 3);
    if (best[i] < best[fastest]) fastest = i;
  }
  single_core = cores[fastest];
  std::cerr << "; single-thread benchmarks on cpu" << single_core << '\n';
}

void bm_step(benchmark::State& st, std::string name, int threads, NeighbourSearch search) {
  run_on(threads == 1 ? single_core : -1);
  Prepared& p = prepared_of(name, threads, search);
  for (auto _ : st) {
    st.PauseTiming();
    p.sim->set_state(p.start);
    st.ResumeTiming();
    p.sim->run(steps_per_iteration);
  }
  st.counters["agents"] = p.sim->state().agent_count();
  st.SetItemsProcessed(st.iterations() * steps_per_iteration * p.sim->state().agent_count());
}

void bm_paper_run(benchmark::State& st, bool trace) {
  run_on(single_core);
  const auto scene = scene_of("paper").scene;
  const auto path = std::filesystem::temp_directory_path() / "entrap_bench_trace.csv";
  for (auto _ : st) {
    Simulation sim(scene, 1);
    if (trace) {
      std::ofstream out(path, std::ios::binary);
      TraceWriter w(out);
      w.write(sim.state());
      for (int k = 0; k < 1000; ++k) {
        sim.step();
        w.write(sim.state());
      }
    } else {
      sim.run(1000);
    }
    benchmark::DoNotOptimize(sim.state().x.data());
  }
  std::filesystem::remove(path);
}

// A whole run from placement, never restored (agents crowd onto the
// targets, as in use), with or without the indicators.
struct WholeRun {
  std::string label;              // in the benchmark's name
  std::string scene;              // a bench scene
  std::vector<std::string> sets;  // overrides of it
  int steps;
};

void bm_whole(benchmark::State& st, WholeRun w, int threads, bool indicators) {
  run_on(threads == 1 ? single_core : -1);
  const LoadedScenario l = make_bench_scene(w.scene, w.sets);
  const int n = l.scene->agent_count();
  for (auto _ : st) {
    auto [sim, ind] = start_whole_run(l, threads, indicators);
    if (ind) {
      // (As entrap run feeds them: each state during the next step.)
      IndicatorFeed feed(*sim, *ind);
      for (int k = 0; k < w.steps; ++k) feed.step();
      feed.finish();
    } else {
      for (int k = 0; k < w.steps; ++k) sim->step();
    }
    benchmark::DoNotOptimize(sim->state().x.data());
  }
  st.counters["agents"] = n;
  st.SetItemsProcessed(st.iterations() * w.steps * n);
}

std::vector<WholeRun> whole_runs() {
  return {{"swarm_1k", "swarm_1k", {}, 400},
          {"swarm_10k", "swarm_10k", {}, 200},
          {"swarm_100k", "swarm_100k", {}, 50},
          {"targets_10", "swarm_10k", {"targets.count=10"}, 100},
          {"targets_100", "swarm_10k", {"targets.count=100"}, 100},
          {"targets_1000", "swarm_10k", {"targets.count=1000"}, 100},
          {"targets_10000", "swarm_10k", {"targets.count=10000"}, 100}};
}

// Pairs of whole runs (--paired), timed back to back so that both see
// nearly the same stretch of a shared machine's speed, which moves by tens
// of percent between runs: the ratio of their times within each pair is
// what a criterion compares; the table gives the median over the pairs.
struct Side {
  std::string scene;
  std::vector<std::string> sets;
  int threads;
  bool indicators;
};
struct Pair {
  std::string what;  // what the ratio measures
  Side a, b;         // the ratio is b's time over a's
  int steps;
};

std::vector<Pair> paired_runs() {
  std::vector<Pair> p;
  for (const auto& [scene, steps] : std::vector<std::pair<std::string, int>>{{"swarm_10k", 200}, {"swarm_100k", 50}}) {
    for (const int t : {1, 2})
      p.push_back({"indicators on / off, " + scene + ", " + std::to_string(t) + " thread(s)", {scene, {}, t, false}, {scene, {}, t, true}, steps});
    p.push_back({"1 / 2 threads, " + scene + ", indicators on", {scene, {}, 2, true}, {scene, {}, 1, true}, steps});
  }
  for (const char* n : {"1000", "10000"})
    p.push_back({std::string(n) + " / 10 targets, swarm_10k, 1 thread, indicators on",
                 {"swarm_10k", {"targets.count=10"}, 1, true},
                 {"swarm_10k", {std::string("targets.count=") + n}, 1, true},
                 100});
  return p;
}

// One repetition of a pair: b's seconds over a's (each from placement,
// its steps and, with the indicators, their feed and its finish).
double back_to_back(const Pair& pair, int rep) {
  struct Run {
    const Side& side;
    LoadedScenario scenario;
    WholeRunStart start;
    std::optional<IndicatorFeed> feed;
    double seconds = 0.0;
  };
  auto make = [](const Side& s) {
    auto r = std::make_unique<Run>(Run{s, make_bench_scene(s.scene, s.sets), {}, std::nullopt});
    r->start = start_whole_run(r->scenario, s.threads, s.indicators);
    if (r->start.indicators) r->feed.emplace(*r->start.sim, *r->start.indicators);
    return r;
  };
  const std::unique_ptr<Run> a = make(pair.a), b = make(pair.b);
  using Clock = std::chrono::steady_clock;
  auto whole = [&](Run& r) {
    run_on(r.side.threads == 1 ? single_core : -1);
    for (int k = 0; k < pair.steps; ++k) {
      const auto t0 = Clock::now();
      if (r.feed)
        r.feed->step();
      else
        r.start.sim->step();
      if (k + 1 == pair.steps && r.feed) r.feed->finish();
      r.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
  };
  // (Whole runs back to back, which goes first alternating from one
  // repetition to the next: steps in lockstep would share the caches, and
  // a run of many targets lose the part of them it keeps when alone.)
  whole(rep % 2 == 0 ? *a : *b);
  whole(rep % 2 == 0 ? *b : *a);
  run_on(-1);
  return b->seconds / a->seconds;
}

int paired_main(int reps, const std::string& md_path) {
  choose_single_core("swarm_10k");
  std::ostringstream md;
  md << "| pair (b / a) | steps | median ratio | ratios, " << reps << " pairs |\n|---|---|---|---|\n";
  for (const Pair& pair : paired_runs()) {
    std::vector<double> ratios;
    for (int r = 0; r < reps; ++r) {
      std::cerr << "\r" << pair.what << ": repetition " << r + 1 << " of " << reps << std::flush;
      ratios.push_back(back_to_back(pair, r));
    }
    std::cerr << "\n";
    std::string all;
    for (const double x : ratios) all += (all.empty() ? "" : " / ") + fmt(x, 4);
    md << "| " << pair.what << " | " << pair.steps << " | " << fmt(median(ratios), 4) << " | " << all << " |\n";
  }
  std::cout << md.str();
  if (!md_path.empty()) std::ofstream(md_path) << md.str();
  return 0;
}

// Collects the median of every benchmark while the console shows progress.
class Collector : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> seconds;  // benchmark name -> median seconds per iteration
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median" && r.iterations > 0)
        seconds[r.run_name.function_name] = r.real_accumulated_time / static_cast<double>(r.iterations) /
                                            (r.run_name.function_name.rfind("step/", 0) == 0 ? steps_per_iteration : 1);
    ConsoleReporter::ReportRuns(runs);
  }
};

// Peak resident memory of a child that builds `name` and steps it 5 times
// with 2 threads, in bytes.
double peak_bytes(const std::string& self, const std::string& name) {
  const std::string cmd = self + " --memory " + name;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return 0;
  double bytes = 0;
  if (std::fscanf(p, "%lf", &bytes) != 1) bytes = 0;
  pclose(p);
  return bytes;
}

int memory_child(const std::string& name) {
  Simulation sim(scene_of(name).scene, 1, SimulationOptions{2, NeighbourSearch::grid});
  sim.run(5);
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  std::printf("%.0f\n", static_cast<double>(u.ru_maxrss) * 1024.0);
  return 0;
}

std::string fmt(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace

namespace entrap::bench {
int busy_main(int spinners, int reps, const std::string& markdown, const std::vector<std::string>& commands, const std::string& only);
}

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--memory") == 0) return memory_child(argv[2]);
  int reps = 5, busy = -1;
  std::vector<std::string> commands;
  std::string csv_path = "build/bench-results.csv", md_path, only = ".*";  // (not in the source tree: --csv to keep one)
  bool whole = false, paired = false;
  std::vector<char*> args{argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc)
      reps = std::stoi(argv[++i]);
    else if (a == "--csv" && i + 1 < argc)
      csv_path = argv[++i];
    else if (a == "--markdown" && i + 1 < argc)
      md_path = argv[++i];
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--whole")
      whole = true;
    else if (a == "--paired")
      paired = true;
    else if (a == "--busy" && i + 1 < argc)
      busy = std::stoi(argv[++i]);
    else if (a == "--command" && i + 1 < argc)
      commands.push_back(argv[++i]);
    else
      args.push_back(argv[i]);
  }
  if (paired) return paired_main(reps, md_path);
  if (busy >= 0) return entrap::bench::busy_main(busy, reps, md_path, commands, only);
  // The repetitions of all benchmarks in random order, so that a ratio of
  // two (the grid against the reference, 2 threads against 1) compares
  // medians taken over the same stretch of a shared machine's varying speed.
  static char interleave[] = "--benchmark_enable_random_interleaving=true";
  if (std::none_of(args.begin(), args.end(), [](const char* a) { return std::strstr(a, "random_interleaving") != nullptr; }))
    args.push_back(interleave);
  const std::regex only_re(only);

  // Step benchmarks: every scene at 1 and 2 threads, plus the reference.
  struct Config {
    std::string scene;
    int threads;
    NeighbourSearch search;
    std::string bench;
  };
  std::vector<Config> configs;
  for (const auto& s : bench_scenes()) {
    if (!std::regex_search(s.name, only_re) || (whole && only == ".*")) continue;
    for (const int t : {1, 2}) {
      configs.push_back({s.name, t, NeighbourSearch::grid, "step/" + s.name + "/grid/threads:" + std::to_string(t)});
      if (s.reference)
        configs.push_back({s.name, t, NeighbourSearch::all_pairs, "step/" + s.name + "/all_pairs/threads:" + std::to_string(t)});
    }
  }
  for (const auto& c : configs)
    benchmark::RegisterBenchmark(c.bench.c_str(), bm_step, c.scene, c.threads, c.search)
        ->Repetitions(reps)
        ->ReportAggregatesOnly(true)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  const bool paper_runs = std::regex_search("paper", only_re) && !(whole && only == ".*");
  if (paper_runs) {
    benchmark::RegisterBenchmark("run/paper/no_output", bm_paper_run, false)
        ->Repetitions(reps)
        ->ReportAggregatesOnly(true)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("run/paper/trace", bm_paper_run, true)
        ->Repetitions(reps)
        ->ReportAggregatesOnly(true)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  // Whole runs (with --whole; they take minutes): every scene with the
  // indicators on and off at 1 and 2 threads; the target scenes at 1 thread.
  std::vector<std::pair<std::string, WholeRun>> wholes;
  if (whole)
    for (const WholeRun& w : whole_runs()) {
      const bool targets = w.label.rfind("targets_", 0) == 0;
      for (const int t : {1, 2})
        for (const bool ind : {true, false}) {
          if (targets && (t != 1 || !ind)) continue;
          const std::string name = "whole/" + w.label + "/indicators:" + (ind ? "1" : "0") + "/threads:" + std::to_string(t);
          if (!std::regex_search(name, only_re)) continue;
          wholes.push_back({name, w});
          benchmark::RegisterBenchmark(name.c_str(), bm_whole, w, t, ind)
              ->Repetitions(w.label == "swarm_100k" ? std::max(3, reps / 2) : reps)
              ->ReportAggregatesOnly(true)
              ->Unit(benchmark::kMillisecond)
              ->UseRealTime();
        }
    }
  int bargc = static_cast<int>(args.size());
  benchmark::Initialize(&bargc, args.data());
  choose_single_core("swarm_10k");
  Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  run_on(-1);
  benchmark::Shutdown();

  // Derived table.
  std::ofstream csv(csv_path);
  csv << "scene,agents,obstacles,threads,search,seconds_per_step,agent_steps_per_second,ns_per_agent_step,"
         "speedup_vs_all_pairs,speedup_2_vs_1_threads,cost_vs_swarm_1k,peak_bytes_per_agent\n";
  std::ostringstream md;
  md << "| scene | agents | obstacles | threads | search | s/step | agent-steps/s | ns/agent-step | vs all-pairs | 2 vs 1 thread | cost vs "
        "1k | peak B/agent |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto sec = [&](const std::string& b) {
    auto it = collector.seconds.find(b);
    return it == collector.seconds.end() ? 0.0 : it->second;
  };
  const std::string self = std::filesystem::canonical("/proc/self/exe").string();
  std::map<std::string, double> memory;
  for (const auto& c : configs) {
    const double t = sec(c.bench);
    if (t <= 0) continue;
    const auto& l = scene_of(c.scene);
    const int n = l.scene->agent_count();
    const double ns = 1e9 * t / n;
    // The reference at the same thread count.
    const double ref = sec("step/" + c.scene + "/all_pairs/threads:" + std::to_string(c.threads));
    const double one = sec("step/" + c.scene + "/grid/threads:1");
    const double k1 = sec("step/swarm_1k/grid/threads:" + std::to_string(c.threads));
    const bool grid = c.search == NeighbourSearch::grid;
    if (grid && c.threads == 2 && !memory.count(c.scene)) memory[c.scene] = peak_bytes(self, c.scene) / n;
    const std::string speedup = grid && ref > 0 ? fmt(ref / t) : "";
    const std::string scaling = grid && c.threads == 2 && one > 0 ? fmt(one / t) : "";
    const std::string cost = grid && k1 > 0 ? fmt(ns / (1e9 * k1 / 1000.0)) : "";
    const std::string mem = grid && c.threads == 2 ? fmt(memory[c.scene], 5) : "";
    const char* search = grid ? "grid" : "all_pairs";
    csv << c.scene << ',' << n << ',' << l.scene->obstacles.size() << ',' << c.threads << ',' << search << ',' << t << ',' << n / t << ','
        << ns << ',' << speedup << ',' << scaling << ',' << cost << ',' << mem << '\n';
    md << "| " << c.scene << " | " << n << " | " << l.scene->obstacles.size() << " | " << c.threads << " | " << search << " | " << fmt(t)
       << " | " << fmt(n / t, 3) << " | " << fmt(ns, 3) << " | " << speedup << " | " << scaling << " | " << cost << " | " << mem << " |\n";
  }
  if (paper_runs) {
    md << "\n| paper-two-targets, 1000 steps | median seconds per run |\n|---|---|\n";
    for (const char* b : {"run/paper/no_output", "run/paper/trace"}) {
      csv << b << ",12,0,1,grid," << sec(b) << ",,,,,,\n";
      md << "| " << b << " | " << fmt(sec(b)) << " |\n";
    }
  }
  if (!wholes.empty()) {
    // Whole runs: ns per agent-step, what the indicators add, 2 threads against 1.
    md << "\n| whole run | steps | ns/agent-step | indicators add | 2 vs 1 thread |\n|---|---|---|---|---|\n";
    for (const auto& [name, w] : wholes) {
      const double t = sec(name);
      if (t <= 0) continue;
      const int n = make_bench_scene(w.scene, w.sets).scene->agent_count();
      const double ns = 1e9 * t / (static_cast<double>(n) * w.steps);
      std::string added, scaling;
      if (name.find("/indicators:1/") != std::string::npos) {
        std::string off = name;
        off.replace(off.find("/indicators:1/"), 14, "/indicators:0/");
        if (sec(off) > 0) added = fmt(100.0 * (t / sec(off) - 1.0), 3) + " %";
      }
      if (name.find("/threads:2") != std::string::npos) {
        const std::string one = name.substr(0, name.size() - 1) + "1";
        if (sec(one) > 0) scaling = fmt(sec(one) / t);
      }
      csv << name << ',' << n << ",,,,," << t << ",," << ns << ",,,\n";
      md << "| " << name << " | " << w.steps << " | " << fmt(ns, 3) << " | " << added << " | " << scaling << " |\n";
    }
  }
  std::cout << '\n' << md.str();
  if (!md_path.empty()) std::ofstream(md_path) << md.str();
  std::cerr << "wrote " << csv_path << '\n';
  return 0;
}
