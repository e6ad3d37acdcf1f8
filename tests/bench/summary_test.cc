// summary.json and summary.md (bench/score/summary.h): built from run.json files, read back,
// errors that name the file and the key, and the Markdown tables.
#include "bench/score/summary.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bench/common/input_error.h"
#include "tests/support/command.h"

namespace rover::bench {
namespace {

using ::rover::testing::ReadFileText;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

json RunJson(const std::string& scenario, const std::string& method, int seed) {
  return {{"scenario", scenario},
          {"method", method},
          {"seed", seed},
          {"version", "v1"},
          {"outcome",
           {{"status", "goal"}, {"reached_goal", true}, {"time_s", 41.2}, {"distance_m", 73.5},
            {"mean_speed", 1.78}, {"collisions", 0}, {"wheel_strikes", 0},
            {"hazard_cells_entered", 2}, {"max_roll", 8.1}, {"max_pitch", 11.3},
            {"vibration_rms", 0.9}, {"score", 0.61}}},
          {"map_quality",
           {{"auc", 0.93}, {"precision", 0.8}, {"recall", 0.9}, {"f1", 0.85}, {"spearman", 0.7},
            {"known_fraction", 0.4}}},
          {"features",
           {{"rock_a", {{"mean_score", 0.9}, {"max_score", 1.0}, {"truth_hazard_fraction", 0.8}}}}},
          {"perf", {{"wall_time_s", 9.8}}},
          {"scenario_expanded", {{"name", scenario}, {"terrain", {{"size", {80, 80}}}}}}};
}

class SummaryTest : public rover::testing::TempDirTest {
 protected:
  fs::path WriteRun(const std::string& sub, const std::string& text) {
    fs::create_directories(dir_ / sub);
    const fs::path p = dir_ / sub / "run.json";
    std::ofstream(p) << text;
    return p;
  }
  // The message of the InputError `f` throws ("" if none).
  template <typename F>
  std::string InputErrorOf(F&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(SummaryTest, FromRunFilesDropsTheExpandedScenarioAndAddsTheDirectory) {
  const json a = RunJson("marscape", "roughness", 7), b = RunJson("marscape", "pta", 7);
  const fs::path fa = WriteRun("out/roughness", a.dump()), fb = WriteRun("out/pta", b.dump());
  const json s = SummaryFromRunFiles({fa, fb}, dir_ / "out");
  ASSERT_EQ(s.at("runs").size(), 2u);
  EXPECT_TRUE(s.at("version").is_string());
  for (int k = 0; k < 2; ++k) {
    json expected = k == 0 ? a : b;
    expected.erase("scenario_expanded");
    expected["dir"] = k == 0 ? "roughness" : "pta";
    EXPECT_EQ(s["runs"][k], expected);
  }
  // Without a base directory, dir is the run file's directory as given.
  EXPECT_EQ(SummaryFromRunFiles({fa}).at("runs")[0].at("dir"),
            (dir_ / "out/roughness").generic_string());
}

TEST_F(SummaryTest, WriteThenReadGivesTheSameSummary) {
  const json s = SummaryFromRunFiles(
      {WriteRun("a", RunJson("flat", "blind", 1).dump()), WriteRun("b", RunJson("flat", "pta", 1).dump())},
      dir_);
  WriteSummary(dir_ / "summary.json", s);
  EXPECT_EQ(ReadSummary(dir_ / "summary.json"), s);
}

TEST_F(SummaryTest, BadRunFilesNameTheFileAndTheKey) {
  const fs::path missing = dir_ / "nowhere/run.json";
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({missing}); }), HasSubstr(missing.string()));
  const fs::path broken = WriteRun("broken", "{\"scenario\": \"x\",");
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({broken}); }),
              HasSubstr(broken.string() + ": not valid JSON"));
  json no_status = RunJson("s", "m", 1);
  no_status["outcome"].erase("status");
  const fs::path bad = WriteRun("bad", no_status.dump());
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({bad}); }),
              HasSubstr(bad.string() + ": run.outcome.status: expected one of goal"));
  // Two run files of the same scenario, method and seed.
  const fs::path one = WriteRun("one", RunJson("s", "m", 1).dump());
  const fs::path two = WriteRun("two", RunJson("s", "m", 1).dump());
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({one, two}); }),
              HasSubstr(two.string() + ": a second run s/m/1 (the first is " + one.string()));
}

TEST_F(SummaryTest, ReadSummaryNamesTheFileAndTheKey) {
  json s = {{"version", "v"}, {"runs", {RunJson("s", "m", 1)}}};
  s["runs"][0]["outcome"]["wheel_strikes"] = 1.5;
  const fs::path p = dir_ / "summary.json";
  std::ofstream(p) << s.dump();
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(p); }),
              HasSubstr(p.string() + ": runs[0].outcome.wheel_strikes: expected an integer >= 0, "
                                     "found 1.5"));
  std::ofstream(p) << "[1, 2]";
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(p); }), HasSubstr(p.string()));
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(dir_ / "none.json"); }),
              HasSubstr((dir_ / "none.json").string()));
}

TEST_F(SummaryTest, MarkdownPutsTheMethodsOfAScenarioSideBySide) {
  json pta = RunJson("marscape", "pta", 7);
  pta["outcome"]["status"] = "timeout";
  pta["outcome"]["reached_goal"] = false;
  pta["outcome"]["time_s"] = 120.0;
  pta["outcome"]["collisions"] = 3;
  pta["map_quality"]["auc"] = 0.8125;
  pta["features"]["rock_a"]["mean_score"] = 0.5;
  json blind = RunJson("marscape", "blind", 7);
  blind["map_quality"] = nullptr;
  blind.erase("features");
  json other = RunJson("flat", "roughness", 3);
  other.erase("features");
  const json s = {{"version", "v9"},
                  {"runs", {SummaryEntry(RunJson("marscape", "roughness", 7), "r"),
                            SummaryEntry(pta, "p"), SummaryEntry(blind, "b"),
                            SummaryEntry(other, "o")}}};
  const std::string md = SummaryMarkdown(s);
  EXPECT_THAT(md, HasSubstr("## marscape (seed 7)\n\n|  | roughness | pta | blind |\n"));
  EXPECT_THAT(md, HasSubstr("| status | goal | timeout | goal |\n"));
  EXPECT_THAT(md, HasSubstr("| time, s | 41.2 | 120 | 41.2 |\n"));
  EXPECT_THAT(md, HasSubstr("| collisions | 0 | 3 | 0 |\n"));
  EXPECT_THAT(md, HasSubstr("| hazard cells entered | 2 | 2 | 2 |\n"));
  EXPECT_THAT(md, HasSubstr("| map AUC | 0.93 | 0.8125 | n/a |\n"));
  EXPECT_THAT(md, HasSubstr("| score (BARN) | 0.61 | 0.61 | 0.61 |\n"));
  // Features: the truth once, then each method's mean and max; blind has none.
  EXPECT_THAT(md, HasSubstr("| feature | truth hazard fraction | roughness mean | roughness max | "
                            "pta mean | pta max | blind mean | blind max |\n"));
  EXPECT_THAT(md, HasSubstr("| rock_a | 0.8 | 0.9 | 1 | 0.5 | 1 | n/a | n/a |\n"));
  // The second scenario gets its own table, without a features table.
  const size_t flat = md.find("## flat (seed 3)\n\n|  | roughness |\n");
  ASSERT_NE(flat, std::string::npos) << md;
  EXPECT_THAT(md.substr(flat), Not(HasSubstr("feature")));
  EXPECT_LT(md.find("## marscape"), flat);

  WriteSummaryMarkdown(dir_ / "summary.md", s);
  EXPECT_EQ(ReadFileText(dir_ / "summary.md"), md);
}

TEST_F(SummaryTest, MarkdownNamesTheSeedWhenAScenarioHasSeveral) {
  const json s = {{"runs", {RunJson("flat", "pta", 1), RunJson("flat", "pta", 2)}}};
  EXPECT_THAT(SummaryMarkdown(s), HasSubstr("## flat\n\n|  | pta (seed 1) | pta (seed 2) |\n"));
}

}  // namespace
}  // namespace rover::bench
