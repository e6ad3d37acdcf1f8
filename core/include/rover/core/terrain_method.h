// Terrain methods behind one interface, and the registry that names them.
//
// A terrain method turns what the rover senses into what the navigator drives by: it takes the
// LiDAR's stamped points (world frame, as the pose estimate places them), updates once a
// revolution, and gives
//   (a) a speed map for the navigator (m/s per cell, 0 blocked, NaN unknown), incrementally:
//       after each Update the cells whose speed may have changed;
//   (b) a hazard score in [0, 1] per cell with the threshold at and above which the method calls
//       a cell a hazard, for the map-quality scores (ROC, AUC, confusion) against the truth;
//   (c) its named layers, for pictures and `--layers`;
//   (d) its parameters, as a ParamBlock the scenario reader fills from the scenario's section
//       of the method's name (param_table.h).
// The bench's loop, `map` and `run` commands, summaries and pictures know methods only through
// this interface and the registry: a new method is one file and one registration line
// (docs/adding-a-method.md).
//
//   const MethodInfo* info = FindMethod("roughness");
//   std::unique_ptr<TerrainMethod> m = info->make(context);
//   m->AddPoints(points);  ...  m->Update();  m->ChangedSpeeds(box, &changed);
//   nav.UpdateSpeedMap(changed);
#ifndef ROVER_CORE_TERRAIN_METHOD_H_
#define ROVER_CORE_TERRAIN_METHOD_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/nav/speed_map.h"
#include "rover/core/param_table.h"
#include "rover/core/point.h"
#include "rover/core/pta.h"
#include "rover/core/raster.h"
#include "rover/core/roughness.h"

namespace rover {

// What a method's defaults may follow: the rover's own limits (a scenario's rover.limits),
// its sensor and the bench's grid.
struct RoverLimits {
  double obstacle_height = 0.3;            // m
  double roll_limit = 0.5235987755982988;  // rad
  double pitch_limit = 0.5235987755982988; // rad
  double scan_period = 0.1;                // s, one LiDAR revolution
  double cell_size = 0.2;                  // m, the grid (map.cell_size)
};

// What a method is built from.
struct MethodContext {
  // The scenario's standing sections: `map` (the roughness map; map.cell_size is the bench's
  // grid, the speed map's, the truth's and the pictures', for every method) and `pta`. Methods
  // built on either read them here.
  RoughnessParams map;
  PtaParams pta;
  ControllerParams controller;  // the speed map's v_min, v_max, kappa, r_stop
  // The method's own section (MethodInfo::section), empty when it has none or it is a
  // standing one.
  ParamValues params;
  // The ground truth over the field, for methods that see it instead of points (the oracle);
  // empty rasters elsewhere (e.g. `rover-bench map`, which has no truth).
  Raster truth_hazard, truth_severity;
};

// How pictures draw the hazard score.
enum class ScorePalette {
  kGraded,       // a continuous score: the roughness colour ramp
  kThresholded,  // a probability with a threshold: the PTA panel (obstacle beyond threshold)
};

// Counters for map.json and run.json.
struct MethodCounters {
  int64_t points_added = 0;
  int64_t points_dropped = 0;       // non-finite or out of range (included)
  int64_t points_out_of_range = 0;  // beyond kMaxMapCoordinate
  size_t memory_bytes = 0;          // held by the method's maps
};

class TerrainMethod {
 public:
  virtual ~TerrainMethod() = default;

  // Points in the world frame, stamped (s). Called every batch of physics steps; a method that
  // does not use points (MethodInfo::uses_points false) is never called.
  virtual void AddPoints(std::span<const Point> points) = 0;
  // Once per LiDAR revolution: brings the map up to date with the points added since.
  virtual void Update() = 0;
  // After an Update: appends to *changed the speed of every cell within `box` whose speed may
  // differ from the one the previous Update gave (every cell it knows, after the first). A
  // speed raster that held SpeedMap(box) before the Update holds it after these cells are set.
  virtual void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* changed) const = 0;
  // At the end of a run or of `map`: brings every layer and the hazard score up to date with
  // every point added (e.g. PTA's scores, which Update leaves pending). The default: Update().
  virtual void Finish() { Update(); }

  // The whole speed map over `box`, as the Updates so far have left it.
  virtual Raster SpeedMap(const CellBox& box) const = 0;
  // The hazard score in [0, 1] over `box` (NaN unknown), as of the last Update or Finish.
  virtual Raster Hazard(const CellBox& box) const = 0;
  // Score >= this: the method calls the cell a hazard.
  virtual double hazard_threshold() const = 0;

  // Named per-cell layers ("roughness", "s_center", ...), in documentation order.
  virtual std::vector<std::string> LayerNames() const { return {}; }
  // One layer over `box`. Throws std::out_of_range for a name not in LayerNames().
  virtual Raster Layer(std::string_view name, const CellBox& box) const;
  // The smallest box holding every cell with data (empty if none).
  virtual CellBox DataBounds() const { return {}; }
  virtual MethodCounters counters() const { return {}; }
};

// A method as the registry knows it.
struct MethodInfo {
  std::string name;   // --method, run.json "method", the results' directory; [a-z0-9_]+
  std::string title;  // pictures: "Roughness (Loh et al.)"
  std::string what;   // one line for --help and the docs
  // The scenario section of its own parameters ("" none). "map" and "pta" are the scenario's
  // standing sections (MethodContext::map, pta); any other is read through default_params.
  std::string section;
  // Its own section's parameters at their defaults, given the rover (null: no own section).
  std::function<ParamValues(const RoverLimits&)> default_params;
  bool uses_points = true;  // fed the LiDAR's points (false: the oracle, blind)
  bool has_map = true;      // false (blind): no speed map, no hazard score; the navigator
                            //   drives straight through the waypoints at v_max
  bool needs_truth = false;  // built from MethodContext::truth_* (the oracle)
  ScorePalette palette = ScorePalette::kGraded;
  std::function<std::unique_ptr<TerrainMethod>(const MethodContext&)> make;
};

// Builds `info`'s method from `context`, filling an empty `context.params` with the method's
// defaults for the default rover on the context's grid first: the way every caller builds a
// method, so that a method may count on its own section's values being there.
std::unique_ptr<TerrainMethod> MakeMethod(const MethodInfo& info, MethodContext context);

// Adds a method. Throws std::invalid_argument for a bad or duplicate name, no `make`, or
// default_params without a section.
void RegisterMethod(MethodInfo info);
// The method of that name, or nullptr.
const MethodInfo* FindMethod(std::string_view name);
// Every method, the built-in ones first (roughness, pta, blind, oracle, ...), then those
// registered later, in registration order.
std::vector<const MethodInfo*> RegisteredMethods();

// The sections registered methods read besides the standing ones, each once, in method order,
// with the method that owns it.
std::vector<const MethodInfo*> MethodsWithOwnSection();

}  // namespace rover

#endif  // ROVER_CORE_TERRAIN_METHOD_H_
