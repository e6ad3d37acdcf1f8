#include "rover/bench/report/regions.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/json_input.h"

namespace rover::bench {
namespace {

double Number(const nlohmann::json& v, const std::string& where) {
  if (!v.is_number()) throw InputError(where + ": expected a number, found " + v.dump());
  return v.get<double>();
}

// Cells of `r` whose centre lies in the region; calls f(row, col).
template <typename F>
void ForCellsIn(const Raster& r, const Region& g, F&& f) {
  for (int64_t row = 0; row < r.rows(); ++row) {
    const double y = r.origin_y() + (static_cast<double>(r.rows() - 1 - row) + 0.5) * r.cell_size;
    if (y < g.y_min || y >= g.y_max) continue;
    for (int64_t col = 0; col < r.cols(); ++col) {
      const double x = r.origin_x() + (static_cast<double>(col) + 0.5) * r.cell_size;
      if (x >= g.x_min && x < g.x_max) f(row, col);
    }
  }
}

}  // namespace

std::vector<Region> ReadRegions(const std::filesystem::path& path) {
  const nlohmann::json j = ReadJsonInput(path);
  if (!j.is_object() || !j.contains("features") || !j["features"].is_array()) {
    throw InputError(path.string() + ": expected an object with a \"features\" array");
  }
  std::vector<Region> regions;
  for (size_t k = 0; k < j["features"].size(); ++k) {
    const nlohmann::json& f = j["features"][k];
    const std::string where = path.string() + ": features[" + std::to_string(k) + "]";
    if (!f.is_object() || !f.contains("name") || !f["name"].is_string()) {
      throw InputError(where + ": expected an object with a string \"name\"");
    }
    Region g{f["name"].get<std::string>()};
    if (f.contains("box") && f["box"].is_array() && f["box"].size() == 4) {
      g.x_min = Number(f["box"][0], where + ".box[0]");
      g.y_min = Number(f["box"][1], where + ".box[1]");
      g.x_max = Number(f["box"][2], where + ".box[2]");
      g.y_max = Number(f["box"][3], where + ".box[3]");
    } else if (f.contains("center") && f.contains("size") && f["center"].is_array() &&
               f["center"].size() == 2 && f["size"].is_array() && f["size"].size() >= 2) {
      const double cx = Number(f["center"][0], where + ".center[0]");
      const double cy = Number(f["center"][1], where + ".center[1]");
      const double lx = Number(f["size"][0], where + ".size[0]");
      const double ly = Number(f["size"][1], where + ".size[1]");
      g.x_min = cx - lx / 2, g.x_max = cx + lx / 2, g.y_min = cy - ly / 2, g.y_max = cy + ly / 2;
    } else {
      throw InputError(where + " (" + g.name +
                       "): expected \"box\": [x_min, y_min, x_max, y_max] or \"center\": [x, y] "
                       "with \"size\": [lx, ly]");
    }
    if (!(g.x_max > g.x_min && g.y_max > g.y_min)) {
      throw InputError(where + " (" + g.name + "): the box is empty");
    }
    regions.push_back(g);
  }
  return regions;
}

void WriteRegions(const std::filesystem::path& path, const std::vector<Region>& regions) {
  nlohmann::json j;
  j["features"] = nlohmann::json::array();
  for (const Region& g : regions) {
    j["features"].push_back({{"name", g.name}, {"box", {g.x_min, g.y_min, g.x_max, g.y_max}}});
  }
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void DrawRegions(cv::Mat& panel, const PanelLayout& layout, const Raster& raster,
                 const std::vector<Region>& regions) {
  const double px_per_cell =
      static_cast<double>(layout.cell_pixels) / static_cast<double>(layout.cells_per_pixel);
  auto to_px = [&](double x, double y) {
    const double col = x / raster.cell_size - static_cast<double>(raster.box.i_min);
    const double row = static_cast<double>(raster.box.j_max) - y / raster.cell_size;
    return cv::Point(layout.map.x + static_cast<int>(std::lround(col * px_per_cell)),
                     layout.map.y + static_cast<int>(std::lround(row * px_per_cell)));
  };
  for (const Region& g : regions) {
    // Clipped to the map: a region may reach past the raster's edge.
    const cv::Rect m = layout.map;
    auto clip = [&](cv::Point p) {
      return cv::Point(std::clamp(p.x, m.x, m.x + m.width - 1),
                       std::clamp(p.y, m.y, m.y + m.height - 1));
    };
    const cv::Point a = clip(to_px(g.x_min, g.y_max)), b = clip(to_px(g.x_max, g.y_min));
    if (a.x >= b.x || a.y >= b.y) continue;
    cv::rectangle(panel, a, b, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
    cv::rectangle(panel, a, b, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    int baseline = 0;
    const cv::Size text = cv::getTextSize(g.name, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
    cv::Point org(a.x + 2, a.y - 4);
    if (org.y - text.height < layout.map.y) org.y = a.y + text.height + 4;
    cv::rectangle(panel, cv::Point(org.x - 2, org.y - text.height - 2),
                  cv::Point(org.x + text.width + 2, org.y + baseline), cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::putText(panel, g.name, org, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
}

nlohmann::json RegionStats(const std::vector<Region>& regions,
                           const std::vector<std::pair<std::string, Raster>>& scores,
                           const std::vector<double>& thresholds) {
  nlohmann::json out = nlohmann::json::object();
  for (const Region& g : regions) {
    nlohmann::json region = {{"box", {g.x_min, g.y_min, g.x_max, g.y_max}}};
    for (size_t k = 0; k < scores.size(); ++k) {
      const Raster& score = scores[k].second;
      int64_t cells = 0, known = 0, hazards = 0;
      double sum = 0, max = 0;
      ForCellsIn(score, g, [&](int64_t row, int64_t col) {
        ++cells;
        const float v = score.values(row, col);
        if (std::isnan(v)) return;
        ++known, sum += v, max = std::max(max, double{v});
        hazards += v >= thresholds[k];
      });
      const auto frac = [](int64_t a, int64_t b) {
        return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
      };
      region["cells"] = cells;
      region[scores[k].first] = {{"mean", known ? sum / static_cast<double>(known) : 0.0},
                                 {"max", max},
                                 {"hazard_fraction", frac(hazards, known)},
                                 {"known_fraction", frac(known, cells)}};
    }
    out[g.name] = region;
  }
  return out;
}

}  // namespace rover::bench
