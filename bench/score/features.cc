#include "rover/bench/score/features.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rover::bench {

std::vector<Region> FeatureRegions(const sim::Terrain& terrain) {
  std::vector<Region> regions;
  for (const sim::FeatureExtent& e : terrain.extents()) {
    regions.push_back({e.name, e.x_min, e.y_min, e.x_max, e.y_max});
  }
  return regions;
}

nlohmann::json FeatureScores(const std::vector<Region>& regions, const Raster& score,
                             const sim::GroundTruth& truth) {
  const Raster& hazard = truth.hazard;
  const CellBox& a = score.box;
  const CellBox& b = hazard.box;
  if (a.i_min != b.i_min || a.j_min != b.j_min || a.i_max != b.i_max || a.j_max != b.j_max ||
      std::abs(score.cell_size - hazard.cell_size) > 1e-9 * std::abs(score.cell_size) ||
      score.values.rows() != hazard.values.rows() || score.values.cols() != hazard.values.cols() ||
      score.values.rows() != a.rows() || score.values.cols() != a.cols()) {
    std::ostringstream m;
    m << "FeatureScores: the score raster (" << score.values.rows() << " x "
      << score.values.cols() << " cells of " << score.cell_size
      << " m) and truth.hazard (" << hazard.values.rows() << " x " << hazard.values.cols()
      << " cells of " << hazard.cell_size << " m) must cover the same box at the same cell size";
    throw std::invalid_argument(m.str());
  }
  const double cs = score.cell_size;
  nlohmann::json out = nlohmann::json::object();
  for (const Region& g : regions) {
    int64_t cells = 0, known = 0, truth_known = 0, truth_hazard = 0;
    double sum = 0.0, max = -INFINITY;
    for (int64_t row = 0; row < score.rows(); ++row) {
      const double y = score.origin_y() + (static_cast<double>(score.rows() - 1 - row) + 0.5) * cs;
      if (y < g.y_min || y >= g.y_max) continue;
      for (int64_t col = 0; col < score.cols(); ++col) {
        const double x = score.origin_x() + (static_cast<double>(col) + 0.5) * cs;
        if (x < g.x_min || x >= g.x_max) continue;
        ++cells;
        const float s = score.values(row, col);
        if (!std::isnan(s)) ++known, sum += s, max = std::max(max, static_cast<double>(s));
        const float h = hazard.values(row, col);
        if (!std::isnan(h)) ++truth_known, truth_hazard += h >= 0.5f;
      }
    }
    const auto share = [](int64_t part, int64_t whole) {
      return static_cast<double>(part) / static_cast<double>(whole);
    };
    nlohmann::json f = {{"box", {g.x_min, g.y_min, g.x_max, g.y_max}},
                        {"cells", cells},
                        {"known_fraction", cells > 0 ? share(known, cells) : 0.0},
                        {"mean_score", nullptr},
                        {"max_score", nullptr},
                        {"truth_hazard_fraction", nullptr}};
    if (known > 0) {
      f["mean_score"] = sum / static_cast<double>(known);
      f["max_score"] = max;
    }
    if (truth_known > 0) f["truth_hazard_fraction"] = share(truth_hazard, truth_known);
    out[g.name] = std::move(f);
  }
  return out;
}

}  // namespace rover::bench
