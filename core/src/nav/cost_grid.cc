#include "rover/core/nav/cost_grid.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace rover {
namespace {

uint64_t CellKey(CellIndex c) { return ChunkKey(c.i, c.j); }

}  // namespace

CostGrid::CostGrid(const ControllerParams& params, const RoverFootprint& footprint)
    : params_(params), footprint_(footprint) {}

void CostGrid::SetSpeedMap(Raster speed) {
  speed_ = std::move(speed);
  have_map_ = speed_.cell_size > 0;
  if (have_map_ && speed_.cell_size != driven_cell_size_) {
    driven_.clear();
    driven_cell_size_ = speed_.cell_size;
    for (const DrivenShape& s : driven_shapes_) Rasterize(s);
  }
}

void CostGrid::UpdateSpeedMap(std::span<const SpeedCell> cells) {
  if (!have_map_) throw std::logic_error("UpdateSpeedMap: no speed map (SetSpeedMap)");
  for (const SpeedCell& c : cells) {
    if (speed_.box.Contains(c.cell)) speed_.at(c.cell) = c.speed;
  }
}

void CostGrid::Rasterize(const DrivenShape& s) {
  if (driven_cell_size_ <= 0) return;
  ForEachShapeCell(s, driven_cell_size_, [&](CellIndex c) { driven_.insert(CellKey(c)); });
}

void CostGrid::MarkDriven(const Pose2& pose) {
  DrivenShape s;
  s.pose = pose;
  driven_shapes_.push_back(s);
  Rasterize(s);
}

void CostGrid::MarkDrivenDisc(const Eigen::Vector2d& center, double radius) {
  DrivenShape s;
  s.disc = true;
  s.pose = {center.x(), center.y(), 0.0};
  s.radius = radius;
  driven_shapes_.push_back(s);
  Rasterize(s);
}

double CostGrid::MapSpeed(CellIndex c) const {
  if (speed_.values.size() == 0 || !speed_.box.Contains(c)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return speed_.at(c);
}

bool CostGrid::IsDriven(CellIndex c) const {
  return !driven_.empty() && driven_.count(CellKey(c)) > 0;
}

double CostGrid::CellSpeed(CellIndex c) const {
  const double v = MapSpeed(c);
  if (!std::isnan(v)) return v;
  return IsDriven(c) ? params_.v_max : std::numeric_limits<double>::quiet_NaN();
}

bool CostGrid::IsObstacle(CellIndex c) const {
  if (!(MapSpeed(c) <= 0.0)) return false;
  int n = 0;
  for (int64_t dj = -1; dj <= 1; ++dj) {
    for (int64_t di = -1; di <= 1; ++di) {
      if ((di != 0 || dj != 0) && MapSpeed({c.i + di, c.j + dj}) <= 0.0) ++n;
    }
  }
  return n >= params_.min_blocked_neighbours;
}

bool CostGrid::KnownAndFree(const Pose2& pose) const {
  bool ok = true;
  ForEachCellOverlapping(pose.x, pose.y, pose.yaw, footprint_.half_length, footprint_.half_width,
                         cell_size(), [&](CellIndex cell) {
                           // Ground the rover has covered is known: it stood there, whatever
                           // the map came to say of it (a small rock it rolled over, noise).
                           if (!ok || IsDriven(cell)) return;
                           if (!(MapSpeed(cell) > 0.0)) ok = false;  // unknown or blocked
                         });
  return ok;
}

}  // namespace rover
