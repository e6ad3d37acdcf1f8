// The navigator's path follower: the planned polyline with its arclengths, the rover's
// projection onto it, and pure-pursuit steering toward a point one lookahead along it, the
// lookahead shortened until the chord stays near the path (no corner cutting into inflated
// cells). It knows nothing of the map; the speed governor decides how fast.
#ifndef ROVER_CORE_NAV_PATH_FOLLOWER_H_
#define ROVER_CORE_NAV_PATH_FOLLOWER_H_

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "rover/core/nav/controller_params.h"

namespace rover {

// Arclengths (m) along the polyline pts, 0 at the first vertex.
std::vector<double> Arclengths(const std::vector<Eigen::Vector2d>& pts);
// The arclength of the point of the polyline pts (cumulative arclengths ss) nearest to pos,
// searching the segments from *seg on (those starting at most `window` m beyond *seg's start);
// *seg becomes the nearest one's (the first of equals).
double ProjectOntoPolyline(const std::vector<Eigen::Vector2d>& pts, const std::vector<double>& ss,
                           const Eigen::Vector2d& pos, double window, size_t* seg);
// The point at arclength s along the polyline pts (cumulative arclengths ss), clamped to it.
Eigen::Vector2d PolylinePoint(const std::vector<Eigen::Vector2d>& pts,
                              const std::vector<double>& ss, double s);

// What pure pursuit commands.
struct Steering {
  double curvature = 0;  // 1/m, > 0 left, clamped to the rover's max_curvature
  double lookahead = 0;  // m, the full lookahead (before any shortening)
  // m, the length of the pursuit arc from the rover to its target (the chord when the clamp
  // keeps the arc from reaching it).
  double arc_to_target = 0;
};

class PathFollower {
 public:
  // The projection searches this far (m) ahead of the last segment it found.
  static constexpr double kProjectionWindow = 10.0;

  // A new path (world metres); the projection starts again from its first segment.
  void SetPath(std::vector<Eigen::Vector2d> path);
  void Clear() { SetPath({}); }

  const std::vector<Eigen::Vector2d>& path() const { return path_; }
  const std::vector<double>& arclengths() const { return path_s_; }
  // A path with at least one segment to follow.
  bool followable() const { return path_.size() >= 2; }
  double length() const { return path_s_.empty() ? 0.0 : path_s_.back(); }
  // The segment the last projection found.
  size_t segment() const { return seg_; }

  // The arclength of the rover's position on the path, searching forward from the segment of
  // the last projection over kProjectionWindow. The path must be followable.
  double Project(const Eigen::Vector2d& pos);
  // The point at arclength s (clamped to the path), and in *heading (if not null) the heading
  // of its segment (zero-length segments skipped), rad.
  Eigen::Vector2d PointAt(double s, double* heading) const;

  // Pure pursuit from `pose` at arclength s_proj (Project's), driving at v_now m/s: the target
  // is lookahead = lookahead_min + lookahead_gain v_now along the path, the lookahead shortened
  // by 0.7 (to 0.3 m at least) until every path vertex within it lies within
  // max(0.05, clearance / 2) of the chord; a target behind the rover turns it as tightly as it
  // can.
  Steering PurePursuit(const Pose2& pose, double s_proj, double v_now, const ControllerParams& p,
                       double max_curvature) const;

 private:
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> path_s_;  // arclength at each vertex, m
  size_t seg_ = 0;              // segment of the last projection
};

}  // namespace rover

#endif  // ROVER_CORE_NAV_PATH_FOLLOWER_H_
