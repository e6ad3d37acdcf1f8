#include "rover/bench/run/closed_loop.h"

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

#include "rover/bench/common/format.h"
#include "rover/bench/common/input_error.h"
#include "rover/bench/common/interrupt.h"
#include "rover/bench/common/scenario_setup.h"
#include "rover/bench/run/lidar_stage.h"
#include "rover/bench/run/pose_error.h"
#include "rover/core/navigation.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/core/units.h"
#include "rover/sim/lidar.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/ray_caster.h"
#include "rover/sim/rover.h"
#include "rover/sim/scene.h"

namespace rover::bench {
namespace {

using Clock = std::chrono::steady_clock;

// The start area taken as known and drivable: the lowest laser (-30.67 deg from the 2 m mast)
// first meets flat ground 3.4 m from the mast, so a rover that has just been put down knows
// nothing of the ground between its nose and there, and never will: those cells stay inside
// the blind circle as it drives toward them. Unknown cells within the stopping distance are
// blocked (docs/algorithms.md#unknown-ground), so without this the rover could not start. The
// disc is the blind circle on flat ground around the mast plus this much (cells at its edge
// catch too few points to be known). Cells the map knows keep the map's verdict
// (Navigator::CellSpeed).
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

namespace {

// One run as an object whose stages each fit on a screen: Settle, then per physics step
// Control (with Plan at the replan rate), Physics, Sense (the LiDAR stage; its points reach
// Map one batch later) and Score (the true state against the truth and the end conditions),
// then Finish. The order of the stages within a step is the loop's contract: the same order,
// the same run, bit for bit.
class ClosedLoop {
 public:
  ClosedLoop(const World& world, const MethodInfo& info, const LoopOptions& o);
  RunRecord Run();

 private:
  bool Settle();
  void Control(int64_t step, double t0);
  void Plan(const Pose2& estimate, double t0);
  bool Physics(double t0);  // false: the simulation diverged (rec_ says so)
  void Sense(double t0, double t1);
  void MapStep(const LidarStep& step);  // one step's points, and the update a revolution
  void MapTaken();                      // every step of the batch the stage handed back
  void Score(int64_t step, double t1);
  void RecordRecoveries(double t, bool run_ended);
  void RecordMujoco();  // run.json's "mujoco" block, on every way a run ends
  void Finish();
  int64_t RevolutionOf(double t) const {
    return static_cast<int64_t>(std::floor(t * rate_hz_ + 1e-9));
  }

  const World& world_;
  const scenarios::Scenario& s_;
  const MethodInfo& info_;
  const LoopOptions& o_;
  Clock::time_point wall0_;
  double cpu0_;
  RunRecord rec_;
  LoopPerf& perf_;

  // The world in MuJoCo.
  sim::Scene scene_;
  const mjModel* m_;
  sim::DataPtr data_;
  mjData* d_;
  sim::Rover& rover_;
  double dt_;
  int root_dof_;
  double t_start_ = 0;

  // Sensing and mapping.
  bool uses_lidar_;
  std::optional<sim::SceneCaster> caster_;
  std::optional<sim::Lidar> lidar_;
  std::unique_ptr<TerrainMethod> method_;
  PoseError pose_error_;
  std::optional<LidarStage> lidar_stage_;
  int lidar_batch_steps_ = 1;
  std::vector<LidarStep> batch_, taken_steps_;
  std::vector<sim::LidarPoint> taken_;
  std::vector<Point> map_points_;
  std::vector<SpeedCell> speed_cells_;
  bool speed_map_started_ = false;
  double rate_hz_;
  int64_t revolution_ = 0;  // the revolution being filled
  Eigen::Isometry3d lidar_before_;
  // For observe_frame: the points of the revolution being filled and of the last complete one.
  std::vector<Point> revolution_points_, last_revolution_points_;
  bool map_changed_ = true;
  double next_frame_ = 0.0;
  RoverFootprint footprint_;

  // Navigation.
  std::vector<Eigen::Vector2d> waypoints_;
  std::optional<Navigator> nav_;
  NavCommand cmd_;
  int control_steps_ = 1;
  double next_replan_ = 0.0, next_path_record_ = 0.0, next_progress_ = 1.0;
  size_t recoveries_recorded_ = 0;
  std::vector<double> recovery_start_t_;

  // Scoring on the true state.
  std::set<std::pair<int64_t, int64_t>> hazard_cells_;
  size_t truth_waypoint_ = 0;  // the next waypoint on the true track
  int vibration_steps_ = 1;
  double last_vz_ = 0.0, vib_sum_ = 0.0;
  int64_t vib_n_ = 0;
  std::deque<std::pair<double, Eigen::Vector2d>> recent_;  // (t, true xy) for the stuck test
  Eigen::Vector2d last_xy_;
  bool done_ = false;
};

ClosedLoop::ClosedLoop(const World& world, const MethodInfo& info, const LoopOptions& o)
    : world_(world),
      s_(world.scenario),
      info_(info),
      o_(o),
      wall0_(Clock::now()),
      cpu0_(sim::ThreadCpuSeconds()),
      perf_(rec_.perf),
      scene_(sim::LoadScene(world.terrain, SceneParamsFor(world.scenario))),
      m_(scene_.model.get()),
      data_(sim::MakeData(m_)),
      d_(data_.get()),
      rover_(*scene_.rover),
      dt_(m_->opt.timestep),
      root_dof_(m_->jnt_dofadr[m_->body_jntadr[rover_.root_body()]]),
      uses_lidar_(info.uses_points),
      pose_error_(world.scenario.localization, world.scenario.seed),
      rate_hz_(world.scenario.lidar.rate_hz) {
  rec_.scenario = s_.name;
  rec_.method = info.name;
  rec_.seed = s_.seed;
  rec_.t_opt = OptimalTime(StraightLength(s_), s_.rover.max_speed);
}

bool ClosedLoop::Settle() {
  rover_.SetCommand(d_, 0.0, 0.0);
  for (int k = 0, n = static_cast<int>(std::lround(o_.settle_s / dt_)); k < n; ++k) {
    if (rover_.Step(d_).diverged) {
      rec_.status = RunStatus::kDiverged;
      rec_.end_reason = "the simulation diverged while the rover settled";
      return false;
    }
  }
  t_start_ = d_->time;

  // Sensing and mapping: the caster sees the settled world.
  caster_.emplace(m_, d_, LidarCasterParams());
  lidar_.emplace(LidarParamsFor(s_, uses_lidar_ ? o_.lidar_threads : 1));
  method_ = MakeMethod(info_, MethodContextFor(s_, info_, &world_.truth));

  // Navigation.
  for (const scenarios::Waypoint& w : s_.mission.waypoints) waypoints_.emplace_back(w.x, w.y);
  footprint_ = FootprintOf(rover_);
  nav_.emplace(s_.controller, footprint_, waypoints_, s_.mission.goal_radius);
  nav_->SetBlind(!info_.has_map);
  // The field's edge is a wall to the planner and the speed rule (navigation.h).
  {
    const double cs = s_.map.cell_size;
    const CellBox& f = world_.box;
    nav_->SetField(Eigen::AlignedBox2d(
        Eigen::Vector2d(static_cast<double>(f.i_min) * cs, static_cast<double>(f.j_min) * cs),
        Eigen::Vector2d(static_cast<double>(f.i_max) * cs, static_cast<double>(f.j_max) * cs)));
  }
  // The planner's unknown-aware heuristic (navigation.h): plans of the same time, A* expanding
  // the cells along the way instead of most of an unknown field. Measured: every run.json,
  // trajectory.csv and events.csv of the CI suite, marscape roughness and PTA and the 240 m
  // marscape identical to the distance heuristic's.
  nav_->set_unknown_aware_heuristic(true);
  // A method that does not use points knows its map from the start (the oracle).
  if (info_.has_map && !uses_lidar_) nav_->SetSpeedMap(method_->SpeedMap(world_.box));
  {
    const Eigen::Vector3d mast = rover_.LidarPose(d_).translation();
    const double height = mast.z() - world_.terrain.GroundHeight(mast.x(), mast.y());
    const double blind = height / std::tan(-sim::Hdl32eElevation(0));
    nav_->MarkDrivenDisc(mast.head<2>(), blind + kStartKnownMargin);
  }

  control_steps_ = std::max(1, static_cast<int>(std::lround(o_.control_period / dt_)));
  vibration_steps_ = std::max(1, static_cast<int>(std::lround(o_.vibration_period / dt_)));
  lidar_before_ = rover_.LidarPose(d_);
  last_xy_ = Eigen::Vector2d(rover_.Pose(d_).x, rover_.Pose(d_).y);
  perf_.setup_s = std::chrono::duration<double>(Clock::now() - wall0_).count();
  lidar_stage_.emplace(&*lidar_, &*caster_, uses_lidar_ && o_.pipeline_lidar);
  lidar_batch_steps_ = std::max(1, static_cast<int>(std::lround(o_.lidar_batch_period / dt_)));
  return true;
}

// Control at its rate, from the estimated pose.
void ClosedLoop::Control(int64_t step, double t0) {
  if (step % control_steps_ != 0) return;
  const Eigen::Isometry3d chassis = rover_.ChassisFrame(d_);
  StageTimer timer(&perf_.control_s);
  const Pose2 estimate = ToPose2(pose_error_.error() * chassis);
  nav_->MarkDriven(estimate);
  if (t0 >= next_replan_ - 1e-9) Plan(estimate, t0);
  cmd_ = nav_->Control(estimate, rover_.Speed(d_), control_steps_ * dt_);
  if (cmd_.turn_in_place) {
    rover_.SetTurnInPlaceCommand(d_, cmd_.yaw_rate);
  } else {
    rover_.SetCommand(d_, cmd_.speed, cmd_.curvature);
  }
  RecordRecoveries(t0, false);
  const sim::ChassisPose p = rover_.Pose(d_);
  rec_.trajectory.push_back({t0, p.x, p.y, p.z, p.roll * kDegreesPerRadian,
                             p.pitch * kDegreesPerRadian, p.yaw * kDegreesPerRadian,
                             rover_.Speed(d_), cmd_.speed, cmd_.speed_limit});
}

void ClosedLoop::Plan(const Pose2& estimate, double t0) {
  StageTimer plan_timer(&perf_.planner_s, &perf_.planner_cpu_s);
  nav_->Replan(estimate, rover_.Speed(d_));
  ++perf_.plans;
  next_replan_ += s_.controller.replan_period;
  if (t0 >= next_path_record_ - 1e-9) {
    rec_.paths.push_back(nav_->path());
    next_path_record_ += o_.path_record_period;
  }
}

bool ClosedLoop::Physics(double t0) {
  if (o_.inject_mujoco_error_at_s >= 0 && t0 >= o_.inject_mujoco_error_at_s) {
    mju_error("injected error (LoopOptions::inject_mujoco_error_at_s)");
  }
  if (o_.inject_divergence_at_s >= 0 && t0 >= o_.inject_divergence_at_s) {
    d_->qvel[root_dof_] = std::numeric_limits<double>::quiet_NaN();
  }
  sim::StepEvents events;
  {
    StageTimer timer(&perf_.physics_s, &perf_.physics_cpu_s);
    events = rover_.Step(d_);
    ++perf_.physics_steps;
  }
  if (events.diverged) {  // MuJoCo has reset the state (and the clock): end here
    rec_.status = RunStatus::kDiverged;
    rec_.time_s = t0 + dt_;
    rec_.end_reason = "the simulation diverged at t = " + Fixed(rec_.time_s, 3) + " s (" +
                      rover_.outcome().warnings + ")";
    return false;
  }
  const double t1 = d_->time - t_start_;
  const sim::ChassisPose pose = rover_.Pose(d_);
  for (const sim::ContactOnset& c : rover_.last_onsets()) {
    const bool collision = c.kind == sim::ContactKind::kCollision;
    rec_.events.push_back({collision ? EventKind::kCollision : EventKind::kWheelStrike, t1,
                           pose.x, pose.y,
                           GeomName(m_, c.rover_geom) + " / " + GeomName(m_, c.world_geom)});
  }
  const Eigen::Vector2d xy(pose.x, pose.y);
  rec_.distance_m += (xy - last_xy_).norm();
  last_xy_ = xy;
  pose_error_.Update(rover_.ChassisFrame(d_).translation(), RevolutionOf(t0));
  return true;
}

// The lasers due in [t0, t1) are cast from the sensor pose interpolated over the step, on the
// LiDAR stage's threads while the next steps integrate; a batch's points reach the map one
// batch later, with the pose error of the step they were taken in.
void ClosedLoop::Sense(double t0, double t1) {
  const Eigen::Isometry3d lidar_after = rover_.LidarPose(d_);
  if (uses_lidar_) {
    batch_.push_back({t0, t1, lidar_before_, lidar_after, pose_error_.error(), 0, 0});
    if (static_cast<int>(batch_.size()) >= lidar_batch_steps_) {
      // The previous batch's points, then this batch's cast starts before they go into the
      // map.
      const bool have = lidar_stage_->Collect(&taken_steps_, &taken_);
      lidar_stage_->Submit(std::move(batch_));
      batch_.clear();
      if (have) MapTaken();
    }
  }
  lidar_before_ = lidar_after;
}

// One step's points into the map (with that step's pose error); then, when that step
// completed a revolution, the map update and the navigator's new speed cells.
void ClosedLoop::MapStep(const LidarStep& step) {
  {
    StageTimer timer(&perf_.map_ingest_s, &perf_.map_ingest_cpu_s);
    map_points_.clear();
    for (size_t k = step.begin; k < step.end; ++k) {
      const sim::LidarPoint& q = taken_[k];
      Eigen::Vector3d v(q.x, q.y, q.z);
      if (pose_error_.active()) v = step.pose_error * v;
      map_points_.push_back({v.x(), v.y(), v.z(), q.t});
    }
    method_->AddPoints(map_points_);
    perf_.map_points += static_cast<int64_t>(map_points_.size());
    if (o_.observe_frame) {
      revolution_points_.insert(revolution_points_.end(), map_points_.begin(), map_points_.end());
    }
  }
  const int64_t rev = RevolutionOf(step.t1);
  if (rev == revolution_) return;
  revolution_ = rev;
  if (o_.observe_frame) {
    std::swap(last_revolution_points_, revolution_points_);
    revolution_points_.clear();
    map_changed_ = true;
  }
  // The speed map of the whole field, kept up to date cell by cell: only the cells the
  // method's update names can have a new speed (TerrainMethod::ChangedSpeeds). Before the
  // first update every cell is unknown.
  if (!speed_map_started_) {
    nav_->SetSpeedMap(Raster::Unknown(world_.box, s_.map.cell_size));
    speed_map_started_ = true;
  }
  {
    StageTimer timer(&perf_.map_update_s, &perf_.map_update_cpu_s);
    method_->Update();
    ++perf_.map_updates;
  }
  StageTimer timer(&perf_.speed_map_s, &perf_.speed_map_cpu_s);
  speed_cells_.clear();
  method_->ChangedSpeeds(world_.box, &speed_cells_);
  nav_->UpdateSpeedMap(speed_cells_);
}

void ClosedLoop::MapTaken() {
  for (const LidarStep& step : taken_steps_) MapStep(step);
}

// Each recovery of the navigator as an event at its start, written once it has ended (or
// when the run ends with it under way).
void ClosedLoop::RecordRecoveries(double t, bool run_ended) {
  const std::vector<RecoveryRecord>& log = nav_->recovery_log();
  while (recovery_start_t_.size() < log.size()) recovery_start_t_.push_back(t);
  while (recoveries_recorded_ < log.size()) {
    const RecoveryRecord& r = log[recoveries_recorded_];
    if (r.end_step < 0 && !run_ended) break;
    std::string what = "attempt " + std::to_string(r.attempt) + " (" + ToString(r.reason) +
                       "): backed up " + Fixed(r.reversed_m, 2) + " m, turned " +
                       Fixed(r.turned_rad * kDegreesPerRadian, 0) + " deg, ";
    what += r.end_step < 0 ? std::string("under way when the run ended")
                           : std::string("then plan ") + ToString(r.plan_after);
    rec_.events.push_back({EventKind::kRecovery, recovery_start_t_[recoveries_recorded_],
                           r.start.x, r.start.y, what});
    ++recoveries_recorded_;
  }
}

// Vibration, hazards entered, progress and the end conditions, on the true state.
void ClosedLoop::Score(int64_t step, double t1) {
  const sim::ChassisPose pose = rover_.Pose(d_);
  const Eigen::Vector2d xy(pose.x, pose.y);
  if (step % vibration_steps_ == 0) {
    const double vz = d_->qvel[root_dof_ + 2];  // the free joint's world-frame z velocity
    if (step > 0) {
      const double a = (vz - last_vz_) / (vibration_steps_ * dt_);
      vib_sum_ += a * a;
      ++vib_n_;
    }
    last_vz_ = vz;
    const Raster& hazard = world_.truth.hazard;
    const double cs = s_.map.cell_size;
    const Eigen::Isometry3d frame = rover_.ChassisFrame(d_);
    for (int k = 0; k < sim::kNumWheels; ++k) {
      const Eigen::Vector2d& w = rover_.wheel_positions()[k];
      const Eigen::Vector3d p = frame * Eigen::Vector3d(w.x(), w.y(), 0.0);
      const CellIndex c{AxisIndex(p.x(), cs), AxisIndex(p.y(), cs)};
      if (!hazard.box.Contains(c) || !(hazard.at(c) >= 0.5f)) continue;
      if (hazard_cells_.insert({c.i, c.j}).second) {
        rec_.events.push_back({EventKind::kHazardEntered, t1, p.x(), p.y(),
                               std::string("wheel_") + sim::kWheelSuffixes[k]});
      }
    }
  }
  while (truth_waypoint_ < waypoints_.size() &&
         (xy - waypoints_[truth_waypoint_]).norm() <= s_.mission.goal_radius) {
    ++truth_waypoint_;
  }
  recent_.emplace_back(t1, xy);
  while (recent_.front().first < t1 - o_.stuck_window_s) recent_.pop_front();

  const Eigen::Matrix3d rot = rover_.ChassisFrame(d_).linear();
  if (truth_waypoint_ == waypoints_.size()) {
    rec_.status = RunStatus::kGoal;
    rec_.reached_goal = true;
    rec_.end_reason = "reached the goal";
    done_ = true;
  } else if (std::acos(std::clamp(rot(2, 2), -1.0, 1.0)) > o_.tipover_tilt) {
    rec_.status = RunStatus::kTipover;
    rec_.end_reason = "tipped over: the chassis tilted more than " +
                      std::to_string(std::lround(o_.tipover_tilt * kDegreesPerRadian)) + " deg";
    done_ = true;
  } else if (t1 >= s_.mission.timeout - 1e-9) {
    rec_.status = RunStatus::kTimeout;
    rec_.end_reason = "the timeout passed";
    done_ = true;
  } else if (t1 >= o_.stuck_window_s && recent_.front().first <= t1 - o_.stuck_window_s + dt_ &&
             (xy - recent_.front().second).norm() < o_.stuck_distance &&
             std::all_of(recent_.begin(), recent_.end(), [&](const auto& r) {
               return (r.second - recent_.front().second).norm() < o_.stuck_distance;
             })) {
    rec_.status = RunStatus::kStuck;
    rec_.end_reason = "stayed within " + Fixed(o_.stuck_distance, 2) + " m for " +
                      Fixed(o_.stuck_window_s, 1) + " s (" +
                      (nav_->goal_reached() ? "the navigator believes it reached the goal"
                                            : std::string("last plan: ") +
                                                  ToString(nav_->last_plan_status())) +
                      ", " + std::to_string(nav_->recoveries()) + " recoveries)";
    done_ = true;
  }
  if (done_) rec_.time_s = t1;
  if ((o_.progress || o_.observe_method) && t1 >= next_progress_) {
    if (o_.progress) o_.progress(t1, pose.x, pose.y, rover_.Speed(d_));
    if (o_.observe_method) o_.observe_method(t1, *method_);
    next_progress_ += 1.0;
  }
  if (o_.observe_frame && t1 >= next_frame_ - 1e-9) {
    LoopFrame f;
    f.t = t1;
    f.x = pose.x, f.y = pose.y, f.yaw = pose.yaw;
    f.half_length = footprint_.half_length, f.half_width = footprint_.half_width;
    f.speed = rover_.Speed(d_), f.commanded_speed = cmd_.speed, f.speed_limit = cmd_.speed_limit;
    f.method = info_.has_map ? method_.get() : nullptr;
    f.map_changed = map_changed_;
    f.revolution = last_revolution_points_;
    f.path = nav_->path();
    o_.observe_frame(f);
    map_changed_ = false;
    next_frame_ += o_.frame_period;
  }
}

// The outcome, the points of the last steps and the map as it stands at the end.
void ClosedLoop::RecordMujoco() {
  rec_.mujoco_warnings = rover_.outcome().warning_counts;
  rec_.max_contacts = d_->maxuse_con;
  rec_.nconmax = m_->nconmax;
  rec_.max_constraints = d_->maxuse_efc;
  rec_.njmax = m_->njmax;
}

void ClosedLoop::Finish() {
  RecordRecoveries(rec_.time_s, true);
  rec_.recoveries = nav_->recoveries();
  const sim::RoverOutcome& out = rover_.outcome();
  RecordMujoco();
  rec_.collisions = out.collisions;
  rec_.wheel_strikes = out.wheel_strikes;
  rec_.hazard_cells_entered = static_cast<int>(hazard_cells_.size());
  rec_.max_roll_deg = out.max_abs_roll * kDegreesPerRadian;
  rec_.max_pitch_deg = out.max_abs_pitch * kDegreesPerRadian;
  rec_.vibration_rms = vib_n_ > 0 ? std::sqrt(vib_sum_ / static_cast<double>(vib_n_)) : 0.0;
  rec_.mean_speed = rec_.time_s > 0 ? rec_.distance_m / rec_.time_s : 0.0;
  rec_.final_yaw_error_deg = pose_error_.yaw_error() * kDegreesPerRadian;
  rec_.final_position_error_m = pose_error_.position_error().norm();
  if (uses_lidar_) {
    if (lidar_stage_->Collect(&taken_steps_, &taken_)) MapTaken();
    if (!batch_.empty()) {  // the steps since the last full batch
      lidar_stage_->Submit(std::move(batch_));
      if (lidar_stage_->Collect(&taken_steps_, &taken_)) MapTaken();
    }
  }
  {
    StageTimer timer(&perf_.map_update_s, &perf_.map_update_cpu_s);
    method_->Finish();
  }
  perf_.lidar_s = lidar_stage_->busy_s();
  perf_.lidar_cpu_s = lidar_->cast_cpu_s();
  perf_.lidar_wait_s = lidar_stage_->wait_s();
  if (info_.has_map) {
    rec_.score = method_->Hazard(world_.box);
    rec_.score_threshold = method_->hazard_threshold();
  }
  perf_.sim_time_s = rec_.time_s;
  perf_.lidar_rays = lidar_->rays_cast();
  perf_.lidar_hits = lidar_->hits();
  perf_.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0_).count();
  perf_.main_cpu_s = sim::ThreadCpuSeconds() - cpu0_;
  perf_.peak_rss_mb = PeakRssMb();
}

RunRecord ClosedLoop::Run() {
  try {
    if (!Settle()) {
      RecordMujoco();
      return std::move(rec_);
    }
  } catch (const sim::MujocoError& e) {  // while settling: nothing else ran
    rec_.status = RunStatus::kError;
    rec_.end_reason = e.what();
    RecordMujoco();
    return std::move(rec_);
  }
  try {
    for (int64_t step = 0; !done_; ++step) {
      // Ctrl-C or SIGTERM (rover/bench/common/interrupt.h): the run ends here, unwritten.
      ThrowIfInterrupted("the runs in progress were stopped and are not written");
      const double t0 = d_->time - t_start_;
      Control(step, t0);
      if (!Physics(t0)) break;
      const double t1 = d_->time - t_start_;
      Sense(t0, t1);
      Score(step, t1);
    }
  } catch (const sim::MujocoError& e) {
    // The state MuJoCo left is not to be stepped again: the run ends here, as `error`.
    rec_.status = RunStatus::kError;
    rec_.time_s = d_->time - t_start_;
    rec_.end_reason = e.what();
  }
  Finish();
  return std::move(rec_);
}

}  // namespace

RunRecord RunClosedLoop(const World& world, const MethodInfo& info, const LoopOptions& o) {
  ClosedLoop loop(world, info, o);
  return loop.Run();
}

RunRecord RunClosedLoop(const World& world, std::string_view method, const LoopOptions& o) {
  const MethodInfo* info = FindMethod(method);
  if (info == nullptr) {
    throw std::invalid_argument("no terrain method named '" + std::string(method) + "'");
  }
  return RunClosedLoop(world, *info, o);
}

}  // namespace rover::bench
