#include "rover/scenarios/params_table.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "rover/core/grid_index.h"
#include "rover/core/param_check.h"
#include "rover/scenarios/input_error.h"

namespace rover::scenarios {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The ranges mirror each struct's Validate() (which remains the authority; a test checks they
// agree), so that a file's value can be reported in its own units.
const std::vector<Field<RoughnessParams>>& RoughnessFields() {
  using P = RoughnessParams;
  static const std::vector<Field<P>> fields = {
      Real(&P::cell_size,
           {"cell_size", false, "m", 1e-3, 100, false, false, "side of a square map cell"}),
      Integer(&P::K, {"K", true, "cells", 1, static_cast<double>(kChunkSide), false, false,
                      "window half-width: side 2K+1 (Eq. 4-5, 16-21)"}),
      Real(&P::omega, {"omega", false, "m^2", 0, kInf, false, true,
                       "coverage eigenvalue threshold (Eq. 9); also < cell_size^2 / 12"}),
      Real(&P::roll_limit,
           {"roll_limit", false, "deg", 0, 90, true, false,
            "vehicle roll limit of the slope term (Eq. 10)"},
           true),
      Real(&P::pitch_limit,
           {"pitch_limit", false, "deg", 0, 90, true, false,
            "vehicle pitch limit of the slope term (Eq. 10)"},
           true),
      Real(&P::eta, {"eta", false, "", 0, 1e6, true, false, "slope cost exponent (Eq. 11)"}),
      Real(&P::delta, {"delta", false, "m", 0, 1e3, true, false,
                       "vehicle obstacle height of the projected-height term (Eq. 15)"}),
      Real(&P::alpha, {"alpha", false, "", 0, 1, true, false,
                       "centre weight of neighbour smoothing (Eq. 20); also >= 1 / (2K+1)^2"}),
      Real(&P::psi, {"psi", false, "", 1, 1e6, true, true, "smoothness exponent (Eq. 22)"}),
      Real(&P::residual_scale, {"residual_scale", false, "", 0, 1e6, true, false,
                                "log10 of the well-fit residual's inverse (Eq. 6)"}),
      Real(&P::singular_tolerance, {"singular_tolerance", false, "", 0, 1, false, false,
                                    "relative determinant below which a cell has no plane"}),
      Real(&P::forget_time_constant, {"forget_time_constant", false, "s", 0, 1e12, false, false,
                                      "decay time of a cell's sums (0 = off, §6)"}),
  };
  return fields;
}

const std::vector<Field<PtaParams>>& PtaFields() {
  using P = PtaParams;
  static const std::vector<Field<P>> fields = {
      Real(&P::cell_size,
           {"cell_size", false, "m", 1e-3, 100, false, false, "side of a square map cell"}),
      Real(&P::delta, {"delta", false, "m", 0, 1e3, true, false, "obstacle height"}),
      Real(&P::alpha, {"alpha", false, "", 0, 0.5, true, false,
                       "false-positive rate of the test: z_(1-alpha) in the margin"}),
      Real(&P::sigma0, {"sigma0", false, "m", 0, 1e3, true, false, "height noise of one point"}),
      Real(&P::b, {"b", false, "m^2/s", 0, 1e3, false, false,
                   "growth of the pose-error variance with |dt|"}),
      // 64: PtaMap's kMaxScans (pta.cc).
      Integer(&P::M, {"M", true, "scans", 1, 64, false, false, "scans kept per cell"}),
      Real(&P::scan_period,
           {"scan_period", false, "s", 0, 1e6, true, false, "length of one scan (revolution)"}),
  };
  return fields;
}

const std::vector<Field<ControllerParams>>& ControllerFields() {
  using P = ControllerParams;
  static const std::vector<Field<P>> fields = {
      Real(&P::kappa, {"kappa", false, "", 0, 100, true, false,
                       "speed-map exponent: v = v_min + (v_max - v_min) (1 - r)^kappa"}),
      Real(&P::v_min, {"v_min", false, "m/s", 0, 10, true, true,
                       "speed on the roughest drivable cell and on unknown ground; < v_max"}),
      Real(&P::v_max, {"v_max", false, "m/s", 0, 10, true, false,
                       "speed on a smooth cell; <= rover.max_speed"}),
      Real(&P::r_stop, {"r_stop", false, "", 0, 1, true, false,
                        "roughness at and above which a cell is blocked"}),
      Real(&P::a_brake, {"a_brake", false, "m/s^2", 0, 20, true, false, "braking limit"}),
      Real(&P::a_accel, {"a_accel", false, "m/s^2", 0, 20, true, false, "acceleration limit"}),
      Real(&P::margin, {"margin", false, "m", 0, 100, false, false,
                        "added to the stopping distance v^2 / (2 a_brake)"}),
      Real(&P::footprint_quantile, {"footprint_quantile", false, "", 0, 1, false, false,
                                    "quantile of the speed map over a wheel's footprint"}),
      Real(&P::replan_period, {"replan_period", false, "s", 0, 0.5, true, false,
                               "period of the planner in the loop (>= 2 Hz)"}),
      Real(&P::lookahead_min, {"lookahead_min", false, "m", 0, 100, true, false,
                               "pure-pursuit lookahead at rest"}),
      Real(&P::lookahead_gain, {"lookahead_gain", false, "s", 0, 100, false, false,
                                "pure-pursuit lookahead growth with speed"}),
      Real(&P::clearance, {"clearance", false, "m", 0, 10, false, false,
                           "planner clearance beyond the rover's half width"}),
      Real(&P::unknown_speed, {"unknown_speed", false, "m/s", 0, 10, true, false,
                               "the planner's speed on unknown cells"}),
      Real(&P::block_horizon, {"block_horizon", false, "m", 0, 1e4, false, false,
                               "blocked cells are impassable within stopping distance + it"}),
      Real(&P::max_lateral_accel, {"max_lateral_accel", false, "m/s^2", 0, 100, true, false,
                                   "speed limit in turns: v^2 curvature <= it"}),
      Integer(&P::min_blocked_neighbours,
              {"min_blocked_neighbours", true, "cells", 0, 8, false, false,
               "blocked 8-neighbours a blocked cell needs to count as an obstacle"}),
      Real(&P::recovery_wait, {"recovery_wait", false, "s", 0, 60, true, false,
                               "held at rest or without a path this long: recover"}),
      Integer(&P::recovery_attempts,
              {"recovery_attempts", true, "attempts", 0, 100, false, false,
               "recoveries in a row without progress before it gives up (0: none)"}),
      Real(&P::recovery_distance, {"recovery_distance", false, "m", 0, 20, true, false,
                                   "backed up along the driven track per recovery, at most"}),
      Real(&P::recovery_speed,
           {"recovery_speed", false, "m/s", 0, 3, true, false, "backing-up speed"}),
      Real(&P::recovery_turn_rate, {"recovery_turn_rate", false, "rad/s", 0, 2, true, false,
                                    "turning-in-place rate"}),
      Real(&P::recovery_progress, {"recovery_progress", false, "m", 0, 100, true, false,
                                   "closer to the waypoint than at the last recovery: progress"}),
  };
  return fields;
}

template <typename P>
const std::vector<ParamInfo>& InfosOfTable(const std::vector<Field<P>>& fields) {
  static const std::vector<ParamInfo> infos = InfosOf(fields);
  return infos;
}

template <typename P>
bool Set(P& p, const std::vector<Field<P>>& fields, std::string_view name, double value) {
  return SetField(p, fields, name, value);
}

template <typename P>
double Get(const P& p, const std::vector<Field<P>>& fields, std::string_view name) {
  return GetField(p, fields, name);
}

template <typename P>
nlohmann::json ToJson(const P& p, const std::vector<Field<P>>& fields) {
  nlohmann::json j = nlohmann::json::object();
  for (const Field<P>& f : fields) {
    if (f.integer != nullptr) {
      j[std::string(f.info.name)] = p.*f.integer;
    } else {
      j[std::string(f.info.name)] = Get(p, fields, f.info.name);
    }
  }
  return j;
}

// The legacy text form of `rover-bench map --set`: `info` is the parameter named in `key`.
double NumberFromText(const ParamInfo& info, std::string_view key, std::string_view text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw InputError(std::string(key) + ": expected a number, found '" + std::string(text) + "'");
  }
  if (info.integer && (v != std::floor(v) || std::abs(v) > 1e9)) {
    throw InputError(std::string(key) + ": expected an integer, found '" + std::string(text) + "'");
  }
  return v;
}

template <typename P>
bool SetFromText(P& p, const std::vector<Field<P>>& fields, std::string_view key,
                 std::string_view name, std::string_view text) {
  const Field<P>* f = FindField(fields, name);
  if (f == nullptr) return false;
  return Set(p, fields, name, NumberFromText(f->info, key, text));
}

bool SetFromText(ParamBlock& p, std::string_view key, std::string_view name,
                 std::string_view text) {
  for (const ParamInfo& info : p.infos()) {
    if (info.name == name) return p.Set(name, NumberFromText(info, key, text));
  }
  return false;
}

}  // namespace

const std::vector<ParamInfo>& ParamInfos(std::string_view section) {
  static const std::vector<ParamInfo> none;
  if (section == "map") return InfosOfTable(RoughnessFields());
  if (section == "pta") return InfosOfTable(PtaFields());
  if (section == "controller") return InfosOfTable(ControllerFields());
  return none;
}

bool SetParamValue(RoughnessParams& p, std::string_view name, double v) {
  return Set(p, RoughnessFields(), name, v);
}
bool SetParamValue(PtaParams& p, std::string_view name, double v) {
  return Set(p, PtaFields(), name, v);
}
bool SetParamValue(ControllerParams& p, std::string_view name, double v) {
  return Set(p, ControllerFields(), name, v);
}

double ParamValue(const RoughnessParams& p, std::string_view name) {
  return Get(p, RoughnessFields(), name);
}
double ParamValue(const PtaParams& p, std::string_view name) { return Get(p, PtaFields(), name); }
double ParamValue(const ControllerParams& p, std::string_view name) {
  return Get(p, ControllerFields(), name);
}

nlohmann::json ParamsToJson(const RoughnessParams& p) { return ToJson(p, RoughnessFields()); }
nlohmann::json ParamsToJson(const PtaParams& p) { return ToJson(p, PtaFields()); }
nlohmann::json ParamsToJson(const ControllerParams& p) { return ToJson(p, ControllerFields()); }

bool SameParams(const RoughnessParams& a, const RoughnessParams& b) {
  return SameFields(a, b, RoughnessFields());
}
bool SameParams(const PtaParams& a, const PtaParams& b) { return SameFields(a, b, PtaFields()); }
bool SameParams(const ControllerParams& a, const ControllerParams& b) {
  return SameFields(a, b, ControllerFields());
}

AlgorithmParams::AlgorithmParams() {
  for (const MethodInfo* m : MethodsWithOwnSection()) {
    methods[m->section] = m->default_params(RoverLimits{});
  }
}

void SetParam(AlgorithmParams& params, std::string_view key, std::string_view value) {
  const size_t dot = key.find('.');
  const std::string_view section = key.substr(0, dot);
  const std::string_view name = dot == std::string_view::npos ? "" : key.substr(dot + 1);
  bool known = false;
  std::string names;
  const auto own = params.methods.find(std::string(section));
  if (section == "map") {
    known = SetFromText(params.map, RoughnessFields(), key, name, value);
    names = ParamNames(section);
  } else if (section == "pta") {
    known = SetFromText(params.pta, PtaFields(), key, name, value);
    names = ParamNames(section);
  } else if (own != params.methods.end()) {
    known = SetFromText(*own->second, key, name, value);
    names = JoinNames(own->second->infos());
  } else {
    std::string sections = "map.<name>, pta.<name>";
    for (const auto& [s, v] : params.methods) sections += ", " + s + ".<name>";
    throw InputError("--set " + std::string(key) + ": unknown key, expected " + sections);
  }
  if (!known) {
    throw InputError("--set " + std::string(key) + ": unknown key, expected one of " +
                     std::string(section) + ".{" + names + "}");
  }
}

void ValidateParams(const AlgorithmParams& params) {
  auto validate = [](std::string_view section, auto&& check) {
    try {
      check();
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string(section) + " parameters: " + e.what());
    }
  };
  validate("map", [&] { params.map.Validate(); });
  validate("pta", [&] { params.pta.Validate(); });
  for (const auto& section_values : params.methods) {
    validate(section_values.first, [&] { section_values.second->Validate(); });
  }
}

nlohmann::json ParamsToJson(const ParamBlock& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const ParamInfo& i : p.infos()) {
    const double v = p.Get(i.name);
    if (i.integer) {
      j[std::string(i.name)] = static_cast<int>(v);
    } else {
      j[std::string(i.name)] = v;
    }
  }
  return j;
}

nlohmann::json ParamsToJson(const AlgorithmParams& params) {
  nlohmann::json j = {{"map", ParamsToJson(params.map)}, {"pta", ParamsToJson(params.pta)}};
  for (const auto& [section, values] : params.methods) j[section] = ParamsToJson(*values);
  return j;
}

std::string ParamNames(std::string_view section) {
  if (section == "map") return JoinNames(InfosOfTable(RoughnessFields()));
  if (section == "pta") return JoinNames(InfosOfTable(PtaFields()));
  if (section == "controller") return JoinNames(InfosOfTable(ControllerFields()));
  return "";
}

}  // namespace rover::scenarios
