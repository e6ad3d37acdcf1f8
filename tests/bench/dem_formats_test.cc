// Real DEMs in, through GDAL: DEMs the tests make themselves (an analytic surface written as a
// GeoTIFF through GDAL's C API, converted with the real gdal_translate to PDS4 and ISIS3), read
// by the DEM reader (rover/bench/io/raster_io.h, rover/scenarios/raster_file.h) and by
// `rover-bench map --dem`: the heights at every post, the georeferencing (origin, pixel size on
// both axes), no data as unknown, units, and the DEMs the bench cannot use as exit-2 errors.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rover/bench/common/input_error.h"
#include "rover/bench/io/raster_io.h"
#include "rover/core/roughness.h"
#include "rover/testing/analytic_terrain.h"
#include "rover/testing/command.h"
#include "rover/testing/gdal_dem.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::GdalTranslate;
using ::rover::testing::kMarsEquirectangular;
using ::rover::testing::RastersNear;
using ::rover::testing::ReadFileText;
using ::rover::testing::ShellQuoted;
using ::rover::testing::TestDem;
using ::rover::testing::WriteTestDem;
using ::testing::HasSubstr;

// The message of the InputError `read` throws.
std::string ErrorOf(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

// An analytic surface on pixels of 0.5 m x 0.25 m (not square), 37 x 23, the west edge at
// x = 2,500,000 m and the north edge at y = 1,200,000 m of Mars's equirectangular projection,
// with a no-data hole of three pixels.
constexpr int kCols = 37, kRows = 23;
constexpr double kWest = 2.5e6, kNorth = 1.2e6, kPixelX = 0.5, kPixelY = 0.25;

double Analytic(double x, double y) {
  return -1800.0 + 0.01 * (x - kWest) - 0.03 * (y - kNorth) + std::sin(0.7 * x) * std::cos(y);
}
bool InHole(int c, int r) { return r == 7 && c >= 11 && c <= 13; }

TestDem AnalyticDem() {
  TestDem dem;
  dem.cols = kCols;
  dem.rows = kRows;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const double x = kWest + (c + 0.5) * kPixelX, y = kNorth - (r + 0.5) * kPixelY;
      dem.values.push_back(InHole(c, r) ? -9999.0 : static_cast<float>(Analytic(x, y)));
    }
  }
  dem.geotransform = {{kWest, kPixelX, 0.0, kNorth, 0.0, -kPixelY}};
  dem.srs = kMarsEquirectangular;
  dem.nodata = -9999.0;
  return dem;
}

class DemFormatsTest : public rover::testing::TempDirTest {
 protected:
  rover::testing::CommandResult Run(const std::vector<std::string>& args) {
    return rover::testing::RunTool(ROVER_BENCH_EXE, args, dir_ / "scratch");
  }
  // `map` on these arguments exits 2 with one line naming every needle, writing nothing.
  void ExpectMapRejected(std::vector<std::string> args, const std::vector<std::string>& needles) {
    args.insert(args.begin(), "map");
    args.insert(args.end(), {"--out", (dir_ / "rejected").string()});
    const rover::testing::CommandResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const std::string& n : needles) EXPECT_THAT(r.err, HasSubstr(n));
    EXPECT_FALSE(fs::exists(dir_ / "rejected"));
  }
};

// ---- The reader --------------------------------------------------------------------------

TEST_F(DemFormatsTest, GeoTiffPds4AndIsis3GiveTheAnalyticHeightsAtEveryPostAndTheGeoreferencing) {
  WriteTestDem(dir_ / "dem.tif", AnalyticDem());
  ASSERT_TRUE(GdalTranslate("-of PDS4", dir_ / "dem.tif", dir_ / "dem.xml"));
  // ISIS3's mapping group has one pixel resolution: its cube gets square pixels of 0.5 m (the
  // same heights, the pixels twice as tall).
  ASSERT_TRUE(GdalTranslate("-a_ullr " + std::to_string(kWest) + " " + std::to_string(kNorth) +
                                " " + std::to_string(kWest + kCols * kPixelX) + " " +
                                std::to_string(kNorth - kRows * kPixelX) + " -of ISIS3",
                            dir_ / "dem.tif", dir_ / "dem.cub"));
  for (const auto& [name, format] : {std::pair{"dem.tif", "TIFF"}, {"dem.xml", "PDS4"},
                                     {"dem.cub", "ISIS3"}}) {
    SCOPED_TRACE(name);
    const RasterFile file = OpenRasterFile(dir_ / name);
    EXPECT_EQ(file.format, format);
    EXPECT_EQ(file.cols, kCols);
    EXPECT_EQ(file.rows, kRows);
    ASSERT_TRUE(file.georef.has_value());
    EXPECT_NEAR(file.georef->west, kWest, 1e-6);
    EXPECT_NEAR(file.georef->north, kNorth, 1e-6);
    EXPECT_NEAR(file.georef->pixel_x, kPixelX, 1e-12);
    EXPECT_NEAR(file.georef->pixel_y, format == std::string("ISIS3") ? kPixelX : kPixelY, 1e-12);
    EXPECT_FALSE(file.georef->crs_wkt.empty());
    EXPECT_EQ(file.georef->crs_unit_metres, 1.0);
    // The z scale is for counts; these are floats in metres.
    const RasterValues heights = ReadDem(dir_ / name, 1000.0, 7.0);
    ASSERT_EQ(heights.rows(), kRows);
    ASSERT_EQ(heights.cols(), kCols);
    const std::vector<double> values = AnalyticDem().values;
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kCols; ++c) {
        if (InHole(c, r)) {
          EXPECT_TRUE(std::isnan(heights(r, c))) << c << ", " << r;
        } else {
          ASSERT_EQ(heights(r, c), static_cast<float>(values[r * kCols + c])) << c << ", " << r;
        }
      }
    }
  }
}

TEST_F(DemFormatsTest, HeightsTakeTheFilesScaleAndUnitAndCountsTakeTheZScale) {
  TestDem dem;
  dem.cols = 4;
  dem.rows = 3;
  dem.values = {0, 1, 2, 3, 100, 200, 300, 400, 65535, 7, 8, 9};
  dem.type = "UInt16";
  // Counts: the caller's z scale and offset.
  WriteTestDem(dir_ / "counts.tif", dem);
  EXPECT_TRUE(DemSamplesOf(OpenRasterFile(dir_ / "counts.tif")).counts);
  RasterValues h = ReadDem(dir_ / "counts.tif", 0.5, -2.0);
  for (int k = 0; k < 12; ++k) ASSERT_EQ(h(k / 4, k % 4), static_cast<float>(dem.values[k] * 0.5 - 2));
  // Counts the file scales (a PDS DTM of 16-bit integers): the file's scale and offset.
  dem.scale = 0.01;
  dem.offset = -100.0;
  WriteTestDem(dir_ / "scaled.tif", dem);
  h = ReadDem(dir_ / "scaled.tif", 0.5, -2.0);
  for (int k = 0; k < 12; ++k) {
    ASSERT_EQ(h(k / 4, k % 4), static_cast<float>(dem.values[k] * 0.01 - 100.0));
  }
  // Heights in km: converted to metres; in a unit that is no length: an error.
  TestDem km = dem;
  km.type = "Float32";
  km.scale.reset();
  km.offset.reset();
  km.unit = "km";
  WriteTestDem(dir_ / "km.tif", km);
  h = ReadDem(dir_ / "km.tif", 1.0, 0.0);
  for (int k = 0; k < 12; ++k) ASSERT_EQ(h(k / 4, k % 4), static_cast<float>(km.values[k] * 1000.0));
  km.unit = "DN";
  WriteTestDem(dir_ / "dn.tif", km);
  EXPECT_EQ(ErrorOf([&] { ReadDem(dir_ / "dn.tif", 1.0, 0.0); }),
            (dir_ / "dn.tif").string() +
                ": expected heights in a unit of length (m, km, cm, mm or ft; none = m), found "
                "the band's unit 'DN'");
}

TEST_F(DemFormatsTest, ACrsInFeetIsConvertedToMetres) {
  TestDem dem = AnalyticDem();
  dem.srs = "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=ft +no_defs";
  WriteTestDem(dir_ / "feet.tif", dem);
  const RasterFile file = OpenRasterFile(dir_ / "feet.tif");
  ASSERT_TRUE(file.georef.has_value());
  EXPECT_DOUBLE_EQ(file.georef->crs_unit_metres, 0.3048);
  EXPECT_DOUBLE_EQ(file.georef->west, kWest * 0.3048);
  EXPECT_DOUBLE_EQ(file.georef->pixel_x, kPixelX * 0.3048);
  EXPECT_DOUBLE_EQ(file.georef->pixel_y, kPixelY * 0.3048);
}

// A pipe or a device would block the reader or never end; GDAL's network file systems would
// make the bench fetch what a scenario names.
TEST_F(DemFormatsTest, PipesAndNetworkPathsAreRefusedBeforeTheyAreRead) {
  const fs::path fifo = dir_ / "dem.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(ErrorOf([&] { ReadDem(fifo, 0.001, 0.0); }),
            fifo.string() + ": expected a regular file, found a device or pipe");
  for (const std::string path : {"/vsicurl/http://example.com/dtm.tif",
                                 "/vsizip//vsis3/bucket/dtm.zip/dtm.tif",
                                 "/vsizip/{/vsicurl/http://example.com/a.zip}/dtm.tif"}) {
    EXPECT_EQ(ErrorOf([&] { ReadDem(path, 0.001, 0.0); }),
              path + ": expected a local file, found a path of GDAL's network files");
  }
  // Local archives are local.
  WriteTestDem(dir_ / "dem.tif", AnalyticDem());
  ASSERT_EQ(std::system(("cd " + ShellQuoted(dir_.string()) + " && gzip -k dem.tif").c_str()), 0);
  const RasterValues zipped = ReadDem("/vsigzip/" + (dir_ / "dem.tif.gz").string(), 0.001, 0.0);
  const RasterValues plain = ReadDem(dir_ / "dem.tif", 0.001, 0.0);
  ASSERT_EQ(zipped.size(), plain.size());
  EXPECT_EQ(std::memcmp(zipped.data(), plain.data(), sizeof(float) * plain.size()), 0)
      << "the same heights, no data included, through /vsigzip/";
}

// ---- map --dem ---------------------------------------------------------------------------

// 6 m x 4 m of pixels 5 cm x 4 cm (not square), the north-west corner at (1000, 2000) of
// Mars's equirectangular projection: flat ground at 10 m with a 0.45 m box rock, and a no-data
// hole of 2 x 3 pixels.
constexpr int kMapCols = 120, kMapRows = 100;
constexpr double kMapWest = 1000.0, kMapNorth = 2000.0, kMapPx = 0.05, kMapPy = 0.04;
constexpr double kMapSouth = 1996.0;  // 2000 - 100 * 0.04

bool InMapHole(int c, int r) { return r >= 60 && r < 62 && c >= 20 && c < 23; }
double RockGround(double x, double y) {
  return 10.0 + (std::abs(x - 1003.2) < 0.3 && std::abs(y - 1997.4) < 0.3 ? 0.45 : 0.0);
}

TestDem RockDem() {
  TestDem dem;
  dem.cols = kMapCols;
  dem.rows = kMapRows;
  for (int r = 0; r < kMapRows; ++r) {
    for (int c = 0; c < kMapCols; ++c) {
      const double x = kMapWest + (c + 0.5) * kMapPx, y = kMapSouth + (kMapRows - r - 0.5) * kMapPy;
      dem.values.push_back(InMapHole(c, r) ? -32768.0 : RockGround(x, y));
    }
  }
  dem.geotransform = {{kMapWest, kMapPx, 0.0, kMapNorth, 0.0, -kMapPy}};
  dem.srs = kMarsEquirectangular;
  dem.nodata = -32768.0;
  return dem;
}

TEST_F(DemFormatsTest, MapOfAGeoreferencedDemIsWhereTheFileSaysWithItsHoleUnknown) {
  WriteTestDem(dir_ / "rock.tif", RockDem());
  ASSERT_TRUE(GdalTranslate("-of PDS4", dir_ / "rock.tif", dir_ / "rock.xml"));
  const fs::path out = dir_ / "out";
  rover::testing::CommandResult r = Run({"map", "--dem", (dir_ / "rock.tif").string(), "--layers",
                                         "point_count", "--out", out.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(out / "map.json"));
  const nlohmann::json& in = j["input"];
  EXPECT_EQ(in["format"], "TIFF");
  EXPECT_EQ(in["georeferenced"], true);
  EXPECT_EQ(in["pixel_size"], nlohmann::json({kMapPx, kMapPy}));
  EXPECT_EQ(in["extent"], nlohmann::json({kMapWest, kMapSouth, 1006.0, kMapNorth}));
  EXPECT_EQ(in["nodata_pixels"], 6);
  EXPECT_EQ(in["points_used"], kMapCols * kMapRows - 6);
  EXPECT_FALSE(in.contains("resolution")) << "the pixels are not square";
  // The cells of 0.2 m from x = 1000 and y = 1996: 30 x 20 of them.
  EXPECT_EQ(j["origin"], nlohmann::json({1000.0, 1996.0}));
  EXPECT_EQ(j["cols"], 30);
  EXPECT_EQ(j["rows"], 20);

  // The maps are those of one point per pixel with data, at the pixel's centre where the
  // georeferencing puts it.
  std::vector<Point> points;
  const std::vector<double> values = RockDem().values;
  for (int row = 0; row < kMapRows; ++row) {
    for (int c = 0; c < kMapCols; ++c) {
      if (InMapHole(c, row)) continue;
      points.push_back({kMapWest + (c + 0.5) * kMapPx, kMapSouth + (kMapRows - row - 0.5) * kMapPy,
                        static_cast<float>(values[row * kMapCols + c]), 0.0});
    }
  }
  RoughnessMap direct(RoughnessParams{});
  direct.AddPoints(points);
  direct.Update();
  const CellBox box{5000, 9980, 5030, 10000};
  const Raster roughness = ReadGeoTiff(out / "roughness.tif");
  ASSERT_EQ(roughness.box, box);
  EXPECT_TRUE(RastersNear(direct.Rasterize(RoughnessLayer::kRoughness, box), roughness, 0.0));
  EXPECT_GE(roughness.at({5016, 9987}), 0.9f) << "the rock, at x 1003.2, y 1997.4";
  // No data is unknown: the cell x in [1001, 1001.2], y in [1997.4, 1997.6] has the hole's 6
  // pixels (columns 20-22, rows 60-61) and 14 of its 4 x 5 pixels' points.
  const Raster count = ReadGeoTiff(out / "layers" / "point_count.tif");
  EXPECT_EQ(count.at({5005, 9987}), 14.0f);
  EXPECT_EQ(count.at({5006, 9987}), 20.0f);
  EXPECT_EQ(count.values.minCoeff(), 14.0f);

  // The layers are in the DEM's CRS, on the cells' grid.
  const rover::testing::CommandResult info = rover::testing::RunCommand(
      "gdalinfo -json " + ShellQuoted((out / "roughness.tif").string()), dir_ / "scratch");
  ASSERT_EQ(info.exit_code, 0);
  const nlohmann::json gdal = nlohmann::json::parse(info.out);
  const std::vector<double> transform = {1000.0, 0.2, 0.0, 2000.0, 0.0, -0.2};
  ASSERT_EQ(gdal["geoTransform"].size(), 6u);
  for (size_t k = 0; k < 6; ++k) EXPECT_NEAR(gdal["geoTransform"][k].get<double>(), transform[k], 1e-9);
  EXPECT_THAT(gdal["coordinateSystem"]["wkt"].get<std::string>(),
              HasSubstr("Equidistant Cylindrical"));

  // The same DEM as PDS4: the same maps.
  r = Run({"map", "--dem", (dir_ / "rock.xml").string(), "--out", (dir_ / "pds4").string(),
           "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFileText(dir_ / "pds4" / "map.json"))["input"]["format"],
            "PDS4");
  EXPECT_TRUE(RastersNear(ReadGeoTiff(dir_ / "pds4" / "roughness.tif"), roughness, 0.0));
  EXPECT_TRUE(RastersNear(ReadGeoTiff(dir_ / "pds4" / "pta.tif"), ReadGeoTiff(out / "pta.tif"), 0.0));
}

TEST_F(DemFormatsTest, GeographicAndRotatedDemsAreExit2Errors) {
  WriteTestDem(dir_ / "rock.tif", RockDem());
  const fs::path geographic = dir_ / "geographic.tif";
  ASSERT_TRUE(GdalTranslate("-a_srs EPSG:4326", dir_ / "rock.tif", geographic));
  ExpectMapRejected({"--dem", geographic.string()},
                    {geographic.string() + ": expected a projected CRS in metres, found the "
                                           "geographic CRS 'WGS 84' (coordinates in degrees"});
  TestDem rotated = RockDem();
  rotated.geotransform = {{kMapWest, kMapPx, 0.01, kMapNorth, 0.02, -kMapPy}};
  WriteTestDem(dir_ / "rotated.tif", rotated);
  ExpectMapRejected({"--dem", (dir_ / "rotated.tif").string()},
                    {(dir_ / "rotated.tif").string() +
                     ": expected a north-up geotransform, found a rotated or sheared one (row "
                     "rotation 0.01, column rotation 0.02)"});
  // Readers say the same, as InputError.
  EXPECT_THROW(ReadDem(geographic, 0.001, 0.0), InputError);
  EXPECT_THROW(ReadGeoTiff(dir_ / "rotated.tif"), InputError);
}

TEST_F(DemFormatsTest, ResolutionAndZScaleMustAgreeWithTheFile) {
  TestDem dem = RockDem();
  dem.geotransform = {{kMapWest, kMapPx, 0.0, kMapNorth, 0.0, -kMapPx}};  // square pixels
  WriteTestDem(dir_ / "square.tif", dem);
  const std::string file = (dir_ / "square.tif").string();
  ExpectMapRejected({"--dem", file, "--resolution", "0.1"},
                    {"--resolution 0.1 contradicts --dem " + file +
                     ", whose georeferencing gives pixels of 0.05 x 0.05 m"});
  ExpectMapRejected({"--dem", file, "--z-scale", "0.001"},
                    {"--dem " + file + ": --z-scale and --z-offset apply to 16-bit counts "
                                       "without units; this file holds heights (32-bit float "
                                       "1-channel TIFF, in metres)"});
  // The file's own pixel size is no contradiction.
  const rover::testing::CommandResult r = Run({"map", "--dem", file, "--resolution", "0.05",
                                               "--out", (dir_ / "ok").string(), "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFileText(dir_ / "ok" / "map.json"))["input"]["resolution"],
            0.05);
}

}  // namespace
}  // namespace rover::bench
