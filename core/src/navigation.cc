#include "rover/core/navigation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "rover/core/param_check.h"
#include "rover/core/units.h"

namespace rover {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Recovery (navigation.h, file comment).
constexpr double kTrackSpacing = 0.1;    // m between the poses kept of the driven track
constexpr double kAtRest = 0.05;         // m/s: below it the rover is at rest
constexpr double kStalledCommand = 0.1;  // m/s: commanded at least this and at rest: stalled
constexpr double kReverseMargin = 0.5;   // m beyond the stopping distance checked backing up
constexpr double kTurnMin = 15.0 * kRadiansPerDegree;  // rad: smaller errors: no turn
constexpr double kTurnStep = 5.0 * kRadiansPerDegree;  // rad between checked headings
constexpr double kTurnDone = 2.0 * kRadiansPerDegree;  // rad: close enough
constexpr double kTurnGain = 1.5;     // 1/s, yaw rate per rad of heading error
constexpr double kSteerSettle = 0.5;  // s with the wheels steering before a turn in place
constexpr double kTurnAim = 1.5;      // m along the new path: the heading to turn to

}  // namespace

const char* ToString(RecoveryReason r) {
  switch (r) {
    case RecoveryReason::kHeld:
      return "held";
    case RecoveryReason::kNoPath:
      return "no_path";
    case RecoveryReason::kStalled:
      return "stalled";
  }
  return "?";
}

// ---- Navigator -------------------------------------------------------------------------------

Navigator::Navigator(const ControllerParams& params, const RoverFootprint& footprint,
                     std::vector<Eigen::Vector2d> waypoints, double goal_radius)
    : params_(params),
      footprint_(footprint),
      waypoints_(std::move(waypoints)),
      goal_radius_(goal_radius),
      grid_(params, footprint),
      planner_(params, footprint),
      governor_(params, footprint) {
  params_.Validate();
  footprint_.Validate();
  if (waypoints_.empty()) throw std::invalid_argument("Navigator: waypoints is empty");
  CheckRangeOpen("Navigator", "goal_radius", goal_radius_, 0.0, 1e6, "m");
}

void Navigator::SetBlind(bool blind) {
  blind_ = blind;
  planned_ = false;
}

void Navigator::MarkDriven(const Pose2& pose) {
  // The driven track (the way back of a recovery) grows while driving, not while recovering.
  if (phase_ == Phase::kDrive &&
      (track_.empty() || std::hypot(pose.x - track_.back().x, pose.y - track_.back().y) >=
                             kTrackSpacing)) {
    track_.push_back(pose);
  }
  grid_.MarkDriven(pose);
}

void Navigator::AdvanceWaypoints(const Pose2& pose) {
  const Eigen::Vector2d p(pose.x, pose.y);
  while (!goal_reached_ && (waypoints_[current_] - p).norm() <= goal_radius_) {
    if (current_ + 1 == static_cast<int>(waypoints_.size())) {
      goal_reached_ = true;
    } else {
      ++current_;
    }
  }
}

std::vector<Eigen::Vector2d> Navigator::BlindPath(const Pose2& pose) const {
  std::vector<Eigen::Vector2d> path;
  path.emplace_back(pose.x, pose.y);
  for (size_t k = current_; k < waypoints_.size(); ++k) path.push_back(waypoints_[k]);
  return path;
}

PlanStatus Navigator::Replan(const Pose2& pose, double speed) {
  planned_ = true;
  AdvanceWaypoints(pose);
  if (goal_reached_) {
    follower_.Clear();
    status_ = PlanStatus::kGoalReached;
  } else if (blind_) {
    follower_.SetPath(BlindPath(pose));
    status_ = PlanStatus::kOk;
  } else {
    std::vector<Eigen::Vector2d> path;
    status_ = planner_.Plan(grid_, pose, speed, waypoints_[current_], goal_radius_, &path);
    follower_.SetPath(std::move(path));  // empty without a path
  }
  return status_;
}

// ---- Recovery --------------------------------------------------------------------------------

void Navigator::WatchForRecovery(const Pose2& pose, double measured_speed, const NavCommand& cmd,
                                 double dt) {
  if (blind_ || params_.recovery_attempts == 0 || goal_reached_) return;
  const ControllerParams& p = params_;
  const double distance = (waypoints_[current_] - Eigen::Vector2d(pose.x, pose.y)).norm();
  if (progress_waypoint_ != current_) {  // a new waypoint: progress
    progress_waypoint_ = current_;
    best_distance_ = distance;
    attempts_in_row_ = 0;
  }
  best_distance_ = std::min(best_distance_, distance);
  if (attempts_in_row_ > 0 && distance < progress_ref_ - p.recovery_progress) {
    attempts_in_row_ = 0;
  }
  const bool at_rest = std::abs(measured_speed) < kAtRest;
  held_s_ = status_ == PlanStatus::kOk && at_rest && cmd.speed_limit < kAtRest ? held_s_ + dt : 0;
  no_path_s_ = status_ == PlanStatus::kNoPath ? no_path_s_ + dt : 0;
  stalled_s_ = status_ == PlanStatus::kOk && at_rest && cmd.speed >= kStalledCommand
                   ? stalled_s_ + dt
                   : 0;
  if (attempts_in_row_ >= p.recovery_attempts) return;
  if (held_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kHeld);
  } else if (no_path_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kNoPath);
  } else if (stalled_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kStalled);
  }
}

void Navigator::StartRecovery(const Pose2& pose, RecoveryReason reason) {
  RecoveryRecord r;
  r.attempt = ++attempts_in_row_;
  r.reason = reason;
  r.start_step = control_steps_;
  r.start = pose;
  recovery_log_.push_back(r);
  progress_ref_ = best_distance_;
  held_s_ = no_path_s_ = stalled_s_ = 0;
  last_command_ = 0;  // it is at rest (or pushing against what holds it): back up from rest

  // The way back: from the rover along its track, newest pose first, then straight on.
  const double want = params_.recovery_distance + params_.lookahead_min;
  reverse_path_.assign(1, Eigen::Vector2d(pose.x, pose.y));
  reverse_track_.assign(1, track_.size());
  double length = 0;
  for (size_t k = track_.size(); k-- > 0 && length < want;) {
    const Eigen::Vector2d q(track_[k].x, track_[k].y);
    const double step = (q - reverse_path_.back()).norm();
    if (step < 0.5 * kTrackSpacing) {
      reverse_track_.back() = k + 1;
      continue;
    }
    length += step;
    reverse_path_.push_back(q);
    reverse_track_.push_back(k + 1);
  }
  if (length < want) {
    const size_t n = reverse_path_.size();
    Eigen::Vector2d dir = n >= 2 ? Eigen::Vector2d(reverse_path_[n - 1] - reverse_path_[n - 2])
                                 : Eigen::Vector2d(-std::cos(pose.yaw), -std::sin(pose.yaw));
    dir.normalize();
    reverse_path_.push_back(reverse_path_.back() + (want - length) * dir);
    reverse_track_.push_back(0);
    length = want;
  }
  reverse_s_ = Arclengths(reverse_path_);
  reverse_seg_ = 0;
  reverse_target_s_ = params_.recovery_distance;
  phase_ = Phase::kReverse;
  phase_s_ = 0;
}

NavCommand Navigator::RecoveryControl(const Pose2& pose, double measured_speed, double dt) {
  const ControllerParams& p = params_;
  RecoveryRecord& rec = recovery_log_.back();
  phase_s_ += dt;
  NavCommand cmd;
  const Eigen::Vector2d pos(pose.x, pose.y);
  if (phase_ == Phase::kReverse) {
    // Where the rover is along the way back (searching on from the last segment).
    const double s_proj = ProjectOntoPolyline(reverse_path_, reverse_s_, pos, kInf, &reverse_seg_);
    rec.reversed_m = std::max(rec.reversed_m, s_proj);
    // The track the rover has backed over is undone.
    for (size_t v = 1; v < reverse_path_.size() && reverse_s_[v] <= s_proj; ++v) {
      track_.resize(std::min(track_.size(), reverse_track_[v]));
    }
    const double remaining = reverse_target_s_ - s_proj;
    bool done = remaining <= 0.02 ||
                phase_s_ > 2.0 * p.recovery_distance / p.recovery_speed + 2.0;  // it cannot move

    // Pure pursuit backward: the circle tangent to the chassis x axis through the target.
    const Eigen::Vector2d target =
        PolylinePoint(reverse_path_, reverse_s_, s_proj + p.lookahead_min);
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    const Eigen::Vector2d rel = target - pos;
    const double lx = c * rel.x() + s * rel.y(), ly = -s * rel.x() + c * rel.y();
    const double d2 = lx * lx + ly * ly;
    double curvature = d2 > 1e-12 ? 2.0 * ly / d2 : 0.0;
    curvature = std::clamp(curvature, -footprint_.max_curvature, footprint_.max_curvature);

    // Only onto known, obstacle-free ground: the outline along the backward arc out to the
    // stopping distance and a margin (no farther than it is to go).
    const double u_now = std::max(0.0, -last_command_);
    const double step = 0.5 * grid_.cell_size();
    const double check = std::min(std::max(remaining, step),
                                  u_now * u_now / (2.0 * p.a_brake) + kReverseMargin);
    for (double d = step; d <= check + 1e-9 && !done; d += step) {
      if (!grid_.KnownAndFree(ArcPose(pose, curvature, -d))) done = true;
    }
    const double limit =
        done ? 0.0
             : std::min(p.recovery_speed, std::sqrt(2.0 * p.a_brake * std::max(0.0, remaining)));
    const double lowest = std::max(0.0, u_now - p.a_brake * dt);
    const double u = std::clamp(limit, lowest, std::max(lowest, u_now + p.a_accel * dt));
    cmd.speed = -u;
    cmd.curvature = curvature;
    cmd.speed_limit = -limit;
    last_command_ = cmd.speed;
    last_curvature_ = curvature;
    if (done) {
      phase_ = Phase::kSettle;
      phase_s_ = 0;
    }
    return cmd;
  }
  if (phase_ == Phase::kSettle) {
    // Brake to rest (backing up, or turning), then replan and turn.
    const double u_now = std::max(0.0, -last_command_);
    const double u = std::max(0.0, u_now - p.a_brake * dt);
    cmd.speed = -u;
    cmd.curvature = last_curvature_;
    last_command_ = cmd.speed;
    if (u == 0 && (std::abs(measured_speed) < kAtRest || phase_s_ > 3.0)) BeginTurnOrFinish(pose);
    return cmd;
  }
  // Phase::kTurn: the wheels are steered first, then the rover turns to the target heading.
  cmd.turn_in_place = true;
  const double error = WrapAngle(turn_target_yaw_ - pose.yaw);
  const double planned = std::abs(WrapAngle(turn_target_yaw_ - turn_start_yaw_));
  if (phase_s_ <= kSteerSettle) return cmd;
  if (std::abs(error) < kTurnDone ||
      phase_s_ > kSteerSettle + 2.0 * planned / p.recovery_turn_rate + 2.0) {
    rec.turned_rad = WrapAngle(pose.yaw - turn_start_yaw_);
    FinishRecovery(pose);
    return cmd;  // yaw_rate 0: the wheels stop
  }
  cmd.yaw_rate = std::clamp(kTurnGain * error, -p.recovery_turn_rate, p.recovery_turn_rate);
  return cmd;
}

void Navigator::BeginTurnOrFinish(const Pose2& pose) {
  Replan(pose, 0.0);
  if (status_ != PlanStatus::kOk || !follower_.followable() || !footprint_.can_turn_in_place) {
    FinishRecovery(pose);
    return;
  }
  // The heading of the new path: toward its point kTurnAim along.
  const Eigen::Vector2d pos(pose.x, pose.y);
  const Eigen::Vector2d aim = PolylinePoint(follower_.path(), follower_.arclengths(), kTurnAim);
  if ((aim - pos).norm() < 0.5 * kTurnAim) {
    FinishRecovery(pose);
    return;
  }
  const double error = WrapAngle(std::atan2(aim.y() - pos.y(), aim.x() - pos.x()) - pose.yaw);
  if (std::abs(error) < kTurnMin) {
    FinishRecovery(pose);
    return;
  }
  // As far toward it as the outline stays on known, obstacle-free cells.
  const double dir = error > 0 ? 1.0 : -1.0;
  double reach = 0;
  for (double a = kTurnStep;; a += kTurnStep) {
    const double to = std::min(a, std::abs(error));
    if (!grid_.KnownAndFree({pose.x, pose.y, pose.yaw + dir * to})) break;
    reach = to;
    if (to >= std::abs(error)) break;
  }
  if (reach < kTurnMin) {
    FinishRecovery(pose);
    return;
  }
  turn_start_yaw_ = pose.yaw;
  turn_target_yaw_ = pose.yaw + dir * reach;
  phase_ = Phase::kTurn;
  phase_s_ = 0;
}

void Navigator::FinishRecovery(const Pose2& pose) {
  RecoveryRecord& rec = recovery_log_.back();
  Replan(pose, 0.0);
  rec.end_step = control_steps_;
  rec.plan_after = status_;
  phase_ = Phase::kDrive;
  // Driving restarts from rest with straight wheels: the rate limit from 0 and the arc rule
  // with no previous curvature to hold (navigation.h, Recovery, step 4).
  last_command_ = 0;
  last_curvature_ = 0;
  held_s_ = no_path_s_ = stalled_s_ = 0;
}

NavCommand Navigator::Control(const Pose2& pose, double measured_speed, double dt) {
  ++control_steps_;
  if (control_steps_ == 1) last_command_ = std::max(0.0, measured_speed);
  if (!planned_) Replan(pose, measured_speed);
  const int before = current_;
  AdvanceWaypoints(pose);
  if (goal_reached_) {
    follower_.Clear();
    status_ = PlanStatus::kGoalReached;
  } else if (current_ != before) {
    Replan(pose, measured_speed);
  }
  if (phase_ != Phase::kDrive) return RecoveryControl(pose, measured_speed, dt);
  const NavCommand cmd = DriveControl(pose, measured_speed, dt);
  WatchForRecovery(pose, measured_speed, cmd, dt);
  return cmd;
}

NavCommand Navigator::DriveControl(const Pose2& pose, double measured_speed, double dt) {
  const ControllerParams& p = params_;
  NavCommand cmd;
  double limit = 0.0;
  double curvature = 0.0;
  if (status_ == PlanStatus::kOk && follower_.followable()) {
    const double s_proj = follower_.Project(Eigen::Vector2d(pose.x, pose.y));
    const double v_now = std::max(measured_speed, last_command_);
    const Steering steer =
        follower_.PurePursuit(pose, s_proj, v_now, p, footprint_.max_curvature);
    curvature = steer.curvature;

    // The speed: the braking envelope over the swept footprint along the path (file comment).
    const double v_ref =
        std::min(p.v_max, std::max(measured_speed, last_command_ + p.a_accel * dt));
    limit = governor_.AlongPath(grid_, follower_, pose, s_proj, steer.lookahead, v_ref, blind_);
    // The same envelope along the arc the rover drives to the pursuit target with this
    // curvature: off the path (a fresh plan, a sharp corner) it still stops before what lies
    // ahead of it.
    double arc = governor_.AlongArc(grid_, pose, curvature, steer.arc_to_target, v_ref, blind_);
    // A new curvature whose arc the rover can no longer stop on (a replan that switched sides
    // of an obstacle) is refused while the previous arc, checked last step, is better: the
    // rover keeps turning as it did and brakes.
    if (control_steps_ > 1 && curvature != last_curvature_ &&
        arc < last_command_ - p.a_brake * dt) {
      const double keep =
          governor_.AlongArc(grid_, pose, last_curvature_, steer.arc_to_target, v_ref, blind_);
      if (keep > arc) {
        arc = keep;
        curvature = last_curvature_;
      }
    }
    limit = std::min(limit, arc);
    // The turn at the rover: v^2 |curvature| <= max_lateral_accel.
    if (std::abs(curvature) > 0) {
      limit = std::min(limit, std::sqrt(p.max_lateral_accel / std::abs(curvature)));
    }
  }
  cmd.speed_limit = limit;
  cmd.speed = governor_.RateLimited(limit, last_command_, dt);
  cmd.curvature = curvature;
  last_command_ = cmd.speed;
  last_curvature_ = curvature;
  return cmd;
}

}  // namespace rover
