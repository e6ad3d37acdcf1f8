#include "rover/core/nav/path_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace rover {

std::vector<double> Arclengths(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<double> ss(pts.size(), 0.0);
  for (size_t k = 1; k < pts.size(); ++k) ss[k] = ss[k - 1] + (pts[k] - pts[k - 1]).norm();
  return ss;
}

double ProjectOntoPolyline(const std::vector<Eigen::Vector2d>& pts, const std::vector<double>& ss,
                           const Eigen::Vector2d& pos, double window, size_t* seg) {
  double best = std::numeric_limits<double>::infinity(), s_proj = 0;
  const size_t from = *seg;
  for (size_t k = from; k + 1 < pts.size(); ++k) {
    if (ss[k] > ss[from] + window && k > from) break;
    const Eigen::Vector2d a = pts[k], b = pts[k + 1];
    const double l2 = (b - a).squaredNorm();
    const double u = l2 > 0 ? std::clamp((pos - a).dot(b - a) / l2, 0.0, 1.0) : 0.0;
    const double d = (a + u * (b - a) - pos).norm();
    if (d < best) {
      best = d;
      *seg = k;
      s_proj = ss[k] + u * std::sqrt(l2);
    }
  }
  return s_proj;
}

Eigen::Vector2d PolylinePoint(const std::vector<Eigen::Vector2d>& pts,
                              const std::vector<double>& ss, double s) {
  if (pts.size() == 1) return pts.front();
  s = std::clamp(s, 0.0, ss.back());
  size_t k = static_cast<size_t>(std::upper_bound(ss.begin(), ss.end(), s) - ss.begin());
  k = std::clamp<size_t>(k, 1, pts.size() - 1) - 1;
  const double l = ss[k + 1] - ss[k];
  const double u = l > 0 ? (s - ss[k]) / l : 0.0;
  return pts[k] + u * (pts[k + 1] - pts[k]);
}

void PathFollower::SetPath(std::vector<Eigen::Vector2d> path) {
  path_ = std::move(path);
  path_s_ = Arclengths(path_);
  seg_ = 0;
}

double PathFollower::Project(const Eigen::Vector2d& pos) {
  return ProjectOntoPolyline(path_, path_s_, pos, kProjectionWindow, &seg_);
}

Eigen::Vector2d PathFollower::PointAt(double s, double* heading) const {
  s = std::clamp(s, 0.0, path_s_.back());
  size_t k =
      static_cast<size_t>(std::upper_bound(path_s_.begin(), path_s_.end(), s) - path_s_.begin());
  k = std::clamp<size_t>(k, 1, path_.size() - 1) - 1;
  while (k + 2 < path_.size() && path_s_[k + 1] - path_s_[k] <= 0) ++k;
  const Eigen::Vector2d a = path_[k], b = path_[k + 1];
  const double l = path_s_[k + 1] - path_s_[k];
  const double u = l > 0 ? (s - path_s_[k]) / l : 0.0;
  if (heading != nullptr) *heading = std::atan2(b.y() - a.y(), b.x() - a.x());
  return Eigen::Vector2d(a + u * (b - a));
}

Steering PathFollower::PurePursuit(const Pose2& pose, double s_proj, double v_now,
                                   const ControllerParams& p, double max_curvature) const {
  Steering out;
  const Eigen::Vector2d pos(pose.x, pose.y);
  out.lookahead = p.lookahead_min + p.lookahead_gain * v_now;
  const double tol = std::max(0.05, 0.5 * p.clearance);
  double l = out.lookahead;
  Eigen::Vector2d target = PointAt(s_proj + l, nullptr);
  for (int iter = 0; iter < 20 && l > 0.3; ++iter) {
    double worst = 0;
    const Eigen::Vector2d chord = target - pos;
    const double c2 = chord.squaredNorm();
    for (size_t k = seg_ + 1; k < path_.size() && path_s_[k] < s_proj + l; ++k) {
      const double u = c2 > 0 ? std::clamp((path_[k] - pos).dot(chord) / c2, 0.0, 1.0) : 0.0;
      worst = std::max(worst, (pos + u * chord - path_[k]).norm());
    }
    if (worst <= tol) break;
    l *= 0.7;
    target = PointAt(s_proj + l, nullptr);
  }
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const Eigen::Vector2d rel = target - pos;
  const double lx = c * rel.x() + s * rel.y(), ly = -s * rel.x() + c * rel.y();
  const double d2 = lx * lx + ly * ly;
  double curvature = d2 > 1e-12 ? 2.0 * ly / d2 : 0.0;
  // A target behind the rover: turn toward it as tightly as it can (2 ly / d^2 would be small).
  if (lx < 0) curvature = ly >= 0 ? max_curvature : -max_curvature;
  out.curvature = std::clamp(curvature, -max_curvature, max_curvature);

  // Beyond the target the path's own samples hold (the speed governor).
  const double chord = std::sqrt(d2);
  out.arc_to_target = chord;
  const double k = std::abs(out.curvature);
  if (k > 1e-9 && k * chord <= 2.0) {
    out.arc_to_target = std::max(chord, 2.0 * std::asin(k * chord / 2) / k);
  }
  return out;
}

}  // namespace rover
