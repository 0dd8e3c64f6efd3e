#include "entrap/simulation.hpp"

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace entrap {

namespace {

// A uniform grid over the arena, rebuilt every step by a counting sort, so
// that agent ids inside each cell stay in increasing order.
struct AgentGrid {
  double cell = 1.0;
  int nx = 1, ny = 1;
  std::vector<std::int32_t> cell_start;  // nx*ny + 1 offsets into `order`
  std::vector<std::int32_t> order;       // agent ids sorted by cell, then id
  std::vector<std::int32_t> cell_of;     // cell index of each agent

  void configure(const Arena& arena, double range, int agents) {
    // Cells no smaller than the range, and not many more cells than agents.
    cell = std::max(range, 1e-6);
    const double area = arena.width * arena.height;
    const double max_cells = 4.0 * agents + 16.0;
    if (area / (cell * cell) > max_cells) cell = std::sqrt(area / max_cells);
    nx = std::max(1, static_cast<int>(std::ceil(arena.width / cell)));
    ny = std::max(1, static_cast<int>(std::ceil(arena.height / cell)));
    cell_start.assign(static_cast<size_t>(nx) * ny + 1, 0);
    order.resize(agents);
    cell_of.resize(agents);
  }

  int cx(double x) const { return std::clamp(static_cast<int>(std::floor(x / cell)), 0, nx - 1); }
  int cy(double y) const { return std::clamp(static_cast<int>(std::floor(y / cell)), 0, ny - 1); }

  void build(const State& s) {
    const int n = s.agent_count();
    std::fill(cell_start.begin(), cell_start.end(), 0);
    for (int i = 0; i < n; ++i) {
      const int c = cy(s.y[i]) * nx + cx(s.x[i]);
      cell_of[i] = c;
      ++cell_start[c + 1];
    }
    for (size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
    // Stable placement: walking ids upward keeps each cell sorted by id.
    std::vector<std::int32_t>& fill = scratch;
    fill.assign(cell_start.begin(), cell_start.end() - 1);
    for (int i = 0; i < n; ++i) order[fill[cell_of[i]]++] = i;
  }
  std::vector<std::int32_t> scratch;
};

}  // namespace

struct Simulation::Workspace {
  std::vector<Vec2> desired;
  std::vector<std::int32_t> next_target;
  std::vector<double> next_memory;
  std::vector<TargetView> targets;
  std::vector<std::vector<NeighbourView>> neighbours;  // one buffer per thread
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
  w.grid.configure(scene_->arena, scene_->controller->sensing_range(), n);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

const std::vector<TargetView>& Simulation::target_views() const { return work_->targets; }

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

  // The step's per-target reductions: committed agents, agents nearby.
  const double cr2 = controller.count_radius() * controller.count_radius();
  for (int k = 0; k < nt; ++k)
    w.targets[k] = {k, s.targets[k].position, s.targets[k].velocity,
                    scene.target_placement.targets[k].priority, 0, 0};
  for (int i = 0; i < n; ++i) {
    if (s.target[i] >= 0) ++w.targets[s.target[i]].committed;
    if (cr2 > 0.0)
      for (int k = 0; k < nt; ++k)
        if (norm2(s.targets[k].position - s.position(i)) < cr2) ++w.targets[k].nearby;
  }
  if (options_.search == NeighbourSearch::grid) w.grid.build(s);

  // Phase 1: commands from the frozen snapshot; each agent writes only its slot.
#pragma omp parallel for num_threads(w.threads) schedule(static)
  for (int i = 0; i < n; ++i) {
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
    std::vector<NeighbourView>& nb = w.neighbours[tid];
    nb.clear();
    const Vec2 p = s.position(i);
    auto consider = [&](int j) {
      if (j == i) return;
      const Vec2 q{s.x[j], s.y[j]};
      if (norm2(q - p) < range2) nb.push_back({j, q, {s.vx[j], s.vy[j]}, s.target[j]});
    };
    if (options_.search == NeighbourSearch::grid) {
      const AgentGrid& g = w.grid;
      const int cx = g.cx(p.x), cy = g.cy(p.y);
      for (int yy = std::max(0, cy - 1); yy <= std::min(g.ny - 1, cy + 1); ++yy)
        for (int xx = std::max(0, cx - 1); xx <= std::min(g.nx - 1, cx + 1); ++xx) {
          const int c = yy * g.nx + xx;
          for (int k = g.cell_start[c]; k < g.cell_start[c + 1]; ++k) consider(g.order[k]);
        }
      // Canonical order (by id) so the sums match the all-pairs reference bit for bit.
      std::sort(nb.begin(), nb.end(), [](const NeighbourView& a, const NeighbourView& b) { return a.id < b.id; });
    } else {
      for (int j = 0; j < n; ++j) consider(j);
    }
    const Observation obs{i,
                          p,
                          s.velocity(i),
                          s.target[i],
                          nb,
                          w.targets,
                          &scene,
                          std::span<const double>(s.memory.data() + static_cast<size_t>(i) * mem, mem)};
    const Command cmd =
        controller.command(obs, std::span<double>(w.next_memory.data() + static_cast<size_t>(i) * mem, mem));
    w.desired[i] = cmd.velocity;
    w.next_target[i] = (cmd.target >= 0 && cmd.target < nt) ? cmd.target : -1;
  }

  // Phase 2: limits and motion. Each agent again touches only its own slot.
  const double v_limit = scene.agent.v_limit;
  const double a_max = scene.agent.a_max;
  std::int64_t contacts = 0, warnings = 0;
#pragma omp parallel for num_threads(w.threads) schedule(static) reduction(+ : contacts, warnings)
  for (int i = 0; i < n; ++i) {
    Vec2 want = w.desired[i];
    if (!std::isfinite(want.x) || !std::isfinite(want.y)) {
      want = {};
      ++warnings;
    }
    want = clip_norm(want, v_limit);
    const Vec2 v = s.velocity(i);
    const Vec2 v_new = clip_norm(v + clip_norm(want - v, a_max), v_limit);
    const Vec2 p = s.position(i);
    Vec2 p_new = p + v_new;
    if (!scene.is_free(p_new)) {
      // Safety net: slide to the nearest free boundary point, else hold.
      ++contacts;
      Vec2 q{std::clamp(p_new.x, 0.0, scene.arena.width), std::clamp(p_new.y, 0.0, scene.arena.height)};
      for (const auto& o : scene.obstacles)
        if (inside(o, q)) {
          const BoundaryPoint b = closest_boundary_point(o, q);
          q = b.point + b.outward * 1e-6;
        }
      p_new = scene.is_free(q) ? q : p;
    }
    s.x[i] = p_new.x;
    s.y[i] = p_new.y;
    s.vx[i] = v_new.x;
    s.vy[i] = v_new.y;
  }
  s.contacts += contacts;
  s.numeric_warnings += warnings;
  s.target.swap(w.next_target);
  s.memory.swap(w.next_memory);
  for (auto& t : s.targets) move_target(scene, t);
  ++s.step;
}

}  // namespace entrap
