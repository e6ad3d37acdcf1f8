// libFuzzer target: the TIFF readers of rover/bench/io/raster_io.h (through GDAL) on the input
// as a .tif file in memory: ReadDem (16-bit or float heights) and ReadGeoTiff (the float
// GeoTIFF layers `map` writes, read back by tests and tools).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "memory_file.h"
#include "rover/bench/io/raster_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const rover::fuzz::MemoryFile file("fuzz_dem_tiff/input.tif", data, size);
  rover::fuzz::RunReader("fuzz_dem_tiff", [&] { rover::bench::ReadDem(file.path(), 0.001, 0.0); });
  rover::fuzz::RunReader("fuzz_dem_tiff", [&] { rover::bench::ReadGeoTiff(file.path()); });
  return 0;
}
