// Writes the shipped example DEM: a 40 m x 30 m Marscape-like patch at 5 cm with the paper's
// Table I features (rough hillside, uneven terrain, hill summit, crater wall, two 0.4572 m
// rocks) plus a grid-aligned ledge, an unaligned ledge and a rock field, as a 16-bit PNG
// (height = value * 0.001 m) and the features' boxes as JSON for `rover-bench map --features`.
//
//   build/bin/example_dem results/map_example/marscape_patch
#include <cmath>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "rover/bench/report/regions.h"
#include "rover/sim/terrain.h"

namespace {

using rover::sim::Feature;
using rover::sim::FeatureType;

rover::sim::TerrainSpec ExampleSpec() {
  rover::sim::TerrainSpec spec;
  spec.size_x = 40;
  spec.size_y = 30;
  spec.resolution = 0.05;
  spec.hills = true;
  spec.hills_amplitude = 0.4;
  spec.hills_wavelength = 25;
  spec.seed = 7;
  auto add = [&](Feature f) { spec.features.push_back(f); };
  Feature f;
  f = {};
  f.type = FeatureType::kRoughSlope, f.name = "1_rough_hillside";
  f.center_x = 10, f.center_y = -8, f.size_x = 10, f.size_y = 8, f.slope_deg = 15;
  f.roughness = 0.06;
  add(f);
  f = {};
  f.type = FeatureType::kBumps, f.name = "2_uneven";
  f.center_x = -12, f.center_y = 8, f.size_x = 7, f.size_y = 7, f.height = 0.15;
  f.wavelength = 0.6;
  add(f);
  f = {};
  f.type = FeatureType::kHill, f.name = "3_summit";
  f.center_x = 12, f.center_y = 8, f.radius = 9, f.height = 2.5;
  add(f);
  f = {};
  f.type = FeatureType::kCrater, f.name = "4_crater";
  f.center_x = -3, f.center_y = -6.5, f.radius = 6, f.depth = 0.8, f.rim_height = 0.3;
  add(f);
  f = {};
  f.type = FeatureType::kStep, f.name = "ledge_aligned";
  f.center_x = -14, f.center_y = -9, f.size_x = 6, f.size_y = 3.2, f.height = 0.35;
  add(f);
  f = {};
  f.type = FeatureType::kStep, f.name = "ledge_30deg";
  f.center_x = -15, f.center_y = 0, f.size_x = 4, f.size_y = 2.5, f.height = 0.35;
  f.yaw_deg = 30;
  add(f);
  f = {};
  f.type = FeatureType::kRock, f.name = "5_rock_a";
  f.center_x = 1.3, f.center_y = 6.1, f.size_x = 0.6, f.size_y = 0.6, f.height = 0.4572;
  f.yaw_deg = 20;
  add(f);
  f.name = "5_rock_b", f.center_x = 3.4, f.center_y = 5.0, f.yaw_deg = -35;
  add(f);
  f = {};
  f.type = FeatureType::kRockField, f.name = "rockyard";
  f.center_x = 3, f.center_y = -0.5, f.radius = 3.5, f.k = 0.08, f.min_diameter = 0.1;
  f.max_diameter = 0.8;
  add(f);
  return spec;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: example_dem OUT_PREFIX   (writes OUT_PREFIX.png, "
                 "OUT_PREFIX.features.json)\n";
    return 2;
  }
  const std::string prefix = argv[1];
  const rover::sim::Terrain terrain(ExampleSpec());
  const rover::RasterValues z = terrain.Sample(/*with_rocks=*/true);
  // 16-bit counts of 1 mm above a datum 10 m below the terrain's zero.
  cv::Mat png(static_cast<int>(z.rows()), static_cast<int>(z.cols()), CV_16UC1);
  for (int r = 0; r < png.rows; ++r) {
    for (int c = 0; c < png.cols; ++c) {
      png.at<uint16_t>(r, c) = static_cast<uint16_t>(std::lround((z(r, c) + 10.0) * 1000.0));
    }
  }
  if (!cv::imwrite(prefix + ".png", png)) {
    std::cerr << "example_dem: cannot write " << prefix << ".png\n";
    return 3;
  }
  // Feature boxes in the DEM's frame (lower-left corner at the origin), as `map` sees them.
  const double ox = 0.5 * terrain.spec().size_x, oy = 0.5 * terrain.spec().size_y;
  std::vector<rover::bench::Region> regions;
  for (const auto& e : terrain.extents()) {
    regions.push_back({e.name, e.x_min + ox, e.y_min + oy, e.x_max + ox, e.y_max + oy});
  }
  rover::bench::WriteRegions(prefix + ".features.json", regions);
  std::cout << "example_dem: " << png.cols << " x " << png.rows << " px at "
            << terrain.spec().resolution << " m, " << terrain.rocks().size() << " rocks -> "
            << prefix << ".png\n";
  return 0;
}
