// DEM files the tests make themselves through GDAL's C API (and GDAL's own command-line
// tools), so that the readers under test are checked against files they did not write.
#ifndef ROVER_TESTS_SUPPORT_GDAL_DEM_H_
#define ROVER_TESTS_SUPPORT_GDAL_DEM_H_

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rover::testing {

// A single-band raster: `values` row-major, row 0 north, stored as `type` (GDAL's name:
// "Float32", "Int16", "UInt16", ...).
struct TestDem {
  int cols = 0, rows = 0;
  std::vector<double> values;
  std::string type = "Float32";
  // GDAL's geotransform (x0, pixel width, row rotation, y0, column rotation, -pixel height);
  // nullopt: none written.
  std::optional<std::array<double, 6>> geotransform;
  std::string srs;  // anything OSRSetFromUserInput takes (WKT, PROJ, EPSG:n); "" none
  std::optional<double> nodata, scale, offset;
  std::string unit;  // the band's unit of values; "" none
};

// Writes `dem` at `path` with `driver` ("GTiff", "PNG" through a MEM copy, ...); fails the
// test (ADD_FAILURE) on any GDAL error.
void WriteTestDem(const std::filesystem::path& path, const TestDem& dem,
                  const std::string& driver = "GTiff");

// Runs GDAL's `gdal_translate -q ARGS SOURCE TARGET` (its warnings dropped); true on success.
bool GdalTranslate(const std::string& args, const std::filesystem::path& source,
                   const std::filesystem::path& target);

// A Mars equirectangular projection (spherical, radius 3396190 m), in metres: what HiRISE and
// CTX DTMs come in.
inline constexpr char kMarsEquirectangular[] =
    "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=m +no_defs";

}  // namespace rover::testing

#endif  // ROVER_TESTS_SUPPORT_GDAL_DEM_H_
