// The navigator's picture of the ground, the one thing its planner, speed governor and
// recovery read: the terrain method's speed map (m/s per cell: 0 blocked, NaN unknown) and
// the ground the rover has driven over. Driven ground the map does not know counts as known
// and drivable at v_max (the LiDAR cannot see the ground near its mast, docs/algorithms.md §9);
// a map value always wins. The planner turns this into its costs; OMPL's split of a planner
// from its validity checker is the model.
//
//   CostGrid grid(params, footprint);
//   grid.SetField(field);                   // the terrain's extent: beyond it, a wall
//   grid.MarkDrivenDisc(start, 3.5);        // the blind disc at a standing start
//   grid.SetSpeedMap(Raster::Unknown(box, cs));
//   every map update: grid.UpdateSpeedMap(changed_cells);
//   every control step: grid.MarkDriven(pose);
#ifndef ROVER_CORE_NAV_COST_GRID_H_
#define ROVER_CORE_NAV_COST_GRID_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <unordered_set>
#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/grid_shapes.h"
#include "rover/core/nav/controller_params.h"
#include "rover/core/nav/speed_map.h"
#include "rover/core/raster.h"

namespace rover {

class CostGrid {
 public:
  // m, the cell size before any speed map arrives.
  static constexpr double kDefaultCellSize = 0.2;

  // Reads params.v_max (the speed of driven ground), params.min_blocked_neighbours
  // (IsObstacle) and the footprint's outline (MarkDriven, KnownAndFree).
  CostGrid(const ControllerParams& params, const RoverFootprint& footprint);

  // The speed map; its cell size becomes the grid's (the driven ground is rasterised anew at
  // it). Cells outside its box are unknown.
  void SetSpeedMap(Raster speed);
  // Sets the given cells of the speed map (those outside its box are ignored): the incremental
  // form of SetSpeedMap, after a SetSpeedMap that fixed the box and cell size. Throws
  // std::logic_error without a speed map.
  void UpdateSpeedMap(std::span<const SpeedCell> cells);
  // The field (world m): a cell whose centre lies outside it is off the field, known ground
  // the rover must never put a wheel on (there is no terrain there): MapSpeed 0, an obstacle
  // whatever its neighbours, and lethal to the planner at any range (inflated like a rock).
  // Without a field (the default) the ground beyond the speed map is unknown, as inside it.
  void SetField(const Eigen::AlignedBox2d& field);
  bool has_field() const { return has_field_; }
  // True without a field.
  bool OnField(CellIndex c) const;
  // The cells on the field on a grid of `cs` m cells (OnField's cells at that size); without a
  // field, every cell of `around` and a ring of cells beyond it.
  CellBox FieldCells(double cs, const CellBox& around) const;
  // The cells the rover's outline at `pose` overlaps are driven from now on.
  void MarkDriven(const Pose2& pose);
  // The cells whose centres lie within `radius` m of `center` are driven (the start area).
  void MarkDrivenDisc(const Eigen::Vector2d& center, double radius);

  bool has_map() const { return have_map_; }
  const Raster& speed_map() const { return speed_; }
  // m: the speed map's cell size, or kDefaultCellSize before one arrives.
  double cell_size() const { return have_map_ ? speed_.cell_size : kDefaultCellSize; }

  // The speed map's value of c, m/s: 0 off the field, NaN outside the map or unknown.
  double MapSpeed(CellIndex c) const;
  bool IsDriven(CellIndex c) const;
  // The speed for the controller, m/s: the map's value if known, v_max if driven, else NaN.
  double CellSpeed(CellIndex c) const;
  // A cell off the field, or a known blocked cell with at least min_blocked_neighbours blocked
  // 8-neighbours on the field (a lone blocked cell is range noise, left to the wheels'
  // quantile; the wall beyond the field is no evidence about it).
  bool IsObstacle(CellIndex c) const;
  // Every cell under the outline at `pose` is on the field and driven, or known to the map
  // and not blocked: where a recovery may put the rover.
  bool KnownAndFree(const Pose2& pose) const;

  // Calls mark(cell) for the driven cells inside `box` on a grid of `cs` m cells: the cells
  // driven at this cell size, or (no map yet, or another cell size) the driven shapes
  // rasterised at `cs`. A cell may be marked more than once; the order is unspecified.
  template <typename Mark>
  void ForEachDrivenCell(const CellBox& box, double cs, Mark&& mark) const;

 private:
  struct DrivenShape {
    bool disc = false;
    Pose2 pose;       // the outline at pose, or the disc's centre (x, y)
    double radius = 0;  // disc only
  };
  // The speed map's value of c, m/s, field or not (NaN outside the map or unknown).
  double StoredSpeed(CellIndex c) const;
  template <typename F>
  void ForEachShapeCell(const DrivenShape& s, double cs, F&& f) const;
  void Rasterize(const DrivenShape& s);

  ControllerParams params_;
  RoverFootprint footprint_;
  Raster speed_;
  bool have_map_ = false;
  bool has_field_ = false;
  Eigen::AlignedBox2d field_;  // world m
  std::vector<DrivenShape> driven_shapes_;  // all of them, to rasterise at the map's cell size
  double driven_cell_size_ = 0;             // the cell size of driven_ (0: none yet)
  std::unordered_set<uint64_t> driven_;     // ChunkKey-style keys of the driven cells
};

template <typename F>
void CostGrid::ForEachShapeCell(const DrivenShape& s, double cs, F&& f) const {
  if (s.disc) {
    ForEachCellInDisc(s.pose.x, s.pose.y, s.radius, cs, f);
  } else {
    ForEachCellOverlapping(s.pose.x, s.pose.y, s.pose.yaw, footprint_.half_length,
                           footprint_.half_width, cs, f);
  }
}

template <typename Mark>
void CostGrid::ForEachDrivenCell(const CellBox& box, double cs, Mark&& mark) const {
  if (driven_cell_size_ == cs) {
    for (uint64_t key : driven_) {
      const auto i = static_cast<int64_t>(static_cast<int32_t>(key >> 32));
      const auto j = static_cast<int64_t>(static_cast<int32_t>(key & 0xffffffffu));
      if (box.Contains({i, j})) mark(CellIndex{i, j});
    }
    return;
  }
  for (const DrivenShape& s : driven_shapes_) {
    ForEachShapeCell(s, cs, [&](CellIndex c) {
      if (box.Contains(c)) mark(c);
    });
  }
}

}  // namespace rover

#endif  // ROVER_CORE_NAV_COST_GRID_H_
