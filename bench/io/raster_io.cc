#include "rover/bench/io/raster_io.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "rover/bench/common/atomic_file.h"
#include "rover/bench/common/input_error.h"
#include "rover/core/number_text.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

constexpr char kGeoTiffExpected[] = "expected a single-band 32-bit float GeoTIFF";

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

// The cell index k with k * cell_size = coordinate, which must be (close to) an integer.
int64_t GridIndexOf(const fs::path& path, const char* what, double coordinate, double cell_size) {
  const double k = coordinate / cell_size;
  if (!std::isfinite(k) || std::abs(k) > 1e15 || std::abs(k - std::round(k)) > 1e-6) {
    Fail(path, std::string("expected the raster's ") + what + " on the grid of cell size " +
                   ReadableText(cell_size) + " m (a multiple of it), found " +
                   ReadableText(coordinate) + " m");
  }
  return static_cast<int64_t>(std::llround(k));
}

void CheckZ(const fs::path& path, double z_scale, double z_offset) {
  if (!std::isfinite(z_scale) || z_scale == 0.0 || !std::isfinite(z_offset)) {
    Fail(path, "expected a finite non-zero z scale and a finite z offset, found scale " +
                   ReadableText(z_scale) + ", offset " + ReadableText(z_offset));
  }
}

}  // namespace

RasterValues ReadDemHeights(const RasterFile& file, double z_scale, double z_offset,
                            double extra_bytes_per_pixel) {
  CheckZ(file.path, z_scale, z_offset);
  const DemSamples samples = DemSamplesOf(file);
  const SampleTransform transform = samples.counts
                                        ? SampleTransform{z_scale, z_offset, /*finite=*/true}
                                        : SampleTransform{samples.scale, samples.offset, true};
  return ReadRasterValues(file, WholeRaster(file), transform, extra_bytes_per_pixel);
}

RasterValues ReadDem(const fs::path& path, double z_scale, double z_offset,
                     double extra_bytes_per_pixel) {
  CheckZ(path, z_scale, z_offset);  // before the file, as ever
  return ReadDemHeights(OpenRasterFile(path), z_scale, z_offset, extra_bytes_per_pixel);
}

void WriteGeoTiff(const fs::path& path, const Raster& raster, const std::string& description,
                  const std::string& crs_wkt) {
  if (raster.box.empty()) throw std::invalid_argument("WriteGeoTiff: empty raster");
  if (!(raster.cell_size > 0.0) || !std::isfinite(raster.cell_size)) {
    throw std::invalid_argument("WriteGeoTiff: cell size " + ReadableText(raster.cell_size) +
                                " is not positive and finite");
  }
  if (raster.values.rows() != raster.rows() || raster.values.cols() != raster.cols()) {
    throw std::invalid_argument("WriteGeoTiff: values are " + std::to_string(raster.values.rows()) +
                                " x " + std::to_string(raster.values.cols()) + ", the box is " +
                                std::to_string(raster.rows()) + " x " +
                                std::to_string(raster.cols()));
  }
  if (raster.cols() > int64_t{1} << 30 || raster.rows() > int64_t{1} << 30) {
    throw std::invalid_argument("WriteGeoTiff: raster too large for one TIFF");
  }
  RasterGeoreference georef;
  georef.west = raster.origin_x();
  georef.north = raster.origin_y() + static_cast<double>(raster.rows()) * raster.cell_size;
  georef.pixel_x = georef.pixel_y = raster.cell_size;
  georef.crs_wkt = crs_wkt;
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    WriteFloatGeoTiff(temporary, raster.values, georef, description);
  });
}

Raster ReadGeoTiff(const fs::path& path) {
  const RasterFile file = OpenRasterFile(path);
  if (file.format != "TIFF") {
    Fail(path, std::string(kGeoTiffExpected) + ", found a file that is not a TIFF (" +
                   file.format + ")");
  }
  if (file.bands != 1 || file.bits != 32 || file.sample != RasterFile::Sample::kFloat) {
    Fail(path, std::string(kGeoTiffExpected) + ", found " + file.Describe());
  }
  if (!file.georef) {
    Fail(path, std::string(kGeoTiffExpected) +
                   " with its georeferencing (a geotransform), found no georeferencing");
  }
  const RasterGeoreference& g = *file.georef;
  const double cell_size = g.pixel_x;
  if (std::abs(g.pixel_y - cell_size) > 1e-9 * cell_size) {
    Fail(path, "expected square pixels of a positive size, found pixel size " +
                   ReadableText(g.pixel_x) + " x " + ReadableText(g.pixel_y));
  }
  const double south = g.north - static_cast<double>(file.rows) * cell_size;
  Raster raster;
  raster.cell_size = cell_size;
  raster.box.i_min = GridIndexOf(path, "west edge x", g.west, cell_size);
  raster.box.j_min = GridIndexOf(path, "south edge y", south, cell_size);
  raster.box.i_max = raster.box.i_min + file.cols;
  raster.box.j_max = raster.box.j_min + file.rows;
  raster.values = ReadRasterValues(file, WholeRaster(file), SampleTransform{1.0, 0.0, false});
  return raster;
}

}  // namespace rover::bench
