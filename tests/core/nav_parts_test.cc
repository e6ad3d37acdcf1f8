// The navigator's parts on their own (rover/core/nav/): each against an answer worked out by
// hand, without a Navigator around it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "rover/core/grid_shapes.h"
#include "rover/core/nav/controller_params.h"
#include "rover/core/nav/cost_grid.h"
#include "rover/core/nav/path_follower.h"
#include "rover/core/nav/path_planner.h"
#include "rover/core/nav/speed_governor.h"

namespace rover {
namespace {

constexpr double kCs = 0.2;  // m

// A known speed map over [-10, 30) x [-10, 10) m at `speed` m/s.
Raster Field(float speed) {
  Raster r = Raster::Unknown({-50, -50, 150, 50}, kCs);
  r.values.setConstant(speed);
  return r;
}

// Blocks every cell whose centre lies in [x0, x1) x [y0, y1).
void Block(Raster& r, double x0, double y0, double x1, double y1) {
  for (int64_t j = r.box.j_min; j < r.box.j_max; ++j) {
    for (int64_t i = r.box.i_min; i < r.box.i_max; ++i) {
      const double x = CellCenter(i, kCs), y = CellCenter(j, kCs);
      if (x >= x0 && x < x1 && y >= y0 && y < y1) r.at({i, j}) = 0.0f;
    }
  }
}

TEST(GridShapesTest, DiscIsTheCellsWhoseCentresAreWithinTheRadius) {
  // Brute force over a window larger than the disc, at an off-grid centre.
  const double cx = 0.37, cy = -1.13, radius = 0.9;
  std::vector<CellIndex> got;
  ForEachCellInDisc(cx, cy, radius, kCs, [&](CellIndex c) { got.push_back(c); });
  std::vector<CellIndex> want;
  for (int64_t j = -30; j <= 30; ++j) {
    for (int64_t i = -30; i <= 30; ++i) {
      if (std::hypot(CellCenter(i, kCs) - cx, CellCenter(j, kCs) - cy) <= radius) {
        want.push_back({i, j});
      }
    }
  }
  EXPECT_EQ(got, want);
  EXPECT_GT(want.size(), 50u);  // pi 0.9^2 / 0.04 = 64 cells
}

TEST(GridShapesTest, InflationStampIsADiscAroundTheCellsSquare) {
  const double inflate = 0.55;
  const auto stamp = InflationStamp(inflate, kCs);
  for (int dj = -6; dj <= 6; ++dj) {
    for (int di = -6; di <= 6; ++di) {
      // Distance from the centre of cell (di, dj) to the square [-cs/2, cs/2]^2.
      const double ex = std::max(0.0, std::abs(di * kCs) - 0.5 * kCs);
      const double ey = std::max(0.0, std::abs(dj * kCs) - 0.5 * kCs);
      const bool in = std::hypot(ex, ey) < inflate - 1e-12;
      const bool listed = std::find(stamp.begin(), stamp.end(), std::make_pair(di, dj)) !=
                          stamp.end();
      EXPECT_EQ(listed, in) << di << ", " << dj;
    }
  }
}

TEST(CostGridTest, DrivenGroundIsKnownAtVmaxUnlessTheMapKnowsIt) {
  ControllerParams p;
  CostGrid grid(p, RoverFootprint{});
  EXPECT_DOUBLE_EQ(grid.cell_size(), CostGrid::kDefaultCellSize);
  grid.MarkDrivenDisc({0, 0}, 1.0);
  Raster r = Raster::Unknown({-20, -20, 20, 20}, kCs);
  r.at({0, 0}) = 1.5f;  // a known cell inside the disc
  grid.SetSpeedMap(r);
  EXPECT_DOUBLE_EQ(grid.CellSpeed({0, 0}), 1.5);         // the map wins
  EXPECT_DOUBLE_EQ(grid.CellSpeed({2, 2}), p.v_max);     // driven, unknown to the map
  EXPECT_TRUE(std::isnan(grid.CellSpeed({10, 0})));      // neither
  EXPECT_TRUE(std::isnan(grid.MapSpeed({100, 100})));    // outside the map
  // The outline at a pose covers cells out to its half extents (1.1 x 0.85 m).
  grid.MarkDriven({5.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(grid.CellSpeed(CellOf(5.0 + 1.05, 0.8, kCs)), p.v_max);
  EXPECT_TRUE(std::isnan(grid.CellSpeed(CellOf(5.0 + 1.35, 0.0, kCs))));
}

TEST(CostGridTest, ALoneBlockedCellIsNoObstacle) {
  ControllerParams p;  // min_blocked_neighbours = 1
  CostGrid grid(p, RoverFootprint{});
  Raster r = Field(2.0f);
  r.at({10, 10}) = 0.0f;
  grid.SetSpeedMap(r);
  EXPECT_FALSE(grid.IsObstacle({10, 10}));
  r.at({11, 10}) = 0.0f;
  grid.SetSpeedMap(r);
  EXPECT_TRUE(grid.IsObstacle({10, 10}));
  EXPECT_TRUE(grid.IsObstacle({11, 10}));
  EXPECT_FALSE(grid.IsObstacle({12, 10}));  // drivable, next to them
  // Recovery's test: the outline over them is not free; over known drivable cells it is.
  EXPECT_FALSE(grid.KnownAndFree({CellCenter(10, kCs), CellCenter(10, kCs), 0.0}));
  EXPECT_TRUE(grid.KnownAndFree({5.0, 0.0, 0.3}));
}

TEST(CostGridTest, OffTheFieldIsAWall) {
  ControllerParams p;  // min_blocked_neighbours = 1
  const RoverFootprint fp;
  CostGrid grid(p, fp);
  // The map covers more than the field, which is [-10, 30] x [-10, 6] m.
  grid.SetField(Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(30, 6)));
  Raster r = Field(2.0f);
  const CellIndex edge = CellOf(5.0, 5.9, kCs);  // the last row on the field
  r.at(edge) = 0.0f;                             // a lone noisy cell by the edge
  grid.SetSpeedMap(r);
  EXPECT_DOUBLE_EQ(grid.MapSpeed(edge), 0.0);
  EXPECT_DOUBLE_EQ(grid.MapSpeed(CellOf(5.0, 5.7, kCs)), 2.0);  // known, on the field
  EXPECT_DOUBLE_EQ(grid.MapSpeed(CellOf(5.0, 6.1, kCs)), 0.0);  // known to the map, off the field
  EXPECT_DOUBLE_EQ(grid.MapSpeed({1000, 0}), 0.0);              // off the map too
  EXPECT_TRUE(grid.IsObstacle(CellOf(5.0, 6.1, kCs)));
  EXPECT_TRUE(grid.IsObstacle({1000, 0}));
  // The wall is no evidence that a blocked cell beside it is a rock.
  EXPECT_FALSE(grid.IsObstacle(edge));
  // Driven ground off the field stays off it.
  grid.MarkDrivenDisc({5.0, 6.0}, 1.0);
  EXPECT_DOUBLE_EQ(grid.CellSpeed(CellOf(5.0, 6.5, kCs)), 0.0);
  EXPECT_DOUBLE_EQ(grid.CellSpeed(CellOf(5.0, 5.5, kCs)), 2.0);
  // No recovery puts the outline over the edge, not even on the driven start disc.
  EXPECT_TRUE(grid.KnownAndFree({0.0, 6.0 - fp.half_width - 0.25, 0.0}));
  EXPECT_FALSE(grid.KnownAndFree({0.0, 6.0 - fp.half_width + 0.25, 0.0}));
  grid.MarkDrivenDisc({0.0, 6.0}, 3.0);
  EXPECT_TRUE(grid.KnownAndFree({0.0, 6.0 - fp.half_width - 0.25, 0.0}));
  EXPECT_FALSE(grid.KnownAndFree({0.0, 6.0 - fp.half_width + 0.25, 0.0}));
  // FieldCells is OnField's set of cells, for cell sizes and edges the grid does not share.
  for (const double cs : {0.2, 0.15, 0.3, 0.07}) {
    CostGrid g(p, fp);
    const Eigen::AlignedBox2d field(Eigen::Vector2d(-3.05, -2.0), Eigen::Vector2d(4.45, 1.35));
    g.SetField(field);
    g.SetSpeedMap(Raster::Unknown({-5, -5, 5, 5}, cs));
    const CellBox box = g.FieldCells(cs, {});
    for (int64_t j = -100; j <= 100; ++j) {
      for (int64_t i = -100; i <= 100; ++i) {
        ASSERT_EQ(box.Contains({i, j}), g.OnField({i, j})) << cs << ": " << i << ", " << j;
      }
    }
    EXPECT_FALSE(box.empty());
  }
  // Without a field every cell is on it, and FieldCells covers the box asked about.
  CostGrid open(p, fp);
  EXPECT_TRUE(open.OnField({1000000, -1000000}));
  const CellBox around{-3, -4, 5, 6};
  const CellBox all = open.FieldCells(kCs, around);
  EXPECT_TRUE(all.Contains({-3, -4}) && all.Contains({4, 5}));
  EXPECT_THROW(open.SetField(Eigen::AlignedBox2d()), std::invalid_argument);
}

TEST(PathPlannerTest, StraightAcrossAnOpenFieldInTheTimeItTakes) {
  ControllerParams p;
  CostGrid grid(p, RoverFootprint{});
  grid.SetSpeedMap(Field(2.0f));
  PathPlanner planner(p, RoverFootprint{});
  std::vector<Eigen::Vector2d> path;
  const Eigen::Vector2d goal(20.05, 0.05);
  ASSERT_EQ(planner.Plan(grid, {0.05, 0.05, 0.0}, 0.0, goal, 1.0, &path), PlanStatus::kOk);
  ASSERT_EQ(path.size(), 2u);  // one straight shortcut
  EXPECT_NEAR((path.back() - goal).norm(), 0.0, 1e-12);
  // A* along the cell row: 100 cells of 0.2 m at 2 m/s.
  EXPECT_NEAR(planner.times().back(), 20.0 / 2.0, 1e-9);
  EXPECT_EQ(planner.plans(), 1);
  EXPECT_GT(planner.nodes_expanded(), 99);
}

TEST(PathPlannerTest, GoesRoundAWallKeepingItsInflation) {
  ControllerParams p;
  const RoverFootprint fp;
  CostGrid grid(p, fp);
  Raster r = Field(2.0f);
  Block(r, 8.0, -4.0, 8.6, 4.0);  // a wall across the straight way
  grid.SetSpeedMap(r);
  PathPlanner planner(p, fp);
  std::vector<Eigen::Vector2d> path;
  ASSERT_EQ(planner.Plan(grid, {0.05, 0.05, 0.0}, 0.0, {16.05, 0.05}, 1.0, &path),
            PlanStatus::kOk);
  // Every point of the path stays out of the wall grown by the inflation, to within the half
  // diagonal of a cell (the inflation is decided at cell centres).
  const double inflate = fp.half_width + p.clearance;
  const double tolerance = 0.5 * kCs * std::sqrt(2.0) + 1e-9;
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    for (int t = 0; t <= 200; ++t) {
      const Eigen::Vector2d q = path[k] + (path[k + 1] - path[k]) * (t / 200.0);
      const double ex = std::max({0.0, 8.0 - q.x(), q.x() - 8.6});
      const double ey = std::max({0.0, -4.0 - q.y(), q.y() - 4.0});
      nearest = std::min(nearest, std::hypot(ex, ey));
    }
  }
  EXPECT_GE(nearest, inflate - tolerance);
  EXPECT_LE(nearest, inflate + 2 * kCs);  // and it does not go far round
}

// A rock wall across the field from its south edge up to `gap` m short of its north edge at
// y = 10 m: the way to the goal is through the gap or, to a planner that does not know where the
// field ends, round the wall's end off the field (unknown ground, as cheap as any far unknown).
struct GapCase {
  double top = 0;  // m, the wall's north end
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Eigen::Vector2d> path;
};
GapCase PlanPastAWallToTheFieldsEdge(double gap, bool with_field) {
  ControllerParams p;
  const RoverFootprint fp;
  CostGrid grid(p, fp);
  if (with_field) {
    grid.SetField(Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(30, 10)));
  }
  Raster r = Field(2.0f);
  GapCase c;
  c.top = 10.0 - gap;
  Block(r, 8.0, -10.0, 8.6, c.top);
  grid.SetSpeedMap(r);
  PathPlanner planner(p, fp);
  c.status = planner.Plan(grid, {0.05, 0.05, 0.0}, 0.0, {16.05, 0.05}, 1.0, &c.path);
  return c;
}

TEST(PathPlannerTest, KeepsItsInflationFromTheFieldsEdge) {
  ControllerParams p;
  const RoverFootprint fp;
  const double inflate = fp.half_width + p.clearance;  // 1.05 m
  const double tolerance = 0.5 * kCs * std::sqrt(2.0) + 1e-9;
  // A gap wider than twice the inflation: through it, clear of the wall and of the edge.
  const GapCase wide = PlanPastAWallToTheFieldsEdge(3.0, true);
  ASSERT_EQ(wide.status, PlanStatus::kOk);
  double north = -1e9;
  for (size_t k = 0; k + 1 < wide.path.size(); ++k) {
    for (int t = 0; t <= 200; ++t) {
      const Eigen::Vector2d q = wide.path[k] + (wide.path[k + 1] - wide.path[k]) * (t / 200.0);
      north = std::max(north, q.y());
    }
  }
  EXPECT_LE(north, 10.0 - inflate + tolerance);
  EXPECT_GE(north, wide.top + inflate - tolerance);  // it did go through the gap
  // A gap narrower than that: no path on the field. Without the field the same map plans
  // through it, its outline a few cm from the edge (the ground beyond is far unknown, never
  // inflated): the plan the soak's rover followed to the edge and stuck at.
  EXPECT_EQ(PlanPastAWallToTheFieldsEdge(2.0, true).status, PlanStatus::kNoPath);
  const GapCase blind = PlanPastAWallToTheFieldsEdge(2.0, false);
  ASSERT_EQ(blind.status, PlanStatus::kOk);
  double blind_north = -1e9;
  for (const Eigen::Vector2d& q : blind.path) blind_north = std::max(blind_north, q.y());
  EXPECT_GT(blind_north, 10.0 - inflate);
}

// A map larger than the planner's grid limit (2000 x 2000 cells) with the goal on it: the goal's
// own cell is the target. (The 30-minute soak's 5.4 km strip: its goal was taken for one beyond
// the grid, reached from the grid's edge, so every plan ran to the nearest edge first and, with
// the field's edge a wall, none was found.)
TEST(PathPlannerTest, AGoalOnAMapLargerThanTheGridLimitIsPlannedTo) {
  ControllerParams p;
  const RoverFootprint fp;
  const double cs = 1.0;
  const CellBox box{-20500, -50, 20500, 50};  // 4.1 million cells, 41 km x 100 m
  ASSERT_GT(box.rows() * box.cols(), int64_t{2000} * 2000);
  Raster r = Raster::Unknown(box, cs);
  r.values.setConstant(2.0f);
  for (const bool walled : {false, true}) {
    SCOPED_TRACE(walled ? "with the field" : "without");
    CostGrid grid(p, fp);
    if (walled) {
      grid.SetField(Eigen::AlignedBox2d(Eigen::Vector2d(-20500, -50), Eigen::Vector2d(20500, 50)));
    }
    grid.SetSpeedMap(r);
    PathPlanner planner(p, fp);
    std::vector<Eigen::Vector2d> path;
    const Eigen::Vector2d goal(-19899.5, 0.5);  // 100 m east of the start, on the map
    ASSERT_EQ(planner.Plan(grid, {-19999.5, 0.5, 0.0}, 0.0, goal, 1.0, &path), PlanStatus::kOk);
    EXPECT_EQ(planner.cells().back(), CellOf(goal.x(), goal.y(), cs));
    EXPECT_NEAR(planner.times().back(), 100.0 / 2.0, 1e-9);  // straight along the row at 2 m/s
    ASSERT_EQ(path.size(), 2u);
    EXPECT_NEAR((path.back() - goal).norm(), 0.0, 1e-12);
  }
}

// On a field larger than the planning window (1000 cells from the rover along x and y) a goal
// beyond the window is reached from the window's edge: the grid, and what a plan costs, stay
// bounded whatever the field's size.
TEST(PathPlannerTest, AGoalBeyondThePlanningWindowIsReachedFromItsEdge) {
  ControllerParams p;
  const RoverFootprint fp;
  const double cs = 1.0;
  const CellBox box{-20500, -50, 20500, 50};  // 41 km x 100 m
  Raster r = Raster::Unknown(box, cs);
  r.values.setConstant(2.0f);
  CostGrid grid(p, fp);
  grid.SetField(Eigen::AlignedBox2d(Eigen::Vector2d(-20500, -50), Eigen::Vector2d(20500, 50)));
  grid.SetSpeedMap(r);
  PathPlanner planner(p, fp);
  std::vector<Eigen::Vector2d> path;
  const Eigen::Vector2d start(-19999.5, 0.5), goal(-16999.5, 0.5);  // 3 km east, on the field
  ASSERT_EQ(planner.Plan(grid, {start.x(), start.y(), 0.0}, 0.0, goal, 1.0, &path),
            PlanStatus::kOk);
  // A* ends on the window's east edge, 1000 cells from the rover's; the path goes on to the goal.
  EXPECT_EQ(planner.cells().back(), (CellIndex{-20000 + 1000, 0}));
  EXPECT_NEAR(planner.times().back(), 1000.0 / 2.0, 1e-9);
  EXPECT_NEAR((path.back() - goal).norm(), 0.0, 1e-12);
  // No more cells expanded than the window holds (2001 x 100 on this field).
  EXPECT_LE(planner.nodes_expanded(), int64_t{2001} * 100);
  // The reference planner plans the same.
  PathPlanner reference(p, fp);
  reference.set_reference(true);
  std::vector<Eigen::Vector2d> ref_path;
  ASSERT_EQ(reference.Plan(grid, {start.x(), start.y(), 0.0}, 0.0, goal, 1.0, &ref_path),
            PlanStatus::kOk);
  EXPECT_EQ(reference.cells(), planner.cells());
  EXPECT_EQ(ref_path, path);
}

TEST(PathFollowerTest, PurePursuitCurvatureOnAStraightPath) {
  PathFollower f;
  f.SetPath({{0, 0}, {10, 0}, {20, 0}});
  EXPECT_DOUBLE_EQ(f.length(), 20.0);
  ControllerParams p;
  p.lookahead_min = 2.0;
  p.lookahead_gain = 0.5;
  const double e = 0.3;  // the rover is e to the left of the path, heading along it
  const Pose2 pose{4.0, e, 0.0};
  const double s = f.Project({pose.x, pose.y});
  EXPECT_DOUBLE_EQ(s, 4.0);
  const Steering st = f.PurePursuit(pose, s, 1.0, p, 1.0);
  const double l = 2.0 + 0.5 * 1.0;  // no vertex within the lookahead: not shortened
  EXPECT_DOUBLE_EQ(st.lookahead, l);
  // The circle tangent to the heading through (x + l, 0): 2 ly / d^2 with ly = -e.
  EXPECT_NEAR(st.curvature, -2.0 * e / (l * l + e * e), 1e-12);
  const double chord = std::hypot(l, e), k = std::abs(st.curvature);
  EXPECT_NEAR(st.arc_to_target, 2.0 * std::asin(k * chord / 2) / k, 1e-12);
  // A target behind the rover: as tight a turn as it can, toward it.
  const Pose2 facing_back{12.0, 0.5, std::numbers::pi};  // the target 2 m along is behind it
  const Steering back = f.PurePursuit(facing_back, f.Project({12.0, 0.5}), 0.0, p, 0.8);
  // Left: facing -x, the path (y = 0, below it) lies on its left.
  EXPECT_DOUBLE_EQ(back.curvature, 0.8);
}

TEST(SpeedGovernorTest, FootprintSpeedIsTheWheelsQuantileAndZeroOnAnObstacle) {
  ControllerParams p;
  const RoverFootprint fp;
  CostGrid grid(p, fp);
  Raster r = Field(1.25f);
  grid.SetSpeedMap(r);
  SpeedGovernor gov(p, fp);
  EXPECT_DOUBLE_EQ(gov.FootprintSpeed(grid, {5.0, 0.0, 0.4}, 0.0), 1.25);
  Block(r, 5.0, -0.2, 5.4, 0.2);  // a small rock under the chassis, clear of the wheels
  grid.SetSpeedMap(r);
  EXPECT_DOUBLE_EQ(gov.FootprintSpeed(grid, {5.1, 0.0, 0.0}, 0.0), 0.0);
}

// The speed the governor allows a rover at x = 1 m heading east along y = 0 on `grid`, whose
// first blocked cells (a rock's, or the field's wall) start at x = wall_x: the outline (1.1 m
// ahead of the centre) touches them after d = wall_x - 1.1 - 1.0 m; the first sample at or past
// it is at most one step (half a cell) farther, and the envelope brings the stop back by
// margin + step.
void ExpectStopsTheMarginBefore(const CostGrid& grid, double wall_x) {
  ControllerParams p;  // a_brake 1, margin 1, v_max 3
  const RoverFootprint fp;
  PathFollower path;
  path.SetPath({{0.0, 0.0}, {20.0, 0.0}});
  SpeedGovernor gov(p, fp);
  const Pose2 pose{1.0, 0.0, 0.0};
  const double limit = gov.AlongPath(grid, path, pose, 1.0, 1.0, 0.0, false);
  const double step = 0.5 * kCs, d_touch = wall_x - fp.half_length - pose.x;
  EXPECT_GE(limit, std::sqrt(2.0 * p.a_brake * (d_touch - p.margin - step)) - 1e-9);
  EXPECT_LE(limit, std::sqrt(2.0 * p.a_brake * (d_touch + step - p.margin - step)) + 1e-9);
}

TEST(SpeedGovernorTest, BrakesToStopTheMarginBeforeTheOutlineTouches) {
  ControllerParams p;
  const RoverFootprint fp;
  CostGrid grid(p, fp);
  Raster r = Field(3.0f);
  const double wall_x = 6.0;
  Block(r, wall_x, -5.0, wall_x + 1.0, 5.0);
  grid.SetSpeedMap(r);
  ExpectStopsTheMarginBefore(grid, wall_x);
  PathFollower path;
  path.SetPath({{0.0, 0.0}, {20.0, 0.0}});
  SpeedGovernor gov(p, fp);
  const Pose2 pose{1.0, 0.0, 0.0};
  // Blind: no map, no braking for it.
  EXPECT_DOUBLE_EQ(gov.AlongPath(grid, path, pose, 1.0, 1.0, 0.0, true), p.v_max);
  // The arc straight ahead meets the same wall only beyond the stopping distance from rest.
  EXPECT_DOUBLE_EQ(gov.AlongArc(grid, pose, 0.0, 10.0, 0.0, false), p.v_max);
}

TEST(SpeedGovernorTest, StopsTheMarginBeforeTheFieldsEdge) {
  ControllerParams p;
  CostGrid grid(p, RoverFootprint{});
  // The field ends at x = 6 m; the map goes on beyond it, known and fast. The first cell off
  // the field is the one whose centre is past the edge: a wall of rock there, to a step.
  const double edge_x = 6.0;
  grid.SetField(Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(edge_x, 10)));
  grid.SetSpeedMap(Field(3.0f));
  ExpectStopsTheMarginBefore(grid, edge_x);
}

TEST(SpeedGovernorTest, RateLimits) {
  ControllerParams p;  // a_accel 0.5, a_brake 1
  SpeedGovernor gov(p, RoverFootprint{});
  EXPECT_DOUBLE_EQ(gov.RateLimited(3.0, 1.0, 0.1), 1.05);
  EXPECT_DOUBLE_EQ(gov.RateLimited(0.0, 1.0, 0.1), 0.9);
  EXPECT_DOUBLE_EQ(gov.RateLimited(1.02, 1.0, 0.1), 1.02);
  EXPECT_DOUBLE_EQ(gov.RateLimited(0.0, 0.05, 0.1), 0.0);
}

}  // namespace
}  // namespace rover
