#include "rover/core/units.h"
#include "rover/sim/rover.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "rover/sim/mujoco_model.h"
#include "rover/sim/wheel_contact.h"

namespace rover::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

int Require(const mjModel* m, mjtObj type, const std::string& name, const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw std::invalid_argument("the model has no rover " + std::string(what) + " named '" +
                                name + "' (see models/rover.xml)");
  }
  return id;
}

}  // namespace

const char* ToString(SimHealth h) {
  switch (h) {
    case SimHealth::kOk:
      return "ok";
    case SimHealth::kWarned:
      return "warned";
    case SimHealth::kDiverged:
      return "diverged";
  }
  return "?";
}

Rover::Rover(const mjModel* m, RoverParams params) : m_(m), params_(params) {
  if (m == nullptr) throw std::invalid_argument("Rover: no model");
  // The wheel collider's dispatcher is in MuJoCo's table (and this links it into every program
  // that simulates the rover).
  if (!WheelContactInstalled()) {
    throw std::logic_error("Rover: MuJoCo's cylinder-heightfield entry is not sim/wheel_contact's");
  }
  if (!(params.contact_release_s >= 0)) {
    throw std::invalid_argument("RoverParams.contact_release_s must be >= 0, got " +
                                std::to_string(params.contact_release_s));
  }
  if (!(params.strike_max_elevation_deg >= 0 && params.strike_max_elevation_deg <= 90)) {
    throw std::invalid_argument("RoverParams.strike_max_elevation_deg must be in [0, 90], got " +
                                std::to_string(params.strike_max_elevation_deg));
  }
  root_body_ = Require(m, mjOBJ_BODY, "rover", "root body");
  const int root_joint = Require(m, mjOBJ_JOINT, "rover_root", "free joint");
  if (m->jnt_type[root_joint] != mjJNT_FREE || m->jnt_bodyid[root_joint] != root_body_ ||
      m->body_parentid[root_body_] != 0) {
    throw std::invalid_argument(
        "the rover's joint 'rover_root' must be the free joint of body 'rover', a child of the "
        "world");
  }
  root_qpos_ = m->jnt_qposadr[root_joint];
  root_qvel_ = m->jnt_dofadr[root_joint];
  lidar_site_ = Require(m, mjOBJ_SITE, "lidar", "site");

  max_speed_ = std::numeric_limits<double>::infinity();
  max_steer_ = std::numeric_limits<double>::infinity();
  for (int w = 0; w < kNumWheels; ++w) {
    const std::string s = kWheelSuffixes[w];
    wheel_geom_[w] = Require(m, mjOBJ_GEOM, "wheel_" + s, "wheel geom");
    drive_act_[w] = Require(m, mjOBJ_ACTUATOR, "drive_" + s, "drive actuator");
    steer_act_[w] = Require(m, mjOBJ_ACTUATOR, "steer_" + s, "steering actuator");
    const int steer_joint = Require(m, mjOBJ_JOINT, "steer_" + s, "steering joint");
    Require(m, mjOBJ_JOINT, "spin_" + s, "wheel spin joint");
    if (m->geom_type[wheel_geom_[w]] != mjGEOM_CYLINDER) {
      throw std::invalid_argument("rover geom 'wheel_" + s + "' must be a cylinder");
    }
    // The wheel centre at rest, in the chassis frame: the module body's offset (the wheel
    // bodies below it sit at its origin).
    const int module = m->geom_bodyid[wheel_geom_[w]];
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int b = module; b != root_body_; b = m->body_parentid[b]) {
      if (b == 0) throw std::invalid_argument("wheel_" + s + " is not part of body 'rover'");
      p += Eigen::Vector3d(m->body_pos[3 * b], m->body_pos[3 * b + 1], m->body_pos[3 * b + 2]);
    }
    wheel_xy_[w] = p.head<2>();
    wheel_radius_ = std::max(wheel_radius_, m->geom_size[3 * wheel_geom_[w]]);
    // A drive's ctrl is the rim speed (gear = wheel radius), so its range is the top speed.
    max_speed_ = std::min({max_speed_, std::abs(m->actuator_ctrlrange[2 * drive_act_[w]]),
                           std::abs(m->actuator_ctrlrange[2 * drive_act_[w] + 1])});
    if (m->jnt_limited[steer_joint]) {
      max_steer_ = std::min({max_steer_, std::abs(m->jnt_range[2 * steer_joint]),
                             std::abs(m->jnt_range[2 * steer_joint + 1])});
    }
    if (m->actuator_ctrllimited[steer_act_[w]]) {
      max_steer_ = std::min({max_steer_, std::abs(m->actuator_ctrlrange[2 * steer_act_[w]]),
                             std::abs(m->actuator_ctrlrange[2 * steer_act_[w] + 1])});
    }
  }
  if (!std::isfinite(max_speed_) || !std::isfinite(max_steer_) || max_steer_ >= kPi / 2) {
    throw std::invalid_argument(
        "the rover's drive actuators need a ctrl range and its steering a limit below 90 deg");
  }
  // The largest curvature that keeps every wheel within the steering limit: wheel (x, y)
  // steers to atan(k |x| / (1 - k y)) on the inside of the turn.
  max_curvature_ = std::numeric_limits<double>::infinity();
  const double tan_max = std::tan(max_steer_);
  for (const Eigen::Vector2d& p : wheel_xy_) {
    max_curvature_ =
        std::min(max_curvature_, tan_max / (std::abs(p.x()) + std::abs(p.y()) * tan_max));
  }
  // Turning in place: a wheel at (x, y) moves along (-y, x); its steering angle is that
  // direction's, folded into (-90, 90] deg, so |angle| = atan(|x| / |y|).
  can_turn_in_place_ = true;
  for (const Eigen::Vector2d& p : wheel_xy_) {
    if (p.norm() == 0 || std::atan2(std::abs(p.x()), std::abs(p.y())) > max_steer_ + 1e-12) {
      can_turn_in_place_ = false;
    }
  }

  is_rover_geom_.assign(m->ngeom, 0);
  is_wheel_geom_.assign(m->ngeom, 0);
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->body_rootid[m->geom_bodyid[g]] == root_body_) {
      is_rover_geom_[g] = 1;
      geom_ids_.push_back(g);
    }
  }
  for (int g : wheel_geom_) is_wheel_geom_[g] = 1;
  for (int b = 0; b < m->nbody; ++b) {
    if (m->body_rootid[b] == root_body_) mass_ += m->body_mass[b];
  }
  strike_max_normal_z_ = std::sin(params.strike_max_elevation_deg * kRadiansPerDegree);
  release_steps_ = std::max<int64_t>(1, std::llround(params.contact_release_s / m->opt.timestep));
}

bool Rover::IsRoverGeom(int geom) const {
  return geom >= 0 && geom < m_->ngeom && is_rover_geom_[geom];
}

bool Rover::IsWheelGeom(int geom) const {
  return geom >= 0 && geom < m_->ngeom && is_wheel_geom_[geom];
}

bool Rover::IsRock(int geom) const {
  return geom >= 0 && geom < m_->ngeom && !is_rover_geom_[geom] &&
         m_->geom_type[geom] != mjGEOM_HFIELD && m_->geom_type[geom] != mjGEOM_PLANE;
}

void Rover::Place(mjData* d, double x, double y, double yaw, double ground_z,
                  double drop_m) const {
  // Every joint of the rover back to its reference position (suspension, steering, spin).
  for (int j = 0; j < m_->njnt; ++j) {
    if (m_->body_rootid[m_->jnt_bodyid[j]] != root_body_) continue;
    const int n = m_->jnt_type[j] == mjJNT_FREE ? 7 : m_->jnt_type[j] == mjJNT_BALL ? 4 : 1;
    const int nv = m_->jnt_type[j] == mjJNT_FREE ? 6 : m_->jnt_type[j] == mjJNT_BALL ? 3 : 1;
    const int qa = m_->jnt_qposadr[j], va = m_->jnt_dofadr[j];
    for (int k = 0; k < n; ++k) d->qpos[qa + k] = m_->qpos0[qa + k];
    for (int k = 0; k < nv; ++k) d->qvel[va + k] = 0;
  }
  mjtNum* q = d->qpos + root_qpos_;
  q[0] = x;
  q[1] = y;
  q[2] = ground_z + wheel_radius_ + drop_m;
  q[3] = std::cos(0.5 * yaw);
  q[4] = 0;
  q[5] = 0;
  q[6] = std::sin(0.5 * yaw);
  for (int w = 0; w < kNumWheels; ++w) {
    d->ctrl[drive_act_[w]] = 0;
    d->ctrl[steer_act_[w]] = 0;
  }
  mj_forward(m_, d);
}

WheelCommands Rover::Ackermann(double speed_mps, double curvature_per_m) const {
  const double v = std::clamp(speed_mps, -max_speed_, max_speed_);
  const double k = std::clamp(curvature_per_m, -max_curvature_, max_curvature_);
  WheelCommands c;
  double fastest = 0;
  for (int w = 0; w < kNumWheels; ++w) {
    // Rotation about the centre (0, 1/k) at yaw rate v k moves the wheel at (x, y) with
    // velocity v (1 - k y, k x): its heading and rim speed follow.
    const double ux = 1.0 - k * wheel_xy_[w].y();
    const double uy = k * wheel_xy_[w].x();
    c.steer_rad[w] = std::atan2(uy, ux);  // ux > 0: max_curvature_ keeps the centre outside
    c.speed_mps[w] = v * std::hypot(ux, uy);
    fastest = std::max(fastest, std::abs(c.speed_mps[w]));
  }
  if (fastest > max_speed_) {
    for (double& s : c.speed_mps) s *= max_speed_ / fastest;
  }
  return c;
}

void Rover::SetCommand(mjData* d, double speed_mps, double curvature_per_m) const {
  SetWheelCommands(d, Ackermann(speed_mps, curvature_per_m));
}

void Rover::SetHeadingRateCommand(mjData* d, double speed_mps, double yaw_rate_radps) const {
  const double curvature = std::abs(speed_mps) < 0.05 ? 0.0 : yaw_rate_radps / speed_mps;
  SetCommand(d, speed_mps, curvature);
}

WheelCommands Rover::TurnInPlace(double yaw_rate_radps) const {
  if (!can_turn_in_place_) {
    throw std::logic_error("the rover's steering limit does not allow turning in place");
  }
  WheelCommands c;
  double fastest = 0;
  for (int w = 0; w < kNumWheels; ++w) {
    const Eigen::Vector2d& p = wheel_xy_[w];
    // Velocity of the wheel centre: yaw_rate * (-y, x). Steer along (-y, x) or its opposite,
    // whichever is within +-90 deg of the chassis x axis, and roll that way.
    double angle = std::atan2(p.x(), -p.y());
    double sign = 1.0;
    if (angle > kPi / 2) {
      angle -= kPi;
      sign = -1.0;
    } else if (angle <= -kPi / 2) {
      angle += kPi;
      sign = -1.0;
    }
    c.steer_rad[w] = angle;
    c.speed_mps[w] = sign * yaw_rate_radps * p.norm();
    fastest = std::max(fastest, std::abs(c.speed_mps[w]));
  }
  if (fastest > max_speed_) {
    for (double& s : c.speed_mps) s *= max_speed_ / fastest;
  }
  return c;
}

void Rover::SetTurnInPlaceCommand(mjData* d, double yaw_rate_radps) const {
  SetWheelCommands(d, TurnInPlace(yaw_rate_radps));
}

void Rover::SetWheelCommands(mjData* d, const WheelCommands& c) const {
  for (int w = 0; w < kNumWheels; ++w) {
    d->ctrl[drive_act_[w]] = c.speed_mps[w];
    d->ctrl[steer_act_[w]] = c.steer_rad[w];
  }
}

Eigen::Isometry3d Rover::ChassisFrame(const mjData* d) const {
  // From qpos rather than xpos / xmat: mj_step leaves those at the state before it integrated.
  const mjtNum* q = d->qpos + root_qpos_;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
  T.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  return T;
}

ChassisPose Rover::Pose(const mjData* d) const {
  const Eigen::Isometry3d T = ChassisFrame(d);
  const Eigen::Matrix3d& r = T.linear();
  ChassisPose pose;
  pose.x = T.translation().x();
  pose.y = T.translation().y();
  pose.z = T.translation().z();
  pose.roll = std::atan2(r(2, 1), r(2, 2));
  pose.pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  pose.yaw = std::atan2(r(1, 0), r(0, 0));
  return pose;
}

double Rover::Speed(const mjData* d) const {
  // A free joint's linear velocity is the body origin's, in the world frame.
  const mjtNum* v = d->qvel + root_qvel_;
  return ChassisFrame(d).linear().col(0).dot(Eigen::Vector3d(v[0], v[1], v[2]));
}

double Rover::YawRate(const mjData* d) const {
  // A free joint's angular velocity is in the body frame: rotate it into the world.
  const mjtNum* w = d->qvel + root_qvel_ + 3;
  return ChassisFrame(d).linear().row(2).dot(Eigen::Vector3d(w[0], w[1], w[2]));
}

Eigen::Isometry3d Rover::LidarPose(const mjData* d) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (m_->site_bodyid[lidar_site_] == root_body_) {
    // Fixed to the chassis: compose with the current chassis pose (see ChassisFrame).
    const mjtNum* p = m_->site_pos + 3 * lidar_site_;
    const mjtNum* q = m_->site_quat + 4 * lidar_site_;
    T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    T.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    return ChassisFrame(d) * T;
  }
  const mjtNum* p = d->site_xpos + 3 * lidar_site_;
  const mjtNum* r = d->site_xmat + 9 * lidar_site_;
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
  return T;
}

Rover::ActivePair& Rover::Touch(int rover_geom, int world_geom, bool* onset) {
  for (ActivePair& a : active_) {
    if (a.rover_geom == rover_geom && a.world_geom == world_geom) {
      *onset = step_ - a.last_step > release_steps_;
      if (*onset) a.struck = false;
      a.last_step = step_;
      return a;
    }
  }
  *onset = true;
  return active_.emplace_back(ActivePair{rover_geom, world_geom, step_, false});
}

StepEvents Rover::AfterStep(mjData* d) {
  StepEvents events;
  onsets_.clear();
  if (outcome_.health == SimHealth::kDiverged) {
    events.diverged = true;
    return events;
  }
  ++step_;
  const bool bad = d->warning[mjWARN_BADQPOS].number > 0 ||
                   d->warning[mjWARN_BADQVEL].number > 0 ||
                   d->warning[mjWARN_BADQACC].number > 0;
  const std::string warnings = TakeWarnings(d, &outcome_.warning_counts);
  if (!warnings.empty()) {
    if (!outcome_.warnings.empty()) outcome_.warnings += "; ";
    outcome_.warnings += "t=" + std::to_string(static_cast<double>(step_) * m_->opt.timestep) +
                         " s: " + warnings;
    outcome_.health = std::max(outcome_.health, SimHealth::kWarned);
  }
  if (bad) {
    // MuJoCo has already reset the state: nothing of this step is worth classifying.
    outcome_.health = SimHealth::kDiverged;
    outcome_.diverged_at_s = static_cast<double>(step_) * m_->opt.timestep;
    events.diverged = true;
    return events;
  }

  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if (con.exclude != 0) continue;  // in the margin's gap: not touching
    int rover_geom = con.geom1, world_geom = con.geom2;
    if (!is_rover_geom_[rover_geom]) std::swap(rover_geom, world_geom);
    if (!is_rover_geom_[rover_geom] || is_rover_geom_[world_geom]) continue;
    if (!is_wheel_geom_[rover_geom]) {
      bool onset = false;
      Touch(rover_geom, world_geom, &onset);
      if (onset) {
        ++events.collisions;
        onsets_.push_back({ContactKind::kCollision, rover_geom, world_geom});
      }
    } else if (IsRock(world_geom)) {
      bool onset = false;
      ActivePair& pair = Touch(rover_geom, world_geom, &onset);
      if (!pair.struck && std::abs(con.frame[2]) <= strike_max_normal_z_) {
        pair.struck = true;
        ++events.wheel_strikes;
        onsets_.push_back({ContactKind::kWheelStrike, rover_geom, world_geom});
      }
    }
  }
  // Forget pairs long gone so the list stays as short as the live contacts.
  std::erase_if(active_,
                [&](const ActivePair& a) { return step_ - a.last_step > release_steps_; });

  outcome_.collisions += events.collisions;
  outcome_.wheel_strikes += events.wheel_strikes;
  const ChassisPose pose = Pose(d);
  outcome_.max_abs_roll = std::max(outcome_.max_abs_roll, std::abs(pose.roll));
  outcome_.max_abs_pitch = std::max(outcome_.max_abs_pitch, std::abs(pose.pitch));
  return events;
}

StepEvents Rover::Step(mjData* d) {
  mj_step(m_, d);
  return AfterStep(d);
}

}  // namespace rover::sim
