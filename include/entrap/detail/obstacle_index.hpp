// Detail of Scene (include/entrap/scene.hpp), public only because Scene's
// inline obstacle queries, which the controllers' commands call for every
// agent, read it: not part of the API a user calls.
#pragma once

#include "entrap/export.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "entrap/vec2.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

struct Arena;
struct Obstacle;

// Obstacles near a point, so that a query costs the same however many far
// obstacles there are: a uniform grid whose cells list, in increasing id
// order, every obstacle whose bounding box comes within `reach` metres of
// the cell.
class ObstacleIndex {
 public:
  // Indexes `obstacles` for queries of up to `reach` metres (infinite: one cell with all).
  void build(const Arena& arena, const std::vector<Obstacle>& obstacles, double reach);
  // Ids of every obstacle that may lie within reach() of p (a superset), ascending.
  std::span<const std::int32_t> near(Vec2 p) const {
    const int cx = std::clamp(static_cast<int>(p.x * inv_cell_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>(p.y * inv_cell_), 0, ny_ - 1);
    const int c = cy * nx_ + cx;
    return {ids_.data() + start_[c], ids_.data() + start_[c + 1]};
  }
  double reach() const { return reach_; }
  // Number of obstacles indexed (0 before build).
  std::size_t size() const { return count_; }

 private:
  double reach_ = 0.0;
  double inv_cell_ = 0.0;
  int nx_ = 1, ny_ = 1;
  std::size_t count_ = 0;
  std::vector<std::int32_t> start_{0, 0};
  std::vector<std::int32_t> ids_;
};

}  // namespace entrap

ENTRAP_PUBLIC_END
