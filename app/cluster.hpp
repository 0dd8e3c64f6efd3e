// Many runs over MPI ranks (mpirun -np K entrap compare|sweep|tune ...).
// Rank 0 runs the command as without MPI; every other rank only serves
// runs: it asks rank 0 for work, runs it on its threads and sends the
// summaries back (dynamic scheduling: runs differ in length). A run is sent
// as its fully resolved scenario (JSON) and seed, so a worker needs nothing
// of the command line. Results are the same bytes as without MPI, for any
// number of ranks: each run depends only on its scenario and seed, and rank
// 0 puts the summaries in job order.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "entrap/runner.hpp"

namespace entrap::app {

class Cluster {
 public:
  // Starts MPI when this process was launched by mpirun (or srun) with more
  // than one rank, and not otherwise. A worker rank serves until rank 0 is
  // done and returns its exit status in `*exit_now`; rank 0 and a process
  // without MPI get nothing there and go on with the command. Prints one
  // line and sets `*exit_now` to 2 when launched with several ranks by a
  // build without MPI.
  static void start(int& argc, char**& argv, std::optional<int>* exit_now);
  // Rank 0: releases the workers and ends MPI (called once the command is done).
  static void finish();
  // More than one rank: run_many's work goes to execute().
  static bool distributed();
  static int ranks();
  // ManyRunsOptions::execute for the ranks (rank 0 computes too, on its threads).
  static std::optional<std::vector<Json>> execute(const std::vector<LoadedScenario>& scenarios, std::int64_t first_seed, std::int64_t seeds,
                                                  const ManyRunsOptions& options);
  // The threads a rank uses for runs when --threads is 0: its share of the
  // node's cores (the cores over the ranks on this node).
  static int default_threads();
};

// `options` with execute set when distributed.
ManyRunsOptions across_ranks(ManyRunsOptions options);

}  // namespace entrap::app
