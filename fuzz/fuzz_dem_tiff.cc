// libFuzzer target: the TIFF readers of rover/bench/io/raster_io.h on the input as a .tif
// file: ReadDem (16-bit or float heights) and ReadGeoTiff (the float GeoTIFF layers `map`
// writes, read back by tests and tools).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "rover/bench/io/raster_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = rover::fuzz::WriteInputFile(rover::fuzz::AsText(data, size), ".tif");
  rover::fuzz::RunReader("fuzz_dem_tiff", [&] { rover::bench::ReadDem(path, 0.001, 0.0); });
  rover::fuzz::RunReader("fuzz_dem_tiff", [&] { rover::bench::ReadGeoTiff(path); });
  return 0;
}
