#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/io/point_cloud.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

int RunScanCommand(const std::string& args, const fs::path& dir, std::string* err) {
  const std::string cmd = std::string(ROVER_BENCH_EXE) + " scan " + args + " > " +
                          (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  std::ifstream e(dir / "stderr");
  std::stringstream s;
  s << e.rdbuf();
  *err = s.str();
  return WEXITSTATUS(status);
}

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rover_scan_cmd_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kFlat =
    (fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / "ci_flat_straight.yaml").string();

TEST(ScanCommandTest, FlatGroundScanLiesOnTheGroundWithPerLaserTimes) {
  const fs::path dir = Fresh("flat");
  std::string err;
  ASSERT_EQ(RunScanCommand(kFlat + " --set lidar.range_noise=0 --out " + (dir / "a").string(),
                           dir, &err),
            0)
      << err;
  const PointCloud cloud = ReadPointCloud(dir / "a" / "scan.pcd");
  ASSERT_GT(cloud.points.size(), 10000u);
  EXPECT_TRUE(cloud.stats.has_time);
  for (const Point& p : cloud.points) {
    ASSERT_NEAR(p.z, 0.0, 1e-3);  // the flat ground; the rover's own geoms are not seen
    ASSERT_GE(p.t, 0.0);
    ASSERT_LT(p.t, 0.1);
  }
  std::ifstream in(dir / "a" / "scan.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["rays_cast"], 69440);
  EXPECT_EQ(j["hits"], static_cast<int64_t>(cloud.points.size()));
  // The sensor stands about 2 m above the ground after settling.
  EXPECT_NEAR(j["sensor_pose"]["position"][2].get<double>(), 2.0, 0.05);
}

TEST(ScanCommandTest, SameSeedSameScanBitForBit) {
  const fs::path dir = Fresh("det");
  std::string err;
  ASSERT_EQ(RunScanCommand(kFlat + " --out " + (dir / "a").string(), dir, &err), 0) << err;
  ASSERT_EQ(RunScanCommand(kFlat + " --out " + (dir / "b").string(), dir, &err), 0) << err;
  EXPECT_EQ(Bytes(dir / "a" / "scan.pcd"), Bytes(dir / "b" / "scan.pcd"));
  ASSERT_EQ(RunScanCommand(kFlat + " --seed 8 --out " + (dir / "c").string(), dir, &err), 0);
  EXPECT_NE(Bytes(dir / "a" / "scan.pcd"), Bytes(dir / "c" / "scan.pcd"));
}

TEST(ScanCommandTest, BadArgumentsAreExitTwoAndWriteNothing) {
  const fs::path dir = Fresh("bad");
  std::string err;
  EXPECT_EQ(RunScanCommand(kFlat + " --revolutions 0 --out " + (dir / "o").string(), dir, &err),
            2);
  EXPECT_THAT(err, ::testing::HasSubstr("--revolutions"));
  EXPECT_EQ(RunScanCommand(kFlat + " --frame body --out " + (dir / "o").string(), dir, &err), 2);
  EXPECT_THAT(err, ::testing::HasSubstr("--frame"));
  EXPECT_FALSE(fs::exists(dir / "o" / "scan.pcd"));
}

}  // namespace
}  // namespace rover::bench
