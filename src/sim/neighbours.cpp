// Stage 1 of the step: the slots sorted by grid cell (neighbours.hpp has
// the grid and the neighbour search).
#include "sim/neighbours.hpp"

#include <algorithm>

namespace entrap::stage {

void sort_slots(ThreadTeam& pool, State& s, AgentGrid& g, Reorder& r, int mem, int threads, const Balance& balance, int align) {
  const int n = s.agent_count();
  const int cells = static_cast<int>(g.cell_start.size()) - 1;
  const int team = threads <= 1 || n < 256 * threads ? 1 : threads;
  if (static_cast<int>(g.fill.size()) < team) g.fill.resize(team);
  for (int t = 0; t < team; ++t) g.fill[t].resize(cells);
  std::int64_t partial[64] = {};
  int first_cell[64], last_cell[64];  // per thread: the cells its agents are in
  const bool cells_known = g.cells_known;
  g.cells_known = false;
  // (The body may call pool.barrier().)
  pool.run(std::min(team, 64), [&](int t, int tn) {
    // The balance's runs of slots (equal runs if the team is not the one
    // the balance is for).
    const bool balanced = tn == static_cast<int>(balance.share.size());
    auto slot_bound = [&](int u) {
      return balanced ? balance.bound(u, n, align) : static_cast<int>(static_cast<std::int64_t>(n) * u / tn);
    };
    const int lo = slot_bound(t), hi = slot_bound(t + 1);
    std::int32_t* count = g.fill[t].data();
    // The cells (from the last step's moves, else now) and their counts.
    if (!cells_known)
      for (int k = lo; k < hi; ++k) g.cell_of[k] = g.cell(s.x[k], s.y[k]);
    // Only the thread's own span of cells is counted in (and later read):
    // the other threads' counts stay in their own caches.
    int c_min = tn == 1 ? 0 : cells, c_max = tn == 1 ? cells - 1 : -1;
    for (int k = tn == 1 ? hi : lo; k < hi; ++k) {
      c_min = std::min(c_min, g.cell_of[k]);
      c_max = std::max(c_max, g.cell_of[k]);
    }
    first_cell[t] = c_min;
    last_cell[t] = c_max;
    if (c_min <= c_max) std::fill(count + c_min, count + c_max + 1, 0);
    for (int k = lo; k < hi; ++k) ++count[g.cell_of[k]];
    pool.barrier();
    // Each thread's cells: from the cell of its first slot (so mostly those
    // of its own agents), kept in increasing order.
    int c_lo = 0, c_hi = cells;
    for (int u = 1, c = 0; u <= tn; ++u) {
      const int b = slot_bound(u);
      const int next = u == tn ? cells : std::max(c, b < n ? g.cell_of[b] : cells);
      if (u == t) c_lo = next;
      if (u == t + 1) c_hi = next;
      c = next;
    }
    // Offsets: this thread's cells, after the cells before them.
    std::int64_t sum = 0;
    for (int u = 0; u < tn; ++u)
      for (int c = std::max(c_lo, first_cell[u]); c < std::min(c_hi, last_cell[u] + 1); ++c) sum += g.fill[u][c];
    partial[t] = sum;
    pool.barrier();
    std::int32_t at = 0;
    for (int u = 0; u < t; ++u) at += static_cast<std::int32_t>(partial[u]);
    for (int c = c_lo; c < c_hi; ++c) {
      g.cell_start[c] = at;
      for (int u = 0; u < tn; ++u) {
        if (c < first_cell[u] || c > last_cell[u]) continue;
        const std::int32_t m = g.fill[u][c];
        g.fill[u][c] = at;
        at += m;
      }
    }
    if (t == tn - 1) g.cell_start[cells] = n;
    pool.barrier();
    // The scatter, with each new slot's (cell, id) key.
    for (int k = lo; k < hi; ++k) {
      const int to = count[g.cell_of[k]]++;
      g.perm[to] = k;
      g.key[to] = AgentGrid::key_of(g.cell_of[k], s.id[k]);
    }
    pool.barrier();
    // Ids ascending within each cell of this thread's cells.
    for (int a = g.cell_start[c_lo] + 1; a < g.cell_start[c_hi]; ++a) {
      if (g.key[a] >= g.key[a - 1]) continue;
      const std::uint64_t key = g.key[a];
      const std::int32_t k = g.perm[a];
      const int first = g.cell_start[key >> 32];
      int b = a;
      for (; b > first && g.key[b - 1] > key; --b) {
        g.key[b] = g.key[b - 1];
        g.perm[b] = g.perm[b - 1];
      }
      g.key[b] = key;
      g.perm[b] = k;
    }
    pool.barrier();
    // Moving the data: each thread its range of new slots.
    for (int to = lo; to < hi; ++to) {
      const int k = g.perm[to];
      r.x[to] = s.x[k];
      r.y[to] = s.y[k];
      r.vx[to] = s.vx[k];
      r.vy[to] = s.vy[k];
      r.target[to] = s.target[k];
      r.id[to] = s.id[k];
      if (!s.heading.empty()) r.heading[to] = s.heading[k];
      for (int j = 0; j < mem; ++j) r.memory[static_cast<size_t>(to) * mem + j] = s.memory[static_cast<size_t>(k) * mem + j];
    }
  });
  s.x.swap(r.x);
  s.y.swap(r.y);
  s.vx.swap(r.vx);
  s.vy.swap(r.vy);
  s.target.swap(r.target);
  s.id.swap(r.id);
  s.memory.swap(r.memory);
  if (!s.heading.empty()) s.heading.swap(r.heading);
  // The slot of each id (serially: the writes land anywhere in the array).
  for (int to = 0; to < n; ++to) s.slot[static_cast<std::uint32_t>(g.key[to])] = to;
}

}  // namespace entrap::stage
