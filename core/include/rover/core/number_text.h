// Numbers as text, one way for the whole project: the scene files, the point clouds' headers,
// the scenario echo and the error messages all print a double with these two.
#ifndef ROVER_CORE_NUMBER_TEXT_H_
#define ROVER_CORE_NUMBER_TEXT_H_

#include <string>

namespace rover {

// The shortest text that reads back (strtod, from_chars, any XML or YAML reader) as exactly
// `v`: "0.2", "1e-07", "inf", "nan". -0 is written "0" (the file means the same number and the
// text does not depend on the sign of a zero the arithmetic happened to produce).
// Deterministic: the same double gives the same text on every machine.
std::string ShortestText(double v);

// For messages a person reads: like ShortestText, but positional (no exponent) for
// 1e-5 <= |v| < 1e15 ("40000000", not "4e+07"), still exact.
std::string ReadableText(double v);

}  // namespace rover

#endif  // ROVER_CORE_NUMBER_TEXT_H_
