#include "rover/core/navigation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace rover {
namespace {

using ::testing::HasSubstr;

constexpr double kCs = 0.2;  // m, map cells
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A speed (or roughness) raster over x in [x0, x1), y in [y0, y1) filled with `value`.
Raster Uniform(double x0, double y0, double x1, double y1, double value) {
  const CellBox box{AxisIndex(x0 + 1e-9, kCs), AxisIndex(y0 + 1e-9, kCs),
                    AxisIndex(x1 - 1e-9, kCs) + 1, AxisIndex(y1 - 1e-9, kCs) + 1};
  Raster r = Raster::Unknown(box, kCs);
  r.values.setConstant(static_cast<float>(value));
  return r;
}

// Sets every cell of r whose centre lies in [x0, x1) x [y0, y1).
void Fill(Raster& r, double x0, double y0, double x1, double y1, double value) {
  for (int64_t j = r.box.j_min; j < r.box.j_max; ++j) {
    for (int64_t i = r.box.i_min; i < r.box.i_max; ++i) {
      const double x = CellCenter(i, kCs), y = CellCenter(j, kCs);
      if (x >= x0 && x < x1 && y >= y0 && y < y1) r.at({i, j}) = static_cast<float>(value);
    }
  }
}

// A unicycle driven by the navigator: the commanded speed is the actual speed (x += v dt).
struct Trace {
  std::vector<Pose2> poses;  // before each step
  std::vector<NavCommand> cmds;
};

// `stop` ends the drive after a step; `hook` runs before every step (to change the map).
Trace Drive(Navigator& nav, Pose2 pose, double speed, double seconds, double dt = 0.01,
            double replan_period = 0.5, const std::function<bool(const Pose2&)>& stop = {},
            const std::function<void(const Pose2&)>& hook = {}) {
  Trace t;
  const int steps = static_cast<int>(std::lround(seconds / dt));
  const int replan_every =
      replan_period > 0 ? static_cast<int>(std::lround(replan_period / dt)) : 0;
  for (int k = 0; k < steps; ++k) {
    if (hook) hook(pose);
    if (k == 0 || (replan_every > 0 && k % replan_every == 0)) nav.Replan(pose, speed);
    nav.MarkDriven(pose);
    const NavCommand c = nav.Control(pose, speed, dt);
    t.poses.push_back(pose);
    t.cmds.push_back(c);
    speed = c.speed;
    pose.x += speed * std::cos(pose.yaw) * dt;
    pose.y += speed * std::sin(pose.yaw) * dt;
    pose.yaw += (c.turn_in_place ? c.yaw_rate : speed * c.curvature) * dt;
    if (stop && stop(pose)) break;
    if (nav.goal_reached() && speed == 0) break;
  }
  return t;
}

// Oracle of inflation: is the cell containing p within `radius` of a blocked cell's square?
bool NearBlocked(const Raster& speed, const Eigen::Vector2d& p, double radius) {
  const CellIndex c = CellOf(p.x(), p.y(), kCs);
  const double cx = CellCenter(c.i, kCs), cy = CellCenter(c.j, kCs);
  for (int64_t j = speed.box.j_min; j < speed.box.j_max; ++j) {
    for (int64_t i = speed.box.i_min; i < speed.box.i_max; ++i) {
      if (!(speed.at({i, j}) <= 0)) continue;
      const double ex = std::max({0.0, i * kCs - cx, cx - (i + 1) * kCs});
      const double ey = std::max({0.0, j * kCs - cy, cy - (j + 1) * kCs});
      if (std::hypot(ex, ey) < radius) return true;
    }
  }
  return false;
}

// Points every 0.05 m along a polyline.
std::vector<Eigen::Vector2d> Densify(const std::vector<Eigen::Vector2d>& path) {
  std::vector<Eigen::Vector2d> out;
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    const double len = (path[k + 1] - path[k]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.05)));
    for (int m = 0; m < n; ++m) out.push_back(path[k] + (path[k + 1] - path[k]) * m / n);
  }
  out.push_back(path.back());
  return out;
}

double DistanceToPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k + 1 < line.size(); ++k) {
    const Eigen::Vector2d a = line[k], b = line[k + 1];
    const double u = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + u * (b - a) - p).norm());
  }
  return best;
}

// ---- Speed maps ------------------------------------------------------------------------------

TEST(SpeedMapTest, FormulaAtKnownPoints) {
  ControllerParams p;
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.0, p), 3.0);
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.5, p), 0.2 + 2.8 * 0.5);
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.25, p), 0.2 + 2.8 * 0.75);
  p.kappa = 2;
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.5, p), 0.2 + 2.8 * 0.25);
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.8, p), 0.2 + 2.8 * 0.2 * 0.2);
  // r_stop: blocked at and above it, v_min-ish just below.
  EXPECT_EQ(SpeedFromRoughness(0.9, p), 0.0);
  EXPECT_EQ(SpeedFromRoughness(1.0, p), 0.0);
  EXPECT_NEAR(SpeedFromRoughness(0.9 - 1e-12, p), 0.2 + 2.8 * 0.01, 1e-9);
  p.r_stop = 1.0;
  EXPECT_DOUBLE_EQ(SpeedFromRoughness(0.999, p), 0.2 + 2.8 * 1e-6);
  EXPECT_EQ(SpeedFromRoughness(1.0, p), 0.0);
  EXPECT_TRUE(std::isnan(SpeedFromRoughness(kNaN, p)));
}

TEST(SpeedMapTest, MonotonicNonIncreasingInRoughness) {
  for (double kappa : {0.3, 1.0, 2.0, 7.0}) {
    ControllerParams p;
    p.kappa = kappa;
    double prev = SpeedFromRoughness(0.0, p);
    EXPECT_EQ(prev, p.v_max);
    for (int k = 1; k <= 100000; ++k) {
      const double v = SpeedFromRoughness(k / 100000.0, p);
      ASSERT_LE(v, prev) << "kappa " << kappa << " r " << k / 100000.0;
      ASSERT_TRUE(v == 0.0 || v >= p.v_min);
      prev = v;
    }
  }
}

TEST(SpeedMapTest, RastersKeepTheBoxAndUnknowns) {
  ControllerParams p;
  Raster r = Uniform(0, 0, 1, 0.6, 0.5);
  r.values(0, 0) = static_cast<float>(kNaN);
  r.values(1, 2) = 0.95f;
  const Raster s = SpeedMapFromRoughness(r, p);
  EXPECT_EQ(s.box, r.box);
  EXPECT_EQ(s.cell_size, kCs);
  EXPECT_TRUE(std::isnan(s.values(0, 0)));
  EXPECT_EQ(s.values(1, 2), 0.0f);
  EXPECT_FLOAT_EQ(s.values(2, 4), 1.6f);

  Raster pta = Uniform(0, 0, 1, 0.6, 0.2);
  pta.values(0, 1) = static_cast<float>(kNaN);
  pta.values(1, 1) = 0.96f;
  pta.values(2, 1) = 0.95f;  // not above the threshold
  const Raster q = SpeedMapFromPta(pta, 0.95, p);
  EXPECT_EQ(q.box, pta.box);
  EXPECT_TRUE(std::isnan(q.values(0, 1)));
  EXPECT_EQ(q.values(1, 1), 0.0f);
  EXPECT_EQ(q.values(2, 1), 3.0f);
  EXPECT_EQ(q.values(0, 0), 3.0f);
}

// A live roughness map: cells whose own points lie on one scan line (coverage 0) are unknown
// to the speed map; every other cell is SpeedMapFromRoughness of its r.
TEST(SpeedMapTest, OneScanLineCellsAreUnknownToTheSpeedMap) {
  RoughnessMap map(RoughnessParams{});
  std::vector<Point> points;
  // Flat ground over x, y in [0, 2) m, 2 cm apart: every cell well covered.
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j) points.push_back({0.01 + 0.02 * i, 0.01 + 0.02 * j, 0.0, 0.0});
  }
  // The cell just east of it, [2, 2.2) x [1.0, 1.2), gets one scan line along x: a plane is
  // fitted (the line wobbles 5 mm) but its points cover too little (coverage 0, Eq. 9).
  for (int i = 0; i < 10; ++i) points.push_back({2.01 + 0.02 * i, 1.1 + 0.005 * (i % 2), 0, 0});
  map.AddPoints(points);
  map.Update();
  const CellBox box{0, 0, 11, 10};
  const CellIndex line{10, 5}, flat{5, 5};
  ASSERT_EQ(map.Value(RoughnessLayer::kCoverage, line), 0.0);
  ASSERT_EQ(map.Value(RoughnessLayer::kCoverage, flat), 1.0);
  const ControllerParams p;
  const Raster raw = SpeedMapFromRoughness(map.Rasterize(RoughnessLayer::kRoughness, box), p);
  const Raster gated = SpeedMapFromRoughnessMap(map, box, p);
  ASSERT_EQ(gated.box, box);
  EXPECT_FALSE(std::isnan(raw.at(line))) << "the paper's r gives the line cell a verdict";
  EXPECT_TRUE(std::isnan(gated.at(line)));
  EXPECT_EQ(gated.at(flat), raw.at(flat));
  EXPECT_GT(gated.at(flat), 2.5f) << "flat ground is fast";
}

TEST(SpeedMapTest, FootprintQuantileIsTheKthSmallest) {
  std::vector<double> v = {5, 1, 4, 2, 3, 6, 7, 8};
  EXPECT_EQ(FootprintQuantile(v, 0.0), 1);
  EXPECT_EQ(FootprintQuantile(v, 0.25), 3);  // floor(0.25 * 8) = 2: the third smallest
  EXPECT_EQ(FootprintQuantile(v, 0.5), 5);
  EXPECT_EQ(FootprintQuantile(v, 1.0), 8);
  std::vector<double> four = {0.2, 3, 3, 3};
  EXPECT_EQ(FootprintQuantile(four, 0.25), 3);  // one slow cell of four is ignored
  std::vector<double> empty;
  EXPECT_TRUE(std::isnan(FootprintQuantile(empty, 0.5)));
}

// ---- Parameters ------------------------------------------------------------------------------

TEST(ControllerParamsTest, ValidationNamesTheField) {
  auto message = [](auto set) {
    ControllerParams p;
    set(p);
    try {
      p.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message([](ControllerParams& p) { p.kappa = 0; }),
              HasSubstr("ControllerParams.kappa = 0"));
  EXPECT_THAT(message([](ControllerParams& p) { p.v_min = 3; }),
              HasSubstr("ControllerParams.v_min = 3 m/s is out of range: expected v_min < v_max"));
  EXPECT_THAT(message([](ControllerParams& p) { p.replan_period = 0.6; }),
              HasSubstr("ControllerParams.replan_period = 0.6 s is out of range: expected 0 < "
                        "replan_period <= 0.5"));
  EXPECT_THAT(message([](ControllerParams& p) { p.lookahead_min = 0; }),
              HasSubstr("ControllerParams.lookahead_min = 0 m"));
  EXPECT_THAT(message([](ControllerParams& p) { p.lookahead_gain = -1; }),
              HasSubstr("ControllerParams.lookahead_gain = -1 s"));
  EXPECT_THAT(message([](ControllerParams& p) { p.clearance = kNaN; }),
              HasSubstr("ControllerParams.clearance = nan m"));
  EXPECT_THAT(message([](ControllerParams& p) { p.unknown_speed = 0; }),
              HasSubstr("ControllerParams.unknown_speed = 0 m/s"));
  EXPECT_THAT(message([](ControllerParams& p) { p.block_horizon = -1; }),
              HasSubstr("ControllerParams.block_horizon = -1 m"));
  EXPECT_THAT(message([](ControllerParams& p) { p.max_lateral_accel = 0; }),
              HasSubstr("ControllerParams.max_lateral_accel = 0 m/s^2"));
  EXPECT_EQ(message([](ControllerParams&) {}), "no error");

  RoverFootprint f;
  EXPECT_NO_THROW(f.Validate());
  f.wheels[2].x() = -1.5;
  EXPECT_THAT(
      [&] {
        try {
          f.Validate();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("RoverFootprint.wheels[2].x = -1.5 m"));
  EXPECT_THROW(Navigator(ControllerParams(), RoverFootprint(), {}, 1.0), std::invalid_argument);
  EXPECT_THROW(Navigator(ControllerParams(), RoverFootprint(), {{1, 0}}, 0.0),
               std::invalid_argument);
}

// ---- Speed control ---------------------------------------------------------------------------

// From 3 m/s toward a wall across the path: the speed reaches 0 before the outline touches it,
// never decelerating faster than a_brake; with a_brake doubled braking starts later (closer to
// the wall) and is harder, and the rover still stops before it (`margin` short either way).
TEST(SpeedControlTest, StopsBeforeABlockedWall) {
  struct Result {
    double stop_x, brake_start_x, max_decel;
  };
  auto run = [](double a_brake) {
    ControllerParams p;
    p.block_horizon = 2.0;  // the far-blocked rule this test is about (not the default)
    p.a_brake = a_brake;
    p.recovery_attempts = 0;  // it stays where it stopped (recovery has its own tests)
    Raster map = Uniform(-5, -6, 45, 6, 3.0);
    Fill(map, 30.0, -6, 30.6, 6, 0.0);  // the wall's face at x = 30
    Navigator nav(p, RoverFootprint(), {{44, 0}}, 1.0);
    nav.SetSpeedMap(map);
    // One plan: the wall is beyond block_horizon, so the path runs straight through it.
    const Trace t = Drive(nav, {0, 0, 0}, 3.0, 20.0, 0.01, 0.0);
    Result r{-1, 0, 0};
    double prev = 3.0;
    bool braking = false;
    for (size_t k = 0; k < t.cmds.size(); ++k) {
      const double v = t.cmds[k].speed;
      EXPECT_LT(t.poses[k].x + RoverFootprint().half_length, 30.0) << "step " << k;
      EXPECT_EQ(t.poses[k].y, 0.0);
      r.max_decel = std::max(r.max_decel, (prev - v) / 0.01);
      if (!braking && v < 3.0 - 1e-9) {
        braking = true;
        r.brake_start_x = t.poses[k].x;
      }
      if (v == 0.0 && r.stop_x < 0) r.stop_x = t.poses[k].x;
      prev = v;
    }
    EXPECT_GT(r.stop_x, 0) << "never stopped";
    EXPECT_EQ(t.cmds.back().speed, 0.0);
    EXPECT_LE(r.max_decel, a_brake * (1 + 1e-9));
    return r;
  };
  const Result one = run(1.0);
  const Result two = run(2.0);
  // Braking at 1 m/s^2 from 3 m/s needs 4.5 m; the rover started braking at least that far
  // from the point where its outline would touch the wall.
  EXPECT_LE(one.brake_start_x, 30.0 - 1.1 - 4.5);
  EXPECT_GT(two.brake_start_x, one.brake_start_x + 1.0);  // later (closer) with 2 m/s^2
  EXPECT_GT(one.max_decel, 0.9);                          // it really braked at the limit
  EXPECT_GT(two.max_decel, 1.8);
  // Both stop `margin` (1 m) short, within a cell.
  EXPECT_NEAR(one.stop_x + 1.1, 29.0, 0.25);
  EXPECT_NEAR(two.stop_x + 1.1, 29.0, 0.25);
}

// Does the rover's outline at q overlap a cell the map blocks? (Points every 0.05 m.)
bool OutlineHitsBlocked(const Raster& map, const Pose2& q) {
  const RoverFootprint f;
  for (double u = -f.half_length; u <= f.half_length + 1e-9; u += 0.05) {
    for (double v = -f.half_width; v <= f.half_width + 1e-9; v += 0.05) {
      const double x = q.x + u * std::cos(q.yaw) - v * std::sin(q.yaw);
      const double y = q.y + u * std::sin(q.yaw) + v * std::cos(q.yaw);
      const CellIndex c = CellOf(x, y, kCs);
      if (map.box.Contains(c) && map.at(c) <= 0.0f) return true;
    }
  }
  return false;
}

// The loop as it will run (replanning at 2 Hz) toward a closed wall: the planner swerves along
// it as more of it comes within block_horizon (switching sides), the rover never touches it,
// never brakes harder than a_brake, and ends at rest in front of it.
TEST(SpeedControlTest, NeverTouchesAClosedWallWhileReplanning) {
  ControllerParams p;
  Raster map = Uniform(-5, -6, 45, 6, 3.0);
  Fill(map, 30.0, -6, 30.6, 6, 0.0);
  map.values.row(0).setZero();  // a fence round the map: no way round the wall
  map.values.row(map.rows() - 1).setZero();
  map.values.col(0).setZero();
  map.values.col(map.cols() - 1).setZero();
  Navigator nav(p, RoverFootprint(), {{44, 0}}, 1.0);
  nav.SetSpeedMap(map);
  const Trace t = Drive(nav, {0, 0, 0}, 3.0, 40.0, 0.01, 0.5);
  double prev = 3.0;
  for (size_t k = 0; k < t.cmds.size(); ++k) {
    ASSERT_FALSE(OutlineHitsBlocked(map, t.poses[k])) << k;
    ASSERT_LE(prev - t.cmds[k].speed, p.a_brake * 0.01 * (1 + 1e-9)) << k;
    prev = t.cmds[k].speed;
  }
  EXPECT_EQ(t.cmds.back().speed, 0.0);
}

// The commanded speed never rises as a uniform roughness rises.
TEST(SpeedControlTest, MonotonicInUniformRoughness) {
  ControllerParams p;
  std::vector<double> prev;
  for (int step = 0; step <= 25; ++step) {
    const double r = step / 25.0;
    Raster rough = Uniform(-5, -6, 45, 6, r);
    Navigator nav(p, RoverFootprint(), {{40, 0}}, 1.0);
    nav.SetSpeedMap(SpeedMapFromRoughness(rough, p));
    nav.MarkDrivenDisc({0, 0}, 3.5);
    const Trace t = Drive(nav, {0, 0, 0}, 0.0, 8.0, 0.01, 0.5);
    std::vector<double> v;
    for (const NavCommand& c : t.cmds) v.push_back(c.speed);
    ASSERT_EQ(v.size(), 800u);
    // On a uniform map the speed is the map's (or 0 at r >= r_stop) reached at a_accel.
    EXPECT_NEAR(v.back(), std::min(SpeedFromRoughness(r, p), 8.0 * 0.5), 1e-6) << r;
    if (!prev.empty()) {
      for (size_t k = 0; k < v.size(); ++k) ASSERT_LE(v[k], prev[k] + 1e-12) << r << " " << k;
    }
    prev = v;
  }
  EXPECT_EQ(prev.back(), 0.0);
}

// ... nor as a local patch's roughness rises, all else (the path, the rover's motion) equal.
TEST(SpeedControlTest, MonotonicInLocalRoughness) {
  ControllerParams p;
  const Raster smooth = Uniform(-5, -6, 45, 6, 0.02);
  std::vector<double> prev;
  for (int step = 0; step <= 20; ++step) {
    const double r = step / 20.0;
    Raster rough = smooth;
    Fill(rough, 12.0, -0.6, 13.0, 0.9, r);  // under the left wheels and the chassis
    Navigator nav(p, RoverFootprint(), {{40, 0}}, 1.0);
    nav.SetSpeedMap(SpeedMapFromRoughness(smooth, p));
    ASSERT_EQ(nav.Replan({0, 0, 0}, 1.5), PlanStatus::kOk);
    nav.SetSpeedMap(SpeedMapFromRoughness(rough, p));
    // The rover moves at a prescribed 1.5 m/s whatever is commanded.
    std::vector<double> v;
    double min_v = 10;
    for (int k = 0; k < 1000; ++k) {
      const Pose2 pose{0.01 * 1.5 * k, 0, 0};
      const NavCommand c = nav.Control(pose, 1.5, 0.01);
      v.push_back(c.speed);
      if (pose.x > 11.0 && pose.x < 12.0) min_v = std::min(min_v, c.speed_limit);
    }
    if (!prev.empty()) {
      for (size_t k = 0; k < v.size(); ++k) ASSERT_LE(v[k], prev[k] + 1e-12) << r << " " << k;
    }
    // The patch under the front wheels bounds the limit there.
    EXPECT_LE(min_v, SpeedFromRoughness(r, p) + 1e-6) << r;
    prev = v;
  }
}

// At a standing start the LiDAR leaves a 3.4 m blind disc: with it marked driven the rover
// starts (slowly, at a_accel); without, unknown cells within the stopping distance hold it.
TEST(SpeedControlTest, StartsFromTheBlindDisc) {
  ControllerParams p;
  Raster map = Uniform(-20, -20, 20, 20, 3.0);
  for (int64_t j = map.box.j_min; j < map.box.j_max; ++j) {
    for (int64_t i = map.box.i_min; i < map.box.i_max; ++i) {
      if (std::hypot(CellCenter(i, kCs), CellCenter(j, kCs)) < 3.4) {
        map.at({i, j}) = static_cast<float>(kNaN);
      }
    }
  }
  {
    Navigator nav(p, RoverFootprint(), {{15, 0}}, 1.0);
    nav.SetSpeedMap(map);
    const Trace t = Drive(nav, {0, 0, 0}, 0.0, 3.0);
    EXPECT_EQ(t.cmds.back().speed, 0.0);
  }
  Navigator nav(p, RoverFootprint(), {{15, 0}}, 1.0);
  nav.SetSpeedMap(map);
  nav.MarkDrivenDisc({0, 0}, 3.5);
  const Trace t = Drive(nav, {0, 0, 0}, 0.0, 3.0);
  EXPECT_NEAR(t.cmds.back().speed, 3.0 * p.a_accel, 1e-9);
  for (size_t k = 1; k < t.cmds.size(); ++k) {
    EXPECT_LE(t.cmds[k].speed - t.cmds[k - 1].speed, p.a_accel * 0.01 * (1 + 1e-9));
  }
}

// Isolated noisy cells (r = 0.6, one in every 3 x 3 block: 11% of the cells, never two in a
// wheel's patch) do not slow the rover: with footprint_quantile 0.25 a wheel patch of n >= 4
// cells ignores one. A real rock under a wheel does.
TEST(SpeedControlTest, RobustFootprint) {
  ControllerParams p;
  p.block_horizon = 2.0;  // the far-blocked rule this test is about (not the default)
  p.recovery_attempts = 0;  // it stays where it stopped (recovery has its own tests)
  const Raster smooth = Uniform(-5, -6, 45, 6, 0.01);
  Raster noisy = smooth;
  int noisy_cells = 0;
  for (int64_t j = noisy.box.j_min; j < noisy.box.j_max; ++j) {
    for (int64_t i = noisy.box.i_min; i < noisy.box.i_max; ++i) {
      if (((i % 3) + 3) % 3 == 1 && ((j % 3) + 3) % 3 == 2) {
        noisy.at({i, j}) = 0.6f;
        ++noisy_cells;
      }
    }
  }
  EXPECT_NEAR(noisy_cells / static_cast<double>(noisy.values.size()), 1.0 / 9, 0.01);
  auto run = [&](const Raster& rough, const ControllerParams& params) {
    Navigator nav(params, RoverFootprint(), {{40, 0}}, 1.0);
    nav.SetSpeedMap(SpeedMapFromRoughness(smooth, params));
    EXPECT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
    nav.SetSpeedMap(SpeedMapFromRoughness(rough, params));
    return Drive(nav, {0, 0, 0}, 0.0, 20.0, 0.01, 0.0);
  };
  const Trace clean = run(smooth, p);
  const Trace with_noise = run(noisy, p);
  ASSERT_EQ(clean.cmds.size(), with_noise.cmds.size());
  for (size_t k = 0; k < clean.cmds.size(); ++k) {
    ASSERT_EQ(with_noise.cmds[k].speed, clean.cmds[k].speed) << k;
  }
  EXPECT_NEAR(clean.cmds[1000].speed, SpeedFromRoughness(0.01, p), 1e-6);
  // The minimum statistic (quantile 0) stops for every noisy cell: v(0.6) at most.
  ControllerParams strict = p;
  strict.footprint_quantile = 0;
  const Trace slowed = run(noisy, strict);
  for (size_t k = 400; k < slowed.cmds.size(); ++k) {
    ASSERT_LE(slowed.cmds[k].speed, SpeedFromRoughness(0.6, p) + 1e-9);
  }

  // A 3 x 3 rock under the left wheels' track at x = 20: r = 0.85 (drivable) slows the rover to
  // v(0.85) over it; r = 1 (blocked) stops it before its outline touches the rock.
  Raster rock = smooth;
  Fill(rock, 20.0, 0.4, 20.6, 1.0, 0.85);
  const Trace slow = run(rock, p);
  double over = 10;
  for (size_t k = 0; k < slow.cmds.size(); ++k) {
    if (std::abs(slow.poses[k].x + 0.6 - 20.3) < 0.1) over = std::min(over, slow.cmds[k].speed);
  }
  EXPECT_LE(over, SpeedFromRoughness(0.85, p) + 1e-9);
  EXPECT_GT(slow.poses.back().x, 25.0);  // and drives on
  Fill(rock, 20.0, 0.4, 20.6, 1.0, 1.0);
  const Trace stopped = run(rock, p);
  EXPECT_EQ(stopped.cmds.back().speed, 0.0);
  EXPECT_LT(stopped.poses.back().x + RoverFootprint().half_length, 20.0);
}

// ---- Planner ---------------------------------------------------------------------------------

struct WallCase {
  double gap_lo, gap_hi;  // m, the gap in y (empty: closed)
};

// A wall across x = 10 .. 10.6 with a gap, inside a closed fence (cells outside the map are
// unknown, and the planner would otherwise go round the wall's ends).
Raster WallMap(const WallCase& w) {
  Raster map = Uniform(-5, -10, 25, 10, 3.0);
  Fill(map, 10.0, -10, 10.6, w.gap_lo, 0.0);
  Fill(map, 10.0, w.gap_hi, 10.6, 10, 0.0);
  map.values.row(0).setZero();
  map.values.row(map.rows() - 1).setZero();
  map.values.col(0).setZero();
  map.values.col(map.cols() - 1).setZero();
  return map;
}

TEST(PlannerTest, ThroughTheGapInARockWall) {
  ControllerParams p;
  p.block_horizon = 1000;  // every blocked cell is impassable
  const Raster map = WallMap({2.0, 5.0});
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(map);
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  const std::vector<Eigen::Vector2d> path = nav.path();
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), Eigen::Vector2d(0, 0));
  EXPECT_EQ(path.back(), Eigen::Vector2d(20, 0));
  const double inflate = RoverFootprint().half_width + p.clearance;
  int crossings = 0;
  const std::vector<Eigen::Vector2d> dense = Densify(path);
  for (size_t k = 0; k < dense.size(); ++k) {
    ASSERT_FALSE(NearBlocked(map, dense[k], inflate)) << dense[k].transpose();
    if (k > 0 && dense[k - 1].x() < 10.3 && dense[k].x() >= 10.3) {
      ++crossings;
      EXPECT_GT(dense[k].y(), 2.0 + inflate - kCs);
      EXPECT_LT(dense[k].y(), 5.0 - inflate + kCs);
    }
  }
  EXPECT_EQ(crossings, 1);
  // Smoothed: a handful of straight segments, not a staircase of cells.
  EXPECT_LE(path.size(), 8u);
  EXPECT_EQ(nav.stats().plans, 1);
  EXPECT_GT(nav.stats().nodes_expanded, 100);

  // The follower drives through the gap without touching the wall.
  Navigator drive(p, RoverFootprint(), {{20, 0}}, 1.0);
  drive.SetSpeedMap(map);
  drive.MarkDrivenDisc({0, 0}, 3.5);
  const Trace t = Drive(drive, {0, 0, 0}, 0.0, 60.0);
  EXPECT_TRUE(drive.goal_reached());
  for (const Pose2& q : t.poses) {
    // The outline's corners and edges stay off the wall's cells.
    for (double u : {-1.1, -0.55, 0.0, 0.55, 1.1}) {
      for (double v : {-0.85, 0.0, 0.85}) {
        const Eigen::Vector2d c(q.x + u * std::cos(q.yaw) - v * std::sin(q.yaw),
                                q.y + u * std::sin(q.yaw) + v * std::cos(q.yaw));
        const CellIndex cell = CellOf(c.x(), c.y(), kCs);
        if (map.box.Contains(cell)) {
          ASSERT_GT(map.at(cell), 0.0f) << q.x << " " << q.y;
        }
      }
    }
  }
}

TEST(PlannerTest, NoPathThroughANarrowGapOrAClosedWall) {
  ControllerParams p;
  p.block_horizon = 1000;
  for (const WallCase& w : {WallCase{2.0, 3.6}, WallCase{10.0, 10.0}}) {
    Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
    nav.SetSpeedMap(WallMap(w));
    EXPECT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kNoPath) << w.gap_lo << " " << w.gap_hi;
    EXPECT_TRUE(nav.path().empty());
    // With no path the rover brakes to a stop at a_brake.
    NavCommand c = nav.Control({0, 0, 0}, 2.0, 0.1);
    EXPECT_NEAR(c.speed, 2.0 - 0.1 * p.a_brake, 1e-12);
    EXPECT_EQ(c.speed_limit, 0.0);
  }
  // A gap just wide enough (2 * (0.85 + 0.2) plus two cells) is open.
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(WallMap({2.0, 4.6}));
  EXPECT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
}

// [resolved] far blocked cells count as unknown: the closed wall 10 m away does not stop the
// planner at the start (default block_horizon: the path crosses it, at unknown cost); within
// the stopping distance plus block_horizon of the rover the wall is impassable, and the path
// goes round the part of it that is that close.
TEST(PlannerTest, FarBlockedCellsCountAsUnknown) {
  ControllerParams p;
  p.block_horizon = 2.0;  // the far-blocked rule this test is about (not the default)
  auto crossing = [](const std::vector<Eigen::Vector2d>& path) {
    const std::vector<Eigen::Vector2d> dense = Densify(path);
    for (size_t k = 1; k < dense.size(); ++k) {
      if (dense[k - 1].x() < 10.3 && dense[k].x() >= 10.3) return dense[k].y();
    }
    return kNaN;
  };
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(WallMap({10.0, 10.0}));
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_LT(std::abs(crossing(nav.path())), 0.3);  // straight through, 10 m away
  ASSERT_EQ(nav.Replan({6.0, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_LT(std::abs(crossing(nav.path())), 0.3);  // 4 m > 1 + 2 m away: still
  // 2.5 m away at rest: the wall's cells within 3 m of the rover (centres x = 10.1, |y| <= 1.5)
  // are impassable, and inflated by 1.05 m (less a cell: the path is checked by cells).
  ASSERT_EQ(nav.Replan({7.5, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_GT(std::abs(crossing(nav.path())), 1.5 + 1.05 - kCs);
  // 6 m away at 3 m/s: 4.5 + 1 + 2 = 7.5 m, |y| <= sqrt(7.5^2 - 6.1^2) = 4.36.
  ASSERT_EQ(nav.Replan({4.0, 0, 0}, 3.0), PlanStatus::kOk);
  EXPECT_GT(std::abs(crossing(nav.path())), 4.36 + 1.05 - kCs);
  // With every blocked cell impassable: no path.
  p.block_horizon = 1e4;
  Navigator all(p, RoverFootprint(), {{20, 0}}, 1.0);
  all.SetSpeedMap(WallMap({10.0, 10.0}));
  EXPECT_EQ(all.Replan({0, 0, 0}, 0), PlanStatus::kNoPath);
}

TEST(PlannerTest, AvoidsUnknownWhenTheDetourIsShort) {
  ControllerParams p;
  Raster map = Uniform(-5, -10, 25, 10, 3.0);
  Fill(map, 8.0, -1.5, 12.0, 1.5, kNaN);
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(map);
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  for (const Eigen::Vector2d& q : Densify(nav.path())) {
    const CellIndex c = CellOf(q.x(), q.y(), kCs);
    ASSERT_FALSE(std::isnan(map.at(c))) << q.transpose();
  }
  // An unknown band across the whole map cannot be avoided: the path crosses it.
  Fill(map, 8.0, -10, 12.0, 10, kNaN);
  nav.SetSpeedMap(map);
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_LT(DistanceToPolyline({10, 0}, nav.path()), 0.5);
}

// Unknown cells beside the way, close to the rover: the face of a rock the LiDAR never sees
// (its shadow, the blind circle under the mast). The speed rule treats unknown ground within the
// stopping distance as blocked for every wheel, so a path whose wheels would touch such a cell
// holds the rover at rest for ever, however often it replans. The planner keeps the path's
// wheels off the unknown cells they could reach within the stopping distance: the rover drives
// round the strip instead of waiting in front of it.
TEST(PlannerTest, KeepsTheWheelsOffUnknownGroundTheyCouldReachBeforeStopping) {
  ControllerParams p;
  p.recovery_attempts = 0;  // a held rover would stay held
  Raster map = Uniform(-5, -10, 25, 10, 3.0);
  Fill(map, 0.0, 0.6, 3.0, 0.8, kNaN);  // one row of unknown cells, 0.6 m left of the line
  Navigator nav(p, RoverFootprint(), {{10, 0}}, 1.0);
  nav.SetSpeedMap(map);
  const Pose2 start{-1.0, 0.0, 0.0};
  nav.MarkDriven(start);
  ASSERT_EQ(nav.Replan(start, 0.0), PlanStatus::kOk);
  // Along the start of the path no wheel patch touches the strip (unknown counts as 0 here).
  const std::vector<Eigen::Vector2d> dense = Densify(nav.path());
  for (size_t k = 0; k + 1 < dense.size(); ++k) {
    if ((dense[k] - Eigen::Vector2d(start.x, start.y)).norm() > 2.0) break;
    const Eigen::Vector2d d = dense[k + 1] - dense[k];
    const Pose2 q{dense[k].x(), dense[k].y(), std::atan2(d.y(), d.x())};
    EXPECT_GT(nav.FootprintSpeed(q, 0.0), 0.0) << q.x << " " << q.y;
  }
  // And it drives to the goal: without the rule it stood in front of the strip.
  const Trace t = Drive(nav, start, 0.0, 30.0);
  EXPECT_TRUE(nav.goal_reached());
  EXPECT_LT(t.poses.size() * 0.01, 15.0);
}

TEST(PlannerTest, GoalInsideARockEndsWithinTheGoalRadius) {
  ControllerParams p;
  p.block_horizon = 1000;
  Raster map = Uniform(-5, -10, 25, 10, 3.0);
  Fill(map, 14.8, -0.2, 15.2, 0.2, 0.0);  // 2 x 2 cells, inflated to about 1.25 m
  Navigator nav(p, RoverFootprint(), {{15, 0}}, 1.5);
  nav.SetSpeedMap(map);
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_LE((nav.path().back() - Eigen::Vector2d(15, 0)).norm(), 1.5);
  EXPECT_FALSE(NearBlocked(map, nav.path().back(), RoverFootprint().half_width + p.clearance));
  // A goal radius too small to leave the inflated rock: no path.
  Navigator tight(p, RoverFootprint(), {{15, 0}}, 0.5);
  tight.SetSpeedMap(map);
  EXPECT_EQ(tight.Replan({0, 0, 0}, 0), PlanStatus::kNoPath);
}

TEST(PlannerTest, FarGoalBeyondTheGrid) {
  ControllerParams p;
  Navigator nav(p, RoverFootprint(), {{5000, 5000}}, 1.0);
  nav.SetSpeedMap(Uniform(-5, -5, 5, 5, 3.0));
  ASSERT_EQ(nav.Replan({0, 0, 0}, 0), PlanStatus::kOk);
  EXPECT_EQ(nav.path().back(), Eigen::Vector2d(5000, 5000));
  EXPECT_LT(DistanceToPolyline({2, 2}, nav.path()), 0.5);  // about straight there
}

// A rover that stands within the inflation of a rock (0.5 m from it) may leave the inflated
// zone; it may not cross the rock.
TEST(PlannerTest, EscapesFromAnInflatedStart) {
  ControllerParams p;
  p.block_horizon = 1000;
  Raster map = Uniform(-5, -10, 25, 10, 3.0);
  Fill(map, 4.0, -2.0, 6.0, 0.0, 0.0);  // a rock south of the rover's line
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(map);
  ASSERT_EQ(nav.Replan({5.0, 0.5, 0}, 0), PlanStatus::kOk);
  const std::vector<Eigen::Vector2d> dense = Densify(nav.path());
  for (const Eigen::Vector2d& q : dense) {
    const CellIndex c = CellOf(q.x(), q.y(), kCs);
    ASSERT_GT(map.at(c), 0.0f) << q.transpose();
  }
  // Once 1.05 m from the rock's squares (within the escape radius) the path stays out.
  bool out = false;
  for (const Eigen::Vector2d& q : dense) {
    const bool near = NearBlocked(map, q, RoverFootprint().half_width + p.clearance);
    if (out) {
      EXPECT_FALSE(near) << q.transpose();
    }
    out = out || !near;
  }
  EXPECT_TRUE(out);
}

// Driven cells are known and drivable at v_max unless the map knows them.
TEST(PlannerTest, DrivenCellsAreKnownUnlessTheMapSaysOtherwise) {
  ControllerParams p;
  Raster map = Uniform(0, 0, 2, 2, 1.0);
  map.at({0, 0}) = 0.0f;
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.MarkDriven({0, 0, 0});  // before any map: kept and applied at the map's cell size
  nav.SetSpeedMap(map);
  EXPECT_EQ(nav.CellSpeed({0, 0}), 0.0);            // the map knows it
  EXPECT_EQ(nav.CellSpeed({1, 1}), 1.0);            // the map knows it
  EXPECT_EQ(nav.CellSpeed({-1, -1}), p.v_max);      // under the outline, unknown to the map
  EXPECT_EQ(nav.CellSpeed({-5, -4}), p.v_max);      // (-1.0, -0.8): the outline's corner cell
  EXPECT_TRUE(std::isnan(nav.CellSpeed({-7, 0})));  // x = -1.4: beyond the outline
  EXPECT_TRUE(std::isnan(nav.CellSpeed({0, -6})));  // y = -1.1: beyond it
  nav.MarkDrivenDisc({10, 10}, 1.0);
  EXPECT_EQ(nav.CellSpeed({50, 50}), p.v_max);       // (10.1, 10.1)
  EXPECT_EQ(nav.CellSpeed({54, 50}), p.v_max);       // (10.9, 10.1): 0.906 m away
  EXPECT_TRUE(std::isnan(nav.CellSpeed({55, 50})));  // (11.1, 10.1): 1.1 m away
}

TEST(PlannerTest, Deterministic) {
  ControllerParams p;
  Raster map = Uniform(-5, -10, 25, 10, 0.1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index k = 0; k < map.values.size(); ++k) {
    const double r = u(rng);
    map.values.data()[k] = static_cast<float>(r < 0.01 ? 1.0 : r < 0.3 ? 0.5 : 0.1);
  }
  const Raster speed = SpeedMapFromRoughness(map, p);
  std::vector<std::vector<Eigen::Vector2d>> paths;
  for (int run = 0; run < 2; ++run) {
    Navigator nav(p, RoverFootprint(), {{20, 3}}, 1.0);
    nav.SetSpeedMap(speed);
    ASSERT_EQ(nav.Replan({0, -2, 0.3}, 1.0), PlanStatus::kOk);
    paths.push_back(nav.path());
  }
  ASSERT_EQ(paths[0].size(), paths[1].size());
  for (size_t k = 0; k < paths[0].size(); ++k) {
    EXPECT_EQ(paths[0][k].x(), paths[1][k].x());
    EXPECT_EQ(paths[0][k].y(), paths[1][k].y());
  }
}

// ---- The planner against its reference -----------------------------------------------------

// A random speed map over [x0, x0 + w) x [y0, y0 + h): known speeds between v_min and v_max,
// noisy lone blocked cells, blocked rocks (discs), unknown patches and slow rough patches.
Raster RandomSpeedMap(std::mt19937& rng, double x0, double y0, double w, double h,
                      const ControllerParams& p) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Raster map = Uniform(x0, y0, x0 + w, y0 + h, p.v_max);
  for (Eigen::Index k = 0; k < map.values.size(); ++k) {
    const double r = u(rng);
    map.values.data()[k] = static_cast<float>(r < 0.02   ? 0.0
                                              : r < 0.05 ? kNaN
                                                         : p.v_min + (p.v_max - p.v_min) * u(rng));
  }
  auto blob = [&](double value, double r_max) {
    const double cx = x0 + w * u(rng), cy = y0 + h * u(rng), r = r_max * u(rng);
    for (int64_t j = map.box.j_min; j < map.box.j_max; ++j) {
      for (int64_t i = map.box.i_min; i < map.box.i_max; ++i) {
        if (std::hypot(CellCenter(i, kCs) - cx, CellCenter(j, kCs) - cy) <= r) {
          map.at({i, j}) = static_cast<float>(value);
        }
      }
    }
  };
  for (int k = 0; k < 8; ++k) blob(0.0, 1.5);     // rocks
  for (int k = 0; k < 4; ++k) blob(kNaN, 4.0);    // unseen ground
  for (int k = 0; k < 3; ++k) blob(p.v_min, 3.0);  // rough patches
  return map;
}

// Replans with the planner and the reference planner and expects the same plan: status, cell
// path, A*'s time at every cell, nodes expanded, and the smoothed path, all exactly.
void ExpectSamePlan(Navigator& fast, Navigator& ref, const Pose2& pose, double speed,
                    const std::string& what) {
  SCOPED_TRACE(what);
  const int64_t fast_nodes = fast.stats().nodes_expanded, ref_nodes = ref.stats().nodes_expanded;
  const PlanStatus a = fast.Replan(pose, speed), b = ref.Replan(pose, speed);
  ASSERT_EQ(a, b);
  EXPECT_EQ(fast.stats().nodes_expanded - fast_nodes, ref.stats().nodes_expanded - ref_nodes);
  ASSERT_EQ(fast.plan_cells().size(), ref.plan_cells().size());
  for (size_t k = 0; k < fast.plan_cells().size(); ++k) {
    ASSERT_EQ(fast.plan_cells()[k].i, ref.plan_cells()[k].i) << k;
    ASSERT_EQ(fast.plan_cells()[k].j, ref.plan_cells()[k].j) << k;
    ASSERT_EQ(fast.plan_times()[k], ref.plan_times()[k]) << k;  // bit for bit
  }
  ASSERT_EQ(fast.path().size(), ref.path().size());
  for (size_t k = 0; k < fast.path().size(); ++k) {
    ASSERT_EQ(fast.path()[k].x(), ref.path()[k].x()) << k;
    ASSERT_EQ(fast.path()[k].y(), ref.path()[k].y()) << k;
  }
  if (a == PlanStatus::kOk) {
    EXPECT_FALSE(fast.plan_cells().empty());
    EXPECT_EQ(fast.plan_times().front(), 0.0);
    EXPECT_EQ(fast.path().front(), Eigen::Vector2d(pose.x, pose.y));
  } else {
    EXPECT_TRUE(fast.plan_cells().empty());
  }
}

// Both with the distance heuristic and with the unknown-aware one (the loop's), which the
// reference computes from the finished cost grid.
class PlannerReferenceTest : public ::testing::TestWithParam<bool> {};

TEST_P(PlannerReferenceTest, SameAsTheReferenceOnRandomMaps) {
  const bool aware = GetParam();
  std::mt19937 rng(20240917);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::mt19937 field_rng(31);
  int ok = 0, no_path = 0, walled_ok = 0;
  for (int trial = 0; trial < 50; ++trial) {
    ControllerParams p;
    // Every rule of the grid: far blocked cells as unknown (short horizons), every blocked cell
    // an obstacle (0 neighbours), the unknown rule at speed.
    p.block_horizon = trial % 3 == 0 ? 2.0 + 6.0 * u(rng) : 1e4;
    p.min_blocked_neighbours = trial % 4 == 1 ? 0 : 1;
    const Raster map = RandomSpeedMap(rng, -10, -8, 30, 16, p);
    // Every fourth trial a field (its edge a wall) inside the map or across its side, its
    // edges off the cell lines, with the start and the goal on it.
    // (The field is drawn from its own generator: the other trials are those of the test as
    // it was before fields, draw for draw.)
    const bool walled = trial % 4 == 2;
    const Eigen::AlignedBox2d field(Eigen::Vector2d(-10 + 6 * u(field_rng), -8 + 5 * u(field_rng)),
                                    Eigen::Vector2d(12 + 12 * u(field_rng), 3 + 5 * u(field_rng)));
    auto draw = [&]() -> Eigen::Vector2d {
      if (!walled) return {-8 + 26 * u(rng), -7 + 14 * u(rng)};
      return field.min() + (field.max() - field.min()).cwiseProduct(
                               Eigen::Vector2d(u(rng), u(rng)));
    };
    // Goals inside the map, in a rock (the goal-radius targets) or beyond the grid.
    Eigen::Vector2d goal = draw();
    if (trial % 10 == 7) goal = {5000, 300};
    if (trial % 10 == 3) goal = {60, 30};  // in the grid, far out in unknown ground
    const double radius = 0.5 + 1.5 * u(rng);
    Navigator fast(p, RoverFootprint(), {goal}, radius);
    Navigator ref(p, RoverFootprint(), {goal}, radius);
    ref.set_reference_planner(true);
    fast.set_unknown_aware_heuristic(aware);
    ref.set_unknown_aware_heuristic(aware);
    const Eigen::Vector2d start_xy = draw();
    const Pose2 start{start_xy.x(), start_xy.y(), 6.3 * u(rng)};
    for (Navigator* nav : {&fast, &ref}) {
      if (walled) nav->SetField(field);
      nav->MarkDrivenDisc({start.x, start.y}, 2.0);
      nav->SetSpeedMap(map);
    }
    ExpectSamePlan(fast, ref, start, 3.0 * u(rng), "trial " + std::to_string(trial));
    (fast.last_plan_status() == PlanStatus::kOk ? ok : no_path) += 1;
    if (walled && fast.last_plan_status() == PlanStatus::kOk) ++walled_ok;
  }
  // Both outcomes were exercised, with a field and without.
  EXPECT_GE(ok, 20);
  EXPECT_GE(no_path, 1);
  EXPECT_GE(walled_ok, 5);
}

// One planner replanning as the map changes under it and the rover moves (the grids it keeps
// between calls must not carry anything over), including a map that grows and a goal beyond
// the grid.
TEST_P(PlannerReferenceTest, SameAsTheReferenceAfterMapChangesBetweenCalls) {
  const bool aware = GetParam();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ControllerParams p;
  // The second waypoint lies beyond the largest grid: reached from the grid's edge.
  const std::vector<Eigen::Vector2d> waypoints = {{18, 4}, {5000, -20}};
  Navigator fast(p, RoverFootprint(), waypoints, 1.0);
  Navigator ref(p, RoverFootprint(), waypoints, 1.0);
  ref.set_reference_planner(true);
  fast.set_unknown_aware_heuristic(aware);
  ref.set_unknown_aware_heuristic(aware);
  Raster map = RandomSpeedMap(rng, -10, -8, 30, 16, p);
  Pose2 pose{-8, 0, 0};
  for (Navigator* nav : {&fast, &ref}) nav->MarkDrivenDisc({pose.x, pose.y}, 3.0);
  ExpectSamePlan(fast, ref, pose, 0.0, "no map yet");
  for (int call = 0; call < 30; ++call) {
    // Change a few patches: cells seen, rocks found or lost, speeds revised.
    for (int patch = 0; patch < 3; ++patch) {
      const double x = -10 + 30 * u(rng), y = -8 + 16 * u(rng), r = 2.0 * u(rng);
      const double value = u(rng) < 0.3 ? 0.0 : u(rng) < 0.3 ? kNaN : 0.2 + 2.8 * u(rng);
      for (int64_t j = map.box.j_min; j < map.box.j_max; ++j) {
        for (int64_t i = map.box.i_min; i < map.box.i_max; ++i) {
          if (std::hypot(CellCenter(i, kCs) - x, CellCenter(j, kCs) - y) <= r) {
            map.at({i, j}) = static_cast<float>(value);
          }
        }
      }
    }
    if (call == 12) {
      // The map grows: a larger box (the grids are resized).
      Raster grown = RandomSpeedMap(rng, -14, -12, 40, 24, p);
      for (int64_t j = map.box.j_min; j < map.box.j_max; ++j) {
        for (int64_t i = map.box.i_min; i < map.box.i_max; ++i) grown.at({i, j}) = map.at({i, j});
      }
      map = grown;
    }
    if (call == 20) {
      // The first waypoint reached: on to the one beyond the grid.
      pose = {17.5, 4, 0.2};
    } else {
      // Drive a little along the current path, or jitter where there is none.
      const std::vector<Eigen::Vector2d>& path = fast.path();
      if (path.size() >= 2) {
        const Eigen::Vector2d step = (path[1] - path[0]).normalized() * std::min(
            1.0, (path[1] - path[0]).norm());
        pose = {pose.x + step.x(), pose.y + step.y(), std::atan2(step.y(), step.x())};
      } else {
        pose = {pose.x + 0.3 * (u(rng) - 0.5), pose.y + 0.3 * (u(rng) - 0.5), pose.yaw};
      }
    }
    for (Navigator* nav : {&fast, &ref}) {
      nav->MarkDriven(pose);
      nav->SetSpeedMap(map);
    }
    ExpectSamePlan(fast, ref, pose, 3.0 * u(rng), "call " + std::to_string(call));
    ASSERT_EQ(fast.current_waypoint(), ref.current_waypoint());
  }
  EXPECT_EQ(fast.current_waypoint(), 1);  // both kinds of goal were planned to
}

INSTANTIATE_TEST_SUITE_P(Heuristic, PlannerReferenceTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& heuristic) {
                           return heuristic.param ? "UnknownAware" : "Distance";
                         });

// The unknown-aware heuristic keeps every plan's time (it is a consistent lower bound: A* stays
// exact) while expanding fewer cells; its cells may differ from the reference's where paths of
// equal time tie.
TEST(PlannerTest, UnknownAwareHeuristicKeepsTheTimeOfTheReference) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int64_t aware_nodes = 0, ref_nodes = 0;
  int ok = 0;
  for (int trial = 0; trial < 40; ++trial) {
    ControllerParams p;
    p.block_horizon = trial % 3 == 0 ? 2.0 + 6.0 * u(rng) : 1e4;
    p.unknown_speed = trial % 5 == 2 ? 0.5 : 0.2;
    const Raster map = RandomSpeedMap(rng, -10, -8, 30, 16, p);
    Eigen::Vector2d goal(-8 + 26 * u(rng), -7 + 14 * u(rng));
    if (trial % 10 == 7) goal = {5000, 300};
    if (trial % 10 == 3) goal = {60, 30};  // in the grid, far out in unknown ground
    Navigator aware(p, RoverFootprint(), {goal}, 1.0);
    Navigator ref(p, RoverFootprint(), {goal}, 1.0);
    aware.set_unknown_aware_heuristic(true);
    ref.set_reference_planner(true);
    const Pose2 start{-8 + 26 * u(rng), -7 + 14 * u(rng), 0.0};
    for (Navigator* nav : {&aware, &ref}) {
      nav->MarkDrivenDisc({start.x, start.y}, 2.0);
      nav->SetSpeedMap(map);
    }
    const double speed = 3.0 * u(rng);
    const PlanStatus a = aware.Replan(start, speed), b = ref.Replan(start, speed);
    ASSERT_EQ(a, b) << trial;
    if (a != PlanStatus::kOk) continue;
    ++ok;
    const double t_ref = ref.plan_times().back(), t_aware = aware.plan_times().back();
    EXPECT_NEAR(t_aware, t_ref, 1e-9 * t_ref) << trial;
    // A path of 8-connected cells from the rover's cell.
    const std::vector<CellIndex>& cells = aware.plan_cells();
    EXPECT_EQ(cells.front().i, CellOf(start.x, start.y, kCs).i);
    EXPECT_EQ(cells.front().j, CellOf(start.x, start.y, kCs).j);
    for (size_t k = 1; k < cells.size(); ++k) {
      ASSERT_LE(std::max(std::abs(cells[k].i - cells[k - 1].i), std::abs(cells[k].j - cells[k - 1].j)),
                1);
      ASSERT_GT(aware.plan_times()[k], aware.plan_times()[k - 1]);
    }
    aware_nodes += aware.stats().nodes_expanded;
    ref_nodes += ref.stats().nodes_expanded;
  }
  EXPECT_GE(ok, 20);
  EXPECT_LT(aware_nodes, ref_nodes / 2);  // what it is for
}

// ---- Path following --------------------------------------------------------------------------

TEST(PathFollowerTest, FollowsAnLShapedPath) {
  ControllerParams p;
  const std::vector<Eigen::Vector2d> l = {{0, 0}, {10, 0}, {10, 10}};
  Navigator nav(p, RoverFootprint(), {l[1], l[2]}, 0.6);
  nav.SetBlind(true);  // the path is the L itself
  const Trace t = Drive(nav, {0, 0, 0}, 0.0, 60.0);
  EXPECT_TRUE(nav.goal_reached());
  EXPECT_EQ(nav.last_plan_status(), PlanStatus::kGoalReached);
  EXPECT_EQ(nav.current_waypoint(), 1);
  double worst = 0, top = 0;
  bool arrived = false;  // the run ends at the goal; the rover brakes past it
  for (size_t k = 0; k < t.poses.size(); ++k) {
    const Eigen::Vector2d at(t.poses[k].x, t.poses[k].y);
    arrived = arrived || (at - l[2]).norm() <= 0.6;
    if (!arrived) worst = std::max(worst, DistanceToPolyline(at, l));
    EXPECT_LE(std::abs(t.cmds[k].curvature), RoverFootprint().max_curvature);
    // Turning limits the speed: v^2 |curvature| <= max_lateral_accel.
    EXPECT_LE(t.cmds[k].speed_limit * t.cmds[k].speed_limit * std::abs(t.cmds[k].curvature),
              p.max_lateral_accel * (1 + 1e-9));
    top = std::max(top, t.cmds[k].speed);
  }
  EXPECT_TRUE(arrived);
  EXPECT_LT(worst, 0.6);
  EXPECT_GT(top, 2.9);  // blind: v_max on the straights

  // A rover that turns less tightly: the curvature is clamped (and reaches the clamp).
  RoverFootprint wide;
  wide.max_curvature = 0.3;
  Navigator clamped(p, wide, {l[1], l[2]}, 0.6);
  clamped.SetBlind(true);
  const Trace c = Drive(clamped, {0, 0, 0}, 0.0, 60.0);
  double most = 0;
  for (const NavCommand& cmd : c.cmds) {
    EXPECT_LE(std::abs(cmd.curvature), 0.3);
    most = std::max(most, std::abs(cmd.curvature));
  }
  EXPECT_EQ(most, 0.3);
}

// A goal behind the rover: it turns as tightly as it can toward the side the goal is on (not
// the nearly straight arc 2 y / d^2 would give) and gets there.
TEST(PathFollowerTest, TurnsAroundForAGoalBehind) {
  ControllerParams p;
  for (double side : {1.0, -1.0}) {
    Navigator nav(p, RoverFootprint(), {{-10, 0.3 * side}}, 0.5);
    nav.SetBlind(true);
    nav.Replan({0, 0, 0}, 0);
    EXPECT_EQ(nav.Control({0, 0, 0}, 0, 0.01).curvature, side * RoverFootprint().max_curvature);
    const Trace t = Drive(nav, {0, 0, 0}, 0.0, 30.0);
    EXPECT_TRUE(nav.goal_reached()) << side;
  }
}

TEST(PathFollowerTest, MapDrivenRunReachesEveryWaypoint) {
  ControllerParams p;
  Raster map = Uniform(-5, -10, 25, 15, 3.0);
  Fill(map, 5.0, -1.0, 6.0, 1.0, 0.0);  // a rock on the first leg
  Navigator nav(p, RoverFootprint(), {{12, 0}, {12, 10}}, 1.0);
  nav.SetSpeedMap(map);
  nav.MarkDrivenDisc({0, 0}, 3.5);
  const Trace t = Drive(nav, {0, 0, 0}, 0.0, 60.0);
  EXPECT_TRUE(nav.goal_reached());
  EXPECT_EQ(nav.current_waypoint(), 1);
  for (const Pose2& q : t.poses) {
    EXPECT_FALSE(NearBlocked(map, {q.x, q.y}, RoverFootprint().half_width)) << q.x << " " << q.y;
  }
}

// ---- Recovery --------------------------------------------------------------------------------

// Oracle: does the rover's outline (RoverFootprint's half extents) at q overlap a blocked cell
// of `speed`? Samples the rectangle every 2 cm.
bool OutlineOnBlocked(const Raster& speed, const Pose2& q) {
  const RoverFootprint f;
  const double c = std::cos(q.yaw), s = std::sin(q.yaw);
  for (double u = -f.half_length; u <= f.half_length + 1e-9; u += 0.02) {
    for (double v = -f.half_width; v <= f.half_width + 1e-9; v += 0.02) {
      const CellIndex cell = CellOf(q.x + c * u - s * v, q.y + s * u + c * v, kCs);
      if (speed.box.Contains(cell) && speed.at(cell) <= 0) return true;
    }
  }
  return false;
}

// Drives the unicycle of Drive from rest, replanning at 2 Hz, with `hook` before every step.
Trace DriveWithHook(Navigator& nav, Pose2 pose, double seconds,
                    const std::function<void(const Pose2&)>& hook) {
  return Drive(nav, pose, 0.0, seconds, 0.01, 0.5, {}, hook);
}

// A U of rocks open toward the rover, whose bottom the map shows only once the rover is inside
// (a map that saw the far rocks late). Stopped facing the bottom, with the arms on both sides,
// the rover has no forward way out; it backs up along its track, turns in place toward the new
// path out of the U and goes round.
TEST(RecoveryTest, GetsOutOfADeadEndPocket) {
  Raster before = Uniform(-5, -12, 30, 12, 1.0);
  Fill(before, 8.0, 2.2, 14.0, 2.8, 0.0);    // left arm
  Fill(before, 8.0, -2.8, 14.0, -2.2, 0.0);  // right arm
  Raster after = before;
  Fill(after, 14.0, -2.8, 14.6, 2.8, 0.0);  // the bottom
  auto run = [&](int attempts, Trace* trace) {
    ControllerParams p;
    p.v_max = 1.0;  // slow enough to stop for the bottom once it shows
    p.recovery_attempts = attempts;
    RoverFootprint f;
    f.can_turn_in_place = true;
    Navigator nav(p, f, {{20, 0}}, 1.0);
    nav.SetSpeedMap(before);
    nav.MarkDrivenDisc({0, 0}, 3.5);
    bool revealed = false;
    *trace = DriveWithHook(nav, {0, 0, 0}, 120.0, [&](const Pose2& q) {
      if (!revealed && q.x > 9.5) {
        nav.SetSpeedMap(after);
        revealed = true;
      }
    });
    EXPECT_TRUE(revealed) << "it drove into the U";
    return nav;
  };
  Trace without;
  const Navigator stuck = run(0, &without);
  EXPECT_FALSE(stuck.goal_reached()) << "without recovery it stays in the U";
  EXPECT_EQ(stuck.recoveries(), 0);
  EXPECT_GT(without.poses.back().x, 9.5);

  Trace t;
  const Navigator nav = run(3, &t);
  EXPECT_TRUE(nav.goal_reached());
  ASSERT_GE(nav.recoveries(), 1);
  const RecoveryRecord& first = nav.recovery_log().front();
  EXPECT_EQ(first.reason, RecoveryReason::kHeld);
  EXPECT_GT(first.start.x, 9.0) << "it recovered from inside the U (x from 8 to 14)";
  EXPECT_NEAR(first.reversed_m, ControllerParams().recovery_distance, 0.1);
  // Backed out of the U's mouth (x = 8), it turned in place toward the path round the arm.
  EXPECT_LT(first.start.x - first.reversed_m, 8.0);
  EXPECT_GT(std::abs(first.turned_rad), 15 * std::numbers::pi / 180);
  EXPECT_EQ(first.plan_after, PlanStatus::kOk);
  bool reversed = false, turned = false;
  for (size_t k = 0; k < t.poses.size(); ++k) {
    EXPECT_FALSE(OutlineOnBlocked(after, t.poses[k])) << "step " << k;
    reversed |= t.cmds[k].speed < 0;
    turned |= t.cmds[k].turn_in_place && t.cmds[k].yaw_rate != 0;
    if (t.cmds[k].turn_in_place) {
      ASSERT_EQ(t.cmds[k].speed, 0.0);
    }
  }
  EXPECT_TRUE(reversed);
  EXPECT_TRUE(turned);
}

// With no path (the goal on a walled-in plateau) the rover recovers recovery_attempts times
// and no more; backing up, its outline never leaves the ground it knows (the map starts at
// x = -2, the rover's rear at -1.1).
TEST(RecoveryTest, NeverBacksIntoUnseenGroundAndGivesUpAfterTheAttempts) {
  Raster map = Uniform(-2, -8, 20, 8, 2.0);
  Fill(map, 7.0, -3.0, 13.0, 3.0, 0.0);  // the plateau around the goal
  ControllerParams p;
  RoverFootprint f;
  f.can_turn_in_place = true;
  Navigator nav(p, f, {{10, 0}}, 1.0);
  nav.SetSpeedMap(map);
  const Trace t = DriveWithHook(nav, {0, 0, 0}, 60.0, [](const Pose2&) {});
  EXPECT_EQ(nav.last_plan_status(), PlanStatus::kNoPath);
  EXPECT_EQ(nav.recoveries(), p.recovery_attempts);
  EXPECT_FALSE(nav.recovering());
  for (const RecoveryRecord& r : nav.recovery_log()) EXPECT_EQ(r.reason, RecoveryReason::kNoPath);
  double min_x = 0;
  for (const Pose2& q : t.poses) min_x = std::min(min_x, q.x);
  EXPECT_LT(min_x, -0.2) << "it backed up";
  EXPECT_GE(min_x - f.half_length, -2.0 - 0.05) << "but not into the unknown";
  for (const NavCommand& c : t.cmds) EXPECT_LE(c.speed, 0.0) << "never forward: no path";
}

// Ground the rover has covered is known: it backs up over a cell of its track that the map
// came to call blocked (a small rock it rolled over).
TEST(RecoveryTest, BacksUpOverItsOwnTrackWhateverTheMapSaysOfIt) {
  ControllerParams p;
  p.v_max = 1.0;
  Raster open = Uniform(-5, -8, 30, 8, 1.0);
  Raster later = open;
  Fill(later, 9.6, -8.0, 10.4, 8.0, 0.0);  // a wall across ahead: held
  Fill(later, 3.2, -0.2, 3.6, 0.2, 0.0);   // a "rock" on its own track behind
  Navigator nav(p, RoverFootprint(), {{20, 0}}, 1.0);
  nav.SetSpeedMap(open);
  nav.MarkDrivenDisc({0, 0}, 3.5);
  bool changed = false;
  const Trace t = DriveWithHook(nav, {0, 0, 0}, 40.0, [&](const Pose2& q) {
    if (!changed && q.x > 6.0) {
      nav.SetSpeedMap(later);
      changed = true;
    }
  });
  ASSERT_GE(nav.recoveries(), 1);
  const RecoveryRecord& first = nav.recovery_log().front();
  EXPECT_NEAR(first.reversed_m, p.recovery_distance, 0.1) << "over the rock cells it drove";
  EXPECT_LT(first.start.x - first.reversed_m - RoverFootprint().half_length, 3.2)
      << "its rear passed over the rock cells";
}

// A rover commanded forward that does not move (pushing against something the map does not
// show) is stalled: it recovers, unless it is blind (no map to recover by).
TEST(RecoveryTest, AStalledRoverRecoversButNotABlindOne) {
  const Raster map = Uniform(-5, -8, 20, 8, 2.0);
  for (bool blind : {false, true}) {
    Navigator nav(ControllerParams(), RoverFootprint(), {{10, 0}}, 1.0);
    nav.SetSpeedMap(map);
    nav.SetBlind(blind);
    const Pose2 pose{0, 0, 0};
    bool backed_up = false;
    for (int k = 0; k < 500; ++k) {  // 5 s at rest, whatever it commands
      if (k % 50 == 0) nav.Replan(pose, 0.0);
      nav.MarkDriven(pose);
      backed_up |= nav.Control(pose, 0.0, 0.01).speed < 0;
    }
    if (blind) {
      EXPECT_EQ(nav.recoveries(), 0);
      EXPECT_FALSE(backed_up);
    } else {
      ASSERT_EQ(nav.recoveries(), 1);
      EXPECT_EQ(nav.recovery_log()[0].reason, RecoveryReason::kStalled);
      // recovery_wait (3 s) after the command reached 0.1 m/s (0.2 s at a_accel = 0.5 m/s^2).
      EXPECT_NEAR(nav.recovery_log()[0].start_step, 320, 2);
      EXPECT_TRUE(backed_up);
    }
  }
}

TEST(RecoveryTest, OffByParameter) {
  ControllerParams p;
  p.recovery_attempts = 0;
  Raster map = Uniform(-5, -8, 20, 8, 2.0);
  Fill(map, 7.0, -3.0, 13.0, 3.0, 0.0);
  Navigator off(p, RoverFootprint(), {{10, 0}}, 1.0);
  off.SetSpeedMap(map);
  DriveWithHook(off, {0, 0, 0}, 20.0, [](const Pose2&) {});
  EXPECT_EQ(off.recoveries(), 0);
  EXPECT_THROW(
      {
        ControllerParams bad;
        bad.recovery_wait = 0;
        bad.Validate();
      },
      std::invalid_argument);
}

}  // namespace
}  // namespace rover
