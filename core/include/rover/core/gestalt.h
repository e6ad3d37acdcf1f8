// GESTALT (Goldberg, Maimone and Matthies, "Stereo vision and rover navigation software for
// planetary exploration", 2002): the grid-based traversability analysis flown on MER and MSL.
// Each cell is judged by a plane fitted to the ground around it, a patch the size of a part of
// the rover, and by three hazards read off that fit: step, tilt and roughness.
//
// The patch of cell c is the disc of cells whose centres lie within patch_radius of c's centre
// (29 cells at the defaults). A least-squares plane z = a x + b y + h is fitted to every point in
// those cells, in c's frame: x, y from c's centre, z from a reference height (the first point of
// the first patch cell holding points, c itself when it has any). Each cell keeps running sums
// of its points in its own local frame (x, y from its centre, z from its first point z0, for
// numerical stability far from the origin); at an update a cell's sums become its mean and
// centred second moments, and a patch combines its cells' moments after shifting each mean by
// the cell's offset (centre offset, z0 difference) with the parallel-axis rule
//   M2(patch) = sum over cells q of [ M2(q) + n_q (mean_q - mean)(mean_q - mean)^T ],
// which adds only non-negative centred terms, never large raw sums that cancel.
//
// The three hazards, each mapped to a goodness in [0, 1]: 1 at or below its safe value, 0 at or
// above its unsafe value, linear between.
//   1. step: the largest height difference across the patch relative to the plane (a smooth
//      slope is no step): max over the patch's points of (z - plane) minus their min. Cells keep
//      only the min and max z of their points, so the plane is evaluated at each cell's centre,
//      and the plane's variation across the cell, |a| cs/2 + |b| cs/2, is added to the max and
//      taken from the min: CONSERVATIVE, the step is an upper bound of the points' true one and
//      never misses a step because the points' positions in their cell are not kept. The bound
//      exceeds the truth by at most 2 (|a| + |b|) cs (on a perfect plane the step is at most
//      that, 0.1 m for a 10 degree plane at 0.2 m cells). The plane fitted across a ledge or a
//      rock is itself steep, so an optimistic bound (the variation taken the other way) misses
//      ledges well above step_unsafe (a 0.4 m ledge on a cell boundary measures 0.2 m next to
//      it, GestaltLedgeTest); an over-estimate is the safe side for a rover. The
//      price, at 0.2 m cells, is a step of up to 0.57 tan(tilt) on a smooth plane (points
//      filling every cell, the slope along a diagonal): below step_safe up to 14.8 deg, and
//      at step_unsafe from 28 deg, where the tilt's goodness is 0.13.
//   2. tilt: the plane's slope angle atan(sqrt(a^2 + b^2)).
//   3. roughness: the RMS residual of the plane fit over the patch's points.
// A cell's goodness is the least of the three, its hazard 1 - goodness, and its certainty
// min(1, points in the patch / full_certainty_points).
//
// Unknown (NaN in every layer but kPatchPoints): fewer than min_points points in the patch, or
// points that do not spread over it: the smaller eigenvalue of their (x, y) covariance below
// min_spread^2 (or its determinant below singular_tolerance times a full disc's, R^2/4 per axis,
// squared, which guards the plane's solve where min_spread is 0). A single scan line, a strip
// of one or two cells, or all points in one cell (whose standard deviation is at most
// cs / sqrt(12) = 0.058 m at 0.2 m cells) is not evidence of the ground's shape across the
// patch: such a cell is neither drivable nor blocked, but unknown.
//
// Incremental: a point added to cell q changes the patch of every cell whose disc holds q.
// Update() summarises the cells that received points and reassesses every cell within the
// window half-width k = floor(patch_radius / cell_size) cells of one (the square of side 2k + 1
// that holds the disc; its corners are reassessed unchanged), creating the chunks that window
// reaches so that no cell next to data lacks a chunk to hold its result. Cost: linear in the
// touched cells times the disc's cells.
//
// Use:
//   rover::GestaltMap map(params);   // throws std::invalid_argument on a bad parameter
//   map.AddPoints(points);           // O(1) per point; marks cells dirty
//   map.Update();                    // reassesses the patches the new points fall in
//   rover::Raster r = map.Rasterize(rover::GestaltLayer::kHazard, map.AssessedBounds());
#ifndef ROVER_CORE_GESTALT_H_
#define ROVER_CORE_GESTALT_H_

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "rover/core/chunked_grid.h"
#include "rover/core/grid_index.h"
#include "rover/core/point.h"
#include "rover/core/point_ingest.h"
#include "rover/core/raster.h"

namespace rover {

// Angles are radians here (files and flags give degrees). The defaults follow the bench's
// default rover (models/rover.xml, RoughnessParams::delta and roll_limit).
struct GestaltParams {
  double cell_size = 0.2;  // m, side of a square cell (the roughness map's grid convention)
  // m, radius of the patch disc (cell centres within it), in [cell_size / 2, 17 cell_size):
  // the update's window, floor(patch_radius / cell_size) cells, spans at most one chunk.
  // GESTALT as flown fits rover-sized patches and does not grow hazards afterwards; the bench's
  // planner inflates every blocked cell by the rover's half width plus clearance (0.85 + 0.2 m),
  // so a rover-sized disc (1.1 m) would count the rover's size twice and close gaps the rover
  // fits through. 0.6 m: the disc's 1.2 m diameter is the wheelbase (track 1.4 m), the span over
  // which the ground sets the chassis's attitude, so the plane's tilt is about the tilt the
  // rover would take there; a rock blocks the cells within 0.6 m of it, and the planner's
  // inflation adds the rover's half width and clearance to that.
  double patch_radius = 0.6;
  // m, step height: safe at half the rover's obstacle height (0.3 m, what it can climb),
  // unsafe at it.
  double step_safe = 0.15;
  double step_unsafe = 0.30;
  // rad, plane tilt: unsafe at the rover's roll and pitch limit (30 deg), safe at half of it.
  double tilt_safe = 0.2617993877991494;    // 15 deg
  double tilt_unsafe = 0.5235987755982988;  // 30 deg
  // m, RMS residual of the fit against the chassis's ground clearance (0.40 m under the chassis
  // box, models/rover.xml). A rough surface's high points stand about 2.5 RMS above its mean
  // plane (99% of a Gaussian's heights lie below): at the unsafe 0.15 m (3/8 of the clearance)
  // they reach 0.375 m, the chassis with wheels near the mean plane touches them; at the safe
  // 0.05 m they stay under 0.125 m, a third of the clearance.
  double roughness_safe = 0.05;
  double roughness_unsafe = 0.15;
  // A patch with fewer points is unknown. 10: the RMS residual of a 3-parameter fit is then known
  // to about 1 / sqrt(2 (10 - 3)) = 27%, the tilt under 2 cm noise to about 1.2 deg.
  int min_points = 10;
  // m, in [0, patch_radius / 2): a patch whose points' (x, y) standard deviation across their
  // narrowest direction is below this is unknown (a full disc's is about patch_radius / 2 =
  // 0.3 m; 0.1 m asks for a strip some 0.35 m or two cells wide at least).
  double min_spread = 0.1;
  // Points for certainty 1, >= 1. A plane's tilt from n points spread over the disc (x standard
  // deviation ~ patch_radius / 2) under the LiDAR's 2 cm noise has a standard error of about
  // 0.02 / (0.3 sqrt(n)) rad: 0.5 deg at 50 points, a thirtieth of the 15 deg from safe to
  // unsafe, and the RMS residual is then known to 1 / sqrt(2 n) = 10%.
  double full_certainty_points = 50.0;
  // The fit is singular when the determinant of its (x, y) covariance is below this times that
  // of a uniformly covered disc, (patch_radius^2 / 4)^2; in [0, 1].
  double singular_tolerance = 1e-9;

  // Throws std::invalid_argument naming the parameter, its value and the valid range.
  void Validate() const;
};

// Every per-cell quantity the map computes. Unknown values are NaN; kPatchPoints is a count in
// every cell (0 where the patch holds no point or the cell was never assessed).
// Blocking is the caller's: kHazard is 1 exactly where some hazard is at or beyond its unsafe
// value (goodness 0); a lower threshold keeps a margin.
enum class GestaltLayer : int {
  kPatchPoints,        // points in the cell's patch
  kPlaneHeight,        // m, world height of the patch's plane at the cell centre
  kTilt,               // rad, the plane's slope angle
  kStep,               // m, the step relative to the plane (conservative, see above)
  kResidual,           // m, RMS residual of the plane fit over the patch
  kStepGoodness,       // [0, 1]
  kTiltGoodness,       // [0, 1]
  kRoughnessGoodness,  // [0, 1], from kResidual
  kGoodness,           // the least of the three
  kCertainty,          // min(1, kPatchPoints / full_certainty_points)
  kHazard,             // 1 - kGoodness
  kCount
};
inline constexpr int kNumGestaltLayers = static_cast<int>(GestaltLayer::kCount);

// Layer names as files and flags use them (e.g. "step_goodness", "hazard").
std::string_view LayerName(GestaltLayer layer);
std::optional<GestaltLayer> ParseGestaltLayer(std::string_view name);

// What one Update() did.
struct GestaltUpdateStats {
  int64_t cells_summarized = 0;  // cells whose moments were recomputed (those given points)
  int64_t cells_assessed = 0;    // cells whose patch was refitted and scored
};

class GestaltMap {
 public:
  explicit GestaltMap(const GestaltParams& params);

  const GestaltParams& params() const { return params_; }
  // The update window's half-width k in cells (see above) and the disc's cell count.
  int window_half_width() const { return window_; }
  int patch_cells() const { return static_cast<int>(disc_.size()); }

  // Adds one point to its cell's running sums. A point with a non-finite time, or a coordinate
  // that is not finite or beyond kMaxMapCoordinate (grid_index.h), is dropped and counted. O(1).
  void AddPoint(const Point& p);
  void AddPoints(std::span<const Point> points);

  // Reassesses every cell whose patch holds a cell that received points since the last update.
  GestaltUpdateStats Update();
  // Reassesses every cell, as if every cell with points had received some.
  GestaltUpdateStats RecomputeAll();

  // The cells the last Update (or RecomputeAll) assessed, per chunk: every cell whose layers
  // (kPatchPoints included) can have changed since the update before it.
  const std::vector<ChunkCells>& last_updated() const { return last_updated_; }

  // One layer's value at one cell, as of the last Update().
  double Value(GestaltLayer layer, CellIndex cell) const;
  // One layer over a box of cells, north-up.
  Raster Rasterize(GestaltLayer layer, const CellBox& box) const;
  // The smallest box holding every cell with at least one point (empty if none).
  CellBox DataBounds() const;
  // DataBounds grown by window_half_width(): every cell that can be known lies in it (a cell
  // without points is assessed from its neighbours').
  CellBox AssessedBounds() const;

  int64_t points_added() const { return points_added_; }
  int64_t points_dropped() const { return dropped_.total; }
  // Of those, the finite ones beyond kMaxMapCoordinate.
  int64_t points_out_of_range() const { return dropped_.out_of_range; }
  int64_t cells_with_points() const { return cells_with_points_; }
  size_t chunk_count() const { return grid_.size(); }
  // Bytes held by the map's chunks (not counting the hash table's own overhead).
  size_t MemoryBytes() const;

 private:
  // Layers stored per cell as float; the plane height is kept in double (world heights far
  // from 0 would lose centimetres in float).
  static constexpr int kNumStored = kNumGestaltLayers;

  // Running sums of one cell in cell-local coordinates: x, y relative to the cell centre, z
  // relative to z0, the cell's first point. z_min, z_max: of its points, relative to z0.
  struct CellSums {
    double n = 0, sx = 0, sy = 0, sz = 0;
    double sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0, szz = 0;
    double z0 = 0, z_min = 0, z_max = 0;
  };
  // What a patch reads of a cell, from its sums at an update: the mean (cell-local) and the
  // centred sums of products (n times the covariance). n = 0: no points.
  struct CellMoments {
    double n = 0;
    double mx = 0, my = 0, mz = 0;
    double cxx = 0, cxy = 0, cyy = 0, cxz = 0, cyz = 0, czz = 0;
    double z0 = 0, z_min = 0, z_max = 0;
  };
  struct ChunkData {
    std::array<CellSums, kChunkCells> sums{};
    std::array<CellMoments, kChunkCells> moments{};
    std::array<double, kChunkCells> height{};  // kPlaneHeight, NaN where unknown
    // [layer][offset] for every other layer; NaN where unknown (kPatchPoints 0).
    std::array<float, kNumStored * kChunkCells> layers{};
    ChunkMask has_points;
    ChunkMask dirty;        // received points since the last update
    ChunkMask assess_mark;  // to reassess (this update)
    bool queued_dirty = false;
    bool queued_assess = false;
  };
  using Grid = ChunkedGrid<ChunkData>;

  // Where a point goes: its chunk, its cell's offset and its cell-local x, y.
  struct Target {
    Grid::Chunk* chunk = nullptr;
    int offset = 0;
    double x = 0, y = 0;
  };
  // A cell of the patch being assessed: its moments and its frame's offset from the patch's
  // (centre offset dx, dy; dz = its z0 minus the patch's reference height).
  struct PatchCell {
    const CellMoments* m = nullptr;
    double dx = 0, dy = 0, dz = 0;
  };
  // The fit of one patch and its hazards.
  struct PatchFit {
    double n = 0;                  // points
    double mx = 0, my = 0, mz = 0;  // their mean, in the patch frame
    double z_ref = 0;              // the patch frame's reference height, world
    bool known = false;
    double a = 0, b = 0, h = 0;  // plane, in the patch frame (h: at the centre)
    double rms = 0, step = 0;
  };
  struct DiscOffset {
    int di = 0, dj = 0;
    int halo = 0;  // the index step to it in halo_
  };

  static float& Stored(ChunkData& d, GestaltLayer layer, int offset) {
    return d.layers[static_cast<size_t>(layer) * kChunkCells + offset];
  }
  static float Stored(const ChunkData& d, GestaltLayer layer, int offset) {
    return d.layers[static_cast<size_t>(layer) * kChunkCells + offset];
  }

  bool Locate(const Point& p, Target* target);
  void Accumulate(const Target& target, const Point& p);
  static void Summarize(ChunkData& d, int offset);
  // Marks the window around the chunk's dirty cells for assessment, creating missing chunks.
  void MarkWindow(const Grid::Chunk& chunk, std::vector<Grid::Chunk*>& queue);
  // Points halo_ at the moments of the chunk's cells and of the window's width of cells around
  // it (no_points_ where no chunk is): what the patches of the chunk's cells read, found once
  // for all of them instead of once per patch cell.
  void BuildHalo(const Grid::Chunk& chunk);
  // Collects the patch's cells with points into patch_; returns their count, mean and frame.
  PatchFit GatherPatch(int offset);
  // The plane, its hazards and whether the patch is known, from patch_ and the mean.
  void FitPatch(PatchFit* fit) const;
  // Assesses cell `offset` of the chunk of `d`, whose halo is built.
  void AssessCell(ChunkData& d, int offset);
  double ValueAt(GestaltLayer layer, const ChunkData& d, int offset) const;

  GestaltParams params_;
  int window_ = 0;
  std::vector<DiscOffset> disc_;  // the patch's cells, the centre first
  double min_det_ = 0;            // m^4
  double min_lambda_ = 0;         // m^2, min_spread^2
  Grid grid_;
  std::vector<Grid::Chunk*> dirty_chunks_;
  std::vector<std::pair<ChunkData*, int>> scratch_cells_;
  // Rows of kChunkSide + 2 window_ cells, the chunk's own from (window_, window_).
  std::vector<const CellMoments*> halo_;
  CellMoments no_points_;         // n = 0
  std::vector<PatchCell> patch_;  // the patch being assessed: its first patch_size_ cells
  size_t patch_size_ = 0;
  std::vector<ChunkCells> last_updated_;
  int64_t points_added_ = 0;
  DroppedPoints dropped_;
  int64_t cells_with_points_ = 0;
};

}  // namespace rover

#endif  // ROVER_CORE_GESTALT_H_
