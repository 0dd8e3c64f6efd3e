// Stage 1 of the step: the grid, the slots sorted by cell, and the
// neighbour search that phase 1 runs for every agent (with the pair census
// it can take on the way).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "entrap/scene.hpp"
#include "entrap/simulation.hpp"
#include "entrap/state.hpp"
#include "internal/large_pages.hpp"
#include "sim/parallel.hpp"

namespace entrap::stage {

// Below this many agents the grid costs more than it saves.
constexpr int small_swarm = 64;

// A uniform grid over the arena (cells one range high, half a range wide; the
// neighbour search scans three rows, each over the cells within one range of
// the agent in x). Every step the state's slots are re-sorted
// by cell (a stable counting sort), so a cell's agents occupy consecutive
// slots; since agents move little between steps, the permutation is close to
// the identity and the sort itself stays cache friendly.
struct AgentGrid {
  static constexpr int column_split = 2;  // cells per range in x
  double inv_w = 1.0, inv_h = 1.0;        // 1 / cell width, 1 / cell height
  double range = 0.0;                     // the neighbour range the cells are made for
  int nx = 1, ny = 1;
  // (The per-agent and per-cell arrays in large pages: fewer page faults
  // when a run starts.)
  LargeVector<std::int32_t> cell_start;         // nx*ny + 1 slot offsets
  LargeVector<std::int32_t> cell_of;            // cell of each (old) slot
  std::vector<LargeVector<std::int32_t>> fill;  // per thread: counts, then cursors, per cell
  LargeVector<std::int32_t> perm;               // new slot -> old slot
  LargeVector<std::uint64_t> key;               // (cell, id) of each new slot
  bool cells_known = false;                     // cell_of holds the current positions' cells

  void configure(const Arena& arena, double reach, int agents) {
    // Cells as high as the range and half as wide (a row's scan then spans
    // 2.5 ranges, not 3), and not many more cells than agents.
    range = reach;
    double h = std::max(reach, 1e-6), w = h / column_split;
    const double max_cells = 2.0 * column_split * agents + 16.0;
    if (arena.width * arena.height / (w * h) > max_cells) {
      const double grow = std::sqrt(arena.width * arena.height / (w * h) / max_cells);
      w *= grow;
      h *= grow;
    }
    inv_w = 1.0 / w;
    inv_h = 1.0 / h;
    nx = std::max(1, static_cast<int>(std::ceil(arena.width * inv_w)));
    ny = std::max(1, static_cast<int>(std::ceil(arena.height * inv_h)));
    cell_start.assign(static_cast<size_t>(nx) * ny + 1, 0);
    cell_of.resize(agents);
    perm.resize(agents);
    key.resize(agents);
    cells_known = false;
  }

  // (The clamp the census' cell view uses too: the indicators' queries
  // rely on it being this one.)
  int cx(double px) const { return StepCensus::clamp_index(px * inv_w, nx); }
  int cy(double py) const { return StepCensus::clamp_index(py * inv_h, ny); }
  int cell(double px, double py) const { return cy(py) * nx + cx(px); }
  // The canonical order of neighbours: by cell (row-major), then by id.
  static std::uint64_t key_of(int cell, std::int32_t id) {
    return (static_cast<std::uint64_t>(cell) << 32) | static_cast<std::uint32_t>(id);
  }
  std::uint64_t order_key(Vec2 p, std::int32_t id) const { return key_of(cell(p.x, p.y), id); }
};

// Scratch arrays for applying a permutation to the state.
struct Reorder {
  std::vector<double> x, y, vx, vy, memory, heading;
  std::vector<std::int32_t> target, id;
};

// One thread's share of the pair census (one cache line each).
struct alignas(64) PairTally {
  double low2 = std::numeric_limits<double>::infinity();  // smallest squared distance met, m^2
  std::int64_t touching2 = 0;                             // pairs closer than touch, each met twice
  double touch = 0.0, near2 = 0.0;                        // touch, m; a little above its square, m^2
};

// Adds the pairs of an agent at p and its neighbours nb[0 .. m - 1] to a
// thread's pair census: squared distances as the search computes them; a
// pair below the thread's closest so far or touching is rare, so the branch
// costs little more than its compare, and no chain of minima runs through
// the loop.
inline void census_of(const NeighbourView* nb, size_t m, Vec2 p, PairTally& tally) {
  double low2 = tally.low2, limit = std::max(low2, tally.near2);
  for (size_t j = 0; j < m; ++j) {
    const double dx = nb[j].position.x - p.x, dy = nb[j].position.y - p.y;
    const double d2 = dx * dx + dy * dy;
    if (d2 < limit) [[unlikely]] {
      low2 = std::min(low2, d2);
      if (d2 < tally.near2) tally.touching2 += std::sqrt(d2) < tally.touch;
      limit = std::max(low2, tally.near2);
    }
  }
  tally.low2 = low2;
}
// Only the touching pairs of an agent at p and its neighbours (for an agent
// whose closest neighbour is closer than the touch).
inline void touching_of(const NeighbourView* nb, size_t m, Vec2 p, PairTally& tally) {
  for (size_t j = 0; j < m; ++j) {
    const double dx = nb[j].position.x - p.x, dy = nb[j].position.y - p.y;
    const double d2 = dx * dx + dy * dy;
    if (d2 < tally.near2) tally.touching2 += std::sqrt(d2) < tally.touch;
  }
}

// Writes agent k's neighbours (the agents closer than `range2`'s root, in
// the canonical order) to buffer[offset...], growing the buffer as needed
// (it never shrinks: no allocation once warm), and returns their number.
// Three searches: the grid's three rows of cells; every slot of a small swarm (slots
// in id order); the all-pairs reference of a gridded swarm.
// With Census, the neighbours also go to the thread's pair tally: the
// smallest squared distance to another agent, and the agents closer than
// the census' touch (each pair met from both ends).
template <bool Census = false>
size_t gather_neighbours(const State& s, const AgentGrid& g, std::vector<std::uint64_t>& keys, int k, bool use_grid, bool keyed,
                         double range2, std::vector<NeighbourView>& buffer, size_t offset, PairTally* tally = nullptr) {
  const int n = s.agent_count();
  const Vec2 p = s.position(k);
  // The slot ranges to scan: three rows of the cells within a range in x, or everything.
  int ranges[3][2] = {{0, n}, {0, 0}, {0, 0}};
  int rows = 1;
  if (use_grid) {
    const int cy = g.cy(p.y);
    // Every agent within the range is within the range in x (the squared
    // test cannot pass otherwise), and cx is monotonic.
    const int x0 = g.cx(p.x - g.range), x1 = g.cx(p.x + g.range);
    rows = 0;
    for (int yy = std::max(0, cy - 1); yy <= std::min(g.ny - 1, cy + 1); ++yy, ++rows) {
      ranges[rows][0] = g.cell_start[yy * g.nx + x0];
      ranges[rows][1] = g.cell_start[yy * g.nx + x1 + 1];
    }
  }
  size_t candidates = 0;
  for (int r = 0; r < rows; ++r) candidates += ranges[r][1] - ranges[r][0];
  if (buffer.size() < offset + candidates + 1) buffer.resize(2 * (offset + candidates) + 1);
  NeighbourView* out = buffer.data() + offset;
  size_t m = 0;
  if (use_grid || !keyed) {
    // The grid's slots run by cell and by id within a cell, and the scan
    // visits cells in row-major order: the canonical order as it comes.
    // (Small swarms keep their slots in id order and scan them all.)
    // Branch-free: every candidate is copied, and kept when in range
    // (about a third are; a branch on it would mispredict often).
    // (The agent itself is left out by scanning around its slot. The
    // census' smallest squared distance is over every candidate: each is
    // a pair of agents.)
    double low2 = std::numeric_limits<double>::infinity();
    auto scan = [&](int a, int b) {
      for (int q = a; q < b; ++q) {
        const double dx = s.x[q] - p.x, dy = s.y[q] - p.y;
        const double d2 = dx * dx + dy * dy;
        out[m] = {{s.x[q], s.y[q]}, {s.vx[q], s.vy[q]}, s.id[q], s.target[q]};
        m += static_cast<size_t>(d2 < range2);
        if constexpr (Census) low2 = std::min(low2, d2);
      }
    };
    for (int r = 0; r < rows; ++r) {
      const int a = ranges[r][0], b = ranges[r][1];
      if (k >= a && k < b) {
        scan(a, k);
        scan(k + 1, b);
      } else {
        scan(a, b);
      }
    }
    if constexpr (Census) {
      tally->low2 = std::min(tally->low2, low2);
      if (low2 < tally->near2) touching_of(out, m, p, *tally);
    }
  } else {
    // The all-pairs reference of a gridded swarm: a tight scan for the
    // neighbours, then insertion by (cell, id) among them.
    if (keys.size() < static_cast<size_t>(n) + 1) keys.resize(static_cast<size_t>(n) + 1);
    std::uint64_t* ks = keys.data();
    for (int q = 0; q < n; ++q) {
      const double dx = s.x[q] - p.x, dy = s.y[q] - p.y;
      ks[m] = static_cast<std::uint64_t>(q);
      m += static_cast<size_t>((dx * dx + dy * dy < range2) & (q != k));
    }
    for (size_t j = 0; j < m; ++j) {
      const int q = static_cast<int>(ks[j]);
      const std::uint64_t key = g.order_key({s.x[q], s.y[q]}, s.id[q]);
      const NeighbourView cur{{s.x[q], s.y[q]}, {s.vx[q], s.vy[q]}, s.id[q], s.target[q]};
      size_t b = j;
      for (; b > 0 && ks[b - 1] > key; --b) {
        out[b] = out[b - 1];
        ks[b] = ks[b - 1];
      }
      out[b] = cur;
      ks[b] = key;
    }
    if constexpr (Census) census_of(out, m, p, *tally);
  }
  return m;
}

// Sorts the slots of `s` by grid cell, and by id within a cell, and fills
// g.cell_start: a counting sort, in parallel. Each thread counts and
// scatters its own range of slots (agents seldom change cells, so that is
// mostly the range it moved last step and moves again in this one); thread
// t's agents go after those of threads before it within a cell. An
// insertion sort then puts the ids in order within each cell (the counting
// sort kept the old order, so only agents that changed cells are out of
// place). The order is (cell, id) whatever the thread count.
void sort_slots(ThreadTeam& pool, State& s, AgentGrid& g, Reorder& r, int mem, int threads, const Balance& balance, int align);

}  // namespace entrap::stage
