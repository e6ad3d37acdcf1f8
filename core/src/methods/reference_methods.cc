// The two reference methods that bracket the others: blind (no map at all) and the oracle
// (the ground truth as the map).
#include <algorithm>
#include <stdexcept>

#include "methods/builtin_methods.h"

namespace rover::methods {
namespace {

// No map: the navigator drives straight through the waypoints (MethodInfo::has_map false).
class Blind : public TerrainMethod {
 public:
  void AddPoints(std::span<const Point>) override {}
  void Update() override {}
  void ChangedSpeeds(const CellBox&, std::vector<SpeedCell>*) const override {}
  Raster SpeedMap(const CellBox&) const override { return {}; }
  Raster Hazard(const CellBox&) const override { return {}; }
  double hazard_threshold() const override { return 0.5; }
};

// The ground truth as a roughness: hazard cells 1, every other cell its severity clamped to
// 1, so that the speed map (docs/algorithms.md §9) applies to it as to the roughness map. Known
// from the start; the cells outside the truth's box are unknown.
class Oracle : public TerrainMethod {
 public:
  explicit Oracle(const MethodContext& c) : controller_(c.controller) {
    if (c.truth_hazard.values.size() == 0 ||
        c.truth_hazard.values.rows() != c.truth_severity.values.rows() ||
        c.truth_hazard.values.cols() != c.truth_severity.values.cols()) {
      throw std::invalid_argument("the oracle needs the ground truth's hazard and severity");
    }
    r_ = c.truth_severity;
    for (Eigen::Index k = 0; k < r_.values.size(); ++k) {
      float& v = r_.values.data()[k];
      v = c.truth_hazard.values.data()[k] >= 0.5f ? 1.0f : std::min(v, 1.0f);
    }
  }

  void AddPoints(std::span<const Point>) override {}
  void Update() override {}
  void ChangedSpeeds(const CellBox&, std::vector<SpeedCell>*) const override {}
  Raster SpeedMap(const CellBox& box) const override {
    return SpeedMapFromRoughness(Crop(box), controller_);
  }
  Raster Hazard(const CellBox& box) const override { return Crop(box); }
  double hazard_threshold() const override { return 0.5; }
  std::vector<std::string> LayerNames() const override { return {"roughness"}; }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    if (name == "roughness") return Crop(box);
    return TerrainMethod::Layer(name, box);
  }
  CellBox DataBounds() const override { return r_.box; }

 private:
  Raster Crop(const CellBox& box) const {
    if (box == r_.box) return r_;
    Raster out = Raster::Unknown(box, r_.cell_size);
    for (int64_t j = box.j_min; j < box.j_max; ++j) {
      for (int64_t i = box.i_min; i < box.i_max; ++i) {
        if (r_.box.Contains({i, j})) out.at({i, j}) = r_.at({i, j});
      }
    }
    return out;
  }

  Raster r_;
  ControllerParams controller_;
};

}  // namespace

MethodInfo BlindMethod() {
  MethodInfo m;
  m.name = "blind";
  m.title = "Blind (no map)";
  m.what = "no map: straight through the waypoints at top speed (the lower bound)";
  m.uses_points = false;
  m.has_map = false;
  m.make = [](const MethodContext&) { return std::make_unique<Blind>(); };
  return m;
}

MethodInfo OracleMethod() {
  MethodInfo m;
  m.name = "oracle";
  m.title = "Oracle (ground truth)";
  m.what = "the ground truth as the map: hazard blocked, else r = min(severity, 1)";
  m.uses_points = false;
  m.needs_truth = true;
  m.make = [](const MethodContext& c) { return std::make_unique<Oracle>(c); };
  return m;
}

}  // namespace rover::methods
