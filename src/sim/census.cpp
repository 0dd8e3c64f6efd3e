// Stage 2 of the step: the census. Per target, the agents committed to it
// and the agents within the controller's count radius (what the Seq
// decision reads), with the indicators' near, committed and occupied
// sectors in the same pass when they ask; and the pair census phase 1
// takes on the way.
#include <algorithm>
#include <atomic>
#include <limits>

#include "internal/sector_table.hpp"
#include "sim/step_context.hpp"

namespace entrap::stage {

namespace {

// What the target census reads and where it writes (count_targets).
struct TargetCensus {
  const State* s;
  const AgentGrid* g;
  const std::int16_t* table;  // sector_table::table_for(S)
  double bins;                // sector_table::bins_for(S)
  int S;                      // sectors
  double icr2, isr2;          // the indicators' count and sector radii, squared (m^2)
  double cr2;                 // the controller's count radius, squared (m^2)
  double reach;               // the largest of the three radii (m)
  StepWorkspace* w;
};

// Compiled twice on x86-64 with GCC (the wider instruction set chosen at
// load time: the tally's four lanes in one register); the same correctly
// rounded operations either way.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(ENTRAP_NO_CLONES)
#define ENTRAP_CENSUS_ATTRIBUTES [[gnu::target_clones("arch=x86-64-v3", "default")]]
#else
#define ENTRAP_CENSUS_ATTRIBUTES
#endif

// The census of targets [t0, t1): per target, the controller's count and
// the indicators' (near, near and committed, occupied sectors), in one pass
// over the rows of the grid's cells within reach of every radius (each
// test exact, so the wider reach counts the same). Up to 64 sectors a run
// of slots at a time (TargetTally::run), else agent by agent.
ENTRAP_CENSUS_ATTRIBUTES void census_targets(const TargetCensus& c, int t0, int t1) {
  const State& s = *c.s;
  const AgentGrid& g = *c.g;
  StepWorkspace& w = *c.w;
  const int slots = static_cast<int>(s.x.size());
  const bool runs = c.S <= sector_table::TargetTally::most_bits;
  for (int t = t0; t < t1; ++t) {
    const Vec2 p = s.targets[t].position;
    sector_table::TargetTally census(c.table, c.bins, c.S, c.icr2, c.isr2);
    std::int32_t count = 0;
    const int x0 = g.cx(p.x - c.reach), x1 = g.cx(p.x + c.reach);
    for (int yy = g.cy(p.y - c.reach); yy <= g.cy(p.y + c.reach); ++yy) {
      const int from = g.cell_start[yy * g.nx + x0], to = g.cell_start[yy * g.nx + x1 + 1];
      if (runs) {
        census.run(s.x.data(), s.y.data(), s.target.data(), from, to, slots, p, t, c.cr2, count);
      } else {
        for (int q = from; q < to; ++q) {
          const double dx = s.x[q] - p.x, dy = s.y[q] - p.y;
          count += dx * dx + dy * dy < c.cr2;
          census.point({dx, dy}, s.target[q] == t);
        }
      }
    }
    if (runs)
      census.finish_bits();
    else
      census.flush();
    w.targets[t].nearby = c.cr2 > 0.0 ? count : 0;
    w.census_near[t] = census.near;
    w.census_both[t] = census.both;
    w.census_occupied[t] = census.filled;
  }
}

}  // namespace

// The step's per-target reductions: committed agents, and agents within
// the controller's count radius (through the grid's cells near the target).
void count_targets(const StepContext& c) {
  const State& s = c.s;
  StepWorkspace& w = c.w;
  const AgentGrid& g = w.grid;
  const int n = c.n, nt = c.nt;
  const double cr = c.controller.count_radius();
  const double cr2 = cr * cr;
  for (int t = 0; t < nt; ++t)
    w.targets[t] = {t, s.targets[t].position, s.targets[t].velocity, c.scene.target_placement.targets[t].priority, 0, 0};
  // Committed agents per target: four interleaved tallies (index 0 for
  // none), so that neighbouring slots, often committed to the same target,
  // do not wait on one another's increment.
  std::vector<std::int32_t>& tally = w.tally;
  const size_t width = static_cast<size_t>(nt) + 1;
  tally.assign(4 * width, 0);
  for (int k = 0; k < n; ++k) ++tally[(k & 3) * width + static_cast<size_t>(s.target[k] + 1)];
  for (int t = 0; t < nt; ++t)
    w.targets[t].committed = tally[t + 1] + tally[width + t + 1] + tally[2 * width + t + 1] + tally[3 * width + t + 1];
  if (c.census_sectors > 0) {
    // With the target census: the controller's count and the indicators'
    // in one pass (census_targets).
    const int S = c.census_sectors;
    const std::int16_t* table = sector_table::table_for(S).data();
    const double bins = sector_table::bins_for(S);
    const double icr2 = c.census_cr * c.census_cr, isr2 = c.census_sr * c.census_sr;
    const double reach = std::max({cr, c.census_cr, c.census_sr});
    w.census_near.resize(nt);
    w.census_both.resize(nt);
    w.census_occupied.resize(nt);
    w.census_committed.resize(nt);
    for (int t = 0; t < nt; ++t) w.census_committed[t] = w.targets[t].committed;  // (the tally above)
    const TargetCensus job{&s, &g, table, bins, S, icr2, isr2, cr2, reach, &w};
    // (Split between the threads from two targets on, as the indicators
    // split theirs: a few crowded targets are most of the work.)
    if (w.threads > 1 && nt > 1) {
      std::atomic<int> next{0};  // (targets handed out one at a time)
      w.team->run(w.threads, [&](int, int) {
        for (int t; (t = next.fetch_add(1, std::memory_order_relaxed)) < nt;) census_targets(job, t, t + 1);
      });
    } else {
      census_targets(job, 0, nt);
    }
    return;  // (no failures: the census is not taken with them)
  }
  if (!(cr2 > 0.0)) return;
  const bool use_grid = c.use_grid;
  // (Many targets: split between the threads, each target its own count.)
  auto count_one = [&](int t) {
    const Vec2 p = s.targets[t].position;
    int from = 0, to = n;
    std::int32_t count = 0;
    for (int yy = use_grid ? g.cy(p.y - cr) : 0; yy <= (use_grid ? g.cy(p.y + cr) : 0); ++yy) {
      if (use_grid) {
        from = g.cell_start[yy * g.nx + g.cx(p.x - cr)];
        to = g.cell_start[yy * g.nx + g.cx(p.x + cr) + 1];
      }
      for (int q = from; q < to; ++q) {
        const double dx = s.x[q] - p.x, dy = s.y[q] - p.y;
        count += dx * dx + dy * dy < cr2;
      }
    }
    w.targets[t].nearby = count;
  };
  if (w.threads > 1 && nt >= 64) {
    w.team->run(w.threads, [&](int u, int un) {
      for (int t = static_cast<int>(static_cast<std::int64_t>(nt) * u / un); t < static_cast<std::int64_t>(nt) * (u + 1) / un; ++t)
        count_one(t);
    });
  } else {
    for (int t = 0; t < nt; ++t) count_one(t);
  }
  // Failed agents are no longer counted (their target is already -1).
  if (c.failures)
    for (int id = 0; id < n; ++id) {
      if (s.working(id)) continue;
      const int q = s.slot[id];
      for (int t = 0; t < nt; ++t) {
        const double dx = s.x[q] - s.targets[t].position.x, dy = s.y[q] - s.targets[t].position.y;
        w.targets[t].nearby -= dx * dx + dy * dy < cr2;
      }
    }
}

void start_pair_census(StepWorkspace& w, double touch) {
  for (PairTally& t : w.pair_tally) t = {std::numeric_limits<double>::infinity(), 0, touch, touch * touch * (1.0 + 1e-12)};
}

StepCensus step_census(const StepContext& c, double touch) {
  StepWorkspace& w = c.w;
  StepCensus census;
  census.step = c.s.step;
  census.touch = touch;
  if (c.census_sectors > 0) {
    census.near = w.census_near.data();
    census.near_committed = w.census_both.data();
    census.occupied = w.census_occupied.data();
    census.committed = w.census_committed.data();
    census.count_radius = c.census_cr;
    census.sector_radius = c.census_sr;
    census.sectors = c.census_sectors;
  }
  if (c.use_grid) {
    // (The slots were sorted by these cells of these positions this step.)
    census.cell_start = w.grid.cell_start.data();
    census.nx = w.grid.nx;
    census.ny = w.grid.ny;
    census.inv_w = w.grid.inv_w;
    census.inv_h = w.grid.inv_h;
  }
  if (c.census) {
    // Exact when the closest pair met is within the range (then every
    // closer pair was a pair of neighbours) and so is every touching one.
    double low2 = std::numeric_limits<double>::infinity();
    std::int64_t twice = 0;
    for (const PairTally& t : w.pair_tally) {
      low2 = std::min(low2, t.low2);
      twice += t.touching2;
    }
    const double near2 = w.pair_tally[0].near2;
    census.exact = low2 < c.range2 && near2 <= c.range2;
    census.min_distance = std::sqrt(low2);
    census.touching = static_cast<int>(twice / 2);
  }
  return census;
}

}  // namespace entrap::stage
