// Shapes on the world grid (rover/core/grid_index.h): which cells a rectangle, a disc or an
// inflation stamp covers. One rasterisation of each shape for every part that needs it (the
// navigator's driven ground, its planner's inflation, the speed governor's footprints).
#ifndef ROVER_CORE_GRID_SHAPES_H_
#define ROVER_CORE_GRID_SHAPES_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "rover/core/grid_index.h"

namespace rover {

// Calls f(c) for every cell of side cs whose square overlaps the rectangle centred at (cx, cy)
// with heading yaw (rad) and half extents hx (along the heading) and hy, in metres. Closed
// sets: a rectangle that touches a cell's edge overlaps it (separating-axis test on both
// frames' axes). Cells are visited row by row, j then i increasing.
template <typename F>
void ForEachCellOverlapping(double cx, double cy, double yaw, double hx, double hy, double cs,
                            F&& f) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double ex = std::abs(c) * hx + std::abs(s) * hy;  // world half extents of the rectangle
  const double ey = std::abs(s) * hx + std::abs(c) * hy;
  const double cell_r = 0.5 * cs * (std::abs(c) + std::abs(s));  // cell half extent on rect axes
  const int64_t i0 = AxisIndex(cx - ex, cs), i1 = AxisIndex(cx + ex, cs);
  const int64_t j0 = AxisIndex(cy - ey, cs), j1 = AxisIndex(cy + ey, cs);
  for (int64_t j = j0; j <= j1; ++j) {
    const double dy = CellCenter(j, cs) - cy;
    for (int64_t i = i0; i <= i1; ++i) {
      const double dx = CellCenter(i, cs) - cx;
      const double u = c * dx + s * dy, v = -s * dx + c * dy;
      if (std::abs(u) <= hx + cell_r && std::abs(v) <= hy + cell_r) f(CellIndex{i, j});
    }
  }
}

// Calls f(c) for every cell of side cs whose centre lies within `radius` m of (cx, cy)
// (hypot(centre - (cx, cy)) <= radius), row by row, j then i increasing.
template <typename F>
void ForEachCellInDisc(double cx, double cy, double radius, double cs, F&& f) {
  const int64_t i0 = AxisIndex(cx - radius, cs), i1 = AxisIndex(cx + radius, cs);
  const int64_t j0 = AxisIndex(cy - radius, cs), j1 = AxisIndex(cy + radius, cs);
  for (int64_t j = j0; j <= j1; ++j) {
    for (int64_t i = i0; i <= i1; ++i) {
      if (std::hypot(CellCenter(i, cs) - cx, CellCenter(j, cs) - cy) <= radius) f(CellIndex{i, j});
    }
  }
}

// The cell offsets (di, dj) whose centres lie within `inflate` m (strictly) of the square of
// the cell at (0, 0), on a grid of `cs` m cells: the stamp that inflates one cell by a disc of
// radius `inflate` around its square. Row by row, dj then di increasing.
inline std::vector<std::pair<int, int>> InflationStamp(double inflate, double cs) {
  std::vector<std::pair<int, int>> stamp;
  const auto r = static_cast<int>(std::ceil(inflate / cs + 0.5));
  for (int dj = -r; dj <= r; ++dj) {
    for (int di = -r; di <= r; ++di) {
      const double ex = std::max(0.0, std::abs(di) - 0.5) * cs;
      const double ey = std::max(0.0, std::abs(dj) - 0.5) * cs;
      if (ex * ex + ey * ey < inflate * inflate) stamp.emplace_back(di, dj);
    }
  }
  return stamp;
}

}  // namespace rover

#endif  // ROVER_CORE_GRID_SHAPES_H_
