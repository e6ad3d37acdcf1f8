// Marscape-like terrain: a deterministic generator of the feature types of scenarios/FORMAT.md's
// scenario format (hills, hill, crater, bumps, rough_slope, step, rock, rock_field) and an
// exact geometry query (true surface height anywhere, rocks included).
//
// Everything but rocks is a continuous height function z = ground(x, y) (the heightfield);
// rocks are solids standing on it. Heights in metres, world frame x east, y north, z up; the
// terrain covers `size` centred on the origin.
//
// This part of sim/ does not depend on MuJoCo, so offline tools (the example DEM, ground
// truth) use it directly.
#ifndef ROVER_SIM_TERRAIN_H_
#define ROVER_SIM_TERRAIN_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rover/core/raster.h"

namespace rover::sim {

enum class FeatureType { kHill, kCrater, kBumps, kRoughSlope, kStep, kRock, kRockField };

enum class RockShape { kBox, kEllipsoid };

// One terrain feature. Which fields matter depends on the type (see each type's comment in
// terrain.cc and the scenario format); features apply in order, each adding to the ground.
struct Feature {
  FeatureType type = FeatureType::kHill;
  std::string name;            // labels the region in results
  double center_x = 0, center_y = 0;
  double radius = 0;           // m: hill, crater, rock_field
  double height = 0;           // m: hill, bumps (peak to trough), step, rock
  double depth = 0;            // m: crater
  double rim_height = 0;       // m: crater
  double size_x = 0, size_y = 0;  // m: bumps, rough_slope, step (footprint); rock (length, width)
  double wavelength = 0;       // m: bumps
  double slope_deg = 0;        // deg: rough_slope
  double roughness = 0;        // m RMS: rough_slope
  double yaw_deg = 0;          // deg: rough_slope (direction of rise), step, rock
  double k = 0;                // rock_field: Golombek-Rapp rock area fraction
  double min_diameter = 0.1, max_diameter = 1.0;  // m: rock_field
  RockShape shape = RockShape::kBox;              // rock
};

// A base of heights given at posts on a regular grid (a DEM's crop, read by the scenario
// reader), interpolated bilinearly between them: at a post the ground is exactly the post's
// height minus `datum`. Post (row r, column c) is at x = west + c dx, y = north - r dy.
struct HeightPosts {
  double west = 0, north = 0;  // m, the x of column 0's posts and the y of row 0's
  double dx = 0, dy = 0;       // m, > 0: the spacing of the columns (east) and rows (south)
  RasterValues heights;        // m, rows x cols, at least 2 x 2, finite; row 0 northernmost
  double datum = 0;            // m, subtracted from every height

  // The base height at (x, y): bilinear between the four posts around it; beyond the outer
  // posts, that of the nearest point on their edge.
  double HeightAt(double x, double y) const;
};

struct TerrainSpec {
  double size_x = 80, size_y = 80;  // m, centred on the origin
  double resolution = 0.05;         // m, heightfield sample spacing
  bool hills = false;               // base: rolling hills (else flat at 0, or `posts`)
  double hills_amplitude = 1.0;     // m
  double hills_wavelength = 25.0;   // m
  // Base: a DEM's posts (shared: the terrain and its copies only read them); null: hills or
  // flat. Not with hills.
  std::shared_ptr<const HeightPosts> posts;
  std::vector<Feature> features;
  uint64_t seed = 7;                // every random draw derives from it
};

// A rock as a solid: its footprint (length x width, rotated by yaw) stands on the ground and
// its top is `height` above the ground at its centre.
struct Rock {
  std::string name;  // the feature's name (rock fields: "<field>/<k>")
  double x = 0, y = 0, yaw = 0;     // m, m, rad
  double length = 0, width = 0, height = 0;
  double base_z = 0;                // ground height at the centre
  RockShape shape = RockShape::kBox;
};

// The axis-aligned box a named feature occupies, for labels and per-feature scores.
struct FeatureExtent {
  std::string name;
  FeatureType type;
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
};

// The most rocks a rock field `f` can have (the expected count of each 1 cm diameter bin rounded
// up, summed), known before any is placed: what a scenario reader checks against the memory
// limit.
double MostRocksOfField(const Feature& f);

class Terrain {
 public:
  // Deterministic in spec (seed included). Throws std::invalid_argument on a bad feature.
  explicit Terrain(TerrainSpec spec);

  const TerrainSpec& spec() const { return spec_; }
  // The ground (everything but rocks) at any point: the heightfield's continuous surface.
  double GroundHeight(double x, double y) const;
  // The true surface: the ground or the top of a rock, whichever is higher.
  double SurfaceHeight(double x, double y) const;
  const std::vector<Rock>& rocks() const { return rocks_; }
  const std::vector<FeatureExtent>& extents() const { return extents_; }

  // The surface sampled at pixel centres over the terrain, north-up (row 0 = largest y), with
  // or without rocks. cols = size_x / resolution, rows = size_y / resolution.
  RasterValues Sample(bool with_rocks) const;

 private:
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  struct Shape {     // per feature, for FeatureHeight
    double cos_yaw;  // of the feature's yaw (0 for bumps)
    double sin_yaw;
    double rise;     // m, a rough slope's rise
    double zero_r2;  // m^2: from the centre beyond this the feature adds exactly 0
  };
  double FeatureHeight(const Feature& f, size_t index, double x, double y) const;
  double RockTop(const Rock& r, double x, double y) const;  // -inf outside the rock
  void PlaceRockField(const Feature& f, size_t index);

  TerrainSpec spec_;
  std::vector<Rock> rocks_;
  std::vector<FeatureExtent> extents_;
  std::vector<std::vector<Wave>> noise_;  // per feature (rough_slope roughness)
  std::vector<Shape> shapes_;             // per feature
  double hills_phase_[4] = {0, 0, 0, 0};
};

}  // namespace rover::sim

#endif  // ROVER_SIM_TERRAIN_H_
