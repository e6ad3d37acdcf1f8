#include "rover/core/gestalt.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "rover/testing/analytic_terrain.h"

namespace rover {
namespace {

using ::rover::testing::Box;
using ::rover::testing::Bumps;
using ::rover::testing::ChangesAreListed;
using ::rover::testing::HeightFn;
using ::rover::testing::IngestInBlocksAndSingly;
using ::rover::testing::LidarRing;
using ::rover::testing::Plane;
using ::rover::testing::RastersNear;
using ::rover::testing::SampleGrid;
using ::rover::testing::ScanBatches;
using ::rover::testing::Step;
using ::rover::testing::TiltedPlane;
using ::rover::testing::WithHugeCoordinates;
using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRes = 0.05;   // DEM pixel, m: 4 x 4 pixels per default 0.2 m cell
constexpr double kCs = 0.2;     // the default cell size, m
constexpr int kCells = 30;      // the DEM covers cells 0..29 in both axes (6 m)
constexpr int kWindow = 3;      // the default window: 0.6 m / 0.2 m

std::vector<Point> Dem(const HeightFn& f) {
  return SampleGrid(f, 0.0, 0.0, kCells * 4, kCells * 4, kRes);
}

GestaltMap MapOf(const std::vector<Point>& points, const GestaltParams& params = {}) {
  GestaltMap map(params);
  map.AddPoints(points);
  map.Update();
  return map;
}

double At(const GestaltMap& map, GestaltLayer layer, int64_t i, int64_t j) {
  return map.Value(layer, {i, j});
}

// The cells whose patch lies inside the DEM.
template <typename F>
void ForInterior(F&& f) {
  for (int64_t j = kWindow; j < kCells - kWindow; ++j) {
    for (int64_t i = kWindow; i < kCells - kWindow; ++i) f(i, j);
  }
}

// The linear goodness, written out independently of the map's.
double ExpectedGoodness(double v, double safe, double unsafe) {
  return std::clamp((unsafe - v) / (unsafe - safe), 0.0, 1.0);
}

// A cell's patch computed by brute force from the raw points: the points of the cells whose
// centres lie within patch_radius of the cell's centre, a Householder QR plane fit in the
// cell's frame, the true step (max minus min of the points' residuals), and the map's
// conservative step from each patch cell's min and max z against the plane at the cell centre.
struct Oracle {
  int n = 0;
  double a = 0, b = 0, h = 0;
  double rms = 0, true_step = 0, bound_step = 0;
};

class PatchOracle {
 public:
  PatchOracle(const std::vector<Point>& points, const GestaltParams& p) : p_(p) {
    for (const Point& q : points) {
      cells_[{AxisIndex(q.x, p.cell_size), AxisIndex(q.y, p.cell_size)}].push_back(q);
    }
  }

  Oracle At(CellIndex c) const {
    const double cs = p_.cell_size, r = p_.patch_radius / cs;
    const double xc = CellCenter(c.i, cs), yc = CellCenter(c.j, cs);
    std::vector<std::pair<CellIndex, const std::vector<Point>*>> disc;
    std::vector<Point> pts;
    for (const auto& [key, cell_points] : cells_) {
      const double di = static_cast<double>(key.first - c.i);
      const double dj = static_cast<double>(key.second - c.j);
      if (std::hypot(di, dj) > r + 1e-6) continue;
      disc.push_back({{key.first, key.second}, &cell_points});
      pts.insert(pts.end(), cell_points.begin(), cell_points.end());
    }
    Oracle o;
    o.n = static_cast<int>(pts.size());
    Eigen::MatrixXd design(o.n, 3);
    Eigen::VectorXd z(o.n);
    for (int k = 0; k < o.n; ++k) {
      design.row(k) << pts[k].x - xc, pts[k].y - yc, 1.0;
      z(k) = pts[k].z;
    }
    const Eigen::Vector3d abh = design.householderQr().solve(z);
    o.a = abh(0), o.b = abh(1), o.h = abh(2);
    const Eigen::VectorXd residual = z - design * abh;
    o.rms = std::sqrt(residual.squaredNorm() / o.n);
    o.true_step = residual.maxCoeff() - residual.minCoeff();
    const double spread = 0.5 * cs * (std::abs(o.a) + std::abs(o.b));
    double hi = -1e300, lo = 1e300;
    for (const auto& [cell, cell_points] : disc) {
      const double plane = o.a * (CellCenter(cell.i, cs) - xc) +
                           o.b * (CellCenter(cell.j, cs) - yc) + o.h;
      for (const Point& q : *cell_points) {
        hi = std::max(hi, q.z - plane + spread);
        lo = std::min(lo, q.z - plane - spread);
      }
    }
    o.bound_step = hi - lo;
    return o;
  }

 private:
  GestaltParams p_;
  std::map<std::pair<int64_t, int64_t>, std::vector<Point>> cells_;
};

// Every layer of a known cell against the oracle and the goodness formulas.
void ExpectMatchesOracle(const GestaltMap& map, CellIndex c, const Oracle& o) {
  const GestaltParams& p = map.params();
  SCOPED_TRACE(::testing::Message() << "cell " << c.i << "," << c.j);
  const double tilt = std::atan(std::hypot(o.a, o.b));
  EXPECT_EQ(map.Value(GestaltLayer::kPatchPoints, c), o.n);
  EXPECT_NEAR(map.Value(GestaltLayer::kPlaneHeight, c), o.h, 1e-9);
  EXPECT_NEAR(map.Value(GestaltLayer::kTilt, c), tilt, 1e-6);
  EXPECT_NEAR(map.Value(GestaltLayer::kResidual, c), o.rms, 1e-6);
  EXPECT_NEAR(map.Value(GestaltLayer::kStep, c), o.bound_step, 1e-6);
  const double g_step = ExpectedGoodness(o.bound_step, p.step_safe, p.step_unsafe);
  const double g_tilt = ExpectedGoodness(tilt, p.tilt_safe, p.tilt_unsafe);
  const double g_rough = ExpectedGoodness(o.rms, p.roughness_safe, p.roughness_unsafe);
  const double g = std::min({g_step, g_tilt, g_rough});
  EXPECT_NEAR(map.Value(GestaltLayer::kStepGoodness, c), g_step, 1e-5);
  EXPECT_NEAR(map.Value(GestaltLayer::kTiltGoodness, c), g_tilt, 1e-5);
  EXPECT_NEAR(map.Value(GestaltLayer::kRoughnessGoodness, c), g_rough, 1e-5);
  EXPECT_NEAR(map.Value(GestaltLayer::kGoodness, c), g, 1e-5);
  EXPECT_NEAR(map.Value(GestaltLayer::kHazard, c), 1.0 - g, 1e-5);
  EXPECT_NEAR(map.Value(GestaltLayer::kCertainty, c),
              std::min(1.0, o.n / p.full_certainty_points), 1e-6);
}

bool KnownAnywhere(const GestaltMap& map) {
  const CellBox box = map.AssessedBounds();
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      for (int l = 1; l < kNumGestaltLayers; ++l) {
        if (!std::isnan(map.Value(static_cast<GestaltLayer>(l), {i, j}))) return true;
      }
    }
  }
  return false;
}

TEST(GestaltMapTest, DefaultPatchIsTheDiscOf29Cells) {
  const GestaltMap map({});
  EXPECT_EQ(map.window_half_width(), 3);
  EXPECT_EQ(map.patch_cells(), 29);  // offsets with di^2 + dj^2 <= 9
  GestaltParams p;
  p.patch_radius = 0.1;  // the cell alone
  p.min_spread = 0.0;
  EXPECT_EQ(GestaltMap(p).patch_cells(), 1);
  EXPECT_EQ(GestaltMap(p).window_half_width(), 0);
}

// On a perfect plane sampled 4 x 4 per cell (offsets +-0.025, +-0.075 m from the centre) every
// cell's z range about its centre is 0.075 (|a| + |b|) either way, and the map's conservative
// step adds the plane's variation over a half cell, 0.1 (|a| + |b|), on both sides.
double PlaneStep(double a, double b) { return 2.0 * (0.075 + 0.1) * (std::abs(a) + std::abs(b)); }

TEST(GestaltPlaneTest, PlaneUnderTheTiltLimitIsScoredByItsTilt) {
  for (double tilt_deg : {0.0, 10.0, 20.0, 25.0}) {
    for (double az_deg : {30.0, 135.0, 250.0}) {
      SCOPED_TRACE(::testing::Message() << "tilt " << tilt_deg << " azimuth " << az_deg);
      const double tilt = tilt_deg * kDeg, g = std::tan(tilt);
      const double a = g * std::cos(az_deg * kDeg), b = g * std::sin(az_deg * kDeg);
      const HeightFn f = TiltedPlane(tilt, az_deg * kDeg, 0.3);
      const GestaltMap map = MapOf(Dem(f));
      const double g_tilt = ExpectedGoodness(tilt, 15 * kDeg, 30 * kDeg);
      const double g_step = ExpectedGoodness(PlaneStep(a, b), 0.15, 0.30);
      ForInterior([&](int64_t i, int64_t j) {
        ASSERT_EQ(At(map, GestaltLayer::kPatchPoints, i, j), 29 * 16);
        ASSERT_NEAR(At(map, GestaltLayer::kPlaneHeight, i, j), f(CellCenter(i, kCs),
                                                                 CellCenter(j, kCs)), 1e-9);
        ASSERT_NEAR(At(map, GestaltLayer::kTilt, i, j), tilt, 1e-6);
        ASSERT_NEAR(At(map, GestaltLayer::kResidual, i, j), 0.0, 1e-6);
        ASSERT_NEAR(At(map, GestaltLayer::kStep, i, j), PlaneStep(a, b), 1e-6);
        ASSERT_NEAR(At(map, GestaltLayer::kTiltGoodness, i, j), g_tilt, 1e-6);
        ASSERT_NEAR(At(map, GestaltLayer::kStepGoodness, i, j), g_step, 1e-6);
        ASSERT_EQ(At(map, GestaltLayer::kRoughnessGoodness, i, j), 1.0);
        // The step's slope term never outweighs the tilt on these planes.
        ASSERT_NEAR(At(map, GestaltLayer::kGoodness, i, j), g_tilt, 1e-6);
        ASSERT_EQ(At(map, GestaltLayer::kCertainty, i, j), 1.0);
      });
      if (tilt_deg <= 10.0) {
        // Well under the limits: fully good; the conservative step stays under 0.1 m.
        EXPECT_EQ(At(map, GestaltLayer::kGoodness, 15, 15), 1.0);
        EXPECT_EQ(At(map, GestaltLayer::kHazard, 15, 15), 0.0);
        EXPECT_LT(At(map, GestaltLayer::kStep, 15, 15), 0.1);
      }
    }
  }
  EXPECT_NEAR(ExpectedGoodness(20 * kDeg, 15 * kDeg, 30 * kDeg), 2.0 / 3.0, 1e-12);
}

TEST(GestaltPlaneTest, PlaneBeyondTheTiltLimitHasTiltGoodnessZero) {
  for (auto [tilt_deg, az_deg] : {std::pair{35.0, 20.0}, {31.0, 180.0}, {45.0, 300.0}}) {
    SCOPED_TRACE(::testing::Message() << "tilt " << tilt_deg << " azimuth " << az_deg);
    const GestaltMap map = MapOf(Dem(TiltedPlane(tilt_deg * kDeg, az_deg * kDeg)));
    ForInterior([&](int64_t i, int64_t j) {
      ASSERT_NEAR(At(map, GestaltLayer::kTilt, i, j), tilt_deg * kDeg, 1e-6);
      ASSERT_EQ(At(map, GestaltLayer::kTiltGoodness, i, j), 0.0);
      ASSERT_EQ(At(map, GestaltLayer::kGoodness, i, j), 0.0);
      ASSERT_EQ(At(map, GestaltLayer::kHazard, i, j), 1.0);
      ASSERT_NEAR(At(map, GestaltLayer::kResidual, i, j), 0.0, 1e-6);
    });
  }
}

// The paper's rock height (0.4572 m, 18 in) as a hemisphere on flat ground, off the grid.
TEST(GestaltRockTest, EveryPatchHoldingTheRockIsBlockedAndFarCellsAreClear) {
  const double cx = 3.03, cy = 2.94, radius = 0.4572;
  const HeightFn rock = [&](double x, double y) {
    const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
    return d2 < radius * radius ? std::sqrt(radius * radius - d2) : 0.0;
  };
  const std::vector<Point> points = Dem(rock);
  const GestaltParams p;
  const GestaltMap map = MapOf(points, p);
  const PatchOracle oracle(points, p);
  const CellIndex summit = CellOf(cx, cy, kCs);
  int blocked = 0, clear = 0;
  ForInterior([&](int64_t i, int64_t j) {
    const Oracle o = oracle.At({i, j});
    ExpectMatchesOracle(map, {i, j}, o);
    EXPECT_GE(At(map, GestaltLayer::kStep, i, j), o.true_step - 1e-9);  // conservative
    const double to_rock = std::hypot(CellCenter(i, kCs) - cx, CellCenter(j, kCs) - cy);
    if (std::hypot(i - summit.i, j - summit.j) <= 3.0) {
      // The patch holds the summit's cell.
      EXPECT_EQ(At(map, GestaltLayer::kStepGoodness, i, j), 0.0) << i << "," << j;
      EXPECT_EQ(At(map, GestaltLayer::kHazard, i, j), 1.0) << i << "," << j;
      ++blocked;
    } else if (to_rock > p.patch_radius + radius + kCs * std::numbers::sqrt2 / 2) {
      // No patch cell holds a point of the rock: flat ground, exactly.
      EXPECT_EQ(At(map, GestaltLayer::kStep, i, j), 0.0) << i << "," << j;
      EXPECT_EQ(At(map, GestaltLayer::kGoodness, i, j), 1.0) << i << "," << j;
      ++clear;
    }
  });
  EXPECT_EQ(blocked, 29);
  EXPECT_GT(clear, 400);
}

TEST(GestaltLedgeTest, GridAlignedLedgeBlocksTheCellsWithinThePatchRadius) {
  // 0.4 m up at x = 3.0, the boundary between cells i = 14 and 15.
  const std::vector<Point> points = Dem(Step(3.0, 0.0, 0.0, 0.4));
  const GestaltMap map = MapOf(points);
  const PatchOracle oracle(points, map.params());
  ForInterior([&](int64_t i, int64_t j) {
    SCOPED_TRACE(::testing::Message() << "cell " << i << "," << j);
    const bool near_edge = std::abs(CellCenter(i, kCs) - 3.0) <= 0.6 + 1e-9;  // i = 12..17
    ASSERT_EQ(near_edge, i >= 12 && i <= 17);
    if (near_edge) {
      ExpectMatchesOracle(map, {i, j}, oracle.At({i, j}));
      ASSERT_EQ(At(map, GestaltLayer::kStepGoodness, i, j), 0.0);
      ASSERT_EQ(At(map, GestaltLayer::kHazard, i, j), 1.0);
    } else {
      ASSERT_EQ(At(map, GestaltLayer::kStep, i, j), 0.0);
      ASSERT_EQ(At(map, GestaltLayer::kTilt, i, j), 0.0);
      ASSERT_EQ(At(map, GestaltLayer::kGoodness, i, j), 1.0);
    }
  });
}

// Egg-crate bumps of 0.15 m peak to trough, 1 m wavelength. Every disc (1.2 m) holds a peak
// and a trough, so the step is the bumps' height seen against a tilted plane; the RMS residual
// stays near the surface's own RMS (0.075 / 2), under roughness_safe. What the formulas imply,
// cell by cell, from the brute-force fit.
TEST(GestaltBumpsTest, SmallBumpsScoreAsTheirPlaneFitImplies) {
  const std::vector<Point> points = Dem(Bumps(0.15, 1.0));
  const GestaltMap map = MapOf(points);
  const PatchOracle oracle(points, map.params());
  double min_step = 1e9, max_step = 0, max_rms = 0, min_goodness = 1;
  ForInterior([&](int64_t i, int64_t j) {
    const Oracle o = oracle.At({i, j});
    ExpectMatchesOracle(map, {i, j}, o);
    const double step = At(map, GestaltLayer::kStep, i, j);
    // The conservative step: at least the points' true step, at most 2 (|a| + |b|) cs more.
    EXPECT_GE(step, o.true_step - 1e-9);
    EXPECT_LE(step, o.true_step + 2.0 * kCs * (std::abs(o.a) + std::abs(o.b)) + 1e-9);
    min_step = std::min(min_step, step);
    max_step = std::max(max_step, step);
    max_rms = std::max(max_rms, o.rms);
    min_goodness = std::min(min_goodness, At(map, GestaltLayer::kGoodness, i, j));
  });
  // What that means for the rover: smooth enough (roughness goodness 1), and a step of about
  // the bumps' height, at step_safe: GESTALT calls these bumps nearly fully good (where the
  // roughness map calls 0.15 m bumps rough, RoughnessTest.SmallBumpsAreRough).
  EXPECT_LT(max_rms, 0.05);
  EXPECT_GT(min_step, 0.14);
  EXPECT_LT(max_step, 0.17);
  EXPECT_GT(min_goodness, 0.9);
  RecordProperty("step_range_m", ::testing::PrintToString(std::pair{min_step, max_step}));
  RecordProperty("max_residual_m", ::testing::PrintToString(max_rms));
  RecordProperty("min_goodness", ::testing::PrintToString(min_goodness));
}

// A terrain with a bit of everything, lightly noised (fixed seed): bumps, a box rock, a ledge.
std::vector<Point> MixedTerrain() {
  const HeightFn bumps = Bumps(0.1, 0.7), rock = Box(1.1, 2.9, 0.5, 0.6, 0.45);
  const HeightFn step = Step(3.0, 1.0, 0.4, 0.25);
  std::vector<Point> points =
      Dem([&](double x, double y) { return bumps(x, y) + rock(x, y) + step(x, y); });
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (Point& q : points) q.z += noise(rng);
  return points;
}

// Every layer of every cell of `box` in `a` against the cell shifted by (di, dj) in `b`, within
// `tolerance` (plane heights within height_tolerance, after adding dz).
::testing::AssertionResult SameLayers(const GestaltMap& a, const GestaltMap& b, const CellBox& box,
                                      double tolerance, int64_t di = 0, int64_t dj = 0,
                                      double dz = 0.0, double height_tolerance = 0.0) {
  for (int l = 0; l < kNumGestaltLayers; ++l) {
    const auto layer = static_cast<GestaltLayer>(l);
    const bool height = layer == GestaltLayer::kPlaneHeight;
    const double tol = height ? height_tolerance : tolerance;
    for (int64_t j = box.j_min; j < box.j_max; ++j) {
      for (int64_t i = box.i_min; i < box.i_max; ++i) {
        const double x = a.Value(layer, {i, j}) + (height ? dz : 0.0);
        const double y = b.Value(layer, {i + di, j + dj});
        if (std::isnan(x) && std::isnan(y)) continue;
        if (!(std::abs(x - y) <= tol)) {
          return ::testing::AssertionFailure() << LayerName(layer) << " at " << i << "," << j
                                               << ": " << x << " against " << y;
        }
      }
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(GestaltInvarianceTest, PointOrderDoesNotMatter) {
  std::vector<Point> points = MixedTerrain();
  const GestaltMap in_order = MapOf(points);
  std::shuffle(points.begin(), points.end(), std::mt19937(3));
  const GestaltMap shuffled = MapOf(points);
  ASSERT_EQ(in_order.AssessedBounds(), shuffled.AssessedBounds());
  // Other first points (z0) and sums in another order: rounding only. Values are stored as
  // float (1e-7 relative), plane heights as double.
  EXPECT_TRUE(SameLayers(in_order, shuffled, in_order.AssessedBounds(), 1e-6, 0, 0, 0.0, 1e-9));
  EXPECT_TRUE(KnownAnywhere(shuffled));
}

TEST(GestaltInvarianceTest, LargeOffsetsDoNotMatter) {
  const std::vector<Point> points = MixedTerrain();
  // 500000 cells exactly at 0.2 m. Heights of 1e5 m too: raw sums of z^2 in one frame would
  // lose the RMS residual's 5th digit to cancellation.
  const double dx = 1e5, dy = -1e5, dz = 1e5;
  std::vector<Point> moved = points;
  for (Point& q : moved) q.x += dx, q.y += dy, q.z += dz;
  const GestaltMap near = MapOf(points), far = MapOf(moved);
  const CellBox box = near.AssessedBounds();
  ASSERT_EQ(far.AssessedBounds(), (CellBox{box.i_min + 500000, box.j_min - 500000,
                                           box.i_max + 500000, box.j_max - 500000}));
  // The points themselves are rounded to 1.5e-11 m at 1e5 m; the local frames keep that from
  // growing: 1e-6 as for the point order, heights within 1e-8 m.
  EXPECT_TRUE(SameLayers(near, far, box, 1e-6, 500000, -500000, dz, 1e-8));
}

TEST(GestaltIncrementalTest, IncrementalUpdatesEqualAFullRecompute) {
  const auto batches = ScanBatches(11, 40, 1500);
  GestaltMap incremental({});
  std::vector<Point> all;
  for (const std::vector<Point>& batch : batches) {
    incremental.AddPoints(batch);
    incremental.Update();
    all.insert(all.end(), batch.begin(), batch.end());
  }
  GestaltMap full({});
  full.AddPoints(all);
  const GestaltUpdateStats stats = full.RecomputeAll();
  EXPECT_EQ(stats.cells_summarized, full.cells_with_points());
  const CellBox box = full.AssessedBounds();
  ASSERT_EQ(incremental.AssessedBounds(), box);
  ASSERT_EQ(incremental.chunk_count(), full.chunk_count());
  // The same sums in the same order and the same patches: bit for bit.
  EXPECT_TRUE(SameLayers(full, incremental, box, 0.0));
  EXPECT_TRUE(KnownAnywhere(full));
  // And a recompute of the incremental map changes nothing.
  incremental.RecomputeAll();
  EXPECT_TRUE(SameLayers(full, incremental, box, 0.0));
}

// Cells without points beside the data are assessed from their neighbours' points, also when
// their chunk holds no point yet, or gets its first one far from them later on.
TEST(GestaltIncrementalTest, CellsBesideDataInAnEmptyChunkAreAssessed) {
  // Flat ground over cells 0..15, chunk (0, 0); the cells i = 16..18 lie in chunk (1, 0).
  const std::vector<Point> ground = SampleGrid(Plane(0, 0, 0), 0.0, 0.0, 64, 64, kRes);
  const Point far_point{5.71, 1.01, 0.0, 0.0};  // cell (28, 5), chunk (1, 0)
  GestaltMap incremental({});
  incremental.AddPoints(ground);
  incremental.Update();
  // Cell (16, 5): the 11 cells of its disc with di <= -1 hold points; (17, 5): 6 cells, a strip
  // too narrow (0.075 m across) to be known.
  EXPECT_EQ(At(incremental, GestaltLayer::kGoodness, 16, 5), 1.0);
  EXPECT_EQ(At(incremental, GestaltLayer::kPatchPoints, 16, 5), 11 * 16);
  EXPECT_EQ(At(incremental, GestaltLayer::kPatchPoints, 17, 5), 6 * 16);
  EXPECT_TRUE(std::isnan(At(incremental, GestaltLayer::kGoodness, 17, 5)));
  incremental.AddPoint(far_point);
  incremental.Update();
  GestaltMap full({});
  full.AddPoints(ground);
  full.AddPoint(far_point);
  full.RecomputeAll();
  EXPECT_TRUE(SameLayers(full, incremental, full.AssessedBounds(), 0.0));
}

TEST(GestaltIncrementalTest, UpdateReassessesOnlyTheWindow) {
  GestaltMap map({});
  map.AddPoints(MixedTerrain());
  map.Update();
  const GestaltUpdateStats idle = map.Update();
  EXPECT_EQ(idle.cells_summarized, 0);  // nothing new, nothing done
  EXPECT_EQ(idle.cells_assessed, 0);
  EXPECT_TRUE(map.last_updated().empty());
  // One point into cell (15, 15), next to a chunk corner (cells 16, 16).
  map.AddPoint({3.05, 3.07, 0.0, 0.0});
  const GestaltUpdateStats stats = map.Update();
  EXPECT_EQ(stats.cells_summarized, 1);
  EXPECT_EQ(stats.cells_assessed, (2 * kWindow + 1) * (2 * kWindow + 1));
  int listed = 0;
  for (const ChunkCells& c : map.last_updated()) listed += c.cells.Count();
  EXPECT_EQ(listed, stats.cells_assessed);
}

// What changed between two updates lies in last_updated(), for every layer: the incremental
// speed map of the bench rewrites only those cells.
TEST(GestaltIncrementalTest, LastUpdatedHoldsEveryCellThatChanged) {
  const auto batches = ScanBatches(21, 40, 1500);
  GestaltMap map({});
  const CellBox box{-40, -40, 60, 40};
  auto layers = [&] {
    std::vector<Raster> out;
    for (int l = 0; l < kNumGestaltLayers; ++l) {
      out.push_back(map.Rasterize(static_cast<GestaltLayer>(l), box));
    }
    return out;
  };
  std::vector<Raster> before = layers();
  for (size_t k = 0; k < batches.size(); ++k) {
    map.AddPoints(batches[k]);
    map.Update();
    const std::vector<Raster> after = layers();
    int changed = 0;
    ASSERT_TRUE(ChangesAreListed(before, after, map.last_updated(), &changed)) << "batch " << k;
    EXPECT_GT(changed, 0);
    before = after;
  }
}

TEST(GestaltUnknownTest, SingleScanLineIsUnknownNotDrivableOrBlocked) {
  // One ring of an HDL-32E-like sensor 2 m up at -10.67 deg: a curve 10.6 m away, points every
  // ~3 cm, and about a dozen in each disc. A straight line of points too (an exactly singular
  // fit), with heights that would be a step if the map believed them.
  GestaltMap ring({}), line({});
  ring.AddPoints(LidarRing(0.0, 0.0, 2.0, -10.67 * kDeg, 2170));
  for (int k = 0; k < 200; ++k) line.AddPoint({0.013 + 0.02 * k, 0.55, (k % 7) * 0.1, 0.0});
  for (GestaltMap* map : {&ring, &line}) {
    map->Update();
    EXPECT_FALSE(KnownAnywhere(*map));
    // The patches have points enough: it is their shape that is refused.
    double most = 0;
    const CellBox box = map->AssessedBounds();
    for (int64_t j = box.j_min; j < box.j_max; ++j) {
      for (int64_t i = box.i_min; i < box.i_max; ++i) {
        most = std::max(most, map->Value(GestaltLayer::kPatchPoints, {i, j}));
      }
    }
    EXPECT_GE(most, 2 * map->params().min_points);
  }
}

TEST(GestaltUnknownTest, AStripKnownOnlyWhenWideEnough) {
  // Flat strips along x, 1, 2 and 3 cells wide; the patch of cell (15, 0) on the strip's edge
  // holds 7, 12 and 17 of its cells, whose points' cross-track standard deviation is 0.056,
  // 0.113 and 0.176 m against min_spread = 0.1 m.
  for (int width : {1, 2, 3}) {
    SCOPED_TRACE(width);
    GestaltMap map({});
    map.AddPoints(SampleGrid(Plane(0, 0, 0), 0.0, 0.0, kCells * 4, width * 4, kRes));
    map.Update();
    const double v = At(map, GestaltLayer::kGoodness, 15, 0);
    if (width == 1) {
      EXPECT_TRUE(std::isnan(v));
      EXPECT_EQ(At(map, GestaltLayer::kPatchPoints, 15, 0), 7 * 16);
    } else {
      EXPECT_EQ(v, 1.0);
    }
  }
}

TEST(GestaltUnknownTest, OneSamplePerCellIsKnownWithPartialCertainty) {
  // A DEM at the cell size: 29 points per patch, 29 / 50 certain; cells without points next to
  // the data are assessed from their neighbours'.
  const std::vector<Point> points = SampleGrid(Plane(0.1, 0, 0), 0.0, 0.0, kCells, kCells, kCs);
  const GestaltMap map = MapOf(points);
  EXPECT_EQ(At(map, GestaltLayer::kPatchPoints, 10, 10), 29);
  EXPECT_NEAR(At(map, GestaltLayer::kCertainty, 10, 10), 29.0 / 50.0, 1e-7);
  EXPECT_NEAR(At(map, GestaltLayer::kTilt, 10, 10), std::atan(0.1), 1e-6);
  EXPECT_EQ(At(map, GestaltLayer::kGoodness, 10, 10), 1.0);
  // Cell (-1, 10): no point of its own, the 11 cells of its disc with di >= 1 beside it.
  EXPECT_EQ(At(map, GestaltLayer::kPatchPoints, -1, 10), 11);
  EXPECT_NEAR(At(map, GestaltLayer::kTilt, -1, 10), std::atan(0.1), 1e-6);
  // Cell (-3, 10): one point in its patch, too few.
  EXPECT_EQ(At(map, GestaltLayer::kPatchPoints, -3, 10), 1);
  EXPECT_TRUE(std::isnan(At(map, GestaltLayer::kGoodness, -3, 10)));
  EXPECT_TRUE(std::isnan(At(map, GestaltLayer::kCertainty, -3, 10)));
  EXPECT_EQ(map.DataBounds(), (CellBox{0, 0, kCells, kCells}));
  EXPECT_EQ(map.AssessedBounds(), (CellBox{-3, -3, kCells + 3, kCells + 3}));
}

// Non-finite points, and finite but huge coordinates (FLT_MAX, 1e30, just beyond
// kMaxMapCoordinate), are dropped and counted: the map is the map of the good points, bit for
// bit, and no far chunk is made.
TEST(GestaltIngestTest, NonFiniteAndOutOfRangePointsAreDroppedAndCounted) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Point> good = MixedTerrain();
  int huge = 0;
  std::vector<Point> all = WithHugeCoordinates(good, 500, &huge);
  const std::vector<Point> non_finite = {
      {nan, 0.1, 0.0, 0.0}, {0.1, inf, 0.0, 0.0}, {0.1, 0.1, -inf, 0.0}, {0.1, 0.1, 0.0, nan}};
  all.insert(all.begin() + 1000, non_finite.begin(), non_finite.end());
  const GestaltMap clean = MapOf(good);
  GestaltMap dirty({});
  dirty.AddPoints(std::span(all).first(all.size() / 2));
  for (size_t k = all.size() / 2; k < all.size(); ++k) dirty.AddPoint(all[k]);
  dirty.Update();
  EXPECT_EQ(dirty.points_dropped(), huge + 4);
  EXPECT_EQ(dirty.points_out_of_range(), huge);
  EXPECT_EQ(dirty.points_added(), static_cast<int64_t>(good.size()));
  EXPECT_EQ(dirty.chunk_count(), clean.chunk_count());
  ASSERT_EQ(dirty.AssessedBounds(), clean.AssessedBounds());
  EXPECT_TRUE(SameLayers(clean, dirty, clean.AssessedBounds(), 0.0));
  GestaltMap edge({});
  edge.AddPoint({kMaxMapCoordinate, -kMaxMapCoordinate, kMaxMapCoordinate, 0.0});
  EXPECT_EQ(edge.points_added(), 1);
  EXPECT_EQ(edge.points_dropped(), 0);
}

// AddPoints takes its points a block at a time; the sums must be those of one AddPoint per
// point in input order, bit for bit, across updates mid-stream.
TEST(GestaltIngestTest, AddPointsEqualsOnePointAtATimeBitForBit) {
  std::vector<Point> points = MixedTerrain();
  for (Point& q : points) q.x -= 2.0;  // cells on both sides of i = 0
  std::shuffle(points.begin(), points.end(), std::mt19937(9));
  points[63].z = std::numeric_limits<double>::quiet_NaN();
  GestaltMap blocks({}), single({});
  IngestInBlocksAndSingly(blocks, single, std::span<const Point>(points), [&](size_t k) {
    if (k % 7 == 6) {
      ASSERT_EQ(blocks.Update().cells_assessed, single.Update().cells_assessed);
    }
  });
  blocks.Update();
  single.Update();
  EXPECT_EQ(blocks.points_dropped(), 1);
  EXPECT_EQ(blocks.cells_with_points(), single.cells_with_points());
  ASSERT_EQ(blocks.AssessedBounds(), single.AssessedBounds());
  ASSERT_LT(blocks.DataBounds().i_min, 0);
  EXPECT_TRUE(SameLayers(single, blocks, single.AssessedBounds(), 0.0));
}

TEST(GestaltRasterTest, RasterizeAgreesWithValue) {
  const GestaltMap map = MapOf(MixedTerrain());
  const CellBox box = map.AssessedBounds();
  for (GestaltLayer layer : {GestaltLayer::kPatchPoints, GestaltLayer::kHazard}) {
    const Raster r = map.Rasterize(layer, {box.i_min - 20, box.j_min, box.i_max, box.j_max});
    Raster expected = Raster::Unknown(r.box, kCs);
    for (int64_t j = r.box.j_min; j < r.box.j_max; ++j) {
      for (int64_t i = r.box.i_min; i < r.box.i_max; ++i) {
        expected.at({i, j}) = static_cast<float>(map.Value(layer, {i, j}));
      }
    }
    EXPECT_TRUE(RastersNear(expected, r, 0.0)) << LayerName(layer);
  }
  EXPECT_EQ(map.Rasterize(GestaltLayer::kPatchPoints, {-100, -100, -90, -90}).values.sum(), 0.0f);
  EXPECT_GT(map.MemoryBytes(), map.chunk_count() * 50000);
}

TEST(GestaltParamsTest, BadValuesAreRejectedByName) {
  struct Case {
    const char* name;
    void (*set)(GestaltParams&);
  };
  const Case cases[] = {
      {"cell_size", [](GestaltParams& p) { p.cell_size = 0.0; }},
      {"cell_size", [](GestaltParams& p) { p.cell_size = std::nan(""); }},
      {"patch_radius", [](GestaltParams& p) { p.patch_radius = 0.09; }},
      {"patch_radius", [](GestaltParams& p) { p.patch_radius = 3.4; }},  // 17 cells
      {"patch_radius", [](GestaltParams& p) { p.patch_radius = std::nan(""); }},
      {"step_safe", [](GestaltParams& p) { p.step_safe = -0.1; }},
      {"step_unsafe", [](GestaltParams& p) { p.step_unsafe = 0.15; }},  // = step_safe
      {"tilt_safe", [](GestaltParams& p) { p.tilt_safe = -0.1; }},
      {"tilt_unsafe", [](GestaltParams& p) { p.tilt_unsafe = 0.2; }},  // < tilt_safe
      {"tilt_unsafe", [](GestaltParams& p) { p.tilt_unsafe = 2.0; }},  // > pi / 2
      {"roughness_safe", [](GestaltParams& p) { p.roughness_safe = std::nan(""); }},
      {"roughness_unsafe", [](GestaltParams& p) { p.roughness_unsafe = 0.01; }},
      {"min_points", [](GestaltParams& p) { p.min_points = 2; }},
      {"min_spread", [](GestaltParams& p) { p.min_spread = -0.01; }},
      {"min_spread", [](GestaltParams& p) { p.min_spread = 0.3; }},  // patch_radius / 2
      {"full_certainty_points", [](GestaltParams& p) { p.full_certainty_points = 0.5; }},
      {"singular_tolerance", [](GestaltParams& p) { p.singular_tolerance = -1e-9; }},
  };
  for (const Case& c : cases) {
    GestaltParams p;
    c.set(p);
    try {
      GestaltMap map(p);
      ADD_FAILURE() << c.name << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("GestaltParams.") + c.name + " = "));
      EXPECT_THAT(e.what(), HasSubstr("expected"));
    }
  }
  GestaltParams edge;
  edge.patch_radius = 16 * 0.2;  // the largest window, a whole chunk
  edge.min_spread = 0.0;
  edge.singular_tolerance = 0.0;
  EXPECT_NO_THROW(GestaltMap{edge});
  EXPECT_EQ(GestaltMap(edge).window_half_width(), 16);
}

TEST(GestaltLayerTest, NamesRoundTrip) {
  for (int l = 0; l < kNumGestaltLayers; ++l) {
    const auto layer = static_cast<GestaltLayer>(l);
    EXPECT_EQ(ParseGestaltLayer(LayerName(layer)), layer);
  }
  EXPECT_EQ(LayerName(GestaltLayer::kStepGoodness), "step_goodness");
  EXPECT_FALSE(ParseGestaltLayer("roughness").has_value());
}

}  // namespace
}  // namespace rover
