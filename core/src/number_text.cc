#include "rover/core/number_text.h"

#include <charconv>
#include <cmath>
#include <system_error>

namespace rover {
namespace {

// Large enough for any double in either format (fixed: up to 309 integer digits and 17 more).
constexpr int kBuffer = 400;

std::string Format(double v, bool positional) {
  if (v == 0.0) v = 0.0;  // -0 -> 0
  char buf[kBuffer];
  const auto [end, ec] = positional ? std::to_chars(buf, buf + kBuffer, v, std::chars_format::fixed)
                                    : std::to_chars(buf, buf + kBuffer, v);
  // Cannot happen with this buffer; a number is still better than nothing in a message.
  if (ec != std::errc()) return std::to_string(v);
  return std::string(buf, end);
}

}  // namespace

std::string ShortestText(double v) { return Format(v, false); }

std::string ReadableText(double v) {
  const double a = std::abs(v);
  return Format(v, v == 0 || (a >= 1e-5 && a < 1e15));
}

}  // namespace rover
