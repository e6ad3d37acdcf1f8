// Micro-benchmarks of core/: point ingest, the update after one LiDAR revolution, a full
// recompute and how the cost scales (roughness, GESTALT and PTA maps on the same points), and
// the navigator's Replan (A* over 400 x 400 cells) and Control step.
// Run: build/bin/rover_micro_bench (--benchmark_filter=... to pick; counters report points/s
// and cells touched).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "rover/core/gestalt.h"
#include "rover/core/grid_shapes.h"
#include "rover/core/navigation.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/core/terrain_method.h"
#include "rover/core/units.h"

namespace rover {
namespace {

constexpr int kLasers = 32;
constexpr int kFirings = 2170;  // per revolution: 69,440 points

// Gently rolling ground with small bumps, m.
double Ground(double x, double y) {
  return 0.5 * std::sin(0.1 * x) * std::cos(0.13 * y) + 0.05 * std::sin(3.0 * x + 2.0 * y);
}

// One HDL-32E revolution from a sensor 2 m above (sx, sy): 32 lasers from -30.67 to +10.67
// degrees, 2170 firings each, in firing order (azimuth-major, as the sensor emits them).
// Downward lasers hit the rolling ground within 70 m (17 lasers: 36,890 points). With
// `hills`, the lasers that would reach beyond 70 m or point up return from a hillside 40-60 m
// away instead of nothing, so every firing gives a point (69,440), as on a hilly site.
// `noise` (m) adds Gaussian height noise, as range noise of 2 cm does at these elevations.
std::vector<Point> Revolution(double sx, double sy, double t0, bool hills = true,
                              double noise = 0.0) {
  std::mt19937 rng(static_cast<unsigned>(1000 * t0) + 1);
  std::normal_distribution<double> dz(0.0, noise > 0.0 ? noise : 1.0);
  std::vector<Point> pts;
  pts.reserve(kLasers * kFirings);
  for (int f = 0; f < kFirings; ++f) {
    const double az = 2.0 * std::numbers::pi * f / kFirings;
    const double t = t0 + 0.1 * f / kFirings;
    for (int l = 0; l < kLasers; ++l) {
      const double el = (-30.67 + l * 4.0 / 3.0) * kRadiansPerDegree;
      double range_xy = el < 0 ? 2.0 / std::tan(-el) : 1e9;
      double z = 0.0;
      if (range_xy > 70.0) {
        if (!hills) continue;
        range_xy = 40.0 + 20.0 * l / kLasers;
        z = 2.0 + range_xy * std::tan(el);
      } else {
        z = Ground(sx + range_xy * std::cos(az), sy + range_xy * std::sin(az));
      }
      if (noise > 0.0) z += dz(rng);
      pts.push_back({sx + range_xy * std::cos(az), sy + range_xy * std::sin(az), z, t});
    }
  }
  return pts;
}

// A DEM of the rolling ground at 5 cm over a side x side m square: 16 points per 0.2 m cell.
std::vector<Point> Dem(double side) {
  std::vector<Point> pts;
  const int n = static_cast<int>(side / 0.05);
  pts.reserve(static_cast<size_t>(n) * n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double x = (c + 0.5) * 0.05, y = (r + 0.5) * 0.05;
      pts.push_back({x, y, Ground(x, y), 0.0});
    }
  }
  return pts;
}

// One revolution's AddPoints, in firing order (arg 0) or shuffled (arg 1).
template <typename Map>
void Ingest(benchmark::State& state) {
  std::vector<Point> pts = Revolution(0, 0, 0);
  if (state.range(0) == 1) std::shuffle(pts.begin(), pts.end(), std::mt19937(1));
  Map map({});
  for (auto _ : state) {
    map.AddPoints(pts);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pts.size()));
  state.SetLabel(state.range(0) == 1 ? "shuffled points" : "firing order");
  state.counters["x_hdl32e_rate"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * pts.size() / 694400.0, benchmark::Counter::kIsRate);
}
void BM_RoughnessIngest(benchmark::State& state) { Ingest<RoughnessMap>(state); }
// GESTALT on the same points: the roughness map's sums plus each cell's z range.
void BM_GestaltIngest(benchmark::State& state) { Ingest<GestaltMap>(state); }
BENCHMARK(BM_RoughnessIngest)->Arg(0)->Arg(1);
BENCHMARK(BM_GestaltIngest)->Arg(0)->Arg(1);

// The steady state of a rover at 2 m/s: each revolution is taken 0.2 m further along x; the
// timed part is the Update() after AddPoints() of one revolution.
// Arg 0: flat ground (17 lasers return); arg 1: hills (all 32 lasers return). These reuse 20
// revolutions shifted along x, so a cell's heights change from scan to scan (the ground moves
// with the rover), which makes PTA see steps everywhere. Arg 2 is marscape-like: every
// revolution is cast from where the rover is (3 m/s) onto the same ground, the ground lasers
// only, with 2 cm height noise (the range noise).
template <typename Map, typename UpdateFn>
void UpdateAfterRevolution(benchmark::State& state, UpdateFn update) {
  const bool marscape = state.range(0) == 2;
  const bool hills = state.range(0) == 1;
  std::remove_cvref_t<decltype(std::declval<const Map&>().params())> params;
  Map map(params);
  std::vector<std::vector<Point>> revs;
  for (int k = 0; k < 20; ++k) {
    revs.push_back(marscape ? Revolution(0.3 * k, 0.0, 0.1 * k, false, 0.02)
                            : Revolution(0.2 * k, 0.0, 0.1 * k, hills));
  }
  for (int k = 0; k < 20; ++k) {  // warm the map up with 2 s of driving
    map.AddPoints(revs[k]);
    update(map);
  }
  int k = 0;
  int64_t touched = 0, scored = 0, smoothed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<Point> rev;
    if (marscape) {
      rev = Revolution(0.3 * (20 + k), 0.0, 0.1 * (20 + k), false, 0.02);
    } else {
      rev = revs[k % 20];
      for (Point& p : rev) p.x += 4.0 + 0.2 * k, p.t += 2.0 + 0.1 * k;
    }
    map.AddPoints(rev);
    ++k;
    state.ResumeTiming();
    const auto stats = update(map);
    if constexpr (std::is_same_v<Map, RoughnessMap>) {
      touched += stats.cells_fitted;
      scored += stats.cells_scored;
      smoothed += stats.cells_smoothed;
    } else if constexpr (std::is_same_v<Map, GestaltMap>) {
      touched += stats.cells_summarized;
      scored += stats.cells_assessed;
    } else {
      touched += stats.cells_evaluated;
    }
  }
  state.counters["cells_touched"] =
      benchmark::Counter(static_cast<double>(touched) / state.iterations());
  if constexpr (std::is_same_v<Map, RoughnessMap>) {
    state.counters["cells_scored"] =
        benchmark::Counter(static_cast<double>(scored) / state.iterations());
    state.counters["cells_smoothed"] =
        benchmark::Counter(static_cast<double>(smoothed) / state.iterations());
  } else if constexpr (std::is_same_v<Map, GestaltMap>) {
    state.counters["cells_assessed"] =
        benchmark::Counter(static_cast<double>(scored) / state.iterations());
  }
  state.counters["points"] = static_cast<double>(revs[0].size());
  state.SetLabel(marscape ? "marscape-like: ground lasers, 3 m/s, 2 cm noise"
                 : hills  ? "hills: all lasers return"
                          : "flat: ground lasers only");
}
void BM_RoughnessUpdateAfterRevolution(benchmark::State& state) {
  UpdateAfterRevolution<RoughnessMap>(state, [](RoughnessMap& m) { return m.Update(); });
}
// GESTALT on the same revolutions: each new point's cell reassesses the 7 x 7 window around it
// (29-cell patches at the defaults).
void BM_GestaltUpdateAfterRevolution(benchmark::State& state) {
  UpdateAfterRevolution<GestaltMap>(state, [](GestaltMap& m) { return m.Update(); });
}
void BM_PtaUpdateAfterRevolution(benchmark::State& state) {
  UpdateAfterRevolution<PtaMap>(state, [](PtaMap& m) { return m.Update(); });
}
// What the closed loop runs every scan: the obstacles only (scores pending, computed once at
// the end).
void BM_PtaUpdateObstaclesAfterRevolution(benchmark::State& state) {
  UpdateAfterRevolution<PtaMap>(state, [](PtaMap& m) { return m.UpdateObstacles(); });
}
BENCHMARK(BM_RoughnessUpdateAfterRevolution)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GestaltUpdateAfterRevolution)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PtaUpdateAfterRevolution)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PtaUpdateObstaclesAfterRevolution)
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMillisecond);

// Full recompute of a side x side m map at 0.2 m cells (side 100: 250,000 cells). Cost per
// cell should stay flat across sizes: linear in the number of cells.
template <typename Map>
void RecomputeAll(benchmark::State& state) {
  const double side = static_cast<double>(state.range(0));
  Map map({});
  map.AddPoints(Dem(side));
  map.Update();
  for (auto _ : state) map.RecomputeAll();
  const double cells = static_cast<double>(map.cells_with_points());
  state.counters["cells"] = cells;
  state.counters["ns_per_cell"] = benchmark::Counter(
      cells * state.iterations() * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["map_MB"] = static_cast<double>(map.MemoryBytes()) / 1e6;
}
void BM_RoughnessRecomputeAll(benchmark::State& state) { RecomputeAll<RoughnessMap>(state); }
// GESTALT's cells (those with points) and the fringe its patches reach.
void BM_GestaltRecomputeAll(benchmark::State& state) { RecomputeAll<GestaltMap>(state); }
BENCHMARK(BM_RoughnessRecomputeAll)->Arg(12)->Arg(25)->Arg(50)->Arg(100)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GestaltRecomputeAll)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

// An incremental update of a fixed patch of n x n cells inside maps of growing size: the cost
// follows the cells touched, not the map size. Args: {patch cells per side, map side in m}.
void BM_RoughnessUpdatePatch(benchmark::State& state) {
  const int patch = static_cast<int>(state.range(0));
  const double side = static_cast<double>(state.range(1));
  RoughnessMap map({});
  map.AddPoints(Dem(side));
  map.Update();
  std::vector<Point> bump;
  for (int j = 0; j < patch; ++j) {
    for (int i = 0; i < patch; ++i) {
      const double x = 5.0 + (i + 0.5) * 0.2, y = 5.0 + (j + 0.5) * 0.2;
      bump.push_back({x, y, Ground(x, y) + 0.01, 0.0});
    }
  }
  int64_t scored = 0;
  for (auto _ : state) {
    state.PauseTiming();
    map.AddPoints(bump);
    state.ResumeTiming();
    scored += map.Update().cells_scored;
  }
  state.counters["cells_touched"] = static_cast<double>(patch) * patch;
  state.counters["cells_scored"] =
      benchmark::Counter(static_cast<double>(scored) / state.iterations());
  state.counters["ns_per_touched_cell"] = benchmark::Counter(
      static_cast<double>(patch) * patch * state.iterations() * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RoughnessUpdatePatch)
    ->Args({8, 30})->Args({16, 30})->Args({32, 30})->Args({64, 30})->Args({128, 30})
    ->Args({32, 60})->Args({32, 120})
    ->Unit(benchmark::kMicrosecond);

void BM_PtaIngest(benchmark::State& state) {
  const std::vector<Point> pts = Revolution(0, 0, 0);
  PtaMap map({});
  for (auto _ : state) {
    map.AddPoints(pts);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pts.size()));
}
BENCHMARK(BM_PtaIngest);

void BM_PtaRecomputeAll(benchmark::State& state) {
  PtaMap map({});
  map.AddPoints(Dem(static_cast<double>(state.range(0))));
  map.Update();
  for (auto _ : state) map.RecomputeAll();
}
BENCHMARK(BM_PtaRecomputeAll)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

// The speed map after one marscape-like revolution (as UpdateAfterRevolution's arg 2) on an
// 80 m x 80 m field (400 x 400 cells), as the loop hands it to the navigator: Arg 0 rebuilds the whole field's map
// (SpeedMapFromRoughnessMap or SpeedMapFromPtaMap, SetSpeedMap), arg 1 only the cells the map
// update re-evaluated (SpeedCellsFrom*, UpdateSpeedMap). The map update is not timed.
template <typename Map>
void SpeedMapAfterRevolution(benchmark::State& state) {
  const bool incremental = state.range(0) == 1;
  typename std::conditional_t<std::is_same_v<Map, RoughnessMap>, RoughnessParams, PtaParams>
      params;
  Map map(params);
  const ControllerParams p;
  const CellBox field{-200, -200, 200, 200};
  Navigator nav(p, RoverFootprint(), {{38, 0}}, 1.5);
  nav.SetSpeedMap(Raster::Unknown(field, 0.2));
  std::vector<SpeedCell> cells;
  auto update = [&] {
    if constexpr (std::is_same_v<Map, RoughnessMap>) {
      map.Update();
    } else {
      map.UpdateObstacles();
    }
  };
  for (int k = 0; k < 20; ++k) {
    map.AddPoints(Revolution(0.3 * k, 0.0, 0.1 * k, false, 0.02));
    update();
  }
  int k = 0;
  int64_t handed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    map.AddPoints(Revolution(0.3 * (20 + k), 0.0, 0.1 * (20 + k), false, 0.02));
    ++k;
    update();
    state.ResumeTiming();
    if (incremental) {
      cells.clear();
      if constexpr (std::is_same_v<Map, RoughnessMap>) {
        SpeedCellsFromRoughnessMap(map, field, p, &cells);
      } else {
        SpeedCellsFromPtaMap(map, field, p, &cells);
      }
      nav.UpdateSpeedMap(cells);
      handed += static_cast<int64_t>(cells.size());
    } else {
      if constexpr (std::is_same_v<Map, RoughnessMap>) {
        nav.SetSpeedMap(SpeedMapFromRoughnessMap(map, field, p));
      } else {
        nav.SetSpeedMap(SpeedMapFromPtaMap(map, field, p));
      }
      handed += field.rows() * field.cols();
    }
  }
  state.counters["cells_handed"] =
      benchmark::Counter(static_cast<double>(handed) / state.iterations());
  state.SetLabel(incremental ? "incremental" : "whole field");
}
void BM_RoughnessSpeedMapAfterRevolution(benchmark::State& state) {
  SpeedMapAfterRevolution<RoughnessMap>(state);
}
void BM_PtaSpeedMapAfterRevolution(benchmark::State& state) {
  SpeedMapAfterRevolution<PtaMap>(state);
}
// A fixed count: each iteration has a map update untimed, much longer than the timed part.
BENCHMARK(BM_RoughnessSpeedMapAfterRevolution)
    ->Arg(0)->Arg(1)->Iterations(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PtaSpeedMapAfterRevolution)
    ->Arg(0)->Arg(1)->Iterations(60)->Unit(benchmark::kMillisecond);

// ---- Navigation (rover/core/navigation.h) ----------------------------------------------------

// An 80 m x 80 m speed map at 0.2 m (400 x 400 cells) like marscape's: roughness 0.02-0.3 with
// 10% noisy cells at 0.6, rough patches, and `rocks` rocks of 0.4-1.0 m (blocked clusters),
// the rover at the west edge, the goal at the east edge.
Raster NavigationMap(int rocks, const ControllerParams& p) {
  const CellBox box{-200, -200, 200, 200};
  Raster r = Raster::Unknown(box, 0.2);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Eigen::Index k = 0; k < r.values.size(); ++k) {
    r.values.data()[k] = static_cast<float>(u(rng) < 0.1 ? 0.6 : 0.02 + 0.28 * u(rng));
  }
  auto disc = [&](double cx, double cy, double radius, float value) {
    ForEachCellInDisc(cx, cy, radius, 0.2, [&](CellIndex c) {
      if (box.Contains(c)) r.at(c) = value;
    });
  };
  for (int k = 0; k < 6; ++k) disc(-30 + 12 * k, 20 * u(rng) - 10, 3 + 3 * u(rng), 0.8f);
  for (int k = 0; k < rocks; ++k) {
    disc(76 * u(rng) - 38, 76 * u(rng) - 38, 0.2 + 0.3 * u(rng), 1.0f);
  }
  disc(-38, 0, 3, 0.02f);  // the start area is clear
  return SpeedMapFromRoughness(r, p);
}

// Replan over the whole 400 x 400 map from the west edge to the east edge (the loop's 2 Hz
// budget is 500 ms); Args = number of rocks, and 1 for the reference planner. Counters: nodes
// expanded per plan.
void BM_NavigationReplan(benchmark::State& state) {
  ControllerParams p;
  const Raster speed = NavigationMap(static_cast<int>(state.range(0)), p);
  Navigator nav(p, RoverFootprint(), {{38, 0}}, 1.5);
  nav.set_reference_planner(state.range(1) != 0);
  nav.SetSpeedMap(speed);
  nav.MarkDrivenDisc({-38, 0}, 3.5);
  nav.Replan({-38, 0, 0}, 2.0);  // untimed: the loop's plans find the planner's grids allocated
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav.Replan({-38, 0, 0}, 2.0));
  }
  state.counters["nodes_per_plan"] =
      benchmark::Counter(static_cast<double>(nav.stats().nodes_expanded) / nav.stats().plans);
  state.counters["path_vertices"] = static_cast<double>(nav.path().size());
}
BENCHMARK(BM_NavigationReplan)
    ->ArgsProduct({{0, 200, 800}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

// A field as the loop sees it after a few seconds of driving: `size` m square at 0.2 m, the
// rover 5 m inside its west edge, the goal 5 m inside its east edge; the ground within 25 m of
// the rover known (roughness 0.02-0.3, 10% noisy cells at 0.6, a few rocks of 0.4-1.0 m), the
// rest unknown (NaN: the planner's unknown_speed, 0.2 m/s), as in the marscape runs.
Raster NavigationField(double size, const ControllerParams& p) {
  const auto half = static_cast<int64_t>(std::lround(size / 2 / 0.2));
  const CellBox box{-half, -half, half, half};
  Raster r = Raster::Unknown(box, 0.2);
  const Eigen::Vector2d rover(-size / 2 + 5, 0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int64_t j = box.j_min; j < box.j_max; ++j) {
    for (int64_t i = box.i_min; i < box.i_max; ++i) {
      const Eigen::Vector2d c(CellCenter(i, 0.2), CellCenter(j, 0.2));
      if ((c - rover).norm() > 25) continue;
      r.at({i, j}) = static_cast<float>(u(rng) < 0.1 ? 0.6 : 0.02 + 0.28 * u(rng));
    }
  }
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector2d rock = rover + Eigen::Vector2d(5 + 18 * u(rng), 30 * u(rng) - 15);
    const double radius = 0.2 + 0.3 * u(rng);
    for (int64_t j = box.j_min; j < box.j_max; ++j) {
      for (int64_t i = box.i_min; i < box.i_max; ++i) {
        if ((Eigen::Vector2d(CellCenter(i, 0.2), CellCenter(j, 0.2)) - rock).norm() <= radius) {
          r.at({i, j}) = 1.0f;
        }
      }
    }
  }
  return SpeedMapFromRoughness(r, p);
}

// One Replan on NavigationField(first Arg, m) at 2 m/s: the loop's planner cost per call
// (2 Hz). Second Arg 1: the reference planner (Navigator::set_reference_planner), the same A*
// as written first, for the before/after in one binary; 2: the unknown-aware heuristic
// (Navigator::set_unknown_aware_heuristic, off in the loop).
void BM_NavigationReplanField(benchmark::State& state) {
  ControllerParams p;
  const double size = static_cast<double>(state.range(0));
  const Raster speed = NavigationField(size, p);
  Navigator nav(p, RoverFootprint(), {{size / 2 - 5, 0}}, 1.5);
  nav.set_reference_planner(state.range(1) == 1);
  nav.set_unknown_aware_heuristic(state.range(1) == 2);
  nav.SetSpeedMap(speed);
  nav.MarkDrivenDisc({-size / 2 + 5, 0}, 3.5);
  nav.Replan({-size / 2 + 5, 0, 0}, 2.0);  // untimed, as above
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav.Replan({-size / 2 + 5, 0, 0}, 2.0));
  }
  state.counters["nodes_per_plan"] =
      benchmark::Counter(static_cast<double>(nav.stats().nodes_expanded) / nav.stats().plans);
  state.counters["path_vertices"] = static_cast<double>(nav.path().size());
}
BENCHMARK(BM_NavigationReplanField)
    ->ArgsProduct({{80, 240}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);

// One control step at 3 m/s on the same map (the loop runs it at 20 Hz or more).
void BM_NavigationControl(benchmark::State& state) {
  ControllerParams p;
  const Raster speed = NavigationMap(200, p);
  Navigator nav(p, RoverFootprint(), {{38, 0}}, 1.5);
  nav.SetSpeedMap(speed);
  nav.MarkDrivenDisc({-38, 0}, 3.5);
  nav.Replan({-38, 0, 0}, 3.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav.Control({-38, 0, 0}, 3.0, 0.05));
  }
}
BENCHMARK(BM_NavigationControl)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace rover

// Every registered method that reads points, through the interface the loop uses, on the
// marscape-like revolutions of UpdateAfterRevolution (arg 2): per revolution, AddPoints
// ("ingest_ms") and then Update and ChangedSpeeds over an 80 m field ("update_ms"), the
// loop's map_ingest and map_update + speed_map stages. Names: BM_Method/<method>.
namespace rover {
namespace {

void MethodRevolution(benchmark::State& state, const MethodInfo* info) {
  MethodContext context;
  const std::unique_ptr<TerrainMethod> method = MakeMethod(*info, context);
  const CellBox field{-200, -200, 200, 200};
  std::vector<SpeedCell> changed;
  for (int k = 0; k < 20; ++k) {  // 2 s of driving first
    method->AddPoints(Revolution(0.3 * k, 0.0, 0.1 * k, false, 0.02));
    method->Update();
    changed.clear();
    method->ChangedSpeeds(field, &changed);
  }
  int k = 20;
  double ingest_s = 0, update_s = 0;
  size_t cells = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::vector<Point> rev = Revolution(0.3 * k, 0.0, 0.1 * k, false, 0.02);
    ++k;
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    method->AddPoints(rev);
    const auto t1 = std::chrono::steady_clock::now();
    method->Update();
    changed.clear();
    method->ChangedSpeeds(field, &changed);
    const auto t2 = std::chrono::steady_clock::now();
    ingest_s += std::chrono::duration<double>(t1 - t0).count();
    update_s += std::chrono::duration<double>(t2 - t1).count();
    cells += changed.size();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["ingest_ms"] = 1e3 * ingest_s / n;
  state.counters["update_ms"] = 1e3 * update_s / n;
  state.counters["speed_cells"] = static_cast<double>(cells) / n;
}

}  // namespace
}  // namespace rover

int main(int argc, char** argv) {
  for (const rover::MethodInfo* info : rover::RegisteredMethods()) {
    if (!info->uses_points) continue;
    benchmark::RegisterBenchmark(("BM_Method/" + info->name).c_str(), rover::MethodRevolution,
                                 info)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
