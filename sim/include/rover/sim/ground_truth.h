// Ground truth (docs/algorithms.md §8): per map cell, the hazard / rough / smooth class and
// a continuous severity, computed from the exact scene geometry (never from what a method
// sees). Bench only: the methods never read it, except the `oracle` method which is its map.
//
// Definitions (docs/algorithms.md#ground-truth, with the choices left open resolved here):
// - Sample lattice: the true surface is sampled at the points ((a + 0.5) h, (b + 0.5) h) for
//   all integers a, b, with h = cell_size / m and m = ceil(cell_size / h_max) (so m >= 4),
//   h_max = min(surface resolution, cell_size / 4, params.max_sample_spacing if > 0)
//   [resolved: the lattice is aligned with the map grid, so every cell holds exactly m x m
//   samples, at the centres of its m x m sub-cells, and no sample lies on a cell boundary].
// - True surface: Terrain::SurfaceHeight (the heightfield's continuous ground, or a rock's top
//   where higher: rocks included).
// - Window W of cell (i, j) (footprint [i cs, (i + 1) cs) x [j cs, (j + 1) cs), the half-open
//   convention of grid_index.h): the lattice samples whose Euclidean distance to the
//   footprint is <= wheel_radius, i.e. those inside the footprint dilated by a disc of the
//   wheel radius (a square with rounded corners) [resolved: "the cells within 0.35 m of the
//   cell's centre footprint" read as the samples within 0.35 m of the cell's footprint]. With
//   the defaults (0.2 m cells, 0.05 m samples) W holds 284 samples.
// - Plane: z = A u + B v + C, the least-squares fit (vertical errors) over W's samples, u, v
//   relative to the cell centre. W is symmetric about the cell centre, so the normal
//   equations are diagonal: A = sum(u z) / sum(u^2), B = sum(v z) / sum(v^2), C = mean(z),
//   which is the exact least-squares solution (no prefix sums, no cancellation).
// - Residual r = z - (A u + B v + C) at W's samples. step = max(r) - min(r) (m);
//   slope = atan(sqrt(A^2 + B^2)), the plane's angle to the horizontal (degrees in the
//   layer); rms = sqrt(mean(r^2)) (m).
// - slope_limit = min(roll_limit, pitch_limit) [resolved: the plane's own tilt, in whatever
//   direction, against the tighter limit, since the rover may cross a cell in any heading].
// - hazard = step > obstacle_height or slope > slope_limit (strict);
//   rough = not hazard and rms > rough_rms (strict); smooth otherwise.
//   class = 0 smooth, 1 rough, 2 hazard.
// - severity = max(step / obstacle_height, slope / slope_limit, rms / severity_rms_scale).
// - Unknown (NaN in every layer): a cell whose window reaches outside the terrain's extent
//   [-size_x / 2, size_x / 2] x [-size_y / 2, size_y / 2] (the simulated world has no ground
//   there) [resolved]. The SurfaceFunction overload has no extent: every cell is known.
//
// Cost: one surface evaluation per lattice sample over the box (rocks rasterized onto the
// lattice from Terrain::rocks(), so the rock count does not multiply the sample count) and
// two passes over each window; rows are split across `threads` std::threads.
#ifndef ROVER_SIM_GROUND_TRUTH_H_
#define ROVER_SIM_GROUND_TRUTH_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <numbers>

#include "rover/core/units.h"
#include "rover/core/grid_index.h"
#include "rover/core/raster.h"
#include "rover/sim/terrain.h"

namespace rover::sim {

// Defaults are §8's (and the rover limits of the scenario format).
struct GroundTruthParams {
  double wheel_radius = 0.35;    // m, (0, 10]: the window reaches this far beyond the cell
  double obstacle_height = 0.3;  // m, (0, 10]: step above this is a hazard
  double roll_limit = 30.0 * kRadiansPerDegree;  // rad, (0, pi/2)
  double pitch_limit = 30.0 * kRadiansPerDegree;  // rad, (0, pi/2)
  double rough_rms = 0.03;           // m, (0, 10]: rms above this is rough (if not hazard)
  double severity_rms_scale = 0.06;  // m, (0, 10]: rms / this is the rms term of severity
  // m, >= 0: a further cap on the sample spacing; 0 = only §8's
  // min(surface resolution, cell_size / 4).
  double max_sample_spacing = 0.0;
  int threads = 2;  // [1, 256] std::threads
};

// Throws std::invalid_argument naming the parameter, its value and the valid range.
void ValidateGroundTruthParams(const GroundTruthParams& params);

enum class TruthClass : int { kSmooth = 0, kRough = 1, kHazard = 2 };

// Every raster covers the requested box at the requested cell size, north-up (raster.h).
struct GroundTruth {
  Raster hazard;         // 1 hazard, 0 not
  Raster rough;          // 1 rough (and not hazard), 0 not
  Raster terrain_class;  // TruthClass as 0, 1, 2 ("class")
  Raster severity;       // continuous, >= 0
  Raster step;           // m
  Raster slope;          // deg
  Raster rms;            // m
  // The same step (m), slope (deg) and rms (m) in double precision, same layout (rasters
  // store float).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> step_m, slope_deg, rms_m;
  double sample_spacing = 0.0;  // m, the lattice spacing h used
  int64_t window_samples = 0;   // samples in every window
};

// A true surface z = f(x, y) defined everywhere, m; must be safe to call from several threads.
using SurfaceFunction = std::function<double(double x, double y)>;

// The sample spacing h the definitions above give.
double GroundTruthSampleSpacing(double surface_resolution, double cell_size,
                                const GroundTruthParams& params);

// Ground truth over `box` from the terrain's exact geometry (rocks included). Throws
// std::invalid_argument on bad params or cell_size <= 0; an empty box gives empty rasters.
GroundTruth ComputeGroundTruth(const Terrain& terrain, const CellBox& box, double cell_size,
                               const GroundTruthParams& params = {});

// The same over an analytic surface of the given resolution (m, its finest detail).
GroundTruth ComputeGroundTruth(const SurfaceFunction& surface, double surface_resolution,
                               const CellBox& box, double cell_size,
                               const GroundTruthParams& params = {});

}  // namespace rover::sim

#endif  // ROVER_SIM_GROUND_TRUTH_H_
