#include "rover/core/navigation.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "rover/core/param_check.h"

namespace rover {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDefaultCellSize = 0.2;  // m, the planner's cells before any map arrives
// Largest planning grid that includes a far goal; beyond it the goal is reached from the edge.
constexpr int64_t kMaxGridCells = int64_t{2000} * 2000;
constexpr int kMaxShortcut = 2000;  // path vertices one straight shortcut may skip
// Recovery (navigation.h, file comment).
constexpr double kTrackSpacing = 0.1;    // m between the poses kept of the driven track
constexpr double kAtRest = 0.05;         // m/s: below it the rover is at rest
constexpr double kStalledCommand = 0.1;  // m/s: commanded at least this and at rest: stalled
constexpr double kReverseMargin = 0.5;   // m beyond the stopping distance checked backing up
constexpr double kTurnMin = 15.0 * std::numbers::pi / 180;  // rad: smaller errors: no turn
constexpr double kTurnStep = 5.0 * std::numbers::pi / 180;  // rad between checked headings
constexpr double kTurnDone = 2.0 * std::numbers::pi / 180;  // rad: close enough
constexpr double kTurnGain = 1.5;        // 1/s, yaw rate per rad of heading error
constexpr double kSteerSettle = 0.5;     // s with the wheels steering before a turn in place
constexpr double kTurnAim = 1.5;         // m along the new path: the heading to turn to

uint64_t CellKey(CellIndex c) { return ChunkKey(c.i, c.j); }

double WrapAngle(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

// Calls f(c) for every cell of side cs whose square overlaps the rectangle centred at (cx, cy)
// with heading yaw and half extents hx (along the heading), hy (closed sets, separating-axis
// test on both frames' axes).
template <typename F>
void ForEachCellOverlapping(double cx, double cy, double yaw, double hx, double hy, double cs,
                            F&& f) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double ex = std::abs(c) * hx + std::abs(s) * hy;  // world half extents of the rectangle
  const double ey = std::abs(s) * hx + std::abs(c) * hy;
  const double cell_r = 0.5 * cs * (std::abs(c) + std::abs(s));  // cell half extent on rect axes
  const int64_t i0 = AxisIndex(cx - ex, cs), i1 = AxisIndex(cx + ex, cs);
  const int64_t j0 = AxisIndex(cy - ey, cs), j1 = AxisIndex(cy + ey, cs);
  for (int64_t j = j0; j <= j1; ++j) {
    const double dy = CellCenter(j, cs) - cy;
    for (int64_t i = i0; i <= i1; ++i) {
      const double dx = CellCenter(i, cs) - cx;
      const double u = c * dx + s * dy, v = -s * dx + c * dy;
      if (std::abs(u) <= hx + cell_r && std::abs(v) <= hy + cell_r) f(CellIndex{i, j});
    }
  }
}

// The pose after driving the signed arclength d on a circle of signed curvature k.
Pose2 ArcPose(const Pose2& p, double k, double d) {
  if (std::abs(k) < 1e-9) return {p.x + std::cos(p.yaw) * d, p.y + std::sin(p.yaw) * d, p.yaw};
  const double yaw = p.yaw + k * d;
  return {p.x + (std::sin(yaw) - std::sin(p.yaw)) / k, p.y - (std::cos(yaw) - std::cos(p.yaw)) / k,
          yaw};
}

// The arclength of the point of the polyline pts (cumulative arclengths ss) nearest to pos,
// searching the segments from *seg on (those starting at most `window` m beyond *seg's start);
// *seg becomes the nearest one's (the first of equals).
double ProjectOntoPolyline(const std::vector<Eigen::Vector2d>& pts, const std::vector<double>& ss,
                           const Eigen::Vector2d& pos, double window, size_t* seg) {
  double best = kInf, s_proj = 0;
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

// The point at arclength s along the polyline pts (cumulative arclengths ss), clamped to it.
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

// The cell speed map value of c (NaN outside the raster).
double RasterValue(const Raster& r, CellIndex c) {
  if (r.values.size() == 0 || !r.box.Contains(c)) return kNaN;
  return r.at(c);
}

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

// The cell offsets (di, dj) whose centres lie within `inflate` (m) of the square of the cell
// at (0, 0), on a grid of `cs` m cells: the stamp both planners inflate a lethal cell with.
std::vector<std::pair<int, int>> InflationDisc(double inflate, double cs) {
  std::vector<std::pair<int, int>> disc;
  const auto r = static_cast<int>(std::ceil(inflate / cs + 0.5));
  for (int dj = -r; dj <= r; ++dj) {
    for (int di = -r; di <= r; ++di) {
      const double ex = std::max(0.0, std::abs(di) - 0.5) * cs;
      const double ey = std::max(0.0, std::abs(dj) - 0.5) * cs;
      if (ex * ex + ey * ey < inflate * inflate) disc.emplace_back(di, dj);
    }
  }
  return disc;
}

}  // namespace

// ---- Parameters ------------------------------------------------------------------------------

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

// ---- Speed maps ------------------------------------------------------------------------------

double SpeedFromRoughness(double r, const ControllerParams& p) {
  if (std::isnan(r)) return kNaN;
  r = std::clamp(r, 0.0, 1.0);
  if (r >= p.r_stop) return 0.0;
  return p.v_min + (p.v_max - p.v_min) * std::pow(1.0 - r, p.kappa);
}

namespace {

// The speed of a raster's roughness value (a float: see SpeedMapFromRoughness).
float RasterSpeedFromRoughness(float r, const ControllerParams& p) {
  return r >= static_cast<float>(p.r_stop) ? 0.0f : static_cast<float>(SpeedFromRoughness(r, p));
}

// The speed of a live roughness map's cell from its roughness and coverage layers as the
// rasters hold them (SpeedMapFromRoughnessMap): a cell without coverage is unknown.
float RoughnessMapCellSpeed(float roughness, float coverage, const ControllerParams& p) {
  if (!(coverage > 0.5f)) roughness = std::numeric_limits<float>::quiet_NaN();
  return RasterSpeedFromRoughness(roughness, p);
}

// The speed of a PTA cell from its kObstacle value (1, 0 or NaN) or, with the threshold,
// from its score (> threshold: obstacle).
float PtaCellSpeed(float score, double obstacle_threshold, const ControllerParams& p) {
  return std::isnan(score)            ? std::numeric_limits<float>::quiet_NaN()
         : score > obstacle_threshold ? 0.0f
                                      : static_cast<float>(p.v_max);
}

}  // namespace

Raster SpeedMapFromRoughness(const Raster& roughness, const ControllerParams& p) {
  Raster out = roughness;
  for (Eigen::Index k = 0; k < out.values.size(); ++k) {
    out.values.data()[k] = RasterSpeedFromRoughness(roughness.values.data()[k], p);
  }
  return out;
}

Raster SpeedMapFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p) {
  Raster r = map.Rasterize(RoughnessLayer::kRoughness, box);
  const Raster coverage = map.Rasterize(RoughnessLayer::kCoverage, box);
  for (Eigen::Index k = 0; k < r.values.size(); ++k) {
    r.values.data()[k] = RoughnessMapCellSpeed(r.values.data()[k], coverage.values.data()[k], p);
  }
  return r;
}

Raster SpeedMapFromPta(const Raster& pta_score, double obstacle_threshold,
                       const ControllerParams& p) {
  Raster out = pta_score;
  for (Eigen::Index k = 0; k < out.values.size(); ++k) {
    out.values.data()[k] = PtaCellSpeed(pta_score.values.data()[k], obstacle_threshold, p);
  }
  return out;
}

// kObstacle is 1 where the score exceeds 1 - alpha, 0 where it does not and NaN where it is
// unknown: against the threshold 0.5 it gives what SpeedMapFromPta gives the scores.
Raster SpeedMapFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p) {
  return SpeedMapFromPta(map.Rasterize(PtaLayer::kObstacle, box), 0.5, p);
}

void SpeedCellsFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p, std::vector<SpeedCell>* out) {
  for (const ChunkCells& chunk : map.last_updated()) {
    chunk.ForEachCell([&](CellIndex c) {
      if (!box.Contains(c)) return;
      const auto r = static_cast<float>(map.Value(RoughnessLayer::kRoughness, c));
      const auto coverage = static_cast<float>(map.Value(RoughnessLayer::kCoverage, c));
      out->push_back({c, RoughnessMapCellSpeed(r, coverage, p)});
    });
  }
}

void SpeedCellsFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p,
                          std::vector<SpeedCell>* out) {
  for (const ChunkCells& chunk : map.last_updated()) {
    chunk.ForEachCell([&](CellIndex c) {
      if (!box.Contains(c)) return;
      const auto obstacle = static_cast<float>(map.Value(PtaLayer::kObstacle, c));
      out->push_back({c, PtaCellSpeed(obstacle, 0.5, p)});
    });
  }
}

double FootprintQuantile(std::vector<double>& values, double q) {
  if (values.empty()) return kNaN;
  const size_t n = values.size();
  const size_t k = std::min(n - 1, static_cast<size_t>(std::floor(q * static_cast<double>(n))));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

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

const char* ToString(RecoveryReason r) {
  switch (r) {
    case RecoveryReason::kHeld:
      return "held";
    case RecoveryReason::kNoPath:
      return "no_path";
    case RecoveryReason::kStalled:
      return "stalled";
  }
  return "?";
}

// ---- Navigator -------------------------------------------------------------------------------

Navigator::Navigator(const ControllerParams& params, const RoverFootprint& footprint,
                     std::vector<Eigen::Vector2d> waypoints, double goal_radius)
    : params_(params),
      footprint_(footprint),
      waypoints_(std::move(waypoints)),
      goal_radius_(goal_radius) {
  params_.Validate();
  footprint_.Validate();
  if (waypoints_.empty()) throw std::invalid_argument("Navigator: waypoints is empty");
  CheckRangeOpen("Navigator", "goal_radius", goal_radius_, 0.0, 1e6, "m");
}

void Navigator::SetBlind(bool blind) {
  blind_ = blind;
  planned_ = false;
}

void Navigator::SetSpeedMap(Raster speed) {
  speed_ = std::move(speed);
  have_map_ = speed_.cell_size > 0;
  if (have_map_ && speed_.cell_size != driven_cell_size_) {
    driven_.clear();
    driven_cell_size_ = speed_.cell_size;
    for (const DrivenShape& s : driven_shapes_) Rasterize(s);
  }
}

void Navigator::UpdateSpeedMap(std::span<const SpeedCell> cells) {
  if (!have_map_) throw std::logic_error("Navigator::UpdateSpeedMap: no speed map (SetSpeedMap)");
  for (const SpeedCell& c : cells) {
    if (speed_.box.Contains(c.cell)) speed_.at(c.cell) = c.speed;
  }
}

void Navigator::Rasterize(const DrivenShape& s) {
  const double cs = driven_cell_size_;
  if (cs <= 0) return;
  if (s.disc) {
    const int64_t i0 = AxisIndex(s.pose.x - s.radius, cs), i1 = AxisIndex(s.pose.x + s.radius, cs);
    const int64_t j0 = AxisIndex(s.pose.y - s.radius, cs), j1 = AxisIndex(s.pose.y + s.radius, cs);
    for (int64_t j = j0; j <= j1; ++j) {
      for (int64_t i = i0; i <= i1; ++i) {
        if (std::hypot(CellCenter(i, cs) - s.pose.x, CellCenter(j, cs) - s.pose.y) <= s.radius) {
          driven_.insert(CellKey({i, j}));
        }
      }
    }
  } else {
    ForEachCellOverlapping(s.pose.x, s.pose.y, s.pose.yaw, footprint_.half_length,
                           footprint_.half_width, cs,
                           [&](CellIndex c) { driven_.insert(CellKey(c)); });
  }
}

void Navigator::MarkDriven(const Pose2& pose) {
  // The driven track (the way back of a recovery) grows while driving, not while recovering.
  if (phase_ == Phase::kDrive &&
      (track_.empty() || std::hypot(pose.x - track_.back().x, pose.y - track_.back().y) >=
                             kTrackSpacing)) {
    track_.push_back(pose);
  }
  DrivenShape s;
  s.pose = pose;
  s.radius = 0;
  driven_shapes_.push_back(s);
  Rasterize(s);
}

void Navigator::MarkDrivenDisc(const Eigen::Vector2d& center, double radius) {
  DrivenShape s;
  s.disc = true;
  s.pose = {center.x(), center.y(), 0.0};
  s.radius = radius;
  driven_shapes_.push_back(s);
  Rasterize(s);
}

bool Navigator::IsDriven(CellIndex c) const {
  return !driven_.empty() && driven_.count(CellKey(c)) > 0;
}

double Navigator::CellSpeed(CellIndex c) const {
  const double v = RasterValue(speed_, c);
  if (!std::isnan(v)) return v;
  return IsDriven(c) ? params_.v_max : kNaN;
}

bool Navigator::IsObstacle(CellIndex c) const {
  if (!(RasterValue(speed_, c) <= 0.0)) return false;
  int n = 0;
  for (int64_t dj = -1; dj <= 1; ++dj) {
    for (int64_t di = -1; di <= 1; ++di) {
      if ((di != 0 || dj != 0) && RasterValue(speed_, {c.i + di, c.j + dj}) <= 0.0) ++n;
    }
  }
  return n >= params_.min_blocked_neighbours;
}

double Navigator::StoppingDistance(double v) const {
  return v * v / (2.0 * params_.a_brake) + params_.margin;
}

double Navigator::WheelReach() const {
  double r = 0;
  for (const Eigen::Vector2d& w : footprint_.wheels) {
    r = std::max(r, std::hypot(std::abs(w.x()) + footprint_.wheel_half_length,
                               std::abs(w.y()) + footprint_.wheel_half_width));
  }
  return r;
}

double Navigator::FootprintSpeed(const Pose2& pose, double unknown_value) const {
  const double cs = have_map_ ? speed_.cell_size : kDefaultCellSize;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  // The chassis outline: no known blocked cell under it.
  bool blocked = false;
  ForEachCellOverlapping(pose.x, pose.y, pose.yaw, footprint_.half_length, footprint_.half_width,
                         cs, [&](CellIndex cell) {
                           if (!blocked && IsObstacle(cell)) blocked = true;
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
                             const double v = CellSpeed(cell);
                             values.push_back(std::isnan(v) ? unknown_value : v);
                           });
    w = std::min(w, FootprintQuantile(values, params_.footprint_quantile));
  }
  return std::min(w, params_.v_max);
}

void Navigator::AdvanceWaypoints(const Pose2& pose) {
  const Eigen::Vector2d p(pose.x, pose.y);
  while (!goal_reached_ && (waypoints_[current_] - p).norm() <= goal_radius_) {
    if (current_ + 1 == static_cast<int>(waypoints_.size())) {
      goal_reached_ = true;
    } else {
      ++current_;
    }
  }
}

void Navigator::BuildBlindPath(const Pose2& pose) {
  path_.clear();
  path_.emplace_back(pose.x, pose.y);
  for (size_t k = current_; k < waypoints_.size(); ++k) path_.push_back(waypoints_[k]);
}

PlanStatus Navigator::Replan(const Pose2& pose, double speed) {
  planned_ = true;
  AdvanceWaypoints(pose);
  path_seg_ = 0;
  if (goal_reached_) {
    path_.clear();
    status_ = PlanStatus::kGoalReached;
  } else if (blind_) {
    BuildBlindPath(pose);
    status_ = PlanStatus::kOk;
  } else {
    status_ = reference_planner_ ? SearchReference(pose, speed) : Search(pose, speed);
    if (status_ != PlanStatus::kOk) {
      path_.clear();
      plan_cells_.clear();
      plan_times_.clear();
    }
  }
  path_s_.assign(path_.size(), 0.0);
  for (size_t k = 1; k < path_.size(); ++k) {
    path_s_[k] = path_s_[k - 1] + (path_[k] - path_[k - 1]).norm();
  }
  return status_;
}

// ---- The planner -----------------------------------------------------------------------------

// Calls mark(cell) for the driven cells inside box: the cells driven at this cell size, or
// with no map yet the driven shapes (discs and outlines) rasterised at it.
template <typename Mark>
void Navigator::ForEachDrivenCell(const CellBox& box, double cs, Mark&& mark) const {
  if (driven_cell_size_ == cs) {
    for (uint64_t key : driven_) {
      const auto i = static_cast<int64_t>(static_cast<int32_t>(key >> 32));
      const auto j = static_cast<int64_t>(static_cast<int32_t>(key & 0xffffffffu));
      if (box.Contains({i, j})) mark(CellIndex{i, j});
    }
    return;
  }
  for (const DrivenShape& s : driven_shapes_) {
    auto inside = [&](CellIndex c) {
      if (box.Contains(c)) mark(c);
    };
    if (s.disc) {
      const int64_t r = static_cast<int64_t>(std::ceil(s.radius / cs)) + 1;
      const CellIndex c0 = CellOf(s.pose.x, s.pose.y, cs);
      for (int64_t j = c0.j - r; j <= c0.j + r; ++j) {
        for (int64_t i = c0.i - r; i <= c0.i + r; ++i) {
          if (std::hypot(CellCenter(i, cs) - s.pose.x, CellCenter(j, cs) - s.pose.y) <= s.radius) {
            inside({i, j});
          }
        }
      }
    } else {
      ForEachCellOverlapping(s.pose.x, s.pose.y, s.pose.yaw, footprint_.half_length,
                             footprint_.half_width, cs, inside);
    }
  }
}

// What both planners start from: the cells of the rover and the goal, and the grid (the map's
// box and the rover, and the goal unless that makes it too large, padded for the inflation).
Navigator::PlanFrame Navigator::BeginPlan(const Pose2& pose) {
  ++stats_.plans;
  plan_cells_.clear();
  plan_times_.clear();
  PlanFrame f;
  f.cs = have_map_ ? speed_.cell_size : kDefaultCellSize;
  const double cs = f.cs;
  f.start_p = Eigen::Vector2d(pose.x, pose.y);
  f.goal_p = waypoints_[current_];
  f.start = CellOf(pose.x, pose.y, cs);
  f.goal = CellOf(f.goal_p.x(), f.goal_p.y(), cs);
  f.inflate = footprint_.half_width + params_.clearance;  // m
  const auto pad = static_cast<int64_t>(std::ceil((f.inflate + 1.0) / cs)) + 1;
  const CellIndex& start = f.start;
  const CellIndex& goal = f.goal;
  CellBox box{start.i, start.j, start.i + 1, start.j + 1};
  if (have_map_ && !speed_.box.empty()) {
    box = {std::min(box.i_min, speed_.box.i_min), std::min(box.j_min, speed_.box.j_min),
           std::max(box.i_max, speed_.box.i_max), std::max(box.j_max, speed_.box.j_max)};
  }
  auto padded = [&](CellBox b) {
    return CellBox{b.i_min - pad, b.j_min - pad, b.i_max + pad, b.j_max + pad};
  };
  CellBox with_goal{std::min(box.i_min, goal.i), std::min(box.j_min, goal.j),
                    std::max(box.i_max, goal.i + 1), std::max(box.j_max, goal.j + 1)};
  with_goal = padded(with_goal);
  f.goal_inside = with_goal.rows() * with_goal.cols() <= kMaxGridCells;
  f.box = f.goal_inside ? with_goal : padded(box);
  return f;
}

// The planner. The same A* as SearchReference (below), cell for cell: the same grid, costs,
// flags, tie-breaks and arithmetic. What differs is what a call costs besides the expansions:
// the grids live in plan_ between calls (no allocation, no page faults), the targets are a flag,
// the distance to the rover is computed only for the cells whose flags need it, the inflation
// visits the lethal cells found by the cost pass instead of scanning the grid for them, and the
// expansion loop reads a cell's coordinates from the popped index once and computes its
// neighbours' heuristics from their coordinates (no divisions). What an expansion costs is cut
// too, without changing which cells A* expands or in what order: the open list holds each cell
// once (OpenList), the move a cell was reached by lives in its struct, and only the cells on the
// grid's border test their neighbours against its bounds. In the loop (measured on marscape and
// in a 240 m world) the expansions are 90% of a plan.
PlanStatus Navigator::Search(const Pose2& pose, double speed) {
  const auto [cs, inflate, start_p, goal_p, start, goal, box, goal_inside] = BeginPlan(pose);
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
  PlanScratch& w = plan_;
  w.cells.resize(nz);
  w.lethal.clear();
  PlanScratch::Cell* const cell = w.cells.data();
  double g_virtual = kInf;  // the virtual goal's (a far goal)
  int32_t parent_virtual = -1;
  const double near_unknown = StoppingDistance(speed);
  const double lethal_range = near_unknown + params_.block_horizon;
  const double unknown_reach = near_unknown + WheelReach();
  // No cell farther than this along x or y can lie within unknown_reach of the rover: hypot is
  // at least the larger of its arguments (the margin covers its last-bit rounding).
  const double near_box = unknown_reach * (1.0 + 1e-9) + 1e-9;
  const float unknown_cost = static_cast<float>(1.0 / params_.unknown_speed);
  const bool map_rows = speed_.values.size() != 0;
  // The unknown-aware heuristic's inputs: the box of the cells cheaper than unknown ground, and
  // the least cost (s/m) of any cell in it.
  const bool aware = unknown_aware_heuristic_;
  CellBox fast{box.i_max, box.j_max, box.i_min, box.j_min};  // empty
  double fast_cost = kInf;
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    const double dy = CellCenter(j, cs) - pose.y;
    // The row's speeds where it crosses the map (RasterValue without its per-cell tests).
    const float* row = nullptr;
    int64_t row_i0 = 0, row_i1 = 0;
    if (map_rows && j >= speed_.box.j_min && j < speed_.box.j_max) {
      row = &speed_.values(speed_.RowOf({speed_.box.i_min, j}), 0);
      row_i0 = speed_.box.i_min;
      row_i1 = speed_.box.i_max;
    }
    const bool near_row = std::abs(dy) <= near_box;
    PlanScratch::Cell* const row_cells = cell + (j - box.j_min) * nx;
    // The row's cells cheaper than unknown ground: [fast_i0, fast_i1), and their least cost.
    int64_t fast_i0 = box.i_max, fast_i1 = box.i_min;
    float row_fast_cost = std::numeric_limits<float>::infinity();
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      PlanScratch::Cell& c = row_cells[i - box.i_min];
      c = PlanScratch::Cell{};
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
        if (!IsObstacle({i, j})) {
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
  ForEachDrivenCell(box, cs, [&](CellIndex c) {
    if (!std::isnan(RasterValue(speed_, c))) return;
    PlanScratch::Cell& cd = cell[index(c.i, c.j)];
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
  const std::vector<std::pair<int, int>> disc = InflationDisc(inflate, cs);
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
      const auto r = static_cast<int64_t>(std::ceil(goal_radius_ / cs)) + 1;
      for (int64_t j = goal.j - r; j <= goal.j + r; ++j) {
        for (int64_t i = goal.i - r; i <= goal.i + r; ++i) {
          if (!box.Contains({i, j})) continue;
          const int64_t k = index(i, j);
          if ((center_xy(i - box.i_min, j - box.j_min) - goal_p).norm() <= goal_radius_ &&
              passable(k)) {
            cell[k].flags |= kTarget;
            any = true;
          }
        }
      }
      if (!any) return PlanStatus::kNoPath;
      h_offset = goal_radius_ + cs;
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
  const double fx0 = static_cast<double>(fast.i_min) * cs, fx1 = static_cast<double>(fast.i_max) * cs;
  const double fy0 = static_cast<double>(fast.j_min) * cs, fy1 = static_cast<double>(fast.j_max) * cs;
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
      ++stats_.nodes_expanded;
      reached = k;
      break;
    }
    PlanScratch::Cell& ck_cell = cell[k];  // not closed: the list holds open cells only
    ck_cell.flags |= kClosed;
    ++stats_.nodes_expanded;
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
      PlanScratch::Cell& cm = cell[m];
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
    plan_cells_.push_back({box.i_min + k % nx, box.j_min + k / nx});
  }
  plan_times_ = gs;
  auto cost_of = [&](int64_t k) { return cell[k].cost; };
  const SearchGrid<decltype(passable), decltype(cost_of)> grid{box, nx, ny, cs, cost_of, passable};
  path_ = SmoothedPath(grid, cells, std::move(gs), start_p, goal_p, reached == virtual_goal,
                       reached == virtual_goal || h_offset == 0);
  return PlanStatus::kOk;
}

// The reference planner (set_reference_planner): the straightforward A* that Search must
// reproduce exactly, kept as written first. It allocates and fills every per-cell grid on
// every call.
PlanStatus Navigator::SearchReference(const Pose2& pose, double speed) {
  const auto [cs, inflate, start_p, goal_p, start, goal, box, goal_inside] = BeginPlan(pose);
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
  ForEachDrivenCell(box, cs,
                    [&](CellIndex c) { driven[static_cast<size_t>(index(c.i, c.j))] = 1; });
  const double near_unknown = StoppingDistance(speed);
  const double lethal_range = near_unknown + params_.block_horizon;
  const double unknown_reach = near_unknown + WheelReach();
  const float unknown_cost = static_cast<float>(1.0 / params_.unknown_speed);
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      const auto k = static_cast<size_t>(index(i, j));
      double v = RasterValue(speed_, {i, j});
      if (std::isnan(v) && driven[k]) v = params_.v_max;
      const double d = std::hypot(CellCenter(i, cs) - pose.x, CellCenter(j, cs) - pose.y);
      if (std::isnan(v)) {
        cost[k] = unknown_cost;
        if (d <= near_unknown) flags[k] = kNearUnknown;
        if (d <= unknown_reach) flags[k] |= kHeldUnknown;
      } else if (v <= 0.0) {
        if (!IsObstacle({i, j})) {
          cost[k] = static_cast<float>(1.0 / params_.v_min);  // a lone noisy cell
        } else {
          cost[k] = unknown_cost;
          if (d <= lethal_range) flags[k] = kLethal;
        }
      } else {
        cost[k] = static_cast<float>(1.0 / v);
      }
    }
  }
  // Inflation: every cell whose centre is within `inflate` of the square of a lethal or a held
  // unknown cell. Only the cells on the edge of that set need stamping.
  const std::vector<std::pair<int, int>> disc = InflationDisc(inflate, cs);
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
      const auto r = static_cast<int64_t>(std::ceil(goal_radius_ / cs)) + 1;
      for (int64_t j = goal.j - r; j <= goal.j + r; ++j) {
        for (int64_t i = goal.i - r; i <= goal.i + r; ++i) {
          if (!box.Contains({i, j})) continue;
          const int64_t k = index(i, j);
          if ((center(k) - goal_p).norm() <= goal_radius_ && passable(k)) {
            target[static_cast<size_t>(k)] = 1;
            any = true;
          }
        }
      }
      if (!any) return PlanStatus::kNoPath;
      h_offset = goal_radius_ + cs;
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
    ++stats_.nodes_expanded;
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
    plan_cells_.push_back({box.i_min + k % nx, box.j_min + k / nx});
  }
  plan_times_ = gs;
  auto cost_of = [&](int64_t k) { return cost[static_cast<size_t>(k)]; };
  const SearchGrid<decltype(passable), decltype(cost_of)> grid{box, nx, ny, cs, cost_of, passable};
  path_ = SmoothedPath(grid, cells, std::move(gs), start_p, goal_p, reached == virtual_goal,
                       reached == virtual_goal || h_offset == 0);
  return PlanStatus::kOk;
}

// ---- Recovery --------------------------------------------------------------------------------

bool Navigator::KnownAndFree(const Pose2& pose) const {
  const double cs = have_map_ ? speed_.cell_size : kDefaultCellSize;
  bool ok = true;
  ForEachCellOverlapping(pose.x, pose.y, pose.yaw, footprint_.half_length, footprint_.half_width,
                         cs, [&](CellIndex cell) {
                           // Ground the rover has covered is known: it stood there, whatever
                           // the map came to say of it (a small rock it rolled over, noise).
                           if (!ok || IsDriven(cell)) return;
                           const double v = RasterValue(speed_, cell);
                           if (!(v > 0.0)) ok = false;  // unknown or blocked
                         });
  return ok;
}

void Navigator::WatchForRecovery(const Pose2& pose, double measured_speed, const NavCommand& cmd,
                                 double dt) {
  if (blind_ || params_.recovery_attempts == 0 || goal_reached_) return;
  const ControllerParams& p = params_;
  const double distance = (waypoints_[current_] - Eigen::Vector2d(pose.x, pose.y)).norm();
  if (progress_waypoint_ != current_) {  // a new waypoint: progress
    progress_waypoint_ = current_;
    best_distance_ = distance;
    attempts_in_row_ = 0;
  }
  best_distance_ = std::min(best_distance_, distance);
  if (attempts_in_row_ > 0 && distance < progress_ref_ - p.recovery_progress) {
    attempts_in_row_ = 0;
  }
  const bool at_rest = std::abs(measured_speed) < kAtRest;
  held_s_ = status_ == PlanStatus::kOk && at_rest && cmd.speed_limit < kAtRest ? held_s_ + dt : 0;
  no_path_s_ = status_ == PlanStatus::kNoPath ? no_path_s_ + dt : 0;
  stalled_s_ = status_ == PlanStatus::kOk && at_rest && cmd.speed >= kStalledCommand
                   ? stalled_s_ + dt
                   : 0;
  if (attempts_in_row_ >= p.recovery_attempts) return;
  if (held_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kHeld);
  } else if (no_path_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kNoPath);
  } else if (stalled_s_ >= p.recovery_wait - 1e-9) {
    StartRecovery(pose, RecoveryReason::kStalled);
  }
}

void Navigator::StartRecovery(const Pose2& pose, RecoveryReason reason) {
  RecoveryRecord r;
  r.attempt = ++attempts_in_row_;
  r.reason = reason;
  r.start_step = stats_.control_steps;
  r.start = pose;
  recovery_log_.push_back(r);
  progress_ref_ = best_distance_;
  held_s_ = no_path_s_ = stalled_s_ = 0;
  last_command_ = 0;  // it is at rest (or pushing against what holds it): back up from rest

  // The way back: from the rover along its track, newest pose first, then straight on.
  const double want = params_.recovery_distance + params_.lookahead_min;
  reverse_path_.assign(1, Eigen::Vector2d(pose.x, pose.y));
  reverse_track_.assign(1, track_.size());
  double length = 0;
  for (size_t k = track_.size(); k-- > 0 && length < want;) {
    const Eigen::Vector2d q(track_[k].x, track_[k].y);
    const double step = (q - reverse_path_.back()).norm();
    if (step < 0.5 * kTrackSpacing) {
      reverse_track_.back() = k + 1;
      continue;
    }
    length += step;
    reverse_path_.push_back(q);
    reverse_track_.push_back(k + 1);
  }
  if (length < want) {
    const size_t n = reverse_path_.size();
    Eigen::Vector2d dir = n >= 2 ? Eigen::Vector2d(reverse_path_[n - 1] - reverse_path_[n - 2])
                                 : Eigen::Vector2d(-std::cos(pose.yaw), -std::sin(pose.yaw));
    dir.normalize();
    reverse_path_.push_back(reverse_path_.back() + (want - length) * dir);
    reverse_track_.push_back(0);
    length = want;
  }
  reverse_s_.assign(reverse_path_.size(), 0.0);
  for (size_t k = 1; k < reverse_path_.size(); ++k) {
    reverse_s_[k] = reverse_s_[k - 1] + (reverse_path_[k] - reverse_path_[k - 1]).norm();
  }
  reverse_seg_ = 0;
  reverse_target_s_ = params_.recovery_distance;
  phase_ = Phase::kReverse;
  phase_s_ = 0;
}

NavCommand Navigator::RecoveryControl(const Pose2& pose, double measured_speed, double dt) {
  const ControllerParams& p = params_;
  RecoveryRecord& rec = recovery_log_.back();
  phase_s_ += dt;
  NavCommand cmd;
  const Eigen::Vector2d pos(pose.x, pose.y);
  if (phase_ == Phase::kReverse) {
    // Where the rover is along the way back (searching on from the last segment).
    const double s_proj = ProjectOntoPolyline(reverse_path_, reverse_s_, pos, kInf, &reverse_seg_);
    rec.reversed_m = std::max(rec.reversed_m, s_proj);
    // The track the rover has backed over is undone.
    for (size_t v = 1; v < reverse_path_.size() && reverse_s_[v] <= s_proj; ++v) {
      track_.resize(std::min(track_.size(), reverse_track_[v]));
    }
    const double remaining = reverse_target_s_ - s_proj;
    bool done = remaining <= 0.02 ||
                phase_s_ > 2.0 * p.recovery_distance / p.recovery_speed + 2.0;  // it cannot move

    // Pure pursuit backward: the circle tangent to the chassis x axis through the target.
    const Eigen::Vector2d target =
        PolylinePoint(reverse_path_, reverse_s_, s_proj + p.lookahead_min);
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    const Eigen::Vector2d rel = target - pos;
    const double lx = c * rel.x() + s * rel.y(), ly = -s * rel.x() + c * rel.y();
    const double d2 = lx * lx + ly * ly;
    double curvature = d2 > 1e-12 ? 2.0 * ly / d2 : 0.0;
    curvature = std::clamp(curvature, -footprint_.max_curvature, footprint_.max_curvature);

    // Only onto known, obstacle-free ground: the outline along the backward arc out to the
    // stopping distance and a margin (no farther than it is to go).
    const double u_now = std::max(0.0, -last_command_);
    const double cs = have_map_ ? speed_.cell_size : kDefaultCellSize;
    const double step = 0.5 * cs;
    const double check = std::min(std::max(remaining, step),
                                  u_now * u_now / (2.0 * p.a_brake) + kReverseMargin);
    for (double d = step; d <= check + 1e-9 && !done; d += step) {
      if (!KnownAndFree(ArcPose(pose, curvature, -d))) done = true;
    }
    const double limit =
        done ? 0.0
             : std::min(p.recovery_speed, std::sqrt(2.0 * p.a_brake * std::max(0.0, remaining)));
    const double lowest = std::max(0.0, u_now - p.a_brake * dt);
    const double u = std::clamp(limit, lowest, std::max(lowest, u_now + p.a_accel * dt));
    cmd.speed = -u;
    cmd.curvature = curvature;
    cmd.speed_limit = -limit;
    last_command_ = cmd.speed;
    last_curvature_ = curvature;
    if (done) {
      phase_ = Phase::kSettle;
      phase_s_ = 0;
    }
    return cmd;
  }
  if (phase_ == Phase::kSettle) {
    // Brake to rest (backing up, or turning), then replan and turn.
    const double u_now = std::max(0.0, -last_command_);
    const double u = std::max(0.0, u_now - p.a_brake * dt);
    cmd.speed = -u;
    cmd.curvature = last_curvature_;
    last_command_ = cmd.speed;
    if (u == 0 && (std::abs(measured_speed) < kAtRest || phase_s_ > 3.0)) BeginTurnOrFinish(pose);
    return cmd;
  }
  // Phase::kTurn: the wheels are steered first, then the rover turns to the target heading.
  cmd.turn_in_place = true;
  const double error = WrapAngle(turn_target_yaw_ - pose.yaw);
  const double planned = std::abs(WrapAngle(turn_target_yaw_ - turn_start_yaw_));
  if (phase_s_ <= kSteerSettle) return cmd;
  if (std::abs(error) < kTurnDone ||
      phase_s_ > kSteerSettle + 2.0 * planned / p.recovery_turn_rate + 2.0) {
    rec.turned_rad = WrapAngle(pose.yaw - turn_start_yaw_);
    FinishRecovery(pose);
    return cmd;  // yaw_rate 0: the wheels stop
  }
  cmd.yaw_rate = std::clamp(kTurnGain * error, -p.recovery_turn_rate, p.recovery_turn_rate);
  return cmd;
}

void Navigator::BeginTurnOrFinish(const Pose2& pose) {
  Replan(pose, 0.0);
  if (status_ != PlanStatus::kOk || path_.size() < 2 || !footprint_.can_turn_in_place) {
    FinishRecovery(pose);
    return;
  }
  // The heading of the new path: toward its point kTurnAim along.
  const Eigen::Vector2d pos(pose.x, pose.y);
  const Eigen::Vector2d aim = PolylinePoint(path_, path_s_, kTurnAim);
  if ((aim - pos).norm() < 0.5 * kTurnAim) {
    FinishRecovery(pose);
    return;
  }
  const double error = WrapAngle(std::atan2(aim.y() - pos.y(), aim.x() - pos.x()) - pose.yaw);
  if (std::abs(error) < kTurnMin) {
    FinishRecovery(pose);
    return;
  }
  // As far toward it as the outline stays on known, obstacle-free cells.
  const double dir = error > 0 ? 1.0 : -1.0;
  double reach = 0;
  for (double a = kTurnStep;; a += kTurnStep) {
    const double to = std::min(a, std::abs(error));
    if (!KnownAndFree({pose.x, pose.y, pose.yaw + dir * to})) break;
    reach = to;
    if (to >= std::abs(error)) break;
  }
  if (reach < kTurnMin) {
    FinishRecovery(pose);
    return;
  }
  turn_start_yaw_ = pose.yaw;
  turn_target_yaw_ = pose.yaw + dir * reach;
  phase_ = Phase::kTurn;
  phase_s_ = 0;
}

void Navigator::FinishRecovery(const Pose2& pose) {
  RecoveryRecord& rec = recovery_log_.back();
  Replan(pose, 0.0);
  rec.end_step = stats_.control_steps;
  rec.plan_after = status_;
  phase_ = Phase::kDrive;
  // Driving restarts from rest with straight wheels: the rate limit from 0 and the arc rule
  // with no previous curvature to hold (navigation.h, Recovery, step 4).
  last_command_ = 0;
  last_curvature_ = 0;
  held_s_ = no_path_s_ = stalled_s_ = 0;
}

// ---- The controller --------------------------------------------------------------------------

NavCommand Navigator::Control(const Pose2& pose, double measured_speed, double dt) {
  ++stats_.control_steps;
  if (stats_.control_steps == 1) last_command_ = std::max(0.0, measured_speed);
  if (!planned_) Replan(pose, measured_speed);
  const int before = current_;
  AdvanceWaypoints(pose);
  if (goal_reached_) {
    path_.clear();
    path_s_.clear();
    status_ = PlanStatus::kGoalReached;
  } else if (current_ != before) {
    Replan(pose, measured_speed);
  }
  if (phase_ != Phase::kDrive) return RecoveryControl(pose, measured_speed, dt);
  const NavCommand cmd = DriveControl(pose, measured_speed, dt);
  WatchForRecovery(pose, measured_speed, cmd, dt);
  return cmd;
}

NavCommand Navigator::DriveControl(const Pose2& pose, double measured_speed, double dt) {
  const ControllerParams& p = params_;
  NavCommand cmd;
  double limit = 0.0;
  double curvature = 0.0;
  if (status_ == PlanStatus::kOk && path_.size() >= 2) {
    const Eigen::Vector2d pos(pose.x, pose.y);
    // Projection onto the path, searching forward from the last segment over 10 m.
    const double s_proj = ProjectOntoPolyline(path_, path_s_, pos, 10.0, &path_seg_);
    const double s_end = path_s_.back();
    auto point_at = [&](double s, double* yaw) {
      s = std::clamp(s, 0.0, s_end);
      size_t k = static_cast<size_t>(std::upper_bound(path_s_.begin(), path_s_.end(), s) -
                                     path_s_.begin());
      k = std::clamp<size_t>(k, 1, path_.size() - 1) - 1;
      while (k + 2 < path_.size() && path_s_[k + 1] - path_s_[k] <= 0) ++k;
      const Eigen::Vector2d a = path_[k], b = path_[k + 1];
      const double l = path_s_[k + 1] - path_s_[k];
      const double u = l > 0 ? (s - path_s_[k]) / l : 0.0;
      if (yaw != nullptr) *yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
      return Eigen::Vector2d(a + u * (b - a));
    };

    // Pure pursuit, the lookahead shortened until the chord stays near the path.
    const double v_now = std::max(measured_speed, last_command_);
    const double lookahead = p.lookahead_min + p.lookahead_gain * v_now;
    const double tol = std::max(0.05, 0.5 * p.clearance);
    double l = lookahead;
    Eigen::Vector2d target = point_at(s_proj + l, nullptr);
    for (int iter = 0; iter < 20 && l > 0.3; ++iter) {
      double worst = 0;
      const Eigen::Vector2d chord = target - pos;
      const double c2 = chord.squaredNorm();
      for (size_t k = path_seg_ + 1; k < path_.size() && path_s_[k] < s_proj + l; ++k) {
        const double u = c2 > 0 ? std::clamp((path_[k] - pos).dot(chord) / c2, 0.0, 1.0) : 0.0;
        worst = std::max(worst, (pos + u * chord - path_[k]).norm());
      }
      if (worst <= tol) break;
      l *= 0.7;
      target = point_at(s_proj + l, nullptr);
    }
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    const Eigen::Vector2d rel = target - pos;
    const double lx = c * rel.x() + s * rel.y(), ly = -s * rel.x() + c * rel.y();
    const double d2 = lx * lx + ly * ly;
    curvature = d2 > 1e-12 ? 2.0 * ly / d2 : 0.0;
    // A target behind the rover: turn toward it as tightly as it can (2 ly / d^2 would be small).
    if (lx < 0) curvature = ly >= 0 ? footprint_.max_curvature : -footprint_.max_curvature;
    curvature = std::clamp(curvature, -footprint_.max_curvature, footprint_.max_curvature);

    // Length of the pure-pursuit arc from the rover to the target (the chord when the clamp
    // keeps the arc from reaching it); beyond the target the path's own samples hold.
    const double chord = std::sqrt(d2);
    double arc_to_target = chord;
    if (std::abs(curvature) > 1e-9 && std::abs(curvature) * chord <= 2.0) {
      arc_to_target =
          std::max(chord, 2.0 * std::asin(std::abs(curvature) * chord / 2) / std::abs(curvature));
    }

    // The speed: the braking envelope over the swept footprint along the path (file comment).
    const double cs = have_map_ ? speed_.cell_size : kDefaultCellSize;
    const double step = 0.5 * cs;
    const double a = p.a_brake;
    const double v_ref =
        std::min(p.v_max, std::max(measured_speed, last_command_ + p.a_accel * dt));
    const double d_unknown = StoppingDistance(v_ref);
    const double d_scan = StoppingDistance(p.v_max) + 2.0 * step;
    auto envelope = [&](double w, double d, double slack) {
      return std::sqrt(w * w + 2.0 * a * std::max(0.0, d - slack));
    };
    limit = p.v_max;
    double half_base = 0;  // m, half the distance between the front and rear axles
    for (const Eigen::Vector2d& w : footprint_.wheels)
      half_base = std::max(half_base, std::abs(w.x()));
    // Beyond this distance no constraint can lower the limit any more (w >= 0).
    auto beyond_reach = [&](double d) {
      return 2.0 * a * std::max(0.0, d - p.margin - step) >= limit * limit;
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
        const Eigen::Vector2d pt = point_at(s_proj + d, &yaw);
        const Eigen::Vector2d ahead = point_at(s_proj + d + half_base, nullptr);
        const Eigen::Vector2d behind = point_at(s_proj + d - half_base, nullptr);
        const double straddle = (ahead - behind).squaredNorm() > 1e-12
                                    ? std::atan2(ahead.y() - behind.y(), ahead.x() - behind.x())
                                    : yaw;
        q = {pt.x(), pt.y(), straddle};
      }
      if (!blind_) {
        const double w = FootprintSpeed(q, d <= d_unknown ? 0.0 : p.v_min);
        limit = std::min(limit, envelope(w, d, p.margin + step));
      }
      if (k > 0) {
        // The path's mean curvature over the lookahead from here.
        double yaw2 = 0;
        point_at(s_proj + d + lookahead, &yaw2);
        const double span = std::min(lookahead, s_end - (s_proj + d));
        if (span > step) {
          const double kappa = std::abs(WrapAngle(yaw2 - yaw)) / span;
          if (kappa > 1e-9) {
            limit = std::min(limit, envelope(std::sqrt(p.max_lateral_accel / kappa), d, step));
          }
        }
      }
    }
    // The turn at the rover (v^2 |curvature| <= max_lateral_accel), and the same envelope along
    // the arc the rover drives to the pursuit target with this curvature: off the path (a fresh
    // plan, a sharp corner) it still stops before what lies ahead of it.
    auto arc_limit = [&](double k_arc) {
      double lim = p.v_max;
      if (blind_) return lim;
      const double arc_end = std::min(StoppingDistance(v_ref), arc_to_target) + 2.0 * step;
      for (int k = 1; k * step <= arc_end && lim > 0; ++k) {
        const double d = k * step;
        if (2.0 * a * std::max(0.0, d - p.margin - step) >= lim * lim) break;
        Pose2 q{pose.x + c * d, pose.y + s * d, pose.yaw};
        if (std::abs(k_arc) > 1e-9) {
          q.yaw = pose.yaw + k_arc * d;
          q.x = pose.x + (std::sin(q.yaw) - s) / k_arc;
          q.y = pose.y - (std::cos(q.yaw) - c) / k_arc;
        }
        const double w = FootprintSpeed(q, d <= d_unknown ? 0.0 : p.v_min);
        lim = std::min(lim, envelope(w, d, p.margin + step));
      }
      return lim;
    };
    double arc = arc_limit(curvature);
    // A new curvature whose arc the rover can no longer stop on (a replan that switched sides
    // of an obstacle) is refused while the previous arc, checked last step, is better: the
    // rover keeps turning as it did and brakes.
    if (stats_.control_steps > 1 && curvature != last_curvature_ &&
        arc < last_command_ - p.a_brake * dt) {
      const double keep = arc_limit(last_curvature_);
      if (keep > arc) {
        arc = keep;
        curvature = last_curvature_;
      }
    }
    limit = std::min(limit, arc);
    if (std::abs(curvature) > 0) {
      limit = std::min(limit, std::sqrt(p.max_lateral_accel / std::abs(curvature)));
    }
  }
  cmd.speed_limit = limit;
  const double lowest = std::max(0.0, last_command_ - p.a_brake * dt);
  cmd.speed = std::clamp(limit, lowest, std::max(lowest, last_command_ + p.a_accel * dt));
  cmd.curvature = curvature;
  last_command_ = cmd.speed;
  last_curvature_ = curvature;
  return cmd;
}

}  // namespace rover
