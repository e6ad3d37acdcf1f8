// The parameters of core/'s algorithms by the names files and flags use: `map.<name>`
// (RoughnessParams, ALGORITHMS.md §1-6) and `pta.<name>` (PtaParams, §7). Values in files are
// in the units INTERFACE.md gives (angles in degrees); the structs hold radians.
#ifndef ROVER_BENCH_COMMON_PARAMS_TABLE_H_
#define ROVER_BENCH_COMMON_PARAMS_TABLE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "rover/core/pta.h"
#include "rover/core/roughness.h"

namespace rover::bench {

struct AlgorithmParams {
  RoughnessParams map;
  PtaParams pta;
};

// Sets one parameter from `section.name` (e.g. "map.K", "pta.delta") and its text value.
// Throws InputError naming the key and what was expected (unknown key, not a number, not an
// integer). Range checks are the structs' own Validate().
void SetParam(AlgorithmParams& params, std::string_view dotted_key, std::string_view value);

// Validates both structs; a failure is an InputError that names the offending key.
void ValidateParams(const AlgorithmParams& params);

// {"map": {...}, "pta": {...}}: every parameter by name, in file units.
nlohmann::json ParamsToJson(const AlgorithmParams& params);

// The names accepted after "map." / "pta.", comma separated (for messages and --help).
std::string ParamNames(std::string_view section);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_PARAMS_TABLE_H_
