#pragma once
// The targets in a grid of their own (internal), written into a
// controller's step values by prepare_step, so that an agent's command
// visits the targets near it instead of all of them: the best target under
// a score whose lower bound grows with the distance (AGENT's Seq decision,
// GRN's nearest target), and, in a second, finer grid (RunGrid, below),
// the targets within a radius (AGENT's Eq. 4).
// Exact: the queries return what a scan of every target returns, ties
// included (docs/journal/performance.md, "Many targets").
//
// Layout, from the region's first double (all doubles; indices stored as
// exact integers):
//   [0] G (cells per side; 0: no index), [1] x0, [2] y0 (metres: the grid's
//   corner), [3] w (metres per cell), [4] 1 / w, [5] the smallest first
//   key, [6] the smallest of both keys;
//   per cell 6: its targets' x min, x max, y min, y max, smallest first key,
//   smallest of both keys;
//   G*G + 1 cell starts into the cell order;
//   per target its span index, in cell order (within a cell by first key,
//   then ascending);
//   per target its place in the cell order, by span index;
//   `copies` arrays of `stride` doubles: per-target values in cell order
//   (padded with infinity).

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "entrap/vec2.hpp"

namespace entrap::target_index {

// Below this many targets no index is built (a scan is cheaper); tests set
// it to compare the index with the scan. The results are the same either way.
inline std::atomic<int>& threshold() {
  static std::atomic<int> t{48};
  return t;
}

// AGENT's Seq decision searches the run grid's disc around the agent when
// the square around that disc holds at most this many targets on average
// (else the grid's search): the measured break-even (docs/journal/performance.md).
// Tests set it to 0 and to infinity to try both searches. The choice is
// the same either way.
inline std::atomic<double>& disc_most() {
  static std::atomic<double> most{512.0};
  return most;
}

// Cells per side for `targets` targets (about 16 targets per cell).
inline int cells_per_side(int targets) { return std::max(1, static_cast<int>(std::sqrt(targets / 16.0))); }

// Levels of block minima of the cells' first keys for a grid of G cells a
// side: level k (1 to this) holds, at cell (x, y), the smallest first key
// of the 2^k by 2^k cells from there (where they fit).
inline std::size_t key_levels(int G) { return G > 1 ? static_cast<std::size_t>(std::bit_width(static_cast<unsigned>(G)) - 1) : 0; }

// Doubles the region needs for `targets` targets with `copies` per-target
// arrays of `stride` doubles each (0 when no index would be built).
inline std::size_t size(int targets, int copies, int stride) {
  if (targets < threshold().load(std::memory_order_relaxed)) return 1;
  const std::size_t g = static_cast<std::size_t>(cells_per_side(targets));
  return 7 + 6 * g * g + g * g + 1 + 2 * static_cast<std::size_t>(targets) + key_levels(static_cast<int>(g)) * g * g +
         static_cast<std::size_t>(copies) * stride;
}

// The half side (metres) of the square around p, for radius r, whose
// cells hold every target closer than r to p: r with a margin for the
// rounding of the cells' edges (w wide from x0, y0) and of p's coordinates.
inline double square_reach(double r, double w, double x0, double y0, Vec2 p) {
  return r * (1.0 + 1e-9) + 1e-9 * (w + std::abs(x0) + std::abs(y0) + std::abs(p.x) + std::abs(p.y));
}

// A view of a built region.
struct Grid {
  int G = 0;  // 0: none
  double x0 = 0, y0 = 0, w = 1, inv = 1;
  double key_min = 0, keys_min = 0;  // the smallest first key, the smallest of both
  const double* cell = nullptr;   // 6 per cell
  const double* start = nullptr;  // G*G + 1
  const double* order = nullptr;  // span index by cell-order place
  const double* place = nullptr;  // cell-order place by span index
  const double* copy = nullptr;   // the copies, `stride` apart
  const double* levels = nullptr; // key_levels(G) levels of G*G block minima (level k at (k - 1) * G*G)
  int targets = 0, stride = 0;

  explicit operator bool() const { return G > 0; }
  int column(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0) * inv)), 0, G - 1); }
  int row(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0) * inv)), 0, G - 1); }
  int first(int c) const { return static_cast<int>(start[c]); }
  int last(int c) const { return static_cast<int>(start[c + 1]); }
  int index(int k) const { return static_cast<int>(order[k]); }

  // A lower bound of dx*dx + dy*dy (as the scans compute it, dx = tx - p.x)
  // for every target of cell c: from the cell's own box, with the same
  // correctly rounded operations, so the bound holds bit for bit.
  double gap2(int c, Vec2 p) const {
    const double* b = cell + 6 * static_cast<std::size_t>(c);
    const double gx = p.x < b[0] ? b[0] - p.x : p.x > b[1] ? p.x - b[1] : 0.0;
    const double gy = p.y < b[2] ? b[2] - p.y : p.y > b[3] ? p.y - b[3] : 0.0;
    return gx * gx + gy * gy;
  }
  // The smallest first key of cell c's targets, and the smallest of both.
  double cell_key(int c) const { return cell[6 * static_cast<std::size_t>(c) + 4]; }
  double cell_keys(int c) const { return cell[6 * static_cast<std::size_t>(c) + 5]; }

  // The smallest first key of the cells that the square around p for
  // radius r (metres) meets: at most the first key of every target closer
  // than r to p (its squared distance below r * r, as the scans compute
  // it). Infinity when those cells are empty.
  // (From the blocks of the largest level that fits the square's cells:
  // blocks that together cover exactly those cells, overlapping where they
  // must, so the same minimum as cell by cell; four for a square of 2 to
  // 3 cells a side.)
  double square_key(Vec2 p, double r) const {
    const double m = square_reach(r, w, x0, y0, p);
    const int c0 = column(p.x - m), c1 = column(p.x + m), r0 = row(p.y - m), r1 = row(p.y + m);
    double key = std::numeric_limits<double>::infinity();
    const int side = std::min(c1 - c0, r1 - r0) + 1;
    if (side <= 1) {  // (one cell wide, or none: a radius below 0)
      for (int y = r0; y <= r1; ++y)
        for (int x = c0; x <= c1; ++x) key = std::min(key, cell_key(y * G + x));
      return key;
    }
    const int k = std::bit_width(static_cast<unsigned>(side)) - 1, s = 1 << k;
    const double* level = levels + static_cast<std::size_t>(k - 1) * G * G;
    const int last_y = r1 - s + 1, last_x = c1 - s + 1;
    for (int y = r0;; y += s) {
      const int yy = std::min(y, last_y);
      for (int x = c0;; x += s) {
        const int xx = std::min(x, last_x);
        key = std::min(key, level[yy * G + xx]);
        if (xx == last_x) break;
      }
      if (yy == last_y) break;
    }
    return key;
  }

  // A lower bound (metres, less a margin for the rounding of the cells'
  // edges) of the distance from p to any target in a cell of Chebyshev
  // ring r or farther around cell (cx, cy); infinity when there is none.
  double ring_gap(Vec2 p, int cx, int cy, int r) const {
    if (r == 0) return 0.0;
    const double margin = 1e-9 * (w + std::abs(x0) + std::abs(y0) + std::abs(p.x) + std::abs(p.y));
    double g = std::numeric_limits<double>::infinity();
    if (cx - r >= 0) g = std::min(g, p.x - (x0 + (cx - r + 1) * w));
    if (cx + r < G) g = std::min(g, (x0 + (cx + r) * w) - p.x);
    if (cy - r >= 0) g = std::min(g, p.y - (y0 + (cy - r + 1) * w));
    if (cy + r < G) g = std::min(g, (y0 + (cy + r) * w) - p.y);
    if (!std::isfinite(g)) return g;
    return std::max(0.0, g - margin);
  }

  // Calls f(cell) for the cells of ring r around (cx, cy) inside the grid.
  template <class F>
  void ring(int cx, int cy, int r, F&& f) const {
    if (r == 0) {
      f(cy * G + cx);
      return;
    }
    const int x_lo = std::max(0, cx - r), x_hi = std::min(G - 1, cx + r);
    for (const int y : {cy - r, cy + r})
      if (y >= 0 && y < G)
        for (int x = x_lo; x <= x_hi; ++x) f(y * G + x);
    const int y_lo = std::max(0, cy - r + 1), y_hi = std::min(G - 1, cy + r - 1);
    for (const int x : {cx - r, cx + r})
      if (x >= 0 && x < G)
        for (int y = y_lo; y <= y_hi; ++y) f(y * G + x);
  }
};

// Reads the region `at` (as written by build).
inline Grid view(const double* at, int targets, int stride) {
  Grid g;
  g.G = static_cast<int>(at[0]);
  if (g.G <= 0) return g;
  g.x0 = at[1];
  g.y0 = at[2];
  g.w = at[3];
  g.inv = at[4];
  g.key_min = at[5];
  g.keys_min = at[6];
  const std::size_t cells = static_cast<std::size_t>(g.G) * g.G;
  g.cell = at + 7;
  g.start = g.cell + 6 * cells;
  g.order = g.start + cells + 1;
  g.place = g.order + targets;
  g.levels = g.place + targets;
  g.copy = g.levels + key_levels(g.G) * cells;
  g.targets = targets;
  g.stride = stride;
  return g;
}

// A counting sort of targets 0 .. targets - 1 into `cells` cells (cell_of(i)),
// ascending index within each: start[0 .. cells] becomes each cell's first
// place in the cell order (start[cells]: targets), and place(i, c, k) is
// called for target i, in cell c, at place k.
template <class CellOf, class Place>
void sort_into_cells(int targets, std::size_t cells, CellOf&& cell_of, double* start, Place&& place) {
  std::fill(start, start + cells + 1, 0.0);
  for (int i = 0; i < targets; ++i) start[cell_of(i) + 1] += 1.0;
  for (std::size_t c = 1; c <= cells; ++c) start[c] += start[c - 1];
  for (int i = 0; i < targets; ++i) {
    const std::size_t c = cell_of(i);
    const int k = static_cast<int>(start[c]);
    start[c] += 1.0;
    place(i, c, k);
  }
  for (std::size_t c = cells; c > 0; --c) start[c] = start[c - 1];
  start[0] = 0.0;
}

// Builds the region `out` (size(targets, copies, stride) doubles) for
// targets at positions pos(i), with two keys per target, key(i, 0) and
// key(i, 1) (the cells keep the smallest first key and the smallest of
// both), and the per-target values value(j, i) of copy j. No index
// (G = 0) under the threshold, or when a position, a key or the extent is
// not finite.
template <class Pos, class Key, class Value>
void build(int targets, int copies, int stride, Pos&& pos, Key&& key, Value&& value, std::span<double> out) {
  out[0] = 0.0;
  if (targets < threshold().load(std::memory_order_relaxed) || out.size() < size(targets, copies, stride)) return;
  const int G = cells_per_side(targets);
  double lo_x = pos(0).x, lo_y = pos(0).y, hi_x = lo_x, hi_y = lo_y, key_min = key(0, 0), keys_min = key_min;
  for (int i = 0; i < targets; ++i) {
    const Vec2 p = pos(i);
    const double k = key(i, 0), k1 = key(i, 1);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(k) || !std::isfinite(k1)) return;
    keys_min = std::min({keys_min, k, k1});
    lo_x = std::min(lo_x, p.x);
    hi_x = std::max(hi_x, p.x);
    lo_y = std::min(lo_y, p.y);
    hi_y = std::max(hi_y, p.y);
    key_min = std::min(key_min, k);
  }
  const double extent = std::max(hi_x - lo_x, hi_y - lo_y);
  if (!std::isfinite(extent)) return;  // (an extent past the doubles: the scan)
  const double w = extent > 0.0 ? extent / G * (1.0 + 1e-12) : 1.0;
  out[1] = lo_x;
  out[2] = lo_y;
  out[3] = w;
  out[4] = 1.0 / w;
  out[5] = key_min;
  out[6] = keys_min;
  out[0] = G;
  const std::size_t cells = static_cast<std::size_t>(G) * G;
  double* cell = out.data() + 7;
  double* start = cell + 6 * cells;
  double* order = start + cells + 1;
  double* place = order + targets;
  double* levels = place + targets;
  double* copy = levels + key_levels(G) * cells;
  const Grid g = view(out.data(), targets, stride);
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < cells; ++c) {
    cell[6 * c] = inf;
    cell[6 * c + 1] = -inf;
    cell[6 * c + 2] = inf;
    cell[6 * c + 3] = -inf;
    cell[6 * c + 4] = inf;
    cell[6 * c + 5] = inf;
  }
  // Into cells (ascending span index within each), each cell's box and keys.
  auto cell_of = [&](int i) {
    const Vec2 p = pos(i);
    return static_cast<std::size_t>(g.row(p.y)) * G + g.column(p.x);
  };
  sort_into_cells(targets, cells, cell_of, start, [&](int i, std::size_t c, int k) {
    const Vec2 p = pos(i);
    double* b = cell + 6 * c;
    b[0] = std::min(b[0], p.x);
    b[1] = std::max(b[1], p.x);
    b[2] = std::min(b[2], p.y);
    b[3] = std::max(b[3], p.y);
    b[4] = std::min(b[4], key(i, 0));
    b[5] = std::min({b[5], key(i, 0), key(i, 1)});
    order[k] = i;  // (place is written after the sort by key, below)
  });
  // The levels of block minima, each from the one below (four blocks of
  // half the side; infinity where a block does not fit).
  for (std::size_t k = 1; k <= key_levels(G); ++k) {
    double* level = levels + (k - 1) * cells;
    const double* below = k == 1 ? nullptr : level - cells;
    const int half = 1 << (k - 1), s = 2 * half;
    auto at = [&](int y, int x) { return below ? below[static_cast<std::size_t>(y) * G + x] : cell[6 * (static_cast<std::size_t>(y) * G + x) + 4]; };
    for (int y = 0; y < G; ++y)
      for (int x = 0; x < G; ++x)
        level[static_cast<std::size_t>(y) * G + x] = y + s <= G && x + s <= G ? std::min({at(y, x), at(y, x + half), at(y + half, x), at(y + half, x + half)}) : inf;
  }
  // Within each cell, by first key (then index): a search can leave a cell
  // at the first target whose bound no longer wins. (Sorted as (key,
  // index) pairs side by side, not through the keys' array.)
  thread_local std::vector<std::pair<double, int>> keyed;
  keyed.resize(static_cast<std::size_t>(targets));
  for (int k = 0; k < targets; ++k) {
    const int i = static_cast<int>(order[k]);
    keyed[k] = {key(i, 0), i};
  }
  for (std::size_t c = 0; c < cells; ++c)
    std::sort(keyed.begin() + static_cast<std::ptrdiff_t>(start[c]), keyed.begin() + static_cast<std::ptrdiff_t>(start[c + 1]));
  for (int k = 0; k < targets; ++k) {
    order[k] = keyed[k].second;
    place[keyed[k].second] = k;
  }
  // The copies in cell order (infinity past the last target).
  for (int j = 0; j < copies; ++j) std::fill(copy + static_cast<std::size_t>(j) * stride + targets, copy + static_cast<std::size_t>(j + 1) * stride, inf);
  for (int k = 0; k < targets; ++k) {
    const int i = keyed[k].second;
    for (int j = 0; j < copies; ++j) copy[static_cast<std::size_t>(j) * stride + k] = value(j, i);
  }
}

// A second grid of the targets, for the targets within a fixed radius
// (AGENT's Eq. 4): cells at least the radius wide (at most about four per
// target), so that the square around a query's disc meets a few rows, and
// the cells of one row that it meets hold their targets as one run of the
// cell order, tested without a branch per cell. Exact as the grid above.
//
// Layout: [0] columns (0: none), [1] rows, [2] x0, [3] y0 (metres), [4] w
// (metres per cell), [5] 1 / w; cells + 1 starts into the cell order
// (row-major; room for run_cells); per target, in cell order (within a
// cell by ascending index): x, y, the index, then `copies` per-target
// values, each array padded by four.
inline std::size_t run_cells(int targets) { return 4 * static_cast<std::size_t>(targets) + 16; }

// Doubles the run grid needs for `targets` targets with `copies` per-target
// values (1 under the threshold).
inline std::size_t run_size(int targets, int copies = 0) {
  if (targets < threshold().load(std::memory_order_relaxed)) return 1;
  return 6 + run_cells(targets) + 1 + static_cast<std::size_t>(3 + copies) * (static_cast<std::size_t>(targets) + 4);
}

struct RunGrid {
  int nx = 0, ny = 0;  // 0: none
  double x0 = 0, y0 = 0, w = 1, inv = 1;
  const double* start = nullptr;  // nx * ny + 1
  const double *x = nullptr, *y = nullptr, *index = nullptr;
  const double* copy = nullptr;  // the per-target values, `stride` apart
  std::size_t stride = 0;         // targets + 4

  explicit operator bool() const { return nx > 0; }
  int column(double px) const { return std::clamp(static_cast<int>(std::floor((px - x0) * inv)), 0, nx - 1); }
  int row(double py) const { return std::clamp(static_cast<int>(std::floor((py - y0) * inv)), 0, ny - 1); }

  // Calls f(b, e) for runs [b, e) of the cell order that together hold
  // every target closer than r to p (its squared distance below r * r, as
  // the scans compute it), and a few more: one run per row of the cells
  // that the square of side 2r around p (and a margin for the rounding of
  // the cells' edges) meets.
  template <class F>
  void runs(Vec2 p, double r, F&& f) const {
    const double m = square_reach(r, w, x0, y0, p);
    const int c0 = column(p.x - m), c1 = column(p.x + m), r0 = row(p.y - m), r1 = row(p.y + m);
    for (int yy = r0; yy <= r1; ++yy) {
      const std::size_t c = static_cast<std::size_t>(yy) * nx;
      f(static_cast<int>(start[c + c0]), static_cast<int>(start[c + c1 + 1]));
    }
  }
};

// Reads the run grid at `at` (as written by run_build).
inline RunGrid run_view(const double* at, int targets, int copies = 0) {
  RunGrid g;
  g.nx = static_cast<int>(at[0]);
  if (g.nx <= 0) return g;
  g.ny = static_cast<int>(at[1]);
  g.x0 = at[2];
  g.y0 = at[3];
  g.w = at[4];
  g.inv = at[5];
  g.start = at + 6;
  g.x = g.start + run_cells(targets) + 1;
  g.y = g.x + targets + 4;
  g.index = g.y + targets + 4;
  g.stride = static_cast<std::size_t>(targets) + 4;
  g.copy = copies > 0 ? g.index + g.stride : nullptr;
  return g;
}

// Builds the run grid `out` (run_size(targets, copies) doubles) for
// targets at positions pos(i), queries of radius `radius` (metres; the
// cells are at least that wide), and the per-target values value(j, i) of
// copy j. None (columns 0) under the threshold, for a radius that is not
// positive and finite, or when a position, a value or the extent is not
// finite.
template <class Pos, class Value>
void run_build(int targets, double radius, Pos&& pos, int copies, Value&& value, std::span<double> out) {
  out[0] = 0.0;
  if (targets < threshold().load(std::memory_order_relaxed) || out.size() < run_size(targets, copies)) return;
  if (!(radius > 0.0) || !std::isfinite(radius)) return;
  double lo_x = pos(0).x, lo_y = pos(0).y, hi_x = lo_x, hi_y = lo_y;
  for (int i = 0; i < targets; ++i) {
    const Vec2 p = pos(i);
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
    for (int j = 0; j < copies; ++j)
      if (!std::isfinite(value(j, i))) return;
    lo_x = std::min(lo_x, p.x);
    hi_x = std::max(hi_x, p.x);
    lo_y = std::min(lo_y, p.y);
    hi_y = std::max(hi_y, p.y);
  }
  // Cells at least the radius wide, and no more than run_cells.
  const double ex = hi_x - lo_x, ey = hi_y - lo_y;
  if (!std::isfinite(ex) || !std::isfinite(ey)) return;  // (an extent past the doubles: the scan)
  const double cap = static_cast<double>(run_cells(targets));
  double w = std::max(radius, std::sqrt(ex * ey / cap));
  auto count = [&](double extent) { return std::floor(extent / w) + 1.0; };
  while (count(ex) * count(ey) > cap) w *= 1.25;
  const int nx = static_cast<int>(count(ex)), ny = static_cast<int>(count(ey));
  out[1] = ny;
  out[2] = lo_x;
  out[3] = lo_y;
  out[4] = w;
  out[5] = 1.0 / w;
  out[0] = nx;
  const RunGrid g = run_view(out.data(), targets, copies);
  double* start = out.data() + 6;
  double* x = start + run_cells(targets) + 1;
  double* y = x + targets + 4;
  double* index = y + targets + 4;
  double* copy = index + targets + 4;
  // (The padding past the last target: read by masked lanes, never kept.)
  for (double* a : {x, y, index}) std::fill(a + targets, a + targets + 4, 0.0);
  for (int j = 0; j < copies; ++j) std::fill(copy + j * g.stride + targets, copy + (j + 1) * g.stride, 0.0);
  const std::size_t cells = static_cast<std::size_t>(nx) * ny;
  // Into cells (ascending index within each).
  auto cell_of = [&](int i) {
    const Vec2 p = pos(i);
    return static_cast<std::size_t>(g.row(p.y)) * nx + g.column(p.x);
  };
  sort_into_cells(targets, cells, cell_of, start, [&](int i, std::size_t, int k) {
    const Vec2 p = pos(i);
    x[k] = p.x;
    y[k] = p.y;
    index[k] = i;
    for (int j = 0; j < copies; ++j) copy[j * g.stride + k] = value(j, i);
  });
}

// The run grid without per-target values.
template <class Pos>
void run_build(int targets, double radius, Pos&& pos, std::span<double> out) {
  run_build(targets, radius, pos, 0, [](int, int) { return 0.0; }, out);
}

}  // namespace entrap::target_index
