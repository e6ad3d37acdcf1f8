// The pose the maps are built from: the true pose plus the scenario's localization errors
// (scenarios::LocalizationConfig). The error is a rigid motion E of the world with
// T_estimated = E * T_true, so a LiDAR point p seen from the true pose is mapped at E * p: a
// heading error swings the map about the rover, an attitude error tilts the ground it sees.
#ifndef ROVER_BENCH_RUN_POSE_ERROR_H_
#define ROVER_BENCH_RUN_POSE_ERROR_H_

#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "rover/scenarios/scenario.h"

namespace rover::bench {

class PoseError {
 public:
  // Every draw derives from `seed`: the drift direction and sign once, then one jitter per
  // LiDAR revolution.
  PoseError(const scenarios::LocalizationConfig& config, uint64_t seed);

  bool active() const { return config_.active(); }

  // Call once per physics step with the true chassis position (m, world) and the index of the
  // LiDAR revolution the step belongs to (a new index redraws the jitter). Accumulates the
  // distance travelled in the horizontal plane.
  void Update(const Eigen::Vector3d& true_position, int64_t revolution);

  // E: the world motion from true to estimated (identity when inactive).
  const Eigen::Isometry3d& error() const { return error_; }
  double distance_travelled() const { return distance_; }
  // The current yaw error (rad) and horizontal position error (m), for reports.
  double yaw_error() const { return yaw_error_; }
  Eigen::Vector2d position_error() const { return offset_.head<2>(); }

 private:
  scenarios::LocalizationConfig config_;
  std::mt19937_64 rng_;
  Eigen::Vector2d drift_direction_ = Eigen::Vector2d::UnitX();
  double heading_sign_ = 1.0;
  int64_t revolution_ = -1;
  Eigen::Vector3d jitter_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d jitter_angles_ = Eigen::Vector3d::Zero();  // roll, pitch, yaw (rad)
  bool has_last_ = false;
  Eigen::Vector3d last_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  // E moves the rover's position by this
  double distance_ = 0.0;
  double yaw_error_ = 0.0;
  Eigen::Isometry3d error_ = Eigen::Isometry3d::Identity();
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_RUN_POSE_ERROR_H_
