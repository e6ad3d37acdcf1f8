// Raster files through GDAL (Debian bookworm's GDAL 3.6): DEMs in, from any raster GDAL reads
// (GeoTIFF, PNG, PDS3 and PDS4 labels, ISIS3 cubes, VRT, ...) with the georeferencing the file
// gives, and single-band float GeoTIFFs out. `rover-bench map --dem` and its GeoTIFF layers
// (rover/bench/io/raster_io.h) and a scenario standing on a DEM (`terrain.base: {type: dem}`,
// scenario.h) go through it. GDAL's own headers and types stay in raster_file.cc.
//
// Every reader here throws InputError naming the file on bad input (what was expected and what
// was found), and checks every size the file declares against the input memory limit
// (memory_limit.h) before it allocates for it. GDAL's messages go into the InputError, never to
// stderr. Paths may be GDAL virtual paths (/vsimem/..., /vsizip/...).
#ifndef ROVER_SCENARIOS_RASTER_FILE_H_
#define ROVER_SCENARIOS_RASTER_FILE_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rover/core/raster.h"

namespace rover {

// Where a north-up raster's pixels are, in metres (x east, y north, the file's CRS): pixel
// (col, row) covers x in [west + col * pixel_x, west + (col + 1) * pixel_x] and y in
// [north - (row + 1) * pixel_y, north - row * pixel_y]; its centre is a DEM's post.
struct RasterGeoreference {
  double west = 0.0, north = 0.0;     // m, the raster's west and north edges
  double pixel_x = 0.0, pixel_y = 0.0;  // m, > 0: a pixel's width (east) and height (south)
  // The file's CRS: its name and WKT, "" when the file gives none (its coordinates are then
  // taken as metres); the CRS's linear unit in metres (west, north and the pixel size above are
  // converted to metres already).
  std::string crs_name;
  std::string crs_wkt;
  double crs_unit_metres = 1.0;

  double PostX(int64_t col) const { return west + (static_cast<double>(col) + 0.5) * pixel_x; }
  double PostY(int64_t row) const { return north - (static_cast<double>(row) + 0.5) * pixel_y; }
};

// What a raster file says about itself and its first band, read without its pixels.
struct RasterFile {
  enum class Sample { kUnsigned, kSigned, kFloat, kComplex };

  std::string path;
  std::vector<std::string> files;  // every file of the dataset (a PDS4 label and its data, ...)
  std::string format;  // "PNG", "TIFF", or GDAL's driver name: "PDS4", "ISIS3", "PDS", ...
  int64_t cols = 0, rows = 0;
  int bands = 0;
  int bits = 0;  // of band 1's samples
  Sample sample = Sample::kUnsigned;
  bool palette = false;                 // band 1 has a colour table
  std::optional<double> scale, offset;  // band 1's value = sample * scale + offset, if given
  std::string unit;                     // band 1's unit of values ("" none)
  std::optional<double> nodata;         // band 1's no-data sample value (NaN samples always are)
  std::optional<RasterGeoreference> georef;  // nullopt: the file does not say where it is

  // "16-bit unsigned integer 1-channel TIFF", "8-bit 3-channel PNG", for messages.
  std::string Describe() const;
};

// Opens `path` with GDAL and reads what RasterFile holds. InputError on a missing, empty,
// unreadable or corrupt file, one GDAL opens as no raster, an empty raster, and on
// georeferencing the bench cannot use: a rotated or sheared or south-up geotransform, a
// geographic (degrees) or geocentric CRS, ground control points without a geotransform.
RasterFile OpenRasterFile(const std::filesystem::path& path);

// How a DEM's samples become heights in metres, from what the file says:
//  - integers without a scale, an offset or a unit in the file (the bench's own 16-bit PNGs
//    and TIFFs of counts), 16-bit only: `counts`, height = sample * z_scale + z_offset, the
//    caller's (`map --z-scale`, a scenario's `terrain.base.z_scale`);
//  - floats, or integers the file gives a scale, offset or unit for: height = sample * scale +
//    offset, the file's scale and offset times its unit in metres (m, km, cm, mm, ft; none =
//    metres).
struct DemSamples {
  bool counts = false;
  double scale = 1.0, offset = 0.0;  // when !counts
};
// InputError unless `file` is one band of such samples, or its unit is not a length.
DemSamples DemSamplesOf(const RasterFile& file);

// A block of pixels: columns [col, col + cols), rows [row, row + rows).
struct PixelWindow {
  int64_t col = 0, row = 0, cols = 0, rows = 0;
};
inline PixelWindow WholeRaster(const RasterFile& f) { return {0, 0, f.cols, f.rows}; }

// How band 1's samples become values: sample * scale + offset as a float (the sample itself
// when scale is 1 and offset 0, so that -0 and NaN survive); the band's no-data value and NaN
// become NaN. With `finite`, an infinite value is an InputError naming its row and column.
struct SampleTransform {
  double scale = 1.0, offset = 0.0;
  bool finite = true;
};

// Band 1 over `window` (inside the raster), row 0 = the window's northernmost row. Before any
// pixel is read, the window is checked against the input memory limit: what this holds per
// pixel plus `extra_bytes_per_pixel` (what the caller will make of each pixel). InputError on
// a corrupt or truncated file.
RasterValues ReadRasterValues(const RasterFile& file, const PixelWindow& window,
                              const SampleTransform& transform,
                              double extra_bytes_per_pixel = 0.0);

// Writes `values` (row 0 north) as a single-band 32-bit float GeoTIFF with GDAL's GTiff driver:
// north-up at `georef` (its west and north edges, pixel size; its CRS, or, when crs_wkt is
// empty, a local frame "rover-bench local frame (x east, y north, metres)"), no-data NaN,
// deflate-compressed strips with the floating-point predictor, `description` as
// TIFFTAG_IMAGEDESCRIPTION; BigTIFF above 3.5 GiB of pixels. Writes `path` itself (callers
// write to a temporary and rename). std::runtime_error with GDAL's message on any failure.
void WriteFloatGeoTiff(const std::filesystem::path& path, const RasterValues& values,
                       const RasterGeoreference& georef, const std::string& description);

// The size and SHA-256 (lower-case hex) of `files`' contents, one after the other: what a run
// records of the DEM it stood on. For one file, the sha256 is `sha256sum`'s. InputError naming
// a file that cannot be read.
struct FileDigest {
  uint64_t bytes = 0;
  std::string sha256;
};
FileDigest DigestFiles(const std::vector<std::string>& files);

}  // namespace rover

#endif  // ROVER_SCENARIOS_RASTER_FILE_H_
