// The parameters of the algorithms by the names files and flags use: `map.<name>`
// (RoughnessParams, docs/algorithms.md §1-6), `pta.<name>` (PtaParams, §7) and
// `controller.<name>` (ControllerParams, §9, in rover/core/nav/controller_params.h). Values in
// files are in the units scenarios/FORMAT.md gives (angles in degrees); the structs hold
// radians. scenarios/ owns this table because it is the vocabulary of scenario files; bench/
// uses it for `rover-bench map --set`.
#ifndef ROVER_SCENARIOS_PARAMS_TABLE_H_
#define ROVER_SCENARIOS_PARAMS_TABLE_H_

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "rover/core/nav/controller_params.h"
#include "rover/core/param_table.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/core/terrain_method.h"

namespace rover::scenarios {

// The parameters of every map `rover-bench map` can build: the standing sections and the own
// sections of the registered methods (rover/core/terrain_method.h), at their defaults for the
// default rover.
struct AlgorithmParams {
  AlgorithmParams();
  RoughnessParams map;
  PtaParams pta;
  std::map<std::string, ParamValues> methods;  // by section name
};

using rover::DegreesFromRadians;
using rover::ParamInfo;
using rover::RadiansFromDegrees;

// The parameters of section "map", "pta" or "controller", in documentation order; empty for
// any other section.
const std::vector<ParamInfo>& ParamInfos(std::string_view section);

// Sets one parameter of a struct from its value in file units (degrees for angles; an integer
// parameter takes the value as is: the caller has checked it is integral). Returns false when
// `name` is not a parameter of the struct.
bool SetParamValue(RoughnessParams& p, std::string_view name, double file_value);
bool SetParamValue(PtaParams& p, std::string_view name, double file_value);
bool SetParamValue(ControllerParams& p, std::string_view name, double file_value);

// One parameter's value in file units. Throws std::out_of_range for an unknown name.
double ParamValue(const RoughnessParams& p, std::string_view name);
double ParamValue(const PtaParams& p, std::string_view name);
double ParamValue(const ControllerParams& p, std::string_view name);

// Every parameter by name, in file units (integers as JSON integers).
nlohmann::json ParamsToJson(const RoughnessParams& p);
nlohmann::json ParamsToJson(const PtaParams& p);
nlohmann::json ParamsToJson(const ControllerParams& p);
nlohmann::json ParamsToJson(const ParamBlock& p);

// Field-by-field equality (exact), for tests and round trips.
bool SameParams(const RoughnessParams& a, const RoughnessParams& b);
bool SameParams(const PtaParams& a, const PtaParams& b);
bool SameParams(const ControllerParams& a, const ControllerParams& b);

// ---- `rover-bench map --set` (map, pta and the methods' own sections) --------------------------------------------

// Sets one parameter from `section.name` (e.g. "map.K", "pta.delta") and its text value.
// Throws InputError naming the key and what was expected (unknown key, not a number, not an
// integer). Range checks are the structs' own Validate().
void SetParam(AlgorithmParams& params, std::string_view dotted_key, std::string_view value);

// Validates every section; a failure is an InputError that names the offending key.
void ValidateParams(const AlgorithmParams& params);

// {"map": {...}, "pta": {...}, <own sections>}: every parameter by name, in file units.
nlohmann::json ParamsToJson(const AlgorithmParams& params);

// The names accepted after "map." / "pta." / "controller.", comma separated (for messages and
// --help).
std::string ParamNames(std::string_view section);

}  // namespace rover::scenarios

#endif  // ROVER_SCENARIOS_PARAMS_TABLE_H_
