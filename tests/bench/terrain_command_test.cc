#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rover/bench/io/raster_io.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Result {
  int code;
  std::string err;
};

Result RunTerrainCommand(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string(ROVER_BENCH_EXE) + " terrain " + args + " > " +
                          (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  std::ifstream e(dir / "stderr");
  std::stringstream s;
  s << e.rdbuf();
  return {WEXITSTATUS(status), s.str()};
}

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rover_terrain_cmd_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(TerrainCommandTest, WritesReliefTruthAndPerFeatureNumbers) {
  const fs::path dir = Fresh("ok");
  const fs::path scenario = fs::path(ROVER_SOURCE_DIR) / "scenarios" / "marscape.yaml";
  const Result r = RunTerrainCommand(scenario.string() + " --set terrain.resolution=0.1 --out " +
                           (dir / "out").string(),
                       dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"terrain.png", "truth.png", "truth.tif", "terrain.json"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  std::ifstream in(dir / "out" / "terrain.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["scenario"], "marscape");
  // The two 0.4572 m rocks are hazards over their footprints; the bumps are rough, not hazard.
  EXPECT_DOUBLE_EQ(j["features"]["rock_a"]["truth_hazard_fraction"].get<double>(), 1.0);
  EXPECT_GT(j["features"]["uneven"]["truth_rough_fraction"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["features"]["uneven"]["truth_hazard_fraction"].get<double>(), 0.0);
  EXPECT_EQ(j["terrain"]["rocks_taller_than_obstacle_height"], 2);
  EXPECT_TRUE(j.contains("scenario_expanded"));
  // truth.tif holds the classes on the map's 0.2 m cells, centred on the origin.
  const Raster truth = ReadGeoTiff(dir / "out" / "truth.tif");
  EXPECT_EQ(truth.cell_size, 0.2);
  EXPECT_EQ(truth.box, (CellBox{-200, -200, 200, 200}));
  EXPECT_EQ(truth.at(CellOf(0.0, -30.0, 0.2)), 0.0f);  // open flat ground
  EXPECT_EQ(truth.at(CellOf(6.0, 0.8, 0.2)), 2.0f);    // rock_a
}

TEST(TerrainCommandTest, BadScenarioIsExitTwoAndWritesNothing) {
  const fs::path dir = Fresh("bad");
  std::ofstream(dir / "bad.yaml") << "version: 1\nmission: {waypoints: [[1, 0]]}\nterrain: {sise: 3}\n";
  const Result r = RunTerrainCommand((dir / "bad.yaml").string() + " --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml:3:"));
  EXPECT_THAT(r.err, HasSubstr("terrain.sise"));
  EXPECT_TRUE(!fs::exists(dir / "out") || fs::is_empty(dir / "out"));
}

}  // namespace
}  // namespace rover::bench
