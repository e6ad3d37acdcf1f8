#include "rover/core/nav/speed_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rover {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double SpeedFromRoughness(double r, const ControllerParams& p) {
  if (std::isnan(r)) return kNaN;
  r = std::clamp(r, 0.0, 1.0);
  if (r >= p.r_stop) return 0.0;
  return p.v_min + (p.v_max - p.v_min) * std::pow(1.0 - r, p.kappa);
}

namespace {

// The speed of a raster's roughness value (a float: see SpeedMapFromRoughness).
float RasterSpeedFromRoughness(float r, const ControllerParams& p) {
  return r >= static_cast<float>(p.r_stop) ? 0.0f : static_cast<float>(SpeedFromRoughness(r, p));
}

// The speed of a live roughness map's cell from its roughness and coverage layers as the
// rasters hold them (SpeedMapFromRoughnessMap): a cell without coverage is unknown.
float RoughnessMapCellSpeed(float roughness, float coverage, const ControllerParams& p) {
  if (!(coverage > 0.5f)) roughness = std::numeric_limits<float>::quiet_NaN();
  return RasterSpeedFromRoughness(roughness, p);
}

// The speed of a PTA cell from its kObstacle value (1, 0 or NaN) or, with the threshold,
// from its score (> threshold: obstacle).
float PtaCellSpeed(float score, double obstacle_threshold, const ControllerParams& p) {
  return std::isnan(score)            ? std::numeric_limits<float>::quiet_NaN()
         : score > obstacle_threshold ? 0.0f
                                      : static_cast<float>(p.v_max);
}

}  // namespace

Raster SpeedMapFromRoughness(const Raster& roughness, const ControllerParams& p) {
  Raster out = roughness;
  for (Eigen::Index k = 0; k < out.values.size(); ++k) {
    out.values.data()[k] = RasterSpeedFromRoughness(roughness.values.data()[k], p);
  }
  return out;
}

Raster SpeedMapFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p) {
  Raster r = map.Rasterize(RoughnessLayer::kRoughness, box);
  const Raster coverage = map.Rasterize(RoughnessLayer::kCoverage, box);
  for (Eigen::Index k = 0; k < r.values.size(); ++k) {
    r.values.data()[k] = RoughnessMapCellSpeed(r.values.data()[k], coverage.values.data()[k], p);
  }
  return r;
}

Raster SpeedMapFromPta(const Raster& pta_score, double obstacle_threshold,
                       const ControllerParams& p) {
  Raster out = pta_score;
  for (Eigen::Index k = 0; k < out.values.size(); ++k) {
    out.values.data()[k] = PtaCellSpeed(pta_score.values.data()[k], obstacle_threshold, p);
  }
  return out;
}

// kObstacle is 1 where the score exceeds 1 - alpha, 0 where it does not and NaN where it is
// unknown: against the threshold 0.5 it gives what SpeedMapFromPta gives the scores.
Raster SpeedMapFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p) {
  return SpeedMapFromPta(map.Rasterize(PtaLayer::kObstacle, box), 0.5, p);
}

void SpeedCellsFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p, std::vector<SpeedCell>* out) {
  for (const ChunkCells& chunk : map.last_updated()) {
    chunk.ForEachCell([&](CellIndex c) {
      if (!box.Contains(c)) return;
      const auto r = static_cast<float>(map.Value(RoughnessLayer::kRoughness, c));
      const auto coverage = static_cast<float>(map.Value(RoughnessLayer::kCoverage, c));
      out->push_back({c, RoughnessMapCellSpeed(r, coverage, p)});
    });
  }
}

void SpeedCellsFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p,
                          std::vector<SpeedCell>* out) {
  for (const ChunkCells& chunk : map.last_updated()) {
    chunk.ForEachCell([&](CellIndex c) {
      if (!box.Contains(c)) return;
      const auto obstacle = static_cast<float>(map.Value(PtaLayer::kObstacle, c));
      out->push_back({c, PtaCellSpeed(obstacle, 0.5, p)});
    });
  }
}

}  // namespace rover
