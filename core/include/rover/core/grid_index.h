// Index and position math of the world grid: small free functions, one convention.
//
// Convention (half-open, signed): cell (i, j) of a grid with side `cell_size` covers
//   x in [i * cell_size, (i + 1) * cell_size),  y in [j * cell_size, (j + 1) * cell_size).
// i grows with x (east), j with y (north); both are signed, so the grid is unbounded.
// Cells are grouped in square chunks of kChunkSide x kChunkSide cells; chunk (ci, cj) holds
// cells i in [ci * kChunkSide, (ci + 1) * kChunkSide), likewise j.
#ifndef ROVER_CORE_GRID_INDEX_H_
#define ROVER_CORE_GRID_INDEX_H_

#include <cmath>
#include <cstdint>

namespace rover {

struct CellIndex {
  int64_t i = 0;  // x index
  int64_t j = 0;  // y index
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

// A rectangle of cells [i_min, i_max) x [j_min, j_max); empty when either side is <= 0.
struct CellBox {
  int64_t i_min = 0;
  int64_t j_min = 0;
  int64_t i_max = 0;
  int64_t j_max = 0;
  int64_t cols() const { return i_max - i_min; }
  int64_t rows() const { return j_max - j_min; }
  bool empty() const { return cols() <= 0 || rows() <= 0; }
  bool Contains(CellIndex c) const {
    return c.i >= i_min && c.i < i_max && c.j >= j_min && c.j < j_max;
  }
  friend bool operator==(const CellBox&, const CellBox&) = default;
};

inline constexpr int kChunkShift = 4;
inline constexpr int64_t kChunkSide = int64_t{1} << kChunkShift;  // cells per chunk side
inline constexpr int kChunkCells = static_cast<int>(kChunkSide * kChunkSide);

// The index of the cell containing coordinate `v` along one axis (the half-open convention
// above holds exactly against the boundaries k * cell_size as computed in double).
// Division rounds once, so floor(v / cell_size) can land one cell off when v sits within an
// ulp of a boundary; the correction makes the convention hold against the boundaries
// k * cell_size exactly as they are computed elsewhere (CellCenter, rasters).
inline int64_t AxisIndex(double v, double cell_size) {
  auto k = static_cast<int64_t>(std::floor(v / cell_size));
  if (static_cast<double>(k) * cell_size > v) {
    --k;
  } else if (static_cast<double>(k + 1) * cell_size <= v) {
    ++k;
  }
  return k;
}

// The cell containing world point (x, y).
inline CellIndex CellOf(double x, double y, double cell_size) {
  return {AxisIndex(x, cell_size), AxisIndex(y, cell_size)};
}

// World coordinate of the centre of cell k along one axis.
inline double CellCenter(int64_t k, double cell_size) {
  return (static_cast<double>(k) + 0.5) * cell_size;
}

// Chunk coordinate of cell k and k's offset inside its chunk (floor division by kChunkSide;
// arithmetic shift is floor division for negative k too).
inline int64_t ChunkOf(int64_t k) { return k >> kChunkShift; }
inline int LocalOf(int64_t k) { return static_cast<int>(k & (kChunkSide - 1)); }

// Row-major offset of a cell inside its chunk: local j selects the row.
inline int LocalOffset(int local_i, int local_j) {
  return local_j * static_cast<int>(kChunkSide) + local_i;
}

// The largest |x|, |y| or |z| (m) of a point a map takes; beyond it (or not finite) a point is
// dropped and counted. FLT_MAX is a common "no return" marker of sensor drivers, and one shifted
// byte in a binary cloud makes coordinates of 1e30 m: those must not reach the cell index math.
// 3e7 m is beyond any planetary surface coordinate (Earth's half circumference is 2e7 m), and
// at the smallest cell size the maps take (1 mm) its chunk index, 3e7 / 1e-3 / 16 = 1.9e9,
// still fits the signed 32 bits of ChunkKey.
inline constexpr double kMaxMapCoordinate = 3e7;

// Whether a map takes a point at (x, y, z) stamped t: all finite, |x|, |y|, |z| within
// kMaxMapCoordinate. (The comparisons are false for NaN.)
inline bool InMapDomain(double x, double y, double z, double t) {
  return std::abs(x) <= kMaxMapCoordinate && std::abs(y) <= kMaxMapCoordinate &&
         std::abs(z) <= kMaxMapCoordinate && std::isfinite(t);
}

// A 64-bit key of a chunk, for hashing: the two signed 32-bit chunk coordinates.
inline uint64_t ChunkKey(int64_t ci, int64_t cj) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(ci)) << 32) |
         static_cast<uint32_t>(cj);
}

}  // namespace rover

#endif  // ROVER_CORE_GRID_INDEX_H_
