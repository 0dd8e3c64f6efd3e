#include "entrap/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <new>
#include <numbers>
#include <stdexcept>

#include "entrap/large_pages.hpp"
#include "internal/lanes.hpp"
#include "internal/sector_table.hpp"
#include "internal/team_governor.hpp"
#include "internal/thread_team.hpp"

namespace entrap {

namespace {

// Below this many agents the grid costs more than it saves.
constexpr int small_swarm = 64;

// Agents whose commands are asked of the controller at once.
constexpr int command_batch = 16;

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

// How the slots are split between the threads: one run of consecutive
// slots each (whole batches of commands), in shares that follow how fast each
// thread went in the last steps' phase 1, since the cores of a shared machine
// need not be equally fast. Only the speed depends on the split: every slot
// writes its own entries, whichever thread computes them.
struct Balance {
  std::vector<double> share;    // per thread; they sum to 1
  std::vector<double> seconds;  // per thread: its last phase 1, s

  void configure(int threads) {
    share.assign(threads, 1.0 / threads);
    seconds.assign(threads, 0.0);
  }
  // The first of thread t's items out of n, items coming in groups of
  // `align` (t = threads gives n).
  int bound(int t, int n, int align) const {
    if (t <= 0) return 0;
    if (t >= static_cast<int>(share.size())) return n;
    double cumulative = 0.0;
    for (int u = 0; u < t; ++u) cumulative += share[u];
    const int groups = (n + align - 1) / align;
    return std::min(n, align * static_cast<int>(groups * cumulative));
  }
  // New shares from the last phase 1's times: in proportion to each
  // thread's speed, halfway from the old ones (timing noise evens out).
  void adapt() {
    const int threads = static_cast<int>(share.size());
    double total = 0.0;  // the threads' speeds, in shares per second
    for (int t = 0; t < threads; ++t) {
      if (!(seconds[t] > 0.0)) return;
      total += share[t] / seconds[t];
    }
    double sum = 0.0;
    for (int t = 0; t < threads; ++t) {
      share[t] = std::clamp(0.5 * share[t] + 0.5 * share[t] / seconds[t] / total, 0.2 / threads, 1.0);
      sum += share[t];
    }
    for (double& v : share) v /= sum;
  }
};

// Runs body(k, thread) for k in [0, n), each k standing for `agents_per_k`
// agents: on the calling thread when threads is 1 or the swarm is small
// (under 256 agents per thread a region costs more than it saves), else on
// `threads` threads of `team`, each over its run of the balance (slots in
// groups of `align`). With `timed`, each thread's time goes to the balance.
template <class Body>
void parallel_for(ThreadTeam& team, int threads, int n, int agents_per_k, Balance& balance, int align, Body&& body, bool timed = false) {
  if (threads <= 1 || static_cast<std::int64_t>(n) * agents_per_k < 256 * threads) {
    for (int k = 0; k < n; ++k) body(k, 0);
    return;
  }
  team.run(threads, [&](int tid, int) {
    const auto start = timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
    const int from = balance.bound(tid, n, align), to = balance.bound(tid + 1, n, align);
    for (int k = from; k < to; ++k) body(k, tid);
    if (timed) balance.seconds[tid] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  });
}

// Sorts the slots of `s` by grid cell, and by id within a cell, and fills
// g.cell_start: a counting sort, in parallel. Each thread counts and
// scatters its own range of slots (agents seldom change cells, so that is
// mostly the range it moved last step and moves again in this one); thread
// t's agents go after those of threads before it within a cell. An
// insertion sort then puts the ids in order within each cell (the counting
// sort kept the old order, so only agents that changed cells are out of
// place). The order is (cell, id) whatever the thread count.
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

// The sensing model's packet of this step: every pose as the tracker
// measures it now (noise from the step's own stream, agents in id order,
// then targets).
void record_packet(const Scene& scene, State& s) {
  const SensingModel& m = scene.sensing;
  PoseSnapshot& p = s.sensed[static_cast<size_t>(s.step) % s.sensed.size()];
  const int n = s.agent_count();
  const int nt = static_cast<int>(s.targets.size());
  for (auto* v : {&p.x, &p.y, &p.vx, &p.vy}) v->resize(n);
  p.target.resize(n);
  p.heading.resize(s.heading.size());
  Rng rng = event_rng(s.seed, stream_pose_noise, 0, s.step);
  const double sd = m.position_noise, hd = m.heading_noise;
  for (int i = 0; i < n; ++i) {
    const int k = s.slot[i];
    p.x[i] = s.x[k] + (sd > 0.0 ? sd * rng.normal() : 0.0);
    p.y[i] = s.y[k] + (sd > 0.0 ? sd * rng.normal() : 0.0);
    p.vx[i] = s.vx[k];
    p.vy[i] = s.vy[k];
    p.target[i] = s.target[k];
    if (!s.heading.empty()) p.heading[i] = wrap_angle(s.heading[k] + (hd > 0.0 ? hd * rng.normal() : 0.0));
  }
  p.targets.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const Vec2 c = s.targets[t].position + (sd > 0.0 ? Vec2{sd * rng.normal(), sd * rng.normal()} : Vec2{});
    p.targets[t] = {t, c, s.targets[t].velocity, scene.target_placement.targets[t].priority, 0, 0};
  }
  complete_packet(scene, p);
}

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

}  // namespace

void complete_packet(const Scene& scene, PoseSnapshot& p) {
  const Controller& controller = *scene.controller;
  const int n = static_cast<int>(p.x.size());
  const int nt = static_cast<int>(p.targets.size());
  const double cr2 = controller.count_radius() * controller.count_radius();
  for (int t = 0; t < nt; ++t) {
    TargetView& v = p.targets[t];
    v.committed = v.nearby = 0;
    for (int i = 0; i < n; ++i) {
      v.committed += p.target[i] == t;
      if (cr2 > 0.0) v.nearby += norm2(Vec2{p.x[i], p.y[i]} - v.position) < cr2;
    }
  }
  p.step_values.resize(controller.step_values_size(nt));
  controller.prepare_step(scene, p.targets, p.step_values);
}

Command command_from_packet(const Scene& scene, const PoseSnapshot& pk, int self, int own_target, std::span<const double> memory,
                            std::span<double> next_memory, std::vector<NeighbourView>& buffer) {
  const Controller& controller = *scene.controller;
  const int n = static_cast<int>(pk.x.size());
  const double range = controller.sensing_range();
  const double range2 = range * range;
  const Vec2 p{pk.x[self], pk.y[self]};
  if (buffer.size() < static_cast<size_t>(n)) buffer.resize(n);
  size_t m = 0;
  for (int j = 0; j < n; ++j) {
    const Vec2 q{pk.x[j], pk.y[j]};
    if (j == self || !(norm2(q - p) < range2)) continue;
    buffer[m++] = {q, {pk.vx[j], pk.vy[j]}, j, pk.target[j]};
  }
  const Observation obs{self,
                        p,
                        {pk.vx[self], pk.vy[self]},
                        own_target,
                        std::span<const NeighbourView>(buffer.data(), m),
                        pk.targets,
                        &scene,
                        memory,
                        pk.step_values};
  Command cmd = controller.command(obs, next_memory);
  if (cmd.target < 0 || cmd.target >= static_cast<int>(pk.targets.size())) cmd.target = -1;
  return cmd;
}

namespace {

// What the step keeps between steps so that it allocates nothing: per-slot
// scratch, per-thread buffers and counters, the grid and the balance.
struct StepWorkspace {
  LargeVector<Vec2> desired;              // by slot
  std::vector<std::int32_t> next_target;  // by slot (swapped with the state's)
  std::vector<double> next_memory;        // by slot
  std::vector<double> seen_heading;       // by slot: the measured heading (differential model with sensing)
  std::vector<std::int32_t> next_age;     // by id: packet ages (sensing model)
  std::vector<TargetView> targets;
  std::vector<double> step_values;                     // the controller's prepare_step() output
  std::vector<std::int32_t> tally;                     // committed-agent counts per target
  std::vector<std::vector<NeighbourView>> neighbours;  // one buffer per thread
  std::vector<std::vector<std::uint64_t>> keys;        // per thread: order keys of the all-pairs reference
  std::vector<std::int64_t> contacts, held, warnings;  // one counter per thread
  std::vector<double> penetration;                     // per thread: the largest avoided, m
  std::vector<PairTally> pair_tally;                   // per thread: the pair census (when taken)
  std::vector<std::int32_t> census_near, census_both, census_occupied, census_committed;  // per target: the target census (when taken)
  // Local information and failures (commands_extended): the step's
  // communication links, and per thread the targets an agent knows, their
  // step values (cached for the lists met this step) and BFS scratch.
  CommLinks links;
  struct KnownCache {
    static constexpr size_t size = 16;  // lists kept (then the oldest is replaced)
    std::int64_t step = -1;
    size_t next = 0;  // the entry replaced next once full
    std::vector<std::vector<TargetView>> lists;
    std::vector<std::vector<double>> values;
  };
  std::vector<std::vector<TargetView>> known;
  std::vector<KnownCache> known_cache;
  std::vector<std::vector<std::int32_t>> scratch;
  AgentGrid grid;
  Reorder reorder;
  Balance balance;
  int threads = 1;  // this step's team (governor.team(), at most the threads asked for)
  int full_threads = 1;
  TeamGovernor governor;
  std::shared_ptr<ThreadTeam> team;  // full_threads threads, shared with the indicators (IndicatorFeed)
};

}  // namespace

struct Simulation::Workspace : StepWorkspace {};

int resolve_threads(int requested) { return std::max(1, requested <= 0 ? available_cores().usable : std::min(requested, 255)); }

Simulation::Simulation(std::shared_ptr<const Scene> scene, std::uint64_t seed, SimulationOptions options)
    : scene_(std::move(scene)), options_(options), state_(initial_state(*scene_, seed)), work_(std::make_unique<Workspace>()) {
  const int n = state_.agent_count();
  Workspace& w = *work_;
  w.threads = resolve_threads(options_.threads);
  w.full_threads = w.threads;
  w.governor.configure(w.threads, options_.adapt_threads);
  w.team = std::make_shared<ThreadTeam>(w.threads);
  if (w.governor.adaptive()) w.team->wake();  // (started now, ready by the first probe)
  w.balance.configure(w.threads);
  w.desired.resize(n);
  w.next_target.resize(n);
  w.next_memory.resize(state_.memory.size());
  w.seen_heading.resize(state_.heading.size());
  w.next_age.resize(state_.pose_age.size());
  w.targets.resize(state_.targets.size());
  w.step_values.resize(scene_->controller->step_values_size(static_cast<int>(state_.targets.size())));
  w.neighbours.resize(w.threads);
  for (auto& b : w.neighbours) b.resize(64);
  w.keys.resize(w.threads);
  w.contacts.resize(w.threads);
  w.held.resize(w.threads);
  w.penetration.resize(w.threads);
  w.warnings.resize(w.threads);
  w.pair_tally.resize(w.threads);
  w.known.resize(w.threads);
  w.known_cache.resize(w.threads);
  w.scratch.resize(w.threads);
  if (n > small_swarm) {
    // The grid also defines the canonical neighbour order, so the all-pairs
    // reference needs it too (it never re-sorts the slots).
    w.grid.configure(scene_->arena, scene_->controller->sensing_range(), n);
    Reorder& r = w.reorder;
    for (auto* v : {&r.x, &r.y, &r.vx, &r.vy}) v->resize(n);
    r.target.resize(n);
    r.id.resize(n);
    r.memory.resize(state_.memory.size());
    r.heading.resize(state_.heading.size());
  }
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::set_state(State state) {
  if (state.agent_count() != state_.agent_count() || state.targets.size() != state_.targets.size() ||
      state.memory.size() != state_.memory.size() || state.id.size() != state_.id.size() || state.slot.size() != state_.slot.size() ||
      state.heading.size() != state_.heading.size() || state.sensed.size() != state_.sensed.size() ||
      state.pose_age.size() != state_.pose_age.size() || state.failed_at.size() != state_.failed_at.size() ||
      state.search_goal.size() != state_.search_goal.size() || state.search_kind.size() != state_.search_kind.size() ||
      state.search_until.size() != state_.search_until.size())
    throw std::invalid_argument("Simulation::set_state: the state does not fit this scene");
  const int nt = static_cast<int>(state.targets.size());
  for (const std::int32_t t : state.target)
    if (t < -1 || t >= nt) throw std::invalid_argument("Simulation::set_state: an agent is committed to a target that does not exist");
  state_ = std::move(state);
  work_->grid.cells_known = false;
}

namespace {

// One step's view of the run: what every stage reads.
struct StepContext {
  const Scene& scene;
  const Controller& controller;
  State& s;
  StepWorkspace& w;
  int n, nt, mem;
  double range2;      // the controller's sensing range, squared
  bool use_grid;      // neighbours through the grid (else every slot)
  bool keyed;         // neighbours in (cell, id) order (else id order)
  bool sensing;       // agents act on the sensing model's packets
  bool differential;  // the differential-drive model
  bool failures;      // the scene has failures (some agents may not work)
  bool census;        // phase 1 takes the pair census
  // The target census (count_targets takes it when sectors > 0).
  double census_cr, census_sr;  // m
  int census_sectors;
};

// The velocity limits that need only the agent's own command and velocity
// (phase 1 applies them as soon as a command is known).
struct VelocityChain {
  const StepContext& c;
  double v_limit, a_max;
  // The wish, finite (else zero, and counted) ...
  [[gnu::always_inline]] Vec2 finite_wish(int k, int tid) const {
    const Vec2 want = c.w.desired[k];
    if (std::isfinite(want.x) && std::isfinite(want.y)) return want;
    ++c.w.warnings[tid];
    return Vec2{};
  }
  // ... and within the speed limit.
  [[gnu::always_inline]] Vec2 wish(int k, int tid) const { return clip_norm(finite_wish(k, tid), v_limit); }
  // Holonomic agents: the new velocity (acceleration, then speed limit),
  // written over the wish it came from.
  [[gnu::always_inline]] void accelerate(int k, int tid) const {
    const Vec2 v = c.s.velocity(k);
    c.w.desired[k] = clip_norm(v + clip_norm(wish(k, tid) - v, a_max), v_limit);
  }
  // The same for the batch's slots [k0, k1): a short loop of chains (three
  // roots and divisions each), which the processor overlaps.
  void accelerate_batch(int k0, int k1, int tid) const {
    int k = k0;
#if defined(__SSE2__)
    // Two agents per register: the velocity chain's roots and divisions
    // are what the processor is short of.
    const __m128d vl = _mm_set1_pd(v_limit), am = _mm_set1_pd(a_max);
    for (; k + 1 < k1; k += 2) {
      const Vec2 want0 = finite_wish(k, tid), want1 = finite_wish(k + 1, tid);
      __m128d x = _mm_set_pd(want1.x, want0.x), y = _mm_set_pd(want1.y, want0.y);
      lanes::clip_norm(x, y, vl);
      const __m128d vx = _mm_loadu_pd(c.s.vx.data() + k), vy = _mm_loadu_pd(c.s.vy.data() + k);
      __m128d dx = _mm_sub_pd(x, vx), dy = _mm_sub_pd(y, vy);
      lanes::clip_norm(dx, dy, am);
      x = _mm_add_pd(vx, dx);
      y = _mm_add_pd(vy, dy);
      lanes::clip_norm(x, y, vl);
      _mm_storeu_pd(&c.w.desired[k].x, lanes::first_of(x, y));
      _mm_storeu_pd(&c.w.desired[k + 1].x, lanes::second_of(x, y));
    }
#endif
    for (; k < k1; ++k) accelerate(k, tid);
  }
};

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
      for (int t = static_cast<int>(static_cast<std::int64_t>(nt) * u / un); t < static_cast<std::int64_t>(nt) * (u + 1) / un; ++t) count_one(t);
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

// The step values of `known` for this step, from the thread's cache of the
// last lists met this step (agents near the same targets know the same;
// a bounded cache, so that agents that all know different counts cost one
// prepare_step each and no more).
std::span<const double> known_values(const StepContext& c, StepWorkspace::KnownCache& cache, const std::vector<TargetView>& known) {
  if (cache.step != c.s.step) {
    cache.step = c.s.step;
    cache.lists.clear();
    cache.next = 0;
  }
  auto same = [](const std::vector<TargetView>& a, const std::vector<TargetView>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].id != b[i].id || a[i].committed != b[i].committed || a[i].nearby != b[i].nearby) return false;
    return true;
  };
  for (size_t i = 0; i < cache.lists.size(); ++i)
    if (same(cache.lists[i], known)) return cache.values[i];
  size_t i = cache.lists.size();
  if (i < StepWorkspace::KnownCache::size) {
    cache.lists.push_back(known);
  } else {
    i = cache.next;
    cache.next = (cache.next + 1) % StepWorkspace::KnownCache::size;
    cache.lists[i] = known;
  }
  if (cache.values.size() <= i) cache.values.resize(i + 1);
  cache.values[i].assign(c.controller.step_values_size(static_cast<int>(known.size())), 0.0);
  c.controller.prepare_step(c.scene, known, cache.values[i]);
  return cache.values[i];
}

// A searching agent's next goal and the drive toward it (m/step), for an
// agent that knows no target this step (docs/robustness.md): the last known
// position of its target until it is there, then legs of a Levy walk (the
// targets' beta and flight scale, from its own stream), each given up when
// reached or after twice its travel time.
Vec2 search_drive(const StepContext& c, int k) {
  State& s = c.s;
  const Scene& scene = c.scene;
  const int id = s.id[k];
  const Vec2 p = s.position(k);
  const double v_limit = scene.agent.v_limit;
  const double speed = scene.sensing.search_speed > 0.0 ? scene.sensing.search_speed : 0.5 * v_limit;
  std::int8_t& kind = s.search_kind[id];
  Vec2& goal = s.search_goal[id];
  if (kind == search_none) kind = search_last_known;
  const bool there = norm(goal - p) <= v_limit;
  if (kind == search_last_known && !there) return clip_norm(goal - p, speed);
  if (kind == search_last_known || there || s.step >= s.search_until[id]) {
    Rng rng = event_rng(s.seed, stream_search, static_cast<std::uint64_t>(id), s.step);
    const TargetMotion& m = scene.target_motion;
    const double angle = 2.0 * std::numbers::pi * rng.uniform();
    const double longest = std::hypot(scene.arena.width, scene.arena.height);
    const double length = std::clamp(m.flight_scale * std::abs(mantegna_step(rng, m.beta, m.sigma_u)), v_limit, longest);
    const double margin = std::min({scene.agent.radius, 0.5 * scene.arena.width, 0.5 * scene.arena.height});
    goal = {std::clamp(p.x + length * std::cos(angle), margin, scene.arena.width - margin),
            std::clamp(p.y + length * std::sin(angle), margin, scene.arena.height - margin)};
    kind = search_levy;
    s.search_until[id] = s.step + 1 + static_cast<std::int64_t>(std::ceil(2.0 * norm(goal - p) / speed));
  }
  return clip_norm(goal - p, speed);
}

// Phase 1 with failures or local information, agent by agent: a failed
// agent halts (no command); a vanished one is nobody's neighbour; under
// local information each agent sees only the targets it knows, with the
// counts of the agents it hears, and searches when it knows none.
void commands_extended(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const Scene& scene = c.scene;
  const SensingModel& sm = scene.sensing;
  const bool local = sm.local();
  const bool vanish = c.failures && scene.failures.mode == FailureMode::vanish;
  const int nt = c.nt, mem = c.mem;
  const double cr = c.controller.count_radius();
  if (local && std::isfinite(sm.comm_range)) w.links = comm_links(scene, s);
  parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
    const int self = s.id[k];
    const std::span<const double> memory(s.memory.data() + static_cast<size_t>(k) * mem, mem);
    const std::span<double> next_memory(w.next_memory.data() + static_cast<size_t>(k) * mem, mem);
    // A failed agent gets no command: a zero wish, which phase 2 turns into
    // no move and a zero velocity (holonomic and differential alike).
    if (!s.working(self)) {
      w.desired[k] = Vec2{};
      w.next_target[k] = -1;
      std::copy(memory.begin(), memory.end(), next_memory.begin());
      return;
    }
    std::vector<NeighbourView>& buffer = w.neighbours[tid];
    size_t m = c.census ? gather_neighbours<true>(s, w.grid, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, 0, &w.pair_tally[tid])
                        : gather_neighbours(s, w.grid, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, 0);
    if (vanish) m = static_cast<size_t>(std::remove_if(buffer.begin(), buffer.begin() + m, [&](const NeighbourView& v) { return !s.working(v.id); }) -
                                        buffer.begin());
    std::span<const TargetView> targets = w.targets;
    std::span<const double> values = w.step_values;
    std::vector<TargetView>& known = w.known[tid];
    if (local) {
      if (std::isfinite(sm.comm_range)) {
        known_targets(scene, s, w.links, self, cr, known, w.scratch[tid]);
      } else {
        // Everyone hears everyone: the step's counts, for the targets in range.
        known.clear();
        for (const TargetView& t : w.targets)
          if (sm.knows(s.position(k), t.position)) known.push_back(t);
      }
      targets = known;
      values = known_values(c, w.known_cache[tid], known);
    }
    const Observation obs{self, s.position(k), s.velocity(k), s.target[k], std::span<const NeighbourView>(buffer.data(), m),
                          targets,  &scene,        memory,        values};
    Command cmd = c.controller.command(obs, next_memory);
    // A target it does not know is no commitment.
    const auto known_one = std::find_if(targets.begin(), targets.end(), [&](const TargetView& t) { return t.id == cmd.target; });
    if (cmd.target < 0 || cmd.target >= nt || known_one == targets.end()) cmd.target = -1;
    if (local) {
      if (cmd.target >= 0) {
        // Remembered: where it last saw its target.
        s.search_goal[self] = known_one->position;
        s.search_kind[self] = search_none;
      } else if (targets.empty()) {
        cmd.velocity += search_drive(c, k);
      }
    }
    w.desired[k] = cmd.velocity;
    w.next_target[k] = cmd.target;
    if (!c.differential) chain.accelerate(k, tid);
  });
}

// Phase 1 with the sensing model: each agent uses the packet it holds,
// `latency` steps old when this step's arrived, one step older than last
// step's when it was lost.
void commands_from_packets(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const SensingModel& sm = c.scene.sensing;
  const int ring = static_cast<int>(s.sensed.size());
  const int mem = c.mem;
  parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
    const int self = s.id[k];
    const bool received = !(sm.loss > 0.0) || event_rng(s.seed, stream_packet_loss, self, s.step).uniform() >= sm.loss;
    const int age = received ? sm.latency : std::min(s.pose_age[self] + 1, ring - 1);
    w.next_age[self] = age;
    const PoseSnapshot& pk = s.sensed[static_cast<size_t>(std::max<std::int64_t>(0, s.step - age)) % ring];
    const Command cmd =
        command_from_packet(c.scene, pk, self, s.target[k], std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem),
                            std::span<double>(w.next_memory.data() + static_cast<size_t>(k) * mem, mem), w.neighbours[tid]);
    w.desired[k] = cmd.velocity;
    w.next_target[k] = cmd.target;
    if (!w.seen_heading.empty()) w.seen_heading[k] = pk.heading[self];
    if (!c.differential) chain.accelerate(k, tid);
  });
}

// Phase 1 from the true state: agents go to the controller in batches of
// consecutive slots (fixed, whatever the thread count), so that it can
// overlap their work; then the batch's velocity chains.
void commands_in_batches(const StepContext& c, const VelocityChain& chain) {
  const State& s = c.s;
  StepWorkspace& w = c.w;
  const AgentGrid& g = w.grid;
  const int n = c.n, nt = c.nt, mem = c.mem;
  const int batches = (n + command_batch - 1) / command_batch;
  parallel_for(
      *w.team, w.threads, batches, command_batch, w.balance, 1,
      [&](int bi, int tid) {
        const int k0 = bi * command_batch, k1 = std::min(n, k0 + command_batch);
        std::vector<NeighbourView>& buffer = w.neighbours[tid];
        size_t used = 0;
        size_t begin[command_batch + 1];
        for (int k = k0; k < k1; ++k) {
          begin[k - k0] = used;
          used += c.census ? gather_neighbours<true>(s, g, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, used, &w.pair_tally[tid])
                           : gather_neighbours(s, g, w.keys[tid], k, c.use_grid, c.keyed, c.range2, buffer, used);
        }
        begin[k1 - k0] = used;
        // Built in place (no default values written first).
        union Batch {
          Observation obs[command_batch];
          Batch() {}
        } batch;
        Observation* obs = batch.obs;
        for (int k = k0; k < k1; ++k)
          new (obs + (k - k0)) Observation{s.id[k],
                                           s.position(k),
                                           s.velocity(k),
                                           s.target[k],
                                           std::span<const NeighbourView>(buffer.data() + begin[k - k0], begin[k - k0 + 1] - begin[k - k0]),
                                           w.targets,
                                           &c.scene,
                                           std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem),
                                           w.step_values};
        Command cmds[command_batch];
        c.controller.commands(std::span<const Observation>(obs, k1 - k0),
                              std::span<double>(w.next_memory.data() + static_cast<size_t>(k0) * mem, static_cast<size_t>(k1 - k0) * mem),
                              std::span<Command>(cmds, k1 - k0));
        for (int k = k0; k < k1; ++k) {
          const Command& cmd = cmds[k - k0];
          w.desired[k] = cmd.velocity;
          w.next_target[k] = (cmd.target >= 0 && cmd.target < nt) ? cmd.target : -1;
        }
        if (!c.differential) chain.accelerate_batch(k0, k1, tid);
      },
      true);
  w.balance.adapt();
}

// Phase 1 for controllers that take a whole step at once (whole_step()):
// every agent's observation, one commands() call on this thread, then the
// velocity chains in the usual batches (the same results as batch by batch).
void commands_all_at_once(const StepContext& c, const VelocityChain& chain) {
  const State& s = c.s;
  StepWorkspace& w = c.w;
  const int n = c.n, nt = c.nt, mem = c.mem;
  std::vector<NeighbourView>& buffer = w.neighbours[0];
  std::vector<size_t> begin(static_cast<size_t>(n) + 1);
  size_t used = 0;
  for (int k = 0; k < n; ++k) {
    begin[k] = used;
    used += c.census ? gather_neighbours<true>(s, w.grid, w.keys[0], k, c.use_grid, c.keyed, c.range2, buffer, used, &w.pair_tally[0])
                     : gather_neighbours(s, w.grid, w.keys[0], k, c.use_grid, c.keyed, c.range2, buffer, used);
  }
  begin[n] = used;
  std::vector<Observation> obs;
  obs.reserve(n);
  for (int k = 0; k < n; ++k)
    obs.push_back(Observation{s.id[k], s.position(k), s.velocity(k), s.target[k],
                              std::span<const NeighbourView>(buffer.data() + begin[k], begin[k + 1] - begin[k]), w.targets, &c.scene,
                              std::span<const double>(s.memory.data() + static_cast<size_t>(k) * mem, mem), w.step_values});
  std::vector<Command> cmds(n);
  c.controller.commands(obs, w.next_memory, cmds);
  for (int k = 0; k < n; ++k) {
    w.desired[k] = cmds[k].velocity;
    w.next_target[k] = (cmds[k].target >= 0 && cmds[k].target < nt) ? cmds[k].target : -1;
  }
  if (!c.differential)
    for (int k0 = 0; k0 < n; k0 += command_batch) chain.accelerate_batch(k0, std::min(n, k0 + command_batch), 0);
}

// Phase 2: every agent's move, swept against walls and obstacles (it stops
// at the first contact and slides; after a contact the velocity is the
// displacement actually made). Each slot touches only its own entries.
void move_agents(const StepContext& c, const VelocityChain& chain) {
  State& s = c.s;
  StepWorkspace& w = c.w;
  const Scene& scene = c.scene;
  const bool track_cells = c.use_grid;
  auto settle = [&](int k, int tid, Vec2 p, Vec2 p_new, Vec2 v_new) __attribute__((always_inline)) {
    const SweptMove m = scene.sweep(p, p_new);
    if (m.contact) {
      ++w.contacts[tid];
      w.held[tid] += m.end == p;
      w.penetration[tid] = std::max(w.penetration[tid], m.penetration);
      v_new = m.end - p;
    }
    s.x[k] = m.end.x;
    s.y[k] = m.end.y;
    s.vx[k] = v_new.x;
    s.vy[k] = v_new.y;
    // The next step's sort starts from these cells.
    if (track_cells) w.grid.cell_of[k] = w.grid.cell(m.end.x, m.end.y);
  };
  if (c.differential) {
    const DiffDriveParams& drive = scene.agent.drive;
    const double dt = scene.control_period;
    parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
      const Vec2 want = chain.wish(k, tid);
      const Vec2 p = s.position(k);
      // Wheels from the heading the robot knows (measured, with sensing);
      // the true pose moves.
      const double known = c.sensing ? w.seen_heading[k] : s.heading[k];
      const WheelSpeeds ws = wheels_for(drive, twist_for(drive, want, known, dt));
      double left = ws.left, right = ws.right;
      if (drive.wheel_noise > 0.0) {
        Rng rng = event_rng(s.seed, stream_wheel_noise, s.id[k], s.step);
        left *= 1.0 + drive.wheel_noise * rng.normal();
        right *= 1.0 + drive.wheel_noise * rng.normal();
      }
      const Pose next = integrate({p, s.heading[k]}, twist_of(drive, left, right), dt);
      s.heading[k] = next.heading;
      settle(k, tid, p, next.position, next.position - p);
    });
  } else {
    // The velocities came from phase 1: the moves.
    parallel_for(*w.team, w.threads, c.n, 1, w.balance, command_batch, [&](int k, int tid) {
      const Vec2 p = s.position(k);
      settle(k, tid, p, p + w.desired[k], w.desired[k]);
    });
  }
  w.grid.cells_known = track_cells;
}

// The per-thread counters, zeroed before a step and summed into the state after it.
void clear_counters(StepWorkspace& w) {
  std::fill(w.contacts.begin(), w.contacts.end(), 0);
  std::fill(w.held.begin(), w.held.end(), 0);
  std::fill(w.penetration.begin(), w.penetration.end(), 0.0);
  std::fill(w.warnings.begin(), w.warnings.end(), 0);
}
void add_counters(const StepWorkspace& w, State& s) {
  for (int t = 0; t < w.threads; ++t) {
    s.contacts += w.contacts[t];
    s.held_moves += w.held[t];
    s.shortened_moves += w.contacts[t] - w.held[t];
    s.max_penetration = std::max(s.max_penetration, w.penetration[t]);
    s.numeric_warnings += w.warnings[t];
  }
}

}  // namespace

void Simulation::set_target_census(double count_radius, double sector_radius, int sectors) {
  const bool on = count_radius > 0.0 && std::isfinite(count_radius) && sector_radius >= 0.0 && std::isfinite(sector_radius) &&
                  sectors >= 1 && sectors <= 360;
  census_count_radius_ = on ? count_radius : 0.0;
  census_sector_radius_ = on ? sector_radius : 0.0;
  census_sectors_ = on ? sectors : 0;
}

void Simulation::step() { step({}); }

void Simulation::step(const std::function<void(const State&, const StepCensus&)>& before_move) {
  Workspace& w = *work_;
  if (!w.governor.adaptive()) return step_on_team(before_move);
  // The team for this step, and its time for the next choice; a team not
  // in use sleeps at once between regions.
  w.threads = w.governor.team();
  if (w.governor.parked()) w.team->park(true);
  const auto start = std::chrono::steady_clock::now();
  step_on_team(before_move);
  w.governor.record(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  w.threads = w.full_threads;
  if (w.governor.probing_full_next()) w.team->wake();
}

int Simulation::team() const { return work_->governor.team(); }

std::shared_ptr<ThreadTeam> Simulation::thread_team() const { return work_->team; }

ExecutionReport Simulation::execution() const {
  const Workspace& w = *work_;
  return {w.full_threads, std::chrono::duration<double, std::micro>(ThreadTeam::spin_limit()).count(), w.governor.adaptive(),
          w.governor.steps(), w.governor.one_thread_steps()};
}

void Simulation::step_on_team(const std::function<void(const State&, const StepCensus&)>& before_move) {
  const Scene& scene = *scene_;
  const Controller& controller = *scene.controller;
  State& s = state_;
  Workspace& w = *work_;
  const int n = s.agent_count();
  const double range = controller.sensing_range();
  // Small swarms are scanned pair by pair even in grid mode: it is faster,
  // and both searches give the same neighbours in the same order.
  const StepContext c{scene,
                      controller,
                      s,
                      w,
                      n,
                      static_cast<int>(s.targets.size()),
                      controller.memory_per_agent(),
                      range * range,
                      options_.search == NeighbourSearch::grid && n > small_swarm,
                      n > small_swarm,
                      !s.sensed.empty(),
                      scene.agent.kind == AgentKind::differential,
                      !s.failed_at.empty(),
                      census_touch_ > 0.0 && before_move && s.failed_at.empty() && s.sensed.empty() && n >= 2,
                      census_count_radius_,
                      census_sector_radius_,
                      census_count_radius_ > 0.0 && before_move && s.failed_at.empty() && options_.search == NeighbourSearch::grid &&
                              n > small_swarm
                          ? census_sectors_
                          : 0};
  const VelocityChain chain{c, scene.agent.v_limit, scene.agent.a_max};

  if (c.use_grid) sort_slots(*w.team, s, w.grid, w.reorder, c.mem, w.threads, w.balance, command_batch);  // slots by grid cell
  count_targets(c);                                                                              // committed and nearby agents per target
  controller.prepare_step(scene, w.targets, w.step_values);                                      // the controller's per-step values
  if (c.sensing) record_packet(scene, s);                                                        // this step's packet of measured poses
  clear_counters(w);
  if (c.census)
    for (PairTally& t : w.pair_tally) t = {std::numeric_limits<double>::infinity(), 0, census_touch_, census_touch_ * census_touch_ * (1.0 + 1e-12)};
  // Phase 1: commands from the frozen snapshot (each slot writes only its
  // own entries; neighbours in the canonical (cell, id) order, so the grid
  // and the all-pairs scan give the same bits), with the velocity chain.
  if (c.sensing)
    commands_from_packets(c, chain);
  else if (c.failures || scene.sensing.local())
    commands_extended(c, chain);
  else if (controller.whole_step())
    commands_all_at_once(c, chain);
  else
    commands_in_batches(c, chain);
  if (before_move) {
    // The census: exact when the closest pair met is within the range (then
    // every closer pair was a pair of neighbours) and so is every touching
    // one.
    StepCensus census;
    census.step = s.step;
    census.touch = census_touch_;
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
    before_move(s, census);
  }
  move_agents(c, chain);  // phase 2: the swept moves
  add_counters(w, s);
  s.target.swap(w.next_target);
  s.memory.swap(w.next_memory);
  if (c.sensing) s.pose_age.swap(w.next_age);
  // Then the targets (evasive ones see the agents where they now are).
  for (auto& t : s.targets) move_target(scene, t, s);
  ++s.step;
  apply_failures(scene, s);  // those failing from this state on
}

}  // namespace entrap
