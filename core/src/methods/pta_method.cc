// PTA (pta.h) as a terrain method: each revolution only the obstacle layer is brought up to
// date (PtaMap::UpdateObstacles: what the speed map needs), the scores at the end (Finish);
// drivable cells at v_max, obstacles blocked; hazard = the score, threshold 1 - alpha.
#include <string>

#include "methods/builtin_methods.h"
#include "rover/core/pta.h"

namespace rover::methods {
namespace {

struct PtaLayerName {
  PtaLayer layer;
  const char* name;
};
constexpr PtaLayerName kPtaLayers[] = {{PtaLayer::kScore, "score"},
                                       {PtaLayer::kObstacle, "obstacle"},
                                       {PtaLayer::kMinZ, "min_z"},
                                       {PtaLayer::kMaxZ, "max_z"},
                                       {PtaLayer::kPointCount, "point_count"}};

class Pta : public TerrainMethod {
 public:
  explicit Pta(const MethodContext& c) : map_(c.pta), controller_(c.controller) {}

  void AddPoints(std::span<const Point> points) override { map_.AddPoints(points); }
  // The navigator needs PTA's obstacles each scan; the scores wait for Finish.
  void Update() override { map_.UpdateObstacles(); }
  void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* changed) const override {
    SpeedCellsFromPtaMap(map_, box, controller_, changed);
  }
  void Finish() override { map_.Update(); }
  Raster SpeedMap(const CellBox& box) const override {
    return SpeedMapFromPtaMap(map_, box, controller_);
  }
  Raster Hazard(const CellBox& box) const override {
    return map_.Rasterize(PtaLayer::kScore, box);
  }
  double hazard_threshold() const override { return 1.0 - map_.params().alpha; }
  std::vector<std::string> LayerNames() const override {
    std::vector<std::string> names;
    for (const PtaLayerName& l : kPtaLayers) names.emplace_back(l.name);
    return names;
  }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    for (const PtaLayerName& l : kPtaLayers) {
      if (name == l.name) return map_.Rasterize(l.layer, box);
    }
    return TerrainMethod::Layer(name, box);
  }
  CellBox DataBounds() const override { return map_.DataBounds(); }
  MethodCounters counters() const override { return CountersOf(map_); }

 private:
  PtaMap map_;
  ControllerParams controller_;
};

}  // namespace

MethodInfo PtaMethod() {
  MethodInfo m;
  m.name = "pta";
  m.title = "PTA (Thrun et al.)";
  m.what = "Probabilistic Terrain Analysis (Stanley 2006): binary step obstacles";
  m.section = "pta";
  m.palette = ScorePalette::kThresholded;
  m.make = [](const MethodContext& c) { return std::make_unique<Pta>(c); };
  return m;
}

}  // namespace rover::methods
