#include "rover/core/nav/speed_governor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rover/core/grid_shapes.h"

namespace rover {

double FootprintQuantile(std::vector<double>& values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t n = values.size();
  const size_t k = std::min(n - 1, static_cast<size_t>(std::floor(q * static_cast<double>(n))));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

SpeedGovernor::SpeedGovernor(const ControllerParams& params, const RoverFootprint& footprint)
    : params_(params), footprint_(footprint), half_base_(footprint.HalfWheelbase()) {}

double SpeedGovernor::FootprintSpeed(const CostGrid& grid, const Pose2& pose,
                                     double unknown_value) const {
  const double cs = grid.cell_size();
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  // The chassis outline: no known blocked cell under it.
  bool blocked = false;
  ForEachCellOverlapping(pose.x, pose.y, pose.yaw, footprint_.half_length, footprint_.half_width,
                         cs, [&](CellIndex cell) {
                           if (!blocked && grid.IsObstacle(cell)) blocked = true;
                         });
  if (blocked) return 0.0;
  double w = params_.v_max;
  std::vector<double>& values = scratch_;
  for (const Eigen::Vector2d& wheel : footprint_.wheels) {
    const double wx = pose.x + c * wheel.x() - s * wheel.y();
    const double wy = pose.y + s * wheel.x() + c * wheel.y();
    values.clear();
    ForEachCellOverlapping(wx, wy, pose.yaw, footprint_.wheel_half_length,
                           footprint_.wheel_half_width, cs, [&](CellIndex cell) {
                             const double v = grid.CellSpeed(cell);
                             values.push_back(std::isnan(v) ? unknown_value : v);
                           });
    w = std::min(w, FootprintQuantile(values, params_.footprint_quantile));
  }
  return std::min(w, params_.v_max);
}

double SpeedGovernor::Envelope(double w, double d, double slack) const {
  return std::sqrt(w * w + 2.0 * params_.a_brake * std::max(0.0, d - slack));
}

double SpeedGovernor::AlongPath(const CostGrid& grid, const PathFollower& path,
                                const Pose2& pose, double s_proj, double lookahead, double v_ref,
                                bool blind) const {
  const ControllerParams& p = params_;
  const double step = 0.5 * grid.cell_size();  // the sampling step, m
  const double s_end = path.length();
  const double d_unknown = StoppingDistance(p, v_ref);
  const double d_scan = StoppingDistance(p, p.v_max) + 2.0 * step;
  double limit = p.v_max;
  // Beyond this distance no constraint can lower the limit any more (w >= 0).
  auto beyond_reach = [&](double d) {
    return 2.0 * p.a_brake * std::max(0.0, d - p.margin - step) >= limit * limit;
  };
  const int samples = static_cast<int>(std::ceil(d_scan / step));
  for (int k = 0; k <= samples && limit > 0; ++k) {
    const double d = k * step;
    if (k > 0 && s_proj + d > s_end) break;
    if (beyond_reach(d)) break;
    double yaw = pose.yaw;
    Pose2 q = pose;
    if (k > 0) {
      // On the path, heading along the chord between the points half a wheelbase behind and
      // ahead (as a rover straddles a corner of the polyline, not pivoting about it).
      const Eigen::Vector2d pt = path.PointAt(s_proj + d, &yaw);
      const Eigen::Vector2d ahead = path.PointAt(s_proj + d + half_base_, nullptr);
      const Eigen::Vector2d behind = path.PointAt(s_proj + d - half_base_, nullptr);
      const double straddle = (ahead - behind).squaredNorm() > 1e-12
                                  ? std::atan2(ahead.y() - behind.y(), ahead.x() - behind.x())
                                  : yaw;
      q = {pt.x(), pt.y(), straddle};
    }
    if (!blind) {
      const double w = FootprintSpeed(grid, q, d <= d_unknown ? 0.0 : p.v_min);
      limit = std::min(limit, Envelope(w, d, p.margin + step));
    }
    if (k > 0) {
      // The path's mean curvature over the lookahead from here.
      double yaw2 = 0;
      path.PointAt(s_proj + d + lookahead, &yaw2);
      const double span = std::min(lookahead, s_end - (s_proj + d));
      if (span > step) {
        const double kappa = std::abs(WrapAngle(yaw2 - yaw)) / span;
        if (kappa > 1e-9) {
          limit = std::min(limit, Envelope(std::sqrt(p.max_lateral_accel / kappa), d, step));
        }
      }
    }
  }
  return limit;
}

double SpeedGovernor::AlongArc(const CostGrid& grid, const Pose2& pose, double k_arc,
                               double arc_to_target, double v_ref, bool blind) const {
  const ControllerParams& p = params_;
  double lim = p.v_max;
  if (blind) return lim;
  const double step = 0.5 * grid.cell_size();
  const double d_unknown = StoppingDistance(p, v_ref);
  const double arc_end = std::min(d_unknown, arc_to_target) + 2.0 * step;
  for (int k = 1; k * step <= arc_end && lim > 0; ++k) {
    const double d = k * step;
    if (2.0 * p.a_brake * std::max(0.0, d - p.margin - step) >= lim * lim) break;
    const double w = FootprintSpeed(grid, ArcPose(pose, k_arc, d), d <= d_unknown ? 0.0 : p.v_min);
    lim = std::min(lim, Envelope(w, d, p.margin + step));
  }
  return lim;
}

double SpeedGovernor::RateLimited(double limit, double last_command, double dt) const {
  const double lowest = std::max(0.0, last_command - params_.a_brake * dt);
  return std::clamp(limit, lowest, std::max(lowest, last_command + params_.a_accel * dt));
}

}  // namespace rover
