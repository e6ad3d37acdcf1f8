// Numbers as text for messages and tables.
#ifndef ROVER_BENCH_COMMON_FORMAT_H_
#define ROVER_BENCH_COMMON_FORMAT_H_

#include <cstdio>
#include <string>

namespace rover::bench {

// `v` with `digits` decimals ("%.*f").
inline std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_FORMAT_H_
