// The rover of models/rover.xml inside a compiled scene: wheel commands (Ackermann-style
// four-wheel steering from a curvature or a heading rate, or per wheel), the chassis and LiDAR
// state, and the per-step bookkeeping a run's outcome needs (collision and wheel-strike onsets,
// maximum roll and pitch, MuJoCo warnings and divergence).
//
// Every number (wheel positions and radius, steering limit, top speed) is read from the model,
// so models/rover.xml stays the one place the rover is defined. Angles in radians; world frame
// x east, y north, z up; chassis frame x forward, y left, z up, its origin at the centre of the
// four wheel axles.
#ifndef ROVER_SIM_ROVER_H_
#define ROVER_SIM_ROVER_H_

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "rover/sim/mujoco_model.h"

namespace rover::sim {

inline constexpr int kNumWheels = 4;
// Wheel order everywhere: front left, front right, rear left, rear right (the suffixes of the
// model's names: wheel_fl, steer_fl, drive_fl, ...).
inline constexpr std::array<const char*, kNumWheels> kWheelSuffixes = {"fl", "fr", "rl", "rr"};

struct RoverParams {
  // A contact pair that has been absent this long has ended; touching again is a new onset.
  // Resting contacts flicker on and off between steps, so a single missing step must not count
  // as a new collision.
  double contact_release_s = 0.2;
  // A wheel contact with a rock is a strike when its normal is within this angle of horizontal.
  double strike_max_elevation_deg = 45.0;
};

// Chassis (root body) pose in the world. roll, pitch, yaw are Z-Y-X Euler angles: the chassis
// rotation is Rz(yaw) * Ry(pitch) * Rx(roll).
struct ChassisPose {
  double x = 0, y = 0, z = 0;           // m, the chassis origin
  double roll = 0, pitch = 0, yaw = 0;  // rad; pitch > 0 is nose down
};

struct WheelCommands {
  std::array<double, kNumWheels> speed_mps{};  // rim speed, positive rolls forward
  std::array<double, kNumWheels> steer_rad{};  // positive turns the wheel's heading left
};

// Health of the simulation, worst first kept: it never goes back to kOk.
enum class SimHealth {
  kOk,
  kWarned,    // MuJoCo raised a non-fatal warning (e.g. contact buffer full: contacts dropped)
  kDiverged,  // bad qpos / qvel / qacc: MuJoCo reset the state; the run must end as `diverged`
};
const char* ToString(SimHealth h);

enum class ContactKind { kCollision, kWheelStrike };

// One contact onset of a step: which rover geom touched which world geom.
struct ContactOnset {
  ContactKind kind = ContactKind::kCollision;
  int rover_geom = -1;
  int world_geom = -1;
};

// What one physics step brought.
struct StepEvents {
  int collisions = 0;     // onsets: a rover geom other than a wheel touched a world geom
  // Onsets of wheel-rock contacts with a normal near horizontal: at most one per contact,
  // from the first touch until the wheel has left the rock (a wheel that climbs a rock and
  // rolls off its far edge strikes it once).
  int wheel_strikes = 0;
  bool diverged = false;  // this step diverged (see SimHealth::kDiverged)
};

// Totals since the Rover was made: what run.json's outcome reports.
struct RoverOutcome {
  int collisions = 0;
  int wheel_strikes = 0;
  double max_abs_roll = 0;   // rad
  double max_abs_pitch = 0;  // rad
  SimHealth health = SimHealth::kOk;
  double diverged_at_s = -1;  // simulated time of the divergence, -1 if none
  std::string warnings;       // MuJoCo's warnings, as sim::TakeWarnings words them
  WarningCounts warning_counts{};  // the same, counted per kind (mjWARN_*)
};

class Rover {
 public:
  // Binds to the rover in `m` (root body `rover` with free joint `rover_root`, wheel geoms
  // `wheel_XX`, joints `steer_XX` and `spin_XX`, actuators `drive_XX` and `steer_XX`, site
  // `lidar`). Throws std::invalid_argument naming what is missing or the bad parameter.
  // `m` must outlive the Rover.
  explicit Rover(const mjModel* m, RoverParams params = {});

  // Puts the rover at (x, y) heading `yaw`, level, with the wheel bottoms `drop_m` above
  // `ground_z` (use the highest ground under the wheels, see wheel_positions()), at rest with
  // straight wheels and zero commands, then runs mj_forward. Does not touch the outcome.
  void Place(mjData* d, double x, double y, double yaw, double ground_z,
             double drop_m = 0.01) const;

  // Ackermann-style four-wheel steering: the chassis origin moves at `speed_mps` along the
  // chassis x axis on a circle of signed `curvature_per_m` (> 0 turns left, yaw rate =
  // speed * curvature), about a centre on the chassis y axis, so front and rear wheels steer
  // opposite ways. Each wheel is steered along its own circle and given its own rim speed.
  // |speed| is clamped to the top speed, the curvature to what the steering limit allows, and
  // all speeds are scaled down together if the outer wheels would exceed the top speed.
  WheelCommands Ackermann(double speed_mps, double curvature_per_m) const;
  // Ackermann(speed, curvature) applied to d->ctrl.
  void SetCommand(mjData* d, double speed_mps, double curvature_per_m) const;
  // The same with a heading rate instead: curvature = yaw_rate / speed (0 below 0.05 m/s,
  // since the rover cannot turn on the spot).
  void SetHeadingRateCommand(mjData* d, double speed_mps, double yaw_rate_radps) const;
  // Turning in place about the chassis origin at `yaw_rate_radps` (> 0 turns left): every wheel
  // steered tangent to its circle about the origin, at wheel (x, y) to atan(x / -y) (for the
  // model's wheelbase 1.2 m and track 1.4 m, +-atan(1.2 / 1.4) = +-40.6 deg), its rim at
  // yaw_rate * |(x, y)|, all rims scaled down together if one would exceed the top speed.
  // Throws std::logic_error when can_turn_in_place() is false.
  WheelCommands TurnInPlace(double yaw_rate_radps) const;
  // TurnInPlace(yaw_rate) applied to d->ctrl.
  void SetTurnInPlaceCommand(mjData* d, double yaw_rate_radps) const;
  // Per-wheel speeds and steering angles (clamped by the actuators' ctrl ranges).
  void SetWheelCommands(mjData* d, const WheelCommands& c) const;

  // The chassis state is read from qpos / qvel, so it is current after mj_step (whose xpos,
  // xmat and site_xpos still hold the state before it integrated).
  ChassisPose Pose(const mjData* d) const;
  // T_world_chassis.
  Eigen::Isometry3d ChassisFrame(const mjData* d) const;
  // Signed speed of the chassis origin along the chassis x axis (m/s).
  double Speed(const mjData* d) const;
  // Heading rate (rad/s): the world-z component of the chassis angular velocity.
  double YawRate(const mjData* d) const;
  // T_world_lidar: the `lidar` site's frame (x forward, z up) in the world.
  Eigen::Isometry3d LidarPose(const mjData* d) const;

  // Every geom of the rover (visual ones too), ascending: what the LiDAR must not see.
  const std::vector<int>& geom_ids() const { return geom_ids_; }
  bool IsRoverGeom(int geom) const;
  bool IsWheelGeom(int geom) const;
  // A rock: a world geom that is neither a heightfield nor a plane (the floor).
  bool IsRock(int geom) const;

  // Wheel centres in the chassis frame (m), in kWheelSuffixes order.
  const std::array<Eigen::Vector2d, kNumWheels>& wheel_positions() const { return wheel_xy_; }
  double wheel_radius() const { return wheel_radius_; }
  double max_speed() const { return max_speed_; }          // m/s, of any rim
  double max_steer() const { return max_steer_; }          // rad
  double max_curvature() const { return max_curvature_; }  // 1/m
  // Whether the steering limit lets every wheel stand tangent to its circle about the chassis
  // origin (|atan(x / y)| <= max_steer for each wheel at (x, y)).
  bool can_turn_in_place() const { return can_turn_in_place_; }
  double total_mass() const { return mass_; }              // kg
  int root_body() const { return root_body_; }

  // Call after every mj_step (or use Step): classifies the step's contacts into onsets, tracks
  // roll and pitch, and takes MuJoCo's warnings (sim::TakeWarnings: other code then sees none).
  // Once diverged, it does nothing more: MuJoCo has reset the state.
  StepEvents AfterStep(mjData* d);
  // mj_step then AfterStep.
  StepEvents Step(mjData* d);
  // The onsets of the last AfterStep.
  const std::vector<ContactOnset>& last_onsets() const { return onsets_; }
  const RoverOutcome& outcome() const { return outcome_; }

 private:
  // A rover geom and a world geom in contact (or apart for less than the release time).
  struct ActivePair {
    int rover_geom, world_geom;
    int64_t last_step;    // the last step they touched
    bool struck = false;  // a wheel-rock pair whose strike has been counted
  };
  // Records that the pair touches in step `step_`; sets *onset if the contact is new.
  ActivePair& Touch(int rover_geom, int world_geom, bool* onset);

  const mjModel* m_;
  RoverParams params_;
  int root_body_ = -1;
  int root_qpos_ = -1, root_qvel_ = -1;
  int lidar_site_ = -1;
  std::array<int, kNumWheels> wheel_geom_{}, drive_act_{}, steer_act_{};
  std::array<Eigen::Vector2d, kNumWheels> wheel_xy_;
  double wheel_radius_ = 0, max_speed_ = 0, max_steer_ = 0, max_curvature_ = 0, mass_ = 0;
  bool can_turn_in_place_ = false;
  std::vector<int> geom_ids_;
  std::vector<char> is_rover_geom_, is_wheel_geom_;
  double strike_max_normal_z_ = 0;
  int64_t release_steps_ = 1;

  int64_t step_ = 0;
  std::vector<ActivePair> active_;
  std::vector<ContactOnset> onsets_;
  RoverOutcome outcome_;
};

}  // namespace rover::sim

#endif  // ROVER_SIM_ROVER_H_
