// The closed loop (rover/bench/run/closed_loop.h) on short scenarios: methods, determinism, the ways
// a run ends, and the localization error model.
#include "rover/bench/run/closed_loop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "rover/bench/common/input_error.h"
#include "rover/bench/run/pose_error.h"
#include "rover/scenarios/scenario.h"
#include "rover/testing/command.h"
#include "rover/testing/gdal_dem.h"

namespace rover::bench {
namespace {

using ::testing::HasSubstr;

std::string ScenarioFile(const std::string& name) {
  return std::string(ROVER_SOURCE_DIR) + "/scenarios/" + name;
}

TEST(ParseMethodsTest, NamesListsAndAll) {
  EXPECT_EQ(ParseMethods("roughness,pta"),
            (std::vector<const MethodInfo*>{FindMethod("roughness"), FindMethod("pta")}));
  EXPECT_EQ(ParseMethods("oracle"), (std::vector<const MethodInfo*>{FindMethod("oracle")}));
  EXPECT_EQ(ParseMethods("all"), RegisteredMethods());
  try {
    ParseMethods("roughness,ptaa");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("found 'ptaa'"));
  }
  EXPECT_THROW(ParseMethods("pta,pta"), InputError);
  EXPECT_THROW(ParseMethods(""), InputError);
}

// ---- the localization error model ----------------------------------------------------------

TEST(PoseErrorTest, InactiveIsTheTruePose) {
  PoseError e({}, 7);
  e.Update({1, 2, 3}, 0);
  e.Update({5, 2, 3}, 1);
  EXPECT_TRUE(e.error().isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_DOUBLE_EQ(e.distance_travelled(), 4.0);
}

TEST(PoseErrorTest, DriftGrowsWithTheDistanceTravelled) {
  scenarios::LocalizationConfig c;
  c.position_drift = 0.02;
  c.heading_drift = 0.001;  // rad per m
  PoseError e(c, 11);
  for (int k = 0; k <= 100; ++k) e.Update({0.1 * k, 0, 0}, 0);  // 10 m along x
  EXPECT_NEAR(e.distance_travelled(), 10.0, 1e-12);
  EXPECT_NEAR(std::abs(e.yaw_error()), 0.01, 1e-12);
  EXPECT_NEAR(e.position_error().norm(), 0.2, 1e-12);
  // The rover's own position moves by the position error; a point 10 m ahead also swings by
  // the heading error about the rover.
  const Eigen::Vector3d rover(10, 0, 0);
  const Eigen::Vector3d moved = e.error() * rover;
  EXPECT_NEAR((moved - rover).head<2>().norm(), 0.2, 1e-12);
  const Eigen::Vector3d ahead = e.error() * Eigen::Vector3d(20, 0, 0) - moved;
  EXPECT_NEAR(std::atan2(ahead.y(), ahead.x()), e.yaw_error(), 1e-12);
  EXPECT_NEAR(ahead.norm(), 10.0, 1e-12);
}

TEST(PoseErrorTest, JitterIsRedrawnPerRevolutionAndSeeded) {
  scenarios::LocalizationConfig c;
  c.attitude_noise = 0.01;
  c.position_noise = 0.05;
  PoseError a(c, 3), b(c, 3), other(c, 4);
  a.Update({0, 0, 0}, 0);
  b.Update({0, 0, 0}, 0);
  other.Update({0, 0, 0}, 0);
  const Eigen::Isometry3d first = a.error();
  EXPECT_TRUE(a.error().isApprox(b.error(), 0.0));
  EXPECT_FALSE(a.error().isApprox(other.error(), 1e-9));
  a.Update({0, 0, 0}, 0);  // same revolution: held
  EXPECT_TRUE(a.error().isApprox(first, 0.0));
  a.Update({0, 0, 0}, 1);  // next revolution: redrawn
  EXPECT_FALSE(a.error().isApprox(first, 1e-9));
  // Tilts of about attitude_noise: the mapped ground's normal leans by about that much.
  double sum = 0;
  const int n = 400;
  for (int k = 2; k < n + 2; ++k) {
    a.Update({0, 0, 0}, k);
    const Eigen::Vector3d up = a.error().linear() * Eigen::Vector3d::UnitZ();
    sum += 1.0 - up.z() * up.z();  // sin^2 of the tilt ~ roll^2 + pitch^2
  }
  EXPECT_NEAR(std::sqrt(sum / n / 2), 0.01, 0.0015);
}

// ---- whole runs -----------------------------------------------------------------------------

scenarios::Scenario Load(const std::string& name,
                         const std::vector<scenarios::Setting>& sets = {}) {
  return scenarios::LoadScenario(ScenarioFile(name), sets);
}

void ExpectSameRun(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.distance_m, b.distance_m);
  EXPECT_EQ(a.vibration_rms, b.vibration_rms);
  EXPECT_EQ(a.collisions, b.collisions);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t k = 0; k < a.trajectory.size(); ++k) {
    const TrajectoryRow &p = a.trajectory[k], &q = b.trajectory[k];
    ASSERT_TRUE(p.x == q.x && p.y == q.y && p.z == q.z && p.yaw == q.yaw && p.speed == q.speed &&
                p.commanded_speed == q.commanded_speed)
        << "row " << k;
  }
  ASSERT_EQ(a.score.values.size(), b.score.values.size());
  EXPECT_TRUE((a.score.values.array() == b.score.values.array() ||
               (a.score.values.array().isNaN() && b.score.values.array().isNaN()))
                  .all());
}

TEST(ClosedLoopTest, SameSeedSameRunBitForBitWhateverTheThreads) {
  const World world(Load("ci/ci_flat_straight.yaml", {{"mission.timeout", "6"}}));
  LoopOptions pipelined, serial_two_threads;
  serial_two_threads.pipeline_lidar = false;
  serial_two_threads.lidar_threads = 2;
  // Both maps: pipelined, the LiDAR casts beside the physics; serial, on the main thread.
  for (const char* method : {"roughness", "pta"}) {
    SCOPED_TRACE(method);
    const RunRecord a = RunClosedLoop(world, method, pipelined);
    const RunRecord b = RunClosedLoop(world, method, serial_two_threads);
    EXPECT_EQ(a.status, RunStatus::kTimeout);
    EXPECT_GT(a.distance_m, 1.0) << "the rover drove";
    EXPECT_GT(a.perf.lidar_rays, 6 * 694000 * 9 / 10);
    EXPECT_GT(a.perf.map_updates, 50);
    ExpectSameRun(a, b);
  }
}

TEST(ClosedLoopTest, PerfCountsCpuSecondsBesideWallSeconds) {
  const World world(Load("ci/ci_flat_straight.yaml", {{"mission.timeout", "3"}}));
  LoopOptions o;  // pipelined, 2 casting threads
  const RunRecord r = RunClosedLoop(world, "roughness", o);
  const LoopPerf& p = r.perf;
  // A thread's CPU time over an interval is at most the interval (plus the clocks' grain).
  constexpr double kGrain = 0.02;
  EXPECT_GT(p.physics_cpu_s, 0.0);
  EXPECT_LE(p.physics_cpu_s, p.physics_s + kGrain);
  EXPECT_GT(p.map_ingest_cpu_s, 0.0);
  EXPECT_LE(p.map_ingest_cpu_s, p.map_ingest_s + kGrain);
  EXPECT_GT(p.map_update_cpu_s, 0.0);
  EXPECT_LE(p.map_update_cpu_s, p.map_update_s + kGrain);
  EXPECT_LE(p.speed_map_cpu_s, p.speed_map_s + kGrain);
  EXPECT_GT(p.planner_cpu_s, 0.0);
  EXPECT_LE(p.planner_cpu_s, p.planner_s + kGrain);
  EXPECT_LE(p.main_cpu_s, p.wall_time_s + kGrain);
  EXPECT_GE(p.main_cpu_s + kGrain,
            p.physics_cpu_s + p.map_ingest_cpu_s + p.map_update_cpu_s + p.planner_cpu_s);
  // The casting threads: busy (wall) at most while casting, two of them at a time.
  EXPECT_GT(p.lidar_cpu_s, 0.0);
  EXPECT_LE(p.lidar_cpu_s, 2 * p.lidar_s + kGrain);
}

TEST(ClosedLoopTest, ADivergenceEndsTheRunAsDivergedNotACrash) {
  const World world(Load("ci/ci_flat_straight.yaml"));
  LoopOptions o;
  o.inject_divergence_at_s = 2.0;
  const RunRecord r = RunClosedLoop(world, "pta", o);
  EXPECT_EQ(r.status, RunStatus::kDiverged);
  EXPECT_FALSE(r.reached_goal);
  EXPECT_NEAR(r.time_s, 2.0, 0.01);
  EXPECT_THAT(r.end_reason, HasSubstr("diverged"));
  // MuJoCo's warnings of the divergence are counted, not printed (sim::ContainMujoco).
  EXPECT_GT(r.mujoco_warnings[mjWARN_BADQVEL] + r.mujoco_warnings[mjWARN_BADQACC], 0);
  EXPECT_EQ(r.mujoco_warnings[mjWARN_CONTACTFULL], 0);
}

TEST(ClosedLoopTest, AMujocoErrorEndsTheRunAsErrorWithItsMessage) {
  const World world(Load("ci/ci_flat_straight.yaml"));
  LoopOptions o;
  o.inject_mujoco_error_at_s = 1.5;
  ::testing::internal::CaptureStdout();
  const RunRecord r = RunClosedLoop(world, "roughness", o);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "") << "MuJoCo printed nothing";
  EXPECT_EQ(r.status, RunStatus::kError);
  EXPECT_FALSE(r.reached_goal);
  EXPECT_NEAR(r.time_s, 1.5, 0.01);
  EXPECT_THAT(r.end_reason, HasSubstr("MuJoCo error: injected error"));
  EXPECT_GT(r.distance_m, 0.1) << "the run up to the error is kept";
}

TEST(ClosedLoopTest, TheShippedContactBuffersHoldEveryStep) {
  // The rover on the CI world with the most contacts (a rock field): the most contacts a
  // step used stays under the model's buffer, and no warning was raised.
  const World world(Load("ci/ci_gap_in_rock_wall.yaml"));
  const RunRecord r = RunClosedLoop(world, "oracle");
  EXPECT_GT(r.max_contacts, 4) << "four wheels at least";
  EXPECT_LT(r.max_contacts, r.nconmax);
  EXPECT_LT(r.max_constraints, r.njmax);
  for (int k = 0; k < mjNWARNING; ++k) EXPECT_EQ(r.mujoco_warnings[k], 0) << k;
}

TEST(ClosedLoopTest, AnUnreachableGoalEndsAsStuckOrTimeout) {
  // The goal stands on a 0.8 m plateau with sheer sides: no way up, so no path.
  const World world(Load(
      "ci/ci_flat_straight.yaml",
      {{"terrain.features",
        "[{type: step, name: plateau, center: [8, 0], size: [6, 8], height: 0.8, yaw: 10}]"},
       {"mission.waypoints", "[[8, 0]]"},
       {"mission.timeout", "30"}}));
  const RunRecord r = RunClosedLoop(world, "oracle");
  EXPECT_TRUE(r.status == RunStatus::kStuck || r.status == RunStatus::kTimeout)
      << RunStatusName(r.status) << ": " << r.end_reason;
  EXPECT_FALSE(r.reached_goal);
  EXPECT_EQ(r.collisions, 0) << "it stopped before the plateau";
  EXPECT_EQ(r.hazard_cells_entered, 0);
  EXPECT_LT(std::max(r.max_roll_deg, r.max_pitch_deg), 10.0) << "no tip-over, not even close";
  // It tried (no path: recoveries, bounded) and never drove toward the plateau.
  EXPECT_EQ(r.recoveries, ControllerParams().recovery_attempts);
  for (const TrajectoryRow& row : r.trajectory) {
    EXPECT_LT(row.x, 8.0 - 3.0 - 1.1) << "t = " << row.t << ": its nose stays off the plateau";
  }
}

// The wall's 3 m gap, off the straight line, its edges beside rock faces the LiDAR sees badly
// (unknown cells beside the way in): on every seed the roughness rover finds the gap and drives
// through it without a recovery. (Before the planner kept the wheels off unknown ground they
// could reach before stopping, a third of the seeds stood held in front of the gap's edge until
// the timeout.)
TEST(ClosedLoopTest, RoughnessDrivesThroughTheGapInTheRockWallOnEverySeed) {
  for (const char* seed : {"1", "3", "6", "7"}) {
    SCOPED_TRACE(std::string("seed ") + seed);
    const World world(Load("ci/ci_gap_in_rock_wall.yaml", {{"seed", seed}}));
    const RunRecord r = RunClosedLoop(world, "roughness");
    EXPECT_EQ(r.status, RunStatus::kGoal) << r.end_reason;
    EXPECT_EQ(r.collisions, 0);
    EXPECT_EQ(r.wheel_strikes, 0);
    EXPECT_EQ(r.recoveries, 0);
    // Through the gap (y in [1, 4]), not round the wall's end: it crossed x = 0 inside it.
    bool crossed = false;
    for (size_t k = 1; k < r.trajectory.size(); ++k) {
      const TrajectoryRow &a = r.trajectory[k - 1], &b = r.trajectory[k];
      if (a.x < 0.0 && b.x >= 0.0) {
        crossed = true;
        EXPECT_GT(b.y, 1.0 + 0.85) << "its outline clears the gap's lower rock";
        EXPECT_LT(b.y, 4.0 - 0.85) << "and the upper one";
      }
    }
    EXPECT_TRUE(crossed);
  }
}

// The only way to the goal crosses a band of 0.15 m bumps (passable) between 0.6 m walls:
// roughness_hazard crosses it, slowly, without touching anything. (The paper's roughness
// scores the bumps near r_stop and finds no path: the finding roughness_hazard answers.)
TEST(ClosedLoopTest, RoughnessHazardCrossesPassableRoughGroundSlowly) {
  for (const char* seed : {"2", "3"}) {
    SCOPED_TRACE(std::string("seed ") + seed);
    const World world(Load("ci/ci_bump_corridor.yaml", {{"seed", seed}}));
    const RunRecord r = RunClosedLoop(world, "roughness_hazard");
    EXPECT_EQ(r.status, RunStatus::kGoal) << r.end_reason;
    EXPECT_EQ(r.collisions, 0);
    EXPECT_EQ(r.hazard_cells_entered, 0);
    // The band is x in [-1.5, 1.5]; the smooth corridor before it, x in [-8, -3].
    double band = 0, smooth = 0;
    for (const TrajectoryRow& row : r.trajectory) {
      if (row.x >= -1.5 && row.x <= 1.5) band = std::max(band, row.speed);
      if (row.x >= -8.0 && row.x <= -3.0) smooth = std::max(smooth, row.speed);
    }
    EXPECT_GT(band, 0.2) << "it drove over the bumps";
    EXPECT_LT(band, 0.5 * smooth) << "slower than on the smooth ground";
  }
}

// A dead-end pocket: the rover starts inside a U of 0.5 m rocks facing its closed end, the
// goal beyond it. The way out is behind; the arms leave no room to turn forward. It backs up,
// turns in place toward the way out, drives round the U and reaches the goal.
TEST(ClosedLoopTest, RecoveryGetsOutOfADeadEndPocket) {
  std::string rocks = "[";
  for (int k = 0; k < 6; ++k) {  // the arms at y = +-2.5, x from -3 to 3
    for (int side : {-1, 1}) {
      rocks += "{type: rock, name: arm_" + std::to_string(k) + (side > 0 ? "l" : "r") +
               ", center: [" + std::to_string(-2.5 + k) + ", " + std::to_string(2.8 * side) +
               "], size: [1.0, 0.6, 0.5]},";
    }
  }
  for (int k = 0; k < 6; ++k) {  // the closed end at x = 3.5
    rocks += "{type: rock, name: end_" + std::to_string(k) + ", center: [3.8, " +
             std::to_string(-2.5 + k) + "], size: [1.0, 0.6, 0.5], yaw: 90},";
  }
  rocks.back() = ']';
  const World world(Load("ci/ci_flat_straight.yaml",
                         {{"terrain.features", rocks},
                          {"terrain.size", "[30, 20]"},
                          {"rover.start", "[-1, 0, 0]"},
                          {"mission.waypoints", "[[10, 0]]"},
                          {"mission.timeout", "90"}}));
  for (const char* method : {"oracle", "roughness"}) {
    const RunRecord r = RunClosedLoop(world, method);
    EXPECT_EQ(r.status, RunStatus::kGoal) << method << ": " << r.end_reason;
    EXPECT_EQ(r.collisions, 0) << method;
    EXPECT_GE(r.recoveries, 1) << method;
  }
}

// `r` reached its goal without touching the rock at (0, 0), and its map saw the rock: the cell
// on it scores high.
void ExpectWentAroundTheRockAtTheOrigin(const World& world, const RunRecord& r) {
  EXPECT_EQ(r.status, RunStatus::kGoal) << r.end_reason;
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.wheel_strikes, 0);
  const CellIndex rock{AxisIndex(0.0, world.scenario.map.cell_size),
                       AxisIndex(0.0, world.scenario.map.cell_size)};
  EXPECT_GE(r.score.at(rock), 0.9);
}

TEST(ClosedLoopTest, BlindHitsTheRockAndRoughnessGoesAround) {
  const World world(Load("ci/ci_rock_in_path.yaml"));
  const RunRecord blind = RunClosedLoop(world, "blind");
  EXPECT_GE(blind.collisions + blind.wheel_strikes, 1) << blind.end_reason;
  ExpectWentAroundTheRockAtTheOrigin(world, RunClosedLoop(world, "roughness"));
}

// A scenario on a real DEM (terrain.base {type: dem}): a gently sloping, rolling site of 0.5 m
// posts 1500 m below the datum (kept: `datum: file`), written as a GeoTIFF and converted to PDS4
// with gdal_translate, with a 0.4572 m rock on the straight line: the roughness rover goes
// around the rock, which stands on the DEM, to the goal.
TEST(ClosedLoopTest, RoughnessReachesItsGoalOnAPds4DemAroundARockOnIt) {
  const std::filesystem::path dir = rover::testing::FreshTempDir("rover_closed_loop_dem");
  rover::testing::TestDem dem;
  dem.cols = 60;
  dem.rows = 40;
  for (int r = 0; r < dem.rows; ++r) {
    for (int c = 0; c < dem.cols; ++c) {
      const double x = 5000.25 + 0.5 * c, y = 7019.75 - 0.5 * r;
      dem.values.push_back(-1500.0 + 0.03 * (x - 5000.0) +
                           0.15 * std::sin(0.5 * x) * std::cos(0.4 * y));
    }
  }
  dem.geotransform = {{5000.0, 0.5, 0.0, 7020.0, 0.0, -0.5}};
  dem.srs = rover::testing::kMarsEquirectangular;
  rover::testing::WriteTestDem(dir / "site.tif", dem);
  ASSERT_TRUE(rover::testing::GdalTranslate("-of PDS4", dir / "site.tif", dir / "site.xml"));
  std::ofstream(dir / "dem_rock.yaml")
      << "version: 1\n"
         "terrain:\n"
         "  size: [20, 10]\n"
         "  base: {type: dem, file: site.xml, datum: file}\n"
         "  features:\n"
         "    - {type: rock, name: rock, center: [0, 0], size: [0.6, 0.6, 0.4572], yaw: 30}\n"
         "rover: {start: [-8, 0, 0]}\n"
         "mission: {waypoints: [[8, 0]], goal_radius: 1.0, timeout: 30}\n";
  const World world(scenarios::LoadScenario(dir / "dem_rock.yaml"));
  ASSERT_TRUE(world.scenario.dem.has_value());
  EXPECT_EQ(world.scenario.dem->format, "PDS4");
  ExpectWentAroundTheRockAtTheOrigin(world, RunClosedLoop(world, "roughness"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rover::bench
