#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "rover/bench/io/point_cloud.h"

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

// PCL's own reader (pcl-tools, installed by setup.sh) on the scan.pcd the command wrote:
// pcl_convert_pcd_ascii_binary loads the binary file with pcl::PCDReader and writes it back as
// ASCII, which is then checked field by field against what the command says it wrote.
TEST(ScanCommandTest, PclToolsReadScanPcd) {
  const std::string tool = "pcl_convert_pcd_ascii_binary";
  ASSERT_EQ(std::system(("command -v " + tool + " > /dev/null 2>&1").c_str()), 0)
      << tool << " (Debian package pcl-tools) is not installed: run ./setup.sh --deps";
  const fs::path dir = Fresh("pcl");
  std::string err;
  // Flat ground reaching beyond the LiDAR's 70 m all round (coarse: it is flat).
  ASSERT_EQ(RunScanCommand(kFlat +
                               " --set lidar.range_noise=0 --set terrain.size=[180,180] --set "
                               "terrain.resolution=0.5 --out " + (dir / "a").string(),
                           dir, &err),
            0)
      << err;
  const fs::path ascii = dir / "ascii.pcd";
  const std::string cmd = tool + " " + (dir / "a" / "scan.pcd").string() + " " + ascii.string() +
                          " 0 17 > " + (dir / "pcl.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << Bytes(dir / "pcl.log");
  ASSERT_THAT(Bytes(dir / "pcl.log"), ::testing::Not(::testing::HasSubstr("ERROR")));

  std::ifstream in(ascii);
  std::string line;
  std::map<std::string, std::string> header;
  while (std::getline(in, line)) {
    const size_t space = line.find(' ');
    header[line.substr(0, space)] = space == std::string::npos ? "" : line.substr(space + 1);
    if (line.starts_with("DATA")) break;
  }
  EXPECT_EQ(header["FIELDS"], "x y z intensity ring t");
  EXPECT_EQ(header["SIZE"], "4 4 4 4 2 8");
  EXPECT_EQ(header["TYPE"], "F F F F U F");
  EXPECT_EQ(header["DATA"], "ascii");
  std::ifstream json_in(dir / "a" / "scan.json");
  const nlohmann::json j = nlohmann::json::parse(json_in);
  const int64_t hits = j["hits"].get<int64_t>();
  EXPECT_EQ(header["POINTS"], std::to_string(hits));
  EXPECT_EQ(header["WIDTH"], std::to_string(hits));
  // The viewpoint is the sensor pose at the scan start (PCL writes it to 6 digits).
  std::istringstream vp(header["VIEWPOINT"]);
  double v[7];
  for (double& x : v) vp >> x;
  ASSERT_TRUE(vp);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(v[k], j["sensor_pose"]["position"][k].get<double>(), 1e-3);
  }

  // Every point as PCL read it: the same values as our own reader's, and on flat ground each
  // of the downward rings whose ground range is within 70 m hit at every one of its 2170
  // firings (rings 0-21 of the HDL-32E from 2 m up; ring 22 at -1.33 deg would need 86 m).
  const PointCloud ours = ReadPointCloud(dir / "a" / "scan.pcd");
  ASSERT_EQ(static_cast<int64_t>(ours.points.size()), hits);
  std::array<int, 32> per_ring{};
  size_t k = 0;
  for (; std::getline(in, line); ++k) {
    std::istringstream row(line);
    double x, y, z, intensity, t;
    int ring;
    row >> x >> y >> z >> intensity >> ring >> t;
    ASSERT_TRUE(row) << "row " << k << ": " << line;
    ASSERT_LT(k, ours.points.size());
    const Point& p = ours.points[k];
    ASSERT_EQ(static_cast<float>(x), static_cast<float>(p.x)) << k;
    ASSERT_EQ(static_cast<float>(y), static_cast<float>(p.y)) << k;
    ASSERT_EQ(static_cast<float>(z), static_cast<float>(p.z)) << k;
    ASSERT_EQ(t, p.t) << k;
    ASSERT_EQ(intensity, 0.0);
    ASSERT_GE(ring, 0);
    ASSERT_LT(ring, 32);
    ++per_ring[static_cast<size_t>(ring)];
  }
  EXPECT_EQ(static_cast<int64_t>(k), hits);
  for (int r = 0; r < 32; ++r) EXPECT_EQ(per_ring[r], r <= 21 ? 2170 : 0) << "ring " << r;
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
