// The incremental speed map (SpeedCellsFrom*, Navigator::UpdateSpeedMap) against the speed map
// of the whole field rebuilt after every map update, cell for cell.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "rover/core/navigation.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/testing/analytic_terrain.h"

namespace rover {
namespace {

using ::rover::testing::RastersNear;
using ::rover::testing::ScanBatches;

// A field box that holds most of the scans' cells but cuts some off (x < -1 m), as a
// scenario's field does: cells outside it are dropped, not written.
constexpr CellBox kField{-5, -30, 60, 30};

void Apply(const std::vector<SpeedCell>& cells, Raster* raster) {
  for (const SpeedCell& c : cells) {
    if (raster->box.Contains(c.cell)) raster->at(c.cell) = c.speed;
  }
}

Navigator MakeNavigator(const ControllerParams& p) {
  return Navigator(p, RoverFootprint{}, {Eigen::Vector2d(20.0, 0.0)}, 1.0);
}

// The navigator's view of its speed map over the field (no driven cells: the map's values).
::testing::AssertionResult SameCellSpeeds(const Navigator& a, const Navigator& b) {
  for (int64_t j = kField.j_min; j < kField.j_max; ++j) {
    for (int64_t i = kField.i_min; i < kField.i_max; ++i) {
      const double x = a.CellSpeed({i, j}), y = b.CellSpeed({i, j});
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) {
        return ::testing::AssertionFailure()
               << "cell " << i << "," << j << ": " << x << " against " << y;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(IncrementalSpeedMapTest, RoughnessEqualsTheFullSpeedMapAfterEveryUpdate) {
  ControllerParams p;
  p.kappa = 1.7;  // a curved speed law: every roughness gives its own speed
  for (int K : {1, 2}) {
    RoughnessParams mp;
    mp.K = K;
    RoughnessMap map(mp);
    Raster incremental = Raster::Unknown(kField, mp.cell_size);
    Navigator nav_incremental = MakeNavigator(p), nav_full = MakeNavigator(p);
    nav_incremental.SetSpeedMap(Raster::Unknown(kField, mp.cell_size));
    std::vector<SpeedCell> cells;
    int blocked = 0, unknown_known = 0;
    for (const std::vector<Point>& batch : ScanBatches(31, 50, 1500)) {
      map.AddPoints(batch);
      map.Update();
      cells.clear();
      SpeedCellsFromRoughnessMap(map, kField, p, &cells);
      for (const SpeedCell& c : cells) ASSERT_TRUE(kField.Contains(c.cell));
      Apply(cells, &incremental);
      nav_incremental.UpdateSpeedMap(cells);
      const Raster full = SpeedMapFromRoughnessMap(map, kField, p);
      nav_full.SetSpeedMap(full);
      ASSERT_TRUE(RastersNear(full, incremental, 0.0));
      ASSERT_TRUE(SameCellSpeeds(nav_full, nav_incremental));
      blocked += (full.values.array() == 0.0f).count();
      unknown_known += (full.values.array() > 0.0f).count();
    }
    // The scans give blocked, drivable and unknown cells.
    EXPECT_GT(blocked, 0);
    EXPECT_GT(unknown_known, 0);
  }
}

// PTA's incremental speed map needs only the obstacles (UpdateObstacles), and equals the speed
// map of the scores of a map updated in full.
TEST(IncrementalSpeedMapTest, PtaEqualsTheFullSpeedMapAfterEveryUpdate) {
  const ControllerParams p;
  const PtaParams mp;
  PtaMap obstacles(mp), scored(mp);
  Raster incremental = Raster::Unknown(kField, mp.cell_size);
  Navigator nav_incremental = MakeNavigator(p), nav_full = MakeNavigator(p);
  nav_incremental.SetSpeedMap(Raster::Unknown(kField, mp.cell_size));
  std::vector<SpeedCell> cells;
  int blocked = 0;
  for (const std::vector<Point>& batch : ScanBatches(32, 50, 1500)) {
    obstacles.AddPoints(batch);
    scored.AddPoints(batch);
    obstacles.UpdateObstacles();
    scored.Update();
    cells.clear();
    SpeedCellsFromPtaMap(obstacles, kField, p, &cells);
    Apply(cells, &incremental);
    nav_incremental.UpdateSpeedMap(cells);
    const Raster full =
        SpeedMapFromPta(scored.Rasterize(PtaLayer::kScore, kField), 1.0 - mp.alpha, p);
    nav_full.SetSpeedMap(full);
    ASSERT_TRUE(RastersNear(full, incremental, 0.0));
    ASSERT_TRUE(RastersNear(full, SpeedMapFromPtaMap(obstacles, kField, p), 0.0));
    ASSERT_TRUE(SameCellSpeeds(nav_full, nav_incremental));
    blocked += (full.values.array() == 0.0f).count();
  }
  EXPECT_GT(blocked, 0);
}

TEST(IncrementalSpeedMapTest, UpdateNeedsASpeedMap) {
  Navigator nav = MakeNavigator(ControllerParams{});
  const std::vector<SpeedCell> cells = {{{0, 0}, 1.0f}};
  EXPECT_THROW(nav.UpdateSpeedMap(cells), std::logic_error);
  nav.SetSpeedMap(Raster::Unknown({0, 0, 2, 2}, 0.2));
  nav.UpdateSpeedMap(cells);
  EXPECT_EQ(nav.CellSpeed({0, 0}), 1.0);
  // Outside the box: ignored.
  const std::vector<SpeedCell> outside = {{{5, 5}, 2.0f}};
  nav.UpdateSpeedMap(outside);
  EXPECT_TRUE(std::isnan(nav.CellSpeed({5, 5})));
}

}  // namespace
}  // namespace rover
