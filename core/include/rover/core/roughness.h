// The roughness map of Loh, Elkaim and Curry, "Roughness Map for Autonomous Rovers": a plane
// fitted to each cell's points from running sums, turned into a roughness in [0, 1] per cell
// from surface-normal agreement, projected step height, slope, fit residual and coverage.
//
// Equation numbers (Eq. N) refer to the paper; section numbers (§N) to docs/algorithms.md,
// which gives every equation and the choices the paper leaves open (marked [resolved] here).
//
// Use:
//   rover::RoughnessMap map(params);   // throws std::invalid_argument on a bad parameter
//   map.AddPoints(points);             // O(1) per point; marks cells dirty
//   map.Update();                      // recomputes dirty cells and their neighbourhoods
//   rover::Raster r = map.Rasterize(rover::RoughnessLayer::kRoughness, map.DataBounds());
#ifndef ROVER_CORE_ROUGHNESS_H_
#define ROVER_CORE_ROUGHNESS_H_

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

// Parameters of docs/algorithms.md §1-6. Defaults are the paper's. Names follow the paper's symbols
// (hence K); angles are radians here (files and flags give degrees).
struct RoughnessParams {
  double cell_size = 0.2;          // m, side of a square cell (§1; the paper used 0.05-0.5)
  int K = 1;                       // cells, window half-width: side 2K+1 (Eq. 4-5, 16-21)
  double omega = 0.0008;           // m^2, coverage eigenvalue threshold (Eq. 9);
                                   //   0 <= omega < cell_size^2 / 12 [resolved]
  double roll_limit = 0.5235987755982988;   // rad (30 deg), vehicle roll limit (Eq. 10)
  double pitch_limit = 0.5235987755982988;  // rad (30 deg), vehicle pitch limit (Eq. 10)
  double eta = 4.0;                // slope cost exponent (Eq. 11), > 0
  double delta = 0.3;              // m, vehicle obstacle height (Eq. 15), > 0
  double alpha = 0.5;              // centre weight of neighbour smoothing (Eq. 20),
                                   //   in [1 / (2K+1)^2, 1]
  double psi = 2.0;                // smoothness exponent (Eq. 22), > 1
  double residual_scale = 2.6021;  // log10(0.05^-2): residuals <= 0.05^2 m^2 fit well (Eq. 6)
  double singular_tolerance = 1e-9;  // a cell has no plane when det of its (x, y) covariance
                                     //   is below this times (cell_size^2 / 12)^2 (§1)
  double forget_time_constant = 0.0;  // s; > 0 decays a cell's sums by exp(-dt / tau) as
                                      //   newer points arrive (§6); 0 = off

  // Throws std::invalid_argument naming the parameter, its value and the valid range.
  void Validate() const;
};

// Every per-cell quantity the map computes, so a user can see why a cell is rough.
// Unknown values are NaN (point_count is 0 for a cell without points).
enum class RoughnessLayer : int {
  kPointCount,        // points in the cell (decayed count when forgetting is on)
  kPlaneHeight,       // m, world height of the cell's plane at its centre (C + z0)
  kPlaneA,            // dz/dx of the plane (Eq. 1)
  kPlaneB,            // dz/dy of the plane (Eq. 1)
  kNormalX,           // unit normal (Eq. 3)
  kNormalY,
  kNormalZ,
  // m, highest minus lowest point of the cell (NaN without points). With forgetting on, of
  // the points since the cell last went without one for forget_time_constant ln 2 (the sums
  // then weigh the older ones less than half); a cell hit more often than that keeps its
  // range while its sums forget (a known limit; forgetting is off by default).
  kHeightRange,
  kResidual,          // m^2, mean squared vertical error of the plane fit (§2)
  kResidualQuality,   // residualCost of Eq. 7 (1 = well fit)
  kCoverage,          // 0 or 1 (Eq. 9)
  kSlope,             // slope ratio of Eq. 10 (1 = at the roll or pitch limit)
  kSlopeSmoothness,   // s_slope (Eq. 11)
  kBeta,              // confidence of the cell as a neighbour (Eq. 19)
  kGamma,             // confidence of the cell as a centre (Eq. 17)
  kNormalAgreement,   // Eq. 5: mean |N_c . N_nbr| over neighbours with a plane (diagnostic)
  // The hazard evidence the bench's roughness_hazard method reads, computed only by a map made
  // with `hazard_evidence` (NaN otherwise, and where the cell has no plane):
  // m, the largest |mu_proj - mu_nbr| of Eq. 12-15 over the window's neighbours with a plane:
  // the step Eq. 16's average dilutes (a grid-aligned ledge is one side of the window).
  kMaxStep,
  // The slope of the plane through the window's cell heights (the cell's and its neighbours'
  // with a plane, at their centres; (2K+1) cells across, rover scale rather than one cell's),
  // as a ratio to tan of the smaller of roll_limit and pitch_limit (1 = at the limit, any
  // heading). NaN when those heights do not fix a plane.
  kWindowSlope,
  kSCenter,           // s_center (Eq. 16)
  kSmoothness,        // s after neighbour smoothing (Eq. 20-21)
  kRoughness,         // r = 1 - s^psi (Eq. 22-23)
  kCount
};
inline constexpr int kNumRoughnessLayers = static_cast<int>(RoughnessLayer::kCount);

// Layer names as files and flags use them (e.g. "s_center", "roughness").
std::string_view LayerName(RoughnessLayer layer);
std::optional<RoughnessLayer> ParseRoughnessLayer(std::string_view name);

// What one Update() did.
struct RoughnessUpdateStats {
  int64_t cells_fitted = 0;    // cells whose plane was refitted (the dirty cells)
  int64_t cells_scored = 0;    // cells whose s_center was recomputed
  int64_t cells_smoothed = 0;  // cells whose s and r were recomputed
};

class RoughnessMap {
 public:
  // `hazard_evidence`: also compute kMaxStep and kWindowSlope (a few per cent more update
  // time; the other layers are the same either way).
  explicit RoughnessMap(const RoughnessParams& params, bool hazard_evidence = false);

  const RoughnessParams& params() const { return params_; }

  // Adds one point to its cell's running sums (§1). A point with a non-finite time, or a
  // coordinate that is not finite or beyond kMaxMapCoordinate (grid_index.h), is dropped and
  // counted. O(1).
  void AddPoint(const Point& p);
  void AddPoints(std::span<const Point> points);

  // Recomputes the cells that received points since the last update and their
  // K-neighbourhoods (§6). Cost is linear in the number of touched cells.
  RoughnessUpdateStats Update();
  // Recomputes every cell, as if every cell were dirty.
  RoughnessUpdateStats RecomputeAll();

  // The cells the last Update (or RecomputeAll) smoothed, per chunk: the only cells whose
  // layers can have changed since the update before it (a refitted cell is smoothed too).
  const std::vector<ChunkCells>& last_updated() const { return last_updated_; }

  // One layer's value at one cell (NaN, or 0 for kPointCount, where the cell has no data).
  // The value is as of the last Update().
  double Value(RoughnessLayer layer, CellIndex cell) const;
  // Several layers of one cell in one lookup: out[k] = Value(layers[k], cell).
  void Values(std::span<const RoughnessLayer> layers, CellIndex cell, std::span<double> out) const;
  // One layer over a box of cells, north-up.
  Raster Rasterize(RoughnessLayer layer, const CellBox& box) const;
  // The smallest box holding every cell with at least one point (empty if none).
  CellBox DataBounds() const;

  int64_t points_added() const { return points_added_; }
  int64_t points_dropped() const { return dropped_.total; }
  // Of those, the finite ones beyond kMaxMapCoordinate.
  int64_t points_out_of_range() const { return dropped_.out_of_range; }
  int64_t cells_with_points() const { return cells_with_points_; }
  size_t chunk_count() const { return grid_.size(); }
  // Bytes held by the map's chunks (not counting the hash table's own overhead).
  size_t MemoryBytes() const;

 private:
  // Layers derived on the fly from the plane (point count, height, A, B, normal) are not stored.
  static constexpr int kFirstStored = static_cast<int>(RoughnessLayer::kResidual);
  static constexpr int kNumStoredLayers = kNumRoughnessLayers - kFirstStored;

  // Running sums of one cell in cell-local coordinates (§1): x, y relative to the cell centre,
  // z relative to z0, the cell's first point [resolved: for numerical stability].
  struct CellSums {
    double n = 0, sx = 0, sy = 0, sz = 0;
    double sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0, szz = 0;
    double z0 = 0;
    double t_last = 0;  // time of the newest point (forgetting only)
    float z_lo = 0, z_hi = 0;  // m, lowest and highest point relative to z0 (kHeightRange)
  };
  // What the s_center of a neighbour reads of a cell, packed in one 32-byte record so that a
  // window visit touches one cache line per neighbour.
  struct NeighborTerms {
    double height = 0;             // m, world height of the plane at the cell centre (C + z0)
    float nx = 0, ny = 0, nz = 0;  // unit normal (Eq. 3); nz = 0 where the cell has no plane
    float beta = 0;                // Eq. 19
    float beta_slope = 0;          // beta * s_slope (Eq. 16's neighbour weight)
    float unused = 0;
  };
  // The chunk payload: sums for ingest, then per-cell results (structure of arrays).
  struct ChunkData {
    std::array<CellSums, kChunkCells> sums{};
    // Plane z = a x + b y + c in cell-local x, y.
    std::array<double, kChunkCells> a{}, b{};
    std::array<NeighborTerms, kChunkCells> terms{};
    // The layers from kResidual on, [layer - kResidual][offset]; NaN where unknown.
    std::array<float, kNumStoredLayers * kChunkCells> layers{};
    ChunkMask has_points;
    ChunkMask has_plane;
    ChunkMask dirty;         // received points since the last update
    ChunkMask score_mark;    // s_center to recompute (this update)
    ChunkMask smooth_mark;   // s, r to recompute (this update)
    bool queued_dirty = false;
    bool queued_score = false;
    bool queued_smooth = false;
  };
  using Grid = ChunkedGrid<ChunkData>;

  static float& Stored(ChunkData& d, RoughnessLayer layer, int offset) {
    return d.layers[StoredIndex(layer) * kChunkCells + offset];
  }
  static float Stored(const ChunkData& d, RoughnessLayer layer, int offset) {
    return d.layers[StoredIndex(layer) * kChunkCells + offset];
  }
  static size_t StoredIndex(RoughnessLayer layer) {
    return static_cast<size_t>(static_cast<int>(layer) - kFirstStored);
  }

  // Where a point goes: its chunk, its cell's offset and its cell-local x, y.
  struct Target {
    Grid::Chunk* chunk = nullptr;
    int offset = 0;
    double x = 0, y = 0;
  };
  // Finds (creating its chunk) the cell of a point InMapDomain; false (and counted) for a dropped one.
  bool Locate(const Point& p, Target* target);
  // Adds the point to the running sums of its cell (§1).
  void Accumulate(const Target& target, const Point& p);
  double ValueAt(RoughnessLayer layer, const ChunkData& d, int offset) const;
  void FitCell(ChunkData& d, int offset) const;                      // §2-3
  void ScoreCell(const Grid::Neighborhood& nb, int offset) const;    // §4-5
  void ScoreHazardEvidence(const Grid::Neighborhood& nb, int offset) const;  // kMaxStep, ...
  void SmoothCell(const Grid::Neighborhood& nb, int offset) const;   // §5

  RoughnessParams params_;
  bool hazard_evidence_ = false;
  double tan_roll_limit_ = 0, tan_pitch_limit_ = 0;
  double inv_tan_slope_limit_ = 0;  // 1 / tan(min(roll_limit, pitch_limit)) (kWindowSlope)
  double min_det_ = 0;            // m^4, det(cov) below which a cell has no plane
  double well_fit_residual_ = 0;  // m^2, residuals up to this have quality 1 (Eq. 6-7)
  double inv_delta_ = 0;          // 1 / delta (Eq. 15)
  Grid grid_;
  std::vector<Grid::Chunk*> dirty_chunks_;
  std::vector<std::pair<ChunkData*, int>> scratch_cells_;  // Update's dirty cells
  std::vector<ChunkCells> last_updated_;
  int64_t points_added_ = 0;
  DroppedPoints dropped_;
  int64_t cells_with_points_ = 0;
};

}  // namespace rover

#endif  // ROVER_CORE_ROUGHNESS_H_
