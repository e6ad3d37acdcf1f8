// `rover-bench profile` (rover/bench/cli/profile_command.h): the per-stage table of a summary's perf
// blocks, checked against numbers worked by hand, and the command end to end.
#include "rover/bench/cli/profile_command.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "rover/bench/common/input_error.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

json PerfRun(const std::string& method, int seed, double sim, double wall, double lidar_busy,
         double rays) {
  json stages = json::object();
  for (const char* s : kProfileStages) stages[s] = 0.5;
  stages["lidar"] = lidar_busy;
  stages["map_update"] = 2.0 * seed;  // seeds 1 and 2: 2 and 4 s, mean 3
  return {{"scenario", "flat"},
          {"method", method},
          {"seed", seed},
          {"outcome",
           {{"status", "goal"},
            {"reached_goal", true},
            {"time_s", sim},
            {"collisions", 0},
            {"wheel_strikes", 0}}},
          {"perf",
           {{"sim_time_s", sim},
            {"wall_time_s", wall},
            {"lidar_rays", rays},
            {"map_points", 1e6},
            {"peak_rss_mb", 100.0 * seed},
            {"stages_s", stages}}}};
}

TEST(ProfileTest, MeansSumsAndRatesPerScenarioAndMethod) {
  json s = {{"runs", json::array()}};
  s["runs"].push_back(PerfRun("pta", 1, 30.0, 10.0, 4.0, 8e6));
  s["runs"].push_back(PerfRun("pta", 2, 20.0, 15.0, 6.0, 12e6));
  json no_perf = PerfRun("blind", 1, 10.0, 1.0, 0.0, 0.0);
  no_perf.erase("perf");
  s["runs"].push_back(no_perf);
  const std::string md = ProfileMarkdown(s);
  // 2 runs; mean sim 25.0, mean wall 12.50; real-time factor 50 / 25 = 2.00; map_update mean
  // 3.00; lidar mean 5.00; rays/s over the busy time 20e6 / 10 = 2.00 M; map points/s
  // 2e6 / (ingest 0.5 + 0.5 + update 2 + 4) = 0.29 M; peak RSS mean 150.
  EXPECT_THAT(md, HasSubstr("| flat | pta | 2 | 25.0 | 12.50 | 2.00 | 0.50 | 0.50 | 5.00 | 0.50 "
                            "| 0.50 | 3.00 | 0.50 | 0.50 | 0.50 | 0.50 | 2.00 M | 0.29 M | 150 |"));
  EXPECT_THAT(md, Not(HasSubstr("| blind |"))) << "a run without perf is left out";
  EXPECT_THAT(md, HasSubstr("2 runs, 25.0 s of run wall time in all"));
  s["runs"][0]["perf"]["stages_s"]["physics"] = "slow";
  try {
    ProfileMarkdown(s);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs[0].perf.physics: expected a number"));
  }
}

TEST(ProfileTest, CommandReadsADirectoryOrAFileAndNamesABadOne) {
  const std::filesystem::path dir = ::rover::testing::FreshTempDir("rover_profile_cmd");
  json s = {{"runs", json::array({PerfRun("roughness", 1, 30.0, 12.0, 5.0, 1e7)})}};
  std::ofstream(dir / "summary.json") << s.dump();
  const std::string exe = ROVER_BENCH_EXE;
  auto r = ::rover::testing::RunCommand(exe + " profile " + dir.string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("| flat | roughness | 1 | 30.0 | 12.00 | 2.50 |"));
  r = ::rover::testing::RunCommand(exe + " profile " + (dir / "summary.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = ::rover::testing::RunCommand(exe + " profile " + (dir / "nothing").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nothing"));
}

}  // namespace
}  // namespace rover::bench
