// End-to-end tests of `rover-bench map` (docs/cli.md#map): the real binary runs on DEMs and point
// clouds the tests write into a fresh temporary directory, and its files are checked against
// answers computed here: the geometry of the DEM, closed forms of docs/algorithms.md, and the core
// maps fed the same points directly.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
// OpenCV before libtiff (see bench/io/raster_io.cc).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
// clang-format off
#include <tiffio.h>
// clang-format on

#include "rover/bench/io/point_cloud.h"
#include "rover/bench/io/raster_io.h"
#include "rover/core/grid_index.h"
#include "rover/core/pta.h"
#include "rover/core/raster.h"
#include "rover/core/roughness.h"
#include "rover/testing/analytic_terrain.h"
#include "rover/testing/command.h"
#include "rover/testing/png_bytes.h"

namespace rover::bench {
namespace {

using RunResult = ::rover::testing::CommandResult;
using ::rover::testing::ReadFileText;
using ::rover::testing::ShellQuoted;

namespace fs = std::filesystem;
using ::rover::testing::RastersNear;
using ::testing::HasSubstr;
using ::testing::Not;

// ---- The test DEM: 6 m x 4 m at 5 cm, flat ground at 10 m, one 0.4572 m box rock ----------

constexpr double kRes = 0.05;  // m per DEM pixel
constexpr int kCols = 120;     // 6 m
constexpr int kRows = 80;      // 4 m
constexpr double kCell = 0.2;  // default cell size
constexpr double kGround = 10.0;
constexpr double kRockHeight = 0.4572;
constexpr double kRockHalf = 0.3;  // 0.6 m wide
// Asymmetric in x and y (a flipped or transposed DEM puts it elsewhere) and offset two pixels
// from the cell grid, so that the rock's edges cut through cells as real rocks do (a rock
// aligned with the cell boundaries scores only about 0.6: docs/algorithms.md §10's ledge).
constexpr double kRockX = 3.2;
constexpr double kRockY = 1.4;

double GroundWithRock(double x, double y) {
  const bool on_rock = std::abs(x - kRockX) < kRockHalf && std::abs(y - kRockY) < kRockHalf;
  return kGround + (on_rock ? kRockHeight : 0.0);
}

// Pixel centres, computed from the DEM convention of docs/cli.md#map: column c spans
// [c R, (c + 1) R) east of the origin; row 0 is the northernmost row, so row r spans
// [(rows - r - 1) R, (rows - r) R) north of the origin.
double PixelX(int c) { return (c + 0.5) * kRes; }
double PixelY(int r, int rows) { return (rows - r - 0.5) * kRes; }

// 16-bit counts of a height field: round(z * 1000), one per pixel centre.
cv::Mat1w DemCounts(const std::function<double(double, double)>& z, int rows, int cols) {
  cv::Mat1w counts(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      counts(r, c) = static_cast<uint16_t>(std::lround(z(PixelX(c), PixelY(r, rows)) * 1000.0));
    }
  }
  return counts;
}

// The height `rover-bench map` reads from a count at the default --z-scale 0.001 (a float
// raster: heights are 32-bit).
float CountHeight(uint16_t count) { return static_cast<float>(count * 0.001); }

// One point per pixel centre, image row by image row, as the DEM is read.
std::vector<Point> DemPoints(const cv::Mat1w& counts) {
  std::vector<Point> points;
  for (int r = 0; r < counts.rows; ++r) {
    for (int c = 0; c < counts.cols; ++c) {
      points.push_back({PixelX(c), PixelY(r, counts.rows), CountHeight(counts(r, c)), 0.0});
    }
  }
  return points;
}

// A single-channel 32-bit float TIFF written with libtiff alone, one row per strip.
void WriteFloatTiff(const fs::path& path, const cv::Mat1f& values) {
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(tif, nullptr) << path;
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, values.cols);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, values.rows);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 32);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, 1);
  for (int r = 0; r < values.rows; ++r) {
    std::vector<float> row(values[r], values[r] + values.cols);
    ASSERT_EQ(TIFFWriteScanline(tif, row.data(), static_cast<uint32_t>(r), 0), 1);
  }
  TIFFClose(tif);
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  return nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
}

// Every file and folder under `dir` (hidden ones included), relative, as generic strings.
std::set<std::string> Listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    names.insert(fs::relative(e.path(), dir).generic_string());
  }
  return names;
}

const std::set<std::string> kDocumentedFiles = {"roughness.tif", "pta.tif",  "map.json",
                                                "roughness.png", "pta.png", "comparison.png"};

// Lines of `text` that start with `prefix`.
int LinesStartingWith(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
  return n;
}

// The cell of a world coordinate pair, computed here with plain floor division (pixel centres
// never sit on a cell boundary).
CellIndex CellAt(double x, double y, double cell) {
  return {static_cast<int64_t>(std::floor(x / cell)), static_cast<int64_t>(std::floor(y / cell))};
}

int64_t Chebyshev(CellIndex a, CellIndex b) {
  return std::max(std::abs(a.i - b.i), std::abs(a.j - b.j));
}

class MapCommandTest : public rover::testing::TempDirTest {
 protected:
  // Runs `rover-bench args...`, standard output and error captured to files.
  RunResult Run(const std::vector<std::string>& args) {
    return rover::testing::RunTool(ROVER_BENCH_EXE, args, dir_);
  }

  // Writes the rock DEM as a 16-bit PNG; returns its counts.
  cv::Mat1w WriteRockPng(const fs::path& path) {
    const cv::Mat1w counts = DemCounts(GroundWithRock, kRows, kCols);
    EXPECT_TRUE(cv::imwrite(path.string(), counts)) << path;
    return counts;
  }

  // Runs map on the rock PNG with extra arguments into dir_/name; expects exit 0.
  fs::path MapRockPng(const std::string& name, const std::vector<std::string>& extra = {}) {
    const fs::path png = dir_ / "rock.png";
    if (!fs::exists(png)) WriteRockPng(png);
    const fs::path out = dir_ / name;
    std::vector<std::string> args = {"map", "--dem", png.string(), "--resolution", "0.05",
                                     "--out", out.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    return out;
  }

  // Expects exit 2, one message on stderr holding every `needle`, nothing on stdout, and the
  // output directory exactly as it was: one unrelated file, untouched.
  void ExpectRejected(std::vector<std::string> args, const std::vector<std::string>& needles) {
    const fs::path out = dir_ / "out";
    fs::create_directories(out);
    const std::string keep = "an unrelated file that must survive a failed run\n";
    WriteText(out / "keep.txt", keep);
    args.insert(args.end(), {"--out", out.string()});
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    for (const std::string& n : needles) EXPECT_THAT(r.err, HasSubstr(n));
    EXPECT_EQ(LinesStartingWith(r.err, "rover-bench:"), 1) << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("internal error")));
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(Listing(out), std::set<std::string>{"keep.txt"});
    EXPECT_EQ(ReadFileText(out / "keep.txt"), keep);
  }

};

// Rasterizes the roughness map of `points` over `box` as the command's inputs would be mapped.
Raster DirectRoughness(const std::vector<Point>& points, const RoughnessParams& params,
                       const CellBox& box, RoughnessLayer layer = RoughnessLayer::kRoughness) {
  RoughnessMap map(params);
  map.AddPoints(points);
  map.Update();
  return map.Rasterize(layer, box);
}

Raster DirectPtaScore(const std::vector<Point>& points, const PtaParams& params,
                      const CellBox& box) {
  PtaMap map(params);
  map.AddPoints(points);
  map.Update();
  return map.Rasterize(PtaLayer::kScore, box);
}

// ---- DEM geometry and orientation ---------------------------------------------------------

TEST_F(MapCommandTest, DemGeometryOrientationAndValuesMatchTheCoreMaps) {
  const cv::Mat1w counts = WriteRockPng(dir_ / "rock.png");
  const fs::path out = MapRockPng("out");

  EXPECT_EQ(Listing(out), kDocumentedFiles);
  const nlohmann::json j = ReadJson(out / "map.json");
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["origin"], nlohmann::json::array({0.0, 0.0}));
  EXPECT_EQ(j["cell_size"].get<double>(), kCell);
  EXPECT_EQ(j["rows"].get<int>(), 20);  // 4 m / 0.2 m
  EXPECT_EQ(j["cols"].get<int>(), 30);  // 6 m / 0.2 m
  EXPECT_EQ(j["input"]["points_used"].get<int64_t>(), int64_t{kRows} * kCols);

  const Raster roughness = ReadGeoTiff(out / "roughness.tif");
  const Raster pta = ReadGeoTiff(out / "pta.tif");
  const CellBox box{0, 0, 30, 20};
  ASSERT_EQ(roughness.box, box);
  ASSERT_EQ(pta.box, box);
  EXPECT_EQ(roughness.cell_size, kCell);
  EXPECT_EQ(pta.cell_size, kCell);

  // The cells the rock's pixels fall in, from the pixel centres.
  std::vector<CellIndex> rock;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const CellIndex cell = CellAt(PixelX(c), PixelY(r, kRows), kCell);
      if (CountHeight(counts(r, c)) > kGround + 0.1 &&
          std::find(rock.begin(), rock.end(), cell) == rock.end()) {
        rock.push_back(cell);
      }
    }
  }
  ASSERT_EQ(rock.size(), 16u);  // 12 x 12 pixels, 2 pixels off the cell grid: 4 x 4 cells
  auto distance_to_rock = [&](CellIndex c) {
    int64_t d = std::numeric_limits<int64_t>::max();
    for (const CellIndex& k : rock) d = std::min(d, Chebyshev(c, k));
    return d;
  };

  int far_cells = 0, pta_obstacles = 0;
  for (int64_t i = box.i_min; i < box.i_max; ++i) {
    for (int64_t jj = box.j_min; jj < box.j_max; ++jj) {
      const CellIndex c{i, jj};
      const int64_t d = distance_to_rock(c);
      const float r = roughness.at(c), p = pta.at(c);
      ASSERT_FALSE(std::isnan(r)) << "cell " << i << "," << jj;
      ASSERT_FALSE(std::isnan(p)) << "cell " << i << "," << jj;
      if (d == 0) {
        EXPECT_GE(r, 0.9f) << "rock cell " << i << "," << jj;
      }
      // Beyond the K = 1 window plus the neighbour smoothing the rock cannot reach.
      if (d > 2) {
        ++far_cells;
        EXPECT_LT(r, 0.05f) << "far cell " << i << "," << jj;
      }
      if (p > 0.95f) {
        ++pta_obstacles;
        EXPECT_LE(d, 1) << "PTA obstacle at cell " << i << "," << jj;
      }
    }
  }
  EXPECT_GT(far_cells, 400);
  EXPECT_GE(pta_obstacles, 16);

  // The same points, fed straight into the core maps, give the same rasters bit for bit.
  const std::vector<Point> points = DemPoints(counts);
  EXPECT_TRUE(RastersNear(DirectRoughness(points, RoughnessParams{}, box), roughness, 0.0));
  EXPECT_TRUE(RastersNear(DirectPtaScore(points, PtaParams{}, box), pta, 0.0));
}

TEST_F(MapCommandTest, FloatTiffDemGivesTheRoughnessOfThePngOfTheSameHeights) {
  const cv::Mat1w counts = WriteRockPng(dir_ / "rock.png");
  cv::Mat1f heights(counts.rows, counts.cols);
  for (int r = 0; r < counts.rows; ++r) {
    for (int c = 0; c < counts.cols; ++c) heights(r, c) = CountHeight(counts(r, c));
  }
  const fs::path tif = dir_ / "rock.tif";
  WriteFloatTiff(tif, heights);
  const fs::path from_png = MapRockPng("png");
  const RunResult r = Run({"map", "--dem", tif.string(), "--resolution", "0.05", "--out",
                           (dir_ / "tif").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Listing(dir_ / "tif"), kDocumentedFiles);
  const Raster png_roughness = ReadGeoTiff(from_png / "roughness.tif");
  EXPECT_TRUE(RastersNear(png_roughness, ReadGeoTiff(dir_ / "tif" / "roughness.tif"), 0.0));
  EXPECT_TRUE(RastersNear(ReadGeoTiff(from_png / "pta.tif"),
                          ReadGeoTiff(dir_ / "tif" / "pta.tif"), 0.0));
  EXPECT_GE(png_roughness.values.maxCoeff(), 0.9f);  // the rock is there in both
}

TEST_F(MapCommandTest, GdalOpensTheRoughnessGeoTiffNorthUpAtTheOrigin) {
  const fs::path out = MapRockPng("out");
  const std::string command =
      "gdalinfo " + ShellQuoted((out / "roughness.tif").string()) + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string info;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0;) info.append(buffer, n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << info;
  EXPECT_THAT(info, HasSubstr("Size is 30, 20"));
  // The north-west corner is (0, 4 m); rows run south.
  EXPECT_THAT(info, HasSubstr("Origin = (0.000000000000000,4.000000000000000)"));
  EXPECT_THAT(info, HasSubstr("Pixel Size = (0.200000000000000,-0.200000000000000)"));
  EXPECT_THAT(info, HasSubstr("Type=Float32"));
}

// ---- --cell and --set ---------------------------------------------------------------------

TEST_F(MapCommandTest, CellOptionSetsTheCellSizeOfBothMaps) {
  const cv::Mat1w counts = WriteRockPng(dir_ / "rock.png");
  const fs::path out = MapRockPng("out", {"--cell", "0.4"});
  EXPECT_EQ(Listing(out), kDocumentedFiles);
  const nlohmann::json j = ReadJson(out / "map.json");
  EXPECT_EQ(j["cell_size"].get<double>(), 0.4);
  EXPECT_EQ(j["rows"].get<int>(), 10);
  EXPECT_EQ(j["cols"].get<int>(), 15);
  EXPECT_EQ(j["params"]["map"]["cell_size"].get<double>(), 0.4);
  EXPECT_EQ(j["params"]["pta"]["cell_size"].get<double>(), 0.4);

  const CellBox box{0, 0, 15, 10};
  const Raster roughness = ReadGeoTiff(out / "roughness.tif");
  const Raster pta = ReadGeoTiff(out / "pta.tif");
  EXPECT_EQ(roughness.cell_size, 0.4);
  RoughnessParams rp;
  rp.cell_size = 0.4;
  PtaParams pp;
  pp.cell_size = 0.4;
  const std::vector<Point> points = DemPoints(counts);
  EXPECT_TRUE(RastersNear(DirectRoughness(points, rp, box), roughness, 0.0));
  EXPECT_TRUE(RastersNear(DirectPtaScore(points, pp, box), pta, 0.0));
}

TEST_F(MapCommandTest, SetMapKChangesTheResultAndIsRecorded) {
  const cv::Mat1w counts = WriteRockPng(dir_ / "rock.png");
  const fs::path k1 = MapRockPng("k1");
  const fs::path k2 = MapRockPng("k2", {"--set", "map.K=2"});
  EXPECT_EQ(ReadJson(k1 / "map.json")["params"]["map"]["K"], 1);
  EXPECT_EQ(ReadJson(k2 / "map.json")["params"]["map"]["K"], 2);

  const Raster r1 = ReadGeoTiff(k1 / "roughness.tif");
  const Raster r2 = ReadGeoTiff(k2 / "roughness.tif");
  ASSERT_EQ(r1.box, r2.box);
  EXPECT_FALSE(RastersNear(r1, r2, 1e-3)) << "K = 2 should change the roughness near the rock";
  RoughnessParams params;
  params.K = 2;
  EXPECT_TRUE(RastersNear(DirectRoughness(DemPoints(counts), params, r2.box), r2, 0.0));
}

TEST_F(MapCommandTest, RollLimitIsSetInDegreesAndGivesTheClosedFormOnATiltedPlane) {
  // A plane rising 15 degrees towards +x (roll axis: the x gradient A of Eq. 10), 2 m x 2 m
  // at 5 cm, as a float TIFF so that heights are not quantized.
  constexpr int n = 40;
  const double tan15 = std::tan(15.0 * std::numbers::pi / 180.0);
  cv::Mat1f heights(n, n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) heights(r, c) = static_cast<float>(1.0 + tan15 * PixelX(c));
  }
  const fs::path tif = dir_ / "plane15.tif";
  WriteFloatTiff(tif, heights);

  // Eq. 10-23 on a perfect plane: sN = s_mu = 1, so s_center = gamma * s_slope = s_slope^2,
  // smoothing keeps it, and r = 1 - s_slope^(2 psi) with psi = 2.
  auto closed_form = [&](double roll_limit_deg) {
    const double slope = tan15 / std::tan(roll_limit_deg * std::numbers::pi / 180.0);
    const double s_slope = 1.0 - std::pow(slope, 4.0);
    return 1.0 - std::pow(s_slope, 4.0);
  };

  for (const double limit : {20.0, 30.0}) {
    const fs::path out = dir_ / ("roll" + std::to_string(static_cast<int>(limit)));
    std::vector<std::string> args = {"map", "--dem", tif.string(), "--resolution", "0.05",
                                     "--out", out.string(), "--quiet"};
    if (limit != 30.0) args.insert(args.end(), {"--set", "map.roll_limit=20"});
    const RunResult r = Run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = ReadJson(out / "map.json");
    EXPECT_NEAR(j["params"]["map"]["roll_limit"].get<double>(), limit, 1e-9);
    EXPECT_NEAR(j["params"]["map"]["pitch_limit"].get<double>(), 30.0, 1e-9);

    const Raster roughness = ReadGeoTiff(out / "roughness.tif");
    ASSERT_EQ(roughness.box, (CellBox{0, 0, 10, 10}));
    const double expected = closed_form(limit);
    for (int64_t i = 1; i < 9; ++i) {
      for (int64_t jj = 1; jj < 9; ++jj) {
        EXPECT_NEAR(roughness.at({i, jj}), expected, 1e-4)
            << "roll limit " << limit << ", cell " << i << "," << jj;
      }
    }
  }
  // The two limits must be told apart (0.75 vs 0.17).
  EXPECT_GT(closed_form(20.0) - closed_form(30.0), 0.5);
}

// ---- --layers all -------------------------------------------------------------------------

TEST_F(MapCommandTest, LayersAllWritesEveryLayer) {
  const cv::Mat1w counts = WriteRockPng(dir_ / "rock.png");
  const fs::path out = MapRockPng("out", {"--layers", "all"});
  const nlohmann::json j = ReadJson(out / "map.json");
  const CellBox box{0, 0, 30, 20};
  const std::vector<Point> points = DemPoints(counts);
  RoughnessMap direct(RoughnessParams{});
  direct.AddPoints(points);
  direct.Update();

  std::set<std::string> expected_files = kDocumentedFiles;
  expected_files.insert("layers");
  for (int l = 0; l < kNumRoughnessLayers; ++l) {
    const auto layer = static_cast<RoughnessLayer>(l);
    // roughness_hazard's evidence, which the roughness method's map does not compute.
    if (layer == RoughnessLayer::kMaxStep || layer == RoughnessLayer::kWindowSlope) continue;
    const std::string name = std::string(LayerName(layer));
    // The roughness itself is roughness.tif; every other layer goes to layers/.
    const fs::path file = layer == RoughnessLayer::kRoughness
                              ? out / "roughness.tif"
                              : out / "layers" / (name + ".tif");
    if (layer != RoughnessLayer::kRoughness) {
      expected_files.insert("layers/" + name + ".tif");
      EXPECT_TRUE(j["files"].contains("layers/" + name + ".tif")) << name;
    }
    ASSERT_TRUE(fs::exists(file)) << file;
    const Raster raster = ReadGeoTiff(file);
    EXPECT_TRUE(RastersNear(direct.Rasterize(layer, box), raster, 0.0)) << name;

    if (layer == RoughnessLayer::kPointCount) {
      // 0.2 m cells of 5 cm pixels: 4 x 4 pixel centres in each.
      EXPECT_EQ(raster.values.minCoeff(), 16.0f);
      EXPECT_EQ(raster.values.maxCoeff(), 16.0f);
    }
    if (layer == RoughnessLayer::kCoverage) {
      EXPECT_EQ(raster.values.minCoeff(), 1.0f);
      EXPECT_EQ(raster.values.maxCoeff(), 1.0f);
    }
    if (layer == RoughnessLayer::kSCenter) {
      EXPECT_FALSE(raster.values.hasNaN());
      EXPECT_EQ(raster.values.maxCoeff(), 1.0f);  // flat ground far from the rock
      EXPECT_LT(raster.values.minCoeff(), 0.5f);  // at the rock
    }
  }
  // The second method's layers are named by it: layers/pta.<name>.tif.
  PtaMap pta(PtaParams{});
  pta.AddPoints(points);
  pta.Update();
  const std::pair<PtaLayer, const char*> pta_layers[] = {{PtaLayer::kScore, "score"},
                                                         {PtaLayer::kObstacle, "obstacle"},
                                                         {PtaLayer::kMinZ, "min_z"},
                                                         {PtaLayer::kMaxZ, "max_z"},
                                                         {PtaLayer::kPointCount, "point_count"}};
  for (const auto& [layer, name] : pta_layers) {
    const std::string file = "layers/pta." + std::string(name) + ".tif";
    expected_files.insert(file);
    EXPECT_TRUE(j["files"].contains(file)) << file;
    ASSERT_TRUE(fs::exists(out / file)) << file;
    EXPECT_TRUE(RastersNear(pta.Rasterize(layer, box), ReadGeoTiff(out / file), 0.0)) << file;
  }
  EXPECT_EQ(Listing(out), expected_files);
}

// ---- Point clouds -------------------------------------------------------------------------

// Finite but huge coordinates (FLT_MAX, a sensor driver's "no return"; 1e30) are dropped and
// counted, and the map is the map of the other points: not an origin at -1e18 m, no crash.
TEST_F(MapCommandTest, PointsWithHugeCoordinatesAreDroppedAndCounted) {
  std::ostringstream text;
  for (int r = 0; r < 20; ++r) {
    for (int c = 0; c < 30; ++c) text << 0.1 * c + 0.05 << " " << 0.1 * r + 0.05 << " 0\n";
  }
  text << "3.4028234663852886e+38 1 0\n1 -3.4028234663852886e+38 0\n1 1 1e30\n";
  const fs::path txt = dir_ / "huge.xyz", out = dir_ / "huge";
  WriteText(txt, text.str());
  const RunResult r = Run({"map", "--points", txt.string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("dropped 3 points with a coordinate beyond +-3e+07 m"));
  const nlohmann::json j = ReadJson(out / "map.json");
  EXPECT_EQ(j["input"]["dropped_out_of_range"], 3);
  EXPECT_EQ(j["input"]["dropped_nonfinite"], 0);
  EXPECT_EQ(j["input"]["points_used"], 600);
  EXPECT_EQ(j["origin"], nlohmann::json::array({0.0, 0.0}));
  EXPECT_EQ(j["rows"], 10);
  EXPECT_EQ(j["cols"], 15);
}

// The same through each binary reader and the DEM: FLT_MAX and 1e30 in a binary PCD, a PLY's
// doubles beyond 3e7 m, a float TIFF pixel of 1e30 m: dropped and counted, the map that of the
// other points.
TEST_F(MapCommandTest, HugeCoordinatesFromEveryReaderAreDroppedAndCounted) {
  std::vector<PcdPoint> pcd;
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      pcd.push_back({0.1f * c + 0.05f, 0.1f * r + 0.05f, 0.0f, 0.0f, 0, 0.0});
    }
  }
  const float flt_max = std::numeric_limits<float>::max();
  pcd.push_back({flt_max, 0.5f, 0.0f, 0.0f, 0, 0.0});
  pcd.push_back({0.5f, -1e30f, 0.0f, 0.0f, 0, 0.0});
  WritePcd(dir_ / "huge.pcd", pcd, PcdViewpoint{});
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 101\nproperty double x\n"
      "property double y\nproperty double z\nend_header\n";
  auto put = [&](double v) {
    const uint64_t bits = std::bit_cast<uint64_t>(v);
    for (int k = 0; k < 8; ++k) ply += static_cast<char>((bits >> (8 * k)) & 0xff);
  };
  for (int k = 0; k < 100; ++k) put(0.1 * (k % 10) + 0.05), put(0.1 * (k / 10) + 0.05), put(0.0);
  put(0.5), put(0.5), put(-3.0e7 - 1.0);
  WriteText(dir_ / "huge.ply", ply);
  Raster dem;
  dem.cell_size = kRes;
  dem.box = CellBox{0, 0, 20, 20};
  dem.values = RasterValues::Constant(20, 20, 1.0f);
  dem.values(3, 4) = 1e30f;
  WriteGeoTiff(dir_ / "huge.tif", dem, "one pixel of 1e30 m");
  struct Case {
    std::vector<std::string> input;
    int64_t used, out_of_range;
  };
  const std::vector<Case> cases = {
      {{"--points", (dir_ / "huge.pcd").string()}, 100, 2},
      {{"--points", (dir_ / "huge.ply").string()}, 100, 1},
      {{"--dem", (dir_ / "huge.tif").string(), "--resolution", "0.05"}, 399, 1}};
  for (const Case& c : cases) {
    const fs::path out = dir_ / ("out_" + std::to_string(&c - cases.data()));
    std::vector<std::string> args = {"map", "--out", out.string()};
    args.insert(args.end(), c.input.begin(), c.input.end());
    const RunResult r = Run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = ReadJson(out / "map.json");
    EXPECT_EQ(j["input"]["points_used"], c.used) << c.input[1];
    EXPECT_EQ(j["input"]["dropped_out_of_range"], c.out_of_range) << c.input[1];
    EXPECT_EQ(j["origin"], nlohmann::json::array({0.0, 0.0})) << c.input[1];
    EXPECT_EQ(j["cols"], 5) << c.input[1];
  }
}

TEST_F(MapCommandTest, TextAndBinaryPcdOfTheSamePointsGiveTheSameMaps) {
  const cv::Mat1w counts = DemCounts(GroundWithRock, kRows, kCols);
  // The DEM's points as floats (what a PCD holds), times 1 ms apart row by row.
  std::vector<PcdPoint> pcd;
  std::ostringstream text;
  text << "# x y z t\n";
  auto add_line = [&](const PcdPoint& p) {
    char line[160];
    // %.17g of the float's exact double value reads back as that value exactly.
    std::snprintf(line, sizeof(line), "%.17g %.17g %.17g %.17g\n", static_cast<double>(p.x),
                  static_cast<double>(p.y), static_cast<double>(p.z), p.t);
    text << line;
  };
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      PcdPoint p;
      p.x = static_cast<float>(PixelX(c));
      p.y = static_cast<float>(PixelY(r, kRows));
      p.z = CountHeight(counts(r, c));
      p.t = 0.001 * r;
      pcd.push_back(p);
      add_line(p);
      if (r == 10 && c == 5) {
        PcdPoint bad = p;
        bad.x = std::numeric_limits<float>::quiet_NaN();
        pcd.push_back(bad);
        text << "nan 1.0 10.0 0.01\n";
      }
      if (r == 40 && c == 50) {
        PcdPoint bad = p;
        bad.z = std::numeric_limits<float>::infinity();
        pcd.push_back(bad);
        text << "2.0 1.0 inf 0.04\n";
      }
    }
  }
  const fs::path txt = dir_ / "cloud.txt", bin = dir_ / "cloud.pcd";
  WriteText(txt, text.str());
  WritePcd(bin, pcd, PcdViewpoint{});

  for (const auto& [file, out] : {std::pair{txt, dir_ / "from_text"}, std::pair{bin, dir_ / "from_pcd"}}) {
    const RunResult r = Run({"map", "--points", file.string(), "--out", out.string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("dropped 2 non-finite points"));
    EXPECT_EQ(Listing(out), kDocumentedFiles);
    const nlohmann::json j = ReadJson(out / "map.json");
    EXPECT_EQ(j["input"]["dropped_nonfinite"], 2) << file;
    EXPECT_EQ(j["input"]["points_read"], kRows * kCols + 2) << file;
    EXPECT_EQ(j["input"]["points_used"], kRows * kCols) << file;
    EXPECT_EQ(j["origin"], nlohmann::json::array({0.0, 0.0}));
    EXPECT_EQ(j["rows"], 20);
    EXPECT_EQ(j["cols"], 30);
  }
  EXPECT_EQ(ReadJson(dir_ / "from_text" / "map.json")["input"]["format"], "xyz");
  EXPECT_EQ(ReadJson(dir_ / "from_pcd" / "map.json")["input"]["format"], "pcd-binary");

  const Raster text_roughness = ReadGeoTiff(dir_ / "from_text" / "roughness.tif");
  EXPECT_TRUE(
      RastersNear(text_roughness, ReadGeoTiff(dir_ / "from_pcd" / "roughness.tif"), 0.0));
  EXPECT_TRUE(RastersNear(ReadGeoTiff(dir_ / "from_text" / "pta.tif"),
                          ReadGeoTiff(dir_ / "from_pcd" / "pta.tif"), 0.0));
  EXPECT_GE(text_roughness.at(CellAt(kRockX, kRockY, kCell)), 0.9f);
  EXPECT_LT(text_roughness.at(CellAt(1.0, 3.0, kCell)), 0.05f);
}

// ---- --features ---------------------------------------------------------------------------

TEST_F(MapCommandTest, FeaturesAreScoredInMapJson) {
  const fs::path features = dir_ / "features.json";
  WriteText(features,
            R"({"features": [{"name": "rock", "box": [2.9, 1.1, 3.5, 1.7]},
                             {"name": "flat", "box": [0.2, 2.6, 1.4, 3.8]}]})");
  const fs::path out = MapRockPng("out", {"--features", features.string()});
  EXPECT_EQ(Listing(out), kDocumentedFiles);
  const nlohmann::json j = ReadJson(out / "map.json");
  ASSERT_TRUE(j.contains("features")) << j.dump(2);
  const nlohmann::json& rock = j["features"]["rock"];
  EXPECT_GE(rock["roughness"]["max"].get<double>(), 0.9);
  EXPECT_GT(rock["pta"]["hazard_fraction"].get<double>(), 0.0);
  EXPECT_GE(rock["roughness"]["hazard_fraction"].get<double>(), 0.1);
  EXPECT_GT(rock["cells"].get<int>(), 0);
  const nlohmann::json& flat = j["features"]["flat"];
  EXPECT_LT(flat["roughness"]["max"].get<double>(), 0.05);
  EXPECT_EQ(flat["pta"]["hazard_fraction"].get<double>(), 0.0);
  EXPECT_EQ(flat["roughness"]["hazard_fraction"].get<double>(), 0.0);
  EXPECT_GT(flat["cells"].get<int>(), 0);
}

// A features file is read with the summary's limits: `1e999` ended in exit 3 (nlohmann's
// out_of_range was not caught) and nesting 100,000 deep overflowed the stack.
TEST_F(MapCommandTest, FeaturesFileWithHugeNumberOrDeepNestingIsRejected) {
  const fs::path huge = dir_ / "huge.features.json", deep = dir_ / "deep.features.json";
  WriteText(huge, R"({"features": [{"name": "rock", "box": [0, 0, 1e999, 1]}]})");
  WriteText(deep, std::string(100000, '[') + std::string(100000, ']'));
  WriteRockPng(dir_ / "rock.png");
  for (const auto& [file, says] : {std::pair{huge, "number overflow"},
                                   std::pair{deep, "nested at most 64 levels deep"}}) {
    const fs::path out = dir_ / "out";
    const RunResult r = Run({"map", "--dem", (dir_ / "rock.png").string(), "--resolution",
                             "0.05", "--features", file.string(), "--out", out.string()});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, AllOf(HasSubstr(file.string() + ": expected"), HasSubstr(says)));
    EXPECT_FALSE(fs::exists(out));
  }
}

// ---- Bad input: exit 2, one message, nothing written --------------------------------------

TEST_F(MapCommandTest, MissingDemIsRejected) {
  const std::string dem = (dir_ / "no_such_dem.png").string();
  ExpectRejected({"map", "--dem", dem, "--resolution", "0.05"}, {dem});
}

TEST_F(MapCommandTest, TruncatedPngIsRejected) {
  const fs::path png = dir_ / "truncated.png";
  WriteRockPng(png);
  const std::string bytes = ReadFileText(png);
  WriteText(png, bytes.substr(0, bytes.size() / 2));
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05"}, {png.string()});
}

// libpng's own "libpng error: ..." line went to stderr before the message (OpenCV's decoder
// printed it): now its text is in the one message (GDAL's, "libpng: ..."), the only line.
TEST_F(MapCommandTest, CorruptPngGivesOneMessageWithoutLibpngsOwnLine) {
  const fs::path png = dir_ / "corrupt.png";
  WriteRockPng(png);
  std::string bytes = ReadFileText(png);
  const size_t idat = bytes.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  bytes[idat + 10] = static_cast<char>(bytes[idat + 10] ^ 0x55);  // a bad CRC / inflate error
  WriteText(png, bytes);
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05"},
                 {png.string(), "corrupt or truncated PNG: "});
  const RunResult r = Run({"map", "--dem", png.string(), "--resolution", "0.05", "--out",
                           (dir_ / "o").string()});
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("rover-bench: ", 0), 0u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("corrupt or truncated PNG: libpng: ")) << r.err;
}

// A 1.7 MB PNG that declares 30,000 x 30,000 pixels ended in bad_alloc (exit 3): its size is
// checked against the memory limit before a pixel is decoded.
TEST_F(MapCommandTest, PngThatDeclaresTooManyPixelsIsRejectedBeforeDecoding) {
  const fs::path png = dir_ / "huge.png";
  WriteRockPng(png);
  std::string bytes = ReadFileText(png);
  for (const size_t at : {size_t{16}, size_t{20}}) {  // IHDR width, height: 30000 big-endian
    bytes[at] = 0, bytes[at + 1] = 0, bytes[at + 2] = 0x75, bytes[at + 3] = 0x30;
  }
  rover::testing::FixChunkCrc(bytes, 8);  // a well-formed header that asks for too much
  WriteText(png, bytes);
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05"},
                 {png.string(), "an image of 30000 x 30000 pixels would take about",
                  "MB of memory, more than the 8192 MB one input may take"});
}

// An all-NaN float TIFF made a map of nothing (exit 0), where an all-NaN cloud exits 2.
TEST_F(MapCommandTest, AllNanTiffIsRejectedLikeAnAllNanCloud) {
  Raster nan;
  nan.cell_size = kRes;
  nan.box = CellBox{0, 0, 40, 30};
  nan.values = RasterValues::Constant(30, 40, std::numeric_limits<float>::quiet_NaN());
  const fs::path tif = dir_ / "all_nan.tif";
  WriteGeoTiff(tif, nan, "no data");
  ExpectRejected({"map", "--dem", tif.string(), "--resolution", "0.05"},
                 {tif.string(), "no usable point"});
}

// Points scattered over 10^6 m: the raster limit is checked on the points' box before the maps
// allocate a chunk per point (bad_alloc or an out-of-memory kill before).
TEST_F(MapCommandTest, ScatteredPointsAreRejectedBeforeTheMapsAllocate) {
  std::ostringstream text;
  for (int k = 0; k < 20000; ++k) {
    text << (k * 7919 % 20000) * 50.0 << " " << (k * 104729 % 20000) * 50.0 << " 0\n";
  }
  const fs::path txt = dir_ / "scattered.xyz";
  WriteText(txt, text.str());
  ExpectRejected({"map", "--points", txt.string()},
                 {txt.string(), "cells fit in one raster"});
  // Every point beyond the maps' range: counted, and no usable point.
  WriteText(txt, "3.4e38 0 0\n0 -1e30 0\n");
  ExpectRejected({"map", "--points", txt.string()},
                 {txt.string(), "no usable point", "beyond +-3e+07 m"});
}

TEST_F(MapCommandTest, EightBitColourPngIsRejected) {
  const fs::path png = dir_ / "colour.png";
  ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat3b(40, 40, cv::Vec3b(10, 200, 30))));
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05"},
                 {png.string(), "16-bit"});
}

TEST_F(MapCommandTest, CellSmallerThanTwoDemPixelsIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05", "--cell", "0.08"},
                 {"--cell 0.08", "2 DEM pixels", "0.05"});
}

TEST_F(MapCommandTest, KZeroIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05", "--set", "map.K=0"},
                 {"K = 0", "expected 1 <= K"});
}

TEST_F(MapCommandTest, UnknownMapKeyIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected(
      {"map", "--dem", png.string(), "--resolution", "0.05", "--set", "map.nonsense=1"},
      {"map.nonsense", "unknown key", "roll_limit"});
}

TEST_F(MapCommandTest, NonNumericKIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05", "--set", "map.K=abc"},
                 {"map.K", "expected a number", "'abc'"});
}

TEST_F(MapCommandTest, PtaAlphaOutOfRangeIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected(
      {"map", "--dem", png.string(), "--resolution", "0.05", "--set", "pta.alpha=0.9"},
      {"alpha", "0.9", "expected"});
}

TEST_F(MapCommandTest, DemAndPointsTogetherAreRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  const fs::path txt = dir_ / "cloud.txt";
  WriteText(txt, "0 0 0\n0.1 0 0\n0 0.1 0\n");
  ExpectRejected({"map", "--dem", png.string(), "--resolution", "0.05", "--points", txt.string()},
                 {"--dem", "--points"});
}

TEST_F(MapCommandTest, NoInputIsRejected) {
  ExpectRejected({"map"}, {"--dem", "--points", "exactly one"});
}

TEST_F(MapCommandTest, DemWithoutResolutionIsRejected) {
  const fs::path png = dir_ / "rock.png";
  WriteRockPng(png);
  ExpectRejected({"map", "--dem", png.string()}, {png.string(), "--resolution", "required"});
}

TEST_F(MapCommandTest, PointsThatAreAllNanAreRejected) {
  const fs::path txt = dir_ / "all_nan.txt";
  WriteText(txt, "nan 0 0 0\n0 nan 0 0\n0 0 nan 0\nnan nan nan nan\n");
  ExpectRejected({"map", "--points", txt.string()}, {txt.string(), "no usable point"});
}

TEST_F(MapCommandTest, BadTokenInATextCloudIsRejectedWithItsLine) {
  const fs::path txt = dir_ / "bad_token.txt";
  WriteText(txt, "0 0 10 0\n0.1 0 10 0\n0.2 zz 10 0\n0.3 0 10 0\n");
  ExpectRejected({"map", "--points", txt.string()}, {txt.string() + ":3", "zz"});
}

}  // namespace
}  // namespace rover::bench
