// Sparse storage of an unbounded grid: a hash of fixed-size chunks, allocated only where points
// fall, plus the bit masks the maps use to find the cells an update must touch.
//
// A map supplies its per-chunk payload `Data` (structure-of-arrays over kChunkCells cells, in
// LocalOffset order). Chunk addresses are stable for the life of the grid, so a map may keep
// pointers to them between calls.
#ifndef ROVER_CORE_CHUNKED_GRID_H_
#define ROVER_CORE_CHUNKED_GRID_H_

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/raster.h"

namespace rover {

// One bit per cell of a chunk: row r (local j) holds local i in bits 0..15.
struct ChunkMask {
  std::array<uint16_t, kChunkSide> rows{};

  bool Test(int offset) const {
    return (rows[offset >> kChunkShift] >> (offset & (kChunkSide - 1))) & 1u;
  }
  void Set(int offset) {
    rows[offset >> kChunkShift] |= static_cast<uint16_t>(1u << (offset & (kChunkSide - 1)));
  }
  void Reset(int offset) {
    rows[offset >> kChunkShift] &=
        static_cast<uint16_t>(~(1u << (offset & (kChunkSide - 1))));
  }
  bool Any() const {
    return std::any_of(rows.begin(), rows.end(), [](uint16_t r) { return r != 0; });
  }
  void Clear() { rows.fill(0); }
  int Count() const {
    int n = 0;
    for (uint16_t r : rows) n += std::popcount(r);
    return n;
  }
  // Calls f(offset) for every set bit, in increasing offset order.
  template <typename F>
  void ForEach(F&& f) const {
    for (int r = 0; r < kChunkSide; ++r) {
      uint32_t bits = rows[r];
      while (bits != 0) {
        const int c = std::countr_zero(bits);
        f(r * static_cast<int>(kChunkSide) + c);
        bits &= bits - 1;
      }
    }
  }
};

// A set of cells of one chunk (ci, cj): cells [ci * kChunkSide, (ci + 1) * kChunkSide) x
// [cj * kChunkSide, (cj + 1) * kChunkSide), bit LocalOffset(i - ci * kChunkSide, ...) of
// `cells`. How the maps report the cells an update changed.
struct ChunkCells {
  int64_t ci = 0, cj = 0;
  ChunkMask cells;
  template <typename F>
  void ForEachCell(F&& f) const {  // f(CellIndex)
    cells.ForEach([&](int o) {
      f(CellIndex{ci * kChunkSide + (o & (kChunkSide - 1)), cj * kChunkSide + (o >> kChunkShift)});
    });
  }
};

template <typename Data>
class ChunkedGrid {
 public:
  struct Chunk {
    int64_t ci = 0;  // chunk coordinates: cells [ci * kChunkSide, (ci + 1) * kChunkSide)
    int64_t cj = 0;
    Data data;
    CellIndex CellAt(int offset) const {
      return {ci * kChunkSide + (offset & (kChunkSide - 1)),
              cj * kChunkSide + (offset >> kChunkShift)};
    }
  };

  // The 3 x 3 chunks around a centre chunk; null where no chunk exists. at(dx, dy) with
  // dx, dy in {-1, 0, 1}.
  struct Neighborhood {
    std::array<Chunk*, 9> chunks{};
    Chunk* at(int dx, int dy) const { return chunks[(dy + 1) * 3 + (dx + 1)]; }
    // The chunk and offset of the cell at local (li, lj) of the centre chunk, where li and lj
    // may lie up to kChunkSide outside [0, kChunkSide). Returns {nullptr, 0} for no chunk.
    std::pair<Chunk*, int> Resolve(int li, int lj) const {
      const int side = static_cast<int>(kChunkSide);
      const int dx = li < 0 ? -1 : (li >= side ? 1 : 0);
      const int dy = lj < 0 ? -1 : (lj >= side ? 1 : 0);
      return {at(dx, dy), LocalOffset(li - dx * side, lj - dy * side)};
    }
    // Calls f(neighbour_data, neighbour_offset, di, dj) for every cell (di, dj) != (0, 0) of
    // the (2k+1)^2 window around `offset` of the centre chunk that lies in an existing chunk.
    // Windows inside the centre chunk (most of them) index it directly.
    template <typename F>
    void ForEachInWindow(int offset, int k, F&& f) const {
      const int side = static_cast<int>(kChunkSide);
      const int li = offset & (side - 1), lj = offset >> kChunkShift;
      if (li >= k && li < side - k && lj >= k && lj < side - k) {
        const Data& d = at(0, 0)->data;
        for (int dj = -k; dj <= k; ++dj) {
          for (int di = -k; di <= k; ++di) {
            if (di != 0 || dj != 0) f(d, offset + dj * side + di, di, dj);
          }
        }
        return;
      }
      for (int dj = -k; dj <= k; ++dj) {
        for (int di = -k; di <= k; ++di) {
          if (di == 0 && dj == 0) continue;
          auto [chunk, o] = Resolve(li + di, lj + dj);
          if (chunk != nullptr) f(chunk->data, o, di, dj);
        }
      }
    }
  };

  explicit ChunkedGrid(Data prototype = Data()) : prototype_(std::move(prototype)) {}

  // Not copyable (chunk pointers are handed out); movable.
  ChunkedGrid(const ChunkedGrid&) = delete;
  ChunkedGrid& operator=(const ChunkedGrid&) = delete;
  ChunkedGrid(ChunkedGrid&&) noexcept = default;
  ChunkedGrid& operator=(ChunkedGrid&&) noexcept = default;

  Chunk* Find(int64_t ci, int64_t cj) const {
    if (last_ != nullptr && last_->ci == ci && last_->cj == cj) return last_;
    auto it = chunks_.find(ChunkKey(ci, cj));
    if (it == chunks_.end()) return nullptr;
    last_ = it->second.get();
    return last_;
  }

  // The chunk at (ci, cj), created from the prototype if it does not exist. O(1); a repeated
  // request for the same chunk (consecutive points of a scan line) skips the hash.
  Chunk& FindOrCreate(int64_t ci, int64_t cj) {
    if (last_ != nullptr && last_->ci == ci && last_->cj == cj) return *last_;
    auto [it, inserted] = chunks_.try_emplace(ChunkKey(ci, cj));
    if (inserted) {
      it->second = std::make_unique<Chunk>(Chunk{ci, cj, prototype_});
      order_.push_back(it->second.get());
    }
    last_ = it->second.get();
    return *last_;
  }

  Neighborhood NeighborhoodOf(const Chunk& c) const {
    Neighborhood n;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        n.chunks[(dy + 1) * 3 + (dx + 1)] =
            (dx == 0 && dy == 0) ? const_cast<Chunk*>(&c) : Find(c.ci + dx, c.cj + dy);
      }
    }
    return n;
  }

  // ORs the k-dilation of `src` (a mask of `chunk`) into the `mark` masks of the chunks of its
  // neighbourhood and appends each chunk that received a bit, and was not `queued` yet, to
  // `queue`. This is how an update finds the cells whose neighbourhood changed.
  void Spread(const Chunk& chunk, const ChunkMask& src, int k, ChunkMask Data::*mark,
              bool Data::*queued, std::vector<Chunk*>& queue) const;

  // Sets the `mark` bit of cell `offset` and appends the chunk to `queue` the first time
  // (`queued` records that): how ingest records the cells an update must refit.
  static void MarkCell(Chunk& chunk, int offset, ChunkMask Data::*mark, bool Data::*queued,
                       std::vector<Chunk*>& queue) {
    (chunk.data.*mark).Set(offset);
    if (!(chunk.data.*queued)) {
      chunk.data.*queued = true;
      queue.push_back(&chunk);
    }
  }

  // Clears `mark` of `chunk` and unqueues it: the end of its part in one update stage.
  static void Release(Chunk& chunk, ChunkMask Data::*mark, bool Data::*queued) {
    (chunk.data.*mark).Clear();
    chunk.data.*queued = false;
  }

  // Appends the `mark` cells of each chunk of `queue` to *cells, then releases the chunk: the
  // end of an update's last stage, handing over the cells it recomputed (last_updated()).
  static void HandOver(const std::vector<Chunk*>& queue, ChunkMask Data::*mark,
                       bool Data::*queued, std::vector<ChunkCells>* cells) {
    for (Chunk* c : queue) {
      cells->push_back({c->ci, c->cj, c->data.*mark});
      Release(*c, mark, queued);
    }
  }

  // Calls f(neighborhood, offset) for every cell set in `mark` of each chunk of `queue`, and
  // returns how many there were: one stage of an update over the cells it marked.
  template <typename F>
  int64_t VisitMarked(const std::vector<Chunk*>& queue, ChunkMask Data::*mark, F&& f) const {
    int64_t n = 0;
    for (Chunk* c : queue) {
      const Neighborhood nb = NeighborhoodOf(*c);
      (c->data.*mark).ForEach([&](int o) { f(nb, o); });
      n += (c->data.*mark).Count();
    }
    return n;
  }

  // Calls f(data, offset) for every cell set in `mark` of each chunk of `queue`, in the order
  // VisitMarked visits them, and prefetch(data, offset) for each kAhead cells before its f,
  // across chunks; returns how many cells there were. For a pass over cells whose data was
  // written long before (out of the cache) at addresses far apart: the misses overlap.
  // `cells` is scratch space, kept by the caller to spare the allocation.
  template <typename Prefetch, typename F>
  static int64_t ForEachMarkedPrefetched(const std::vector<Chunk*>& queue, ChunkMask Data::*mark,
                                         Prefetch&& prefetch, F&& f,
                                         std::vector<std::pair<Data*, int>>* cells) {
    constexpr size_t kAhead = 16;
    std::vector<std::pair<Data*, int>>& list = *cells;
    list.clear();
    for (Chunk* c : queue) (c->data.*mark).ForEach([&](int o) { list.push_back({&c->data, o}); });
    const size_t n = list.size();
    for (size_t k = 0; k < std::min(n, kAhead); ++k) prefetch(*list[k].first, list[k].second);
    for (size_t k = 0; k < n; ++k) {
      if (k + kAhead < n) prefetch(*list[k + kAhead].first, list[k + kAhead].second);
      f(*list[k].first, list[k].second);
    }
    return static_cast<int64_t>(n);
  }

  // Copies `from` into `mark` in every chunk and queues every chunk: a full recompute.
  void MarkAll(ChunkMask Data::*from, ChunkMask Data::*mark, bool Data::*queued,
               std::vector<Chunk*>& queue) const {
    for (Chunk* c : order_) {
      c->data.*mark = c->data.*from;
      if (!(c->data.*queued)) {
        c->data.*queued = true;
        queue.push_back(c);
      }
    }
  }

  // The smallest box holding every cell whose bit is set in the chunks' `mask` (empty if none).
  CellBox MaskBounds(ChunkMask Data::*mask) const {
    CellBox b{INT64_MAX, INT64_MAX, INT64_MIN, INT64_MIN};
    bool any = false;
    for (const Chunk* c : order_) {
      const ChunkMask& m = c->data.*mask;
      for (int r = 0; r < kChunkSide; ++r) {
        const uint32_t bits = m.rows[r];
        if (bits == 0) continue;
        any = true;
        const int64_t j = c->cj * kChunkSide + r;
        b.i_min = std::min(b.i_min, c->ci * kChunkSide + std::countr_zero(bits));
        b.i_max = std::max(b.i_max, c->ci * kChunkSide + 32 - std::countl_zero(bits));
        b.j_min = std::min(b.j_min, j);
        b.j_max = std::max(b.j_max, j + 1);
      }
    }
    return any ? b : CellBox{};
  }

  // Sets raster->at(cell) = value(chunk, offset) for every cell of raster->box that lies in a
  // chunk; other cells keep their value.
  template <typename F>
  void FillRaster(Raster* raster, F&& value) const {
    const CellBox& box = raster->box;
    for (const Chunk* c : order_) {
      const int64_t i0 = std::max(box.i_min, c->ci * kChunkSide);
      const int64_t i1 = std::min(box.i_max, (c->ci + 1) * kChunkSide);
      const int64_t j0 = std::max(box.j_min, c->cj * kChunkSide);
      const int64_t j1 = std::min(box.j_max, (c->cj + 1) * kChunkSide);
      for (int64_t j = j0; j < j1; ++j) {
        for (int64_t i = i0; i < i1; ++i) {
          raster->at({i, j}) = value(*c, LocalOffset(LocalOf(i), LocalOf(j)));
        }
      }
    }
  }

  // Chunks in creation order (deterministic for a given input order).
  const std::vector<Chunk*>& chunks() const { return order_; }
  size_t size() const { return order_.size(); }

  // The box of cells covered by all chunks (empty if none).
  CellBox ChunkBounds() const {
    if (order_.empty()) return {};
    CellBox b{INT64_MAX, INT64_MAX, INT64_MIN, INT64_MIN};
    for (const Chunk* c : order_) {
      b.i_min = std::min(b.i_min, c->ci * kChunkSide);
      b.j_min = std::min(b.j_min, c->cj * kChunkSide);
      b.i_max = std::max(b.i_max, (c->ci + 1) * kChunkSide);
      b.j_max = std::max(b.j_max, (c->cj + 1) * kChunkSide);
    }
    return b;
  }

  void Clear() {
    chunks_.clear();
    order_.clear();
    last_ = nullptr;
  }

 private:
  Data prototype_;
  std::unordered_map<uint64_t, std::unique_ptr<Chunk>> chunks_;
  std::vector<Chunk*> order_;
  mutable Chunk* last_ = nullptr;
};

// Dilates `src` (a mask of the centre chunk of `targets`) by a square of half-width k cells
// (0 <= k <= kChunkSide) and ORs the result into the masks of the 3 x 3 neighbourhood;
// targets[(dy + 1) * 3 + (dx + 1)] may be null (no chunk there: those bits are dropped).
// Returns a bit set of which of the nine targets received any bit.
uint32_t DilateMask(const ChunkMask& src, int k, const std::array<ChunkMask*, 9>& targets);

template <typename Data>
void ChunkedGrid<Data>::Spread(const Chunk& chunk, const ChunkMask& src, int k,
                               ChunkMask Data::*mark, bool Data::*queued,
                               std::vector<Chunk*>& queue) const {
  const Neighborhood nb = NeighborhoodOf(chunk);
  std::array<ChunkMask*, 9> targets{};
  for (int s = 0; s < 9; ++s) {
    if (nb.chunks[s] != nullptr) targets[s] = &(nb.chunks[s]->data.*mark);
  }
  const uint32_t touched = DilateMask(src, k, targets);
  for (int s = 0; s < 9; ++s) {
    Chunk* c = nb.chunks[s];
    if ((touched >> s & 1u) && !(c->data.*queued)) {
      c->data.*queued = true;
      queue.push_back(c);
    }
  }
}

}  // namespace rover

#endif  // ROVER_CORE_CHUNKED_GRID_H_
