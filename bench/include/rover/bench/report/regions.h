// Named regions of a map (the paper's Table I features: a rock, a crater wall, ...): read from
// JSON, drawn as labelled boxes on pictures, and scored per method.
#ifndef ROVER_BENCH_REPORT_REGIONS_H_
#define ROVER_BENCH_REPORT_REGIONS_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "rover/bench/report/map_image.h"
#include "rover/core/raster.h"

namespace rover::bench {

// An axis-aligned box in world metres.
struct Region {
  std::string name;
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
};

// Reads {"features": [{"name": "rock_a", "box": [x_min, y_min, x_max, y_max]}, ...]} (or
// "center": [x, y] with "size": [lx, ly] instead of "box"). Throws InputError naming the file
// and the entry on anything else.
std::vector<Region> ReadRegions(const std::filesystem::path& path);
void WriteRegions(const std::filesystem::path& path, const std::vector<Region>& regions);

// Draws each region as a labelled box on a panel from RenderLayerPanel.
void DrawRegions(cv::Mat& panel, const PanelLayout& layout, const Raster& raster,
                 const std::vector<Region>& regions);

// Per region, over the cells whose centre lies inside it, for each method's hazard score (by
// name, with its threshold at the same index): mean, max, the fraction of known cells at or
// above the threshold and the known fraction.
nlohmann::json RegionStats(const std::vector<Region>& regions,
                           const std::vector<std::pair<std::string, Raster>>& scores,
                           const std::vector<double>& thresholds);

}  // namespace rover::bench

#endif  // ROVER_BENCH_REPORT_REGIONS_H_
