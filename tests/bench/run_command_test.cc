// `rover-bench run` and `rover-bench suite` end to end: the files docs/outputs.md promises, the
// fields of run.json, determinism, and bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::FreshTempDir;
using ::rover::testing::ReadFileText;
using ::rover::testing::RunCommand;
using ::testing::HasSubstr;

const std::string kExe = ROVER_BENCH_EXE;
const std::string kFlat =
    (fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / "ci_flat_straight.yaml").string();

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadFileText(p)); }

TEST(RunCommandTest, WritesEveryPromisedFileAndField) {
  const fs::path dir = FreshTempDir("rover_run_cmd_files");
  const auto r = RunCommand(kExe + " run " + kFlat +
                                " --method roughness,blind --set mission.timeout=4 --quiet --out " +
                                (dir / "out").string(),
                            dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir / "out";
  for (const char* f : {"roughness/run.json", "roughness/roughness.png",
                        "roughness/trajectory.png", "roughness/trajectory.csv", "blind/run.json",
                        "blind/trajectory.png", "blind/trajectory.csv", "truth.png",
                        "summary.json", "summary.md", "speed.png", "index.html"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  // The report of a run: its world is the directory itself.
  const std::string page = ReadFileText(out / "index.html");
  EXPECT_THAT(page, HasSubstr("<a href=\"roughness/trajectory.png\"><img src="));
  EXPECT_THAT(page, HasSubstr("<a href=\"truth.png\"><img src=\"truth.png\""));
  EXPECT_THAT(page, HasSubstr("<a href=\"blind/run.json\">run.json</a>"));
  EXPECT_FALSE(fs::exists(out / "blind" / "roughness.png")) << "blind has no map";
  EXPECT_FALSE(fs::exists(out / "roc.png")) << "flat ground has no hazard: no ROC to draw";
  const nlohmann::json j = ReadJson(out / "roughness" / "run.json");
  EXPECT_EQ(j["scenario"], "ci_flat_straight");
  EXPECT_EQ(j["method"], "roughness");
  EXPECT_EQ(j["seed"], 7);
  for (const char* k : {"status", "reached_goal", "time_s", "distance_m", "mean_speed",
                        "collisions", "wheel_strikes", "hazard_cells_entered", "max_roll",
                        "max_pitch", "vibration_rms", "score"}) {
    EXPECT_TRUE(j["outcome"].contains(k)) << k;
  }
  EXPECT_EQ(j["outcome"]["status"], "timeout");
  EXPECT_NEAR(j["outcome"]["time_s"].get<double>(), 4.0, 0.01);
  for (const char* k : {"auc", "precision", "recall", "f1", "spearman", "known_fraction"}) {
    EXPECT_TRUE(j["map_quality"].contains(k)) << k;
  }
  for (const char* k : {"sim_time_s", "wall_time_s", "realtime_factor", "lidar_rays",
                        "lidar_rays_per_s", "map_points_per_s", "peak_rss_mb"}) {
    EXPECT_TRUE(j["perf"][k].is_number()) << k;
  }
  EXPECT_GT(j["perf"]["lidar_rays"].get<double>(), 4 * 694000 * 0.9);
  EXPECT_EQ(j["scenario_expanded"]["mission"]["timeout"], 4);
  EXPECT_TRUE(ReadJson(out / "blind" / "run.json")["map_quality"].is_null());
  // trajectory.csv: the documented columns (docs/outputs.md#trajectorycsv), one row per 50 ms
  // control step.
  const std::string csv = ReadFileText(out / "roughness" / "trajectory.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,x,y,z,roll,pitch,yaw,speed,commanded_speed,speed_limit");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 80);
  const nlohmann::json summary = ReadJson(out / "summary.json");
  ASSERT_EQ(summary["runs"].size(), 2u);
}

TEST(RunCommandTest, SameSeedSameRunJsonExceptPerfAndVersion) {
  const fs::path dir = FreshTempDir("rover_run_cmd_det");
  auto run = [&](const std::string& name, const std::string& extra) {
    const auto r = RunCommand(kExe + " run " + kFlat +
                                  " --method pta,oracle --set mission.timeout=3 --quiet " + extra +
                                  " --out " + (dir / name).string(),
                              dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    nlohmann::json j = ReadJson(dir / name / "pta" / "run.json");
    j.erase("perf");
    j.erase("version");
    return j;
  };
  const nlohmann::json a = run("a", ""), b = run("b", "--jobs 2");  // two runs at once
  EXPECT_EQ(a, b);
  EXPECT_EQ(ReadFileText(dir / "a" / "pta" / "trajectory.csv"),
            ReadFileText(dir / "b" / "pta" / "trajectory.csv"));
  const nlohmann::json c = run("c", "--seed 8");
  EXPECT_NE(a["outcome"], c["outcome"]) << "another seed, other noise, another run";
}

TEST(RunCommandTest, BadInputIsExitTwoAndLeavesNothing) {
  const fs::path dir = FreshTempDir("rover_run_cmd_bad");
  const fs::path out = dir / "out";
  auto r = RunCommand(kExe + " run " + kFlat + " --method roughness,ptaa --out " + out.string(),
                      dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("found 'ptaa'"));
  r = RunCommand(kExe + " run " + kFlat + " --set mission.timeout=-1 --out " + out.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("mission.timeout"));
  r = RunCommand(kExe + " run " + kFlat + " --jobs 0 --out " + out.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--jobs"));
  EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
}

TEST(SuiteCommandTest, RunsEveryEntryInParallelAndSummarises) {
  const fs::path dir = FreshTempDir("rover_suite_cmd");
  {
    std::ofstream f(dir / "s.yaml");
    f << "version: 1\nname: t\nruns:\n"
      << "  - {scenario: " << kFlat << ", methods: [blind, oracle], seeds: [7, 9],\n"
      << "     set: {mission.timeout: 3}}\n";
  }
  const auto r = RunCommand(
      kExe + " suite " + (dir / "s.yaml").string() + " --jobs 2 --out " + (dir / "o").string(),
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir / "o" / "summary.json");
  ASSERT_EQ(s["runs"].size(), 4u);
  for (const char* d : {"ci_flat_straight-seed7/blind/run.json",
                        "ci_flat_straight-seed9/oracle/run.json",
                        "ci_flat_straight-seed9/truth.png"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / "o" / d)) << d;
  }
  EXPECT_EQ(ReadJson(dir / "o" / "ci_flat_straight-seed9/oracle/run.json")["seed"], 9);
  // The summary passes `check` against itself.
  const auto c = RunCommand(kExe + " check " + (dir / "o" / "summary.json").string() + " " +
                                (dir / "o" / "summary.json").string(),
                            dir);
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

TEST(SuiteCommandTest, AMalformedSuiteIsBadInputNotACrash) {
  const fs::path dir = FreshTempDir("rover_suite_cmd_malformed");
  const std::string cases[] = {"version: [1]\nruns: []\n",
                               "version: 1\nruns:\n  - {scenario: x.yaml, methods: [[pta]]}\n",
                               "version: 1\nruns:\n  - {scenario: x.yaml, set: {[a]: 1}}\n"};
  for (const std::string& text : cases) {
    {
      std::ofstream f(dir / "s.yaml");
      f << text;
    }
    const auto r = RunCommand(
        kExe + " suite " + (dir / "s.yaml").string() + " --out " + (dir / "o").string(), dir);
    EXPECT_EQ(r.exit_code, 2) << text << r.err;
    EXPECT_THAT(r.err, HasSubstr("s.yaml:")) << text;
  }
}

TEST(SuiteCommandTest, BadSuiteNamesTheLineAndKey) {
  const fs::path dir = FreshTempDir("rover_suite_cmd_bad");
  {
    std::ofstream f(dir / "s.yaml");
    f << "version: 1\nruns:\n  - {scenario: " << kFlat << ", methds: [blind]}\n";
  }
  const auto r = RunCommand(
      kExe + " suite " + (dir / "s.yaml").string() + " --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("s.yaml:3:"));
  EXPECT_THAT(r.err, HasSubstr("runs.0.methds"));
  EXPECT_FALSE(fs::exists(dir / "o" / "summary.json"));
}

}  // namespace
}  // namespace rover::bench
