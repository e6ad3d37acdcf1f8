// GESTALT (gestalt.h) as a terrain method: the speed from the cell's goodness as the paper's
// speed map takes a roughness, r = hazard = 1 - goodness (so v_max on good ground, blocked
// where the goodness is at or below 1 - r_stop = 0.1: a step, tilt or roughness at least 90%
// of the way from its safe to its unsafe value); unknown where the patch is. Its own section,
// `gestalt`, holds GestaltParams (cell_size is the bench's grid, map.cell_size). Hazard score:
// 1 - goodness, threshold 0.5 (the goodness midway between safe and unsafe), as the
// roughness map's.
#include <algorithm>
#include <cmath>
#include <string>

#include "methods/builtin_methods.h"
#include "rover/core/gestalt.h"

namespace rover::methods {
namespace {

// The section's parameters: GestaltParams but its cell size.
const std::vector<Field<GestaltParams>>& GestaltFields() {
  using P = GestaltParams;
  static const std::vector<Field<P>> fields = {
      Real(&P::patch_radius, {"patch_radius", false, "m", 0, 1e3, true, false,
                              "radius of the disc of cells a cell's plane is fitted to"}),
      Real(&P::step_safe, {"step_safe", false, "m", 0, 1e3, false, false,
                           "step (relative to the plane) of goodness 1; < step_unsafe"}),
      Real(&P::step_unsafe,
           {"step_unsafe", false, "m", 0, 1e3, true, false, "step of goodness 0"}),
      Real(&P::tilt_safe,
           {"tilt_safe", false, "deg", 0, 90, false, false, "plane tilt of goodness 1"}, true),
      Real(&P::tilt_unsafe,
           {"tilt_unsafe", false, "deg", 0, 90, true, false, "plane tilt of goodness 0"}, true),
      Real(&P::roughness_safe, {"roughness_safe", false, "m", 0, 1e3, false, false,
                                "RMS residual of the fit of goodness 1"}),
      Real(&P::roughness_unsafe, {"roughness_unsafe", false, "m", 0, 1e3, true, false,
                                  "RMS residual of goodness 0"}),
      Integer(&P::min_points, {"min_points", true, "points", 3, 1e9, false, false,
                               "points a patch needs to be known"}),
      Real(&P::min_spread, {"min_spread", false, "m", 0, 1e3, false, false,
                            "(x, y) spread a patch's points need across it"}),
      Real(&P::full_certainty_points, {"full_certainty_points", false, "points", 1, 1e9, false,
                                       false, "points in a patch for certainty 1"}),
      Real(&P::singular_tolerance, {"singular_tolerance", false, "", 0, 1, false, false,
                                    "relative determinant below which a patch has no plane"}),
  };
  return fields;
}

class Gestalt : public TerrainMethod {
 public:
  // Without its section's values (a context built by hand) the defaults.
  explicit Gestalt(const MethodContext& c)
      : map_(WithGrid(c.params.As<GestaltParams>() ? *c.params.As<GestaltParams>()
                                                   : GestaltParams{},
                      c.map.cell_size)),
        controller_(c.controller) {}

  void AddPoints(std::span<const Point> points) override { map_.AddPoints(points); }
  void Update() override { map_.Update(); }
  void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* changed) const override {
    for (const ChunkCells& chunk : map_.last_updated()) {
      chunk.ForEachCell([&](CellIndex c) {
        if (!box.Contains(c)) return;
        const auto hazard = static_cast<float>(map_.Value(GestaltLayer::kHazard, c));
        changed->push_back({c, Speed(hazard)});
      });
    }
  }
  Raster SpeedMap(const CellBox& box) const override {
    Raster r = Hazard(box);
    for (float& v : r.values.reshaped()) v = Speed(v);
    return r;
  }
  Raster Hazard(const CellBox& box) const override {
    return map_.Rasterize(GestaltLayer::kHazard, box);
  }
  double hazard_threshold() const override { return 0.5; }
  std::vector<std::string> LayerNames() const override {
    std::vector<std::string> names;
    for (int l = 0; l < kNumGestaltLayers; ++l) {
      names.emplace_back(LayerName(static_cast<GestaltLayer>(l)));
    }
    return names;
  }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    const std::optional<GestaltLayer> layer = ParseGestaltLayer(name);
    if (!layer) return TerrainMethod::Layer(name, box);
    return map_.Rasterize(*layer, box);
  }
  CellBox DataBounds() const override { return map_.AssessedBounds(); }
  MethodCounters counters() const override { return CountersOf(map_); }

 private:
  static GestaltParams WithGrid(GestaltParams p, double cell_size) {
    p.cell_size = cell_size;
    return p;
  }
  // The speed map (docs/algorithms.md §9) with the hazard as the roughness (a float, as the
  // rasters hold it).
  float Speed(float hazard) const {
    if (std::isnan(hazard)) return hazard;
    if (hazard >= static_cast<float>(controller_.r_stop)) return 0.0f;
    return static_cast<float>(SpeedFromRoughness(hazard, controller_));
  }

  GestaltMap map_;
  ControllerParams controller_;
};

}  // namespace

MethodInfo GestaltMethod() {
  MethodInfo m;
  m.name = "gestalt";
  m.title = "GESTALT (Goldberg et al.)";
  m.what = "JPL's MER/MSL traversability: plane fit over a disc, step, tilt and roughness "
           "goodness, the least of them";
  m.section = "gestalt";
  m.default_params = [](const RoverLimits& rover) {
    GestaltParams p;
    p.cell_size = rover.cell_size;
    // The 0.6 m patch, kept within what the grid allows (half a cell to 16 cells), so that
    // no map.cell_size the roughness map takes makes a scenario that never runs gestalt bad.
    p.patch_radius = std::clamp(p.patch_radius, 0.5 * p.cell_size, 16.0 * p.cell_size);
    // The unsafe values are the rover's own limits, the safe ones half of them.
    p.step_unsafe = rover.obstacle_height;
    p.step_safe = 0.5 * rover.obstacle_height;
    p.tilt_unsafe = std::min(rover.roll_limit, rover.pitch_limit);
    p.tilt_safe = 0.5 * p.tilt_unsafe;
    return ParamValues(std::make_unique<FieldParams<GestaltParams>>(p, &GestaltFields));
  };
  m.make = [](const MethodContext& c) { return std::make_unique<Gestalt>(c); };
  return m;
}

}  // namespace rover::methods
