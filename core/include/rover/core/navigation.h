// The navigation core that the maps drive (ALGORITHMS.md §9): the speed map, an A* planner over
// it, the speed controller (braking envelope over the rover's swept footprint) and a pure-pursuit
// path follower. The same Navigator serves every method; only the speed map differs.
//
//   rover::Navigator nav(params, footprint, waypoints, goal_radius);
//   nav.MarkDrivenDisc(start, 3.5);                      // the LiDAR's blind zone at the start
//   every map update (10 Hz):   nav.SetSpeedMap(rover::SpeedMapFromRoughness(r, params));
//   every replan_period:        nav.Replan(pose, speed);
//   every control step (20 Hz): nav.MarkDriven(pose); cmd = nav.Control(pose, speed, dt);
//
// Choices this file makes where §9 leaves room (each marked [resolved] below):
//  * Unknown cells. For the speed, an unknown cell is blocked (v = 0) when it lies within the
//    stopping distance D = v^2 / (2 a_brake) + margin of the rover along the path (v: the speed
//    the rover can have by the next step), and v_min beyond it. For the planner it is
//    impassable within D of the rover and costs 1 / unknown_speed s/m elsewhere; and an
//    unknown cell within D + WheelReach() of the rover (one a wheel may touch while the speed
//    rule counts it as blocked) is inflated like a lethal cell, so that no plan puts a wheel on
//    it: otherwise a cell the LiDAR cannot see (a rock's face, a shadow inside the blind circle)
//    beside the way holds the rover at rest in front of it on every replan. Cells the
//    rover's footprint has covered (MarkDriven) and the start disc (MarkDrivenDisc) are known and
//    drivable at v_max unless the map knows them (a map value always wins).
//  * The start. The lowest laser (-30.67 deg from the 2 m mast) first sees the ground about
//    3.4 m from the mast, so at a standing start every cell between the rover's nose and 3.4 m
//    is unknown, and "blocked within the stopping distance" (D = margin = 1 m at rest) would
//    freeze the rover. MarkDrivenDisc(start, 3.5) makes that blind disc driven ground: the rover
//    stood there at the start and the scenario's start area is clear by construction. Beyond
//    3.4 m the first scan sees the ground, so the rover can start. The acceleration limit
//    a_accel (0.5 m/s^2) makes it start slowly, as §10 asks.
//  * Far blocked cells. From a standing start most cells beyond about 5 m hold one scan line
//    (coverage 0, r = 1 by Eq. 17: blocked) until the rover moves (§10). A planner that trusted
//    them would find no path at the start. So a blocked cell is impassable (and inflated) only
//    within D + block_horizon of the rover; farther, it counts as unknown (cost 1 /
//    unknown_speed), which keeps the planner away from far rocks when the detour is short and
//    lets it replan as the rover comes closer and the cell's estimate firms up. The speed
//    controller always treats blocked cells as blocked.
//  * Robust footprint (§10). A wheel's speed is the k-th smallest cell speed under its ground
//    patch, k = floor(footprint_quantile * n) (0-based) of the n cells the patch overlaps: at
//    most floor(q n) cells of a patch may be slower than the wheel's speed. With q = 0.25 a
//    0.4 m x 0.3 m patch on 0.2 m cells (n >= 4) ignores one noisy cell; a rock covering most of
//    the patch stops it. The chassis outline adds one hard rule: no known blocked cell under it
//    (one with min_blocked_neighbours blocked neighbours: a lone noisy cell is not a rock).
//  * Braking. The speed allowed at the rover because of a constraint w (m/s) at distance s
//    along the path is sqrt(w^2 + 2 a_brake max(0, s - margin - step)), step = half a cell (the
//    sampling step of the path): the rover reaches w with margin (and a sample) to spare. So it
//    stops `margin` before its outline would touch a blocked cell, whatever a_brake is; a larger
//    a_brake brakes later and harder, not closer. The window scanned for known cells is the
//    stopping distance from v_max (fixed), which makes the command monotonic in the map. A
//    path sample's pose heads along the chord between the path points half a wheelbase behind
//    and ahead of it (a rover straddles a polyline corner; it does not pivot on it).
//  * Turning. The speed is also limited to sqrt(max_lateral_accel / kappa) where kappa is the
//    path's mean curvature over the lookahead, with the same braking envelope, and by the
//    commanded curvature itself.
//  * Off the path. The envelope is also taken along the arc the rover drives with the commanded
//    curvature up to the pursuit target (the rover lags a new plan, and turns wider than a
//    sharp corner; beyond the target the path's samples hold), and a new
//    curvature whose arc the rover can no longer stop on (a replan that switched sides of an
//    obstacle) is refused while the previous one, checked the step before, does better: the
//    rover holds its turn and brakes instead of swinging its outline into the obstacle.
//  * The stopping distance in the unknown rule uses v = max(measured, last command + a_accel
//    dt), capped at v_max; the rate limit starts from the previous command (the first call, from
//    measured_speed).
//  * Recovery (the bench's own; §9 has none). A rover held at rest by its braking envelope (or
//    pushing against something it cannot see: commanded but not moving), or with no path, for
//    recovery_wait seconds, recovers:
//      1. it backs up along its own driven track (a stack of the poses it drove; backing up
//         pops them), recovery_distance at most, at recovery_speed, by pure pursuit on the
//         track behind it. Every cell under its outline, at every pose within the stopping
//         distance behind it, must be driven (ground it has covered is known, whatever the map
//         came to say of it: a small rock it rolled over, a noisy cell) or known to the map
//         and not blocked; it never backs into cells it has not seen. Where the track is
//         shorter, it backs straight on under the same rule;
//      2. it stops and replans with what it now knows;
//      3. where the steering allows (RoverFootprint::can_turn_in_place: wheels at
//         +-atan(wheelbase / track) turn the rover about its centre) and the new path leaves
//         at more than 15 deg from its heading, it turns in place toward the path, as far as
//         its outline stays on such cells (checked every 5 deg of the turn);
//      4. it replans again and drives on. The controller's held state (the previous command,
//         which the rate limit starts from, and the previous curvature, which the arc rule
//         compares with) restarts from rest and straight wheels: a reverse leaves no negative
//         command for the rate limit and no reverse-phase curvature for the arc rule to hold.
//    Attempts are counted; recovery_attempts in a row without progress (coming recovery_progress
//    closer to the current waypoint than before the last attempt, or reaching a waypoint) and
//    it recovers no more: the run ends stuck, as without recovery.
#ifndef ROVER_CORE_NAVIGATION_H_
#define ROVER_CORE_NAVIGATION_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <unordered_set>
#include <utility>
#include <vector>

#include <span>

#include "rover/core/grid_index.h"
#include "rover/core/pta.h"
#include "rover/core/raster.h"
#include "rover/core/roughness.h"

namespace rover {

// Parameters of ALGORITHMS.md §9, the planner and the path follower. Files name them
// `controller.<name>` (scenarios/params_table.cc, FORMAT.md).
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
  // (range noise; §10: 10% of flat cells above r = 0.5) to the wheels' quantile; the planner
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
};

// §9 speed map of one cell, m/s: v(r) = v_min + (v_max - v_min)(1 - r)^kappa; 0 when r >= r_stop.
// r is clamped to [0, 1] (roughness is in it by Eq. 23); NaN gives NaN (unknown).
double SpeedFromRoughness(double r, const ControllerParams& p);
// Rasters of cell speeds in m/s, same box/cell size as the input: 0 = blocked, NaN = unknown.
// Rasters hold floats, so a roughness cell blocks when its value >= float(r_stop) (a cell that
// reads 0.9 is blocked by r_stop = 0.9 although 0.9f < 0.9).
Raster SpeedMapFromRoughness(const Raster& roughness, const ControllerParams& p);
Raster SpeedMapFromPta(const Raster& pta_score, double obstacle_threshold,  // score > it: blocked
                       const ControllerParams& p);                          // drivable: v_max
// The speed map of a live roughness map over `box`. A cell whose own points lie on one scan
// line (coverage 0, Eq. 9) has r = 1 by Eq. 17: the paper's "no confidence", not an observed
// rough surface. From a standing start most cells beyond 5 m are such cells (ALGORITHMS.md
// §10), and the planner, inflating every blocked cell by the rover's half width, would find
// the rover walled in by them. So such a cell is unknown here (NaN: v_min, blocked within the
// stopping distance) until more points arrive; every other cell is SpeedMapFromRoughness of
// its r. The map itself is untouched.
Raster SpeedMapFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p);
// The speed map of a live PTA map over `box` from its kObstacle layer (so it needs only
// PtaMap::UpdateObstacles): the same raster as SpeedMapFromPta of its kScore layer with the
// map's own threshold 1 - alpha, once the scores are computed.
Raster SpeedMapFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p);

// One cell of a speed map, m/s (0 blocked, NaN unknown).
struct SpeedCell {
  CellIndex cell;
  float speed = 0;
};
// The incremental speed map: appends to *out the speed-map cells, within `box`, of the cells
// the map's last update re-evaluated (last_updated()), each exactly as
// SpeedMapFromRoughnessMap / SpeedMapFromPtaMap gives it. No other cell's speed can have
// changed since the update before, so a speed raster that held the full speed map before the
// update holds it after Navigator::UpdateSpeedMap(*out). The cost follows the cells updated,
// not the box.
void SpeedCellsFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p, std::vector<SpeedCell>* out);
void SpeedCellsFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p,
                          std::vector<SpeedCell>* out);

// The k-th smallest of `values` with k = floor(q n) (0-based, clamped to n - 1): the robust
// wheel statistic. `values` is reordered. Empty input gives NaN.
double FootprintQuantile(std::vector<double>& values, double q);

enum class PlanStatus { kOk, kNoPath, kGoalReached };
const char* ToString(PlanStatus s);

struct NavCommand {
  double speed = 0;        // m/s, commanded (rate-limited); < 0 only while backing up
  double curvature = 0;    // 1/m, signed, > 0 turns left (the circle, whichever way it drives)
  double speed_limit = 0;  // m/s, what the map allows here before rate limiting (diagnostic)
  // Turning in place (recovery): the wheels stand tangent to their circles about the centre
  // and the rover turns at yaw_rate (rad/s, > 0 left; 0 while the wheels are being steered);
  // speed and curvature are then 0.
  bool turn_in_place = false;
  double yaw_rate = 0;
};

// Why a recovery started, and what it did (Navigator::recovery_log).
enum class RecoveryReason { kHeld, kNoPath, kStalled };
const char* ToString(RecoveryReason r);  // "held", "no_path", "stalled"
struct RecoveryRecord {
  int attempt = 0;  // 1, 2, ... in a row without progress
  RecoveryReason reason = RecoveryReason::kHeld;
  int64_t start_step = 0, end_step = -1;  // Control calls (1-based); end -1: still running
  Pose2 start;  // where it started
  double reversed_m = 0;   // backed up, along the way driven
  double turned_rad = 0;   // turned in place, signed
  PlanStatus plan_after = PlanStatus::kNoPath;
};

// Counters for the perf block.
struct NavStats {
  int64_t plans = 0;           // Replan calls that ran a search
  int64_t nodes_expanded = 0;  // A* nodes expanded, in total
  int64_t control_steps = 0;   // Control calls
};

class Navigator {
 public:
  // waypoints in world metres, visited in order; a waypoint counts as reached within goal_radius.
  // Throws std::invalid_argument for bad params, footprint, no waypoint or goal_radius <= 0.
  Navigator(const ControllerParams& params, const RoverFootprint& footprint,
            std::vector<Eigen::Vector2d> waypoints, double goal_radius);

  // `blind` (the blind method): no map; the path is the straight segments from the pose at
  // Replan through the remaining waypoints and the speed is v_max (acceleration-limited, and
  // limited in turns by max_lateral_accel like every method).
  void SetBlind(bool blind);
  // The current speed map (cells outside it are unknown). Called after each map update (10 Hz).
  // Its cell size is the planner's.
  void SetSpeedMap(Raster speed);
  // Sets the given cells of the current speed map (those outside its box are ignored): the
  // incremental form of SetSpeedMap, after a SetSpeedMap that fixed the box and cell size
  // (e.g. Raster::Unknown over the field before the first map update). Throws
  // std::logic_error without a speed map.
  void UpdateSpeedMap(std::span<const SpeedCell> cells);
  // Cells that the rover's outline at `pose` overlaps count as known and drivable
  // from now on (§9: the LiDAR cannot see the ground near its mast). Called every control step.
  void MarkDriven(const Pose2& pose);
  // Cells whose centres lie within `radius` of `center` count as driven (the start area).
  void MarkDrivenDisc(const Eigen::Vector2d& center, double radius);

  // Plans from `pose` to the current waypoint (advancing waypoints reached) over the speed map:
  // A* over the map's cells, 8-connected, cost = time (length / speed), heuristic distance /
  // max(v_max, unknown_speed) (admissible), blocked cells, and unknown ones a wheel could reach
  // within the stopping distance, inflated by half_width + clearance (a disc), unknown at
  // unknown_speed, to the goal cell or, when it is impassable, the
  // cheapest passable cell within goal_radius of it; a goal beyond the planning grid (the map's
  // box and the rover, padded) is reached from the grid's edge in a straight unknown line. Ties
  // break on the cell index (deterministic). The cell path is then shortened by straight segments
  // that cross no impassable cell and cost no more time. `speed` (m/s) sets the stopping distance
  // for the unknown and blocked rules above.
  PlanStatus Replan(const Pose2& pose, double speed);

  // With `on`, Replan runs the reference planner: the same A* written straightforwardly, over
  // grids it allocates and fills whole on every call (slow: the planner's tests check the
  // default one against it, cell for cell and cost for cost). Off by default. It follows
  // set_unknown_aware_heuristic too.
  void set_reference_planner(bool on) { reference_planner_ = on; }
  // Off by default. With `on`, the planner's heuristic also knows that unknown ground costs
  // 1 / unknown_speed s/m (not only the distance at v_max): still a lower bound, and
  // consistent, so the paths keep their time (to rounding), but A* no longer expands most of an
  // unknown field (a goal 200 m across unknown ground costs the straight line's cells, not the
  // disc around the rover). Ties between paths of equal time may break otherwise than the
  // default's, so the paths, and the runs, may differ from it.
  void set_unknown_aware_heuristic(bool on) { unknown_aware_heuristic_ = on; }
  // The last search's cell path, the start's cell first and the target's (the goal's cell, a
  // cell within goal_radius of it, or the grid-edge cell a far goal is reached from) last, and
  // the time in s at which A* reached each of those cells (0 at the start; before the
  // shortcuts and the start's and goal's sub-cell corrections). Empty unless the last search
  // found a path.
  const std::vector<CellIndex>& plan_cells() const { return plan_cells_; }
  const std::vector<double>& plan_times() const { return plan_times_; }

  // Every control step: pure-pursuit steering toward the point one lookahead (lookahead_min +
  // lookahead_gain v) along the path, the lookahead shortened until the chord stays within
  // clearance / 2 of the path (no corner cutting into inflated cells), curvature clamped to
  // max_curvature; and the §9 speed (see the file comment), rate-limited by a_accel / a_brake
  // over dt (from the previous command; at the first call, from measured_speed). With no path
  // (kNoPath) or the goal reached it brakes to a stop at a_brake.
  NavCommand Control(const Pose2& pose, double measured_speed, double dt);

  const std::vector<Eigen::Vector2d>& path() const { return path_; }  // world metres
  int current_waypoint() const { return current_; }
  bool goal_reached() const { return goal_reached_; }
  PlanStatus last_plan_status() const { return status_; }
  const NavStats& stats() const { return stats_; }
  const ControllerParams& params() const { return params_; }
  // Recoveries started so far, and what each did (file comment).
  int recoveries() const { return static_cast<int>(recovery_log_.size()); }
  const std::vector<RecoveryRecord>& recovery_log() const { return recovery_log_; }
  bool recovering() const { return phase_ != Phase::kDrive; }

  // The speed (m/s) the map gives cell c for the controller: the map's value if known, v_max
  // if driven, else NaN (unknown).
  double CellSpeed(CellIndex c) const;
  // min over wheels of the wheel statistic at `pose`, and 0 if a known blocked cell lies under
  // the outline; unknown cells count as `unknown_value` (m/s). NaN-free.
  double FootprintSpeed(const Pose2& pose, double unknown_value) const;

 private:
  struct DrivenShape {
    bool disc = false;
    Pose2 pose;     // outline at pose, or the disc's centre (x, y)
    double radius;  // disc only
  };
  void Rasterize(const DrivenShape& s);
  bool IsDriven(CellIndex c) const;
  double StoppingDistance(double v) const;
  // m: how far from the rover's centre a wheel's ground patch reaches (any yaw).
  double WheelReach() const;
  // A known blocked cell with at least min_blocked_neighbours blocked 8-neighbours.
  bool IsObstacle(CellIndex c) const;
  void AdvanceWaypoints(const Pose2& pose);
  // The start of a plan, shared by Search and SearchReference.
  struct PlanFrame {
    double cs = 0;       // m, the grid's cell size
    double inflate = 0;  // m, the obstacles' inflation
    Eigen::Vector2d start_p, goal_p;
    CellIndex start, goal;
    CellBox box;               // the grid
    bool goal_inside = false;  // the goal's cell is in it
  };
  PlanFrame BeginPlan(const Pose2& pose);
  template <typename Mark>
  void ForEachDrivenCell(const CellBox& box, double cs, Mark&& mark) const;
  PlanStatus Search(const Pose2& pose, double speed);
  PlanStatus SearchReference(const Pose2& pose, double speed);  // set_reference_planner
  void BuildBlindPath(const Pose2& pose);
  // The command of normal driving (pure pursuit and the braking envelope).
  NavCommand DriveControl(const Pose2& pose, double measured_speed, double dt);
  // Recovery: the trigger (after a DriveControl command), and the command while recovering.
  void WatchForRecovery(const Pose2& pose, double measured_speed, const NavCommand& cmd,
                        double dt);
  void StartRecovery(const Pose2& pose, RecoveryReason reason);
  NavCommand RecoveryControl(const Pose2& pose, double measured_speed, double dt);
  void BeginTurnOrFinish(const Pose2& pose);
  void FinishRecovery(const Pose2& pose);
  // Every cell under the outline at `pose` is driven, or known to the map and not blocked:
  // where recovery may put the rover.
  bool KnownAndFree(const Pose2& pose) const;

  enum class Phase { kDrive, kReverse, kSettle, kTurn };

  ControllerParams params_;
  RoverFootprint footprint_;
  std::vector<Eigen::Vector2d> waypoints_;
  double goal_radius_ = 0;
  bool blind_ = false;

  Raster speed_;
  bool have_map_ = false;
  std::vector<DrivenShape> driven_shapes_;  // all of them, to rasterize at the map's cell size
  double driven_cell_size_ = 0;             // cell size of driven_ (0: none yet)
  std::unordered_set<uint64_t> driven_;     // ChunkKey-style keys of driven cells

  std::vector<Eigen::Vector2d> path_;
  std::vector<double> path_s_;  // arclength at each path vertex, m
  size_t path_seg_ = 0;         // segment of the last projection
  int current_ = 0;
  bool goal_reached_ = false;
  PlanStatus status_ = PlanStatus::kNoPath;
  bool planned_ = false;
  double last_command_ = 0;
  double last_curvature_ = 0;
  NavStats stats_;
  bool reference_planner_ = false;
  bool unknown_aware_heuristic_ = false;
  std::vector<CellIndex> plan_cells_;  // plan_cells()
  std::vector<double> plan_times_;     // plan_times(), s
  // Search's grids, kept between calls so that a search allocates nothing once the grid's size
  // is stable (it is the map's box, the same every call in the loop). Each search overwrites
  // them whole before reading them.
  struct PlanScratch {
    struct Cell {
      double g = std::numeric_limits<double>::infinity();  // s, the best time found to it
      float cost = 0;     // s/m
      uint8_t flags = 0;  // Search's kLethal, kInflated, ... bits
      // The move A* reached the cell by (Search's neighbour number), in the struct's padding:
      // a relaxation writes one cache line, not two.
      uint8_t move = 0;
    };
    std::vector<Cell> cells;
    std::vector<int64_t> lethal;  // the cells the cost pass put in the stamp set
    std::vector<std::pair<uint64_t, int64_t>> open;  // A*'s heap: (f's bits, cell)
    std::vector<int32_t> open_pos;                   // heap slot of each queued cell
  };
  PlanScratch plan_;

  // Recovery state.
  std::vector<Pose2> track_;          // the driven track, a stack (backing up pops it)
  std::vector<size_t> reverse_track_;  // per reverse_path_ vertex: track_ size to keep there
  Phase phase_ = Phase::kDrive;
  double held_s_ = 0, no_path_s_ = 0, stalled_s_ = 0;  // time in each trigger condition
  double phase_s_ = 0;                                 // time in the current phase
  int attempts_in_row_ = 0;
  double best_distance_ = 0;   // closest to the current waypoint while driving, m
  double progress_ref_ = 0;    // best_distance_ when the last attempt started, m
  int progress_waypoint_ = -1;  // current_ when best_distance_ was last reset
  std::vector<Eigen::Vector2d> reverse_path_;  // from the rover back along its track
  std::vector<double> reverse_s_;               // arclength at each vertex
  size_t reverse_seg_ = 0;
  double reverse_target_s_ = 0;  // how far back to go along reverse_path_
  double turn_target_yaw_ = 0;   // rad
  double turn_start_yaw_ = 0;
  std::vector<RecoveryRecord> recovery_log_;
  mutable std::vector<double> scratch_;  // FootprintSpeed's cell speeds (not thread-safe)
};

}  // namespace rover

#endif  // ROVER_CORE_NAVIGATION_H_
