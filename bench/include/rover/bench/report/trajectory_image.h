// The trajectory of a closed-loop run drawn over a map panel (docs/outputs.md, `run`'s
// trajectory.png): the path coloured by speed, the start, waypoints and goal, the planned
// paths, and the run's events (collisions, wheel strikes, hazard cells entered).
#ifndef ROVER_BENCH_REPORT_TRAJECTORY_IMAGE_H_
#define ROVER_BENCH_REPORT_TRAJECTORY_IMAGE_H_

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "rover/bench/report/map_image.h"
#include "rover/core/raster.h"

namespace rover::bench {

// One control step of the run (a row of trajectory.csv): time in s, world position in m,
// speed and commanded speed in m/s.
struct TrajectorySample {
  double t = 0.0;
  double x = 0.0;
  double y = 0.0;
  double speed = 0.0;
  double commanded_speed = 0.0;
};

// Where something happened during the run (world m).
struct RunEventMark {
  double x = 0.0;
  double y = 0.0;
  enum Kind { kCollision, kWheelStrike, kHazardEntered, kRecovery } kind = kCollision;
};

struct TrajectoryOverlay {
  std::vector<TrajectorySample> samples;
  std::vector<RunEventMark> events;
  std::vector<Eigen::Vector2d> waypoints;  // world m; the goal is the last
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  double goal_radius = 1.5;  // m, drawn as a ring around the goal
  double max_speed = 3.0;    // m/s, the top of the speed colour bar (faster is clamped)
  std::vector<std::vector<Eigen::Vector2d>> planned_paths;  // optional, drawn thin and grey
};

// The speed ramp of the trajectory, for t = speed / max_speed in [0, 1] (clamped, NaN as 0):
// deep blue (stopped) through violet to magenta (top speed), apart from the maps' red, yellow,
// green and grey.
cv::Vec3b SpeedColor(float t);

// Colours of the event marks (BGR).
inline const cv::Vec3b kCollisionColor(0, 0, 230);      // red
inline const cv::Vec3b kWheelStrikeColor(0, 140, 255);  // orange

// A panel (RenderLayerPanel of `map` with `style`) with the trajectory drawn on it: a polyline
// with a dark outline, each sample's half of its two segments in SpeedColor(speed /
// max_speed), a speed colour bar (0 .. max_speed m/s) and the marks' key in a second legend
// column, the start as a white disc, intermediate waypoints as small diamonds, the goal as a
// ring of goal_radius, collisions as bold red X marks, wheel strikes as orange triangles,
// hazard entries as small black dots, planned paths as thin grey lines, and a caption line
// with the counts of each event, the distance driven and the time. Everything is clipped to
// the map's pixels (points outside it and non-finite points draw nothing); huge maps are
// reduced as RenderLayerPanel does. `layout` receives RenderLayerPanel's layout (the map's
// rect in this panel). Throws std::invalid_argument as RenderLayerPanel does, and on a
// max_speed that is not positive or a negative goal_radius.
cv::Mat RenderTrajectoryPanel(const rover::Raster& map, const PanelStyle& style,
                              const TrajectoryOverlay& overlay, PanelLayout* layout = nullptr);

// World metres -> panel pixel coordinates (continuous: pixel (c, r) covers [c, c + 1) x
// [r, r + 1), so the pixel holding the point is (floor(x), floor(y))) of a panel of `raster`
// whose map RenderLayerPanel put at `layout`. A cell's centre maps to the centre of its block
// of cell_pixels^2 pixels; with cells_per_pixel = k > 1, the centre of a k x k block of cells
// (as RenderLayerPanel reduces them, from the north-west corner) maps to its pixel's centre.
cv::Point2d WorldToPanel(const PanelLayout& layout, const rover::Raster& raster, double x,
                         double y);

}  // namespace rover::bench

#endif  // ROVER_BENCH_REPORT_TRAJECTORY_IMAGE_H_
