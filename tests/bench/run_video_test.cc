// `run --video` (rover/bench/run/run_video.h): the film changes nothing of the run, has a frame
// every 0.1 simulated seconds, shows the rover where it was and the map as it built, and plays
// in a real browser (headless Chromium).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "rover/bench/run/run_video.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::ReadFileText;
using ::rover::testing::RunTool;

const std::string kExe = ROVER_BENCH_EXE;
const fs::path kScenario =
    fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / "ci_flat_straight.yaml";

// The last row of trajectory.csv: t, x, y (its first three columns).
std::vector<double> LastTrajectoryRow(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line, last;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  std::vector<double> v;
  std::stringstream s(last);
  for (std::string cell; std::getline(s, cell, ',') && v.size() < 3;) v.push_back(std::stod(cell));
  return v;
}

nlohmann::json WithoutPerf(const fs::path& run_json) {
  nlohmann::json j = nlohmann::json::parse(ReadFileText(run_json));
  j.erase("perf");
  return j;
}

class RunVideoTest : public ::rover::testing::TempDirTest {
 protected:
  // Both runs once for the suite: ci_flat_straight, roughness, with and without the film,
  // driven 2.5 m north of the field's centre line so that a picture upside down shows.
  static void SetUpTestSuite() {
    dir = ::rover::testing::FreshTempDir("rover_RunVideoTest");
    for (const bool video : {false, true}) {
      std::vector<std::string> args = {"run", kScenario.string(), "--method", "roughness",
                                       "--set", "rover.start=[-12, 2.5, 0]",
                                       "--set", "mission.waypoints=[[12, 2.5]]",
                                       "--quiet", "--out",
                                       (dir / (video ? "film" : "plain")).string()};
      if (video) args.push_back("--video");
      const auto r = RunTool(kExe, args, dir);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      ASSERT_EQ(r.err, "");
    }
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  static fs::path dir;
};
fs::path RunVideoTest::dir;

TEST_F(RunVideoTest, TheFilmChangesNothingOfTheRun) {
  const fs::path plain = dir / "plain" / "roughness", film = dir / "film" / "roughness";
  ASSERT_TRUE(fs::is_regular_file(film / "run.mp4"));
  EXPECT_FALSE(fs::exists(plain / "run.mp4"));
  EXPECT_EQ(ReadFileText(plain / "trajectory.csv"), ReadFileText(film / "trajectory.csv"));
  EXPECT_EQ(ReadFileText(plain / "events.csv"), ReadFileText(film / "events.csv"));
  EXPECT_EQ(WithoutPerf(plain / "run.json"), WithoutPerf(film / "run.json"));
}

TEST_F(RunVideoTest, HasAFrameEveryTenthOfASecondShowingTheRoverAndTheMap) {
  const fs::path film = dir / "film" / "roughness";
  const double time_s =
      nlohmann::json::parse(ReadFileText(film / "run.json"))["outcome"]["time_s"].get<double>();
  cv::VideoCapture in((film / "run.mp4").string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(in.isOpened());
  EXPECT_DOUBLE_EQ(in.get(cv::CAP_PROP_FPS), 10.0);
  // The field is 30 x 10 m of 0.2 m cells: 150 x 50 cells at 6 px, under a 48 px strip.
  EXPECT_EQ(in.get(cv::CAP_PROP_FRAME_WIDTH), 900);
  EXPECT_EQ(in.get(cv::CAP_PROP_FRAME_HEIGHT), kVideoStripPixels + 300);
  std::vector<cv::Mat> frames;
  for (cv::Mat f; in.read(f);) frames.push_back(f.clone());
  // A frame after the first step, then one every 0.1 s to the end.
  const double expected = std::floor(time_s * 10.0 + 1e-6) + 1;
  EXPECT_NEAR(static_cast<double>(frames.size()), expected, 1.0) << time_s;
  ASSERT_GE(frames.size(), 20u);

  // Pixel of world x, y (m): the field's west edge is x = -15, its north edge y = 5.
  const auto pixel = [](const cv::Mat& f, double x, double y) {
    const int c = static_cast<int>((x + 15.0) / 0.2 * 6), r =
        kVideoStripPixels + static_cast<int>((5.0 - y) / 0.2 * 6);
    return f.at<cv::Vec3b>(r, c);
  };
  const auto near = [](const cv::Vec3b& v, int b, int g, int r) {
    return std::abs(v[0] - b) < 40 && std::abs(v[1] - g) < 40 && std::abs(v[2] - r) < 40;
  };
  // Before the first revolution the map is unknown (grey) a few metres from the start.
  const cv::Vec3b first = pixel(frames.front(), -12.0, 3.5);
  EXPECT_TRUE(near(first, 128, 128, 128)) << first;
  // At the end: the rover (white) where trajectory.csv has it, and known flat ground (the
  // roughness ramp's green) 3 m to its side.
  const std::vector<double> end = LastTrajectoryRow(film / "trajectory.csv");
  ASSERT_EQ(end.size(), 3u);
  // (Half a metre behind its centre and 0.3 m to its left, off the black heading line; the
  // last frame is at most 0.1 s from the last row.)
  const cv::Vec3b rover = pixel(frames.back(), end[1] - 0.5, end[2] + 0.3);
  EXPECT_TRUE(near(rover, 255, 255, 255)) << rover << " at " << end[1] << ", " << end[2];
  EXPECT_NEAR(end[2], 2.5, 0.5);
  const cv::Vec3b beside = pixel(frames.back(), end[1] - 1.0, end[2] - 3.0);
  EXPECT_GT(beside[1], beside[2] + 40) << beside;  // green over red
  EXPECT_GT(beside[1], beside[0] + 40) << beside;  // green over blue
  const cv::Vec3b was_grey = pixel(frames.back(), -12.0, 3.5);
  EXPECT_FALSE(near(was_grey, 128, 128, 128)) << was_grey;
}

// Chromium opens the film from disk in a <video> element and reports its duration.
TEST_F(RunVideoTest, PlaysInChromium) {
  const fs::path film = dir / "film" / "roughness" / "run.mp4";
  cv::VideoCapture in(film.string(), cv::CAP_FFMPEG);
  const double frames = in.get(cv::CAP_PROP_FRAME_COUNT);
  const fs::path page = dir_ / "video.html";
  std::ofstream(page) << "<!doctype html><html><body><video id=v preload=metadata src='file://"
                      << film.string() << "'></video><p id=out>pending</p><script>"
                      << "const v = document.getElementById('v');"
                      << "v.onloadedmetadata = () => { document.getElementById('out')"
                      << ".textContent = 'duration=' + v.duration + ' width=' + v.videoWidth; };"
                      << "v.onerror = () => { document.getElementById('out').textContent = "
                      << "'error=' + v.error.code; };</script></body></html>\n";
  const auto r = RunTool("chromium",
                         {"--headless", "--no-sandbox", "--disable-gpu",
                          "--allow-file-access-from-files", "--virtual-time-budget=10000",
                          "--user-data-dir=" + (dir_ / "profile").string(), "--dump-dom",
                          "file://" + page.string()},
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("duration=([0-9.]+) width=([0-9]+)")))
      << r.out;
  EXPECT_NEAR(std::stod(m[1].str()), frames / 10.0, 0.15);
  EXPECT_EQ(m[2].str(), "900");
}

}  // namespace
}  // namespace rover::bench
