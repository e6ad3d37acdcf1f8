// roughness_hazard, the bench's own step beyond the paper: the paper's roughness sets the
// speed, but a cell is blocked only where the evidence says hazard. The roughness of a rock
// and of a field of passable bumps both saturate near 1, so r >= r_stop cannot tell "slow
// down" from "never enter"; the map's own geometry can:
//   E = max(max_step / delta,      the largest Eq. 12-15 step to a neighbour (not Eq. 16's
//                                  average, which dilutes a grid-aligned ledge to r = 0.5)
//           window_slope,          the window's slope against the roll/pitch limit (rover
//                                  scale: one cell's plane tilts on every bump)
//           height_range / delta)  the cell's own points spanning more than delta
// over the terms that are known. A cell is blocked when E >= 1; otherwise it is driven at the
// paper's speed v_min + (v_max - v_min) (1 - r)^kappa, without r_stop: slowly where rough,
// never refused for roughness alone. A cell whose points lie on one scan line (coverage 0)
// and that shows no hazard is unknown, as for the roughness map; its height range still
// blocks it (points 0.3 m apart in one cell are measured, not fitted).
// Its hazard score is min(1, E / 2), so its threshold 0.5 is E = 1, the blocking rule.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "methods/builtin_methods.h"
#include "rover/core/roughness.h"

namespace rover::methods {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// What the rule reads of a cell, in this order.
constexpr std::array<RoughnessLayer, 6> kRead = {
    RoughnessLayer::kPointCount, RoughnessLayer::kCoverage,  RoughnessLayer::kRoughness,
    RoughnessLayer::kMaxStep,    RoughnessLayer::kWindowSlope, RoughnessLayer::kHeightRange};

class RoughnessHazard : public TerrainMethod {
 public:
  explicit RoughnessHazard(const MethodContext& c)
      : map_(c.map, /*hazard_evidence=*/true),
        controller_(c.controller),
        inv_delta_(1.0 / c.map.delta) {}

  void AddPoints(std::span<const Point> points) override { map_.AddPoints(points); }
  void Update() override { map_.Update(); }
  void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* changed) const override {
    for (const ChunkCells& chunk : map_.last_updated()) {
      chunk.ForEachCell([&](CellIndex c) {
        if (box.Contains(c)) changed->push_back({c, Judge(c).speed});
      });
    }
  }
  Raster SpeedMap(const CellBox& box) const override {
    return Fill(box, [](const Verdict& v) { return v.speed; });
  }
  Raster Hazard(const CellBox& box) const override {
    return Fill(box, [](const Verdict& v) {
      return std::isnan(v.evidence) ? kNaNf : std::min(1.0f, 0.5f * v.evidence);
    });
  }
  double hazard_threshold() const override { return 0.5; }
  std::vector<std::string> LayerNames() const override {
    std::vector<std::string> names = RoughnessLayerNames(true);
    names.emplace_back("hazard_evidence");
    return names;
  }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    if (name == "hazard_evidence") {
      return Fill(box, [](const Verdict& v) { return v.evidence; });
    }
    return RoughnessLayerRaster(map_, name, box);
  }
  CellBox DataBounds() const override { return map_.DataBounds(); }
  MethodCounters counters() const override { return CountersOf(map_); }

 private:
  struct Verdict {
    float evidence = kNaNf;  // E (NaN: no term known)
    float speed = kNaNf;     // m/s, 0 blocked, NaN unknown
  };

  Verdict Judge(CellIndex c) const {
    std::array<double, kRead.size()> v;
    map_.Values(kRead, c, v);
    const double points = v[0], coverage = v[1], r = v[2];
    Verdict out;
    if (!(points > 0.0)) return out;
    double e = -1.0;  // the largest known term
    for (const double term : {v[3] * inv_delta_, v[4], v[5] * inv_delta_}) {
      if (!std::isnan(term)) e = std::max(e, term);
    }
    if (e >= 0.0) out.evidence = static_cast<float>(e);
    if (e >= 1.0) {
      out.speed = 0.0f;
    } else if (coverage > 0.5 && !std::isnan(r)) {
      const double rc = std::clamp(r, 0.0, 1.0);
      out.speed = static_cast<float>(controller_.v_min + (controller_.v_max - controller_.v_min) *
                                                             std::pow(1.0 - rc, controller_.kappa));
    }
    return out;
  }

  template <typename Pick>
  Raster Fill(const CellBox& box, Pick pick) const {
    Raster out = Raster::Unknown(box, map_.params().cell_size);
    const CellBox data = map_.DataBounds();
    for (int64_t j = std::max(box.j_min, data.j_min); j < std::min(box.j_max, data.j_max); ++j) {
      for (int64_t i = std::max(box.i_min, data.i_min); i < std::min(box.i_max, data.i_max);
           ++i) {
        out.at({i, j}) = pick(Judge({i, j}));
      }
    }
    return out;
  }

  RoughnessMap map_;
  ControllerParams controller_;
  double inv_delta_;
};

}  // namespace

MethodInfo RoughnessHazardMethod() {
  MethodInfo m;
  m.name = "roughness_hazard";
  m.title = "Roughness + hazard evidence";
  m.what = "the paper's roughness for the speed; blocked only on a step, slope or height "
           "range beyond the rover's limits";
  m.section = "map";
  m.make = [](const MethodContext& c) { return std::make_unique<RoughnessHazard>(c); };
  return m;
}

}  // namespace rover::methods
