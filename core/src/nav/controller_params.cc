#include "rover/core/nav/controller_params.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rover/core/param_check.h"

namespace rover {

void ControllerParams::Validate() const {
  const char* s = "ControllerParams";
  CheckRangeOpen(s, "kappa", kappa, 0.0, 100.0, "");
  CheckRangeOpen(s, "v_max", v_max, 0.0, 10.0, "m/s");
  CheckRangeOpen(s, "v_min", v_min, 0.0, 10.0, "m/s");
  if (!(v_min < v_max)) {
    std::ostringstream m;
    m << s << ".v_min = " << v_min << " m/s is out of range: expected v_min < v_max = " << v_max
      << " m/s";
    throw std::invalid_argument(m.str());
  }
  CheckRangeOpen(s, "r_stop", r_stop, 0.0, 1.0, "");
  CheckRangeOpen(s, "a_brake", a_brake, 0.0, 20.0, "m/s^2");
  CheckRangeOpen(s, "a_accel", a_accel, 0.0, 20.0, "m/s^2");
  CheckRange(s, "margin", margin, 0.0, 100.0, "m");
  CheckRange(s, "footprint_quantile", footprint_quantile, 0.0, 1.0, "");
  CheckRangeOpen(s, "replan_period", replan_period, 0.0, 0.5, "s");
  CheckRangeOpen(s, "lookahead_min", lookahead_min, 0.0, 100.0, "m");
  CheckRange(s, "lookahead_gain", lookahead_gain, 0.0, 100.0, "s");
  CheckRange(s, "clearance", clearance, 0.0, 10.0, "m");
  CheckRangeOpen(s, "unknown_speed", unknown_speed, 0.0, 10.0, "m/s");
  CheckRange(s, "block_horizon", block_horizon, 0.0, 1e4, "m");
  CheckRangeOpen(s, "max_lateral_accel", max_lateral_accel, 0.0, 100.0, "m/s^2");
  CheckRange(s, "min_blocked_neighbours", min_blocked_neighbours, 0, 8, "cells");
  CheckRangeOpen(s, "recovery_wait", recovery_wait, 0.0, 60.0, "s");
  CheckRange(s, "recovery_attempts", recovery_attempts, 0, 100, "attempts");
  CheckRangeOpen(s, "recovery_distance", recovery_distance, 0.0, 20.0, "m");
  CheckRangeOpen(s, "recovery_speed", recovery_speed, 0.0, 3.0, "m/s");
  CheckRangeOpen(s, "recovery_turn_rate", recovery_turn_rate, 0.0, 2.0, "rad/s");
  CheckRangeOpen(s, "recovery_progress", recovery_progress, 0.0, 100.0, "m");
}

void RoverFootprint::Validate() const {
  const char* s = "RoverFootprint";
  CheckRangeOpen(s, "wheel_half_length", wheel_half_length, 0.0, 100.0, "m");
  CheckRangeOpen(s, "wheel_half_width", wheel_half_width, 0.0, 100.0, "m");
  CheckRangeOpen(s, "half_length", half_length, 0.0, 100.0, "m");
  CheckRangeOpen(s, "half_width", half_width, 0.0, 100.0, "m");
  CheckRangeOpen(s, "max_curvature", max_curvature, 0.0, 1e3, "1/m");
  for (size_t k = 0; k < wheels.size(); ++k) {
    const std::string name = "wheels[" + std::to_string(k) + "]";
    CheckRange(s, name + ".x", wheels[k].x(), -half_length, half_length, "m");
    CheckRange(s, name + ".y", wheels[k].y(), -half_width, half_width, "m");
  }
}

double RoverFootprint::WheelReach() const {
  double r = 0;
  for (const Eigen::Vector2d& w : wheels) {
    r = std::max(r, std::hypot(std::abs(w.x()) + wheel_half_length,
                               std::abs(w.y()) + wheel_half_width));
  }
  return r;
}

double RoverFootprint::HalfWheelbase() const {
  double half_base = 0;
  for (const Eigen::Vector2d& w : wheels) half_base = std::max(half_base, std::abs(w.x()));
  return half_base;
}

double StoppingDistance(const ControllerParams& p, double v) {
  return v * v / (2.0 * p.a_brake) + p.margin;
}

Pose2 ArcPose(const Pose2& p, double k, double d) {
  if (!(std::abs(k) > 1e-9)) return {p.x + std::cos(p.yaw) * d, p.y + std::sin(p.yaw) * d, p.yaw};
  const double yaw = p.yaw + k * d;
  return {p.x + (std::sin(yaw) - std::sin(p.yaw)) / k, p.y - (std::cos(yaw) - std::cos(p.yaw)) / k,
          yaw};
}

double WrapAngle(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

}  // namespace rover
