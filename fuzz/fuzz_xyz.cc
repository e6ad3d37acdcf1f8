// libFuzzer target: the XYZ reader of rover/bench/io/point_cloud.h on the input's bytes.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "rover/bench/io/point_cloud.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rover::fuzz::RunReader("fuzz_xyz", [&] {
    rover::bench::ParsePointCloud(rover::fuzz::AsText(data, size), "input.xyz");
  });
  return 0;
}
