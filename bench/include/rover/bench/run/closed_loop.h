// The closed loop (docs/architecture.md), one run of one method: each physics step the LiDAR fires
// the lasers due in it and its points go into the method's map (built from the estimated pose);
// each revolution the map is updated and turned into a speed map; the navigator replans at its
// rate and steers and sets the speed at the control rate. Scored on the true state.
#ifndef ROVER_BENCH_RUN_CLOSED_LOOP_H_
#define ROVER_BENCH_RUN_CLOSED_LOOP_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "rover/bench/score/outcome.h"
#include "rover/core/raster.h"
#include "rover/core/terrain_method.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/ground_truth.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/terrain.h"

namespace rover::bench {

// What drives the rover is a terrain method (rover/core/terrain_method.h), named in the
// registry; every method shares the planner and controller.
//
// "roughness", "pta", ... (any registered method), a comma-separated list of them, or "all"
// (every registered method, in registry order). Throws InputError naming the bad entry.
std::vector<const MethodInfo*> ParseMethods(const std::string& list);

// The run as it stands, handed to LoopOptions::observe_frame every frame_period of simulated
// time (`run --video`, rover/bench/run/run_video.h). The spans and the method are valid only
// during the call.
struct LoopFrame {
  double t = 0;                        // s since the start
  double x = 0, y = 0, yaw = 0;        // the true chassis pose (m, m, rad from +x)
  double half_length = 0, half_width = 0;  // the rover's outline (m), as the planner sees it
  double speed = 0, commanded_speed = 0, speed_limit = 0;  // m/s
  const TerrainMethod* method = nullptr;  // null for a method without a map (blind)
  bool map_changed = true;  // the method has updated since the previous frame
  std::span<const Point> revolution;      // the last complete revolution's points, as mapped
  std::span<const Eigen::Vector2d> path;  // the navigator's current plan (world m)
};

struct LoopOptions {
  double control_period = 0.05;  // s: navigator control and trajectory.csv rows (20 Hz)
  double settle_s = 1.0;         // s standing still before the run starts (suspension at rest)
  // Stuck: in the last stuck_window seconds the true position never got stuck_distance away
  // from where it was at the window's start (a rover that backed up in a recovery and came back
  // to the same place has moved).
  double stuck_window_s = 15.0;
  double stuck_distance = 0.5;  // m
  // Tip-over: the chassis's up axis more than this from vertical (rad; 60 degrees).
  double tipover_tilt = 1.0471975511965976;
  // Vibration: the chassis's vertical velocity is sampled at this period and differenced.
  double vibration_period = 0.01;  // s
  // Planned paths kept for the trajectory picture: one every this many seconds.
  double path_record_period = 2.0;  // s
  // Threads casting the LiDAR's rays. With pipeline_lidar they run beside the main thread,
  // which integrates the next physics step meanwhile (rover/bench/run/lidar_stage.h); the run is the
  // same bit for bit either way and for any number of threads.
  int lidar_threads = 2;
  bool pipeline_lidar = true;
  // The stage takes the steps of this period as one batch (s; 20 ms = 10 steps): a batch's
  // points reach the map one batch later, as a driver that publishes packets at 50 Hz would
  // deliver them. The points themselves do not depend on it.
  double lidar_batch_period = 0.02;
  // Fault injection for tests of the divergence path: at this simulated time (s, >= 0) the
  // chassis velocity is set to NaN before the physics step, as a blown-up integration would
  // leave it. Negative: never.
  double inject_divergence_at_s = -1.0;
  // Fault injection for tests of the error path: at this simulated time (s, >= 0) MuJoCo's
  // error handler is called (mju_error), as a stack too small for a step would. Negative: never.
  double inject_mujoco_error_at_s = -1.0;
  // Called about once per simulated second (progress display); may be empty.
  std::function<void(double t, double x, double y, double speed)> progress;
  // Called at the same times with the terrain method (its counters, memory and data bounds:
  // the soak's measurements, bench/tools/soak.cc); may be empty.
  std::function<void(double t, const TerrainMethod& method)> observe_method;
  // Called after the first physics step and then every frame_period (s) of simulated time with
  // the run as it stands; may be empty. It only reads: the run is the same with it or without.
  std::function<void(const LoopFrame&)> observe_frame;
  double frame_period = 0.1;
};

// One control step (trajectory.csv): true chassis pose and speed, and the commanded speed.
struct TrajectoryRow {
  double t = 0, x = 0, y = 0, z = 0;    // s, m
  double roll = 0, pitch = 0, yaw = 0;  // deg
  double speed = 0, commanded_speed = 0, speed_limit = 0;  // m/s
};

// kRecovery: the navigator's recovery (core/navigation.h): t and x, y where it started (the
// estimated pose), `what` says what it did.
enum class EventKind { kCollision, kWheelStrike, kHazardEntered, kRecovery };
const char* EventName(EventKind k);
struct RunEvent {
  EventKind kind = EventKind::kCollision;
  double t = 0, x = 0, y = 0;  // s, true position (m) of the chassis or wheel
  std::string what;            // e.g. the geoms in contact
};

// Where the wall time went, by stage (s), and the counts behind the rates.
struct LoopPerf {
  double sim_time_s = 0, wall_time_s = 0;
  double lidar_wait_s = 0;  // main-thread time spent waiting for the LiDAR stage
  double physics_s = 0, lidar_s = 0, map_ingest_s = 0, map_update_s = 0, speed_map_s = 0,
         planner_s = 0, control_s = 0, setup_s = 0;
  int64_t physics_steps = 0, lidar_rays = 0, lidar_hits = 0, map_points = 0, map_updates = 0,
          plans = 0;
  // CPU seconds (sim::ThreadCpuSeconds): of the run's own (main) thread over the whole run, of
  // its stages on it, and of the LiDAR's casting threads summed. Unlike the wall times they do
  // not count waiting for a core, so they compare across runs on a busy machine.
  double main_cpu_s = 0, physics_cpu_s = 0, map_ingest_cpu_s = 0, map_update_cpu_s = 0,
         speed_map_cpu_s = 0, planner_cpu_s = 0, lidar_cpu_s = 0;
  double peak_rss_mb = 0;  // of the whole process, at the end of the run
};

struct RunRecord {
  std::string scenario;
  std::string method;  // MethodInfo::name
  uint64_t seed = 0;
  RunStatus status = RunStatus::kTimeout;
  std::string end_reason;  // a sentence: why the run ended
  bool reached_goal = false;
  double time_s = 0, distance_m = 0, mean_speed = 0;
  int collisions = 0, wheel_strikes = 0, hazard_cells_entered = 0;
  int recoveries = 0;  // the navigator's recoveries (events of kind kRecovery)
  double max_roll_deg = 0, max_pitch_deg = 0;
  double vibration_rms = 0;  // m/s^2, RMS vertical acceleration of the chassis
  double t_opt = 0;          // s, straight-line waypoint length / max_speed
  double final_yaw_error_deg = 0, final_position_error_m = 0;  // localization, at the end
  std::vector<TrajectoryRow> trajectory;
  std::vector<RunEvent> events;
  std::vector<std::vector<Eigen::Vector2d>> paths;  // planned paths, every path_record_period
  // The method's hazard score at the end over the ground truth's cells
  // (TerrainMethod::Hazard: roughness r, PTA score, the oracle's r, ...); empty for a method
  // without a map (blind).
  Raster score;
  double score_threshold = 0.5;  // score >= this: the method calls the cell a hazard
  // MuJoCo's side of the run: its warnings per kind (never printed; sim::ContainMujoco), and
  // the most contacts and constraint rows a step used against the model's buffers.
  sim::WarningCounts mujoco_warnings{};
  int max_contacts = 0, nconmax = 0, max_constraints = 0, njmax = 0;
  LoopPerf perf;
};

// A scenario's world, shared by every method's run: the terrain and its ground truth over the
// map cells of the whole field.
struct World {
  scenarios::Scenario scenario;
  sim::Terrain terrain;
  CellBox box;  // the map cells covering the field
  sim::GroundTruth truth;
  double truth_wall_s = 0;
  explicit World(const scenarios::Scenario& s);
};

// Runs one method through the scenario. Throws std::runtime_error only on internal failures;
// a divergence ends the run as kDiverged.
RunRecord RunClosedLoop(const World& world, const MethodInfo& method,
                        const LoopOptions& options = {});
// The same by the method's registered name; throws std::invalid_argument for an unknown one.
RunRecord RunClosedLoop(const World& world, std::string_view method,
                        const LoopOptions& options = {});

}  // namespace rover::bench

#endif  // ROVER_BENCH_RUN_CLOSED_LOOP_H_
