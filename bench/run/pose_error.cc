#include "rover/bench/run/pose_error.h"

#include <cmath>
#include <numbers>

namespace rover::bench {
namespace {

// A standard normal draw that does not depend on the standard library's distribution code
// (whose algorithm is implementation-defined): Box-Muller on two 53-bit uniforms.
double Gaussian(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

PoseError::PoseError(const scenarios::LocalizationConfig& config, uint64_t seed)
    : config_(config), rng_(seed ^ 0x6c6f63616c697a65ULL) {  // "localize"
  const double angle = 2.0 * std::numbers::pi * static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  drift_direction_ = {std::cos(angle), std::sin(angle)};
  heading_sign_ = (rng_() & 1) ? 1.0 : -1.0;
}

void PoseError::Update(const Eigen::Vector3d& true_position, int64_t revolution) {
  if (has_last_) distance_ += (true_position - last_).head<2>().norm();
  last_ = true_position;
  has_last_ = true;
  if (!active()) return;
  if (revolution != revolution_) {
    revolution_ = revolution;
    for (int k = 0; k < 3; ++k) jitter_position_[k] = config_.position_noise * Gaussian(rng_);
    for (int k = 0; k < 3; ++k) jitter_angles_[k] = config_.attitude_noise * Gaussian(rng_);
  }
  yaw_error_ = heading_sign_ * config_.heading_drift * distance_ + jitter_angles_[2];
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(yaw_error_, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(jitter_angles_[1], Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(jitter_angles_[0], Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  offset_ = jitter_position_;
  offset_.head<2>() += config_.position_drift * distance_ * drift_direction_;
  // E p = R (p - c) + c + offset, c the rover's true position: a rotation about the rover.
  error_.linear() = rotation;
  error_.translation() = true_position + offset_ - rotation * true_position;
}

}  // namespace rover::bench
