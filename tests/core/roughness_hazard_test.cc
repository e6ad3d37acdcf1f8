// roughness_hazard (core/src/methods/roughness_hazard_method.cc) on analytic terrains, through
// the registry as the bench builds it: the paper's speed where the ground is merely rough,
// blocked only on a step, slope or height range beyond the rover's limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "rover/core/terrain_method.h"
#include "rover/testing/analytic_terrain.h"

namespace rover {
namespace {

using ::rover::testing::Box;
using ::rover::testing::Bumps;
using ::rover::testing::HeightFn;
using ::rover::testing::RastersNear;
using ::rover::testing::SampleGrid;
using ::rover::testing::ScanBatches;
using ::rover::testing::Step;
using ::rover::testing::TiltedPlane;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kCell = 0.2;

std::unique_ptr<TerrainMethod> Make(const RoughnessParams& map = {}) {
  const MethodInfo* info = FindMethod("roughness_hazard");
  EXPECT_NE(info, nullptr);
  MethodContext c;
  c.map = map;
  return info->make(c);
}

// A 6 m x 6 m DEM of 2.5 cm pixels centred on the origin, mapped; the cells 1 m and more inside
// its edge are `inner`.
struct Mapped {
  std::unique_ptr<TerrainMethod> method;
  CellBox inner{-10, -10, 10, 10};
};
Mapped MapOf(const HeightFn& f, double offset = 0.0) {
  Mapped m{Make()};
  std::vector<Point> points = SampleGrid(f, -3.0, -3.0, 240, 240, 0.025);
  for (Point& p : points) p.x += offset, p.y += offset, p.z += offset;
  m.method->AddPoints(points);
  m.method->Update();
  return m;
}

TEST(RoughnessHazardTest, APlaneUnderTheLimitsIsDrivableAndBeyondThemBlocked) {
  const ControllerParams controller;
  for (const double tilt_deg : {10.0, 20.0, 35.0}) {
    SCOPED_TRACE(tilt_deg);
    // Rising towards azimuth 30 deg: the window's slope is the plane's whatever the heading.
    Mapped m = MapOf(TiltedPlane(tilt_deg * kDeg, 30.0 * kDeg));
    const Raster slope = m.method->Layer("window_slope", m.inner);
    const Raster speed = m.method->SpeedMap(m.inner);
    const double expected = std::tan(tilt_deg * kDeg) / std::tan(30.0 * kDeg);
    for (float v : slope.values.reshaped()) EXPECT_NEAR(v, expected, 1e-4);
    for (float v : speed.values.reshaped()) {
      if (tilt_deg < 30.0) {
        EXPECT_GT(v, controller.v_min);  // the paper's speed, never blocked
      } else {
        EXPECT_EQ(v, 0.0f);
      }
    }
  }
}

TEST(RoughnessHazardTest, ARockIsBlockedAndTheGroundAroundItDrivenAtFullSpeed) {
  // A 0.4572 m block (0.6 m square, off the cell grid) on flat ground.
  Mapped m = MapOf(Box(0.13, -0.07, 0.6, 0.6, 0.4572));
  const Raster speed = m.method->SpeedMap(m.inner);
  const Raster hazard = m.method->Hazard(m.inner);
  const ControllerParams controller;
  for (int64_t j = m.inner.j_min; j < m.inner.j_max; ++j) {
    for (int64_t i = m.inner.i_min; i < m.inner.i_max; ++i) {
      const double x = (i + 0.5) * kCell, y = (j + 0.5) * kCell;
      const double dx = std::max(std::abs(x - 0.13) - 0.3, 0.0);
      const double dy = std::max(std::abs(y + 0.07) - 0.3, 0.0);
      const double d = std::hypot(dx, dy);  // from the block's outline to the cell centre
      // The cells its edge crosses (their height range spans the block).
      if (std::abs(x - 0.13) < 0.3 + kCell / 2 && std::abs(y + 0.07) < 0.3 + kCell / 2 &&
          (std::abs(x - 0.13) > 0.3 - kCell / 2 || std::abs(y + 0.07) > 0.3 - kCell / 2)) {
        EXPECT_EQ(speed.at({i, j}), 0.0f) << i << " " << j;
        EXPECT_GE(hazard.at({i, j}), 0.5f);
      }
      // Beyond the reach of the paper's two K-windows (s_center, then smoothing: 2 cells,
      // diagonally too) from the cells its edge crosses (centres up to half a cell outside
      // it), the ground is flat and smooth: full speed.
      if (d > kCell / 2 + 2 * std::sqrt(2.0) * kCell) {
        EXPECT_NEAR(speed.at({i, j}), controller.v_max, 1e-3) << i << " " << j;
        EXPECT_LT(hazard.at({i, j}), 0.05f);
      }
    }
  }
}

TEST(RoughnessHazardTest, BumpsAreSlowButDrivable) {
  // 0.15 m peak to trough, 0.6 m wavelength (ci_bumps): below the 0.3 m obstacle height, and
  // a 0.6 m window averages out their slopes. The paper's roughness calls many of them blocked.
  Mapped m = MapOf(Bumps(0.15, 0.6));
  const Raster speed = m.method->SpeedMap(m.inner);
  const Raster r = m.method->Layer("roughness", m.inner);
  const ControllerParams controller;
  int paper_blocked = 0;
  for (Eigen::Index k = 0; k < speed.values.size(); ++k) {
    EXPECT_GT(speed.values.data()[k], 0.0f);                             // drivable
    EXPECT_LT(speed.values.data()[k], 0.8 * controller.v_max);          // slowly
    paper_blocked += r.values.data()[k] >= static_cast<float>(controller.r_stop);
  }
  EXPECT_GT(paper_blocked, 0) << "the paper's r_stop blocks some bump cells";
  const Raster e = m.method->Layer("hazard_evidence", m.inner);
  EXPECT_LT(e.values.maxCoeff(), 1.0f);
}

TEST(RoughnessHazardTest, AGridAlignedLedgeIsBlockedOnBothSidesOfItsEdge) {
  // A 0.4 m ledge exactly on the cell boundary x = 0: no cell straddles it, so every cell is
  // flat; only the step between neighbours shows it.
  Mapped m = MapOf(Step(0.0, 0.0, 0.0, 0.4));
  const Raster speed = m.method->SpeedMap(m.inner);
  const Raster step = m.method->Layer("max_step", m.inner);
  const Raster range = m.method->Layer("height_range", m.inner);
  for (int64_t j = m.inner.j_min; j < m.inner.j_max; ++j) {
    for (int64_t i = m.inner.i_min; i < m.inner.i_max; ++i) {
      EXPECT_NEAR(range.at({i, j}), 0.0, 1e-6);
      if (i == -1 || i == 0) {
        EXPECT_NEAR(step.at({i, j}), 0.4, 1e-4) << i;
        EXPECT_EQ(speed.at({i, j}), 0.0f) << i;
      } else {
        EXPECT_NEAR(step.at({i, j}), 0.0, 1e-4) << i;
        EXPECT_GT(speed.at({i, j}), 0.0f) << i;
      }
    }
  }
}

TEST(RoughnessHazardTest, IncrementalSpeedsEqualTheFullMap) {
  const CellBox box{-20, -30, 60, 30};
  std::unique_ptr<TerrainMethod> live = Make(), full = Make();
  Raster speeds = Raster::Unknown(box, kCell);
  for (const std::vector<Point>& batch : ScanBatches(3, 30, 4000)) {
    live->AddPoints(batch);
    full->AddPoints(batch);
    live->Update();
    std::vector<SpeedCell> changed;
    live->ChangedSpeeds(box, &changed);
    for (const SpeedCell& c : changed) speeds.at(c.cell) = c.speed;
    EXPECT_TRUE(RastersNear(live->SpeedMap(box), speeds, 0.0));
  }
  full->Update();
  EXPECT_TRUE(RastersNear(full->SpeedMap(box), speeds, 0.0));
  EXPECT_TRUE(RastersNear(full->Hazard(box), live->Hazard(box), 0.0));
}

TEST(RoughnessHazardTest, PointOrderAndAFarOffsetChangeNothing) {
  const HeightFn f = [](double x, double y) {
    return Box(0.5, 0.5, 0.6, 0.6, 0.4572)(x, y) + Bumps(0.1, 0.8)(x, y) +
           Step(-1.5, 0.0, 0.0, 0.35)(x, y);
  };
  std::vector<Point> points = SampleGrid(f, -3.0, -3.0, 240, 240, 0.025);
  std::unique_ptr<TerrainMethod> ordered = Make(), shuffled = Make(), far = Make();
  ordered->AddPoints(points);
  std::vector<Point> mixed = points;
  std::shuffle(mixed.begin(), mixed.end(), std::mt19937(5));
  shuffled->AddPoints(mixed);
  constexpr double kOffset = 1e5;  // a multiple of the cell size: the same cells, shifted
  std::vector<Point> moved = points;
  for (Point& p : moved) p.x += kOffset, p.y += kOffset, p.z += kOffset;
  far->AddPoints(moved);
  for (auto* m : {ordered.get(), shuffled.get(), far.get()}) m->Update();
  const CellBox inner{-10, -10, 10, 10};
  const int64_t shift = static_cast<int64_t>(std::llround(kOffset / kCell));
  const CellBox moved_box{inner.i_min + shift, inner.j_min + shift, inner.i_max + shift,
                          inner.j_max + shift};
  Raster far_speed = far->SpeedMap(moved_box), far_hazard = far->Hazard(moved_box);
  far_speed.box = far_hazard.box = inner;
  EXPECT_TRUE(RastersNear(ordered->SpeedMap(inner), shuffled->SpeedMap(inner), 1e-4));
  EXPECT_TRUE(RastersNear(ordered->Hazard(inner), shuffled->Hazard(inner), 1e-4));
  EXPECT_TRUE(RastersNear(ordered->SpeedMap(inner), far_speed, 1e-3));
  EXPECT_TRUE(RastersNear(ordered->Hazard(inner), far_hazard, 1e-3));
}

}  // namespace
}  // namespace rover
