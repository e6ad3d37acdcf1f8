// libFuzzer target: the DEM reader (rover/bench/io/raster_io.h, ReadDem, through GDAL) on the
// input as a .png file in memory. GDAL picks its driver by the content, so inputs may drift
// into other formats too; fuzz_dem_tiff starts from TIFFs.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "memory_file.h"
#include "rover/bench/io/raster_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const rover::fuzz::MemoryFile file("fuzz_dem_png/input.png", data, size);
  rover::fuzz::RunReader("fuzz_dem_png", [&] { rover::bench::ReadDem(file.path(), 0.001, 0.0); });
  return 0;
}
