// What a map's point ingest needs besides its own sums: the domain test that drops and counts
// unusable points, and a block-wise loop that finds every point's cell before adding any.
#ifndef ROVER_CORE_POINT_INGEST_H_
#define ROVER_CORE_POINT_INGEST_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "rover/core/grid_index.h"
#include "rover/core/point.h"

namespace rover {

// Points a map did not take.
struct DroppedPoints {
  int64_t total = 0;         // non-finite or out of range
  int64_t out_of_range = 0;  // of those, the finite ones beyond kMaxMapCoordinate
};

// Whether a map takes `p` (InMapDomain); counts it in *dropped if not.
inline bool TakePoint(const Point& p, DroppedPoints* dropped) {
  if (InMapDomain(p.x, p.y, p.z, p.t)) return true;
  ++dropped->total;
  if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.t)) {
    ++dropped->out_of_range;
  }
  return false;
}

// Asks for the cache lines of [p, p + bytes), to be written soon.
inline void PrefetchForWrite(const void* p, size_t bytes) {
#if defined(__GNUC__) || defined(__clang__)
  const char* c = static_cast<const char*>(p);
  for (size_t k = 0; k < bytes; k += 64) __builtin_prefetch(c + k, 1);
  __builtin_prefetch(c + bytes - 1, 1);
#else
  (void)p;
  (void)bytes;
#endif
}

// Ingests `points` a block of 64 at a time: locate(point, &target) for each point of the block
// (false: the point is dropped; it should prefetch what accumulate will write), then
// accumulate(target, point) for the located ones in input order. A revolution's points land in
// cells far apart, so most cells are a cache miss: found ahead, the misses overlap instead of
// stalling one point at a time. Each point reaches accumulate in input order, as one by one,
// so the sums are the same bit for bit.
template <typename Target, typename Locate, typename Accumulate>
void IngestInBlocks(std::span<const Point> points, Locate&& locate, Accumulate&& accumulate) {
  constexpr size_t kBlock = 64;
  std::array<Target, kBlock> targets;
  std::array<uint32_t, kBlock> index;
  for (size_t begin = 0; begin < points.size(); begin += kBlock) {
    const size_t end = std::min(points.size(), begin + kBlock);
    size_t n = 0;
    for (size_t k = begin; k < end; ++k) {
      if (!locate(points[k], &targets[n])) continue;
      index[n++] = static_cast<uint32_t>(k - begin);
    }
    for (size_t m = 0; m < n; ++m) accumulate(targets[m], points[begin + index[m]]);
  }
}

}  // namespace rover

#endif  // ROVER_CORE_POINT_INGEST_H_
