// A scenario standing on a DEM (terrain.base {type: dem}, FORMAT.md): DEMs made here through
// GDAL (an analytic surface as a GeoTIFF, converted with gdal_translate to PDS4 and ISIS3),
// loaded as scenarios, and the terrain's heights checked against the analytic ones at every
// post, between posts (bilinear, computed here), under the datum and the features on top; the
// errors at their keys.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rover/scenarios/memory_limit.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/terrain.h"
#include "rover/testing/command.h"
#include "rover/testing/gdal_dem.h"

namespace rover::scenarios {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::GdalTranslate;
using ::rover::testing::kMarsEquirectangular;
using ::rover::testing::TestDem;
using ::rover::testing::WriteTestDem;
using ::testing::AllOf;
using ::testing::HasSubstr;

// The DEM: 40 x 30 posts, 1 m apart, west edge x = 1000 m, north edge y = 2030 m of Mars's
// equirectangular projection, so post (column c, row r) is at x = 1000.5 + c, y = 2029.5 - r.
constexpr int kCols = 40, kRows = 30;
constexpr double kWest = 1000.0, kNorth = 2030.0;

double Analytic(double x, double y) {
  return -2500.0 + 0.02 * (x - kWest) + 0.01 * (y - 2000.0) +
         0.3 * std::sin(0.4 * x) * std::cos(0.3 * y);
}
double PostX(int c) { return kWest + 0.5 + c; }
double PostY(int r) { return kNorth - 0.5 - r; }
// What the file holds at a post: the analytic height as a float.
float Post(int c, int r) { return static_cast<float>(Analytic(PostX(c), PostY(r))); }

TestDem AnalyticDem() {
  TestDem dem;
  dem.cols = kCols;
  dem.rows = kRows;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) dem.values.push_back(Post(c, r));
  }
  dem.geotransform = {{kWest, 1.0, 0.0, kNorth, 0.0, -1.0}};
  dem.srs = kMarsEquirectangular;
  return dem;
}

// The scenario on it: 20 m x 12 m at 5 cm centred on (1020.5, 2015.5), a post, so that the
// posts are at whole metres of the terrain, on its heightfield's vertices. The crop is columns
// 10-30 and rows 8-20.
constexpr double kOriginX = 1020.5, kOriginY = 2015.5;
constexpr int kCropCol = 10, kCropRow = 8, kCropCols = 21, kCropRows = 13;

std::string Yaml(const std::string& base, const std::string& features = "[]") {
  return "version: 1\n"
         "terrain:\n"
         "  size: [20, 12]\n"
         "  resolution: 0.05\n"
         "  base: " + base + "\n"
         "  features: " + features + "\n"
         "mission: {waypoints: [[8, 0]]}\n";
}
const std::string kOnPosts = "{type: dem, file: dem.tif, origin: [1020.5, 2015.5], datum: file}";

class DemBaseTest : public rover::testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    WriteTestDem(dir_ / "dem.tif", AnalyticDem());
  }
  fs::path WriteScenario(const std::string& yaml, const std::string& name = "s.yaml") {
    const fs::path path = dir_ / name;
    std::ofstream(path) << yaml;
    return path;
  }
  Scenario Load(const std::string& yaml, const std::vector<Setting>& sets = {}) {
    return LoadScenario(WriteScenario(yaml), sets);
  }
  // The message of the ScenarioError loading `yaml` throws.
  std::string ErrorOf(const std::string& yaml, const std::vector<Setting>& sets = {}) {
    try {
      Load(yaml, sets);
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "<no error>";
  }
  std::string Path(const std::string& name) { return (dir_ / name).string(); }
};

// The x of column c's posts and the y of row r's on the terrain.
double SceneX(int c) { return PostX(c) - kOriginX; }
double SceneY(int r) { return PostY(r) - kOriginY; }

// ---- Heights ---------------------------------------------------------------------------------

TEST_F(DemBaseTest, HeightsAreTheDemsAtEveryPostAndBilinearBetween) {
  const Scenario s = Load(Yaml(kOnPosts));
  ASSERT_TRUE(s.dem.has_value());
  ASSERT_NE(s.terrain.posts, nullptr);
  EXPECT_EQ(s.dem->crop_col, kCropCol);
  EXPECT_EQ(s.dem->crop_row, kCropRow);
  EXPECT_EQ(s.terrain.posts->heights.cols(), kCropCols);
  EXPECT_EQ(s.terrain.posts->heights.rows(), kCropRows);
  EXPECT_EQ(s.dem->format, "TIFF");
  const sim::Terrain terrain(s.terrain);
  // Every post under the terrain, exactly.
  for (int r = kCropRow; r < kCropRow + kCropRows; ++r) {
    for (int c = kCropCol; c < kCropCol + kCropCols; ++c) {
      ASSERT_EQ(terrain.GroundHeight(SceneX(c), SceneY(r)), static_cast<double>(Post(c, r)))
          << "post " << c << ", " << r;
    }
  }
  // At the heightfield's vertices (x = -10 + 20 k / 400, as the scene samples them) that are
  // posts: the post's height, exactly.
  int on_posts = 0;
  for (int k = 0; k <= 400; k += 20) {
    for (int q = 0; q <= 240; q += 20) {
      const double x = -10.0 + 20.0 * k / 400, y = -6.0 + 12.0 * q / 240;
      const int c = kCropCol + k / 20, r = kCropRow + kCropRows - 1 - q / 20;
      ASSERT_EQ(terrain.GroundHeight(x, y), static_cast<double>(Post(c, r))) << x << ", " << y;
      ++on_posts;
    }
  }
  EXPECT_EQ(on_posts, kCropCols * kCropRows);
  // Between posts: bilinear in the four around, weights from the distances.
  for (const auto& [dx, dy] : {std::pair{0.5, 0.5}, {0.25, 0.75}, {0.9, 0.05}, {0.05, 0.0}}) {
    const int c = 14, r = 12;  // the post north-west of the point
    const double x = SceneX(c) + dx, y = SceneY(r) - dy;
    const double expected = (1 - dx) * (1 - dy) * Post(c, r) + dx * (1 - dy) * Post(c + 1, r) +
                            (1 - dx) * dy * Post(c, r + 1) + dx * dy * Post(c + 1, r + 1);
    EXPECT_NEAR(terrain.GroundHeight(x, y), expected, 1e-9) << dx << ", " << dy;
  }
  // Far from the analytic surface between posts (0.3 m waves over 15 m): bilinear, not it.
  EXPECT_GT(std::abs(terrain.GroundHeight(SceneX(14) + 0.5, SceneY(12) - 0.5) -
                     Analytic(PostX(14) + 0.5, PostY(12) - 0.5)),
            1e-4);
}

TEST_F(DemBaseTest, TheDatumIsTheCropsLowerMedianItsLowestPostOrTheFilesZero) {
  // Centred half a post east of a post: the crop is columns 10-31 and rows 8-20, 22 x 13 = 286
  // posts, an even number, whose lower and upper medians differ.
  std::vector<float> crop;
  for (int r = kCropRow; r < kCropRow + kCropRows; ++r) {
    for (int c = kCropCol; c <= kCropCol + kCropCols; ++c) crop.push_back(Post(c, r));
  }
  std::sort(crop.begin(), crop.end());
  ASSERT_EQ(crop.size(), 286u);
  ASSERT_LT(crop[142], crop[143]);
  const float median = crop[142], lowest = crop.front();
  for (const auto& [datum, height] :
       {std::pair{"median", median}, {"min", lowest}, {"file", 0.0f}}) {
    SCOPED_TRACE(datum);
    const std::string base =
        std::string("{type: dem, file: dem.tif, origin: [1021, 2015.5], datum: ") + datum + "}";
    const Scenario s = Load(Yaml(base));
    EXPECT_EQ(s.dem->datum_height, height);
    EXPECT_EQ(s.terrain.posts->heights.size(), 286);
    const sim::Terrain terrain(s.terrain);
    for (int r = kCropRow; r < kCropRow + kCropRows; ++r) {
      for (int c = kCropCol; c <= kCropCol + kCropCols; ++c) {
        ASSERT_EQ(terrain.GroundHeight(PostX(c) - 1021, SceneY(r)),
                  static_cast<double>(Post(c, r)) - height);
      }
    }
  }
  // The default is the median.
  const Scenario s = Load(Yaml("{type: dem, file: dem.tif, origin: [1021, 2015.5]}"));
  EXPECT_EQ(s.dem->datum, DemDatum::kMedian);
  EXPECT_EQ(s.dem->datum_height, median);
}

TEST_F(DemBaseTest, TheDefaultOriginIsTheDemsCentre) {
  const Scenario s = Load(Yaml("{type: dem, file: dem.tif, datum: file}"));
  EXPECT_EQ(s.dem->origin_x, kWest + 20.0);
  EXPECT_EQ(s.dem->origin_y, kNorth - 15.0);
  // The terrain's (0, 0) is the DEM's (1020, 2015), between four posts.
  const sim::Terrain terrain(s.terrain);
  EXPECT_NEAR(terrain.GroundHeight(0.0, 0.0),
              (Post(19, 14) + Post(20, 14) + Post(19, 15) + Post(20, 15)) / 4.0, 1e-9);
  EXPECT_EQ(terrain.GroundHeight(0.5, 0.5), static_cast<double>(Post(20, 14)));
}

TEST_F(DemBaseTest, FeaturesAndRocksStandOnTheDem) {
  const Scenario bare = Load(Yaml(kOnPosts));
  const Scenario s = Load(Yaml(kOnPosts,
                               "[{type: hill, name: mound, center: [2, 1], radius: 3, height: 0.5},"
                               " {type: rock, name: boulder, center: [-4, -2], size: [0.6, 0.6, 0.4]}]"));
  const sim::Terrain base(bare.terrain), terrain(s.terrain);
  // The hill adds its raised cosine to the DEM's heights: its height at its centre, half at
  // half its radius, nothing beyond it.
  EXPECT_NEAR(terrain.GroundHeight(2, 1) - base.GroundHeight(2, 1), 0.5, 1e-12);
  EXPECT_NEAR(terrain.GroundHeight(3.5, 1) - base.GroundHeight(3.5, 1), 0.25, 1e-12);
  EXPECT_EQ(terrain.GroundHeight(SceneX(20), SceneY(20)), static_cast<double>(Post(20, 20)));
  ASSERT_EQ(terrain.rocks().size(), 1u);
  // The rock stands on the DEM: its base at the ground under its centre, its top 0.4 above.
  EXPECT_EQ(terrain.rocks()[0].base_z, base.GroundHeight(-4, -2));
  EXPECT_NEAR(terrain.SurfaceHeight(-4, -2) - base.GroundHeight(-4, -2), 0.4, 1e-12);
}

TEST_F(DemBaseTest, Pds4AndIsis3ConversionsGiveTheSameTerrain) {
  ASSERT_TRUE(GdalTranslate("-of PDS4", dir_ / "dem.tif", dir_ / "dem.xml"));
  ASSERT_TRUE(GdalTranslate("-of ISIS3", dir_ / "dem.tif", dir_ / "dem.cub"));
  const Scenario tif = Load(Yaml(kOnPosts));
  for (const std::string file : {"dem.xml", "dem.cub"}) {
    SCOPED_TRACE(file);
    const Scenario s = Load(Yaml("{type: dem, file: " + file +
                                 ", origin: [1020.5, 2015.5], datum: file}"));
    EXPECT_EQ(s.dem->format, file == "dem.xml" ? "PDS4" : "ISIS3");
    EXPECT_EQ(s.dem->crop_col, kCropCol);
    EXPECT_EQ(s.dem->crop_row, kCropRow);
    EXPECT_TRUE((s.terrain.posts->heights.array() == tif.terrain.posts->heights.array()).all());
    EXPECT_NEAR(s.terrain.posts->west, tif.terrain.posts->west, 1e-9);
    EXPECT_NEAR(s.terrain.posts->north, tif.terrain.posts->north, 1e-9);
    // What identifies the DEM: a PDS4 label and its data file; an ISIS3 cube (label inside).
    if (file == "dem.xml") {
      EXPECT_EQ(s.dem->bytes, fs::file_size(dir_ / "dem.xml") + fs::file_size(dir_ / "dem.img"));
    } else {
      EXPECT_EQ(s.dem->bytes, fs::file_size(dir_ / file));
    }
  }
}

TEST_F(DemBaseTest, NonSquarePostsAreHonoured) {
  // Posts 0.5 m apart east-west and 0.25 m north-south, heights a plane: the terrain is that
  // plane everywhere (bilinear interpolation of a plane is the plane).
  TestDem dem;
  dem.cols = 60;
  dem.rows = 80;
  auto plane = [](double x, double y) { return 3.0 + 0.1 * (x - 500.0) - 0.05 * (y - 800.0); };
  for (int r = 0; r < dem.rows; ++r) {
    for (int c = 0; c < dem.cols; ++c) dem.values.push_back(plane(500.25 + 0.5 * c, 820.0 - 0.125 - 0.25 * r));
  }
  dem.type = "Float64";
  dem.geotransform = {{500.0, 0.5, 0.0, 820.0, 0.0, -0.25}};
  dem.srs = kMarsEquirectangular;
  WriteTestDem(dir_ / "plane.tif", dem);
  const Scenario s = Load(Yaml("{type: dem, file: plane.tif, origin: [515, 810], datum: file}"));
  EXPECT_EQ(s.terrain.posts->dx, 0.5);
  EXPECT_EQ(s.terrain.posts->dy, 0.25);
  const sim::Terrain terrain(s.terrain);
  for (double x = -10; x <= 10; x += 0.37) {
    for (double y = -6; y <= 6; y += 0.29) {
      ASSERT_NEAR(terrain.GroundHeight(x, y), plane(515 + x, 810 + y), 1e-5) << x << ", " << y;
    }
  }
}

TEST_F(DemBaseTest, SixteenBitPngWithoutGeoreferencingTakesResolutionAndZScale) {
  TestDem dem;
  dem.cols = 50;
  dem.rows = 40;
  dem.type = "UInt16";
  for (int k = 0; k < dem.cols * dem.rows; ++k) dem.values.push_back(10000 + (k * 37) % 900);
  WriteTestDem(dir_ / "counts.png", dem, "PNG");
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: counts.png}")),
              AllOf(HasSubstr(Path("s.yaml") + ":5:9: terrain.base.resolution: expected the DEM's "
                              "pixel spacing in m (" + Path("counts.png") + " has no georeferencing"),
                    HasSubstr("found no such key")));
  // As `map --dem`: the south-west corner at 0, 0; posts at (c + 0.5) R, heights counts *
  // z_scale + z_offset.
  const Scenario s = Load(Yaml("{type: dem, file: counts.png, resolution: 0.5, z_scale: 0.002, "
                               "z_offset: -3, origin: [12.25, 10.25], datum: file}"));
  EXPECT_EQ(*s.dem->resolution, 0.5);
  EXPECT_EQ(*s.dem->z_scale, 0.002);
  const sim::Terrain terrain(s.terrain);
  for (int r = 0; r < dem.rows; ++r) {
    for (int c = 0; c < dem.cols; ++c) {
      const double x = (c + 0.5) * 0.5 - 12.25, y = (dem.rows - r - 0.5) * 0.5 - 10.25;
      if (std::abs(x) > 10 || std::abs(y) > 6) continue;
      ASSERT_EQ(terrain.GroundHeight(x, y),
                static_cast<double>(static_cast<float>(dem.values[r * dem.cols + c] * 0.002 - 3)))
          << c << ", " << r;
    }
  }
  // z_scale is for counts: on the float DEM it is an error at the key.
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: dem.tif, z_scale: 0.001}")),
              HasSubstr(Path("s.yaml") + ":5:45: terrain.base.z_scale: expected no z_scale or z_offset: " +
                        Path("dem.tif") + " holds heights (32-bit float 1-channel TIFF, in "
                                          "metres)"));
}

// ---- No data -----------------------------------------------------------------------------

TEST_F(DemBaseTest, NoDataUnderTheTerrainIsAnErrorNamingWhereUnlessFilled) {
  TestDem dem = AnalyticDem();
  dem.nodata = -9999;
  dem.values[12 * kCols + 15] = -9999;  // column 15, row 12: under the terrain
  dem.values[1 * kCols + 2] = -9999;    // column 2, row 1: outside the crop
  WriteTestDem(dir_ / "holes.tif", dem);
  const std::string base = "{type: dem, file: holes.tif, origin: [1020.5, 2015.5], datum: file";
  EXPECT_EQ(ErrorOf(Yaml(base + "}")),
            Path("s.yaml") + ":5:27: terrain.base.file: expected no no-data posts under the terrain (or "
            "terrain.base.nodata: nearest to fill them), found 1 of the crop's 273 posts of " +
                Path("holes.tif") +
                ", the first at the DEM's pixel (column 15, row 12) at x, y = 1015.5, 2017.5 m "
                "(the terrain's -5, 2)");
  // Filled: the hole takes its nearest post's height (north of it, first in the wave); the
  // hole outside the crop is not read.
  const Scenario s = Load(Yaml(base + ", nodata: nearest}"));
  EXPECT_EQ(s.dem->filled_posts, 1);
  const sim::Terrain terrain(s.terrain);
  EXPECT_EQ(terrain.GroundHeight(SceneX(15), SceneY(12)), static_cast<double>(Post(15, 11)));
  EXPECT_EQ(terrain.GroundHeight(SceneX(16), SceneY(12)), static_cast<double>(Post(16, 12)));
  // A crop of only no data is an error even so.
  TestDem empty = AnalyticDem();
  empty.nodata = -9999;
  std::fill(empty.values.begin(), empty.values.end(), -9999);
  WriteTestDem(dir_ / "empty.tif", empty);
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: empty.tif, nodata: nearest}")),
              HasSubstr("terrain.base.nodata: expected posts with data under the terrain, found "
                        "only no-data posts"));
}

TEST_F(DemBaseTest, SpecialPixelValuesAreErrorsNotHeights) {
  TestDem dem = AnalyticDem();
  dem.values[10 * kCols + 20] = -3.4028226550889045e38;  // ISIS's LRS special pixel
  WriteTestDem(dir_ / "special.tif", dem);
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: special.tif}")),
              AllOf(HasSubstr("terrain.base.file: expected heights within +-100 km"),
                    HasSubstr("(column 20, row 10)")));
}

// ---- Errors at their keys ----------------------------------------------------------------

TEST_F(DemBaseTest, ACropOutsideTheDemIsAnErrorAtTheOrigin) {
  EXPECT_EQ(ErrorOf(Yaml("{type: dem, file: dem.tif, origin: [1032, 2015]}")),
            Path("s.yaml") + ":5:44: terrain.base.origin: expected the terrain inside the DEM's posts, x in "
            "[1000.5, 1039.5] and y in [2000.5, 2029.5] (m, the DEM's coordinates), found a "
            "terrain of 20 x 12 m centred on [1032, 2015]: x in [1022, 1042], y in [2009, "
            "2021]");
  // The default origin, the centre, of a DEM smaller than the terrain: at the base.
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: dem.tif}"), {{"terrain.size", "[40, 12]"}}),
              HasSubstr("(the DEM's centre): x in [1000, 1040]"));
}

TEST_F(DemBaseTest, BadFilesAndKeysAreErrorsAtTheirKeys) {
  // Missing, and a relative path is the scenario file's directory's.
  EXPECT_EQ(ErrorOf(Yaml("{type: dem, file: nope.tif}")),
            Path("s.yaml") + ":5:27: terrain.base.file: " + Path("nope.tif") + ": no such file");
  // Geographic coordinates: degrees, not metres.
  ASSERT_TRUE(GdalTranslate("-a_srs EPSG:4326", dir_ / "dem.tif", dir_ / "geographic.tif"));
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: geographic.tif}")),
              HasSubstr(Path("s.yaml") + ":5:27: terrain.base.file: " + Path("geographic.tif") +
                        ": expected a projected CRS in metres, found the geographic CRS 'WGS "
                        "84'"));
  // Posts too far apart for the terrain: 10 m posts under a 12 m side.
  TestDem coarse = AnalyticDem();
  coarse.geotransform = {{0.0, 10.0, 0.0, 300.0, 0.0, -10.0}};
  WriteTestDem(dir_ / "coarse.tif", coarse);
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: coarse.tif}")),
              HasSubstr("terrain.base.file: expected a DEM whose posts are at most a quarter of "
                        "the terrain's shorter side (12 m) apart, 4 or more post intervals across "
                        "it, found posts 10 x 10 m apart"));
  // A resolution that contradicts the georeferencing; the same one is fine.
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: dem.tif, resolution: 0.5}")),
              HasSubstr(Path("s.yaml") + ":5:48: terrain.base.resolution: expected no resolution: " +
                        Path("dem.tif") + " is georeferenced, its pixels are 1 x 1 m, found 0.5"));
  EXPECT_NO_THROW(Load(Yaml("{type: dem, file: dem.tif, resolution: 1}")));
  // Unknown keys, choices, and a dem key on another base.
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: dem.tif, datum: mean}")),
              HasSubstr("terrain.base.datum: expected one of median, min, file, found 'mean'"));
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, file: dem.tif, nodata: zero}")),
              HasSubstr("terrain.base.nodata: expected one of error, nearest, found 'zero'"));
  EXPECT_THAT(ErrorOf(Yaml("{type: dem, fiel: dem.tif}")),
              HasSubstr("unknown key 'fiel' (did you mean 'file'?)"));
  EXPECT_THAT(ErrorOf(Yaml("{type: hills, file: dem.tif}")),
              HasSubstr("terrain.base.file: expected one of type, amplitude, wavelength"));
  EXPECT_THAT(ErrorOf(Yaml("{type: dem}")),
              HasSubstr("terrain.base.file: expected the DEM's path"));
  // The memory a crop would take, before it is read.
  SetInputMemoryLimit(1000);
  const std::string message = ErrorOf(Yaml(kOnPosts));
  SetInputMemoryLimit(kDefaultInputMemoryLimit);
  EXPECT_THAT(message, HasSubstr("terrain.base.file: " + Path("dem.tif") +
                                 ": a crop of 21 x 13 pixels would take about"));
}

// ---- What a run records ------------------------------------------------------------------

TEST_F(DemBaseTest, TheExpandedScenarioCarriesTheDemAndLoadsBackIdentical) {
  const Scenario s = Load(Yaml("{type: dem, file: dem.tif, origin: [1020.5, 2015.5]}"));
  const nlohmann::json j = ExpandedJson(s);
  const nlohmann::json& base = j["terrain"]["base"];
  EXPECT_EQ(base["type"], "dem");
  EXPECT_EQ(base["file"], Path("dem.tif"));
  EXPECT_EQ(base["origin"], nlohmann::json({1020.5, 2015.5}));
  EXPECT_EQ(base["datum"], "median");
  EXPECT_EQ(base["nodata"], "error");
  EXPECT_FALSE(base.contains("z_scale")) << "a float DEM has no z_scale";
  EXPECT_FALSE(base.contains("resolution")) << "a georeferenced DEM has no resolution";
  EXPECT_EQ(base["bytes"].get<uint64_t>(), fs::file_size(dir_ / "dem.tif"));
  // The SHA-256 is sha256sum's.
  const rover::testing::CommandResult sum = rover::testing::RunCommand(
      "sha256sum " + rover::testing::ShellQuoted(Path("dem.tif")), dir_ / "scratch");
  ASSERT_EQ(sum.exit_code, 0);
  EXPECT_EQ(base["sha256"], sum.out.substr(0, 64));

  // Loaded again (from anywhere: the path is absolute), as JSON and as YAML: the same.
  const Scenario from_json = ParseScenario(j.dump(2), "elsewhere/run.json");
  EXPECT_TRUE(from_json == s);
  EXPECT_EQ(ExpandedJson(from_json), j);
  const Scenario from_yaml = ParseScenario(ExpandedYaml(s), "elsewhere/run.yaml");
  EXPECT_TRUE(from_yaml == s);
  // Loading twice gives the same terrain, bit for bit.
  EXPECT_TRUE(Load(Yaml("{type: dem, file: dem.tif, origin: [1020.5, 2015.5]}")) == s);
  // Another origin is another scenario.
  EXPECT_FALSE(Load(Yaml("{type: dem, file: dem.tif, origin: [1020, 2015.5]}")) == s);

  // The DEM changes (the same size): the recorded scenario no longer loads.
  TestDem changed = AnalyticDem();
  changed.values[5] += 1.0;
  WriteTestDem(dir_ / "dem.tif", changed);
  ASSERT_EQ(fs::file_size(dir_ / "dem.tif"), base["bytes"].get<uint64_t>());
  try {
    ParseScenario(ExpandedYaml(s), "run.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "terrain.base.sha256");
    EXPECT_THAT(e.what(), HasSubstr("changed since the scenario recorded it"));
  }
}

TEST_F(DemBaseTest, AFileSetOnTheCommandLineIsRelativeToTheCurrentDirectory) {
  const fs::path before = fs::current_path();
  fs::current_path(dir_);
  const fs::path sub = dir_ / "sub";
  fs::create_directories(sub);
  std::ofstream(sub / "s.yaml") << Yaml("{type: flat}");
  std::string error;
  Scenario s;
  try {
    s = LoadScenario(sub / "s.yaml", {{"terrain.base", "{type: dem, file: ./dem.tif}"}});
  } catch (const ScenarioError& e) {
    error = e.what();
  }
  fs::current_path(before);
  EXPECT_EQ(error, "");
  ASSERT_TRUE(s.dem.has_value());
  EXPECT_EQ(s.dem->file, dir_ / "dem.tif");
}

}  // namespace
}  // namespace rover::scenarios
