// The paper's roughness map (roughness.h) as a terrain method: the speed map (docs/algorithms.md
// §9) from r, cells without coverage unknown (SpeedMapFromRoughnessMap); hazard = r, threshold
// 0.5.
#include <optional>
#include <stdexcept>
#include <string>

#include "methods/builtin_methods.h"
#include "rover/core/roughness.h"

namespace rover::methods {
namespace {

class Roughness : public TerrainMethod {
 public:
  explicit Roughness(const MethodContext& c) : map_(c.map), controller_(c.controller) {}

  void AddPoints(std::span<const Point> points) override { map_.AddPoints(points); }
  void Update() override { map_.Update(); }
  void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* changed) const override {
    SpeedCellsFromRoughnessMap(map_, box, controller_, changed);
  }
  Raster SpeedMap(const CellBox& box) const override {
    return SpeedMapFromRoughnessMap(map_, box, controller_);
  }
  Raster Hazard(const CellBox& box) const override {
    return map_.Rasterize(RoughnessLayer::kRoughness, box);
  }
  double hazard_threshold() const override { return 0.5; }
  std::vector<std::string> LayerNames() const override { return RoughnessLayerNames(false); }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    return RoughnessLayerRaster(map_, name, box);
  }
  CellBox DataBounds() const override { return map_.DataBounds(); }
  MethodCounters counters() const override { return CountersOf(map_); }

 private:
  RoughnessMap map_;
  ControllerParams controller_;
};

}  // namespace

std::vector<std::string> RoughnessLayerNames(bool with_evidence) {
  std::vector<std::string> names;
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    const bool evidence =
        layer == RoughnessLayer::kMaxStep || layer == RoughnessLayer::kWindowSlope;
    if (evidence && !with_evidence) continue;  // computed only by a map with hazard_evidence
    names.emplace_back(LayerName(layer));
  }
  return names;
}

Raster RoughnessLayerRaster(const RoughnessMap& map, std::string_view name, const CellBox& box) {
  const std::optional<RoughnessLayer> layer = ParseRoughnessLayer(name);
  if (!layer) throw std::out_of_range("no layer named '" + std::string(name) + "'");
  return map.Rasterize(*layer, box);
}

MethodInfo RoughnessMethod() {
  MethodInfo m;
  m.name = "roughness";
  m.title = "Roughness (Loh et al.)";
  m.what = "the paper's roughness map: plane fits per cell, r in [0, 1], speed from r";
  m.section = "map";
  m.make = [](const MethodContext& c) { return std::make_unique<Roughness>(c); };
  return m;
}

}  // namespace rover::methods
