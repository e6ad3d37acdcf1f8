#include "bench/run/closed_loop.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <stdexcept>

#include "bench/common/format.h"
#include "bench/common/input_error.h"
#include "bench/common/scenario_setup.h"
#include "bench/run/lidar_stage.h"
#include "bench/run/pose_error.h"
#include "rover/core/navigation.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "sim/lidar.h"
#include "sim/mujoco_model.h"
#include "sim/ray_caster.h"
#include "sim/rover.h"
#include "sim/scene.h"

namespace rover::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

// The start area taken as known and drivable: the lowest laser (-30.67 deg from the 2 m mast)
// first meets flat ground 3.4 m from the mast, so a rover that has just been put down knows
// nothing of the ground between its nose and there, and never will: those cells stay inside
// the blind circle as it drives toward them. Unknown cells within the stopping distance are
// blocked (§9), so without this the rover could not start. The disc is the blind circle on
// flat ground around the mast plus this much (cells at its edge catch too few points to be
// known). Cells the map knows keep the map's verdict (Navigator::CellSpeed).
constexpr double kStartKnownMargin = 1.0;  // m

// Seconds of wall time since construction, added to `acc` (and of the thread's CPU time, to
// `cpu`).
class StageTimer {
 public:
  // Adds the wall time to *acc and, when `cpu` is given, the thread's CPU time to *cpu.
  explicit StageTimer(double* acc, double* cpu = nullptr)
      : acc_(acc), cpu_(cpu), t0_(Clock::now()), cpu0_(cpu ? sim::ThreadCpuSeconds() : 0.0) {}
  ~StageTimer() {
    *acc_ += std::chrono::duration<double>(Clock::now() - t0_).count();
    if (cpu_) *cpu_ += sim::ThreadCpuSeconds() - cpu0_;
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double* acc_;
  double* cpu_;
  Clock::time_point t0_;
  double cpu0_;
};

std::string GeomName(const mjModel* m, int geom) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, geom);
  return name ? std::string(name) : "geom " + std::to_string(geom);
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

Pose2 ToPose2(const Eigen::Isometry3d& chassis) {
  const Eigen::Vector3d x_axis = chassis.linear().col(0);
  return {chassis.translation().x(), chassis.translation().y(),
          std::atan2(x_axis.y(), x_axis.x())};
}

double StraightLength(const scenarios::Scenario& s) {
  double length = 0, x = s.rover.start_x, y = s.rover.start_y;
  for (const scenarios::Waypoint& w : s.mission.waypoints) {
    length += std::hypot(w.x - x, w.y - y);
    x = w.x, y = w.y;
  }
  return length;
}

RoverFootprint FootprintOf(const sim::Rover& rover) {
  RoverFootprint f;
  double max_x = 0, max_y = 0;
  for (int k = 0; k < sim::kNumWheels; ++k) {
    f.wheels[k] = rover.wheel_positions()[k];
    max_x = std::max(max_x, std::abs(f.wheels[k].x()));
    max_y = std::max(max_y, std::abs(f.wheels[k].y()));
  }
  // The outline: the wheels' outer edges (the chassis is 2.0 x 1.0 m, inside them sideways).
  f.half_length = std::max(max_x + rover.wheel_radius(), 1.0);
  f.half_width = max_y + f.wheel_half_width;
  f.max_curvature = rover.max_curvature();
  f.can_turn_in_place = rover.can_turn_in_place();
  return f;
}

}  // namespace

std::vector<const MethodInfo*> ParseMethods(const std::string& list) {
  const std::vector<const MethodInfo*> all = RegisteredMethods();
  if (list == "all") return all;
  std::vector<const MethodInfo*> methods;
  size_t start = 0;
  while (start <= list.size()) {
    const size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    const MethodInfo* found = FindMethod(name);
    if (found == nullptr) {
      std::string names;
      for (const MethodInfo* m : all) names += m->name + ", ";
      throw InputError("--method " + list + ": expected " + names +
                       "a comma-separated list of them or all, found '" + name + "'");
    }
    if (std::find(methods.begin(), methods.end(), found) != methods.end()) {
      throw InputError("--method " + list + ": '" + name + "' is listed twice");
    }
    methods.push_back(found);
    start = comma + 1;
  }
  return methods;
}

const char* EventName(EventKind k) {
  switch (k) {
    case EventKind::kCollision:
      return "collision";
    case EventKind::kWheelStrike:
      return "wheel_strike";
    case EventKind::kHazardEntered:
      return "hazard_entered";
    case EventKind::kRecovery:
      return "recovery";
  }
  return "?";
}

World::World(const scenarios::Scenario& s)
    : scenario(s), terrain(s.terrain), box(FieldCells(s.terrain, s.map.cell_size)) {
  const auto t0 = Clock::now();
  truth = sim::ComputeGroundTruth(terrain, box, s.map.cell_size, TruthParamsFor(s));
  truth_wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
}

RunRecord RunClosedLoop(const World& world, const MethodInfo& info, const LoopOptions& o) {
  const auto wall0 = Clock::now();
  const double cpu0 = sim::ThreadCpuSeconds();
  const scenarios::Scenario& s = world.scenario;
  RunRecord rec;
  rec.scenario = s.name;
  rec.method = info.name;
  rec.seed = s.seed;
  rec.t_opt = OptimalTime(StraightLength(s), s.rover.max_speed);
  LoopPerf& perf = rec.perf;

  // ---- the world in MuJoCo, the rover settled at its start ----
  sim::Scene scene = sim::LoadScene(world.terrain, SceneParamsFor(s));
  const mjModel* m = scene.model.get();
  sim::DataPtr data = sim::MakeData(m);
  mjData* d = data.get();
  sim::Rover& rover = *scene.rover;
  const double dt = m->opt.timestep;
  const int root_dof = m->jnt_dofadr[m->body_jntadr[rover.root_body()]];
  rover.SetCommand(d, 0.0, 0.0);
  for (int k = 0, n = static_cast<int>(std::lround(o.settle_s / dt)); k < n; ++k) {
    if (rover.Step(d).diverged) {
      rec.status = RunStatus::kDiverged;
      rec.end_reason = "the simulation diverged while the rover settled";
      return rec;
    }
  }
  const double t_start = d->time;

  // ---- sensing and mapping ----
  const bool uses_lidar = info.uses_points;
  const sim::SceneCaster caster(m, d, LidarCasterParams());
  sim::Lidar lidar(LidarParamsFor(s, uses_lidar ? o.lidar_threads : 1));
  const std::unique_ptr<TerrainMethod> method = info.make(MethodContextFor(s, info, &world.truth));
  PoseError pose_error(s.localization, s.seed);

  // ---- navigation ----
  std::vector<Eigen::Vector2d> waypoints;
  for (const scenarios::Waypoint& w : s.mission.waypoints) waypoints.emplace_back(w.x, w.y);
  Navigator nav(s.controller, FootprintOf(rover), waypoints, s.mission.goal_radius);
  nav.SetBlind(!info.has_map);
  // The planner's unknown-aware heuristic (navigation.h): plans of the same time, A* expanding
  // the cells along the way instead of most of an unknown field. Measured: every run.json,
  // trajectory.csv and events.csv of the CI suite, marscape roughness and PTA and the 240 m
  // marscape identical to the distance heuristic's.
  nav.set_unknown_aware_heuristic(true);
  // A method that does not use points knows its map from the start (the oracle).
  if (info.has_map && !uses_lidar) nav.SetSpeedMap(method->SpeedMap(world.box));
  {
    const Eigen::Vector3d mast = rover.LidarPose(d).translation();
    const double height = mast.z() - world.terrain.GroundHeight(mast.x(), mast.y());
    const double blind = height / std::tan(-sim::Hdl32eElevation(0));
    nav.MarkDrivenDisc(mast.head<2>(), blind + kStartKnownMargin);
  }

  const Raster& hazard = world.truth.hazard;
  std::set<std::pair<int64_t, int64_t>> hazard_cells;
  size_t truth_waypoint = 0;  // the next waypoint on the true track
  const double cs = s.map.cell_size;

  const int control_steps = std::max(1, static_cast<int>(std::lround(o.control_period / dt)));
  const int vibration_steps = std::max(1, static_cast<int>(std::lround(o.vibration_period / dt)));
  const double replan_period = s.controller.replan_period;
  double next_replan = 0.0, next_path_record = 0.0, next_progress = 1.0;
  // The revolution a time (s since the start) falls in; a step [t0, t1) is fired in
  // revolution_of(t0), and a step whose t1 reaches a new revolution completes one.
  const double rate_hz = s.lidar.rate_hz;
  auto revolution_of = [rate_hz](double t) {
    return static_cast<int64_t>(std::floor(t * rate_hz + 1e-9));
  };
  int64_t revolution = 0;  // the revolution being filled
  double last_vz = 0.0, vib_sum = 0.0;
  int64_t vib_n = 0;
  std::deque<std::pair<double, Eigen::Vector2d>> recent;  // (t, true xy) for the stuck test
  NavCommand cmd;
  std::vector<Point> map_points;
  Eigen::Isometry3d lidar_before = rover.LidarPose(d);
  Eigen::Vector2d last_xy(rover.Pose(d).x, rover.Pose(d).y);
  perf.setup_s = std::chrono::duration<double>(Clock::now() - wall0).count();

  // One step's points into the map (with that step's pose error); then, when that step
  // completed a revolution, the map update and the navigator's new speed map.
  LidarStage lidar_stage(&lidar, &caster, uses_lidar && o.pipeline_lidar);
  const int lidar_batch_steps =
      std::max(1, static_cast<int>(std::lround(o.lidar_batch_period / dt)));
  std::vector<LidarStep> batch, taken_steps;
  std::vector<sim::LidarPoint> taken;
  bool speed_map_started = false;
  std::vector<SpeedCell> speed_cells;
  auto ingest_step = [&](const LidarStep& step) {
    const Eigen::Isometry3d& error = step.pose_error;
    const double step_t1 = step.t1;
    {
      StageTimer timer(&perf.map_ingest_s, &perf.map_ingest_cpu_s);
      map_points.clear();
      for (size_t k = step.begin; k < step.end; ++k) {
        const sim::LidarPoint& q = taken[k];
        Eigen::Vector3d v(q.x, q.y, q.z);
        if (pose_error.active()) v = error * v;
        map_points.push_back({v.x(), v.y(), v.z(), q.t});
      }
      method->AddPoints(map_points);
      perf.map_points += static_cast<int64_t>(map_points.size());
    }
    const int64_t rev = revolution_of(step_t1);
    if (rev == revolution) return;
    revolution = rev;
    // The speed map of the whole field, kept up to date cell by cell: only the cells the
    // method's update names can have a new speed (TerrainMethod::Update). Before the first
    // update every cell is unknown.
    if (!speed_map_started) {
      nav.SetSpeedMap(Raster::Unknown(world.box, s.map.cell_size));
      speed_map_started = true;
    }
    {
      StageTimer timer(&perf.map_update_s, &perf.map_update_cpu_s);
      method->Update();
      ++perf.map_updates;
    }
    StageTimer timer(&perf.speed_map_s, &perf.speed_map_cpu_s);
    speed_cells.clear();
    method->ChangedSpeeds(world.box, &speed_cells);
    nav.UpdateSpeedMap(speed_cells);
  };
  auto ingest_batch = [&]() {
    for (const LidarStep& step : taken_steps) ingest_step(step);
  };

  // Each recovery of the navigator as an event at its start, written once it has ended (or
  // when the run ends with it under way).
  size_t recoveries_recorded = 0;
  std::vector<double> recovery_start_t;
  auto record_recoveries = [&](double t, bool run_ended) {
    const std::vector<RecoveryRecord>& log = nav.recovery_log();
    while (recovery_start_t.size() < log.size()) recovery_start_t.push_back(t);
    while (recoveries_recorded < log.size()) {
      const RecoveryRecord& r = log[recoveries_recorded];
      if (r.end_step < 0 && !run_ended) break;
      std::string what = "attempt " + std::to_string(r.attempt) + " (" + ToString(r.reason) +
                         "): backed up " + Fixed(r.reversed_m, 2) + " m, turned " +
                         Fixed(r.turned_rad * kDegreesPerRadian, 0) + " deg, ";
      what += r.end_step < 0 ? std::string("under way when the run ended")
                             : std::string("then plan ") + ToString(r.plan_after);
      rec.events.push_back({EventKind::kRecovery, recovery_start_t[recoveries_recorded],
                            r.start.x, r.start.y, what});
      ++recoveries_recorded;
    }
  };

  bool done = false;
  for (int64_t step = 0; !done; ++step) {
    const double t0 = d->time - t_start;

    // Control at its rate, from the estimated pose.
    const Eigen::Isometry3d chassis = rover.ChassisFrame(d);
    if (step % control_steps == 0) {
      StageTimer timer(&perf.control_s);
      const Pose2 estimate = ToPose2(pose_error.error() * chassis);
      nav.MarkDriven(estimate);
      if (t0 >= next_replan - 1e-9) {
        StageTimer plan_timer(&perf.planner_s, &perf.planner_cpu_s);
        nav.Replan(estimate, rover.Speed(d));
        ++perf.plans;
        next_replan += replan_period;
        if (t0 >= next_path_record - 1e-9) {
          rec.paths.push_back(nav.path());
          next_path_record += o.path_record_period;
        }
      }
      cmd = nav.Control(estimate, rover.Speed(d), control_steps * dt);
      if (cmd.turn_in_place) {
        rover.SetTurnInPlaceCommand(d, cmd.yaw_rate);
      } else {
        rover.SetCommand(d, cmd.speed, cmd.curvature);
      }
      record_recoveries(t0, false);
      const sim::ChassisPose p = rover.Pose(d);
      rec.trajectory.push_back({t0, p.x, p.y, p.z, p.roll * kDegreesPerRadian,
                                p.pitch * kDegreesPerRadian, p.yaw * kDegreesPerRadian,
                                rover.Speed(d), cmd.speed, cmd.speed_limit});
    }

    // Physics.
    if (o.inject_divergence_at_s >= 0 && t0 >= o.inject_divergence_at_s) {
      d->qvel[root_dof] = std::numeric_limits<double>::quiet_NaN();
    }
    sim::StepEvents events;
    {
      StageTimer timer(&perf.physics_s, &perf.physics_cpu_s);
      events = rover.Step(d);
      ++perf.physics_steps;
    }
    if (events.diverged) {  // MuJoCo has reset the state (and the clock): end here
      rec.status = RunStatus::kDiverged;
      rec.time_s = t0 + dt;
      rec.end_reason = "the simulation diverged at t = " + Fixed(rec.time_s, 3) + " s (" +
                       rover.outcome().warnings + ")";
      break;
    }
    const double t1 = d->time - t_start;
    const sim::ChassisPose pose = rover.Pose(d);
    for (const sim::ContactOnset& c : rover.last_onsets()) {
      const bool collision = c.kind == sim::ContactKind::kCollision;
      rec.events.push_back({collision ? EventKind::kCollision : EventKind::kWheelStrike, t1,
                            pose.x, pose.y,
                            GeomName(m, c.rover_geom) + " / " + GeomName(m, c.world_geom)});
    }
    const Eigen::Vector2d xy(pose.x, pose.y);
    rec.distance_m += (xy - last_xy).norm();
    last_xy = xy;
    pose_error.Update(rover.ChassisFrame(d).translation(), revolution_of(t0));

    // Sensing. The lasers due in [t0, t1) are cast from the sensor pose interpolated over the
    // step, on the LiDAR stage's thread while the next step integrates; their points reach the
    // map one step later, with the pose error of the step they were taken in.
    const Eigen::Isometry3d lidar_after = rover.LidarPose(d);
    if (uses_lidar) {
      batch.push_back({t0, t1, lidar_before, lidar_after, pose_error.error(), 0, 0});
      if (static_cast<int>(batch.size()) >= lidar_batch_steps) {
        // The previous batch's points, then this batch's cast starts before they go into
        // the map.
        const bool have = lidar_stage.Collect(&taken_steps, &taken);
        lidar_stage.Submit(std::move(batch));
        batch.clear();
        if (have) ingest_batch();
      }
    }
    lidar_before = lidar_after;

    // Vibration, hazards entered and progress on the true state.
    if (step % vibration_steps == 0) {
      const double vz = d->qvel[root_dof + 2];  // the free joint's world-frame z velocity
      if (step > 0) {
        const double a = (vz - last_vz) / (vibration_steps * dt);
        vib_sum += a * a;
        ++vib_n;
      }
      last_vz = vz;
      const Eigen::Isometry3d frame = rover.ChassisFrame(d);
      for (int k = 0; k < sim::kNumWheels; ++k) {
        const Eigen::Vector2d& w = rover.wheel_positions()[k];
        const Eigen::Vector3d p = frame * Eigen::Vector3d(w.x(), w.y(), 0.0);
        const CellIndex c{AxisIndex(p.x(), cs), AxisIndex(p.y(), cs)};
        if (!hazard.box.Contains(c) || !(hazard.at(c) >= 0.5f)) continue;
        if (hazard_cells.insert({c.i, c.j}).second) {
          rec.events.push_back({EventKind::kHazardEntered, t1, p.x(), p.y(),
                                std::string("wheel_") + sim::kWheelSuffixes[k]});
        }
      }
    }
    while (truth_waypoint < waypoints.size() &&
           (xy - waypoints[truth_waypoint]).norm() <= s.mission.goal_radius) {
      ++truth_waypoint;
    }
    recent.emplace_back(t1, xy);
    while (recent.front().first < t1 - o.stuck_window_s) recent.pop_front();

    const Eigen::Matrix3d rot = rover.ChassisFrame(d).linear();
    if (truth_waypoint == waypoints.size()) {
      rec.status = RunStatus::kGoal;
      rec.reached_goal = true;
      rec.end_reason = "reached the goal";
      done = true;
    } else if (std::acos(std::clamp(rot(2, 2), -1.0, 1.0)) > o.tipover_tilt) {
      rec.status = RunStatus::kTipover;
      rec.end_reason = "tipped over: the chassis tilted more than " +
                       std::to_string(std::lround(o.tipover_tilt * kDegreesPerRadian)) + " deg";
      done = true;
    } else if (t1 >= s.mission.timeout - 1e-9) {
      rec.status = RunStatus::kTimeout;
      rec.end_reason = "the timeout passed";
      done = true;
    } else if (t1 >= o.stuck_window_s && recent.front().first <= t1 - o.stuck_window_s + dt &&
               (xy - recent.front().second).norm() < o.stuck_distance &&
               std::all_of(recent.begin(), recent.end(), [&](const auto& r) {
                 return (r.second - recent.front().second).norm() < o.stuck_distance;
               })) {
      rec.status = RunStatus::kStuck;
      rec.end_reason = "stayed within " + Fixed(o.stuck_distance, 2) + " m for " +
                       Fixed(o.stuck_window_s, 1) + " s (" +
                       (nav.goal_reached() ? "the navigator believes it reached the goal"
                                           : std::string("last plan: ") +
                                                 ToString(nav.last_plan_status())) +
                       ", " + std::to_string(nav.recoveries()) + " recoveries)";
      done = true;
    }
    if (done) rec.time_s = t1;
    if (o.progress && t1 >= next_progress) {
      o.progress(t1, pose.x, pose.y, rover.Speed(d));
      next_progress += 1.0;
    }
  }

  // ---- the outcome ----
  record_recoveries(rec.time_s, true);
  rec.recoveries = nav.recoveries();
  const sim::RoverOutcome& out = rover.outcome();
  rec.collisions = out.collisions;
  rec.wheel_strikes = out.wheel_strikes;
  rec.hazard_cells_entered = static_cast<int>(hazard_cells.size());
  rec.max_roll_deg = out.max_abs_roll * kDegreesPerRadian;
  rec.max_pitch_deg = out.max_abs_pitch * kDegreesPerRadian;
  rec.vibration_rms = vib_n > 0 ? std::sqrt(vib_sum / static_cast<double>(vib_n)) : 0.0;
  rec.mean_speed = rec.time_s > 0 ? rec.distance_m / rec.time_s : 0.0;
  rec.final_yaw_error_deg = pose_error.yaw_error() * kDegreesPerRadian;
  rec.final_position_error_m = pose_error.position_error().norm();
  // The points of the last steps, then the map as it stands at the end.
  if (uses_lidar) {
    if (lidar_stage.Collect(&taken_steps, &taken)) ingest_batch();
    if (!batch.empty()) {  // the steps since the last full batch
      lidar_stage.Submit(std::move(batch));
      if (lidar_stage.Collect(&taken_steps, &taken)) ingest_batch();
    }
    StageTimer timer(&perf.map_update_s, &perf.map_update_cpu_s);
    method->Finish();
  }
  perf.lidar_s = lidar_stage.busy_s();
  perf.lidar_cpu_s = lidar.cast_cpu_s();
  perf.lidar_wait_s = lidar_stage.wait_s();
  if (info.has_map) {
    rec.score = method->Hazard(world.box);
    rec.score_threshold = method->hazard_threshold();
  }
  perf.sim_time_s = rec.time_s;
  perf.lidar_rays = lidar.rays_cast();
  perf.lidar_hits = lidar.hits();
  perf.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  perf.main_cpu_s = sim::ThreadCpuSeconds() - cpu0;
  perf.peak_rss_mb = PeakRssMb();
  return rec;
}

RunRecord RunClosedLoop(const World& world, std::string_view method, const LoopOptions& o) {
  const MethodInfo* info = FindMethod(method);
  if (info == nullptr) {
    throw std::invalid_argument("no terrain method named '" + std::string(method) + "'");
  }
  return RunClosedLoop(world, *info, o);
}

}  // namespace rover::bench
