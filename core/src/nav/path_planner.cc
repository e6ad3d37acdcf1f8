#include "rover/core/nav/path_planner.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>
#include <utility>

#include "rover/core/grid_shapes.h"

namespace rover {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Largest planning grid that includes a far goal; beyond it the goal is reached from the edge.
constexpr int64_t kMaxGridCells = int64_t{2000} * 2000;
// The planning window: the grid never reaches farther than this many cells from the rover's
// cell along x or y (200 m at 0.2 m cells, about three LiDAR ranges). A larger field (the
// soak's 5.4 km strip: 5.4 million cells, 0.42 s a plan) is planned in the window around the
// rover and a goal beyond it reached from the window's edge.
constexpr int64_t kWindowHalfCells = 1000;
constexpr int kMaxShortcut = 2000;  // path vertices one straight shortcut may skip

// The grid a search ran on, as the path's construction reads it: cells of side cs, the box's
// cells indexed (j - j_min) nx + (i - i_min), per-cell cost (s/m, a float) and passability.
template <typename Passable, typename Cost>
struct SearchGrid {
  CellBox box;
  int64_t nx = 0, ny = 0;
  double cs = 0;
  Cost cost;
  Passable passable;
  Eigen::Vector2d center(int64_t k) const {
    return Eigen::Vector2d(CellCenter(box.i_min + k % nx, cs), CellCenter(box.j_min + k / nx, cs));
  }
};

// The path from an A* cell path (`cells`, start first; `gs`: the time at each, s): the cell
// centres with the rover's position first and the goal's last (when the search reached the
// goal's cell or the virtual goal), shortened by straight segments that cross no impassable
// cell and cost no more time. `far_goal`: the search ended at the virtual goal, reached from the
// last cell in a straight unknown line. `exact_goal`: the target was the goal's own cell.
template <typename Passable, typename Cost>
std::vector<Eigen::Vector2d> SmoothedPath(const SearchGrid<Passable, Cost>& grid,
                                          const std::vector<int64_t>& cells,
                                          std::vector<double> gs, const Eigen::Vector2d& start_p,
                                          const Eigen::Vector2d& goal_p, bool far_goal,
                                          bool exact_goal) {
  const double cs = grid.cs;
  const CellBox& box = grid.box;
  const int64_t nx = grid.nx, ny = grid.ny;
  const Cost& cost = grid.cost;
  const Passable& passable = grid.passable;
  const int64_t s_idx = cells.front();
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(cells.size() + 1);
  for (int64_t k : cells) pts.push_back(grid.center(k));
  // The path starts at the rover and ends at the goal, not at their cells' centres: the time
  // budgets of the shortcuts get the difference (at most half a cell's diagonal each end).
  const double start_slack = (start_p - pts.front()).norm() * cost(s_idx);
  for (size_t k = 1; k < gs.size(); ++k) gs[k] += start_slack;
  pts.front() = start_p;
  if (!far_goal && exact_goal && pts.size() > 1) {
    gs.back() += (goal_p - pts.back()).norm() * cost(cells.back());
    pts.back() = goal_p;
  }

  // Shortcuts: the straight segment a -> b replaces the cell path between them when every cell
  // it crosses is passable and its time (exact lengths in each cell) is no more than the path's.
  auto segment_ok = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double budget) {
    // Amanatides-Woo traversal in grid units.
    const double ax = a.x() / cs - static_cast<double>(box.i_min);
    const double ay = a.y() / cs - static_cast<double>(box.j_min);
    const double bx = b.x() / cs - static_cast<double>(box.i_min);
    const double by = b.y() / cs - static_cast<double>(box.j_min);
    const double len = (b - a).norm();
    auto x = static_cast<int64_t>(std::floor(ax)), y = static_cast<int64_t>(std::floor(ay));
    const auto x1 = static_cast<int64_t>(std::floor(bx)), y1 = static_cast<int64_t>(std::floor(by));
    const double dx = bx - ax, dy = by - ay;
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double tdx = dx != 0 ? 1.0 / std::abs(dx) : kInf;
    const double tdy = dy != 0 ? 1.0 / std::abs(dy) : kInf;
    double tx = dx != 0 ? (dx > 0 ? std::floor(ax) + 1 - ax : ax - std::floor(ax)) * tdx : kInf;
    double ty = dy != 0 ? (dy > 0 ? std::floor(ay) + 1 - ay : ay - std::floor(ay)) * tdy : kInf;
    double t = 0, total = 0;
    for (int guard = 0; guard < 100000; ++guard) {
      if (x < 0 || y < 0 || x >= nx || y >= ny) return false;
      const int64_t k = y * nx + x;
      if (!passable(k)) return false;
      const double t_next = std::min({tx, ty, 1.0});
      total += (t_next - t) * len * cost(k);
      if (total > budget) return false;
      if ((x == x1 && y == y1) || t_next >= 1.0) break;
      t = t_next;
      if (tx < ty) {
        x += sx;
        tx += tdx;
      } else if (ty < tx) {
        y += sy;
        ty += tdy;
      } else {  // through a corner: both neighbours must be passable
        if (!passable(y * nx + x + sx) || !passable((y + sy) * nx + x)) return false;
        x += sx;
        y += sy;
        tx += tdx;
        ty += tdy;
      }
    }
    return true;
  };
  std::vector<Eigen::Vector2d> out;
  out.push_back(pts.front());
  for (size_t i = 0; i + 1 < pts.size();) {
    size_t best = i + 1;
    for (size_t j = i + 2; j < pts.size() && j <= i + kMaxShortcut; ++j) {
      if (!segment_ok(pts[i], pts[j], (gs[j] - gs[i]) * (1.0 + 1e-9) + 1e-12)) break;
      best = j;
    }
    out.push_back(pts[best]);
    i = best;
  }
  if (far_goal) out.push_back(goal_p);
  if (out.size() == 1) out.push_back(goal_p);
  return out;
}

// A*'s open list: a 4-ary min-heap of (f, cell) ordered by f, then by the smaller cell index,
// exactly as std::priority_queue<std::pair<double, int64_t>, ..., std::greater<>> orders them.
// It holds each cell once: a cell whose g improves while it waits has its entry's f lowered in
// place (decrease-key, through pos, the heap slot of every queued cell) instead of a second entry
// being pushed. It pops the same cells in the same order as a heap of every push that skips the
// cells already closed (the reference planner's): a cell's later entries have lower f, so its
// earlier ones would only have been popped, and skipped, after it was closed; entries of equal
// (f, cell) are interchangeable. What that saves is those skipped pops, about as many as the
// expansions on a known field, and a heap that holds them. f >= 0 is stored as its IEEE bits,
// which order non-negative doubles as the values do, so a comparison is two integer compares.
class OpenList {
 public:
  using Entry = std::pair<uint64_t, int64_t>;
  // pos: one slot per cell index that may be pushed; read only for queued cells.
  OpenList(std::vector<Entry>* heap, int32_t* pos) : h_(*heap), pos_(pos) { h_.clear(); }
  bool empty() const { return h_.empty(); }
  // Queues cell k with f, or, when `queued` (k is in the list), lowers its f to f (<= its f).
  void Push(double f, int64_t k, bool queued) {
    const Entry e{std::bit_cast<uint64_t>(f), k};
    size_t i = h_.size();
    if (queued) {
      i = static_cast<size_t>(pos_[k]);
    } else {
      h_.push_back(e);
    }
    SiftUp(i, e);
  }
  int64_t Pop() {  // the least entry's cell; the list must not be empty
    const int64_t top = h_.front().second;
    const Entry last = h_.back();
    h_.pop_back();
    const size_t n = h_.size();
    if (n == 0) return top;
    // Bottom-up: the hole left by the top goes down to a leaf along the least children, then
    // `last` goes up from there (it came from the bottom, so it rarely rises far): one
    // comparison a level fewer than sinking `last` from the top.
    size_t i = 0;
    for (;;) {
      const size_t c0 = 4 * i + 1;
      if (c0 >= n) break;
      size_t best = c0;
      const size_t c_end = std::min(c0 + 4, n);
      for (size_t c = c0 + 1; c < c_end; ++c) {
        if (Less(h_[c], h_[best])) best = c;
      }
      Place(i, h_[best]);
      i = best;
    }
    SiftUp(i, last);
    return top;
  }

 private:
  static bool Less(const Entry& a, const Entry& b) {
    return a.first < b.first || (a.first == b.first && a.second < b.second);
  }
  void Place(size_t i, const Entry& e) {
    h_[i] = e;
    pos_[e.second] = static_cast<int32_t>(i);
  }
  // Puts e at slot i (a hole) or above it, where it keeps the heap order.
  void SiftUp(size_t i, const Entry& e) {
    while (i > 0) {
      const size_t up = (i - 1) / 4;
      if (!Less(e, h_[up])) break;
      Place(i, h_[up]);
      i = up;
    }
    Place(i, e);
  }
  std::vector<Entry>& h_;
  int32_t* pos_;
};

}  // namespace

const char* ToString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kNoPath:
      return "no_path";
    case PlanStatus::kGoalReached:
      return "goal_reached";
  }
  return "?";
}

PathPlanner::PathPlanner(const ControllerParams& params, const RoverFootprint& footprint)
    : params_(params), footprint_(footprint) {}

PlanStatus PathPlanner::Plan(const CostGrid& grid, const Pose2& pose, double speed,
                             const Eigen::Vector2d& goal, double goal_radius,
                             std::vector<Eigen::Vector2d>* path) {
  const PlanStatus status = reference_
                                ? SearchReference(grid, pose, speed, goal, goal_radius, path)
                                : Search(grid, pose, speed, goal, goal_radius, path);
  if (status != PlanStatus::kOk) {
    cells_.clear();
    times_.clear();
  }
  return status;
}

// What both searches start from: the cells of the rover and the goal, and the grid (the map's
// box and the rover, and the goal unless that makes it too large, padded for the inflation).
PathPlanner::Frame PathPlanner::Begin(const CostGrid& grid, const Pose2& pose,
                                      const Eigen::Vector2d& goal_p) {
  ++plans_;
  cells_.clear();
  times_.clear();
  Frame f;
  f.cs = grid.cell_size();
  const Raster& speed = grid.speed_map();
  const double cs = f.cs;
  f.start_p = Eigen::Vector2d(pose.x, pose.y);
  f.goal_p = goal_p;
  f.start = CellOf(pose.x, pose.y, cs);
  f.goal = CellOf(f.goal_p.x(), f.goal_p.y(), cs);
  f.inflate = footprint_.half_width + params_.clearance;  // m
  const auto pad = static_cast<int64_t>(std::ceil((f.inflate + 1.0) / cs)) + 1;
  const CellIndex& start = f.start;
  const CellIndex& goal = f.goal;
  CellBox box{start.i, start.j, start.i + 1, start.j + 1};
  if (grid.has_map() && !speed.box.empty()) {
    box = {std::min(box.i_min, speed.box.i_min), std::min(box.j_min, speed.box.j_min),
           std::max(box.i_max, speed.box.i_max), std::max(box.j_max, speed.box.j_max)};
  }
  auto padded = [&](CellBox b) {
    return CellBox{b.i_min - pad, b.j_min - pad, b.i_max + pad, b.j_max + pad};
  };
  CellBox with_goal{std::min(box.i_min, goal.i), std::min(box.j_min, goal.j),
                    std::max(box.i_max, goal.i + 1), std::max(box.j_max, goal.j + 1)};
  with_goal = padded(with_goal);
  // The goal's cell joins the grid unless that makes the grid too large; a goal the map's box
  // holds is always inside (the map's box alone may be larger than kMaxGridCells: a 5 km strip).
  f.box = with_goal.rows() * with_goal.cols() <= kMaxGridCells ? with_goal : padded(box);
  f.box = {std::max(f.box.i_min, start.i - kWindowHalfCells),
           std::max(f.box.j_min, start.j - kWindowHalfCells),
           std::min(f.box.i_max, start.i + kWindowHalfCells + 1),
           std::min(f.box.j_max, start.j + kWindowHalfCells + 1)};
  f.goal_inside = f.box.Contains(goal);
  return f;
}

// The planner. The same A* as SearchReference (below), cell for cell: the same grid, costs,
// flags, tie-breaks and arithmetic. What differs is what a call costs besides the expansions:
// the grids live in scratch_ between calls (no allocation, no page faults), the targets are a flag,
// the distance to the rover is computed only for the cells whose flags need it, the inflation
// visits the lethal cells found by the cost pass instead of scanning the grid for them, and the
// expansion loop reads a cell's coordinates from the popped index once and computes its
// neighbours' heuristics from their coordinates (no divisions). What an expansion costs is cut
// too, without changing which cells A* expands or in what order: the open list holds each cell
// once (OpenList), the move a cell was reached by lives in its struct, and only the cells on the
// grid's border test their neighbours against its bounds. In the loop (measured on marscape and
// in a 240 m world) the expansions are 90% of a plan.
PlanStatus PathPlanner::Search(const CostGrid& grid, const Pose2& pose, double speed,
                               const Eigen::Vector2d& goal_point, double goal_radius,
                               std::vector<Eigen::Vector2d>* path) {
  const auto [cs, inflate, start_p, goal_p, start, goal, box, goal_inside] =
      Begin(grid, pose, goal_point);
  const Raster& speed_map = grid.speed_map();
  const int64_t nx = box.cols(), ny = box.rows();
  const int64_t n = nx * ny;
  const auto nz = static_cast<size_t>(n);
  auto index = [&](int64_t i, int64_t j) { return (j - box.j_min) * nx + (i - box.i_min); };
  auto center_xy = [&](int64_t x, int64_t y) {
    return Eigen::Vector2d(CellCenter(box.i_min + x, cs), CellCenter(box.j_min + y, cs));
  };

  // Per-cell cost (s/m) and flags, every cell written before any is read.
  enum : uint8_t {
    kLethal = 1,
    kInflated = 2,
    kNearUnknown = 4,
    kTarget = 16,
    kClosed = 32,
    kHeldUnknown = 64,  // unknown, and a wheel the speed rule checks may touch it (see below)
  };
  constexpr uint8_t kMaybeImpassable = kLethal | kInflated | kNearUnknown;
  // One struct per cell: what an expansion reads of a cell shares its cache line (A* over a
  // large grid waits on memory, not on arithmetic).
  Scratch& w = scratch_;
  w.cells.resize(nz);
  w.lethal.clear();
  Scratch::Cell* const cell = w.cells.data();
  double g_virtual = kInf;  // the virtual goal's (a far goal)
  int32_t parent_virtual = -1;
  const double near_unknown = StoppingDistance(params_, speed);
  const double lethal_range = near_unknown + params_.block_horizon;
  const double unknown_reach = near_unknown + footprint_.WheelReach();
  // No cell farther than this along x or y can lie within unknown_reach of the rover: hypot is
  // at least the larger of its arguments (the margin covers its last-bit rounding).
  const double near_box = unknown_reach * (1.0 + 1e-9) + 1e-9;
  const float unknown_cost = static_cast<float>(1.0 / params_.unknown_speed);
  const bool map_rows = speed_map.values.size() != 0;
  // The field's cells (CostGrid::SetField): every cell off them is lethal at any range (there is
  // no ground there). Only those next to the field can be on the edge of the stamp set.
  const CellBox field = grid.FieldCells(cs, box);
  const CellBox ring{field.i_min - 1, field.j_min - 1, field.i_max + 1, field.j_max + 1};
  // The unknown-aware heuristic's inputs: the box of the cells cheaper than unknown ground, and
  // the least cost (s/m) of any cell in it.
  const bool aware = unknown_aware_heuristic_;
  CellBox fast{box.i_max, box.j_max, box.i_min, box.j_min};  // empty
  double fast_cost = kInf;
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    const double dy = CellCenter(j, cs) - pose.y;
    // The row's speeds where it crosses the map (CostGrid::MapSpeed without its per-cell tests).
    const float* row = nullptr;
    int64_t row_i0 = 0, row_i1 = 0;
    if (map_rows && j >= speed_map.box.j_min && j < speed_map.box.j_max) {
      row = &speed_map.values(speed_map.RowOf({speed_map.box.i_min, j}), 0);
      row_i0 = speed_map.box.i_min;
      row_i1 = speed_map.box.i_max;
    }
    const bool near_row = std::abs(dy) <= near_box;
    // The row's cells on the field: [on_i0, on_i1).
    const bool on_row = j >= field.j_min && j < field.j_max;
    const int64_t on_i0 = on_row ? field.i_min : box.i_max;
    const int64_t on_i1 = on_row ? field.i_max : box.i_max;
    const bool ring_row = j >= ring.j_min && j < ring.j_max;
    Scratch::Cell* const row_cells = cell + (j - box.j_min) * nx;
    // The row's cells cheaper than unknown ground: [fast_i0, fast_i1), and their least cost.
    int64_t fast_i0 = box.i_max, fast_i1 = box.i_min;
    float row_fast_cost = std::numeric_limits<float>::infinity();
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      Scratch::Cell& c = row_cells[i - box.i_min];
      c = Scratch::Cell{};
      if (i < on_i0 || i >= on_i1) {  // off the field
        c.cost = unknown_cost;
        c.flags |= kLethal;
        if (ring_row && i >= ring.i_min && i < ring.i_max) w.lethal.push_back(index(i, j));
        continue;
      }
      const double v = row != nullptr && i >= row_i0 && i < row_i1 ? row[i - row_i0] : kNaN;
      if (std::isnan(v)) {
        c.cost = unknown_cost;
        if (near_row) {
          const double dx = CellCenter(i, cs) - pose.x;
          if (std::abs(dx) <= near_box) {
            const double d = std::hypot(dx, dy);
            if (d <= near_unknown) c.flags |= kNearUnknown;
            if (d <= unknown_reach) {
              c.flags |= kHeldUnknown;
              w.lethal.push_back(index(i, j));
            }
          }
        }
      } else if (v <= 0.0) {
        if (!grid.IsObstacle({i, j})) {
          c.cost = static_cast<float>(1.0 / params_.v_min);  // a lone noisy cell
        } else {
          c.cost = unknown_cost;
          if (std::hypot(CellCenter(i, cs) - pose.x, dy) <= lethal_range) {
            c.flags |= kLethal;
            w.lethal.push_back(index(i, j));
          }
        }
      } else {
        c.cost = static_cast<float>(1.0 / v);
      }
      if (aware && c.cost < unknown_cost) {
        fast_i0 = std::min(fast_i0, i);
        fast_i1 = i + 1;
        row_fast_cost = std::min(row_fast_cost, c.cost);
      }
    }
    if (fast_i0 < fast_i1) {
      fast = {std::min(fast.i_min, fast_i0), std::min(fast.j_min, j), std::max(fast.i_max, fast_i1),
              std::max(fast.j_max, j + 1)};
      fast_cost = std::min(fast_cost, static_cast<double>(row_fast_cost));
    }
  }
  // Driven cells the map does not know are known ground at v_max: the cost pass took them as
  // unknown, so they are set here, after it (the driven cells are few; a pass that read a
  // driven flag per cell would first have to clear the whole grid's). Known, they are neither
  // near nor held unknown; the cost pass may have listed them in w.lethal as held, and the
  // inflation skips what is listed there and no longer in the stamp set.
  const float driven_cost = static_cast<float>(1.0 / params_.v_max);
  grid.ForEachDrivenCell(box, cs, [&](CellIndex c) {
    if (!std::isnan(grid.MapSpeed(c))) return;
    Scratch::Cell& cd = cell[index(c.i, c.j)];
    cd.cost = driven_cost;
    cd.flags &= static_cast<uint8_t>(~(kNearUnknown | kHeldUnknown));
    if (aware && cd.cost < unknown_cost) {
      fast = {std::min(fast.i_min, c.i), std::min(fast.j_min, c.j), std::max(fast.i_max, c.i + 1),
              std::max(fast.j_max, c.j + 1)};
      fast_cost = std::min(fast_cost, static_cast<double>(cd.cost));
    }
  });
  // Inflation: every cell whose centre is within `inflate` of the square of a lethal cell or of
  // a held unknown cell (the stamp set). Only the stamp set's cells on its edge need stamping (a
  // cell with an 8-neighbour inside the grid outside the set). w.lethal holds both kinds, in
  // the order found: stamping is a flag union, so the order does not matter.
  const std::vector<std::pair<int, int>> disc = InflationStamp(inflate, cs);
  for (const int64_t k : w.lethal) {
    if (!(cell[k].flags & (kLethal | kHeldUnknown))) continue;  // a driven cell (above)
    const int64_t x = k % nx, y = k / nx;
    bool edge = false;
    for (int dy = -1; dy <= 1 && !edge; ++dy) {
      for (int dx = -1; dx <= 1 && !edge; ++dx) {
        const int64_t xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
        if (!(cell[yy * nx + xx].flags & (kLethal | kHeldUnknown))) edge = true;
      }
    }
    if (!edge) continue;
    for (const auto& [di, dj] : disc) {
      const int64_t xx = x + di, yy = y + dj;
      if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
      cell[yy * nx + xx].flags |= kInflated;
    }
  }
  const int64_t s_idx = index(start.i, start.j);
  // Escape: a rover that stands in an inflated zone may leave it (inflated, not lethal, cells
  // within `inflate` of the start are passable).
  const bool escape = (cell[s_idx].flags & kInflated) != 0;
  auto passable = [&](int64_t k) {
    const uint8_t f = cell[k].flags;
    if (!(f & kMaybeImpassable) || k == s_idx) return true;
    if (f & (kLethal | kNearUnknown)) return false;
    return escape && (center_xy(k % nx, k / nx) - start_p).norm() <= inflate;
  };

  // Targets.
  const int64_t virtual_goal = n;
  double h_offset = 0;  // m subtracted from the heuristic's distance (goal radius targets)
  Eigen::Vector2d h_point = goal_p;
  if (goal_inside) {
    const int64_t g_idx = index(goal.i, goal.j);
    if (passable(g_idx)) {
      cell[g_idx].flags |= kTarget;
      h_point = center_xy(goal.i - box.i_min, goal.j - box.j_min);
    } else {
      bool any = false;
      const auto r = static_cast<int64_t>(std::ceil(goal_radius / cs)) + 1;
      for (int64_t j = goal.j - r; j <= goal.j + r; ++j) {
        for (int64_t i = goal.i - r; i <= goal.i + r; ++i) {
          if (!box.Contains({i, j})) continue;
          const int64_t k = index(i, j);
          if ((center_xy(i - box.i_min, j - box.j_min) - goal_p).norm() <= goal_radius &&
              passable(k)) {
            cell[k].flags |= kTarget;
            any = true;
          }
        }
      }
      if (!any) return PlanStatus::kNoPath;
      h_offset = goal_radius + cs;
    }
  }
  const double inv_vh = 1.0 / std::max(params_.v_max, params_.unknown_speed);
  // Unknown-aware (set_unknown_aware_heuristic): a lower bound on the time left that knows the
  // ground outside the box F of cells cheaper than unknown costs at least unknown_cost s/m.
  // A path of length L >= D (D: the straight distance to the targets) either stays outside F
  // (time >= u D) or enters it, covering at least a (the cell's distance to F) before and b
  // (the targets' distance to F) after it outside (time >= lo D + (u - lo)(a + b), lo: the
  // least cost inside). The bound is the smaller of the two. It is consistent: a move of
  // length l changes it by at most l u outside F and l lo inside, and a move across F's edge
  // (half of it on each side, F being whole cells) costs at least l (lo + u) / 2.
  const double u_h = static_cast<double>(unknown_cost);
  const double lo = std::min(inv_vh, fast_cost);
  const double fx0 = static_cast<double>(fast.i_min) * cs;
  const double fx1 = static_cast<double>(fast.i_max) * cs;
  const double fy0 = static_cast<double>(fast.j_min) * cs;
  const double fy1 = static_cast<double>(fast.j_max) * cs;
  auto to_fast = [&](const Eigen::Vector2d& q) {  // m from q to F (infinite when F is empty)
    if (fast.empty()) return kInf;
    const double ex = std::max({0.0, fx0 - q.x(), q.x() - fx1});
    const double ey = std::max({0.0, fy0 - q.y(), q.y() - fy1});
    // hypot(e, 0) is |e| exactly (C Annex F), and most cells A* meets lie beside or inside F:
    // the call is skipped there, with the same value.
    if (ex == 0.0) return ey;
    if (ey == 0.0) return ex;
    return std::hypot(ex, ey);
  };
  const double b_fast = aware ? std::max(0.0, to_fast(h_point) - h_offset) : 0.0;
  auto heuristic = [&](int64_t x, int64_t y) {
    const Eigen::Vector2d q = center_xy(x, y);
    const double dist = std::max(0.0, (q - h_point).norm() - h_offset);
    if (!aware) return dist * inv_vh;
    if (!(u_h > lo)) return dist * lo;
    return std::min(u_h * dist, lo * dist + (u_h - lo) * (to_fast(q) + b_fast));
  };

  // A*: (f, index) pairs, ties on the smaller index (OpenList).
  w.open_pos.resize(nz + 1);  // the virtual goal's too
  OpenList open(&w.open, w.open_pos.data());
  cell[s_idx].g = 0;
  open.Push(heuristic(start.i - box.i_min, start.j - box.j_min), s_idx, false);
  constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const double diag = cs * std::numbers::sqrt2;
  int64_t reached = -1;
  while (!open.empty()) {
    const int64_t k = open.Pop();
    if (k == virtual_goal) {
      ++nodes_expanded_;
      reached = k;
      break;
    }
    Scratch::Cell& ck_cell = cell[k];  // not closed: the list holds open cells only
    ck_cell.flags |= kClosed;
    ++nodes_expanded_;
    if (ck_cell.flags & kTarget) {
      reached = k;
      break;
    }
    const int64_t x = k % nx, y = k / nx;
    const double gk = ck_cell.g;
    const double ck = ck_cell.cost;
    // Off the grid's border every neighbour is in the grid.
    const bool border = x == 0 || y == 0 || x == nx - 1 || y == ny - 1;
    for (int d = 0; d < 8; ++d) {
      const int64_t xx = x + kDx[d], yy = y + kDy[d];
      if (border && (xx < 0 || yy < 0 || xx >= nx || yy >= ny)) continue;
      const int64_t m = yy * nx + xx;
      Scratch::Cell& cm = cell[m];
      if ((cm.flags & kClosed) || !passable(m)) continue;
      if (d >= 4 && (!passable(y * nx + xx) || !passable(yy * nx + x))) continue;
      const double gm = gk + (d >= 4 ? diag : cs) * 0.5 * (ck + cm.cost);
      if (gm < cm.g) {
        const bool queued = cm.g < kInf;  // reached and not closed: in the open list
        cm.g = gm;
        cm.move = static_cast<uint8_t>(d);
        open.Push(gm + heuristic(xx, yy), m, queued);
      }
    }
    if (!goal_inside && border) {
      const double gm = gk + (center_xy(x, y) - goal_p).norm() * unknown_cost;
      if (gm < g_virtual) {
        const bool queued = g_virtual < kInf;
        g_virtual = gm;
        parent_virtual = static_cast<int32_t>(k);
        open.Push(gm, virtual_goal, queued);
      }
    }
  }
  if (reached < 0) return PlanStatus::kNoPath;

  // The cell path, start first.
  std::vector<int64_t> cells;
  for (int64_t k = reached == virtual_goal ? parent_virtual : reached;; ) {
    cells.push_back(k);
    if (k == s_idx) break;
    const int d = cell[k].move;
    k -= kDx[d] + kDy[d] * nx;
  }
  std::reverse(cells.begin(), cells.end());
  std::vector<double> gs;
  gs.reserve(cells.size());
  for (int64_t k : cells) {
    gs.push_back(cell[k].g);
    cells_.push_back({box.i_min + k % nx, box.j_min + k / nx});
  }
  times_ = gs;
  auto cost_of = [&](int64_t k) { return cell[k].cost; };
  const SearchGrid<decltype(passable), decltype(cost_of)> search_grid{
      box, nx, ny, cs, cost_of, passable};
  *path = SmoothedPath(search_grid, cells, std::move(gs), start_p, goal_p, reached == virtual_goal,
                       reached == virtual_goal || h_offset == 0);
  return PlanStatus::kOk;
}

// The reference planner (set_reference_planner): the straightforward A* that Search must
// reproduce exactly, kept as written first. It allocates and fills every per-cell grid on
// every call.
PlanStatus PathPlanner::SearchReference(const CostGrid& grid, const Pose2& pose, double speed,
                                        const Eigen::Vector2d& goal_point, double goal_radius,
                                        std::vector<Eigen::Vector2d>* path) {
  const auto [cs, inflate, start_p, goal_p, start, goal, box, goal_inside] =
      Begin(grid, pose, goal_point);
  const int64_t nx = box.cols(), ny = box.rows();
  const int64_t n = nx * ny;
  auto index = [&](int64_t i, int64_t j) { return (j - box.j_min) * nx + (i - box.i_min); };
  auto center = [&](int64_t k) {
    return Eigen::Vector2d(CellCenter(box.i_min + k % nx, cs), CellCenter(box.j_min + k / nx, cs));
  };

  // Per-cell cost (s/m) and passability.
  enum : uint8_t { kFree = 0, kLethal = 1, kInflated = 2, kNearUnknown = 4, kHeldUnknown = 8 };
  std::vector<float> cost(static_cast<size_t>(n));
  std::vector<uint8_t> flags(static_cast<size_t>(n), kFree);
  std::vector<uint8_t> driven(static_cast<size_t>(n), 0);
  grid.ForEachDrivenCell(box, cs,
                    [&](CellIndex c) { driven[static_cast<size_t>(index(c.i, c.j))] = 1; });
  const double near_unknown = StoppingDistance(params_, speed);
  const double lethal_range = near_unknown + params_.block_horizon;
  const double unknown_reach = near_unknown + footprint_.WheelReach();
  const float unknown_cost = static_cast<float>(1.0 / params_.unknown_speed);
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      const auto k = static_cast<size_t>(index(i, j));
      double v = grid.MapSpeed({i, j});
      if (std::isnan(v) && driven[k]) v = params_.v_max;
      const double d = std::hypot(CellCenter(i, cs) - pose.x, CellCenter(j, cs) - pose.y);
      if (std::isnan(v)) {
        cost[k] = unknown_cost;
        if (d <= near_unknown) flags[k] = kNearUnknown;
        if (d <= unknown_reach) flags[k] |= kHeldUnknown;
      } else if (v <= 0.0) {
        if (!grid.IsObstacle({i, j})) {
          cost[k] = static_cast<float>(1.0 / params_.v_min);  // a lone noisy cell
        } else {
          cost[k] = unknown_cost;
          // Off the field (CostGrid::SetField): lethal at any range.
          if (d <= lethal_range || !grid.OnField({i, j})) flags[k] = kLethal;
        }
      } else {
        cost[k] = static_cast<float>(1.0 / v);
      }
    }
  }
  // Inflation: every cell whose centre is within `inflate` of the square of a lethal or a held
  // unknown cell. Only the cells on the edge of that set need stamping.
  const std::vector<std::pair<int, int>> disc = InflationStamp(inflate, cs);
  for (int64_t y = 0; y < ny; ++y) {
    for (int64_t x = 0; x < nx; ++x) {
      const int64_t k = y * nx + x;
      if (!(flags[static_cast<size_t>(k)] & (kLethal | kHeldUnknown))) continue;
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy) {
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int64_t xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
          if (!(flags[static_cast<size_t>(yy * nx + xx)] & (kLethal | kHeldUnknown))) edge = true;
        }
      }
      if (!edge) continue;
      for (const auto& [di, dj] : disc) {
        const int64_t xx = x + di, yy = y + dj;
        if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
        flags[static_cast<size_t>(yy * nx + xx)] |= kInflated;
      }
    }
  }
  const int64_t s_idx = index(start.i, start.j);
  // Escape: a rover that stands in an inflated zone may leave it (inflated, not lethal, cells
  // within `inflate` of the start are passable).
  const bool escape = (flags[static_cast<size_t>(s_idx)] & kInflated) != 0;
  auto passable = [&](int64_t k) {
    const uint8_t f = flags[static_cast<size_t>(k)];
    if (k == s_idx) return true;
    if (f & (kLethal | kNearUnknown)) return false;
    if (f & kInflated) return escape && (center(k) - start_p).norm() <= inflate;
    return true;
  };

  // Targets.
  const int64_t virtual_goal = n;
  std::vector<uint8_t> target;
  double h_offset = 0;  // m subtracted from the heuristic's distance (goal radius targets)
  Eigen::Vector2d h_point = goal_p;
  if (goal_inside) {
    const int64_t g_idx = index(goal.i, goal.j);
    target.assign(static_cast<size_t>(n), 0);
    if (passable(g_idx)) {
      target[static_cast<size_t>(g_idx)] = 1;
      h_point = center(g_idx);
    } else {
      bool any = false;
      const auto r = static_cast<int64_t>(std::ceil(goal_radius / cs)) + 1;
      for (int64_t j = goal.j - r; j <= goal.j + r; ++j) {
        for (int64_t i = goal.i - r; i <= goal.i + r; ++i) {
          if (!box.Contains({i, j})) continue;
          const int64_t k = index(i, j);
          if ((center(k) - goal_p).norm() <= goal_radius && passable(k)) {
            target[static_cast<size_t>(k)] = 1;
            any = true;
          }
        }
      }
      if (!any) return PlanStatus::kNoPath;
      h_offset = goal_radius + cs;
    }
  }
  const double inv_vh = 1.0 / std::max(params_.v_max, params_.unknown_speed);
  // The unknown-aware heuristic (set_unknown_aware_heuristic; its bound is explained in Search):
  // F, the box of the cells cheaper than unknown ground, and lo, the least of 1 / v_max and
  // their costs, found from the finished cost grid.
  const bool aware = unknown_aware_heuristic_;
  CellBox fast{box.i_max, box.j_max, box.i_min, box.j_min};  // empty
  double fast_cost = kInf;
  for (int64_t k = 0; k < n; ++k) {
    if (!(cost[static_cast<size_t>(k)] < unknown_cost)) continue;
    const int64_t i = box.i_min + k % nx, j = box.j_min + k / nx;
    fast = {std::min(fast.i_min, i), std::min(fast.j_min, j), std::max(fast.i_max, i + 1),
            std::max(fast.j_max, j + 1)};
    fast_cost = std::min(fast_cost, static_cast<double>(cost[static_cast<size_t>(k)]));
  }
  const double u_h = static_cast<double>(unknown_cost);
  const double lo = std::min(inv_vh, fast_cost);
  auto to_fast = [&](const Eigen::Vector2d& q) {
    if (fast.empty()) return kInf;
    const double x0 = static_cast<double>(fast.i_min) * cs;
    const double x1 = static_cast<double>(fast.i_max) * cs;
    const double y0 = static_cast<double>(fast.j_min) * cs;
    const double y1 = static_cast<double>(fast.j_max) * cs;
    return std::hypot(std::max({0.0, x0 - q.x(), q.x() - x1}),
                      std::max({0.0, y0 - q.y(), q.y() - y1}));
  };
  const double b_fast = aware ? std::max(0.0, to_fast(h_point) - h_offset) : 0.0;
  auto heuristic = [&](int64_t k) {
    const double dist = std::max(0.0, (center(k) - h_point).norm() - h_offset);
    if (!aware) return dist * inv_vh;
    if (!(u_h > lo)) return dist * lo;
    return std::min(u_h * dist, lo * dist + (u_h - lo) * (to_fast(center(k)) + b_fast));
  };

  // A*.
  std::vector<double> g(static_cast<size_t>(n + 1), kInf);
  std::vector<int32_t> parent(static_cast<size_t>(n + 1), -1);
  std::vector<uint8_t> closed(static_cast<size_t>(n + 1), 0);
  using Entry = std::pair<double, int64_t>;  // (f, index): ties break on the smaller index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  g[static_cast<size_t>(s_idx)] = 0;
  open.emplace(heuristic(s_idx), s_idx);
  constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const double diag = cs * std::numbers::sqrt2;
  int64_t reached = -1;
  while (!open.empty()) {
    const auto [f, k] = open.top();
    open.pop();
    if (closed[static_cast<size_t>(k)]) continue;
    closed[static_cast<size_t>(k)] = 1;
    ++nodes_expanded_;
    if (k == virtual_goal || (goal_inside && target[static_cast<size_t>(k)])) {
      reached = k;
      break;
    }
    const int64_t x = k % nx, y = k / nx;
    const double gk = g[static_cast<size_t>(k)];
    const double ck = cost[static_cast<size_t>(k)];
    for (int d = 0; d < 8; ++d) {
      const int64_t xx = x + kDx[d], yy = y + kDy[d];
      if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
      const int64_t m = yy * nx + xx;
      if (closed[static_cast<size_t>(m)] || !passable(m)) continue;
      if (d >= 4 && (!passable(y * nx + xx) || !passable(yy * nx + x))) continue;
      const double gm = gk + (d >= 4 ? diag : cs) * 0.5 * (ck + cost[static_cast<size_t>(m)]);
      if (gm < g[static_cast<size_t>(m)]) {
        g[static_cast<size_t>(m)] = gm;
        parent[static_cast<size_t>(m)] = static_cast<int32_t>(k);
        open.emplace(gm + heuristic(m), m);
      }
    }
    if (!goal_inside && (x == 0 || y == 0 || x == nx - 1 || y == ny - 1)) {
      const double gm = gk + (center(k) - goal_p).norm() * unknown_cost;
      if (gm < g[static_cast<size_t>(virtual_goal)]) {
        g[static_cast<size_t>(virtual_goal)] = gm;
        parent[static_cast<size_t>(virtual_goal)] = static_cast<int32_t>(k);
        open.emplace(gm, virtual_goal);
      }
    }
  }
  if (reached < 0) return PlanStatus::kNoPath;

  // The cell path, start first.
  std::vector<int64_t> cells;
  for (int64_t k = reached == virtual_goal ? parent[static_cast<size_t>(reached)] : reached; k >= 0;
       k = parent[static_cast<size_t>(k)]) {
    cells.push_back(k);
  }
  std::reverse(cells.begin(), cells.end());
  std::vector<double> gs;
  for (int64_t k : cells) {
    gs.push_back(g[static_cast<size_t>(k)]);
    cells_.push_back({box.i_min + k % nx, box.j_min + k / nx});
  }
  times_ = gs;
  auto cost_of = [&](int64_t k) { return cost[static_cast<size_t>(k)]; };
  const SearchGrid<decltype(passable), decltype(cost_of)> search_grid{
      box, nx, ny, cs, cost_of, passable};
  *path = SmoothedPath(search_grid, cells, std::move(gs), start_p, goal_p, reached == virtual_goal,
                       reached == virtual_goal || h_offset == 0);
  return PlanStatus::kOk;
}

}  // namespace rover
