// Validation of parameter structs: a bad value is a clear error naming the struct, the
// parameter, its value and the valid range, never a silent clamp.
#ifndef ROVER_CORE_PARAM_CHECK_H_
#define ROVER_CORE_PARAM_CHECK_H_

#include <sstream>
#include <stdexcept>
#include <string_view>

namespace rover {

// Throws std::invalid_argument unless lo <= value <= hi (NaN always fails).
template <typename T>
void CheckRange(std::string_view owner, std::string_view name, T value, T lo, T hi,
                std::string_view unit) {
  if (value >= lo && value <= hi) return;
  std::ostringstream m;
  m << owner << "." << name << " = " << value << (unit.empty() ? "" : " ") << unit
    << " is out of range: expected " << lo << " <= " << name << " <= " << hi;
  throw std::invalid_argument(m.str());
}

// Throws std::invalid_argument unless lo < value <= hi (NaN always fails).
template <typename T>
void CheckRangeOpen(std::string_view owner, std::string_view name, T value, T lo, T hi,
                    std::string_view unit) {
  if (value > lo && value <= hi) return;
  std::ostringstream m;
  m << owner << "." << name << " = " << value << (unit.empty() ? "" : " ") << unit
    << " is out of range: expected " << lo << " < " << name << " <= " << hi;
  throw std::invalid_argument(m.str());
}

}  // namespace rover

#endif  // ROVER_CORE_PARAM_CHECK_H_
