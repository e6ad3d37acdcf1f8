// libFuzzer target: the DEM reader (rover/bench/io/raster_io.h, ReadDem) on the input as a
// .png file. ReadDem tells PNG from TIFF by the signature, so inputs may drift into the TIFF
// reader too; fuzz_dem_tiff starts from TIFFs.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "rover/bench/io/raster_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = rover::fuzz::WriteInputFile(rover::fuzz::AsText(data, size), ".png");
  rover::fuzz::RunReader("fuzz_dem_png", [&] { rover::bench::ReadDem(path, 0.001, 0.0); });
  return 0;
}
