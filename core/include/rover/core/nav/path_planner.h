// The navigator's planner: A* over the cost grid's cells, 8-connected, cost = time (length /
// speed), to a goal or the cheapest passable cell within a radius of it, then shortened by
// straight segments that cost no more time. What is passable and what a cell costs come from
// the cost grid (rover/core/nav/cost_grid.h) and the rules of the file comment of
// rover/core/navigation.h (unknown and blocked cells near the rover, the inflation by the
// rover's half width and clearance); the planner holds no map of its own.
#ifndef ROVER_CORE_NAV_PATH_PLANNER_H_
#define ROVER_CORE_NAV_PATH_PLANNER_H_

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/nav/controller_params.h"
#include "rover/core/nav/cost_grid.h"

namespace rover {

enum class PlanStatus { kOk, kNoPath, kGoalReached };
const char* ToString(PlanStatus s);

class PathPlanner {
 public:
  PathPlanner(const ControllerParams& params, const RoverFootprint& footprint);

  // Plans from `pose` to `goal` (world m) over `grid`: blocked cells (IsObstacle, within the
  // stopping distance plus block_horizon of the rover) and unknown ones a wheel could reach
  // within the stopping distance are inflated by half_width + clearance (a disc); unknown
  // cells within the stopping distance are impassable, farther ones cost 1 / unknown_speed
  // s/m. The target is the goal's cell or, when it is impassable, the cheapest passable cell
  // within goal_radius of it; a goal beyond the planning grid (the map's box and the rover,
  // padded, within 1000 cells of the rover along x and y) is reached from the grid's edge in
  // a straight unknown line. The heuristic is
  // distance / max(v_max, unknown_speed) (admissible). Ties break on the cell index
  // (deterministic). `speed` (m/s) sets the stopping distance. On kOk, *path holds the world
  // path, the rover's position first; otherwise (kNoPath) *path is not touched.
  PlanStatus Plan(const CostGrid& grid, const Pose2& pose, double speed,
                  const Eigen::Vector2d& goal, double goal_radius,
                  std::vector<Eigen::Vector2d>* path);

  // With `on`, Plan runs the reference planner: the same A* written straightforwardly, over
  // grids it allocates and fills whole on every call (slow: the tests check the default one
  // against it, cell for cell and cost for cost). It follows set_unknown_aware_heuristic too.
  void set_reference(bool on) { reference_ = on; }
  // With `on`, the heuristic also knows that unknown ground costs 1 / unknown_speed s/m: still
  // a lower bound, and consistent, so the paths keep their time (to rounding), but A* no longer
  // expands most of an unknown field (a goal 200 m across unknown ground costs the straight
  // line's cells, not the disc around the rover). Ties may break otherwise than the default's.
  void set_unknown_aware_heuristic(bool on) { unknown_aware_heuristic_ = on; }

  // The last search's cell path, the start's cell first and the target's last, and the time in
  // s at which A* reached each (0 at the start; before the shortcuts and the start's and goal's
  // sub-cell corrections). Empty unless the last search found a path.
  const std::vector<CellIndex>& cells() const { return cells_; }
  const std::vector<double>& times() const { return times_; }
  int64_t plans() const { return plans_; }                    // searches run
  int64_t nodes_expanded() const { return nodes_expanded_; }  // A* expansions, in total

 private:
  // What both searches start from.
  struct Frame {
    double cs = 0;       // m, the grid's cell size
    double inflate = 0;  // m, the obstacles' inflation
    Eigen::Vector2d start_p, goal_p;
    CellIndex start, goal;
    CellBox box;               // the grid
    bool goal_inside = false;  // the goal's cell is in it
  };
  Frame Begin(const CostGrid& grid, const Pose2& pose, const Eigen::Vector2d& goal);
  PlanStatus Search(const CostGrid& grid, const Pose2& pose, double speed,
                    const Eigen::Vector2d& goal, double goal_radius,
                    std::vector<Eigen::Vector2d>* path);
  PlanStatus SearchReference(const CostGrid& grid, const Pose2& pose, double speed,
                             const Eigen::Vector2d& goal, double goal_radius,
                             std::vector<Eigen::Vector2d>* path);

  ControllerParams params_;
  RoverFootprint footprint_;
  bool reference_ = false;
  bool unknown_aware_heuristic_ = false;
  std::vector<CellIndex> cells_;
  std::vector<double> times_;  // s
  int64_t plans_ = 0;
  int64_t nodes_expanded_ = 0;
  // Search's grids, kept between calls so that a search allocates nothing once the grid's size
  // is stable (it is the map's box, the same every call in the loop). Each search overwrites
  // them whole before reading them.
  struct Scratch {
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
  Scratch scratch_;
};

}  // namespace rover

#endif  // ROVER_CORE_NAV_PATH_PLANNER_H_
