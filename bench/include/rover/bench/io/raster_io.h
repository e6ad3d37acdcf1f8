// Readers and writers of raster files: DEM images in, GeoTIFF map layers out (and back in),
// all through GDAL (rover/scenarios/raster_file.h).
#ifndef ROVER_BENCH_IO_RASTER_IO_H_
#define ROVER_BENCH_IO_RASTER_IO_H_

#include <filesystem>
#include <string>

#include "rover/core/raster.h"
#include "rover/scenarios/raster_file.h"

namespace rover::bench {

// The heights of a DEM opened with OpenRasterFile: metres, image rows x image columns, row 0 =
// the image's first row (north), column 0 = west. Any raster GDAL reads (GeoTIFF, PNG, PDS3,
// PDS4, ISIS3, ...) of one band, its samples taken as DemSamplesOf says:
//  - 16-bit integers without a scale, offset or unit in the file (the bench's own 16-bit PNGs
//    and TIFFs): height = value * z_scale + z_offset;
//  - floats, or integers the file scales: the file's heights in metres (converted from its
//    unit); z_scale and z_offset are not applied. NaN stays NaN (no data).
// The band's no-data value, when it has one, marks no-data pixels; they become NaN.
// Throws InputError naming the file on a missing, unreadable, corrupt or empty image, on any
// other pixel type or channel count, on an infinite height, and on a z_scale or z_offset that
// is not finite or a z_scale of 0. Before any pixel is decoded, the image's size is checked
// against the input memory limit (rover/scenarios/memory_limit.h): what the reader holds per
// pixel plus `extra_bytes_per_pixel`, what the caller will make of each pixel. GDAL's own
// messages go into the InputError, never to stderr.
RasterValues ReadDemHeights(const RasterFile& file, double z_scale, double z_offset,
                            double extra_bytes_per_pixel = 0.0);
// OpenRasterFile then ReadDemHeights.
RasterValues ReadDem(const std::filesystem::path& path, double z_scale, double z_offset,
                     double extra_bytes_per_pixel = 0.0);

// Writes `raster` as a single-band 32-bit float GeoTIFF through GDAL's GTiff driver, one pixel
// per map cell, north-up, deflate-compressed strips: the geotransform puts pixel corner (0, 0)
// at the raster's north-west corner (origin_x, origin_y + rows * cell_size), pixels of
// cell_size; the CRS is `crs_wkt`, or when empty a local frame in metres (x east, y north:
// GeoTIFF's user-defined projected CS, citation "rover-bench local frame (x east, y north,
// metres)"); no-data NaN; `description` goes to ImageDescription. The file is written under a
// temporary name beside `path` and renamed over it, so readers never see a partial file.
// Throws std::invalid_argument on an empty raster, a cell size that is not positive and
// finite, or values whose shape is not box.rows() x box.cols(); std::runtime_error on any
// I/O failure (the target is then left untouched).
void WriteGeoTiff(const std::filesystem::path& path, const rover::Raster& raster,
                  const std::string& description, const std::string& crs_wkt = "");

// Reads a single-band 32-bit float GeoTIFF as WriteGeoTiff writes it (or wrote it before it
// used GDAL): the cell size from the geotransform (square cells), the box from i_min =
// round(west / cell_size), j_min = round(south / cell_size) and the image size. NaN and
// no-data pixels are NaN. Throws InputError naming the file on a missing or corrupt file,
// another format or pixel type, no georeferencing or pixels that are not square, or an origin
// that is not on the cell grid.
rover::Raster ReadGeoTiff(const std::filesystem::path& path);

}  // namespace rover::bench

#endif  // ROVER_BENCH_IO_RASTER_IO_H_
