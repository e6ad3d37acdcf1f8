// The methods the registry starts with (terrain_method.cc). A new built-in method adds its
// MethodInfo function here and one line to BuiltinMethods().
#ifndef ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_
#define ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_

#include <vector>

#include "rover/core/terrain_method.h"

namespace rover::methods {

MethodInfo RoughnessMethod();  // roughness_method.cc: the paper's roughness map
MethodInfo PtaMethod();        // pta_method.cc: PTA (Stanley 2006)
MethodInfo BlindMethod();      // reference_methods.cc: no map
MethodInfo OracleMethod();     // reference_methods.cc: the ground truth as the map
MethodInfo RoughnessHazardMethod();  // roughness_hazard_method.cc: roughness, hazard-aware
MethodInfo GestaltMethod();          // gestalt_method.cc: GESTALT (JPL, MER/MSL)

// In the order `--method all` runs them.
inline std::vector<MethodInfo> BuiltinMethods() {
  return {RoughnessMethod(), PtaMethod(), BlindMethod(), OracleMethod(), RoughnessHazardMethod(),
          GestaltMethod()};
}

}  // namespace rover::methods

#endif  // ROVER_CORE_SRC_METHODS_BUILTIN_METHODS_H_
