#include "rover/bench/cli/scan_command.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "rover/bench/common/output_dir.h"
#include "rover/bench/common/scenario_setup.h"
#include "rover/bench/io/point_cloud.h"
#include "rover/bench/version.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/lidar.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/scene.h"

namespace rover::bench {

int RunScan(const ScanOptions& o) {
  if (o.out.empty()) throw InputError("scan: --out DIR is required");
  if (o.revolutions < 1 || o.revolutions > 100) {
    throw InputError("--revolutions " + std::to_string(o.revolutions) +
                     ": expected 1 to 100 revolutions");
  }
  if (o.frame != "world" && o.frame != "sensor") {
    throw InputError("--frame " + o.frame + ": expected world or sensor");
  }
  const scenarios::Scenario s = scenarios::LoadScenario(o.scenario, o.sets, o.seed);
  const sim::Terrain terrain(s.terrain);
  sim::Scene scene = sim::LoadScene(terrain, SceneParamsFor(s));
  const mjModel* m = scene.model.get();
  sim::DataPtr d = sim::MakeData(m);
  sim::Rover& rover = *scene.rover;

  // Settle: standing still until the suspension is at rest.
  rover.SetCommand(d.get(), 0.0, 0.0);
  const int settle_steps = static_cast<int>(std::lround(o.settle_s / m->opt.timestep));
  for (int k = 0; k < settle_steps; ++k) {
    if (rover.Step(d.get()).diverged) throw std::runtime_error("the simulation diverged");
  }

  const sim::SceneCaster caster(m, d.get(), LidarCasterParams());
  const sim::LidarParams lidar_params = LidarParamsFor(s);
  sim::Lidar lidar(lidar_params);

  const Eigen::Isometry3d start_pose = rover.LidarPose(d.get());
  const double t_start = d->time;
  const double duration = o.revolutions / s.lidar.rate_hz;
  std::vector<sim::LidarPoint> points;
  double cast_s = 0.0;
  Eigen::Isometry3d before = start_pose;
  while (d->time - t_start < duration - 1e-12) {
    const double t0 = d->time - t_start;
    if (rover.Step(d.get()).diverged) throw std::runtime_error("the simulation diverged");
    const double t1 = std::min(d->time - t_start, duration);
    const Eigen::Isometry3d after = rover.LidarPose(d.get());
    const auto c0 = std::chrono::steady_clock::now();
    lidar.Fire(caster, t0, t1, before, after, &points);
    cast_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    before = after;
  }

  const Eigen::Isometry3d to_frame =
      o.frame == "sensor" ? start_pose.inverse() : Eigen::Isometry3d::Identity();
  std::vector<PcdPoint> pcd;
  pcd.reserve(points.size());
  for (const sim::LidarPoint& p : points) {
    const Eigen::Vector3d q = to_frame * Eigen::Vector3d(p.x, p.y, p.z);
    // Intensity is not simulated: 0 for every return.
    pcd.push_back({static_cast<float>(q.x()), static_cast<float>(q.y()),
                   static_cast<float>(q.z()), 0.0f, p.ring, p.t});
  }
  const Eigen::Quaterniond qv(start_pose.rotation());
  PcdViewpoint viewpoint;
  if (o.frame == "world") {
    viewpoint = {start_pose.translation().x(), start_pose.translation().y(),
                 start_pose.translation().z(), qv.w(), qv.x(), qv.y(), qv.z()};
  }

  StagedOutput out(o.out);
  WritePcd(out.Path("scan.pcd"), pcd, viewpoint);
  nlohmann::json j;
  j["scenario"] = s.name;
  j["seed"] = s.seed;
  j["frame"] = o.frame;
  j["revolutions"] = o.revolutions;
  j["settle_s"] = o.settle_s;
  j["sensor_pose"] = {{"position", {start_pose.translation().x(), start_pose.translation().y(),
                                    start_pose.translation().z()}},
                      {"quaternion_wxyz", {qv.w(), qv.x(), qv.y(), qv.z()}}};
  j["rays_cast"] = lidar.rays_cast();
  j["hits"] = lidar.hits();
  j["rays_per_s"] = cast_s > 0 ? static_cast<double>(lidar.rays_cast()) / cast_s : 0.0;
  j["realtime_factor_of_casting"] =
      cast_s > 0 ? (static_cast<double>(lidar.rays_cast()) / cast_s) /
                       (s.lidar.rate_hz * lidar_params.firings_per_revolution * sim::kHdl32eLasers)
                 : 0.0;
  j["version"] = ROVER_BENCH_VERSION;
  j["command"] = o.command_line;
  j["scenario_expanded"] = scenarios::ExpandedJson(s);
  {
    std::ofstream f(out.Path("scan.json"));
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write scan.json in " + o.out.string());
  }
  out.Commit();
  if (!o.quiet) {
    std::cout << "scan: " << s.name << ", " << o.revolutions << " revolution(s), "
              << lidar.rays_cast() << " rays, " << lidar.hits() << " points -> "
              << (o.out / "scan.pcd").string() << "\n";
  }
  return 0;
}

}  // namespace rover::bench
