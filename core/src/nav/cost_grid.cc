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

void CostGrid::SetField(const Eigen::AlignedBox2d& field) {
  if (field.isEmpty()) throw std::invalid_argument("CostGrid::SetField: an empty field");
  field_ = field;
  has_field_ = true;
}

bool CostGrid::OnField(CellIndex c) const {
  if (!has_field_) return true;
  const double cs = cell_size();
  const double x = CellCenter(c.i, cs), y = CellCenter(c.j, cs);
  return x >= field_.min().x() && x <= field_.max().x() && y >= field_.min().y() &&
         y <= field_.max().y();
}

CellBox CostGrid::FieldCells(double cs, const CellBox& around) const {
  if (!has_field_) {
    return {around.i_min - 1, around.j_min - 1, around.i_max + 1, around.j_max + 1};
  }
  // The first and one past the last index whose centre lies in [lo, hi], by the centre's own
  // arithmetic (CellCenter), so that the box is OnField's cells exactly.
  auto range = [&](double lo, double hi) {
    auto first = static_cast<int64_t>(std::ceil(lo / cs - 0.5));
    while (CellCenter(first - 1, cs) >= lo) --first;
    while (CellCenter(first, cs) < lo) ++first;
    auto end = static_cast<int64_t>(std::floor(hi / cs - 0.5)) + 1;
    while (CellCenter(end, cs) <= hi) ++end;
    while (end > first && CellCenter(end - 1, cs) > hi) --end;
    return std::pair<int64_t, int64_t>{first, std::max(first, end)};
  };
  const auto [i0, i1] = range(field_.min().x(), field_.max().x());
  const auto [j0, j1] = range(field_.min().y(), field_.max().y());
  return {i0, j0, i1, j1};
}

double CostGrid::StoredSpeed(CellIndex c) const {
  if (speed_.values.size() == 0 || !speed_.box.Contains(c)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return speed_.at(c);
}

double CostGrid::MapSpeed(CellIndex c) const { return OnField(c) ? StoredSpeed(c) : 0.0; }

bool CostGrid::IsDriven(CellIndex c) const {
  return !driven_.empty() && driven_.count(CellKey(c)) > 0;
}

double CostGrid::CellSpeed(CellIndex c) const {
  const double v = MapSpeed(c);
  if (!std::isnan(v)) return v;
  return IsDriven(c) ? params_.v_max : std::numeric_limits<double>::quiet_NaN();
}

bool CostGrid::IsObstacle(CellIndex c) const {
  if (!OnField(c)) return true;
  if (!(StoredSpeed(c) <= 0.0)) return false;
  int n = 0;
  for (int64_t dj = -1; dj <= 1; ++dj) {
    for (int64_t di = -1; di <= 1; ++di) {
      const CellIndex nb{c.i + di, c.j + dj};
      if ((di != 0 || dj != 0) && OnField(nb) && StoredSpeed(nb) <= 0.0) ++n;
    }
  }
  return n >= params_.min_blocked_neighbours;
}

bool CostGrid::KnownAndFree(const Pose2& pose) const {
  bool ok = true;
  ForEachCellOverlapping(pose.x, pose.y, pose.yaw, footprint_.half_length, footprint_.half_width,
                         cell_size(), [&](CellIndex cell) {
                           if (!ok) return;
                           // Off the field there is no ground, whatever the start disc covered.
                           if (!OnField(cell)) {
                             ok = false;
                             return;
                           }
                           // Ground the rover has covered is known: it stood there, whatever
                           // the map came to say of it (a small rock it rolled over, noise).
                           if (IsDriven(cell)) return;
                           if (!(MapSpeed(cell) > 0.0)) ok = false;  // unknown or blocked
                         });
  return ok;
}

}  // namespace rover
