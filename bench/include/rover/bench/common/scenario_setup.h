// What every simulating subcommand builds from a scenario the same way: the scene's
// parameters, the LiDAR's, what the LiDAR sees, the map cells of the field and the ground
// truth's parameters. One place, so that `terrain`, `scene`, `scan` and `run` agree.
#ifndef ROVER_BENCH_COMMON_SCENARIO_SETUP_H_
#define ROVER_BENCH_COMMON_SCENARIO_SETUP_H_

#include "rover/core/grid_index.h"
#include "rover/core/terrain_method.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/ground_truth.h"
#include "rover/sim/lidar.h"
#include "rover/sim/ray_caster.h"
#include "rover/sim/scene.h"

namespace rover::bench {

// The scene of the scenario: its name, the rover at its start pose, the contact field's
// resolution (the LiDAR's field is the terrain's own).
sim::SceneParams SceneParamsFor(const scenarios::Scenario& s);

// The HDL-32E of the scenario (rate, range, noise, the scenario's seed); `threads` cast.
sim::LidarParams LidarParamsFor(const scenarios::Scenario& s, int threads = 2);

// What the rover's LiDAR sees: the world (groups 0, 1 and 5), not the rover's own geoms
// (groups 2 and 3) nor the contact heightfield (group 4, transparent, which is what hides a
// heightfield from rays).
sim::SceneCasterParams LidarCasterParams();

// The map cells covering the field (centred on the origin) at `cell_size`.
CellBox FieldCells(const sim::TerrainSpec& spec, double cell_size);

// Ground truth (docs/algorithms.md §8) judged against the rover's limits.
sim::GroundTruthParams TruthParamsFor(const scenarios::Scenario& s);

// What `method` is built from in the scenario: the grid, the standing map and pta sections,
// the controller, the method's own section and, when the method needs it, the truth's hazard
// and severity (`truth` may be null for a method that does not).
MethodContext MethodContextFor(const scenarios::Scenario& s, const MethodInfo& method,
                               const sim::GroundTruth* truth);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_SCENARIO_SETUP_H_
