// The PTA baseline: Probabilistic Terrain Analysis (Thrun et al., "Stanley", 2006) as the
// roughness paper compares against it (docs/algorithms.md §7). A cell is an obstacle when two
// points in it or its 3 x 3 neighbourhood differ in height by more than the obstacle height
// plus a margin that grows with the time between them (pose error grows with time).
#ifndef ROVER_CORE_PTA_H_
#define ROVER_CORE_PTA_H_

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "rover/core/chunked_grid.h"
#include "rover/core/grid_index.h"
#include "rover/core/point.h"
#include "rover/core/point_ingest.h"
#include "rover/core/raster.h"

namespace rover {

// Parameters of docs/algorithms.md §7. Names follow the section's symbols (hence M).
struct PtaParams {
  double cell_size = 0.2;     // m, side of a square cell (§1)
  double delta = 0.3;         // m, obstacle height (the paper's comparison)
  double alpha = 0.05;        // false-positive rate of the test: z_(1-alpha) in the margin
  double sigma0 = 0.02;       // m, height noise of one point: sigma(0)^2 = 2 sigma0^2
  double b = 0.004;           // m^2/s, growth of the pose-error variance with |dt|
  int M = 10;                 // scans kept per cell (the newest M that hit it), 1..64
  double scan_period = 0.1;   // s, length of one scan (revolution): points with
                              //   floor(t / scan_period) equal belong to one scan

  // Throws std::invalid_argument naming the parameter, its value and the valid range.
  void Validate() const;
};

// Standard normal quantile: z with Phi(z) = p, for 0 < p < 1 (|error| < 1e-12).
double NormalQuantile(double p);

// sigma(dt) = sqrt(2 sigma0^2 + b |dt|): the standard deviation of the height difference of two
// points taken |dt| apart (a first-order Markov pose-error model, §7).
double PtaSigma(const PtaParams& params, double dt);
// P(dz > delta) for dz ~ N(|observed_dz|, sigma(dt)): the obstacle probability of one pair;
// it exceeds 1 - alpha exactly when |observed_dz| > delta + z_(1-alpha) sigma(dt).
double PtaPairScore(const PtaParams& params, double observed_dz, double dt);

enum class PtaLayer : int {
  kScore,      // largest pair score (PtaPairScore) over the kept extremes of the 3 x 3 cells
  kObstacle,   // 1 obstacle (score > 1 - alpha), 0 drivable, NaN unknown (no points)
  kMinZ,       // m, lowest point kept for the cell
  kMaxZ,       // m, highest point kept for the cell
  kPointCount, // points received by the cell
};

struct PtaUpdateStats {
  int64_t cells_evaluated = 0;  // cells re-evaluated (score, or for UpdateObstacles obstacle)
  // Of those, the cells searched over every pair of their neighbourhood (the rest only paired
  // the records that changed with the others: see Update).
  int64_t cells_searched_fully = 0;
};

class PtaMap {
 public:
  explicit PtaMap(const PtaParams& params);

  const PtaParams& params() const { return params_; }
  // z_(1-alpha) of the test.
  double z_quantile() const { return z_; }

  // O(1) per point; points that are not InMapDomain (grid_index.h: non-finite, or a coordinate
  // beyond kMaxMapCoordinate) are dropped and counted.
  void AddPoint(const Point& p);
  void AddPoints(std::span<const Point> points);

  // Re-evaluates the cells whose 3 x 3 neighbourhood received points since the last update,
  // and the cells UpdateObstacles left pending. The result is the exact maximum over all
  // pairs, as a full search gives it, but a cell whose best pair is still kept only pairs the
  // records that changed (new scans, moved extremes) with the others: the other pairs were
  // all in the last search and none beat it.
  PtaUpdateStats Update();
  // Re-evaluates every cell with a full search (the reference Update is tested against).
  PtaUpdateStats RecomputeAll();
  // Brings only the kObstacle layer of the same cells up to date, exactly as Update would set
  // it (score > 1 - alpha). A cell whose neighbourhood's kept heights span at most delta has
  // every score at most 0.5 < 1 - alpha: it is drivable whatever its score, which is left
  // pending (kScore reads NaN) until the next Update computes it. Every other cell is
  // searched for pairs above 0.5 only: it gets its exact score if it has one, else it is
  // pending too. Most neighbourhoods span less than delta (0.3 m), so this costs a fraction
  // of Update: a navigator needs the obstacles every scan, the scores can wait until someone
  // reads them.
  PtaUpdateStats UpdateObstacles();

  // The cells the last Update, RecomputeAll or UpdateObstacles re-evaluated, per chunk: the
  // only cells whose kObstacle and kScore values (NaN for a pending cell) can have changed
  // since the update before it.
  const std::vector<ChunkCells>& last_updated() const { return last_updated_; }

  double Value(PtaLayer layer, CellIndex cell) const;
  Raster Rasterize(PtaLayer layer, const CellBox& box) const;
  CellBox DataBounds() const;

  int64_t points_added() const { return points_added_; }
  int64_t points_dropped() const { return dropped_.total; }
  // Of those, the finite ones beyond kMaxMapCoordinate.
  int64_t points_out_of_range() const { return dropped_.out_of_range; }
  size_t chunk_count() const { return grid_.size(); }
  size_t MemoryBytes() const;

 private:
  // One scan's extremes in one cell. z relative to the cell's z0, t relative to the map's t0
  // (floats keep a cell of M = 10 scans at about 200 bytes; both are small numbers).
  struct Extremes {
    int64_t scan = 0;
    float z_min = 0, z_max = 0;
    float t_min = 0, t_max = 0;
  };
  // A record of a cell (relative like Extremes), and the ones holding its extremes among the
  // kept scans: the lowest z, the highest z, the earliest t and the latest t.
  struct CellRecord {
    float z = 0, t = 0;
    int slot = 0;  // the slot holding it
  };
  enum Corner { kLowest, kHighest, kEarliest, kLatest };
  using Corners = std::array<CellRecord, 4>;
  struct ChunkData {
    std::vector<Extremes> slots;       // kChunkCells * M, the newest M scans per cell
    std::array<uint8_t, kChunkCells> used{};   // slots in use per cell (<= M)
    std::array<uint8_t, kChunkCells> newest{};  // index of the newest slot
    std::array<double, kChunkCells> z0{};
    std::array<float, kChunkCells> count{};
    std::array<float, kChunkCells> score{};  // NaN = unknown (or pending)
    std::array<Corners, kChunkCells> corners{};  // up to date at each Update (Summarize)
    // m, the lowest and highest z of the kept records (the corners' z, absolute), +inf and
    // -inf for a cell without points: the compact form UpdateObstacles' height test reads.
    std::array<std::array<double, 2>, kChunkCells> z_range{};
    // Bit k: slot k was written (a new scan, or a new extreme of a kept one) since the last
    // Update; its records are new and the records it held before are gone.
    std::array<uint64_t, kChunkCells> changed{};
    // The largest standardized pair argument s (PairSearch) of the cell's neighbourhood at its
    // last evaluation, and the two records of the pair that gave it (RecordId, high and low
    // 16 bits), valid where best_valid is set.
    std::array<double, kChunkCells> best{};
    std::array<uint32_t, kChunkCells> witness{};
    ChunkMask best_valid;
    ChunkMask evaluated;  // kObstacle known (the cell was evaluated since it got points)
    ChunkMask obstacle;   // kObstacle = 1
    ChunkMask pending;    // kScore left for the next Update (UpdateObstacles)
    ChunkMask has_points;
    ChunkMask dirty;
    ChunkMask eval_mark;
    bool queued_dirty = false;
    bool queued_eval = false;
    bool queued_pending = false;
  };
  using Grid = ChunkedGrid<ChunkData>;

  // Where a point goes: its chunk, its cell's offset and its scan.
  struct Target {
    Grid::Chunk* chunk = nullptr;
    int offset = 0;
    int64_t scan = 0;
  };
  // Finds (creating its chunk) the cell of a point InMapDomain; false (and counted) for a dropped one.
  bool Locate(const Point& p, Target* target);
  // Adds the point to its cell's newest scans (§7).
  void Accumulate(const Target& target, const Point& p);
  // Brings d.corners[offset] and d.z_range[offset] up to date with the cell's kept scans.
  void Summarize(ChunkData& d, int offset) const;
  double ValueAt(PtaLayer layer, const ChunkData& d, int offset) const;
  // What an evaluation brings up to date.
  enum class Goal { kScore, kObstacle };
  // Brings the obstacle (and for kScore the score, best and witness) of the centre chunk's
  // cell `offset` up to date; returns whether it searched every pair (else only the pairs
  // with a changed record, or bounds decided).
  bool EvaluateCell(const Grid::Neighborhood& nb, int offset, Goal goal);
  PtaUpdateStats UpdateCells(Goal goal);

  PtaParams params_;
  double z_ = 0;        // z_(1-alpha)
  double t0_ = 0;       // time origin of stored times: the first point's t
  bool have_t0_ = false;
  Grid grid_;
  std::vector<Grid::Chunk*> dirty_chunks_;
  std::vector<Grid::Chunk*> pending_chunks_;
  std::vector<ChunkCells> last_updated_;
  int64_t points_added_ = 0;
  DroppedPoints dropped_;
};

}  // namespace rover

#endif  // ROVER_CORE_PTA_H_
