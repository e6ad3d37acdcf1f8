// Readers and writers of raster files: DEM images in, GeoTIFF map layers out (and back in).
#ifndef ROVER_BENCH_IO_RASTER_IO_H_
#define ROVER_BENCH_IO_RASTER_IO_H_

#include <filesystem>
#include <string>

#include "rover/core/raster.h"

namespace rover::bench {

// Reads a DEM image: heights in metres, image rows x image columns, row 0 = the image's first
// row (north), column 0 = west. The format is taken from the file's content, not its name:
//  - a single-channel 16-bit PNG, or a single-channel 16-bit (unsigned or signed) integer TIFF:
//    height = value * z_scale + z_offset;
//  - a single-channel 32-bit or 64-bit float TIFF, already in metres: z_scale and z_offset are
//    not applied; NaN pixels stay NaN (no data).
// A TIFF's GDAL_NODATA value (tag 42113), when present, marks no-data pixels; they become NaN.
// Throws InputError naming the file on a missing, unreadable, corrupt or empty image, on
// any other pixel type or channel count, on an infinite float pixel, and on a z_scale or
// z_offset that is not finite or a z_scale of 0. Before any pixel is decoded, the image's
// size is checked against the input memory limit (rover/scenarios/memory_limit.h): what the
// reader holds per pixel plus `extra_bytes_per_pixel`, what the caller will make of each pixel.
// libpng's and libtiff's own messages go into the InputError, never to stderr.
RasterValues ReadDem(const std::filesystem::path& path, double z_scale, double z_offset,
                     double extra_bytes_per_pixel = 0.0);

// Writes `raster` as a single-band 32-bit float GeoTIFF, one pixel per map cell, north up,
// deflate-compressed strips: ModelPixelScaleTag = (cell_size, cell_size, 0), ModelTiepointTag
// ties pixel corner (0, 0) to the raster's north-west corner (origin_x, origin_y + rows *
// cell_size), GeoKeys say projected, PixelIsArea, user-defined local frame in metres;
// GDAL_NODATA = "nan"; `description` goes to ImageDescription. The file is written under a
// temporary name beside `path` and renamed over it, so readers never see a partial file.
// Throws std::invalid_argument on an empty raster, a cell size that is not positive and
// finite, or values whose shape is not box.rows() x box.cols(); std::runtime_error on any
// I/O failure (the target is then left untouched).
void WriteGeoTiff(const std::filesystem::path& path, const rover::Raster& raster,
                  const std::string& description);

// Reads a single-band 32-bit float GeoTIFF as WriteGeoTiff writes it: the cell size from
// ModelPixelScaleTag (square cells), the origin from ModelTiepointTag (a PixelIsPoint file is
// shifted by half a cell), the box from i_min = round(origin_x / cell_size), j_min =
// round(origin_y / cell_size) and the image size. NaN and GDAL_NODATA pixels are NaN.
// Throws InputError naming the file on a missing or corrupt file, another pixel type, missing
// or inconsistent georeferencing tags, or an origin that is not on the cell grid.
rover::Raster ReadGeoTiff(const std::filesystem::path& path);

}  // namespace rover::bench

#endif  // ROVER_BENCH_IO_RASTER_IO_H_
