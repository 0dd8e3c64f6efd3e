#include "cluster.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "entrap/scenario.hpp"
#include "entrap/simulation.hpp"

#ifdef ENTRAP_HAVE_MPI
#include <mpi.h>
#endif

namespace entrap::app {

namespace {

// Started by an MPI process manager (mpirun, or srun with PMI or PMIx).
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

// The number of ranks the process manager says, when it says (1: unknown or none).
[[maybe_unused]] int launched_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* s = std::getenv(v)) return std::max(1, std::atoi(s));
  return 1;
}

[[maybe_unused]] int launched_rank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* s = std::getenv(v)) return std::atoi(s);
  return 0;
}

#ifdef ENTRAP_HAVE_MPI
enum Tag : int { tag_request = 1, tag_work = 2, tag_result = 3, tag_stop = 4 };

bool active = false;
int rank = 0, size = 1;
std::vector<int> idle;       // workers whose request is not answered yet
std::vector<bool> released;  // workers sent tag_stop

void send_text(const std::string& s, int to, int tag) { MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD); }

std::string receive_text(const MPI_Status& probed) {
  int n = 0;
  MPI_Get_count(&probed, MPI_CHAR, &n);
  std::string s(static_cast<size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return s;
}

// A worker: asks for work, runs it, sends it back, until told to stop.
int serve() {
  std::map<std::string, LoadedScenario> scenarios;  // by their resolved text
  send_text("", 0, tag_request);
  for (;;) {
    MPI_Status st;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    const std::string msg = receive_text(st);
    if (st.MPI_TAG == tag_stop) break;
    const Json work = Json::parse(msg);
    const Json& jobs = work["jobs"];
    if (scenarios.size() > 64) scenarios.clear();
    std::vector<const LoadedScenario*> of(jobs.size());
    for (size_t i = 0; i < jobs.size(); ++i) {
      const std::string& text = work["scenarios"][jobs[i][1].get<size_t>()].get_ref<const std::string&>();
      auto it = scenarios.find(text);
      if (it == scenarios.end()) it = scenarios.emplace(text, parse_scenario(text, "run sent by rank 0")).first;
      of[i] = &it->second;
    }
    Json out = Json::array();
    std::vector<Json> results(jobs.size());
    const int threads = work["threads"].get<int>() > 0 ? work["threads"].get<int>() : Cluster::default_threads();
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(jobs.size()); ++i) {
      try {
        results[i] = {{"summary", run_one(*of[i], jobs[i][2].get<std::uint64_t>())}};
      } catch (const std::exception& e) {
        results[i] = {{"error", e.what()}};
      }
    }
    for (size_t i = 0; i < jobs.size(); ++i) out.push_back({jobs[i][0], results[i]});
    send_text(out.dump(), 0, tag_result);  // and asks for more
  }
  MPI_Finalize();
  return 0;
}
#endif

}  // namespace

int Cluster::default_threads() {
  int local = 1;
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE"})
    if (const char* s = std::getenv(v)) {
      local = std::max(1, std::atoi(s));
      break;
    }
  if (!Cluster::distributed()) local = 1;
  return std::max(1, resolve_threads(0) / local);
}

#ifdef ENTRAP_HAVE_MPI

void Cluster::start(int& argc, char**& argv, std::optional<int>* exit_now) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size <= 1) {
    MPI_Finalize();
    return;
  }
  active = true;
  released.assign(static_cast<size_t>(size), false);
  if (rank != 0) *exit_now = serve();
}

void Cluster::finish() {
  if (!active || rank != 0) return;
  // Every worker has one message on its way or answered-for: take it, answer stop.
  for (int w = 1; w < size; ++w) {
    if (released[w]) continue;
    const bool waiting = std::find(idle.begin(), idle.end(), w) != idle.end();
    if (!waiting) {
      MPI_Status st;
      MPI_Probe(w, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
      (void)receive_text(st);
    }
    send_text("", w, tag_stop);
    released[w] = true;
  }
  idle.clear();
  active = false;
  MPI_Finalize();
}

bool Cluster::distributed() { return active; }
int Cluster::ranks() { return active ? size : 1; }

std::optional<std::vector<Json>> Cluster::execute(const std::vector<LoadedScenario>& scenarios, std::int64_t first_seed, std::int64_t seeds,
                                                  const ManyRunsOptions& options) {
  const std::int64_t total = static_cast<std::int64_t>(scenarios.size()) * seeds;
  std::vector<Json> results(total);
  std::vector<std::string> errors(total);
  std::deque<std::int64_t> pending;
  std::int64_t done = 0;
  std::mutex m;
  for (std::int64_t j = 0; j < total; ++j) {
    if (std::optional<Json> known = options.cached ? options.cached(j) : std::nullopt) {
      results[j] = std::move(*known);
      ++done;
    } else {
      pending.push_back(j);
    }
  }
  if (options.progress && done > 0) options.progress(done, total);
  std::vector<std::string> texts;
  for (const auto& s : scenarios) texts.push_back(s.resolved.dump());
  bool stopped = false;
  std::int64_t in_flight = 0;  // jobs sent to workers, not back yet

  // One result in: kept, reported (under the lock).
  const auto take = [&](std::int64_t j, Json r, std::string error) {
    if (error.empty()) {
      results[j] = std::move(r);
      if (options.finished) options.finished(j, results[j]);
    } else {
      errors[j] = std::move(error);
    }
    ++done;
    if (options.progress) options.progress(done, total);
  };

  // Rank 0 runs jobs too, on its threads; its main thread only talks to the workers.
  const int local = options.threads > 0 ? options.threads : default_threads();
  std::vector<std::thread> pool;
  for (int t = 0; t < local; ++t)
    pool.emplace_back([&] {
      for (;;) {
        std::int64_t j;
        {
          const std::lock_guard<std::mutex> lock(m);
          if (pending.empty() || stopped) return;
          j = pending.front();
          pending.pop_front();
        }
        Json r;
        std::string error;
        try {
          r = run_one(scenarios[j / seeds], static_cast<std::uint64_t>(first_seed + j % seeds));
        } catch (const std::exception& e) {
          error = e.what();
        }
        const std::lock_guard<std::mutex> lock(m);
        take(j, std::move(r), std::move(error));
      }
    });

  // A chunk of jobs for an idle worker, small enough to share the tail.
  const auto give = [&](int w) {
    Json work;
    work["threads"] = options.threads;
    work["jobs"] = Json::array();
    work["scenarios"] = Json::array();
    std::map<std::int64_t, size_t> sent;  // scenario index -> position in "scenarios"
    const std::int64_t chunk = std::clamp<std::int64_t>(static_cast<std::int64_t>(pending.size()) / (4 * size), 1, 64);
    for (std::int64_t k = 0; k < chunk && !pending.empty(); ++k) {
      const std::int64_t j = pending.back();  // from the back: the local threads take the front
      pending.pop_back();
      const std::int64_t c = j / seeds;
      auto it = sent.find(c);
      if (it == sent.end()) {
        it = sent.emplace(c, work["scenarios"].size()).first;
        work["scenarios"].push_back(texts[c]);
      }
      work["jobs"].push_back({j, it->second, first_seed + j % seeds});
      ++in_flight;
    }
    send_text(work.dump(), w, tag_work);
  };

  for (;;) {
    {
      const std::lock_guard<std::mutex> lock(m);
      if (!stopped && options.stop && options.stop()) {
        stopped = true;
        pending.clear();
      }
      while (!idle.empty() && !pending.empty() && !stopped) {
        give(idle.back());
        idle.pop_back();
      }
      if (in_flight == 0 && (pending.empty() || stopped) && (done == total || stopped)) break;
    }
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    const std::string msg = receive_text(st);
    const std::lock_guard<std::mutex> lock(m);
    if (st.MPI_TAG == tag_result) {
      for (const Json& item : Json::parse(msg)) {
        const std::int64_t j = item[0].get<std::int64_t>();
        --in_flight;
        if (item[1].contains("error"))
          take(j, Json(), item[1]["error"].get<std::string>());
        else
          take(j, item[1]["summary"], "");
      }
    }
    idle.push_back(st.MPI_SOURCE);
  }
  for (auto& t : pool) t.join();
  if (stopped) return std::nullopt;
  for (std::int64_t j = 0; j < total; ++j)
    if (!errors[j].empty())
      throw ScenarioError(scenarios[j / seeds].source, 0, 0, "", "seed " + std::to_string(first_seed + j % seeds) + ": " + errors[j]);
  return results;
}

#else

void Cluster::start(int&, char**&, std::optional<int>* exit_now) {
  if (!launched_by_mpi() || launched_ranks() <= 1) return;
  if (launched_rank() == 0)
    std::fprintf(stderr,
                 "entrap: launched as %d MPI ranks, but this entrap was built without MPI (install libopenmpi-dev and openmpi-bin, "
                 "then rebuild); run it without mpirun\n",
                 launched_ranks());
  *exit_now = 2;
}
void Cluster::finish() {}
bool Cluster::distributed() { return false; }
int Cluster::ranks() { return 1; }
std::optional<std::vector<Json>> Cluster::execute(const std::vector<LoadedScenario>& scenarios, std::int64_t first_seed, std::int64_t seeds,
                                                  const ManyRunsOptions& options) {
  ManyRunsOptions o = options;
  o.execute = nullptr;
  return run_many(scenarios, first_seed, seeds, o);
}

#endif

ManyRunsOptions across_ranks(ManyRunsOptions options) {
  if (Cluster::distributed()) options.execute = &Cluster::execute;
  return options;
}

}  // namespace entrap::app
