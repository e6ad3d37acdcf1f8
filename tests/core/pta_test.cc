#include "rover/core/pta.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <limits>
#include <random>
#include <vector>

#include "rover/testing/analytic_terrain.h"

namespace rover {
namespace {

using ::rover::testing::Box;
using ::rover::testing::Bumps;
using ::rover::testing::Plane;
using ::rover::testing::RastersNear;
using ::rover::testing::IngestInBlocksAndSingly;
using ::rover::testing::SampleGrid;
using ::rover::testing::WithHugeCoordinates;
using ::rover::testing::ScanBatches;
using ::testing::HasSubstr;

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

TEST(PtaMathTest, NormalQuantileMatchesKnownValues) {
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.95), 1.6448536269514722, 1e-10);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-10);
  EXPECT_NEAR(NormalQuantile(0.01), -2.3263478740408408, 1e-10);
}

TEST(PtaMathTest, PairScoreIsTheGaussianExceedanceProbability) {
  const PtaParams p;
  for (double dz : {0.0, 0.1, 0.3, 0.35, 0.5, -0.4}) {
    for (double dt : {0.0, 0.05, 1.0, 20.0}) {
      const double sigma = std::sqrt(2 * 0.02 * 0.02 + 0.004 * dt);
      const double d = std::abs(dz);
      EXPECT_NEAR(PtaPairScore(p, dz, dt), Phi((d - 0.3) / sigma), 1e-12);
    }
  }
}

TEST(PtaMathTest, ObstacleLabelIsTheThresholdTest) {
  // score > 1 - alpha  <=>  |dz| > delta + z_(1-alpha) sigma(dt), at any dt.
  const PtaParams p;
  const double z = NormalQuantile(0.95);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> udz(0.0, 1.0), udt(0.0, 30.0);
  for (int k = 0; k < 20000; ++k) {
    const double dz = udz(rng), dt = udt(rng);
    const double threshold = 0.3 + z * PtaSigma(p, dt);
    if (std::abs(dz - threshold) < 1e-9) continue;
    EXPECT_EQ(PtaPairScore(p, dz, dt) > 0.95, dz > threshold) << dz << " " << dt;
  }
}

Point At(double x, double y, double z, double t) { return {x, y, z, t}; }

TEST(PtaMapTest, ThresholdGrowsWithTheTimeBetweenTwoPoints) {
  const PtaParams p;
  const double z = NormalQuantile(0.95);
  const double margin0 = 0.3 + z * PtaSigma(p, 0.0);  // 0.3465 m
  const double dz = margin0 + 0.01;
  for (double dt : {0.0, 0.01, 10.0}) {
    PtaMap map(p);
    map.AddPoint(At(0.05, 0.05, 0.0, 100.0));
    map.AddPoint(At(0.15, 0.12, dz, 100.0 + dt));
    map.Update();
    const bool expect_obstacle = dz > 0.3 + z * PtaSigma(p, dt);
    EXPECT_EQ(map.Value(PtaLayer::kObstacle, {0, 0}), expect_obstacle ? 1.0f : 0.0f) << dt;
    EXPECT_NEAR(map.Value(PtaLayer::kScore, {0, 0}), PtaPairScore(p, dz, dt), 1e-6);
  }
  // The same pair 10 s apart is explained by pose drift: sigma(10 s) = 0.2 m.
  EXPECT_GT(0.3 + z * PtaSigma(p, 10.0), dz);
}

TEST(PtaMapTest, NeighbourhoodIsTheImmediateThreeByThree) {
  PtaMap map({});
  // Flat ground over cells 0..9 x 0..9, one post 0.5 m tall in cell (5, 5).
  map.AddPoints(SampleGrid(Plane(0, 0, 0), 0.0, 0.0, 40, 40, 0.05));
  map.AddPoint(At(1.1, 1.1, 0.5, 0.0));
  map.Update();
  for (int64_t j = 0; j < 10; ++j) {
    for (int64_t i = 0; i < 10; ++i) {
      const bool near = std::abs(i - 5) <= 1 && std::abs(j - 5) <= 1;
      EXPECT_EQ(map.Value(PtaLayer::kObstacle, {i, j}), near ? 1.0f : 0.0f) << i << "," << j;
    }
  }
  EXPECT_TRUE(std::isnan(map.Value(PtaLayer::kObstacle, {20, 20})));  // no points: unknown
  EXPECT_EQ(map.Value(PtaLayer::kMaxZ, {5, 5}), 0.5f);
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, {5, 5}), 0.0f);
}

TEST(PtaMapTest, RockIsAnObstacleAndBumpsAreNot) {
  PtaMap rock({}), bumps({});
  rock.AddPoints(SampleGrid(Box(2.03, 1.94, 0.6, 0.6, 0.4572), 0, 0, 80, 80, 0.05));
  bumps.AddPoints(SampleGrid(Bumps(0.15, 0.6), 0, 0, 80, 80, 0.05));
  rock.Update();
  bumps.Update();
  int rock_obstacles = 0;
  for (int64_t j = 0; j < 20; ++j) {
    for (int64_t i = 0; i < 20; ++i) {
      rock_obstacles += rock.Value(PtaLayer::kObstacle, {i, j}) == 1.0f;
      ASSERT_EQ(bumps.Value(PtaLayer::kObstacle, {i, j}), 0.0f);
      ASSERT_LT(bumps.Value(PtaLayer::kScore, {i, j}), 1e-6);
    }
  }
  // The rock spans 3 x 3 or 4 x 4 cells; its edge cells and their 3 x 3 ring are obstacles.
  EXPECT_GE(rock_obstacles, 25);
  EXPECT_EQ(rock.Value(PtaLayer::kObstacle, {10, 9}), 1.0f);
  EXPECT_EQ(rock.Value(PtaLayer::kObstacle, {2, 2}), 0.0f);
}

TEST(PtaMapTest, KeepsOnlyTheNewestScansOfEachCell) {
  PtaParams p;
  p.M = 2;
  PtaMap map(p);
  // Scan 0 sees a 0.6 m object in cell (0, 0); scans 1 and 2 see flat ground there (it moved).
  map.AddPoint(At(0.05, 0.05, 0.0, 0.01));
  map.AddPoint(At(0.1, 0.1, 0.6, 0.02));
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kObstacle, {0, 0}), 1.0f);
  map.AddPoint(At(0.05, 0.05, 0.0, 0.11));
  map.AddPoint(At(0.1, 0.1, 0.0, 0.12));
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kObstacle, {0, 0}), 1.0f);  // scans 0 and 1 kept
  map.AddPoint(At(0.05, 0.05, 0.0, 0.21));
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kObstacle, {0, 0}), 0.0f);  // scans 1 and 2 kept
  EXPECT_EQ(map.Value(PtaLayer::kMaxZ, {0, 0}), 0.0f);
}

// Independent oracle: keep, per cell, the min and max of each of its newest M scans from the
// raw points, then try every pair of those extremes over the 3 x 3 neighbourhood.
double BruteForceScore(const std::vector<Point>& pts, const PtaParams& p, CellIndex q) {
  struct Ext {
    double zmin = 1e300, tmin = 0, zmax = -1e300, tmax = 0;
  };
  std::map<std::pair<int64_t, int64_t>, std::map<int64_t, Ext>> cells;
  for (const Point& pt : pts) {
    auto& scans = cells[{AxisIndex(pt.x, p.cell_size), AxisIndex(pt.y, p.cell_size)}];
    Ext& e = scans[static_cast<int64_t>(std::floor(pt.t / p.scan_period))];
    if (pt.z < e.zmin) e.zmin = pt.z, e.tmin = pt.t;
    if (pt.z > e.zmax) e.zmax = pt.z, e.tmax = pt.t;
  }
  std::vector<std::pair<double, double>> recs;
  for (int64_t dj = -1; dj <= 1; ++dj) {
    for (int64_t di = -1; di <= 1; ++di) {
      auto it = cells.find({q.i + di, q.j + dj});
      if (it == cells.end()) continue;
      int kept = 0;
      for (auto s = it->second.rbegin(); s != it->second.rend() && kept < p.M; ++s, ++kept) {
        recs.push_back({s->second.zmin, s->second.tmin});
        recs.push_back({s->second.zmax, s->second.tmax});
      }
    }
  }
  double best = 0.0;
  for (size_t a = 0; a < recs.size(); ++a) {
    for (size_t b = 0; b < recs.size(); ++b) {
      best = std::max(best, PtaPairScore(p, recs[a].first - recs[b].first,
                                         recs[a].second - recs[b].second));
    }
  }
  return best;
}

TEST(PtaMapTest, ScoreEqualsBruteForceOverAllPairs) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.0, 1.0), uz(0.0, 0.45), ut(0.0, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    PtaParams p;
    p.M = 1 + trial % 5;
    std::vector<Point> pts(300);
    for (Point& pt : pts) pt = At(ux(rng), ux(rng), uz(rng), ut(rng));
    std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
    PtaMap map(p);
    map.AddPoints(pts);
    map.Update();
    for (int64_t j = 0; j < 5; ++j) {
      for (int64_t i = 0; i < 5; ++i) {
        ASSERT_NEAR(map.Value(PtaLayer::kScore, {i, j}), BruteForceScore(pts, p, {i, j}), 1e-6)
            << "trial " << trial << " cell " << i << "," << j;
      }
    }
  }
}

TEST(PtaMapTest, IncrementalUpdatesEqualAFullRecompute) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ux(-2.0, 2.0), uz(0.0, 0.5);
  std::vector<Point> pts(5000);
  for (size_t k = 0; k < pts.size(); ++k) pts[k] = At(ux(rng), ux(rng), uz(rng), 0.001 * k);
  PtaMap incremental({}), batch({});
  for (size_t k = 0; k < pts.size(); k += 250) {
    incremental.AddPoints(std::span(pts).subspan(k, 250));
    incremental.Update();
  }
  batch.AddPoints(pts);
  batch.Update();
  const CellBox box = batch.DataBounds();
  EXPECT_TRUE(RastersNear(batch.Rasterize(PtaLayer::kScore, box),
                          incremental.Rasterize(PtaLayer::kScore, box), 0.0));
  incremental.RecomputeAll();
  EXPECT_TRUE(RastersNear(batch.Rasterize(PtaLayer::kScore, box),
                          incremental.Rasterize(PtaLayer::kScore, box), 0.0));
}

// Bit for bit: equal shape and NaN positions, and identical finite values.
::testing::AssertionResult Identical(const Raster& expected, const Raster& actual) {
  return RastersNear(expected, actual, 0.0);
}

// A map built from scratch with the same points: every cell searched in full.
PtaMap FreshMap(const PtaParams& p, const std::vector<std::vector<Point>>& batches,
                size_t count) {
  PtaMap map(p);
  for (size_t k = 0; k < count; ++k) map.AddPoints(batches[k]);
  map.Update();
  return map;
}

// Scans that drop their oldest kept scans (M of them per cell), move a kept scan's extremes
// (late points) and cross an obstacle: the update that only pairs the changed records gives
// after every batch what a full search of every cell gives.
TEST(PtaMapTest, IncrementalUpdateEqualsAFullSearchAfterEveryScan) {
  for (int M : {2, 10}) {
    PtaParams p;
    p.M = M;
    const auto batches = ScanBatches(11, 60, 1500);
    PtaMap map(p);
    int64_t partial = 0;
    for (size_t k = 0; k < batches.size(); ++k) {
      map.AddPoints(batches[k]);
      const PtaUpdateStats stats = map.Update();
      partial += stats.cells_evaluated - stats.cells_searched_fully;
      const PtaMap fresh = FreshMap(p, batches, k + 1);
      const CellBox box = fresh.DataBounds();
      ASSERT_TRUE(Identical(fresh.Rasterize(PtaLayer::kScore, box),
                            map.Rasterize(PtaLayer::kScore, box)))
          << "M " << M << " batch " << k;
      ASSERT_TRUE(Identical(fresh.Rasterize(PtaLayer::kObstacle, box),
                            map.Rasterize(PtaLayer::kObstacle, box)))
          << "M " << M << " batch " << k;
    }
    EXPECT_GT(partial, 0) << "the incremental path ran";
    // The scenario has obstacles and drivable ground.
    const Raster obstacle = map.Rasterize(PtaLayer::kObstacle, map.DataBounds());
    EXPECT_GT((obstacle.values.array() == 1.0f).count(), 0);
    EXPECT_GT((obstacle.values.array() == 0.0f).count(), 0);
    // And the exact maximum over every pair, from the raw points.
    std::vector<Point> all;
    for (const auto& b : batches) all.insert(all.end(), b.begin(), b.end());
    for (CellIndex c : {CellIndex{15, 5}, CellIndex{30, -3}, CellIndex{50, 0}}) {
      ASSERT_NEAR(map.Value(PtaLayer::kScore, c), BruteForceScore(all, p, c), 1e-6)
          << "M " << M << " cell " << c.i << "," << c.j;
    }
  }
}

TEST(PtaMapTest, UpdateObstaclesSetsTheObstaclesOfUpdateAndLeavesLowScoresPending) {
  const auto batches = ScanBatches(12, 50, 1500);
  PtaMap full({}), obstacles({});
  int64_t pending = 0;
  for (size_t k = 0; k < batches.size(); ++k) {
    full.AddPoints(batches[k]);
    obstacles.AddPoints(batches[k]);
    full.Update();
    obstacles.UpdateObstacles();
    const CellBox box = full.DataBounds();
    ASSERT_TRUE(Identical(full.Rasterize(PtaLayer::kObstacle, box),
                          obstacles.Rasterize(PtaLayer::kObstacle, box)))
        << "batch " << k;
    // A score is exact, or pending (NaN) where it is at most 0.5.
    const Raster a = full.Rasterize(PtaLayer::kScore, box);
    const Raster b = obstacles.Rasterize(PtaLayer::kScore, box);
    for (Eigen::Index q = 0; q < a.values.size(); ++q) {
      const float fa = a.values.data()[q], fb = b.values.data()[q];
      if (std::isnan(fb) && !std::isnan(fa)) {
        ASSERT_LE(fa, 0.5f) << "batch " << k;
        ++pending;
      } else {
        ASSERT_TRUE(fa == fb || (std::isnan(fa) && std::isnan(fb))) << "batch " << k;
      }
    }
  }
  EXPECT_GT(pending, 0);
  // Update computes the pending scores: the same map as updating every scan.
  obstacles.Update();
  const CellBox box = full.DataBounds();
  EXPECT_TRUE(Identical(full.Rasterize(PtaLayer::kScore, box),
                        obstacles.Rasterize(PtaLayer::kScore, box)));
}

// What changed between two updates lies in last_updated().
TEST(PtaMapTest, LastUpdatedHoldsEveryCellThatChanged) {
  const auto batches = ScanBatches(13, 40, 1500);
  for (bool obstacles_only : {false, true}) {
    PtaMap map({});
    const CellBox box{-40, -40, 60, 40};
    Raster score = map.Rasterize(PtaLayer::kScore, box);
    Raster obstacle = map.Rasterize(PtaLayer::kObstacle, box);
    for (size_t k = 0; k < batches.size(); ++k) {
      map.AddPoints(batches[k]);
      obstacles_only ? map.UpdateObstacles() : map.Update();
      Raster listed = Raster::Unknown(box, 0.2);
      for (const ChunkCells& chunk : map.last_updated()) {
        chunk.ForEachCell([&](CellIndex c) {
          if (box.Contains(c)) listed.at(c) = 1.0f;
        });
      }
      const Raster new_score = map.Rasterize(PtaLayer::kScore, box);
      const Raster new_obstacle = map.Rasterize(PtaLayer::kObstacle, box);
      int changed = 0;
      for (Eigen::Index q = 0; q < listed.values.size(); ++q) {
        auto same = [&](const Raster& a, const Raster& b) {
          const float x = a.values.data()[q], y = b.values.data()[q];
          return x == y || (std::isnan(x) && std::isnan(y));
        };
        const bool differs = !same(score, new_score) || !same(obstacle, new_obstacle);
        changed += differs;
        ASSERT_TRUE(!differs || listed.values.data()[q] == 1.0f) << "batch " << k;
      }
      EXPECT_GT(changed, 0);
      score = new_score;
      obstacle = new_obstacle;
    }
  }
}

TEST(PtaMapTest, NonFinitePointsAreDroppedAndCounted) {
  PtaMap map({});
  map.AddPoint(At(0.1, 0.1, 0.0, 0.0));
  map.AddPoint(At(0.1, 0.1, std::nan(""), 0.0));
  map.AddPoint(At(0.1, std::numeric_limits<double>::infinity(), 0.0, 0.0));
  map.Update();
  EXPECT_EQ(map.points_added(), 1);
  EXPECT_EQ(map.points_dropped(), 2);
  EXPECT_EQ(map.Value(PtaLayer::kObstacle, {0, 0}), 0.0f);
}

// Finite but huge coordinates are dropped and counted like non-finite ones (FLT_MAX, 1e30,
// beyond kMaxMapCoordinate): the map of the good points is the map of all of them, bit for bit.
TEST(PtaMapTest, HugeCoordinatesAreDroppedAndCounted) {
  std::vector<Point> good;
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) {
      const double x = 0.05 * i, y = 0.05 * j;
      good.push_back(At(x, y, x > 1.0 ? 0.5 : 0.0, 0.001 * (i + 40 * j)));  // a 0.5 m step
    }
  }
  int bad = 0;
  const std::vector<Point> all = WithHugeCoordinates(good, 100, &bad);
  PtaMap clean({}), dirty({});
  clean.AddPoints(good);
  dirty.AddPoints(all);
  clean.Update();
  dirty.Update();
  EXPECT_EQ(dirty.points_dropped(), bad);
  EXPECT_EQ(dirty.points_out_of_range(), bad);
  EXPECT_EQ(dirty.points_added(), clean.points_added());
  const CellBox box = clean.DataBounds();
  ASSERT_EQ(dirty.DataBounds(), box);
  for (PtaLayer layer : {PtaLayer::kScore, PtaLayer::kObstacle, PtaLayer::kMinZ}) {
    EXPECT_TRUE(RastersNear(clean.Rasterize(layer, box), dirty.Rasterize(layer, box), 0.0));
  }
  EXPECT_EQ(clean.Value(PtaLayer::kObstacle, CellOf(1.0, 1.0, PtaParams().cell_size)), 1.0f);
}

// A point of an older scan goes to that scan's slot if it is still kept, else to the newest
// slot: the slots form a ring (the newest M scans), so "still kept" is looked up backwards
// from the newest slot across the ring's wrap.
TEST(PtaMapTest, OutOfOrderPointsGoToTheirKeptScanAcrossTheRingsWrap) {
  PtaParams p;
  p.M = 3;
  PtaMap map(p);
  const CellIndex cell{0, 0};
  // Heights are kept as floats relative to the cell's first point (z0 = 0 here).
  const double low = static_cast<float>(-0.5), lower = static_cast<float>(-0.9);
  for (int scan = 0; scan < 4; ++scan) map.AddPoint(At(0.1, 0.1, 0.0, 0.1 * scan + 0.05));
  // Kept: scans 1, 2, 3, and scan 3 took the first slot again.
  map.AddPoint(At(0.1, 0.1, -0.5, 0.25));  // scan 2: kept, one slot back across the wrap
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), low);
  map.AddPoint(At(0.1, 0.1, 0.0, 0.45));  // scan 4: scans 2, 3, 4 kept
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), low);
  map.AddPoint(At(0.1, 0.1, 0.0, 0.55));  // scan 5: 3, 4, 5: scan 2's -0.5 is gone
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), 0.0);
  map.AddPoint(At(0.1, 0.1, -0.9, 0.15));  // scan 1: not kept, so into the newest (scan 5)
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), lower);
  for (int scan = 6; scan < 8; ++scan) map.AddPoint(At(0.1, 0.1, 0.0, 0.1 * scan + 0.05));
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), lower);  // scans 5, 6, 7
  map.AddPoint(At(0.1, 0.1, 0.0, 0.85));  // scan 8: 6, 7, 8: scan 5's -0.9 is gone
  map.Update();
  EXPECT_EQ(map.Value(PtaLayer::kMinZ, cell), 0.0);
  EXPECT_EQ(map.Value(PtaLayer::kPointCount, cell), 11.0);
}

// AddPoints takes its points a block at a time (every point's cell first, then the scans):
// the map must be that of one AddPoint per point in input order, bit for bit, with the time
// origin from the first finite point. Scans crossing an obstacle, with some points out of
// order, dropped points (the first one too) at block boundaries and spans of sizes around
// the block's; after UpdateObstacles and after Update.
TEST(PtaMapTest, AddPointsEqualsOnePointAtATimeBitForBit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Point> points;
  for (const std::vector<Point>& scan : ScanBatches(21, 12, 1500)) {
    points.insert(points.end(), scan.begin(), scan.end());
  }
  std::mt19937 rng(22);
  for (size_t k = 1; k + 400 < points.size(); k += 97) {
    std::swap(points[k], points[k + 1 + rng() % 399]);  // out of order, often across scans
  }
  for (size_t k : {size_t{0}, size_t{63}, size_t{64}, size_t{127}, size_t{1000}}) {
    points[k].t = nan;
  }
  for (int M : {1, 3, 10}) {
    SCOPED_TRACE(M);
    PtaParams p;
    p.M = M;
    PtaMap blocks(p), single(p);
    IngestInBlocksAndSingly(blocks, single, std::span<const Point>(points), [&](size_t k) {
      if (k % 5 == 4) {
        const PtaUpdateStats a = blocks.UpdateObstacles(), b = single.UpdateObstacles();
        ASSERT_EQ(a.cells_evaluated, b.cells_evaluated);
      }
    });
    EXPECT_EQ(blocks.points_added(), single.points_added());
    EXPECT_EQ(blocks.points_dropped(), 5);
    EXPECT_EQ(single.points_dropped(), 5);
    const CellBox box = single.DataBounds();
    ASSERT_EQ(blocks.DataBounds(), box);
    for (bool obstacles_only : {true, false}) {
      if (obstacles_only) {
        blocks.UpdateObstacles();
        single.UpdateObstacles();
      } else {
        blocks.Update();
        single.Update();
      }
      for (PtaLayer layer : {PtaLayer::kScore, PtaLayer::kObstacle, PtaLayer::kMinZ,
                             PtaLayer::kMaxZ, PtaLayer::kPointCount}) {
        SCOPED_TRACE(static_cast<int>(layer));
        EXPECT_TRUE(Identical(single.Rasterize(layer, box), blocks.Rasterize(layer, box)));
      }
    }
    const Raster obstacle = single.Rasterize(PtaLayer::kObstacle, box);
    EXPECT_GT((obstacle.values.array() == 1.0f).count(), 0);  // the scans cross an obstacle
  }
}

TEST(PtaParamsTest, BadValuesAreRejectedByName) {
  struct Case {
    const char* name;
    void (*set)(PtaParams&);
  };
  const Case cases[] = {
      {"cell_size", [](PtaParams& p) { p.cell_size = -1.0; }},
      {"delta", [](PtaParams& p) { p.delta = 0.0; }},
      {"alpha", [](PtaParams& p) { p.alpha = 0.0; }},
      {"alpha", [](PtaParams& p) { p.alpha = 0.7; }},
      {"sigma0", [](PtaParams& p) { p.sigma0 = 0.0; }},
      {"b", [](PtaParams& p) { p.b = -0.1; }},
      {"M", [](PtaParams& p) { p.M = 0; }},
      {"M", [](PtaParams& p) { p.M = 65; }},
      {"scan_period", [](PtaParams& p) { p.scan_period = 0.0; }},
  };
  for (const Case& c : cases) {
    PtaParams p;
    c.set(p);
    try {
      PtaMap map(p);
      ADD_FAILURE() << c.name << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("PtaParams.") + c.name + " = "));
    }
  }
}

}  // namespace
}  // namespace rover
