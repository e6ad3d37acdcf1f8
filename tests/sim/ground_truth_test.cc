#include "rover/sim/ground_truth.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/core/units.h"

namespace rover::sim {
namespace {

constexpr double kDeg = rover::kRadiansPerDegree;
constexpr double kCell = 0.2;

Feature Make(FeatureType type, const char* name, double cx, double cy) {
  Feature f;
  f.type = type;
  f.name = name;
  f.center_x = cx;
  f.center_y = cy;
  return f;
}

TerrainSpec Flat(double size) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = size;
  spec.resolution = 0.05;
  return spec;
}

CellBox Box(int64_t i_min, int64_t j_min, int64_t i_max, int64_t j_max) {
  return {i_min, j_min, i_max, j_max};
}

// Calls fn(cell, row, col) for every cell of the box.
template <typename Fn>
void ForEachCell(const Raster& r, const Fn& fn) {
  for (int64_t j = r.box.j_min; j < r.box.j_max; ++j) {
    for (int64_t i = r.box.i_min; i < r.box.i_max; ++i) {
      const CellIndex c{i, j};
      fn(c, r.RowOf(c), r.ColOf(c));
    }
  }
}

// Distance from cell c's footprint to the axis-aligned rectangle [x0, x1] x [y0, y1].
double FootprintDistance(CellIndex c, double x0, double y0, double x1, double y1) {
  const double fx0 = static_cast<double>(c.i) * kCell, fx1 = fx0 + kCell;
  const double fy0 = static_cast<double>(c.j) * kCell, fy1 = fy0 + kCell;
  const double dx = std::max({0.0, x0 - fx1, fx0 - x1});
  const double dy = std::max({0.0, y0 - fy1, fy0 - y1});
  return std::hypot(dx, dy);
}

// The window of cell c by the definition in ground_truth.h, enumerated on its own: every
// lattice sample ((a + 0.5) h, (b + 0.5) h) within `radius` of the cell's footprint.
std::vector<Eigen::Vector2d> WindowSamples(CellIndex c, double h, double radius) {
  const double x0 = static_cast<double>(c.i) * kCell, x1 = x0 + kCell;
  const double y0 = static_cast<double>(c.j) * kCell, y1 = y0 + kCell;
  std::vector<Eigen::Vector2d> s;
  const auto lo = [&](double v) { return static_cast<int64_t>(std::floor((v - radius) / h)) - 2; };
  const auto hi = [&](double v) { return static_cast<int64_t>(std::ceil((v + radius) / h)) + 2; };
  for (int64_t b = lo(y0); b <= hi(y1); ++b) {
    for (int64_t a = lo(x0); a <= hi(x1); ++a) {
      const double x = (static_cast<double>(a) + 0.5) * h, y = (static_cast<double>(b) + 0.5) * h;
      const double dx = std::max({0.0, x0 - x, x - x1}), dy = std::max({0.0, y0 - y, y - y1});
      if (dx * dx + dy * dy <= radius * radius) s.emplace_back(x, y);
    }
  }
  return s;
}

struct BruteForce {
  bool known = false;
  double step = 0, slope_deg = 0, rms = 0;
  size_t n = 0;
};

// Section 8 per cell, straight from the definition: a general least-squares solve (QR) over
// the enumerated window of the terrain's own SurfaceHeight.
BruteForce BruteForceCell(const Terrain& t, CellIndex c, double h, double radius) {
  const std::vector<Eigen::Vector2d> s = WindowSamples(c, h, radius);
  BruteForce out;
  out.n = s.size();
  const double xc = CellCenter(c.i, kCell), yc = CellCenter(c.j, kCell);
  Eigen::MatrixXd design(s.size(), 3);
  Eigen::VectorXd z(s.size());
  for (size_t k = 0; k < s.size(); ++k) {
    if (std::abs(s[k].x()) > 0.5 * t.spec().size_x || std::abs(s[k].y()) > 0.5 * t.spec().size_y) {
      return out;  // unknown
    }
    design.row(static_cast<Eigen::Index>(k)) << 1.0, s[k].x() - xc, s[k].y() - yc;
    z(static_cast<Eigen::Index>(k)) = t.SurfaceHeight(s[k].x(), s[k].y());
  }
  const Eigen::Vector3d p = design.colPivHouseholderQr().solve(z);
  const Eigen::VectorXd r = z - design * p;
  out.known = true;
  out.step = r.maxCoeff() - r.minCoeff();
  out.slope_deg = std::atan(std::hypot(p(1), p(2))) / kDeg;
  out.rms = std::sqrt(r.squaredNorm() / static_cast<double>(s.size()));
  return out;
}

TEST(GroundTruthParamsTest, BadValuesAreClearErrors) {
  EXPECT_NO_THROW(ValidateGroundTruthParams({}));
  const auto message = [](GroundTruthParams p) {
    try {
      ValidateGroundTruthParams(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  GroundTruthParams p;
  p.wheel_radius = -0.1;
  EXPECT_NE(message(p).find("GroundTruthParams.wheel_radius = -0.1 m"), std::string::npos)
      << message(p);
  p = {};
  p.roll_limit = 100 * kDeg;
  EXPECT_NE(message(p).find("roll_limit"), std::string::npos);
  p = {};
  p.rough_rms = std::nan("");
  EXPECT_NE(message(p).find("rough_rms"), std::string::npos);
  p = {};
  p.threads = 0;
  EXPECT_NE(message(p).find("threads"), std::string::npos);
  const Terrain flat(Flat(10));
  EXPECT_THROW(ComputeGroundTruth(flat, Box(0, 0, 1, 1), 0.0), std::invalid_argument);
}

TEST(GroundTruthTest, SampleSpacingAndWindow) {
  GroundTruthParams p;
  EXPECT_DOUBLE_EQ(GroundTruthSampleSpacing(0.05, 0.2, p), 0.05);
  EXPECT_DOUBLE_EQ(GroundTruthSampleSpacing(0.1, 0.2, p), 0.05);      // cell_size / 4
  EXPECT_DOUBLE_EQ(GroundTruthSampleSpacing(0.03, 0.2, p), 0.2 / 7);  // <= resolution
  p.max_sample_spacing = 0.02;
  EXPECT_DOUBLE_EQ(GroundTruthSampleSpacing(0.05, 0.2, p), 0.02);
  const Terrain flat(Flat(10));
  const GroundTruth g = ComputeGroundTruth(flat, Box(-3, 2, 4, 6), kCell);
  EXPECT_EQ(g.hazard.box, Box(-3, 2, 4, 6));
  EXPECT_EQ(g.severity.rows(), 4);
  EXPECT_EQ(g.severity.cols(), 7);
  EXPECT_EQ(g.step_m.rows(), 4);
  EXPECT_EQ(g.window_samples,
            static_cast<int64_t>(WindowSamples({0, 0}, g.sample_spacing, 0.35).size()));
  EXPECT_EQ(g.window_samples, 284);
}

TEST(GroundTruthTest, FlatIsSmoothWithSeverityZero) {
  const Terrain flat(Flat(20));
  const GroundTruth g = ComputeGroundTruth(flat, Box(-20, -20, 20, 20), kCell);
  ForEachCell(g.hazard, [&](CellIndex, int64_t r, int64_t c) {
    EXPECT_EQ(g.terrain_class.values(r, c), 0.0f);
    EXPECT_EQ(g.hazard.values(r, c), 0.0f);
    EXPECT_EQ(g.rough.values(r, c), 0.0f);
    EXPECT_EQ(g.severity.values(r, c), 0.0f);
  });
}

TEST(GroundTruthTest, CellsWhoseWindowLeavesTheTerrainAreUnknown) {
  const Terrain flat(Flat(4));  // x, y in [-2, 2]
  const GroundTruth g = ComputeGroundTruth(flat, Box(-12, -1, 12, 1), kCell);
  ForEachCell(g.hazard, [&](CellIndex c, int64_t r, int64_t col) {
    // The window reaches 0.35 m beyond the footprint [0.2 i, 0.2 i + 0.2).
    const bool inside = c.i * kCell - 0.35 >= -2.0 && (c.i + 1) * kCell + 0.35 <= 2.0;
    EXPECT_EQ(std::isnan(g.severity.values(r, col)), !inside) << c.i;
    EXPECT_EQ(std::isnan(g.terrain_class.values(r, col)), !inside) << c.i;
  });
}

SurfaceFunction TiltedPlane(double tilt_deg, double azimuth_deg) {
  const double g = std::tan(tilt_deg * kDeg);
  const double gx = g * std::cos(azimuth_deg * kDeg), gy = g * std::sin(azimuth_deg * kDeg);
  return [gx, gy](double x, double y) { return gx * x + gy * y + 3.0; };
}

TEST(GroundTruthTest, TenDegreePlaneIsSmoothAtTenDegrees) {
  // Near the origin and 1 km out (numerics at large coordinates).
  for (const CellBox& box : {Box(-10, -10, 10, 10), Box(5000, -5000, 5010, -4990)}) {
    const GroundTruth g = ComputeGroundTruth(TiltedPlane(10, 35), 0.05, box, kCell);
    ForEachCell(g.hazard, [&](CellIndex, int64_t r, int64_t c) {
      EXPECT_NEAR(g.slope_deg(r, c), 10.0, 0.1);
      EXPECT_NEAR(g.slope_deg(r, c), 10.0, 1e-6);  // exactly, in fact
      EXPECT_LT(g.step_m(r, c), 1e-9);
      EXPECT_EQ(g.terrain_class.values(r, c), 0.0f);
      EXPECT_NEAR(g.severity.values(r, c), 10.0 / 30.0, 1e-6);
    });
  }
}

TEST(GroundTruthTest, ThirtyFiveDegreePlaneIsAHazardBySlope) {
  const GroundTruth g = ComputeGroundTruth(TiltedPlane(35, -120), 0.05, Box(-5, -5, 5, 5), kCell);
  ForEachCell(g.hazard, [&](CellIndex, int64_t r, int64_t c) {
    EXPECT_NEAR(g.slope_deg(r, c), 35.0, 1e-6);
    EXPECT_LT(g.step_m(r, c), 1e-9);
    EXPECT_EQ(g.hazard.values(r, c), 1.0f);
    EXPECT_EQ(g.rough.values(r, c), 0.0f);
    EXPECT_EQ(g.terrain_class.values(r, c), 2.0f);
    EXPECT_NEAR(g.severity.values(r, c), 35.0 / 30.0, 1e-6);
  });
  // A 29 degree plane is not; the limit is min(roll, pitch).
  GroundTruthParams p;
  p.pitch_limit = 25 * kDeg;
  const GroundTruth g29 = ComputeGroundTruth(TiltedPlane(29, 0), 0.05, Box(0, 0, 3, 3), kCell);
  const GroundTruth g29p = ComputeGroundTruth(TiltedPlane(29, 0), 0.05, Box(0, 0, 3, 3), kCell, p);
  EXPECT_EQ(g29.hazard.values(1, 1), 0.0f);
  EXPECT_EQ(g29p.hazard.values(1, 1), 1.0f);
}

TEST(GroundTruthTest, BoxRockIsAHazardAtAndNextToItSmoothAMetreAway) {
  TerrainSpec spec = Flat(20);
  Feature rock = Make(FeatureType::kRock, "rock", 0.1, 0.1);
  rock.size_x = 0.6, rock.size_y = 0.6, rock.height = 0.4572, rock.shape = RockShape::kBox;
  spec.features = {rock};
  const Terrain t(spec);
  const GroundTruth g = ComputeGroundTruth(t, Box(-15, -15, 15, 15), kCell);
  int hazards = 0;
  ForEachCell(g.hazard, [&](CellIndex c, int64_t r, int64_t col) {
    const double d = FootprintDistance(c, -0.2, -0.2, 0.4, 0.4);
    if (d <= 0.25) {
      EXPECT_EQ(g.hazard.values(r, col), 1.0f) << c.i << "," << c.j;
      EXPECT_GT(g.step_m(r, col), 0.3) << c.i << "," << c.j;
    } else if (d >= 0.4) {  // beyond the wheel radius: the window sees flat ground only
      EXPECT_EQ(g.terrain_class.values(r, col), 0.0f) << c.i << "," << c.j;
      EXPECT_EQ(g.severity.values(r, col), 0.0f);
    }
    hazards += g.hazard.values(r, col) == 1.0f;
  });
  // On the rock itself: its top fills the window but the ground around it does not.
  EXPECT_EQ(g.hazard.at({0, 0}), 1.0f);
  EXPECT_NEAR(g.step_m(g.hazard.RowOf({0, 0}), g.hazard.ColOf({0, 0})), 0.4572, 0.05);
  EXPECT_EQ(g.terrain_class.at({-6, 0}), 0.0f);  // 1 m west of the rock's edge
  EXPECT_EQ(g.terrain_class.at({0, 8}), 0.0f);   // 1.2 m north
  // A yawed rock (marscape's rock_a) likewise.
  rock.yaw_deg = 30;
  spec.features = {rock};
  const GroundTruth gy = ComputeGroundTruth(Terrain(spec), Box(-15, -15, 15, 15), kCell);
  EXPECT_EQ(gy.hazard.at({0, 0}), 1.0f);
  EXPECT_EQ(gy.terrain_class.at({-7, 0}), 0.0f);
  EXPECT_GT(hazards, 9);
}

TEST(GroundTruthTest, BumpsAreRoughNotHazardWithTheirClosedFormStep) {
  // Marscape's "uneven": 0.15 m peak to trough, wavelength 0.6 m; a peak on cell (0, 0)'s
  // centre (0.1, 0.1): z = a cos(k u) cos(k v) there, a = 0.075, k = 2 pi / 0.6.
  const double height = 0.15, wavelength = 0.6, a = 0.5 * height,
               k = 2 * std::numbers::pi / wavelength;
  TerrainSpec spec = Flat(20);
  Feature bumps =
      Make(FeatureType::kBumps, "uneven", 0.1 - 0.25 * wavelength, 0.1 - 0.25 * wavelength);
  bumps.size_x = bumps.size_y = 8, bumps.height = height, bumps.wavelength = wavelength;
  spec.features = {bumps};
  const Terrain t(spec);
  const GroundTruth g = ComputeGroundTruth(t, Box(-12, -12, 12, 12), kCell);
  // Closed form at the peak: the window is symmetric about the centre and z is even in u and
  // v, so the plane is horizontal at the window's mean (slope 0), and step and rms are those
  // of a cos(k u) cos(k v) itself over the window's samples.
  const std::vector<Eigen::Vector2d> w = WindowSamples({0, 0}, g.sample_spacing, 0.35);
  double z_max = -1, z_min = 1, sum = 0, sum2 = 0;
  for (const Eigen::Vector2d& s : w) {
    const double z = a * std::cos(k * (s.x() - 0.1)) * std::cos(k * (s.y() - 0.1));
    z_max = std::max(z_max, z), z_min = std::min(z_min, z);
    sum += z, sum2 += z * z;
  }
  const double n = static_cast<double>(w.size()), mean = sum / n;
  const double rms = std::sqrt(sum2 / n - mean * mean);
  const int64_t r0 = g.step.RowOf({0, 0}), c0 = g.step.ColOf({0, 0});
  EXPECT_NEAR(g.slope_deg(r0, c0), 0.0, 1e-9);
  EXPECT_NEAR(g.step_m(r0, c0), z_max - z_min, 1e-9);
  EXPECT_NEAR(g.rms_m(r0, c0), rms, 1e-9);
  // Continuous limits: max a cos^2(k h / 2) at the centre samples; the nearest samples to the
  // troughs at u = +-0.3 m sit at 0.275 m (cos(k * 0.275) cos(k h / 2)).
  const double ch = std::cos(k * 0.5 * g.sample_spacing);
  EXPECT_NEAR(z_max, a * ch * ch, 1e-12);
  EXPECT_NEAR(z_min, a * std::cos(k * 0.275) * ch, 1e-12);
  EXPECT_LT(g.step_m(r0, c0), 0.3);
  EXPECT_GT(g.rms_m(r0, c0), 0.03);
  // Every cell well inside the bumps: rough, not a hazard. Where the window's plane tilts
  // (off the peaks and troughs) removing it can widen the residual's range slightly beyond the
  // 0.15 m peak to trough (measured: 0.1537 m at most), still far below 0.3 m.
  int rough = 0, inside = 0;
  double max_step = 0;
  ForEachCell(g.hazard, [&](CellIndex c, int64_t r, int64_t col) {
    EXPECT_EQ(g.hazard.values(r, col), 0.0f) << c.i << "," << c.j;
    EXPECT_LT(g.step_m(r, col), 0.16);
    max_step = std::max(max_step, g.step_m(r, col));
    if (std::abs(CellCenter(c.i, kCell)) < 2.5 && std::abs(CellCenter(c.j, kCell)) < 2.5) {
      ++inside;
      rough += g.rough.values(r, col) == 1.0f;
      EXPECT_EQ(g.terrain_class.values(r, col), 1.0f) << c.i << "," << c.j;
    }
  });
  EXPECT_EQ(rough, inside);
  std::printf("bumps: max step %.4f m; at the peak step %.4f m, rms %.4f m\n", max_step,
              g.step_m(r0, c0), g.rms_m(r0, c0));
}

GroundTruth LedgeTruth(double height) {
  // A platform x in (0, 10): its west edge is a straight ledge on the cell boundary x = 0.
  TerrainSpec spec = Flat(30);
  Feature step = Make(FeatureType::kStep, "ledge", 5, 0);
  step.size_x = 10, step.size_y = 10, step.height = height;
  spec.features = {step};
  return ComputeGroundTruth(Terrain(spec), Box(-10, -5, 10, 5), kCell);
}

TEST(GroundTruthTest, LowLedgeIsNotAHazard) {
  const GroundTruth g = LedgeTruth(0.2);
  double max_step = 0;
  ForEachCell(g.hazard, [&](CellIndex c, int64_t r, int64_t col) {
    EXPECT_LT(g.step_m(r, col), 0.3) << c.i;
    EXPECT_LT(g.slope_deg(r, col), 30.0) << c.i;
    EXPECT_EQ(g.hazard.values(r, col), 0.0f) << c.i;
    max_step = std::max(max_step, g.step_m(r, col));
  });
  EXPECT_GT(max_step, 0.15);
  std::printf("0.2 m ledge: max step %.4f m\n", max_step);
}

TEST(GroundTruthTest, HighLedgeIsAHazardWithinTheWheelRadius) {
  const GroundTruth g = LedgeTruth(0.35);
  ForEachCell(g.hazard, [&](CellIndex c, int64_t r, int64_t col) {
    // Footprint [0.2 i, 0.2 i + 0.2) within 0.35 m of x = 0: i in {-2, -1, 0, 1}.
    const bool near = c.i >= -2 && c.i <= 1;
    EXPECT_EQ(g.hazard.values(r, col), near ? 1.0f : 0.0f) << c.i;
    if (near) {
      EXPECT_GT(g.step_m(r, col), 0.3) << c.i;
    } else {
      EXPECT_EQ(g.terrain_class.values(r, col), 0.0f) << c.i;
    }
  });
}

TEST(GroundTruthTest, WindowsMatchABruteForceLeastSquaresOnRandomTerrain) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 16;
  spec.resolution = 0.05;
  spec.hills = true;
  spec.hills_amplitude = 1.5, spec.hills_wavelength = 9;
  spec.seed = 123;
  Feature field = Make(FeatureType::kRockField, "field", 1, 1);
  field.radius = 2.5, field.k = 0.25, field.min_diameter = 0.1, field.max_diameter = 0.8;
  Feature slope = Make(FeatureType::kRoughSlope, "slope", -4, 3);
  slope.size_x = 5, slope.size_y = 4, slope.slope_deg = 20, slope.roughness = 0.05;
  slope.yaw_deg = 40;
  Feature box_rock = Make(FeatureType::kRock, "box", 3.3, -2.1);
  box_rock.size_x = 0.7, box_rock.size_y = 0.4, box_rock.height = 0.5, box_rock.yaw_deg = 17;
  spec.features = {slope, field, box_rock};
  const Terrain t(spec);
  ASSERT_GT(t.rocks().size(), 20u);
  // Cells over the rock field, the slope, the box rock and the terrain's east edge.
  const CellBox box = Box(-30, -15, 41, 22);
  const GroundTruth g = ComputeGroundTruth(t, box, kCell);
  const GroundTruthParams p;
  int checked = 0, unknown = 0, hazards = 0, roughs = 0;
  for (int64_t j = box.j_min; j < box.j_max; j += 2) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      const CellIndex c{i, j};
      const int64_t r = g.step.RowOf(c), col = g.step.ColOf(c);
      const BruteForce b = BruteForceCell(t, c, g.sample_spacing, p.wheel_radius);
      ASSERT_EQ(std::isnan(g.step_m(r, col)), !b.known) << i << "," << j;
      if (!b.known) {
        ++unknown;
        continue;
      }
      ASSERT_EQ(static_cast<int64_t>(b.n), g.window_samples);
      EXPECT_NEAR(g.step_m(r, col), b.step, 1e-9) << i << "," << j;
      EXPECT_NEAR(g.slope_deg(r, col), b.slope_deg, 1e-9) << i << "," << j;
      EXPECT_NEAR(g.rms_m(r, col), b.rms, 1e-9) << i << "," << j;
      const bool hazard = b.step > 0.3 || b.slope_deg > 30.0;
      const bool rough = !hazard && b.rms > 0.03;
      EXPECT_EQ(g.hazard.values(r, col), hazard ? 1.0f : 0.0f) << i << "," << j;
      EXPECT_EQ(g.rough.values(r, col), rough ? 1.0f : 0.0f) << i << "," << j;
      EXPECT_EQ(g.terrain_class.values(r, col), hazard ? 2.0f : (rough ? 1.0f : 0.0f));
      EXPECT_NEAR(g.severity.values(r, col),
                  std::max({b.step / 0.3, b.slope_deg / 30.0, b.rms / 0.06}), 1e-5);
      ++checked;
      hazards += hazard;
      roughs += rough;
    }
  }
  std::printf("brute force: %d cells checked (%d hazard, %d rough), %d unknown\n", checked, hazards,
              roughs, unknown);
  EXPECT_GT(hazards, 20);
  EXPECT_GT(roughs, 20);
  EXPECT_GT(unknown, 10);
}

TEST(GroundTruthTest, MarscapeSizedTerrainOf160000Cells) {
  // Marscape's features plus a rock field of hundreds of rocks, 80 m x 80 m at 0.2 m cells.
  TerrainSpec spec;
  spec.size_x = spec.size_y = 80;
  spec.resolution = 0.05;
  Feature hillside = Make(FeatureType::kRoughSlope, "hillside", -20, 13);
  hillside.size_x = 12, hillside.size_y = 10, hillside.slope_deg = 15, hillside.roughness = 0.06;
  hillside.yaw_deg = 90;
  Feature uneven = Make(FeatureType::kBumps, "uneven", -8, 0);
  uneven.size_x = uneven.size_y = 6, uneven.height = 0.15, uneven.wavelength = 0.6;
  Feature summit = Make(FeatureType::kHill, "summit", 20, -15);
  summit.radius = 9, summit.height = 2.5;
  Feature crater = Make(FeatureType::kCrater, "crater_wall", 22, 13);
  crater.radius = 7, crater.depth = 1.5, crater.rim_height = 0.5;
  Feature rock_a = Make(FeatureType::kRock, "rock_a", 6, 0.8);
  rock_a.size_x = rock_a.size_y = 0.6, rock_a.height = 0.4572, rock_a.yaw_deg = 30;
  Feature field = Make(FeatureType::kRockField, "field", -15, -20);
  field.radius = 10, field.k = 0.15, field.min_diameter = 0.1, field.max_diameter = 1.0;
  spec.features = {hillside, uneven, summit, crater, rock_a, field};
  const auto t0 = std::chrono::steady_clock::now();
  const Terrain t(spec);
  const auto t1 = std::chrono::steady_clock::now();
  const CellBox box = Box(-200, -200, 200, 200);
  const GroundTruth g = ComputeGroundTruth(t, box, kCell);
  const auto t2 = std::chrono::steady_clock::now();
  const auto seconds = [](auto d) { return std::chrono::duration<double>(d).count(); };
  std::printf(
      "80 m x 80 m, %lld cells, %zu rocks: terrain %.3f s, ground truth %.3f s "
      "(%d threads, %lld samples per window)\n",
      static_cast<long long>(box.rows() * box.cols()), t.rocks().size(), seconds(t1 - t0),
      seconds(t2 - t1), GroundTruthParams{}.threads, static_cast<long long>(g.window_samples));
  ASSERT_EQ(g.hazard.rows(), 400);
  ASSERT_EQ(g.hazard.cols(), 400);
  EXPECT_GT(t.rocks().size(), 100u);
  EXPECT_EQ(g.hazard.at({30, 4}), 1.0f);              // rock_a at (6, 0.8)
  EXPECT_EQ(g.terrain_class.at({-40, 0}), 1.0f);      // the bumps around (-8, 0)
  EXPECT_EQ(g.terrain_class.at({-150, 0}), 0.0f);     // flat near the start
  EXPECT_TRUE(std::isnan(g.severity.at({-200, 0})));  // the window leaves the terrain
  int counts[3] = {0, 0, 0}, unknown = 0;
  for (float v : g.terrain_class.values.reshaped()) {
    if (std::isnan(v)) {
      ++unknown;
    } else {
      ++counts[static_cast<int>(v)];
    }
  }
  std::printf("smooth %d, rough %d, hazard %d, unknown %d\n", counts[0], counts[1], counts[2],
              unknown);
  EXPECT_GT(counts[2], 100);                  // the rock field
  EXPECT_EQ(unknown, 400 * 400 - 396 * 396);  // two cells deep at each edge
}

}  // namespace
}  // namespace rover::sim
