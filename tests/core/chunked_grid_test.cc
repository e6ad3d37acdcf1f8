#include "rover/core/chunked_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "rover/core/grid_index.h"

namespace rover {
namespace {

TEST(GridIndexTest, CellsAreHalfOpenAndSigned) {
  for (double cs : {0.2, 0.05, 0.3, 1.0 / 3.0}) {
    for (int64_t k = -2000; k <= 2000; ++k) {
      const double edge = static_cast<double>(k) * cs;
      ASSERT_EQ(AxisIndex(edge, cs), k) << cs << " " << k;
      ASSERT_EQ(AxisIndex(std::nextafter(edge, -1e300), cs), k - 1) << cs << " " << k;
      ASSERT_EQ(AxisIndex(CellCenter(k, cs), cs), k);
    }
  }
  EXPECT_EQ(CellOf(-0.01, 0.39, 0.2), (CellIndex{-1, 1}));
}

TEST(GridIndexTest, ChunksFloorDivideNegativeIndices) {
  EXPECT_EQ(ChunkOf(0), 0);
  EXPECT_EQ(ChunkOf(15), 0);
  EXPECT_EQ(ChunkOf(16), 1);
  EXPECT_EQ(ChunkOf(-1), -1);
  EXPECT_EQ(ChunkOf(-16), -1);
  EXPECT_EQ(ChunkOf(-17), -2);
  EXPECT_EQ(LocalOf(-1), 15);
  EXPECT_EQ(LocalOf(-16), 0);
  for (int64_t k = -100; k < 100; ++k) ASSERT_EQ(ChunkOf(k) * kChunkSide + LocalOf(k), k);
  EXPECT_NE(ChunkKey(-1, 0), ChunkKey(0, -1));
  EXPECT_NE(ChunkKey(1, 0), ChunkKey(0, 1));
}

TEST(ChunkedGridTest, DilationMatchesBruteForceAcrossChunks) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    const int k = trial % 6;
    ChunkMask src;
    std::set<std::pair<int, int>> set_cells;
    for (int n = 0; n < 1 + trial % 12; ++n) {
      const int o = static_cast<int>(rng() % kChunkCells);
      src.Set(o);
      set_cells.insert({o % 16, o / 16});
    }
    std::array<ChunkMask, 9> out{};
    std::array<ChunkMask*, 9> targets{};
    for (int s = 0; s < 9; ++s) targets[s] = (s == 2 && trial % 2) ? nullptr : &out[s];
    const uint32_t touched = DilateMask(src, k, targets);
    // Brute force in a 48 x 48 frame whose centre chunk starts at (16, 16).
    std::set<std::pair<int, int>> expected;
    for (auto [i, j] : set_cells) {
      for (int dj = -k; dj <= k; ++dj) {
        for (int di = -k; di <= k; ++di) expected.insert({i + di + 16, j + dj + 16});
      }
    }
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 48; ++x) {
        const int slot = (y / 16) * 3 + (x / 16);
        const bool want = expected.count({x, y}) > 0 && targets[slot] != nullptr;
        ASSERT_EQ(out[slot].Test(LocalOffset(x % 16, y % 16)), want) << x << "," << y;
        if (want) {
          ASSERT_TRUE(touched >> slot & 1u);
        }
      }
    }
  }
}

TEST(ChunkedGridTest, FindsCreatesAndBounds) {
  struct Data {
    int value = 7;
    ChunkMask mask;
  };
  ChunkedGrid<Data> grid;
  EXPECT_EQ(grid.Find(0, 0), nullptr);
  auto& a = grid.FindOrCreate(-3, 2);
  EXPECT_EQ(a.data.value, 7);
  a.data.mask.Set(LocalOffset(4, 9));
  auto& b = grid.FindOrCreate(1, -1);
  b.data.mask.Set(LocalOffset(15, 0));
  EXPECT_EQ(&grid.FindOrCreate(-3, 2), &a);
  EXPECT_EQ(grid.Find(1, -1), &b);
  EXPECT_EQ(grid.size(), 2u);
  const CellBox box = grid.MaskBounds(&Data::mask);
  EXPECT_EQ(box, (CellBox{-3 * 16 + 4, -16, 2 * 16, 2 * 16 + 10}));
  EXPECT_EQ(a.CellAt(LocalOffset(4, 9)), (CellIndex{-44, 41}));
  const auto nb = grid.NeighborhoodOf(a);
  EXPECT_EQ(nb.at(0, 0), &a);
  EXPECT_EQ(nb.at(1, 1), nullptr);
  EXPECT_EQ(nb.Resolve(-1, 3).first, nullptr);
  EXPECT_EQ(nb.Resolve(5, 3), std::make_pair(&a, LocalOffset(5, 3)));
}

// ForEachMarkedPrefetched visits the cells VisitMarked visits, in the same order, and asks
// for every cell's data before visiting it, never more than 16 cells before.
TEST(ChunkedGridTest, PrefetchedVisitsAreTheMarkedCellsInOrderEachPrefetchedFirst) {
  struct Data {
    ChunkMask mark;
  };
  using Grid = ChunkedGrid<Data>;
  Grid grid;
  std::vector<Grid::Chunk*> queue;
  std::mt19937 rng(3);
  for (int c = 0; c < 7; ++c) {
    Grid::Chunk& chunk = grid.FindOrCreate(c % 3 - 1, c / 3);
    const int cells = c == 4 ? 0 : 1 + static_cast<int>(rng() % 40);  // one chunk unmarked
    for (int k = 0; k < cells; ++k) chunk.data.mark.Set(static_cast<int>(rng() % kChunkCells));
    queue.push_back(&chunk);
  }
  std::vector<std::pair<const Data*, int>> expected;
  grid.VisitMarked(queue, &Data::mark, [&](const Grid::Neighborhood& nb, int o) {
    expected.push_back({&nb.at(0, 0)->data, o});
  });
  ASSERT_GT(expected.size(), 40u);
  std::vector<std::pair<const Data*, int>> prefetched, visited;
  std::vector<std::pair<Data*, int>> scratch;
  const int64_t n = Grid::ForEachMarkedPrefetched(
      queue, &Data::mark, [&](const Data& d, int o) { prefetched.push_back({&d, o}); },
      [&](Data& d, int o) {
        visited.push_back({&d, o});
        // This cell was asked for, and no more than 16 cells past it.
        ASSERT_GE(prefetched.size(), visited.size());
        EXPECT_EQ(prefetched[visited.size() - 1], visited.back());
        EXPECT_LE(prefetched.size(), visited.size() + 16);
      },
      &scratch);
  EXPECT_EQ(n, static_cast<int64_t>(expected.size()));
  EXPECT_EQ(visited, expected);
  EXPECT_EQ(prefetched, expected);
}

}  // namespace
}  // namespace rover
