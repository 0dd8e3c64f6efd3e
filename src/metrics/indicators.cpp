#include "entrap/indicators.hpp"

#include "metrics/indicators_impl.hpp"

#include <atomic>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "entrap/run_folder.hpp"
#include "internal/format.hpp"
#include "internal/lanes.hpp"
#include "internal/sector_table.hpp"

namespace entrap {

Indicators::Impl::Impl(IndicatorParams params, int agents, int targets)
    : params_(params),
      agents_(agents),
      targets_(targets),
      prev_(agents),
      last_slot_(agents, -1),
      corr_(agents, 1.0),
      first_each_(targets),
      sum_near_(targets),
      sum_committed_(targets),
      sum_occupancy_(targets),
      steps_entrapped_(targets),
      overall_min_distance_(std::numeric_limits<double>::infinity()),
      failed_step_(agents, -1) {
  if (params.sectors < 1 || params.sectors > 360)
    throw std::invalid_argument("Indicators: sectors must be 1 to 360, got " + std::to_string(params.sectors));
  last_.near.resize(targets);
  last_.committed.resize(targets);
  last_.near_committed.resize(targets);
  last_.occupied.resize(targets);
}

namespace {

// Below this many counted agents the indicators scan them all (no cells).
constexpr int small_swarm = 64;

// The first of `n` items in part `t` of `parts` equal parts.
int share(int n, int t, int parts) { return static_cast<int>(static_cast<std::int64_t>(n) * t / parts); }

// Smallest pairwise distance and the number of pairs closer than `touch`,
// by a sweep over x (exact).
std::pair<double, int> closest_pairs(std::vector<Vec2>& p, double touch) {
  std::sort(p.begin(), p.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  double best = std::numeric_limits<double>::infinity();
  int touching = 0;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p[j].x - p[i].x;
      if (dx >= std::max(best, touch)) break;
      const double d = norm(p[j] - p[i]);
      best = std::min(best, d);
      touching += d < touch;
    }
  return {best, touching};
}

}  // namespace

void IndicatorBuckets::build(const double* x, const double* y, int n, double min_cell, double cells_per_point, int threads,
                             const std::int32_t* tag, ThreadTeam* team) {
  const int T = team && threads > 1 && n >= 4096 ? std::min(threads, team->size()) : 1;
  ThreadTeam solo(1);
  ThreadTeam& pool = T > 1 ? *team : solo;
  items.resize(n);
  // (Eight points of padding past the end: the closest pair's blocks read
  // up to seven past a run, and mask them.)
  sorted.resize(static_cast<size_t>(n) + 8);
  sorted_cx.resize(n);
  sorted_cy.resize(n);
  sorted_tag.resize(tag ? n : 0);
  lows.resize(T);
  highs.resize(T);
  span_lo.resize(T);
  span_hi.resize(T);
  // A counting sort, cells in row-major order, points ascending in each:
  // each thread counts its run of the points per cell, the cells' starts
  // are summed over the threads in order, and each thread places its run
  // after those of the threads before it (the serial sort's order). A
  // thread's points (slots of the state, in the simulation's cell order)
  // lie in a band of rows: it clears and counts only the cells from its
  // first to its last, and the sums read only the threads whose band
  // holds the cell.
  pool.run(T, [&](int t, int) {
    const int a = share(n, t, T), b = share(n, t + 1, T);
    double lx = a < b ? x[a] : 0.0, ly = a < b ? y[a] : 0.0, hx = lx, hy = ly;
    for (int i = a; i < b; ++i) {
      lx = std::min(lx, x[i]);
      ly = std::min(ly, y[i]);
      hx = std::max(hx, x[i]);
      hy = std::max(hy, y[i]);
    }
    lows[t] = {lx, ly};
    highs[t] = {hx, hy};
    pool.barrier();
    if (t == 0) {
      Vec2 hi = lo = n ? Vec2{x[0], y[0]} : Vec2{};
      for (int u = 0; u < T; ++u) {
        if (static_cast<std::int64_t>(n) * u / T == static_cast<std::int64_t>(n) * (u + 1) / T) continue;
        lo = {std::min(lo.x, lows[u].x), std::min(lo.y, lows[u].y)};
        hi = {std::max(hi.x, highs[u].x), std::max(hi.y, highs[u].y)};
      }
      const double w = hi.x - lo.x, hh = hi.y - lo.y;
      const double max_cells = std::max(cells_per_point * static_cast<double>(n), 1024.0);
      cell = cell_side(w, hh, min_cell, max_cells);
      inv = 1.0 / cell;
      nx = static_cast<int>(w * inv) + 1;
      ny = static_cast<int>(hh * inv) + 1;
      start.resize(static_cast<size_t>(nx) * ny + 1);
      counts.resize(static_cast<size_t>(nx) * ny * T);
      runs.assign(T + 1, 0);
    }
    pool.barrier();
    const int cells = nx * ny;
    std::int32_t* mine = counts.data() + static_cast<size_t>(cells) * t;
    // This thread's band of cells (the whole rows of its points' bounding
    // box), cleared, then its points counted.
    int c_lo = 0, c_hi = cells - 1;
    if (T > 1) {
      c_lo = a < b ? cy(lows[t].y) * nx : cells;
      c_hi = a < b ? cy(highs[t].y) * nx + nx - 1 : -1;
    }
    span_lo[t] = c_lo;
    span_hi[t] = c_hi;
    if (c_lo <= c_hi) std::fill(mine + c_lo, mine + c_hi + 1, 0);
    for (int i = a; i < b; ++i) ++mine[cy(y[i]) * nx + cx(x[i])];
    // Each thread's first place per cell (cell by cell, thread by thread),
    // the cells split between the threads: their points counted, the
    // counts summed in thread order, then the places.
    const int c0 = share(cells, t, T), c1 = share(cells, t + 1, T);
    pool.barrier();
    std::int32_t total = 0;
    for (int u = 0; u < T; ++u) {
      const std::int32_t* theirs = counts.data() + static_cast<size_t>(cells) * u;
      for (int c = std::max(c0, span_lo[u]); c < std::min(c1, span_hi[u] + 1); ++c) total += theirs[c];
    }
    runs[t + 1] = total;
    pool.barrier();
    if (t == 0)
      for (int u = 0; u < T; ++u) runs[u + 1] += runs[u];
    pool.barrier();
    std::int32_t at = runs[t];
    for (int c = c0; c < c1; ++c) {
      start[c] = at;
      for (int u = 0; u < T; ++u) {
        if (c < span_lo[u] || c > span_hi[u]) continue;
        std::int32_t& k = counts[static_cast<size_t>(cells) * u + c];
        const std::int32_t m = k;
        k = at;
        at += m;
      }
    }
    if (t == T - 1) start[cells] = at;
    pool.barrier();
    for (int i = a; i < b; ++i) {
      const int ci = cx(x[i]), ri = cy(y[i]);
      const std::int32_t place = mine[ri * nx + ci]++;
      items[place] = i;
      sorted[place] = {x[i], y[i]};
      sorted_cx[place] = ci;
      sorted_cy[place] = ri;
      if (tag) sorted_tag[place] = tag[i];
    }
  });
}

namespace {

// Smallest distance and pairs closer than `touch` among the bucketed
// points: exact when the smallest distance is below the cells' size
// (every such pair lies in neighbouring cells); else {inf, touching} and
// the caller falls back to the sweep. Each point meets the points after it
// in its cell and the next cell of its row, then the three cells below it
// in the next row: two runs of the cell order, every neighbouring pair
// once. Squared distances compared, one root at the end (the root is
// monotone: the same bits as the smallest root); a pair touches when its
// root is below `touch`, tested exactly for the few pairs near it.
std::pair<double, int> closest_in_cells(const IndicatorBuckets& b, double touch, int threads, ThreadTeam& team) {
  const LargeVector<Vec2>& p = b.sorted;
  const int n = static_cast<int>(b.items.size());
  double best2 = std::numeric_limits<double>::infinity();
  int touching = 0;
  const double near2 = touch * touch * (1.0 + 1e-12);
  auto points = [&](int lo, int hi, double& best, int& touches) {
    auto run = [&](Vec2 u, int v0, int v1) {
#if defined(__SSE2__)
      // Eight points at a time, those past v1 masked (the points have
      // eight of padding past their end): most runs take one block, so
      // the loop's exit repeats from point to point. Each lane the scalar's
      // squared distance (the smallest is the same in any order); lanes
      // near touching tested one by one.
      const __m128d ux = _mm_set1_pd(u.x), uy = _mm_set1_pd(u.y), n2 = _mm_set1_pd(near2);
      const __m128d inf = _mm_set1_pd(std::numeric_limits<double>::infinity());
      __m128d low = inf;
      for (int v = v0; v < v1; v += 8) {
        const __m128d left = _mm_set1_pd(static_cast<double>(v1 - v));
        __m128d d2[4];
        for (int h = 0; h < 4; ++h) {
          __m128d x, y;
          lanes::split(_mm_loadu_pd(&p[v + 2 * h].x), _mm_loadu_pd(&p[v + 2 * h + 1].x), x, y);
          const __m128d dx = _mm_sub_pd(x, ux), dy = _mm_sub_pd(y, uy);
          const __m128d in = _mm_cmplt_pd(_mm_set_pd(2 * h + 1, 2 * h), left);
          d2[h] = lanes::select(in, _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), inf);
        }
        const __m128d close = _mm_min_pd(_mm_min_pd(d2[0], d2[1]), _mm_min_pd(d2[2], d2[3]));
        low = _mm_min_pd(low, close);
        if (_mm_movemask_pd(_mm_cmplt_pd(close, n2))) {
          double lane[8];
          for (int h = 0; h < 4; ++h) _mm_storeu_pd(lane + 2 * h, d2[h]);
          for (const double l : lane)
            if (l < near2) touches += std::sqrt(l) < touch;
        }
      }
      double lane[2];
      _mm_storeu_pd(lane, low);
      best = std::min(best, std::min(lane[0], lane[1]));
#else
      for (int v = v0; v < v1; ++v) {
        const double d2 = norm2(p[v] - u);
        best = std::min(best, d2);
        if (d2 < near2) touches += std::sqrt(d2) < touch;
      }
#endif
    };
    for (int u = lo; u < hi; ++u) {
      const int x = b.sorted_cx[u], y = b.sorted_cy[u], c = y * b.nx + x;
      run(p[u], u + 1, b.start[c + (x + 1 < b.nx ? 2 : 1)]);
      if (y + 1 < b.ny) {
        const int below = c + b.nx;
        run(p[u], b.start[below - (x > 0 ? 1 : 0)], b.start[below + (x + 1 < b.nx ? 2 : 1)]);
      }
    }
  };
  if (threads > 1 && n >= 4096) {
    // Each thread its share; the minimum and the count are the same in any order.
    std::vector<double> best(threads, std::numeric_limits<double>::infinity());
    std::vector<int> touches(threads, 0);
    team.run(threads, [&](int t, int tn) { points(share(n, t, tn), share(n, t + 1, tn), best[t], touches[t]); });
    for (int t = 0; t < threads; ++t) {
      best2 = std::min(best2, best[t]);
      touching += touches[t];
    }
  } else {
    points(0, n, best2, touching);
  }
  const double best = std::sqrt(best2);
  if (!(best < b.cell)) return {std::numeric_limits<double>::infinity(), touching};
  return {best, touching};
}

// The sector (0 .. S - 1) of offset d from a target, as
// min(S - 1, int(a / sector)) with a = atan2(d.y, d.x) in [0, 2 pi): first
// from an approximation of the angle (error below 1e-5 rad), kept when it
// lies farther than 1e-4 rad from every sector boundary (the exact angle
// is then in the same sector), else from atan2 itself. The same sector
// bit for bit, at a fraction of atan2's cost. (inv_sector: 1 / sector; the
// approximate angle is divided by a product, the margin covers it.)
inline int sector_of(Vec2 d, int S, double sector, double inv_sector) {
  constexpr double two_pi = 2.0 * std::numbers::pi, margin = 1e-4;
  const double ax = std::abs(d.x), ay = std::abs(d.y);
  const double z = ax >= ay ? ay / ax : ax / ay;  // (d is not 0)
  const double z2 = z * z;
  // atan on [0, 1] (Abramowitz and Stegun 4.4.49, |error| <= 1e-5).
  double t = z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * (-0.0851330 + z2 * 0.0208351))));
  if (ay > ax) t = 0.5 * std::numbers::pi - t;
  if (d.x < 0.0) t = std::numbers::pi - t;
  if (d.y < 0.0) t = two_pi - t;
  const double q = t * inv_sector;  // (>= 0: the cast is the floor)
  const double k = static_cast<double>(static_cast<int>(q));
  if ((q - k) * sector > margin && (k + 1.0 - q) * sector > margin && k >= 0.0 && k < S) return static_cast<int>(k);
  double a = std::atan2(d.y, d.x);
  if (a < 0.0) a += two_pi;
  return std::min(S - 1, static_cast<int>(a / sector));
}

}  // namespace

int indicator_sector(Vec2 offset, int sectors) {
  const double sector = 2.0 * std::numbers::pi / sectors;
  return sector_of(offset, sectors, sector, 1.0 / sector);
}

void indicator_sectors(const Vec2* offsets, int n, int sectors, int* out) {
  if (sectors < 1 || sectors > 360) {
    for (int j = 0; j < n; ++j) out[j] = indicator_sector(offsets[j], sectors);
    return;
  }
  sector_table::sectors(offsets, n, sector_table::table_for(sectors).data(), sector_table::bins_for(sectors), sectors, out);
}

void Indicators::Impl::add(const State& s, const StepCensus& census) {
  // (Only without failures: the census and the cells hold every agent.)
  const bool mine = census.step == s.step && s.failed_at.empty();
  const bool pairs = mine && census.exact && census.touch == touch_distance();
  const bool cells = mine && census.cell_start != nullptr;
  // (The step's per-target counts when they are the indicators' own.)
  const bool targets = mine && census.near != nullptr && census.committed != nullptr && census.count_radius == params_.count_radius &&
                       census.sector_radius == params_.sector_radius && census.sectors == params_.sectors;
  add_state(s, pairs ? &census : nullptr, cells ? &census : nullptr, targets ? &census : nullptr);
}

// The agents the indicators count this step (the working ones), in slot
// order: the state's own arrays, or copies of the working agents' entries.
Indicators::Impl::Counted Indicators::Impl::count_agents(const State& s) {
  StepIndicators& r = last_;
  // Only working agents count (failures: the state says who has failed).
  int working = agents_;
  const bool all_work = s.failed_at.empty();
  if (!all_work) {
    works_.assign(agents_, 1);
    working = 0;
    for (int i = 0; i < agents_; ++i) {
      works_[i] = s.working(i);
      working += works_[i];
      if (!works_[i] && failed_step_[i] < 0) failed_step_[i] = s.step;
    }
  }
  r.working = working;
  // The counted agents in slot order (the state's own order: read in
  // sequence; the queries below do not depend on the order).
  const double *px = s.x.data(), *py = s.y.data();
  const std::int32_t* pt = s.target.data();
  int counted = agents_;
  if (!all_work) {
    xs_.clear();
    ys_.clear();
    tgt_.clear();
    for (int k = 0; k < agents_; ++k) {
      if (!works_[s.id[k]]) continue;
      xs_.push_back(s.x[k]);
      ys_.push_back(s.y[k]);
      tgt_.push_back(s.target[k]);
    }
    px = xs_.data();
    py = ys_.data();
    pt = tgt_.data();
    counted = static_cast<int>(xs_.size());
  }
  return {px, py, pt, counted, working, all_work};
}

// Per target: the agents near it, committed to it and its occupied
// sectors, into the step's record and the run's sums.
void Indicators::Impl::count_targets(const State& s, const Counted& c, const StepCensus* census, const StepCensus* grid,
                                     const StepCensus* counted_targets) {
  StepIndicators& r = last_;
  const int S = params_.sectors;
  const std::int16_t* table = sector_table::table_for(S).data();  // (the sectors: sector_table.hpp)
  const double bins = sector_table::bins_for(S);
  const double cr2 = params_.count_radius * params_.count_radius;
  const double sr2 = params_.sector_radius * params_.sector_radius;
  const double reach = std::max(params_.count_radius, params_.sector_radius);
  const double *px = c.px, *py = c.py;
  const std::int32_t* pt = c.pt;
  const int counted = c.counted;
  // The agents committed to each target (entry 0: to none), unless the
  // step's census has them.
  if (!counted_targets) {
    committed_tally_.assign(targets_ + 1, 0);
    for (int k = 0; k < counted; ++k) ++committed_tally_[pt[k] >= 0 && pt[k] < targets_ ? pt[k] + 1 : 0];
  }
  // Per target: the agents near it and their sectors, from the cells
  // within reach of it (each target its own entries).
  // The closest pair's cells, a little larger than the last step's closest
  // distance; the targets' queries use them too when that visits fewer
  // cells than there are agents, else cells of their own reach.
  // (With the step's census there are no pair cells: the targets' own.)
  const double touch = touch_distance();
  // A small swarm is scanned whole: cells cost more than they save there
  // (the same points meet the same exact tests, so the same counts).
  const bool small = counted <= small_swarm;
  const bool pair_search = counted >= 2 && !census && !small;
  if (pair_search) pair_cells_.build(px, py, counted, std::max(touch, 1.25 * pair_guess_), 2.0, threads_, nullptr, &team());
  const double span = 2.0 * reach * pair_cells_.inv + 2.0;
  const bool reuse = pair_search && static_cast<double>(targets_) * span * span <= static_cast<double>(counted);
  // (Cells of the reach: three rows per target. Half the reach leaves
  // out more points but was slower with five rows, twice it too. The
  // step's cells when it has them.)
  if (!reuse && !grid && !small) near_cells_.build(px, py, counted, reach, 4.0, threads_, pt, &team());
  const IndicatorBuckets& nb = reuse ? pair_cells_ : near_cells_;
  // Per target, row by row of the cells within reach, the cells of a row
  // that the disc of radius `reach` meets, as one run of the cell order
  // (a margin for the rounding of the cells' edges: a point closer than
  // reach is never left out; the tests below are exact). Counted without
  // branches; the points within the sector radius are collected and their
  // sectors found after the run (once all are occupied, the rest only
  // count).
  // (The near cells keep each point's committed target, read in sequence;
  // the few tests in the pair cells read it through the point's slot.)
  const std::int32_t* tags = reuse ? nullptr : nb.sorted_tag.data();
  // One target's counts into the step's record and the run's sums.
  auto record = [&](int k, int near, int both, int filled) {
    const int committed = counted_targets ? counted_targets->committed[k] : committed_tally_[k + 1];
    r.near[k] = near;
    r.committed[k] = committed;
    r.near_committed[k] = both;
    r.occupied[k] = filled;
    const bool entrapped = filled == S;
    if (entrapped && !first_each_[k]) first_each_[k] = s.step;
    sum_near_[k] += near;
    sum_committed_[k] += committed;
    sum_occupancy_[k] += static_cast<double>(filled) / S;
    steps_entrapped_[k] += entrapped;
  };
  auto count_target = [&](int k) {
    // (Counted by the step already.)
    if (counted_targets) {
      record(k, counted_targets->near[k], counted_targets->near_committed[k], counted_targets->occupied[k]);
      return;
    }
    const Vec2 t = s.targets[k].position;
    sector_table::TargetTally tally(table, bins, S, cr2, sr2);
    // One agent at `at`, committed to `tag`.
    auto point = [&](Vec2 at, std::int32_t tag) { tally.point(at - t, tag == k); };
    if (grid) {
      // The step's cells, the slots in cell order: every agent within reach
      // is in the rows and columns of the square around the target (the
      // step's cell index is monotone, and a rounded offset below reach
      // means one below it), the state read in sequence. (Rows clipped to
      // the disc, as below, were slower: the step's cells are small.)
      const int x0 = grid->cx(t.x - reach), x1 = grid->cx(t.x + reach);
      for (int yy = grid->cy(t.y - reach); yy <= grid->cy(t.y + reach); ++yy) {
        const int row = yy * grid->nx;
        const int q1 = grid->cell_start[row + x1 + 1];
        for (int q = grid->cell_start[row + x0]; q < q1; ++q) point({px[q], py[q]}, pt[q]);
      }
    } else if (small) {
      for (int q = 0; q < counted; ++q) point({px[q], py[q]}, pt[q]);
    } else {
      const double margin = 1e-9 * (nb.cell + std::abs(nb.lo.x) + std::abs(nb.lo.y) + std::abs(t.x) + std::abs(t.y));
      const double reach2 = reach * reach;
      for (int yy = nb.cy(t.y - reach); yy <= nb.cy(t.y + reach); ++yy) {
        const double band_lo = nb.lo.y + yy * nb.cell, band_hi = band_lo + nb.cell;
        const double dy = std::max(0.0, std::max(band_lo - t.y, t.y - band_hi) - margin);
        if (dy >= reach) continue;
        const double half = std::sqrt(reach2 - dy * dy) * (1.0 + 1e-9) + margin;
        const int row = yy * nb.nx;
        const int q1 = nb.start[row + nb.cx(t.x + half) + 1];
        for (int q = nb.start[row + nb.cx(t.x - half)]; q < q1; ++q) point(nb.sorted[q], tags ? tags[q] : pt[nb.items[q]]);
      }
    }
    tally.flush();
    record(k, tally.near, tally.both, tally.filled);
  };
  if (threads_ > 1 && targets_ > 1 && !counted_targets) {
    std::atomic<int> next{0};  // (targets handed out one at a time)
    team().run(threads_, [&](int, int) {
      for (int k; (k = next.fetch_add(1, std::memory_order_relaxed)) < targets_;) count_target(k);
    });
  } else {
    for (int k = 0; k < targets_; ++k) count_target(k);
  }
}

// Per agent: path lengths, velocity correlation and decision switches.
void Indicators::Impl::follow_agents(const State& s, const Counted& c) {
  StepIndicators& r = last_;
  const bool all_work = c.all_work;
  const int working = c.working;
  // Path lengths, velocity correlation and decision switches (from step 1);
  // the correlations are summed in id order afterwards (the same bits
  // whatever the threads).
  std::int64_t switches = 0;
  const bool later = steps_seen_ > 0;
  // (By slot: the state in sequence, each agent's record where its slot
  // was last step; slots change little from step to step, so the records
  // too are read nearly in sequence.)
  prev_next_.resize(agents_);
  corr_slot_.resize(agents_);
  // (The records are read through the ids, anywhere in two arrays that
  // the step has pushed out of the caches: each agent asks for the slot
  // entry of the agent 32 slots on and for the record of the one 8 on,
  // whose slot entry has arrived by then. Only the speed depends on it.)
  auto agent = [&](int k, std::int64_t& sw) {
    if (k + 32 < agents_) __builtin_prefetch(&last_slot_[s.id[k + 32]]);
    if (k + 8 < agents_) {
      const int ahead = last_slot_[s.id[k + 8]];
      if (ahead >= 0) __builtin_prefetch(&prev_[ahead]);
    }
    const int i = s.id[k];
    const int j = last_slot_[i];
    const Previous q = j >= 0 ? prev_[j] : Previous{};
    const Vec2 p{s.x[k], s.y[k]}, v{s.vx[k], s.vy[k]};
    const int target = s.target[k];
    const double speed = norm(v);
    double travelled = q.travelled;
    if (later) travelled += norm(p - Vec2{q.x, q.y});
    if (later && (all_work || works_[i])) {
      const Vec2 u{q.vx, q.vy};
      const double a = speed, b = norm(u);  // (the speed the last step computed, the same bits)
      corr_slot_[k] = (a == 0.0 && b == 0.0) ? 1.0 : (a == 0.0 || b == 0.0) ? 0.0 : std::clamp(dot(v, u) / (a * b), -1.0, 1.0);
      sw += q.target >= 0 && target != q.target;
    } else {
      corr_slot_[k] = corr_[i];  // (kept)
    }
    prev_next_[k] = {p.x, p.y, v.x, v.y, travelled, target};
  };
  if (threads_ > 1 && agents_ > 4096) {
    std::vector<std::int64_t> part(threads_, 0);  // (a sum: the same in any order)
    team().run(threads_, [&](int t, int tn) {
      auto& mine = part[t];
      decltype(switches) count = 0;
      for (int k = share(agents_, t, tn); k < share(agents_, t + 1, tn); ++k) agent(k, count);
      mine = count;
    });
    for (const auto v : part) switches += v;
  } else {
    for (int k = 0; k < agents_; ++k) agent(k, switches);
  }
  // (Each slot k read only its own agent's entry above.)
  if (s.slot.size() == static_cast<size_t>(agents_))
    last_slot_.assign(s.slot.begin(), s.slot.end());
  else
    for (int k = 0; k < agents_; ++k) last_slot_[s.id[k]] = k;
  prev_.swap(prev_next_);
  switches_ += switches;
  // The correlations by id (read through the slots, anywhere: split
  // between the threads), and their sum in id order (one thread: the same
  // bits whatever the threads).
  auto by_id = [&](int lo, int hi) {
    for (int i = lo; i < hi; ++i) {
      if (i + 16 < hi) __builtin_prefetch(&corr_slot_[last_slot_[i + 16]]);
      corr_[i] = corr_slot_[last_slot_[i]];
    }
  };
  if (threads_ > 1 && agents_ > 4096) {
    team().run(threads_, [&](int t, int tn) { by_id(share(agents_, t, tn), share(agents_, t + 1, tn)); });
  } else {
    by_id(0, agents_);
  }
  double corr_sum = 0.0;
  if (later && all_work) {
    for (int i = 0; i < agents_; ++i) corr_sum += corr_[i];
  } else if (later) {
    for (int i = 0; i < agents_; ++i)
      if (works_[i]) corr_sum += corr_[i];
  }
  r.mean_velocity_correlation = later && working > 0 ? corr_sum / working : 1.0;
  if (later) {
    sum_corr_ += corr_sum;
    corr_count_ += working;
    working_steps_ += working;
  }
}

// The step's closest pair and collisions.
void Indicators::Impl::closest_pairs_of(const Counted& c, const StepCensus* census) {
  StepIndicators& r = last_;
  const double touch = touch_distance();
  const double *px = c.px, *py = c.py;
  const int counted = c.counted;
  // Safety: the closest pair and collisions, from cells a little larger
  // than the last step's closest distance (the sweep when that misses).
  std::pair<double, int> pairs{std::numeric_limits<double>::infinity(), 0};
  if (census) {
    pairs = {census->min_distance, census->touching};
    pair_guess_ = std::isfinite(pairs.first) ? pairs.first : 0.0;
  } else if (counted >= 2) {
    // (A small swarm: the sweep, exact, without cells; count_targets built none.)
    pairs = counted <= small_swarm ? std::pair<double, int>{std::numeric_limits<double>::infinity(), 0}
                                   : closest_in_cells(pair_cells_, touch, threads_, team());
    if (!std::isfinite(pairs.first)) {
      sweep_.resize(counted);
      for (int k = 0; k < counted; ++k) sweep_[k] = {px[k], py[k]};
      pairs = closest_pairs(sweep_, touch);
    }
    pair_guess_ = std::isfinite(pairs.first) ? pairs.first : 0.0;
  }
  r.min_distance = pairs.first;
  r.collisions = pairs.second;
  overall_min_distance_ = std::min(overall_min_distance_, pairs.first);
  total_collisions_ += pairs.second;
}

void Indicators::Impl::add_state(const State& s, const StepCensus* census, const StepCensus* grid, const StepCensus* counted_targets) {
  StepIndicators& r = last_;
  r.step = s.step;
  const int S = params_.sectors;
  const Counted c = count_agents(s);                   // the working agents
  count_targets(s, c, census, grid, counted_targets);  // near, committed, sectors per target
  bool all = targets_ > 0, any = false;
  for (int k = 0; k < targets_; ++k) {
    all = all && r.occupied[k] == S;
    any = any || r.occupied[k] == S;
  }
  follow_agents(s, c);  // path lengths, velocity correlation, decision switches
  const int working = c.working;
  steps_all_entrapped_ += all;
  // Grouping imbalance: mean |agents near target k - agents / targets|.
  if (targets_ > 0) {
    double dev = 0.0;
    for (int k = 0; k < targets_; ++k) dev += std::abs(r.near[k] - static_cast<double>(working) / targets_);
    sum_imbalance_ += dev / targets_;
  }
  if (any && !first_one_) first_one_ = s.step;
  if (all && !first_all_) {
    first_all_ = s.step;
    double travelled = 0.0;  // (summed in id order)
    for (int i = 0; i < agents_; ++i) travelled += prev_[last_slot_[i]].travelled;
    distance_to_entrap_ = agents_ > 0 ? travelled / agents_ : 0.0;
  }
  closest_pairs_of(c, census);  // safety: the closest pair and collisions
  ++steps_seen_;
}

// ---- Indicators: the public side, each call handed to its Impl ----

Indicators::Indicators(IndicatorParams params, int agents, int targets) : impl_(std::make_unique<Impl>(params, agents, targets)) {}
Indicators::~Indicators() = default;
Indicators::Indicators(Indicators&&) noexcept = default;
Indicators& Indicators::operator=(Indicators&&) noexcept = default;
void Indicators::add(const State& s) { impl_->add_state(s, nullptr, nullptr, nullptr); }
void Indicators::add(const State& s, const StepCensus& census) { impl_->add(s, census); }
double Indicators::touch_distance() const { return impl_->touch_distance(); }
void Indicators::ask_target_census(Simulation& sim) const {
  const IndicatorParams& p = impl_->params_;
  sim.set_target_census(p.count_radius, p.sector_radius, p.sectors);
}
std::int64_t Indicators::states_added() const { return impl_->steps_seen_; }
void Indicators::set_threads(int threads) { impl_->threads_ = threads < 1 ? 1 : threads; }
int Indicators::threads() const { return impl_->threads_; }
void Indicators::share_team(std::shared_ptr<ThreadTeam> team) { impl_->team_ = std::move(team); }
const StepIndicators& Indicators::last() const { return impl_->last_; }
const std::vector<double>& Indicators::velocity_correlation() const { return impl_->corr_; }
std::optional<std::int64_t> Indicators::first_one() const { return impl_->first_one_; }
std::optional<std::int64_t> Indicators::first_all() const { return impl_->first_all_; }
const std::vector<std::optional<std::int64_t>>& Indicators::first_each() const { return impl_->first_each_; }
std::optional<std::int64_t> Indicators::first_all_each() const { return impl_->first_all_each(); }
std::optional<double> Indicators::distance_to_entrap() const { return impl_->distance_to_entrap_; }
Json Indicators::summary() const { return impl_->summary(); }
std::string Indicators::csv_header() const { return impl_->csv_header(); }
std::string Indicators::csv_row() const { return impl_->csv_row(); }

IndicatorFeed::IndicatorFeed(Simulation& sim, Indicators& indicators, std::int64_t every)
    : sim_(sim),
      ind_(indicators),
      every_(every < 1 ? 1 : every),
      added_(indicators.states_added() > 0 ? indicators.last().step : -1),
      threads_(indicators.threads()) {
  sim_.set_pair_census(ind_.touch_distance());
  ind_.ask_target_census(sim_);
  ind_.share_team(sim_.thread_team());
}

ThreadTeam& Indicators::Impl::team() {
  if (!team_ || team_->size() < threads_) team_ = std::make_shared<ThreadTeam>(threads_);
  return *team_;
}

bool IndicatorFeed::step() {
  bool added = false;
  // The indicators' team follows the step's (one thread on a busy machine).
  ind_.set_threads(sim_.team() == 1 ? 1 : threads_);
  sim_.step([&](const State& s, const StepCensus& pairs) {
    if (s.step % every_ != 0 || s.step <= added_) return;
    ind_.add(s, pairs);
    added_ = s.step;
    added = true;
  });
  return added;
}

bool IndicatorFeed::finish() {
  if (sim_.state().step <= added_) return false;
  ind_.add(sim_.state());
  added_ = sim_.state().step;
  return true;
}

std::optional<std::int64_t> Indicators::Impl::first_all_each() const {
  std::int64_t latest = 0;
  for (const auto& f : first_each_) {
    if (!f) return std::nullopt;
    latest = std::max(latest, *f);
  }
  return first_each_.empty() ? std::nullopt : std::optional<std::int64_t>(latest);
}

namespace {
Json step_or_never(const std::optional<std::int64_t>& s) { return s ? Json(*s) : Json("never"); }
}  // namespace

Json Indicators::Impl::summary() const {
  Json j;
  j["params"] = {{"count_radius", params_.count_radius},
                 {"sectors", params_.sectors},
                 {"sector_radius", params_.sector_radius},
                 {"body_radius", params_.body_radius}};
  if (params_.every > 1) j["params"]["every"] = params_.every;
  // (The last step seen: the run's length, also with every > 1.)
  j["steps"] = steps_seen_ > 0 ? last_.step : 0;
  j["first_step_one_target_entrapped"] = step_or_never(first_one_);
  j["first_step_all_targets_entrapped_at_once"] = step_or_never(first_all_);
  j["first_step_every_target_entrapped_at_least_once"] = step_or_never(first_all_each());
  if (params_.seconds_per_step > 0.0) {
    // The same moments in seconds, for comparison with real-robot times.
    const double dt = params_.seconds_per_step;
    auto seconds = [dt](std::optional<std::int64_t> s) { return s ? Json(static_cast<double>(*s) * dt) : Json("never"); };
    j["params"]["seconds_per_step"] = dt;
    j["first_time_one_target_entrapped_s"] = seconds(first_one_);
    j["first_time_all_targets_entrapped_at_once_s"] = seconds(first_all_);
    j["first_time_every_target_entrapped_at_least_once_s"] = seconds(first_all_each());
  }
  j["mean_distance_to_entrap_all_m"] = distance_to_entrap_ ? Json(*distance_to_entrap_) : Json("never");
  j["min_inter_agent_distance_m"] = std::isfinite(overall_min_distance_) ? Json(overall_min_distance_) : Json(nullptr);
  j["collision_pair_steps"] = total_collisions_;
  j["mean_velocity_correlation"] = corr_count_ > 0 ? Json(sum_corr_ / corr_count_) : Json(nullptr);
  // Per working agent-step (every agent-step without failures).
  // (With every > 1: switches between the states seen, per 100 steps.)
  const double agent_steps = params_.failures ? static_cast<double>(std::max<std::int64_t>(1, working_steps_ * params_.every))
                                              : static_cast<double>(agents_) * std::max<std::int64_t>(1, steps_seen_ > 0 ? last_.step : 0);
  j["decision_switches_per_agent_per_100_steps"] = 100.0 * switches_ / agent_steps;
  const double n = static_cast<double>(std::max<std::int64_t>(1, steps_seen_));
  j["fraction_of_steps_all_targets_entrapped"] = steps_all_entrapped_ / n;
  j["mean_grouping_imbalance"] = sum_imbalance_ / n;
  double occupancy = 0.0;
  for (int k = 0; k < targets_; ++k) occupancy += sum_occupancy_[k] / n;
  j["mean_sector_occupancy"] = targets_ > 0 ? occupancy / targets_ : 0.0;
  if (params_.failures) {
    // Who failed, and when (in id order).
    j["failures"] = Json::array();
    std::int64_t failed = 0;
    for (int i = 0; i < agents_; ++i)
      if (failed_step_[i] >= 0) {
        ++failed;
        j["failures"].push_back({{"id", i}, {"step", failed_step_[i]}});
      }
    j["agents_failed"] = failed;
    j["mean_working_agents"] = steps_seen_ > 1 ? Json(static_cast<double>(working_steps_) / (steps_seen_ - 1)) : Json(agents_);
  }
  j["targets"] = Json::array();
  for (int k = 0; k < targets_; ++k)
    j["targets"].push_back({{"id", k},
                            {"first_step_entrapped", step_or_never(first_each_[k])},
                            {"fraction_of_steps_entrapped", steps_entrapped_[k] / n},
                            {"mean_agents_near", sum_near_[k] / n},
                            {"mean_agents_committed", sum_committed_[k] / n},
                            {"mean_sector_occupancy", sum_occupancy_[k] / n}});
  return j;
}

std::string Indicators::Impl::csv_header() const {
  std::string h = "step,min_distance,collisions,mean_velocity_correlation";
  if (params_.failures) h += ",working";
  for (int k = 0; k < targets_; ++k) {
    const std::string t = std::to_string(k);
    for (const char* name : {",near_", ",committed_", ",near_committed_", ",occupied_"}) h.append(name).append(t);
  }
  h += '\n';
  return h;
}

std::string Indicators::Impl::csv_row() const {
  std::string row = std::to_string(last_.step);
  row += ',';
  append_number(row, last_.min_distance);
  row += ',';
  row.append(std::to_string(last_.collisions));
  row += ',';
  append_number(row, last_.mean_velocity_correlation);
  if (params_.failures) {
    row += ',';
    row.append(std::to_string(last_.working));
  }
  for (int k = 0; k < targets_; ++k)
    for (const int v : {last_.near[k], last_.committed[k], last_.near_committed[k], last_.occupied[k]}) {
      row += ',';
      row.append(std::to_string(v));
    }
  row += '\n';
  return row;
}

Json metrics_json(const Indicators& indicators, const State& final_state) {
  Json m = indicators.summary();
  m.update(contact_counters(final_state));
  return m;
}

}  // namespace entrap
