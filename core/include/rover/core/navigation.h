// The navigation core that the maps drive (docs/algorithms.md §9). The same Navigator serves every
// terrain method; only the speed map differs. It is four parts and the recovery that ties them
// together, each usable alone:
//   rover/core/nav/cost_grid.h       the speed map and the ground driven over (what is known)
//   rover/core/nav/path_planner.h    A* over the cost grid, and the path's shortcuts
//   rover/core/nav/speed_governor.h  the braking envelope over the rover's swept footprint
//   rover/core/nav/path_follower.h   the path, the projection onto it and pure pursuit
// (rover/core/nav/speed_map.h turns a map into the speed map; controller_params.h holds the
// parameters and the rover's geometry they share.)
//
//   rover::Navigator nav(params, footprint, waypoints, goal_radius);
//   nav.MarkDrivenDisc(start, 3.5);                      // the LiDAR's blind zone at the start
//   every map update (10 Hz):   nav.SetSpeedMap(rover::SpeedMapFromRoughness(r, params));
//   every replan_period:        nav.Replan(pose, speed);
//   every control step (20 Hz): nav.MarkDriven(pose); cmd = nav.Control(pose, speed, dt);
//
// Choices this file makes where §9 leaves room (each marked [resolved] below):
//  * Unknown cells. For the speed, an unknown cell is blocked (v = 0) when it lies within the
//    stopping distance D = v^2 / (2 a_brake) + margin of the rover along the path (v: the speed
//    the rover can have by the next step), and v_min beyond it. For the planner it is
//    impassable within D of the rover and costs 1 / unknown_speed s/m elsewhere; and an
//    unknown cell within D + WheelReach() of the rover (one a wheel may touch while the speed
//    rule counts it as blocked) is inflated like a lethal cell, so that no plan puts a wheel on
//    it: otherwise a cell the LiDAR cannot see (a rock's face, a shadow inside the blind circle)
//    beside the way holds the rover at rest in front of it on every replan. Cells the
//    rover's footprint has covered (MarkDriven) and the start disc (MarkDrivenDisc) are known and
//    drivable at v_max unless the map knows them (a map value always wins).
//  * The field's edge. Beyond the terrain there is no ground: no return ever comes from it, so
//    to the unknown rule it is unknown forever, cheap to plan across far away and impassable
//    near. A plan that cuts a corner off the field leads the rover to its edge and holds it
//    there (found by the 30-minute soak: stuck 0.8 m from the edge of a 40 m strip). With
//    SetField, cells off the field are a known wall: blocked, an obstacle, lethal to the
//    planner at any range and inflated like a rock, so no plan comes within the inflation of
//    the edge, the speed rule stops the rover before it, and no recovery backs onto it.
//  * The start. The lowest laser (-30.67 deg from the 2 m mast) first sees the ground about
//    3.4 m from the mast, so at a standing start every cell between the rover's nose and 3.4 m
//    is unknown, and "blocked within the stopping distance" (D = margin = 1 m at rest) would
//    freeze the rover. MarkDrivenDisc(start, 3.5) makes that blind disc driven ground: the rover
//    stood there at the start and the scenario's start area is clear by construction. Beyond
//    3.4 m the first scan sees the ground, so the rover can start. The acceleration limit
//    a_accel (0.5 m/s^2) makes it start slowly (§10: the ground ahead fills in as it moves).
//  * Far blocked cells. From a standing start most cells beyond about 5 m hold one scan line
//    (coverage 0, r = 1 by Eq. 17: blocked) until the rover moves (§10). A planner that trusted
//    them would find no path at the start. So a blocked cell is impassable (and inflated) only
//    within D + block_horizon of the rover; farther, it counts as unknown (cost 1 /
//    unknown_speed), which keeps the planner away from far rocks when the detour is short and
//    lets it replan as the rover comes closer and the cell's estimate firms up. The speed
//    controller always treats blocked cells as blocked.
//  * Robust footprint (§10). A wheel's speed is the k-th smallest cell speed under its ground
//    patch, k = floor(footprint_quantile * n) (0-based) of the n cells the patch overlaps: at
//    most floor(q n) cells of a patch may be slower than the wheel's speed. With q = 0.25 a
//    0.4 m x 0.3 m patch on 0.2 m cells (n >= 4) ignores one noisy cell; a rock covering most of
//    the patch stops it. The chassis outline adds one hard rule: no known blocked cell under it
//    (one with min_blocked_neighbours blocked neighbours: a lone noisy cell is not a rock).
//  * Braking. The speed allowed at the rover because of a constraint w (m/s) at distance s
//    along the path is sqrt(w^2 + 2 a_brake max(0, s - margin - step)), step = half a cell (the
//    sampling step of the path): the rover reaches w with margin (and a sample) to spare. So it
//    stops `margin` before its outline would touch a blocked cell, whatever a_brake is; a larger
//    a_brake brakes later and harder, not closer. The window scanned for known cells is the
//    stopping distance from v_max (fixed), which makes the command monotonic in the map. A
//    path sample's pose heads along the chord between the path points half a wheelbase behind
//    and ahead of it (a rover straddles a polyline corner; it does not pivot on it).
//  * Turning. The speed is also limited to sqrt(max_lateral_accel / kappa) where kappa is the
//    path's mean curvature over the lookahead, with the same braking envelope, and by the
//    commanded curvature itself.
//  * Off the path. The envelope is also taken along the arc the rover drives with the commanded
//    curvature up to the pursuit target (the rover lags a new plan, and turns wider than a
//    sharp corner; beyond the target the path's samples hold), and a new
//    curvature whose arc the rover can no longer stop on (a replan that switched sides of an
//    obstacle) is refused while the previous one, checked the step before, does better: the
//    rover holds its turn and brakes instead of swinging its outline into the obstacle.
//  * The stopping distance in the unknown rule uses v = max(measured, last command + a_accel
//    dt), capped at v_max; the rate limit starts from the previous command (the first call, from
//    measured_speed).
//  * Recovery (the bench's own; §9 has none). A rover held at rest by its braking envelope (or
//    pushing against something it cannot see: commanded but not moving), or with no path, for
//    recovery_wait seconds, recovers:
//      1. it backs up along its own driven track (a stack of the poses it drove; backing up
//         pops them), recovery_distance at most, at recovery_speed, by pure pursuit on the
//         track behind it. Every cell under its outline, at every pose within the stopping
//         distance behind it, must be driven (ground it has covered is known, whatever the map
//         came to say of it: a small rock it rolled over, a noisy cell) or known to the map
//         and not blocked; it never backs into cells it has not seen. Where the track is
//         shorter, it backs straight on under the same rule;
//      2. it stops and replans with what it now knows;
//      3. where the steering allows (RoverFootprint::can_turn_in_place: wheels at
//         +-atan(wheelbase / track) turn the rover about its centre) and the new path leaves
//         at more than 15 deg from its heading, it turns in place toward the path, as far as
//         its outline stays on such cells (checked every 5 deg of the turn);
//      4. it replans again and drives on. The controller's held state (the previous command,
//         which the rate limit starts from, and the previous curvature, which the arc rule
//         compares with) restarts from rest and straight wheels: a reverse leaves no negative
//         command for the rate limit and no reverse-phase curvature for the arc rule to hold.
//    Attempts are counted; recovery_attempts in a row without progress (coming recovery_progress
//    closer to the current waypoint than before the last attempt, or reaching a waypoint) and
//    it recovers no more: the run ends stuck, as without recovery.
#ifndef ROVER_CORE_NAVIGATION_H_
#define ROVER_CORE_NAVIGATION_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/nav/controller_params.h"
#include "rover/core/nav/cost_grid.h"
#include "rover/core/nav/path_follower.h"
#include "rover/core/nav/path_planner.h"
#include "rover/core/nav/speed_governor.h"
#include "rover/core/nav/speed_map.h"
#include "rover/core/raster.h"

namespace rover {

struct NavCommand {
  double speed = 0;        // m/s, commanded (rate-limited); < 0 only while backing up
  double curvature = 0;    // 1/m, signed, > 0 turns left (the circle, whichever way it drives)
  double speed_limit = 0;  // m/s, what the map allows here before rate limiting (diagnostic)
  // Turning in place (recovery): the wheels stand tangent to their circles about the centre
  // and the rover turns at yaw_rate (rad/s, > 0 left; 0 while the wheels are being steered);
  // speed and curvature are then 0.
  bool turn_in_place = false;
  double yaw_rate = 0;
};

// Why a recovery started, and what it did (Navigator::recovery_log).
enum class RecoveryReason { kHeld, kNoPath, kStalled };
const char* ToString(RecoveryReason r);  // "held", "no_path", "stalled"
struct RecoveryRecord {
  int attempt = 0;  // 1, 2, ... in a row without progress
  RecoveryReason reason = RecoveryReason::kHeld;
  int64_t start_step = 0, end_step = -1;  // Control calls (1-based); end -1: still running
  Pose2 start;  // where it started
  double reversed_m = 0;   // backed up, along the way driven
  double turned_rad = 0;   // turned in place, signed
  PlanStatus plan_after = PlanStatus::kNoPath;
};

// Counters for the perf block.
struct NavStats {
  int64_t plans = 0;           // Replan calls that ran a search
  int64_t nodes_expanded = 0;  // A* nodes expanded, in total
  int64_t control_steps = 0;   // Control calls
};

class Navigator {
 public:
  // waypoints in world metres, visited in order; a waypoint counts as reached within goal_radius.
  // Throws std::invalid_argument for bad params, footprint, no waypoint or goal_radius <= 0.
  Navigator(const ControllerParams& params, const RoverFootprint& footprint,
            std::vector<Eigen::Vector2d> waypoints, double goal_radius);

  // `blind` (the blind method): no map; the path is the straight segments from the pose at
  // Replan through the remaining waypoints and the speed is v_max (acceleration-limited, and
  // limited in turns by max_lateral_accel like every method).
  void SetBlind(bool blind);
  // The terrain's extent, world m (CostGrid::SetField): beyond it is a wall, never unknown
  // ground to plan across. Called once, before the first Replan.
  void SetField(const Eigen::AlignedBox2d& field) { grid_.SetField(field); }
  // The current speed map (CostGrid::SetSpeedMap). Called after each map update (10 Hz). Its
  // cell size is the planner's.
  void SetSpeedMap(Raster speed) { grid_.SetSpeedMap(std::move(speed)); }
  // The incremental form (CostGrid::UpdateSpeedMap), after a SetSpeedMap that fixed the box and
  // cell size (e.g. Raster::Unknown over the field before the first map update). Throws
  // std::logic_error without a speed map.
  void UpdateSpeedMap(std::span<const SpeedCell> cells) { grid_.UpdateSpeedMap(cells); }
  // Cells that the rover's outline at `pose` overlaps count as known and drivable from now on
  // (§9: the LiDAR cannot see the ground near its mast), and the pose joins the driven track
  // (the way back of a recovery). Called every control step.
  void MarkDriven(const Pose2& pose);
  // Cells whose centres lie within `radius` of `center` count as driven (the start area).
  void MarkDrivenDisc(const Eigen::Vector2d& center, double radius) {
    grid_.MarkDrivenDisc(center, radius);
  }

  // Plans from `pose` to the current waypoint (advancing waypoints reached) over the cost grid
  // (PathPlanner::Plan); `speed` (m/s) sets the stopping distance of its unknown and blocked
  // rules. The path follower takes the new path.
  PlanStatus Replan(const Pose2& pose, double speed);

  // PathPlanner::set_reference and set_unknown_aware_heuristic; both off by default.
  void set_reference_planner(bool on) { planner_.set_reference(on); }
  void set_unknown_aware_heuristic(bool on) { planner_.set_unknown_aware_heuristic(on); }
  // The last search's cell path and A*'s times along it (PathPlanner::cells and times).
  const std::vector<CellIndex>& plan_cells() const { return planner_.cells(); }
  const std::vector<double>& plan_times() const { return planner_.times(); }

  // Every control step: pure-pursuit steering along the path (PathFollower::PurePursuit),
  // curvature clamped to max_curvature; and the §9 speed of the speed governor (see the file
  // comment), rate-limited by a_accel / a_brake over dt (from the previous command; at the
  // first call, from measured_speed). With no path (kNoPath) or the goal reached it brakes to
  // a stop at a_brake.
  NavCommand Control(const Pose2& pose, double measured_speed, double dt);

  const std::vector<Eigen::Vector2d>& path() const { return follower_.path(); }  // world metres
  int current_waypoint() const { return current_; }
  bool goal_reached() const { return goal_reached_; }
  PlanStatus last_plan_status() const { return status_; }
  NavStats stats() const {
    return {planner_.plans(), planner_.nodes_expanded(), control_steps_};
  }
  const ControllerParams& params() const { return params_; }
  // Recoveries started so far, and what each did (file comment).
  int recoveries() const { return static_cast<int>(recovery_log_.size()); }
  const std::vector<RecoveryRecord>& recovery_log() const { return recovery_log_; }
  bool recovering() const { return phase_ != Phase::kDrive; }

  // The parts, for inspection.
  const CostGrid& cost_grid() const { return grid_; }
  const PathPlanner& planner() const { return planner_; }
  const SpeedGovernor& speed_governor() const { return governor_; }
  const PathFollower& path_follower() const { return follower_; }

  // CostGrid::CellSpeed: the map's value if known, v_max if driven, else NaN (unknown).
  double CellSpeed(CellIndex c) const { return grid_.CellSpeed(c); }
  // SpeedGovernor::FootprintSpeed over the cost grid.
  double FootprintSpeed(const Pose2& pose, double unknown_value) const {
    return governor_.FootprintSpeed(grid_, pose, unknown_value);
  }

 private:
  void AdvanceWaypoints(const Pose2& pose);
  std::vector<Eigen::Vector2d> BlindPath(const Pose2& pose) const;
  // The command of normal driving (pure pursuit and the braking envelope).
  NavCommand DriveControl(const Pose2& pose, double measured_speed, double dt);
  // Recovery: the trigger (after a DriveControl command), and the command while recovering.
  void WatchForRecovery(const Pose2& pose, double measured_speed, const NavCommand& cmd,
                        double dt);
  void StartRecovery(const Pose2& pose, RecoveryReason reason);
  NavCommand RecoveryControl(const Pose2& pose, double measured_speed, double dt);
  void BeginTurnOrFinish(const Pose2& pose);
  void FinishRecovery(const Pose2& pose);

  enum class Phase { kDrive, kReverse, kSettle, kTurn };

  ControllerParams params_;
  RoverFootprint footprint_;
  std::vector<Eigen::Vector2d> waypoints_;
  double goal_radius_ = 0;
  bool blind_ = false;

  // The parts.
  CostGrid grid_;
  PathPlanner planner_;
  SpeedGovernor governor_;
  PathFollower follower_;

  int current_ = 0;
  bool goal_reached_ = false;
  PlanStatus status_ = PlanStatus::kNoPath;
  bool planned_ = false;
  double last_command_ = 0;
  double last_curvature_ = 0;
  int64_t control_steps_ = 0;

  // Recovery state.
  std::vector<Pose2> track_;          // the driven track, a stack (backing up pops it)
  std::vector<size_t> reverse_track_;  // per reverse_path_ vertex: track_ size to keep there
  Phase phase_ = Phase::kDrive;
  double held_s_ = 0, no_path_s_ = 0, stalled_s_ = 0;  // time in each trigger condition
  double phase_s_ = 0;                                 // time in the current phase
  int attempts_in_row_ = 0;
  double best_distance_ = 0;   // closest to the current waypoint while driving, m
  double progress_ref_ = 0;    // best_distance_ when the last attempt started, m
  int progress_waypoint_ = -1;  // current_ when best_distance_ was last reset
  std::vector<Eigen::Vector2d> reverse_path_;  // from the rover back along its track
  std::vector<double> reverse_s_;               // arclength at each vertex
  size_t reverse_seg_ = 0;
  double reverse_target_s_ = 0;  // how far back to go along reverse_path_
  double turn_target_yaw_ = 0;   // rad
  double turn_start_yaw_ = 0;
  std::vector<RecoveryRecord> recovery_log_;
};

}  // namespace rover

#endif  // ROVER_CORE_NAVIGATION_H_
