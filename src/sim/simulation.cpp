#include "entrap/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace entrap {

namespace {

// A uniform grid over the arena, rebuilt every step by a counting sort that
// keeps agent ids increasing inside each cell. The snapshot is copied into
// cell order, so that scanning a cell reads contiguous memory.
struct AgentGrid {
  double inv_cell = 1.0;
  int nx = 1, ny = 1;
  std::vector<std::int32_t> cell_start;  // nx*ny + 1 offsets into the sorted arrays
  std::vector<std::int32_t> fill;        // counting-sort cursors
  std::vector<std::int32_t> cell_of;     // cell of each agent (by id)
  // The snapshot in cell order: agent id, position, velocity, committed target.
  std::vector<std::int32_t> id;
  std::vector<double> x, y, vx, vy;
  std::vector<std::int32_t> target;

  void configure(const Arena& arena, double range, int agents) {
    // Cells no smaller than the range, and not many more cells than agents.
    double cell = std::max(range, 1e-6);
    const double max_cells = 2.0 * agents + 16.0;
    if (arena.width * arena.height / (cell * cell) > max_cells) cell = std::sqrt(arena.width * arena.height / max_cells);
    inv_cell = 1.0 / cell;
    nx = std::max(1, static_cast<int>(std::ceil(arena.width * inv_cell)));
    ny = std::max(1, static_cast<int>(std::ceil(arena.height * inv_cell)));
    cell_start.assign(static_cast<size_t>(nx) * ny + 1, 0);
    fill.resize(static_cast<size_t>(nx) * ny);
    for (auto* v : {&cell_of, &id, &target}) v->resize(agents);
    for (auto* v : {&x, &y, &vx, &vy}) v->resize(agents);
  }

  int cx(double px) const { return std::clamp(static_cast<int>(px * inv_cell), 0, nx - 1); }
  int cy(double py) const { return std::clamp(static_cast<int>(py * inv_cell), 0, ny - 1); }

  void build(const State& s) {
    const int n = s.agent_count();
    std::fill(cell_start.begin(), cell_start.end(), 0);
    for (int i = 0; i < n; ++i) {
      const int c = cy(s.y[i]) * nx + cx(s.x[i]);
      cell_of[i] = c;
      ++cell_start[c + 1];
    }
    for (size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
    std::copy(cell_start.begin(), cell_start.end() - 1, fill.begin());
    // Walking ids upward keeps each cell sorted by id.
    for (int i = 0; i < n; ++i) {
      const int k = fill[cell_of[i]]++;
      id[k] = i;
      x[k] = s.x[i];
      y[k] = s.y[i];
      vx[k] = s.vx[i];
      vy[k] = s.vy[i];
      target[k] = s.target[i];
    }
  }
};

// Below this many agents the grid costs more than it saves.
constexpr int small_swarm = 64;

// Runs body(k) for k in [0, n): on the calling thread when threads == 1 (no
// parallel-region overhead for small swarms: under 256 agents per thread),
// else on `threads` threads.
template <class Body>
void parallel_for(int threads, int n, Body&& body) {
  if (threads <= 1 || n < 256 * threads) {
    for (int k = 0; k < n; ++k) body(k, 0);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
#pragma omp for schedule(static)
    for (int k = 0; k < n; ++k) body(k, tid);
  }
}

}  // namespace

struct Simulation::Workspace {
  std::vector<Vec2> desired;
  std::vector<std::int32_t> next_target;
  std::vector<double> next_memory;
  std::vector<TargetView> targets;
  std::vector<std::vector<NeighbourView>> neighbours;  // one buffer per thread
  std::vector<std::int64_t> contacts, warnings;        // one counter per thread
  AgentGrid grid;
  int threads = 1;
};

Simulation::Simulation(std::shared_ptr<const Scene> scene, std::uint64_t seed, SimulationOptions options)
    : scene_(std::move(scene)), options_(options), state_(initial_state(*scene_, seed)),
      work_(std::make_unique<Workspace>()) {
  const int n = state_.agent_count();
  Workspace& w = *work_;
  int threads = options_.threads;
#ifdef _OPENMP
  if (threads <= 0) threads = omp_get_num_procs();
#else
  threads = 1;
#endif
  w.threads = std::max(1, threads);
  w.desired.resize(n);
  w.next_target.resize(n);
  w.next_memory.resize(state_.memory.size());
  w.targets.resize(state_.targets.size());
  w.neighbours.resize(w.threads);
  for (auto& b : w.neighbours) b.reserve(64);
  w.contacts.resize(w.threads);
  w.warnings.resize(w.threads);
  w.grid.configure(scene_->arena, scene_->controller->sensing_range(), n);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

const std::vector<TargetView>& Simulation::target_views() const { return work_->targets; }

void Simulation::set_state(State state) {
  if (state.agent_count() != state_.agent_count() || state.targets.size() != state_.targets.size() ||
      state.memory.size() != state_.memory.size())
    throw std::invalid_argument("Simulation::set_state: the state does not fit this scene");
  state_ = std::move(state);
}

void Simulation::step() {
  const Scene& scene = *scene_;
  const Controller& controller = *scene.controller;
  State& s = state_;
  Workspace& w = *work_;
  const int n = s.agent_count();
  const int nt = static_cast<int>(s.targets.size());
  const double range = controller.sensing_range();
  const double range2 = range * range;
  const int mem = controller.memory_per_agent();
  // Small swarms are scanned pair by pair even in grid mode: it is faster,
  // and both searches give the same neighbours in the same order.
  const bool use_grid = options_.search == NeighbourSearch::grid && n > small_swarm;

  // The step's per-target reductions: committed agents, and agents within
  // the controller's count radius (through the grid's cells near the target).
  if (use_grid) w.grid.build(s);
  const AgentGrid& g = w.grid;
  const double cr = controller.count_radius();
  const double cr2 = cr * cr;
  for (int k = 0; k < nt; ++k)
    w.targets[k] = {k, s.targets[k].position, s.targets[k].velocity, scene.target_placement.targets[k].priority, 0, 0};
  for (int i = 0; i < n; ++i)
    if (s.target[i] >= 0) ++w.targets[s.target[i]].committed;
  if (cr2 > 0.0)
    for (int k = 0; k < nt; ++k) {
      const Vec2 t = s.targets[k].position;
      std::int32_t c = 0;
      if (use_grid) {
        for (int yy = g.cy(t.y - cr); yy <= g.cy(t.y + cr); ++yy) {
          const int from = g.cell_start[yy * g.nx + g.cx(t.x - cr)];
          const int to = g.cell_start[yy * g.nx + g.cx(t.x + cr) + 1];
          for (int q = from; q < to; ++q) {
            const double dx = g.x[q] - t.x, dy = g.y[q] - t.y;
            c += dx * dx + dy * dy < cr2;
          }
        }
      } else {
        for (int i = 0; i < n; ++i) {
          const double dx = s.x[i] - t.x, dy = s.y[i] - t.y;
          c += dx * dx + dy * dy < cr2;
        }
      }
      w.targets[k].nearby = c;
    }

  // Phase 1: commands from the frozen snapshot; each agent writes only its
  // own slot. With the grid, agents are visited in cell order for locality.
  parallel_for(w.threads, n, [&](int k, int tid) {
    const int i = use_grid ? g.id[k] : k;
    std::vector<NeighbourView>& nb = w.neighbours[tid];
    std::span<const NeighbourView> neighbours;
    const Vec2 p = s.position(i);
    if (use_grid) {
      // Scan the 3 x 3 cells around the agent: three contiguous runs of the
      // cell-ordered snapshot, one per row.
      const int cx = g.cx(p.x), cy = g.cy(p.y);
      const int x0 = std::max(0, cx - 1), x1 = std::min(g.nx - 1, cx + 1);
      const int y0 = std::max(0, cy - 1), y1 = std::min(g.ny - 1, cy + 1);
      int candidates = 0;
      for (int yy = y0; yy <= y1; ++yy) candidates += g.cell_start[yy * g.nx + x1 + 1] - g.cell_start[yy * g.nx + x0];
      // A buffer that only grows (no zeroing, no allocation once warm).
      if (nb.size() < static_cast<size_t>(candidates)) nb.resize(2 * static_cast<size_t>(candidates));
      NeighbourView* out = nb.data();
      size_t m = 0;
      for (int yy = y0; yy <= y1; ++yy) {
        const int from = g.cell_start[yy * g.nx + x0];
        const int to = g.cell_start[yy * g.nx + x1 + 1];
        for (int q = from; q < to; ++q) {
          const double dx = g.x[q] - p.x, dy = g.y[q] - p.y;
          if (!(dx * dx + dy * dy < range2) || g.id[q] == i) continue;
          // Insert in canonical order (by id) so the sums match the all-pairs
          // reference bit for bit; lists are short and runs mostly sorted.
          const NeighbourView cur{{g.x[q], g.y[q]}, {g.vx[q], g.vy[q]}, g.id[q], g.target[q]};
          size_t b = m++;
          for (; b > 0 && out[b - 1].id > cur.id; --b) out[b] = out[b - 1];
          out[b] = cur;
        }
      }
      neighbours = {out, m};
    } else {
      nb.clear();
      for (int j = 0; j < n; ++j) {
        const double dx = s.x[j] - p.x, dy = s.y[j] - p.y;
        if (dx * dx + dy * dy < range2 && j != i) nb.push_back({{s.x[j], s.y[j]}, {s.vx[j], s.vy[j]}, j, s.target[j]});
      }
      neighbours = nb;
    }
    const Observation obs{i,  p,         s.velocity(i), s.target[i], neighbours, w.targets, &scene,
                          std::span<const double>(s.memory.data() + static_cast<size_t>(i) * mem, mem)};
    const Command cmd =
        controller.command(obs, std::span<double>(w.next_memory.data() + static_cast<size_t>(i) * mem, mem));
    w.desired[i] = cmd.velocity;
    w.next_target[i] = (cmd.target >= 0 && cmd.target < nt) ? cmd.target : -1;
  });

  // Phase 2: limits and motion. Each agent again touches only its own slot.
  const double v_limit = scene.agent.v_limit;
  const double a_max = scene.agent.a_max;
  std::fill(w.contacts.begin(), w.contacts.end(), 0);
  std::fill(w.warnings.begin(), w.warnings.end(), 0);
  parallel_for(w.threads, n, [&](int i, int tid) {
    Vec2 want = w.desired[i];
    if (!std::isfinite(want.x) || !std::isfinite(want.y)) {
      want = {};
      ++w.warnings[tid];
    }
    want = clip_norm(want, v_limit);
    const Vec2 v = s.velocity(i);
    const Vec2 v_new = clip_norm(v + clip_norm(want - v, a_max), v_limit);
    const Vec2 p = s.position(i);
    Vec2 p_new = p + v_new;
    if (!scene.is_free(p_new)) {
      // Safety net: slide to the nearest free boundary point, else hold.
      ++w.contacts[tid];
      Vec2 q{std::clamp(p_new.x, 0.0, scene.arena.width), std::clamp(p_new.y, 0.0, scene.arena.height)};
      scene.for_each_obstacle_near(q, [&](const Obstacle& o) {
        if (inside(o, q)) {
          const BoundaryPoint b = closest_boundary_point(o, q);
          q = b.point + b.outward * 1e-6;
        }
      });
      p_new = scene.is_free(q) ? q : p;
    }
    s.x[i] = p_new.x;
    s.y[i] = p_new.y;
    s.vx[i] = v_new.x;
    s.vy[i] = v_new.y;
  });
  for (int t = 0; t < w.threads; ++t) {
    s.contacts += w.contacts[t];
    s.numeric_warnings += w.warnings[t];
  }
  s.target.swap(w.next_target);
  s.memory.swap(w.next_memory);
  for (auto& t : s.targets) move_target(scene, t);
  ++s.step;
}

}  // namespace entrap
