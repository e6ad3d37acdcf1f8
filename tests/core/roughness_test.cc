#include "rover/core/roughness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include "rover/testing/analytic_terrain.h"

namespace rover {
namespace {

using ::rover::testing::Box;
using ::rover::testing::Bumps;
using ::rover::testing::ChangesAreListed;
using ::rover::testing::HeightFn;
using ::rover::testing::Plane;
using ::rover::testing::RastersNear;
using ::rover::testing::IngestInBlocksAndSingly;
using ::rover::testing::SampleGrid;
using ::rover::testing::WithHugeCoordinates;
using ::rover::testing::ScanBatches;
using ::rover::testing::Step;
using ::rover::testing::TiltedPlane;
using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRes = 0.05;  // DEM pixel, m: 4 x 4 pixels per default 0.2 m cell

// A 4 m x 4 m DEM patch at 5 cm over [0, 4) x [0, 4): cells 0..19 in both axes.
RoughnessMap MapOf(const HeightFn& f, const RoughnessParams& params = {}) {
  RoughnessMap map(params);
  map.AddPoints(SampleGrid(f, 0.0, 0.0, 80, 80, kRes));
  map.Update();
  return map;
}

double At(const RoughnessMap& map, RoughnessLayer layer, int64_t i, int64_t j) {
  return map.Value(layer, {i, j});
}

// The interior cells (two cells from the patch border), where every window is full.
template <typename F>
void ForInterior(F&& f) {
  for (int64_t j = 2; j < 18; ++j) {
    for (int64_t i = 2; i < 18; ++i) f(i, j);
  }
}

TEST(RoughnessPlaneFitTest, ExactPlaneGivesClosedFormCoefficientsAndNormal) {
  const double a = 0.3, b = -0.45, c = 2.0;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 0.2);
  RoughnessMap map({});
  // Cell (-3, 5): x in [-0.6, -0.4), y in [1.0, 1.2).
  for (int k = 0; k < 50; ++k) {
    const double x = -0.6 + u(rng), y = 1.0 + u(rng);
    map.AddPoint({x, y, a * x + b * y + c, 0.0});
  }
  map.Update();
  const CellIndex cell{-3, 5};
  const double xc = -0.5, yc = 1.1;
  const double norm = std::sqrt(a * a + b * b + 1.0);
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneA, cell), a, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneB, cell), b, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneHeight, cell), a * xc + b * yc + c, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kNormalX, cell), -a / norm, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kNormalY, cell), -b / norm, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kNormalZ, cell), 1.0 / norm, 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kResidual, cell), 0.0, 1e-12);
  EXPECT_EQ(map.Value(RoughnessLayer::kResidualQuality, cell), 1.0f);
  EXPECT_EQ(map.Value(RoughnessLayer::kPointCount, cell), 50.0f);
}

TEST(RoughnessPlaneFitTest, NoisyPointsMatchLeastSquaresOracle) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 0.2);
  std::normal_distribution<double> noise(0.0, 0.03);
  RoughnessMap map({});
  const int n = 40;
  Eigen::MatrixXd design(n, 3);
  Eigen::VectorXd z(n);
  for (int k = 0; k < n; ++k) {
    const double x = 1.0 + u(rng), y = -0.2 + u(rng);  // cell (5, -1)
    z(k) = 0.1 * x - 0.2 * y + 0.5 + noise(rng);
    design.row(k) << x - 1.1, y + 0.1, 1.0;  // relative to the cell centre (1.1, -0.1)
    map.AddPoint({x, y, z(k), 0.0});
  }
  map.Update();
  // Independent answer: Householder QR least squares of Eq. 1 on the raw points.
  const Eigen::Vector3d abc = design.householderQr().solve(z);
  const double mse = (design * abc - z).squaredNorm() / n;
  const CellIndex cell{5, -1};
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneA, cell), abc(0), 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneB, cell), abc(1), 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kPlaneHeight, cell), abc(2), 1e-6);
  EXPECT_NEAR(map.Value(RoughnessLayer::kResidual, cell), mse, 1e-9);
  EXPECT_NEAR(map.Value(RoughnessLayer::kResidualQuality, cell),
              std::clamp(std::log10(1.0 / mse) / 2.6021, 0.0, 1.0), 1e-6);
  // Coverage (Eq. 8-9) from an independent eigen-decomposition of the (x, y) covariance.
  Eigen::MatrixXd xy = design.leftCols(2);
  xy.rowwise() -= xy.colwise().mean();
  const Eigen::Matrix2d cov = xy.transpose() * xy / n;
  const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues()(0);
  EXPECT_EQ(map.Value(RoughnessLayer::kCoverage, cell), lambda_min > 0.0008 ? 1.0f : 0.0f);
}

TEST(RoughnessPlaneFitTest, CheckerboardOffsetsGiveKnownResidual) {
  // z = 1 + e * sign(x - xc) * sign(y - yc) on the 4 x 4 pixels of cell (0, 0): the offsets are
  // orthogonal to 1, x and y, so the plane is z = 1 and the residual is exactly e^2.
  const double e = 0.1;
  const HeightFn f = [&](double x, double y) {
    return 1.0 + e * (x > 0.1 ? 1 : -1) * (y > 0.1 ? 1 : -1);
  };
  RoughnessMap map({});
  map.AddPoints(SampleGrid(f, 0.0, 0.0, 4, 4, kRes));
  map.Update();
  EXPECT_NEAR(At(map, RoughnessLayer::kPlaneA, 0, 0), 0.0, 1e-9);
  EXPECT_NEAR(At(map, RoughnessLayer::kPlaneB, 0, 0), 0.0, 1e-9);
  EXPECT_NEAR(At(map, RoughnessLayer::kPlaneHeight, 0, 0), 1.0, 1e-9);
  EXPECT_NEAR(At(map, RoughnessLayer::kResidual, 0, 0), e * e, 1e-9);
  EXPECT_NEAR(At(map, RoughnessLayer::kResidualQuality, 0, 0), 2.0 / 2.6021, 1e-6);
}

// For a perfect plane every neighbour term is 1 (same normal, continuous height, perfect fit),
// so Eq. 16 reduces to s_center = s_slope(centre) * s_slope(nbr) = s_slope^2 and
// r = 1 - s_slope^(2 psi).
double PlaneRoughness(double tilt, double azimuth, const RoughnessParams& p = {}) {
  const double g = std::tan(tilt);
  const double slope = std::max(std::abs(g * std::cos(azimuth)) / std::tan(p.roll_limit),
                                std::abs(g * std::sin(azimuth)) / std::tan(p.pitch_limit));
  const double s_slope = slope >= 1.0 ? 0.0 : 1.0 - std::pow(slope, p.eta);
  return 1.0 - std::pow(s_slope * s_slope, p.psi);
}

TEST(RoughnessTest, FlatGroundIsSmooth) {
  const RoughnessMap map = MapOf(Plane(0, 0, 0.7));
  ForInterior([&](int64_t i, int64_t j) {
    EXPECT_NEAR(At(map, RoughnessLayer::kRoughness, i, j), 0.0, 1e-6);
    EXPECT_NEAR(At(map, RoughnessLayer::kSCenter, i, j), 1.0, 1e-6);
    EXPECT_NEAR(At(map, RoughnessLayer::kPlaneHeight, i, j), 0.7, 1e-9);
  });
}

TEST(RoughnessTest, PlaneUnderTheLimitsIsRoughOnlyThroughItsSlope) {
  for (double tilt_deg : {0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 29.0}) {
    for (double az_deg : {0.0, 30.0, 90.0, 135.0, 200.0, 315.0}) {
      SCOPED_TRACE(::testing::Message() << "tilt " << tilt_deg << " azimuth " << az_deg);
      const RoughnessMap map = MapOf(TiltedPlane(tilt_deg * kDeg, az_deg * kDeg));
      const double expected = PlaneRoughness(tilt_deg * kDeg, az_deg * kDeg);
      ForInterior([&](int64_t i, int64_t j) {
        ASSERT_NEAR(At(map, RoughnessLayer::kNormalAgreement, i, j), 1.0, 1e-6);
        ASSERT_EQ(At(map, RoughnessLayer::kResidualQuality, i, j), 1.0f);
        ASSERT_EQ(At(map, RoughnessLayer::kCoverage, i, j), 1.0f);
        ASSERT_NEAR(At(map, RoughnessLayer::kRoughness, i, j), expected, 1e-5);
      });
      // The paper's defaults (eta = 4, psi = 2) count the slope twice (gamma of the centre and
      // s_slope of each neighbour): planes to 20 degrees stay below r = 0.5.
      if (tilt_deg <= 20.0) {
        EXPECT_LT(expected, 0.5);
      }
    }
  }
  EXPECT_NEAR(PlaneRoughness(10 * kDeg, 0), 0.0336, 1e-3);
}

TEST(RoughnessTest, PlaneBeyondTheLimitsIsRoughThroughTheSlopeTerm) {
  for (auto [tilt_deg, az_deg] : {std::pair{35.0, 0.0}, {40.0, 90.0}, {31.0, 180.0}}) {
    SCOPED_TRACE(::testing::Message() << "tilt " << tilt_deg << " azimuth " << az_deg);
    const RoughnessMap map = MapOf(TiltedPlane(tilt_deg * kDeg, az_deg * kDeg));
    ForInterior([&](int64_t i, int64_t j) {
      ASSERT_EQ(At(map, RoughnessLayer::kSlopeSmoothness, i, j), 0.0f);
      ASSERT_NEAR(At(map, RoughnessLayer::kNormalAgreement, i, j), 1.0, 1e-6);
      ASSERT_EQ(At(map, RoughnessLayer::kResidualQuality, i, j), 1.0f);
      ASSERT_EQ(At(map, RoughnessLayer::kRoughness, i, j), 1.0f);
    });
  }
}

TEST(RoughnessTest, RollAndPitchLimitsApplySeparately) {
  RoughnessParams p;
  p.roll_limit = 15 * kDeg;  // x gradients
  p.pitch_limit = 40 * kDeg;
  const RoughnessMap along_x = MapOf(TiltedPlane(20 * kDeg, 0), p);
  const RoughnessMap along_y = MapOf(TiltedPlane(20 * kDeg, 90 * kDeg), p);
  EXPECT_EQ(At(along_x, RoughnessLayer::kRoughness, 10, 10), 1.0f);
  EXPECT_NEAR(At(along_y, RoughnessLayer::kRoughness, 10, 10),
              PlaneRoughness(20 * kDeg, 90 * kDeg, p), 1e-5);
  EXPECT_LT(At(along_y, RoughnessLayer::kRoughness, 10, 10), 0.2);
}

// s_center next to a grid-aligned ledge: the 3 neighbours across it have s_mu = 1 - min(h /
// delta, 1), the other 5 have 1, all weights and normals equal (Eq. 16).
double LedgeSCenter(double h, double delta = 0.3) {
  return (5.0 + 3.0 * (1.0 - std::min(h / delta, 1.0))) / 8.0;
}

TEST(RoughnessTest, GridAlignedStepIsCaughtByTheProjectedHeightTerm) {
  for (double h : {0.1, 0.2, 0.4}) {
    SCOPED_TRACE(::testing::Message() << "ledge height " << h);
    // The ledge edge on x = 2.0, the boundary between cells i = 9 and i = 10.
    const RoughnessMap map = MapOf(Step(2.0, 0.0, 0.0, h));
    const double edge = LedgeSCenter(h);
    for (int64_t j = 2; j < 18; ++j) {
      for (int64_t i = 6; i < 14; ++i) {
        // Every plane is flat: the normal term cannot see the ledge.
        ASSERT_NEAR(At(map, RoughnessLayer::kNormalAgreement, i, j), 1.0, 1e-6);
        const double expected_center = (i == 9 || i == 10) ? edge : 1.0;
        ASSERT_NEAR(At(map, RoughnessLayer::kSCenter, i, j), expected_center, 1e-6);
      }
      // Eq. 20-23 at the edge: the neighbours are 3 far cells (1), 2 edge cells in the same
      // column and 3 edge cells across the ledge.
      const double s = 0.5 * edge + 0.5 * (3.0 + 5.0 * edge) / 8.0;
      EXPECT_NEAR(At(map, RoughnessLayer::kRoughness, 9, j), 1.0 - s * s, 1e-5);
      EXPECT_NEAR(At(map, RoughnessLayer::kRoughness, 10, j), 1.0 - s * s, 1e-5);
    }
  }
  // The paper's formula averages the 3 failing neighbours with 5 good ones: a ledge taller
  // than the obstacle height reaches only r ~ 0.52 (docs/algorithms.md §10).
  const RoughnessMap tall = MapOf(Step(2.0, 0.0, 0.0, 0.4));
  EXPECT_NEAR(At(tall, RoughnessLayer::kRoughness, 9, 10), 0.517, 1e-3);
}

TEST(RoughnessTest, UnalignedStepIsCaughtByResidualAndNormals) {
  for (double yaw_deg : {0.0, 30.0, 60.0}) {
    SCOPED_TRACE(::testing::Message() << "ledge yaw " << yaw_deg);
    // The edge through (2.1, 2.0): mid-cell for yaw 0, diagonal across cells otherwise.
    const HeightFn f = Step(2.1, 2.0, yaw_deg * kDeg, 0.4);
    const RoughnessMap map = MapOf(f);
    int edge_cells = 0;
    for (int64_t j = 3; j < 17; ++j) {
      // Cells whose pixels lie on both levels.
      double row_max = 0.0;
      int row_edge_cells = 0;
      for (int64_t i = 3; i < 17; ++i) {
        int high = 0;
        for (int py = 0; py < 4; ++py) {
          for (int px = 0; px < 4; ++px) {
            high += f(i * 0.2 + (px + 0.5) * kRes, j * 0.2 + (py + 0.5) * kRes) > 0.2;
          }
        }
        if (high == 0 || high == 16) continue;
        ++row_edge_cells;
        if (high >= 4 && high <= 12) {
          ++edge_cells;
          EXPECT_LT(At(map, RoughnessLayer::kResidualQuality, i, j), 0.95) << i << "," << j;
          EXPECT_LT(At(map, RoughnessLayer::kNormalAgreement, i, j), 0.9) << i << "," << j;
        }
        row_max = std::max(row_max, At(map, RoughnessLayer::kRoughness, i, j));
      }
      // A rover crossing the ledge anywhere along it meets a cell of r >= 0.9.
      if (row_edge_cells > 0) {
        EXPECT_GE(row_max, 0.9) << "row " << j;
      }
    }
    EXPECT_GT(edge_cells, 5);
  }
}

TEST(RoughnessTest, RockIsRough) {
  // The paper's rocks: 0.4572 m tall, about 0.6 m wide, placed off the cell grid.
  const RoughnessMap map = MapOf(Box(2.03, 1.94, 0.6, 0.6, 0.4572));
  double max_r = 0.0;
  double sum_r = 0.0;
  int n = 0;
  for (int64_t j = 0; j < 20; ++j) {
    for (int64_t i = 0; i < 20; ++i) {
      const double xc = (i + 0.5) * 0.2, yc = (j + 0.5) * 0.2;
      if (std::abs(xc - 2.03) < 0.4 && std::abs(yc - 1.94) < 0.4) {  // rock and its border
        const double r = At(map, RoughnessLayer::kRoughness, i, j);
        max_r = std::max(max_r, r);
        sum_r += r;
        ++n;
      } else if (std::abs(xc - 2.03) > 1.0 || std::abs(yc - 1.94) > 1.0) {
        EXPECT_LT(At(map, RoughnessLayer::kRoughness, i, j), 0.05) << i << "," << j;
      }
    }
  }
  EXPECT_GE(max_r, 0.95);
  EXPECT_GE(sum_r / n, 0.8);
}

TEST(RoughnessTest, SmallBumpsAreRough) {
  // 0.15 m peak to trough, 0.6 m wavelength (the scenario format's `bumps`).
  const RoughnessMap map = MapOf(Bumps(0.15, 0.6));
  double sum_r = 0.0;
  int n = 0;
  ForInterior([&](int64_t i, int64_t j) {
    sum_r += At(map, RoughnessLayer::kRoughness, i, j);
    ++n;
  });
  EXPECT_GE(sum_r / n, 0.5);
}

TEST(RoughnessTest, SingleLidarLineHasCoverageZero) {
  // One ring of an HDL-32E-like sensor 2 m up at -10.67 degrees: about 10.6 m away, points
  // every ~3 cm along a gently curved line, a few per cell.
  RoughnessMap map({});
  map.AddPoints(::rover::testing::LidarRing(0.0, 0.0, 2.0, -10.67 * kDeg, 2170));
  map.Update();
  int cells = 0;
  const CellBox box = map.DataBounds();
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      if (std::isnan(map.Value(RoughnessLayer::kPlaneHeight, {i, j}))) continue;
      ++cells;
      ASSERT_EQ(map.Value(RoughnessLayer::kCoverage, {i, j}), 0.0f);
      ASSERT_EQ(map.Value(RoughnessLayer::kBeta, {i, j}), 0.0f);
      ASSERT_EQ(map.Value(RoughnessLayer::kGamma, {i, j}), 0.0f);
    }
  }
  EXPECT_GT(cells, 200);
}

TEST(RoughnessTest, CollinearOrTooFewPointsHaveNoPlane) {
  RoughnessMap map({});
  for (int k = 0; k < 6; ++k) map.AddPoint({0.01 + 0.03 * k, 0.05, 0.1 * k, 0.0});  // a line
  map.AddPoint({0.25, 0.05, 0.0, 0.0});  // cell (1, 0): two points
  map.AddPoint({0.35, 0.15, 0.0, 0.0});
  map.Update();
  for (CellIndex c : {CellIndex{0, 0}, CellIndex{1, 0}}) {
    EXPECT_TRUE(std::isnan(map.Value(RoughnessLayer::kPlaneHeight, c)));
    EXPECT_TRUE(std::isnan(map.Value(RoughnessLayer::kSCenter, c)));
    EXPECT_TRUE(std::isnan(map.Value(RoughnessLayer::kRoughness, c)));
  }
  EXPECT_EQ(map.Value(RoughnessLayer::kPointCount, {0, 0}), 6.0f);
  EXPECT_EQ(map.Value(RoughnessLayer::kPointCount, {1, 0}), 2.0f);
  EXPECT_EQ(map.Value(RoughnessLayer::kPointCount, {7, 7}), 0.0f);
  EXPECT_TRUE(std::isnan(map.Value(RoughnessLayer::kRoughness, {7, 7})));
}

TEST(RoughnessTest, IsolatedCellIsUnknown) {
  // A plane but no neighbour with a plane: beta* = 0, so s_center is unknown [resolved].
  RoughnessMap map({});
  map.AddPoints(SampleGrid(Plane(0, 0, 0), 0.0, 0.0, 4, 4, kRes));
  map.Update();
  EXPECT_FALSE(std::isnan(At(map, RoughnessLayer::kPlaneHeight, 0, 0)));
  EXPECT_TRUE(std::isnan(At(map, RoughnessLayer::kSCenter, 0, 0)));
  EXPECT_TRUE(std::isnan(At(map, RoughnessLayer::kRoughness, 0, 0)));
}

// A terrain with a bit of everything: bumps, a rock and a tilted ledge.
std::vector<Point> MixedTerrain() {
  const HeightFn bumps = Bumps(0.1, 0.7), rock = Box(1.1, 2.9, 0.5, 0.6, 0.45);
  const HeightFn step = Step(3.0, 1.0, 0.4, 0.25);
  return SampleGrid([&](double x, double y) { return bumps(x, y) + rock(x, y) + step(x, y); },
                    0.0, 0.0, 80, 80, kRes);
}

Raster LayerOf(const RoughnessMap& map, RoughnessLayer layer, CellBox box) {
  return map.Rasterize(layer, box);
}

// Finite but huge coordinates (FLT_MAX, a driver's "no return"; 1e30 from a shifted byte of a
// binary cloud) and anything beyond kMaxMapCoordinate are dropped and counted, like NaN: the map
// of the good points is the map of all of them, bit for bit, and no far chunk is made.
TEST(RoughnessIngestTest, HugeCoordinatesAreDroppedAndCountedLikeNonFiniteOnes) {
  const std::vector<Point> good = MixedTerrain();
  int bad = 0;
  const std::vector<Point> all = WithHugeCoordinates(good, 500, &bad);
  RoughnessMap clean({}), dirty({});
  clean.AddPoints(good);
  dirty.AddPoints(std::span(all).first(all.size() / 2));
  for (size_t k = all.size() / 2; k < all.size(); ++k) dirty.AddPoint(all[k]);
  clean.Update();
  dirty.Update();
  EXPECT_EQ(dirty.points_dropped(), bad);
  EXPECT_EQ(dirty.points_out_of_range(), bad);
  EXPECT_EQ(dirty.points_added(), clean.points_added());
  const CellBox box = clean.DataBounds();
  ASSERT_EQ(dirty.DataBounds(), box);
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    SCOPED_TRACE(LayerName(layer));
    EXPECT_TRUE(RastersNear(LayerOf(clean, layer, box), LayerOf(dirty, layer, box), 0.0));
  }
  // At the bound itself a point is taken.
  RoughnessMap edge({});
  edge.AddPoint({kMaxMapCoordinate, -kMaxMapCoordinate, kMaxMapCoordinate, 0.0});
  EXPECT_EQ(edge.points_added(), 1);
  EXPECT_EQ(edge.points_dropped(), 0);
}

TEST(RoughnessInvarianceTest, PointOrderDoesNotMatter) {
  std::vector<Point> points = MixedTerrain();
  RoughnessMap in_order({});
  in_order.AddPoints(points);
  in_order.Update();
  std::shuffle(points.begin(), points.end(), std::mt19937(3));
  RoughnessMap shuffled({});
  shuffled.AddPoints(points);
  shuffled.Update();
  const CellBox box = in_order.DataBounds();
  ASSERT_EQ(box, shuffled.DataBounds());
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    SCOPED_TRACE(LayerName(layer));
    EXPECT_TRUE(RastersNear(LayerOf(in_order, layer, box), LayerOf(shuffled, layer, box),
                            layer == RoughnessLayer::kResidual ? 1e-9 : 2e-5));
  }
}

// AddPoints takes its points a block at a time (every point's cell first, then the sums):
// the sums must be those of one AddPoint per point in input order, bit for bit. Shuffled
// points (every block crosses many chunks, negative cells too), forgetting on (the decay
// depends on the order of the times), dropped points at block boundaries, and spans of sizes
// around the block's.
TEST(RoughnessIngestTest, AddPointsEqualsOnePointAtATimeBitForBit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Point> points = MixedTerrain();
  for (Point& p : points) p.x -= 2.0;  // cells on both sides of i = 0
  std::shuffle(points.begin(), points.end(), std::mt19937(9));
  for (size_t k = 0; k < points.size(); ++k) points[k].t = 0.001 * static_cast<double>(k);
  for (size_t k : {size_t{0}, size_t{63}, size_t{64}, size_t{127}, size_t{1000}}) {
    points[k].z = nan;
  }
  points.back().x = std::numeric_limits<double>::infinity();
  for (double tau : {0.0, 2.0}) {
    SCOPED_TRACE(tau);
    RoughnessParams params;
    params.forget_time_constant = tau;
    RoughnessMap blocks(params), single(params);
    IngestInBlocksAndSingly(blocks, single, std::span<const Point>(points), [&](size_t k) {
      if (k % 7 == 6) {
        const RoughnessUpdateStats a = blocks.Update(), b = single.Update();
        ASSERT_EQ(a.cells_fitted, b.cells_fitted);
        ASSERT_EQ(a.cells_smoothed, b.cells_smoothed);
      }
    });
    blocks.Update();
    single.Update();
    EXPECT_EQ(blocks.points_added(), single.points_added());
    EXPECT_EQ(blocks.points_dropped(), 6);
    EXPECT_EQ(single.points_dropped(), 6);
    EXPECT_EQ(blocks.cells_with_points(), single.cells_with_points());
    const CellBox box = single.DataBounds();
    ASSERT_EQ(blocks.DataBounds(), box);
    ASSERT_LT(box.i_min, 0);
    for (int l = 0; l < kNumRoughnessLayers; ++l) {
      const auto layer = static_cast<RoughnessLayer>(l);
      SCOPED_TRACE(LayerName(layer));
      EXPECT_TRUE(RastersNear(LayerOf(single, layer, box), LayerOf(blocks, layer, box), 0.0));
    }
  }
}

TEST(RoughnessInvarianceTest, LargeOffsetsDoNotMatter) {
  const std::vector<Point> points = MixedTerrain();
  const double dx = 1e5, dy = -1e5, dz = 1e3;  // 500000 cells exactly at 0.2 m
  std::vector<Point> moved = points;
  for (Point& p : moved) p.x += dx, p.y += dy, p.z += dz;
  RoughnessMap near({}), far({});
  near.AddPoints(points);
  near.Update();
  far.AddPoints(moved);
  far.Update();
  const CellBox box = near.DataBounds();
  const CellBox far_box{box.i_min + 500000, box.j_min - 500000, box.i_max + 500000,
                        box.j_max - 500000};
  ASSERT_EQ(far.DataBounds(), far_box);
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    SCOPED_TRACE(LayerName(layer));
    Raster expected = LayerOf(near, layer, box);
    if (layer == RoughnessLayer::kPlaneHeight) expected.values.array() += static_cast<float>(dz);
    Raster actual = LayerOf(far, layer, far_box);
    actual.box = box;
    const double tol = layer == RoughnessLayer::kPlaneHeight ? 1e-4
                       : layer == RoughnessLayer::kResidual  ? 1e-9
                                                             : 2e-5;
    EXPECT_TRUE(RastersNear(expected, actual, tol));
  }
}

TEST(RoughnessIncrementalTest, IncrementalUpdatesEqualAFullRecompute) {
  std::vector<Point> points = MixedTerrain();
  std::shuffle(points.begin(), points.end(), std::mt19937(4));
  RoughnessMap incremental({}), batch({});
  std::mt19937 rng(5);
  size_t next = 0;
  while (next < points.size()) {
    const size_t n = std::min(points.size() - next, size_t{1} + rng() % 700);
    incremental.AddPoints(std::span(points).subspan(next, n));
    incremental.Update();
    next += n;
  }
  batch.AddPoints(points);
  batch.Update();
  const CellBox box = batch.DataBounds();
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    SCOPED_TRACE(LayerName(layer));
    // Same sums in the same order: bit for bit.
    EXPECT_TRUE(RastersNear(LayerOf(batch, layer, box), LayerOf(incremental, layer, box), 0.0));
  }
  const Raster before = LayerOf(incremental, RoughnessLayer::kRoughness, box);
  const RoughnessUpdateStats all = incremental.RecomputeAll();
  EXPECT_EQ(all.cells_fitted, incremental.cells_with_points());
  EXPECT_TRUE(RastersNear(before, LayerOf(incremental, RoughnessLayer::kRoughness, box), 0.0));
}

TEST(RoughnessIncrementalTest, UpdateTouchesOnlyTheNeighbourhood) {
  for (int K : {1, 2}) {
    RoughnessParams p;
    p.K = K;
    RoughnessMap map(p);
    map.AddPoints(MixedTerrain());
    map.Update();
    EXPECT_EQ(map.Update().cells_fitted, 0);  // nothing new, nothing done
    // One point into cell (15, 15), near a chunk corner (cells 16, 16).
    map.AddPoint({3.05, 3.07, 0.0, 0.0});
    const RoughnessUpdateStats stats = map.Update();
    EXPECT_EQ(stats.cells_fitted, 1);
    EXPECT_EQ(stats.cells_scored, (2 * K + 1) * (2 * K + 1));
    EXPECT_EQ(stats.cells_smoothed, (4 * K + 1) * (4 * K + 1));
  }
}

// What changed between two updates lies in last_updated(), for every layer but the point
// count (which AddPoint changes).
TEST(RoughnessIncrementalTest, LastUpdatedHoldsEveryCellThatChanged) {
  const auto batches = ScanBatches(21, 40, 1500);
  for (int K : {1, 2}) {
    RoughnessParams p;
    p.K = K;
    RoughnessMap map(p);
    const CellBox box{-40, -40, 60, 40};
    auto layers = [&] {
      std::vector<Raster> out;
      for (int l = 0; l < kNumRoughnessLayers; ++l) {
        if (l != static_cast<int>(RoughnessLayer::kPointCount)) {
          out.push_back(map.Rasterize(static_cast<RoughnessLayer>(l), box));
        }
      }
      return out;
    };
    std::vector<Raster> before = layers();
    for (size_t k = 0; k < batches.size(); ++k) {
      map.AddPoints(batches[k]);
      map.Update();
      const std::vector<Raster> after = layers();
      int changed = 0;
      ASSERT_TRUE(ChangesAreListed(before, after, map.last_updated(), &changed))
          << "K " << K << " batch " << k;
      EXPECT_GT(changed, 0);
      before = after;
    }
  }
}

TEST(RoughnessTest, NonFinitePointsAreDroppedAndCounted) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  RoughnessMap map({});
  map.AddPoints(SampleGrid(Plane(0, 0, 0), 0.0, 0.0, 12, 12, kRes));
  map.AddPoint({nan, 0.1, 0.0, 0.0});
  map.AddPoint({0.1, inf, 0.0, 0.0});
  map.AddPoint({0.1, 0.1, -inf, 0.0});
  map.AddPoint({0.1, 0.1, 0.0, nan});
  map.Update();
  EXPECT_EQ(map.points_added(), 144);
  EXPECT_EQ(map.points_dropped(), 4);
  EXPECT_EQ(map.Value(RoughnessLayer::kPointCount, {0, 0}), 16.0f);
  EXPECT_NEAR(map.Value(RoughnessLayer::kRoughness, {1, 1}), 0.0, 1e-6);
}

TEST(RoughnessTest, ForgettingFadesOldPoints) {
  const HeightFn low = Plane(0, 0, 0), high = Plane(0, 0, 1.0);
  auto at_time = [](std::vector<Point> pts, double t) {
    for (Point& p : pts) p.t = t;
    return pts;
  };
  for (double tau : {0.0, 1.0}) {
    RoughnessParams p;
    p.forget_time_constant = tau;
    RoughnessMap map(p);
    map.AddPoints(at_time(SampleGrid(low, 0, 0, 4, 4, kRes), 0.0));
    map.AddPoints(at_time(SampleGrid(high, 0, 0, 4, 4, kRes), 50.0));
    map.Update();
    // Without forgetting the plane splits the difference; with tau = 1 s the points 50 s old
    // weigh exp(-50).
    EXPECT_NEAR(At(map, RoughnessLayer::kPlaneHeight, 0, 0), tau == 0.0 ? 0.5 : 1.0, 1e-9);
    EXPECT_NEAR(At(map, RoughnessLayer::kPointCount, 0, 0), tau == 0.0 ? 32.0 : 16.0, 1e-6);
  }
}

TEST(RoughnessParamsTest, BadValuesAreRejectedByName) {
  struct Case {
    const char* name;
    void (*set)(RoughnessParams&);
  };
  const Case cases[] = {
      {"cell_size", [](RoughnessParams& p) { p.cell_size = 0.0; }},
      {"cell_size", [](RoughnessParams& p) { p.cell_size = std::nan(""); }},
      {"K", [](RoughnessParams& p) { p.K = 0; }},
      {"K", [](RoughnessParams& p) { p.K = 17; }},
      {"omega", [](RoughnessParams& p) { p.omega = -1e-4; }},
      {"omega", [](RoughnessParams& p) { p.omega = 0.2 * 0.2 / 12; }},
      {"roll_limit", [](RoughnessParams& p) { p.roll_limit = 0.0; }},
      {"pitch_limit", [](RoughnessParams& p) { p.pitch_limit = 2.0; }},
      {"eta", [](RoughnessParams& p) { p.eta = 0.0; }},
      {"delta", [](RoughnessParams& p) { p.delta = -0.3; }},
      {"alpha", [](RoughnessParams& p) { p.alpha = 0.1; }},  // < 1/9 for K = 1
      {"alpha", [](RoughnessParams& p) { p.alpha = 1.5; }},
      {"psi", [](RoughnessParams& p) { p.psi = 1.0; }},
      {"residual_scale", [](RoughnessParams& p) { p.residual_scale = 0.0; }},
      {"forget_time_constant", [](RoughnessParams& p) { p.forget_time_constant = -1.0; }},
  };
  for (const Case& c : cases) {
    RoughnessParams p;
    c.set(p);
    try {
      RoughnessMap map(p);
      ADD_FAILURE() << c.name << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("RoughnessParams.") + c.name + " = "));
      EXPECT_THAT(e.what(), HasSubstr("expected"));
    }
  }
  RoughnessParams k2;
  k2.K = 2;
  k2.alpha = 0.05;  // >= 1/25
  EXPECT_NO_THROW(RoughnessMap{k2});
}

TEST(RoughnessLayerTest, NamesRoundTrip) {
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    EXPECT_EQ(ParseRoughnessLayer(LayerName(layer)), layer);
  }
  EXPECT_EQ(LayerName(RoughnessLayer::kSCenter), "s_center");
  EXPECT_FALSE(ParseRoughnessLayer("nonsense").has_value());
}

}  // namespace
}  // namespace rover
