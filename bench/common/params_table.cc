#include "bench/common/params_table.h"

#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "bench/common/input_error.h"

namespace rover::bench {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// One parameter: a double or an int member, and the factor from file units to struct units.
template <typename P>
struct Field {
  std::string_view name;
  double P::*real = nullptr;
  int P::*integer = nullptr;
  double to_struct = 1.0;  // kRadPerDeg for angles
};

const std::vector<Field<RoughnessParams>>& RoughnessFields() {
  using P = RoughnessParams;
  static const std::vector<Field<P>> fields = {
      {"cell_size", &P::cell_size},
      {"K", nullptr, &P::K},
      {"omega", &P::omega},
      {"roll_limit", &P::roll_limit, nullptr, kRadPerDeg},
      {"pitch_limit", &P::pitch_limit, nullptr, kRadPerDeg},
      {"eta", &P::eta},
      {"delta", &P::delta},
      {"alpha", &P::alpha},
      {"psi", &P::psi},
      {"residual_scale", &P::residual_scale},
      {"singular_tolerance", &P::singular_tolerance},
      {"forget_time_constant", &P::forget_time_constant},
  };
  return fields;
}

const std::vector<Field<PtaParams>>& PtaFields() {
  using P = PtaParams;
  static const std::vector<Field<P>> fields = {
      {"cell_size", &P::cell_size}, {"delta", &P::delta}, {"alpha", &P::alpha},
      {"sigma0", &P::sigma0},       {"b", &P::b},         {"M", nullptr, &P::M},
      {"scan_period", &P::scan_period},
  };
  return fields;
}

template <typename P>
bool SetField(P& p, const std::vector<Field<P>>& fields, std::string_view key,
              std::string_view name, std::string_view text) {
  for (const Field<P>& f : fields) {
    if (f.name != name) continue;
    double v = 0.0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, v);
    if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
      throw InputError(std::string(key) + ": expected a number, found '" + std::string(text) +
                       "'");
    }
    if (f.integer != nullptr) {
      if (v != std::floor(v) || std::abs(v) > 1e9) {
        throw InputError(std::string(key) + ": expected an integer, found '" +
                         std::string(text) + "'");
      }
      p.*f.integer = static_cast<int>(v);
    } else {
      p.*f.real = v * f.to_struct;
    }
    return true;
  }
  return false;
}

template <typename P>
nlohmann::json FieldsToJson(const P& p, const std::vector<Field<P>>& fields) {
  nlohmann::json j = nlohmann::json::object();
  for (const Field<P>& f : fields) {
    j[std::string(f.name)] =
        f.integer != nullptr ? nlohmann::json(p.*f.integer) : nlohmann::json(p.*f.real / f.to_struct);
  }
  return j;
}

template <typename P>
std::string Names(const std::vector<Field<P>>& fields) {
  std::string s;
  for (const Field<P>& f : fields) s += (s.empty() ? "" : ", ") + std::string(f.name);
  return s;
}

}  // namespace

void SetParam(AlgorithmParams& params, std::string_view key, std::string_view value) {
  const size_t dot = key.find('.');
  const std::string_view section = key.substr(0, dot);
  const std::string_view name = dot == std::string_view::npos ? "" : key.substr(dot + 1);
  bool known = false;
  if (section == "map") {
    known = SetField(params.map, RoughnessFields(), key, name, value);
  } else if (section == "pta") {
    known = SetField(params.pta, PtaFields(), key, name, value);
  } else {
    throw InputError("--set " + std::string(key) +
                     ": unknown key, expected map.<name> or pta.<name>");
  }
  if (!known) {
    throw InputError("--set " + std::string(key) + ": unknown key, expected one of " +
                     std::string(section) + ".{" + ParamNames(section) + "}");
  }
}

void ValidateParams(const AlgorithmParams& params) {
  try {
    params.map.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("map parameters: ") + e.what());
  }
  try {
    params.pta.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("pta parameters: ") + e.what());
  }
}

nlohmann::json ParamsToJson(const AlgorithmParams& params) {
  return {{"map", FieldsToJson(params.map, RoughnessFields())},
          {"pta", FieldsToJson(params.pta, PtaFields())}};
}

std::string ParamNames(std::string_view section) {
  return section == "map" ? Names(RoughnessFields()) : Names(PtaFields());
}

}  // namespace rover::bench
