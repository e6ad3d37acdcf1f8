#include "rover/core/param_table.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>

#include "rover/core/number_text.h"
#include "rover/core/units.h"

namespace rover {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

double RadiansFromDegrees(double deg) { return deg * kRadiansPerDegree; }

double DegreesFromRadians(double rad) {
  const double guess = rad / kRadiansPerDegree;
  if (!std::isfinite(guess)) return guess;
  // The degrees the radians came from are within an ulp or two of the quotient; of those that
  // map back exactly, the one with the shortest decimal form (30, not 29.999999999999996).
  auto digits = [](double d) { return ShortestText(d).size(); };
  double best = guess;
  bool exact = RadiansFromDegrees(guess) == rad;
  double up = guess, down = guess;
  for (int k = 0; k < 4; ++k) {
    up = std::nextafter(up, kInf);
    down = std::nextafter(down, -kInf);
    for (double c : {down, up}) {
      if (RadiansFromDegrees(c) != rad) continue;
      if (!exact || digits(c) < digits(best)) best = c;
      exact = true;
    }
  }
  return best;  // nothing maps back exactly (radians not from a file): the quotient
}

std::string JoinNames(const std::vector<ParamInfo>& infos) {
  std::string s;
  for (const ParamInfo& i : infos) s += (s.empty() ? "" : ", ") + std::string(i.name);
  return s;
}

bool ParamBlock::SameAs(const ParamBlock& other) const {
  const std::vector<ParamInfo>& mine = infos();
  if (mine.size() != other.infos().size()) return false;
  for (const ParamInfo& i : mine) {
    double theirs = 0;
    try {
      theirs = other.Get(i.name);
    } catch (const std::out_of_range&) {
      return false;
    }
    if (Get(i.name) != theirs) return false;
  }
  return true;
}

}  // namespace rover
