// Unit conversions every module uses, one definition each.
#ifndef ROVER_CORE_UNITS_H_
#define ROVER_CORE_UNITS_H_

#include <numbers>

namespace rover {

inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
inline constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

}  // namespace rover

#endif  // ROVER_CORE_UNITS_H_
