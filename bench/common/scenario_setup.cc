#include "rover/bench/common/scenario_setup.h"

#include <cmath>
#include <stdexcept>

namespace rover::bench {

sim::SceneParams SceneParamsFor(const scenarios::Scenario& s) {
  sim::SceneParams p;
  p.name = s.name;
  p.start_x = s.rover.start_x;
  p.start_y = s.rover.start_y;
  p.start_yaw = s.rover.start_yaw;
  p.physics_resolution = s.physics_resolution;
  if (s.wheel_contact) p.wheel_contact = *s.wheel_contact;  // else SceneParams' default
  return p;
}

sim::LidarParams LidarParamsFor(const scenarios::Scenario& s, int threads) {
  sim::LidarParams p;
  p.rate_hz = s.lidar.rate_hz;
  p.max_range = s.lidar.max_range;
  p.range_noise = s.lidar.range_noise;
  p.seed = s.seed;
  p.threads = threads;
  return p;
}

sim::SceneCasterParams LidarCasterParams() {
  sim::SceneCasterParams p;
  p.geomgroup = {1, 1, 0, 0, 0, 1};
  return p;
}

CellBox FieldCells(const sim::TerrainSpec& spec, double cell_size) {
  return {std::llround(-0.5 * spec.size_x / cell_size),
          std::llround(-0.5 * spec.size_y / cell_size),
          std::llround(0.5 * spec.size_x / cell_size), std::llround(0.5 * spec.size_y / cell_size)};
}

sim::GroundTruthParams TruthParamsFor(const scenarios::Scenario& s) {
  sim::GroundTruthParams p;
  p.obstacle_height = s.rover.obstacle_height;
  p.roll_limit = s.rover.roll_limit;
  p.pitch_limit = s.rover.pitch_limit;
  return p;
}

MethodContext MethodContextFor(const scenarios::Scenario& s, const MethodInfo& method,
                               const sim::GroundTruth* truth) {
  MethodContext c;
  c.map = s.map;
  c.pta = s.pta;
  c.controller = s.controller;
  if (const auto it = s.method_params.find(method.section); it != s.method_params.end()) {
    c.params = it->second;
  }
  if (method.needs_truth) {
    if (truth == nullptr) {
      throw std::logic_error("method " + method.name + " needs the ground truth");
    }
    c.truth_hazard = truth->hazard;
    c.truth_severity = truth->severity;
  }
  return c;
}

}  // namespace rover::bench
