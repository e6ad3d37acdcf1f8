// The committed example (results/map_example/) is a regression baseline: the generator must
// reproduce the DEM and the main job must reproduce the committed maps bit for bit. A change
// to either is deliberate and regenerates them (see README) with the reason in the commit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "rover/bench/io/raster_io.h"
#include "rover/testing/analytic_terrain.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

const fs::path kExample = fs::path(ROVER_SOURCE_DIR) / "results" / "map_example";

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rover_map_example_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(MapExampleTest, GeneratorReproducesTheCommittedDem) {
  const fs::path dir = FreshDir("dem");
  const std::string cmd = std::string(ROVER_EXAMPLE_DEM_EXE) + " " + (dir / "patch").string() +
                          " > " + (dir / "log").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const cv::Mat fresh = cv::imread((dir / "patch.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat committed =
      cv::imread((kExample / "marscape_patch.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(committed.empty());
  ASSERT_EQ(fresh.size(), committed.size());
  ASSERT_EQ(fresh.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(fresh != committed), 0);
  EXPECT_EQ(Slurp(dir / "patch.features.json"),
            Slurp(kExample / "marscape_patch.features.json"));
}

TEST(MapExampleTest, MainJobReproducesTheCommittedMaps) {
  const fs::path out = FreshDir("maps");
  const std::string cmd = std::string(ROVER_BENCH_EXE) + " map --dem " +
                          (kExample / "marscape_patch.png").string() +
                          " --resolution 0.05 --features " +
                          (kExample / "marscape_patch.features.json").string() + " --out " +
                          out.string() + " --quiet";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const char* name : {"roughness.tif", "pta.tif"}) {
    SCOPED_TRACE(name);
    const Raster fresh = ReadGeoTiff(out / name);
    const Raster committed = ReadGeoTiff(kExample / name);
    EXPECT_TRUE(rover::testing::RastersNear(committed, fresh, 0.0));
  }
}

}  // namespace
}  // namespace rover::bench
