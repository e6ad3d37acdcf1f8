// libFuzzer target: the suite file reader (rover/bench/common/suite_file.h) on the input.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "rover/bench/common/suite_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rover::fuzz::RunReader("fuzz_suite", [&] {
    rover::bench::ParseSuite(rover::fuzz::AsText(data, size), "input.yaml", "suites");
  });
  return 0;
}
