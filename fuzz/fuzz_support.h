// What the fuzz targets share: the outcome rule.
//
// A reader's documented error on bad input is rover::InputError (the command exits 2 with its
// message): an input that ends in it is a normal outcome. Anything else that escapes a reader
// (std::bad_alloc from a size nobody checked, std::out_of_range, a cv::Exception) is a finding,
// and so are a crash, a sanitizer report, a hang (-timeout) and memory past -rss_limit_mb.
#ifndef ROVER_FUZZ_FUZZ_SUPPORT_H_
#define ROVER_FUZZ_FUZZ_SUPPORT_H_


#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "rover/scenarios/input_error.h"
#include "rover/scenarios/memory_limit.h"

namespace rover::fuzz {

// The memory an input may ask for in a fuzz run: well below -rss_limit_mb=2048, so that an
// input which would take more is refused by the readers' own estimate (bad input) before it
// allocates, and anything the estimate misses shows as a finding.
inline constexpr int64_t kFuzzMemoryLimit = int64_t{64} << 20;

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs `read` on one input: InputError is the reader saying "bad input", which is fine; any
// other exception is reported and aborts, so libFuzzer keeps the input as a crash.
template <typename Read>
void RunReader(const char* target, Read&& read) {
  static const bool limited = [] {
    SetInputMemoryLimit(kFuzzMemoryLimit);
    return true;
  }();
  (void)limited;
  try {
    read();
  } catch (const InputError&) {
    // The documented outcome of bad input.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: finding: an exception other than InputError escaped: %s\n", target,
                 e.what());
    std::abort();
  }
}

}  // namespace rover::fuzz

#endif  // ROVER_FUZZ_FUZZ_SUPPORT_H_
