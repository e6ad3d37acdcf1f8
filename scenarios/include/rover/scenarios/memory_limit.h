// How much memory one input may make a command allocate. Every size an input declares before
// its data (points, pixels, heightfield samples, rocks, map cells) is turned into an estimate of
// the bytes it will take, and checked here before anything is allocated: an input beyond the
// limit is bad input (exit 2) whose message says what it asked for and the limit, not a
// std::bad_alloc or an out-of-memory kill half-way.
#ifndef ROVER_SCENARIOS_MEMORY_LIMIT_H_
#define ROVER_SCENARIOS_MEMORY_LIMIT_H_

#include <cstdint>
#include <string>

namespace rover {

// 8 GiB: a third of the 24 GB machines the bench runs on.
inline constexpr int64_t kDefaultInputMemoryLimit = int64_t{8} << 30;

// The limit in force (bytes); kDefaultInputMemoryLimit unless set.
int64_t InputMemoryLimit();
// Sets it for the process (the fuzz targets run under a smaller one).
void SetInputMemoryLimit(int64_t bytes);

// "N MB": `bytes` rounded up to whole MiB ("unbounded" if not finite), for messages.
std::string MegabytesText(double bytes);

// Throws InputError "<where>: <what> would take about N MB of memory, more than the M MB one
// input may take" when `bytes` exceeds the limit (or is not finite).
void CheckInputMemory(const std::string& where, const std::string& what, double bytes);

}  // namespace rover

#endif  // ROVER_SCENARIOS_MEMORY_LIMIT_H_
