// The navigator's parameters and the geometry its parts share: ControllerParams
// (docs/algorithms.md §9, the planner and the path follower; the scenario's `controller`
// section), the rover's footprint and a planar pose. Every part of rover/core/navigation.h reads
// these.
#ifndef ROVER_CORE_NAV_CONTROLLER_PARAMS_H_
#define ROVER_CORE_NAV_CONTROLLER_PARAMS_H_

#include <Eigen/Core>
#include <array>

namespace rover {

// Parameters of docs/algorithms.md §9, the planner and the path follower. Files name them
// `controller.<name>` (scenarios/params_table.cc, scenarios/FORMAT.md).
struct ControllerParams {
  double kappa = 1.0;    // speed-map exponent: v(r) = v_min + (v_max - v_min) (1 - r)^kappa, > 0
  double v_min = 0.2;    // m/s, speed on the roughest drivable cell and on unknown ground
  double v_max = 3.0;    // m/s, speed on a smooth cell (K-Rex top speed); a scenario defaults it
                         //   to rover.max_speed and requires v_min < v_max <= rover.max_speed
  double r_stop = 0.9;   // roughness at and above which a cell is blocked (v = 0), in (0, 1]
  double a_brake = 1.0;  // m/s^2, braking limit; stopping distance = v^2 / (2 a_brake) + margin
  double a_accel = 0.5;  // m/s^2, acceleration limit (the rover starts slowly: §10)
  double margin = 1.0;   // m, added to the stopping distance; the rover stops this far before
                         //   its outline would touch a blocked cell
  // The speed of one wheel is this quantile of the speed map over the cells of its footprint
  // (0 = the minimum, stop on any one cell; 0.5 = the median): the robust statistic of §10.
  double footprint_quantile = 0.25;
  // Added in core/ with the controller:
  double replan_period = 0.5;      // s, the loop's replan period, (0, 0.5] (>= 2 Hz)
  double lookahead_min = 1.0;      // m, pure-pursuit lookahead at rest, (0, 100]
  double lookahead_gain = 0.4;     // s, lookahead grows by this times the speed, [0, 100]
  double clearance = 0.2;          // m, lateral clearance beyond the rover's half width, [0, 10]
  double unknown_speed = 0.2;      // m/s, the planner's speed on unknown cells, (0, 10]
  // m, blocked cells are impassable to the planner within the stopping distance plus this of
  // the rover, [0, 1e4]; the default 1e4 makes every known obstacle impassable. A short horizon
  // (a few metres) suits maps whose far cells read blocked for want of points; the bench's
  // loop instead hands cells with a single scan line to the speed map as unknown
  // (bench/run/closed_loop.cc), so its obstacles are real at any range, and treating far ones
  // as merely unknown let the rover plan along a rock or a bump field until it was too close
  // to turn away (ci_rock_in_path and ci_bumps ended stuck at 2 m).
  double block_horizon = 1e4;
  double max_lateral_accel = 1.5;  // m/s^2, speed limit in turns: v^2 kappa <= it, (0, 100]
  // A blocked cell counts for the planner and the chassis rule only when at least this many of
  // its 8 neighbours are blocked too, [0, 8]. 1 (the default) leaves isolated single cells
  // (range noise; §10: lone rough cells on flat ground) to the wheels' quantile; the planner
  // then costs them as v_min. 0: every blocked cell.
  int min_blocked_neighbours = 1;
  // Recovery (file comment). recovery_attempts = 0 turns it off.
  double recovery_wait = 3.0;       // s, held at rest or without a path this long, (0, 60]
  int recovery_attempts = 3;        // attempts in a row without progress, [0, 100]
  // m, backed up at most per attempt, (0, 20]. The default is more than the LiDAR's blind
  // radius on flat ground (3.4 m from the mast): a rover held before ground it approached
  // inside its blind circle (cells it saw from afar on one scan line, so unknown to the speed
  // map, and never seen since) sees that ground again only from farther back. Backing up 2 m,
  // the roughness rover of ci_gap_in_rock_wall came back to the same unknown cells 3 times.
  double recovery_distance = 4.0;
  double recovery_speed = 0.5;      // m/s, backing-up speed, (0, 3]
  double recovery_turn_rate = 0.4;  // rad/s, turning-in-place rate, (0, 2]
  double recovery_progress = 1.0;   // m, closer to the waypoint that counts as progress, (0, 100]

  // Throws std::invalid_argument naming the parameter, its value and the valid range.
  void Validate() const;
};

struct Pose2 {
  double x = 0, y = 0, yaw = 0;  // m, m, rad (from +x towards +y)
};
// The pose after driving the signed arclength d (m) on a circle of signed curvature k (1/m,
// > 0 left); straight for |k| <= 1e-9.
Pose2 ArcPose(const Pose2& p, double k, double d);
// a wrapped into [-pi, pi), rad.
double WrapAngle(double a);

// Rover geometry the controller needs, chassis frame (x forward, y left), metres.
struct RoverFootprint {
  // Wheel contact centres (fl, fr, rl, rr); the defaults are sim::Rover's (wheelbase 1.2 m,
  // track 1.4 m).
  std::array<Eigen::Vector2d, 4> wheels = {Eigen::Vector2d(0.6, 0.7), Eigen::Vector2d(0.6, -0.7),
                                           Eigen::Vector2d(-0.6, 0.7), Eigen::Vector2d(-0.6, -0.7)};
  double wheel_half_length = 0.2;               // half extent of one wheel's ground patch along x
  double wheel_half_width = 0.15;               // ... and along y
  double half_length = 1.1, half_width = 0.85;  // outline of chassis + wheels
  double max_curvature = 1.0;                   // 1/m
  // The steering lets every wheel stand tangent to its circle about the chassis centre, so the
  // rover can turn in place (sim::Rover::can_turn_in_place).
  bool can_turn_in_place = false;
  // Throws std::invalid_argument naming the field (sizes > 0, wheels inside the outline).
  void Validate() const;
  // m: how far from the rover's centre a wheel's ground patch reaches (any yaw).
  double WheelReach() const;
  // m: half the distance between the front and rear axles (the largest |x| of a wheel).
  double HalfWheelbase() const;
};

// §9's stopping distance from speed v (m/s): v^2 / (2 a_brake) + margin, in m.
double StoppingDistance(const ControllerParams& p, double v);

}  // namespace rover

#endif  // ROVER_CORE_NAV_CONTROLLER_PARAMS_H_
