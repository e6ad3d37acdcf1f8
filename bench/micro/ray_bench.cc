// Micro-benchmark of the LiDAR's ray caster (rover/sim/ray_caster.h) against MuJoCo's mj_ray, on
// the same Marscape-sized scene and the same rays in one run: an 80 m field at 0.05 m
// (1601 x 1601 samples) from sim::Terrain with rolling hills, a hill, a crater and a rock
// field, and one HDL-32E revolution (32 lasers from -30.67 to +10.67 deg, 2170 azimuths, 70 m)
// from the rover's LiDAR site (about 2 m above the ground; the rover, in geom groups 2 and 3,
// is not seen). The scene is rover/sim/scene.h's, as the simulator builds it (world 0), and
// scenarios/marscape.yaml's from the rover's start (world 1).
// Run: build/bin/rover_ray_bench. Counters: rays_per_s; BM_MjRay also casts its rays with the
// caster and reports caster_speedup (mj_ray time / caster time, one thread) and mismatches.
// BM_StepBatch casts one physics step's rays per call, as the closed loop does: threads started
// per call (pooled = 0) against the persistent CastPool (pooled = 1). BM_Physics and
// BM_ClosedLoop drive the rover on scenarios/marscape.yaml: physics steps per second for contact
// heightfields of 0.05, 0.1, 0.15 and 0.2 m (contacts, solver iterations, the chassis's
// vibration), with MuJoCo's wheel collider or rover/sim/wheel_contact.h's, and the real-time factor
// with the full-rate LiDAR. BM_PhysicsOption changes one mjOption setting at a time (tolerance,
// iterations, solver, cone, jacobian, MPR; or the wheel collider) and reports
// MuJoCo's stage timers too (us_collision, us_make, us_solver, us_step per step).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/scenarios/scenario.h"
#include "rover/sim/lidar.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/ray_caster.h"
#include "rover/sim/rover.h"
#include "rover/sim/scene.h"
#include "rover/sim/terrain.h"
#include "rover/sim/wheel_contact.h"

namespace rover::sim {
namespace {

constexpr int kLasers = 32;
constexpr int kFirings = 2170;  // per revolution: 69,440 rays
constexpr double kRange = 70.0;

struct Bench {
  Scene scene;  // rover/sim/scene.h: the ground, the rocks and the rover (geom groups 2 and 3)
  DataPtr d;
  SceneCasterParams params;  // the rover's groups off, as its LiDAR will cast
  std::unique_ptr<SceneCaster> caster;
  double sensor[3] = {0, 0, 0};  // the rover's `lidar` site
  double sensor_height_m = 0;    // above the ground straight below
  std::vector<double> dirs;      // one revolution, firing order (azimuth-major)
};

// world 0: the synthetic Marscape-sized field below (hills, a hill, a crater, a rock field of
// ~700 rocks), the rover at (-5, 0). world 1: scenarios/marscape.yaml as `rover-bench scan`
// builds it (the 0.05 m LiDAR field, the 0.1 m contact field, rock_a and rock_b), the rover
// at the scenario's start (-35, 0).
Bench* MakeMarscape() {
  auto* b = new Bench;
  {
    const scenarios::Scenario s = scenarios::LoadScenario(
        std::filesystem::path(ROVER_SOURCE_DIR) / "scenarios" / "marscape.yaml");
    SceneParams params;
    params.name = s.name;
    params.start_x = s.rover.start_x;
    params.start_y = s.rover.start_y;
    params.start_yaw = s.rover.start_yaw;
    params.physics_resolution = s.physics_resolution;
    b->scene = LoadScene(Terrain(s.terrain), params);
  }
  return b;
}

Bench* MakeSynthetic() {
  auto* b = new Bench;
  {
    TerrainSpec spec;
    spec.size_x = spec.size_y = 80;
    spec.resolution = 0.05;
    spec.hills = true;
    Feature hill;
    hill.type = FeatureType::kHill, hill.name = "summit";
    hill.center_x = 20, hill.center_y = -15, hill.radius = 9, hill.height = 2.5;
    Feature crater;
    crater.type = FeatureType::kCrater, crater.name = "crater";
    crater.center_x = 22, crater.center_y = 13, crater.radius = 7, crater.depth = 1.5;
    crater.rim_height = 0.5;
    Feature field;
    field.type = FeatureType::kRockField, field.name = "rocks";
    field.center_x = 0, field.center_y = 10, field.radius = 12, field.k = 0.08;
    field.min_diameter = 0.1, field.max_diameter = 0.8;
    spec.features = {hill, crater, field};
    SceneParams params;
    params.start_x = -5;
    b->scene = LoadScene(Terrain(spec), params);
  }
  return b;
}

const Bench& World(int which = 0) {
  static Bench* worlds[2] = {nullptr, nullptr};
  Bench*& b = worlds[which == 1 ? 1 : 0];
  if (!b) b = which == 1 ? MakeMarscape() : MakeSynthetic();
  if (!b->caster) {  // the caster, the sensor and the rays of one revolution
    const mjModel* m = b->scene.model.get();
    b->d = MakeData(m);
    mj_forward(m, b->d.get());
    b->params.geomgroup = {1, 1, 0, 0, 0, 1};  // no rover (2, 3), no contact field (4)
    b->caster = std::make_unique<SceneCaster>(m, b->d.get(), b->params);
    const int site = mj_name2id(m, mjOBJ_SITE, "lidar");
    if (site < 0) throw std::runtime_error("the rover has no 'lidar' site");
    std::copy(b->d->site_xpos + 3 * site, b->d->site_xpos + 3 * site + 3, b->sensor);
    const double down[3] = {0, 0, -1};
    b->sensor_height_m = b->caster->Cast(b->sensor, down, 100, nullptr);
    for (int f = 0; f < kFirings; ++f) {
      const double az = 2.0 * std::numbers::pi * f / kFirings;
      for (int l = 0; l < kLasers; ++l) {
        const double el = sim::Hdl32eElevation(l);
        b->dirs.insert(b->dirs.end(),
                       {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)});
      }
    }
  }
  return *b;
}

// One revolution per iteration (world: see World) through SceneCaster::CastBatch on `threads`,
// started per call (pooled = 0) or persistent in a CastPool (pooled = 1).
void BM_SceneCaster(benchmark::State& state) {
  const Bench& b = World(static_cast<int>(state.range(0)));
  const size_t n = b.dirs.size() / 3;
  const int threads = static_cast<int>(state.range(1));
  const bool pooled = state.range(2) != 0;
  std::optional<CastPool> pool;
  if (pooled) pool.emplace(threads);
  std::vector<double> range(n);
  std::vector<int> id(n);
  for (auto _ : state) {
    if (pooled) {
      b.caster->CastBatch(std::span<const double>(b.sensor, 3), b.dirs, kRange, range, id, *pool);
    } else {
      b.caster->CastBatch(std::span<const double>(b.sensor, 3), b.dirs, kRange, range, id,
                          threads);
    }
    benchmark::DoNotOptimize(range.data());
  }
  const auto hits = std::count_if(range.begin(), range.end(), [](double r) { return r >= 0; });
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
  state.counters["hits"] = static_cast<double>(hits);
  state.counters["rays_per_rev"] = static_cast<double>(n);
  state.counters["rocks"] = b.scene.files.num_rocks;
  state.counters["sensor_height_m"] = b.sensor_height_m;
}
BENCHMARK(BM_SceneCaster)
    ->ArgsProduct({{0, 1}, {1, 2}, {0, 1}})
    ->ArgNames({"world", "threads", "pooled"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// What Lidar::Fire casts in the closed loop: one 2 ms physics step's firings at a time (the
// HDL-32E fires 1,388.8 rays per 2 ms; 1,400 here), consecutive slices of the revolution, on
// `threads` threads started per call (pooled = 0, CastBatch's thread-count overload) or
// persistent (pooled = 1, a CastPool, as Lidar keeps one). realtime_factor = rays_per_s over
// the HDL-32E's 694,400 rays/s.
void BM_StepBatch(benchmark::State& state) {
  const Bench& b = World(static_cast<int>(state.range(0)));
  const size_t n = b.dirs.size() / 3;
  constexpr size_t kStepRays = 1400;
  const int threads = static_cast<int>(state.range(1));
  const bool pooled = state.range(2) != 0;
  std::optional<CastPool> pool;
  if (pooled) pool.emplace(threads);
  std::vector<double> range(kStepRays);
  size_t begin = 0;
  int64_t rays = 0;
  for (auto _ : state) {
    const size_t m = std::min(kStepRays, n - begin);
    const auto dirs = std::span<const double>(b.dirs).subspan(3 * begin, 3 * m);
    const auto out = std::span<double>(range).first(m);
    if (pooled) {
      b.caster->CastBatch(std::span<const double>(b.sensor, 3), dirs, kRange, out, {}, *pool);
    } else {
      b.caster->CastBatch(std::span<const double>(b.sensor, 3), dirs, kRange, out, {}, threads);
    }
    benchmark::DoNotOptimize(range.data());
    rays += static_cast<int64_t>(m);
    begin = (begin + m) % n;
  }
  state.SetItemsProcessed(rays);
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(rays) / (10.0 * kFirings * kLasers), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepBatch)
    ->ArgsProduct({{0, 1}, {1, 2}, {0, 1}})
    ->ArgNames({"world", "threads", "pooled"})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// Lidar::Fire as the closed loop calls it: one 2 ms physics step at a time, the sensor turning
// through its revolution at a fixed pose (the marscape start's), with the slerp, the azimuth,
// the range noise and the gathering of the points: against BM_StepBatch (the casting alone, on
// a revolution's rays from the same point) it measures what firing costs beside casting.
void BM_LidarFire(benchmark::State& state) {
  const Bench& b = World(static_cast<int>(state.range(0)));
  sim::LidarParams lp;
  lp.threads = static_cast<int>(state.range(1));
  sim::Lidar lidar(lp);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(b.sensor[0], b.sensor[1], b.sensor[2]);
  constexpr double kStep = 0.002;  // s, the physics step
  std::vector<sim::LidarPoint> points;
  int64_t step = 0;
  const int64_t before = lidar.rays_cast();
  for (auto _ : state) {
    points.clear();
    const double t0 = static_cast<double>(step) * kStep;
    lidar.Fire(*b.caster, t0, t0 + kStep, pose, pose, &points);
    benchmark::DoNotOptimize(points.data());
    step = (step + 1) % 50;  // one revolution
  }
  const auto rays = static_cast<double>(lidar.rays_cast() - before);
  state.SetItemsProcessed(lidar.rays_cast() - before);
  state.counters["rays_per_s"] = benchmark::Counter(rays, benchmark::Counter::kIsRate);
  state.counters["cast_cpu_ns_per_ray"] = rays > 0 ? 1e9 * lidar.cast_cpu_s() / rays : 0.0;
}
BENCHMARK(BM_LidarFire)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->ArgNames({"world", "threads"})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// mj_ray on every 320th ray of the revolution (217 rays: it needs ~10 ms a ray here), and the
// caster on the same rays, one thread each.
void BM_MjRay(benchmark::State& state) {
  const Bench& b = World(static_cast<int>(state.range(0)));
  const size_t n = b.dirs.size() / 3;
  std::vector<size_t> picks;
  for (size_t i = 0; i < n; i += 320) picks.push_back(i);
  std::vector<double> want(picks.size()), got(picks.size());
  std::vector<int> want_id(picks.size()), got_id(picks.size());
  double mj_seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t k = 0; k < picks.size(); ++k) {
      const double r = mj_ray(b.scene.model.get(), b.d.get(), b.sensor, &b.dirs[3 * picks[k]],
                              b.params.geomgroup.data(), 1, -1, &want_id[k]);
      want[k] = r <= kRange ? r : -1;
      if (want[k] < 0) want_id[k] = -1;
    }
    mj_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  // The caster on the same rays, repeated for a measurable time.
  int repeats = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double caster_seconds = 0;
  while (caster_seconds < 0.2) {
    for (size_t k = 0; k < picks.size(); ++k) {
      got[k] = b.caster->Cast(b.sensor, &b.dirs[3 * picks[k]], kRange, &got_id[k]);
    }
    ++repeats;
    caster_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  int mismatches = 0;
  for (size_t k = 0; k < picks.size(); ++k) {
    const bool same = (want[k] < 0) == (got[k] < 0) &&
                      (want[k] < 0 || std::abs(want[k] - got[k]) <= 1e-6) &&
                      want_id[k] == got_id[k];
    mismatches += !same;
  }
  const double mj_rate = static_cast<double>(state.iterations() * picks.size()) / mj_seconds;
  const double caster_rate = static_cast<double>(repeats * picks.size()) / caster_seconds;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * picks.size()));
  state.counters["rays_per_s"] = mj_rate;
  state.counters["caster_rays_per_s"] = caster_rate;
  state.counters["caster_speedup"] = caster_rate / mj_rate;
  state.counters["mismatches"] = mismatches;
  state.counters["rays"] = static_cast<double>(picks.size());
}
BENCHMARK(BM_MjRay)
    ->ArgName("world")
    ->Arg(0)
    ->Arg(1)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// scenarios/marscape.yaml as rover-bench builds it (the LiDAR's field at the terrain's 0.05 m),
// with the contact heightfield at physics_mm / 1000 m (50 = the one field does both), the rover
// placed at (-20, 0) heading east: in 12 s at 2 m/s it crosses the `uneven` bumps (x -11 to -5)
// and reaches rock_a.
struct Marscape {
  Scene scene;
  std::unique_ptr<SceneCaster> caster;  // the rover and the contact field unseen
};

const Marscape& MarscapeWorld(int physics_mm) {
  static std::map<int, std::unique_ptr<Marscape>> worlds;
  std::unique_ptr<Marscape>& w = worlds[physics_mm];
  if (!w) {
    w = std::make_unique<Marscape>();
    const scenarios::Scenario s = scenarios::LoadScenario(
        std::filesystem::path(ROVER_SOURCE_DIR) / "scenarios" / "marscape.yaml");
    SceneParams params;
    params.name = s.name;
    params.start_x = -20;
    params.physics_resolution = physics_mm / 1000.0;
    params.wheel_contact = false;  // MuJoCo's collider; RunLoop switches a copy
    w->scene = LoadScene(Terrain(s.terrain), params);
    SceneCasterParams cp;
    cp.geomgroup = {1, 1, 0, 0, 0, 1};
    w->caster = std::make_unique<SceneCaster>(w->scene.model.get(), nullptr, cp);
  }
  return *w;
}

constexpr int kLoopSteps = 6000;  // 12 s of simulated time at MuJoCo's 2 ms

// One physics setting as BM_PhysicsOption varies it: a change to the model's mjOption, or the
// wheels' collider (rover/sim/wheel_contact.h).
struct PhysicsOption {
  const char* name;
  void (*apply)(mjOption& o);
  bool wheel_contact = false;
};
const PhysicsOption kPhysicsOptions[] = {
    {"model", [](mjOption&) {}},
    {"wheel_contact=analytic", [](mjOption&) {}, true},
    {"tolerance=1e-8", [](mjOption& o) { o.tolerance = 1e-8; }},
    {"tolerance=1e-6", [](mjOption& o) { o.tolerance = 1e-6; }},
    {"iterations=10", [](mjOption& o) { o.iterations = 10; }},
    {"iterations=5", [](mjOption& o) { o.iterations = 5; }},
    {"solver=CG", [](mjOption& o) { o.solver = mjSOL_CG; }},
    {"solver=PGS", [](mjOption& o) { o.solver = mjSOL_PGS; }},
    {"cone=elliptic", [](mjOption& o) { o.cone = mjCONE_ELLIPTIC; }},
    {"jacobian=sparse", [](mjOption& o) { o.jacobian = mjJAC_SPARSE; }},
    {"mpr_tolerance=1e-4", [](mjOption& o) { o.mpr_tolerance = 1e-4; }},
    {"mpr_iterations=10", [](mjOption& o) { o.mpr_iterations = 10; }},
    {"tolerance=1e-8,iterations=10", [](mjOption& o) { o.tolerance = 1e-8; o.iterations = 10; }},
};
constexpr int kNumPhysicsOptions = sizeof(kPhysicsOptions) / sizeof(kPhysicsOptions[0]);

// MuJoCo's stage timers (mjData.timer), fed by this clock when BM_PhysicsOption sets mjcb_time.
mjtNum SteadyMicroseconds() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The rover settled for 0.5 s, then driving at 2 m/s: one mj_step (+ contact bookkeeping) per
// iteration, and with lidar_threads > 0 also the HDL-32E's firings of that step (Lidar::Fire
// on a CastPool of that many threads), as the closed loop runs them. realtime_factor =
// simulated time / wall time. `option` (an index into kPhysicsOptions) changes a copy of the
// scene's model first.

void RunLoop(benchmark::State& state, int physics_mm, int lidar_threads, int option = 0,
             bool wheel_contact = false) {
  const Marscape& w = MarscapeWorld(physics_mm);
  ModelPtr copy(mj_copyModel(nullptr, w.scene.model.get()));
  kPhysicsOptions[option].apply(copy->opt);
  SetWheelContact(copy.get(), wheel_contact || kPhysicsOptions[option].wheel_contact);
  const mjModel* m = copy.get();
  DataPtr d = MakeData(m);
  Rover rover(m);
  rover.SetCommand(d.get(), 0.0, 0.0);
  for (int k = 0; k < 250; ++k) rover.Step(d.get());
  std::optional<Lidar> lidar;
  if (lidar_threads > 0) {
    LidarParams lp;
    lp.threads = lidar_threads;
    lidar.emplace(lp);
  }
  std::vector<LidarPoint> points;
  Eigen::Isometry3d before = rover.LidarPose(d.get());
  int64_t steps = 0, sum_ncon = 0, sum_nefc = 0, sum_iter = 0;
  int max_ncon = 0;
  // The closed loop's vibration measure: the chassis's vertical velocity every 10 ms, differenced.
  double last_vz = d->qvel[2], vib_sum = 0;
  int64_t vib_n = 0;
  for (mjTimerStat& t : d->timer) t = {0, 0};
  for (auto _ : state) {
    rover.SetCommand(d.get(), 2.0, 0.0);
    const double t0 = d->time;
    if (rover.Step(d.get()).diverged) {
      state.SkipWithError("diverged");
      break;
    }
    max_ncon = std::max(max_ncon, d->ncon);
    sum_ncon += d->ncon;
    sum_nefc += d->nefc;
    sum_iter += d->solver_iter;
    if (steps % 5 == 4) {
      const double a = (d->qvel[2] - last_vz) / (5 * m->opt.timestep);
      last_vz = d->qvel[2];
      vib_sum += a * a;
      ++vib_n;
    }
    if (lidar) {
      const Eigen::Isometry3d after = rover.LidarPose(d.get());
      points.clear();
      lidar->Fire(*w.caster, t0, d->time, before, after, &points);
      before = after;
    }
    ++steps;
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(steps) * m->opt.timestep, benchmark::Counter::kIsRate);
  const ChassisPose end = rover.Pose(d.get());
  state.counters["x_end_m"] = end.x;
  state.counters["y_end_mm"] = 1000 * end.y;
  state.counters["max_pitch_deg"] = rover.outcome().max_abs_pitch * 180 / std::numbers::pi;
  state.counters["max_ncon"] = max_ncon;
  state.counters["vibration_rms"] = vib_n > 0 ? std::sqrt(vib_sum / vib_n) : 0.0;
  const double n = std::max<int64_t>(1, steps);
  state.counters["mean_ncon"] = sum_ncon / n;
  state.counters["mean_nefc"] = sum_nefc / n;
  state.counters["mean_iter"] = sum_iter / n;
  state.counters["collisions"] = rover.outcome().collisions;
  state.counters["physics_cols"] =
      w.scene.files.physics_nrow > 0 ? w.scene.files.physics_ncol : w.scene.files.ncol;
  if (lidar) state.counters["lidar_rays"] = static_cast<double>(lidar->rays_cast());
  if (mjcb_time) {
    // Microseconds per step in MuJoCo's stages (wall clock).
    state.counters["us_step"] = d->timer[mjTIMER_STEP].duration / n;
    state.counters["us_collision"] = d->timer[mjTIMER_POS_COLLISION].duration / n;
    state.counters["us_make"] = d->timer[mjTIMER_POS_MAKE].duration / n;
    state.counters["us_solver"] = d->timer[mjTIMER_CONSTRAINT].duration / n;
  }
}

// Physics alone (no LiDAR): steps per second for a contact field at physics_mm, the wheels on it
// by MuJoCo's collider (wheel_contact = 0) or rover/sim/wheel_contact.h's (1).
void BM_Physics(benchmark::State& state) {
  RunLoop(state, static_cast<int>(state.range(0)), 0, 0, state.range(1) != 0);
}
BENCHMARK(BM_Physics)
    ->ArgsProduct({{50, 100, 150, 200}, {0, 1}})
    ->ArgNames({"physics_mm", "wheel_contact"})
    ->Iterations(kLoopSteps)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// Physics alone on the default 0.1 m contact field (and 0.15 m, 0.2 m), one mjOption setting
// changed per run (kPhysicsOptions): what each solver setting costs. Name it with
// --benchmark_filter=BM_PhysicsOption; with --benchmark_repetitions=N
// --benchmark_enable_random_interleaving=true the settings share the machine's noise.
void BM_PhysicsOption(benchmark::State& state) {
  const int option = static_cast<int>(state.range(1));
  state.SetLabel(kPhysicsOptions[option].name);
  mjcb_time = SteadyMicroseconds;
  RunLoop(state, static_cast<int>(state.range(0)), 0, option);
  mjcb_time = nullptr;
}
BENCHMARK(BM_PhysicsOption)
    ->ArgsProduct({{100, 150, 200}, benchmark::CreateDenseRange(0, kNumPhysicsOptions - 1, 1)})
    ->ArgNames({"physics_mm", "option"})
    ->Iterations(kLoopSteps)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// The closed loop's simulator side: physics and the full-rate HDL-32E.
void BM_ClosedLoop(benchmark::State& state) {
  RunLoop(state, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
}
BENCHMARK(BM_ClosedLoop)
    ->ArgsProduct({{50, 100, 200}, {1, 2}})
    ->ArgNames({"physics_mm", "lidar_threads"})
    ->Iterations(kLoopSteps)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace rover::sim

BENCHMARK_MAIN();
