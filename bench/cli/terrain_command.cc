#include "rover/bench/cli/terrain_command.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "rover/bench/common/output_dir.h"
#include "rover/bench/common/scenario_setup.h"
#include "rover/bench/io/raster_io.h"
#include "rover/bench/report/map_image.h"
#include "rover/bench/report/regions.h"
#include "rover/bench/version.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/ground_truth.h"
#include "rover/sim/terrain.h"

namespace rover::bench {

int RunTerrain(const TerrainOptions& o) {
  if (o.out.empty()) throw InputError("terrain: --out DIR is required");
  const scenarios::Scenario s = scenarios::LoadScenario(o.scenario, o.sets, o.seed);
  const sim::Terrain terrain(s.terrain);
  const sim::TerrainSpec& spec = terrain.spec();

  // Heights at the terrain's own resolution, rocks included, as a raster centred on the origin.
  const double res = spec.resolution;
  Raster heights;
  heights.cell_size = res;
  heights.values = terrain.Sample(/*with_rocks=*/true);
  heights.box = {std::llround(-0.5 * spec.size_x / res), std::llround(-0.5 * spec.size_y / res),
                 0, 0};
  heights.box.i_max = heights.box.i_min + heights.values.cols();
  heights.box.j_max = heights.box.j_min + heights.values.rows();

  // Ground truth on the map's cells.
  const double cs = s.map.cell_size;
  const CellBox cells = FieldCells(spec, cs);
  const sim::GroundTruthParams truth_params = TruthParamsFor(s);
  const sim::GroundTruth truth = sim::ComputeGroundTruth(terrain, cells, cs, truth_params);

  std::vector<Region> regions;
  for (const sim::FeatureExtent& e : terrain.extents()) {
    regions.push_back({e.name, e.x_min, e.y_min, e.x_max, e.y_max});
  }

  PanelStyle relief;
  relief.title = s.name + ": terrain";
  relief.kind = PanelKind::kRelief;
  relief.units = "m";
  PanelStyle classes;
  classes.title = s.name + ": ground truth (wheel radius " +
                  std::to_string(truth_params.wheel_radius).substr(0, 4) + " m)";
  classes.kind = PanelKind::kTruthClass;
  PanelLayout relief_layout, class_layout;
  cv::Mat relief_png = RenderLayerPanel(heights, relief, &relief_layout);
  cv::Mat class_png = RenderLayerPanel(truth.terrain_class, classes, &class_layout);
  DrawRegions(relief_png, relief_layout, heights, regions);
  DrawRegions(class_png, class_layout, truth.terrain_class, regions);

  // Per feature: the truth's class fractions over the cells whose centre lies in its box.
  nlohmann::json features = nlohmann::json::object();
  for (const Region& g : regions) {
    int64_t known = 0, hazard = 0, rough = 0;
    for (int64_t row = 0; row < truth.terrain_class.rows(); ++row) {
      const double y = truth.terrain_class.origin_y() +
                       (static_cast<double>(truth.terrain_class.rows() - 1 - row) + 0.5) * cs;
      if (y < g.y_min || y >= g.y_max) continue;
      for (int64_t col = 0; col < truth.terrain_class.cols(); ++col) {
        const double x = truth.terrain_class.origin_x() + (static_cast<double>(col) + 0.5) * cs;
        if (x < g.x_min || x >= g.x_max) continue;
        const float c = truth.terrain_class.values(row, col);
        if (std::isnan(c)) continue;
        ++known;
        hazard += c >= 1.5f;
        rough += c >= 0.5f && c < 1.5f;
      }
    }
    const double n = static_cast<double>(std::max<int64_t>(known, 1));
    features[g.name] = {{"box", {g.x_min, g.y_min, g.x_max, g.y_max}},
                        {"cells", known},
                        {"truth_hazard_fraction", hazard / n},
                        {"truth_rough_fraction", rough / n}};
  }
  int64_t tall_rocks = 0;
  for (const sim::Rock& r : terrain.rocks()) tall_rocks += r.height > s.rover.obstacle_height;

  StagedOutput out(o.out);
  WritePng(out.Path("terrain.png"), relief_png);
  WritePng(out.Path("truth.png"), class_png);
  WriteGeoTiff(out.Path("truth.tif"), truth.terrain_class,
               "ground truth class: 0 smooth, 1 rough, 2 hazard (docs/algorithms.md section 8), "
               "NaN unknown");
  nlohmann::json j;
  j["scenario"] = s.name;
  j["seed"] = s.seed;
  j["terrain"] = {{"size", {spec.size_x, spec.size_y}},
                  {"resolution", res},
                  {"rocks", terrain.rocks().size()},
                  {"rocks_taller_than_obstacle_height", tall_rocks}};
  j["truth"] = {{"cell_size", cs},
                {"sample_spacing", truth.sample_spacing},
                {"wheel_radius", truth_params.wheel_radius},
                {"obstacle_height", truth_params.obstacle_height}};
  j["features"] = features;
  j["version"] = ROVER_BENCH_VERSION;
  j["command"] = o.command_line;
  j["scenario_expanded"] = scenarios::ExpandedJson(s);
  {
    std::ofstream f(out.Path("terrain.json"));
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write terrain.json in " + o.out.string());
  }
  out.Commit();
  if (!o.quiet) {
    std::cout << "terrain: " << s.name << ", " << spec.size_x << " x " << spec.size_y << " m, "
              << terrain.rocks().size() << " rocks; wrote " << out.files().size() << " files to "
              << o.out.string() << "\n";
  }
  return 0;
}

}  // namespace rover::bench
