// The methods the registry starts with (terrain_method.cc). A new built-in method adds its
// MethodInfo function here and one line to BuiltinMethods().
#ifndef ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_
#define ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_

#include <string>
#include <string_view>
#include <vector>

#include "rover/core/roughness.h"
#include "rover/core/terrain_method.h"

namespace rover::methods {

MethodInfo RoughnessMethod();  // roughness_method.cc: the paper's roughness map
MethodInfo PtaMethod();        // pta_method.cc: PTA (Stanley 2006)
MethodInfo BlindMethod();      // reference_methods.cc: no map
MethodInfo OracleMethod();     // reference_methods.cc: the ground truth as the map
MethodInfo RoughnessHazardMethod();  // roughness_hazard_method.cc: roughness, hazard-aware
MethodInfo GestaltMethod();          // gestalt_method.cc: GESTALT (JPL, MER/MSL)

// What the adapters share.
// The counters of a map with points_added(), points_dropped(), points_out_of_range() and
// MemoryBytes().
template <typename Map>
MethodCounters CountersOf(const Map& map) {
  return {map.points_added(), map.points_dropped(), map.points_out_of_range(),
          map.MemoryBytes()};
}
// The roughness map's layers by name; `with_evidence` (a map made with hazard_evidence) adds
// max_step and window_slope. Layer: the named one over `box`, or std::out_of_range.
std::vector<std::string> RoughnessLayerNames(bool with_evidence);
Raster RoughnessLayerRaster(const RoughnessMap& map, std::string_view name, const CellBox& box);

// In the order `--method all` runs them.
inline std::vector<MethodInfo> BuiltinMethods() {
  return {RoughnessMethod(), PtaMethod(), BlindMethod(), OracleMethod(), RoughnessHazardMethod(),
          GestaltMethod()};
}

}  // namespace rover::methods

#endif  // ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_
