// The navigator's speed governor (docs/algorithms.md §9 and the file comment of
// rover/core/navigation.h): how fast the rover may go here, from the cost grid ahead of it.
// A wheel's speed is a quantile of the cell speeds under its ground patch, the chassis outline
// may stand on no known obstacle, and every constraint ahead, along the path and along the arc
// the rover is about to drive, is brought back to the rover through the braking envelope
// sqrt(w^2 + 2 a_brake (s - slack)). The speed is then limited in turns and by the rates.
#ifndef ROVER_CORE_NAV_SPEED_GOVERNOR_H_
#define ROVER_CORE_NAV_SPEED_GOVERNOR_H_

#include <vector>

#include "rover/core/nav/controller_params.h"
#include "rover/core/nav/cost_grid.h"
#include "rover/core/nav/path_follower.h"

namespace rover {

// The k-th smallest of `values` with k = floor(q n) (0-based, clamped to n - 1): the robust
// wheel statistic. `values` is reordered. Empty input gives NaN.
double FootprintQuantile(std::vector<double>& values, double q);

class SpeedGovernor {
 public:
  SpeedGovernor(const ControllerParams& params, const RoverFootprint& footprint);

  // min over wheels of the wheel statistic at `pose`, and 0 if a known obstacle
  // (CostGrid::IsObstacle) lies under the outline; unknown cells count as `unknown_value`
  // (m/s). NaN-free. Not thread-safe (a scratch buffer).
  double FootprintSpeed(const CostGrid& grid, const Pose2& pose, double unknown_value) const;

  // The speed allowed at the rover (m/s) by the footprints along the path ahead of s_proj, out
  // to the stopping distance from v_max, each pose heading along the chord between the path
  // points half a wheelbase behind and ahead of it, and by the path's mean curvature over
  // `lookahead` from each. Unknown cells count as blocked within StoppingDistance(v_ref) and
  // as v_min beyond. `blind`: no map, only the curvature limit.
  double AlongPath(const CostGrid& grid, const PathFollower& path, const Pose2& pose,
                   double s_proj, double lookahead, double v_ref, bool blind) const;
  // The same envelope along the arc of curvature k_arc (1/m) from `pose`, out to the stopping
  // distance from v_ref or arc_to_target, whichever is less.
  double AlongArc(const CostGrid& grid, const Pose2& pose, double k_arc, double arc_to_target,
                  double v_ref, bool blind) const;
  // The command from `limit`, rate-limited from the previous command: within
  // [last - a_brake dt, last + a_accel dt], never below 0.
  double RateLimited(double limit, double last_command, double dt) const;

 private:
  // sqrt(w^2 + 2 a_brake max(0, d - slack)): the speed from which the rover slows to w within
  // d - slack.
  double Envelope(double w, double d, double slack) const;

  ControllerParams params_;
  RoverFootprint footprint_;
  double half_base_ = 0;                 // m, RoverFootprint::HalfWheelbase
  mutable std::vector<double> scratch_;  // FootprintSpeed's cell speeds
};

}  // namespace rover

#endif  // ROVER_CORE_NAV_SPEED_GOVERNOR_H_
