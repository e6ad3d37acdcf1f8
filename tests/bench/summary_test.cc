// summary.json and summary.md (rover/bench/score/summary.h): built from run.json files, read back,
// errors that name the file and the key, and the Markdown tables.
#include "rover/bench/score/summary.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rover/bench/common/input_error.h"
#include "rover/bench/score/statistics.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

using ::rover::testing::ReadFileText;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::AllOf;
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
  const json s = SummaryFromRunFiles({WriteRun("a", RunJson("flat", "blind", 1).dump()),
                                      WriteRun("b", RunJson("flat", "pta", 1).dump())},
                                     dir_);
  WriteSummary(dir_ / "summary.json", s);
  EXPECT_EQ(ReadSummary(dir_ / "summary.json"), s);
}

TEST_F(SummaryTest, BadRunFilesNameTheFileAndTheKey) {
  const fs::path missing = dir_ / "nowhere/run.json";
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({missing}); }), HasSubstr(missing.string()));
  const fs::path broken = WriteRun("broken", "{\"scenario\": \"x\",");
  EXPECT_THAT(InputErrorOf([&] { SummaryFromRunFiles({broken}); }),
              HasSubstr(broken.string() + ": expected valid JSON"));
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

// A number beyond double's range and nesting 100,000 deep (a stack overflow in the parser's
// callers before): bad input naming the file, from a file or from text.
TEST_F(SummaryTest, HugeNumbersAndDeepNestingAreErrorsNamingTheFile) {
  const fs::path p = dir_ / "summary.json";
  std::ofstream(p) << "{\"runs\": [], \"x\": 1e999}";
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(p); }),
              AllOf(HasSubstr(p.string() + ": expected valid JSON"), HasSubstr("1e999")));
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  std::ofstream(p, std::ios::trunc) << deep;
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(p); }),
              HasSubstr(p.string() + ": expected JSON nested at most 64 levels deep"));
  EXPECT_THAT(InputErrorOf([&] { ParseSummary("{\"runs\": [], \"a\": " + deep + "}", "t.json"); }),
              HasSubstr("t.json: expected JSON nested at most 64 levels deep"));
  const fs::path run = WriteRun("deep", "{\"scenario\": " + deep + "}");
  EXPECT_THAT(InputErrorOf([&] { ReadRunFile(run); }), HasSubstr(run.string()));
  // 63 levels inside the summary's object are fine.
  json nested = json::array();
  for (int k = 0; k < 62; ++k) nested = json::array({nested});
  json ok = {{"version", "v"}, {"runs", {RunJson("s", "m", 1)}}, {"extra", nested}};
  EXPECT_EQ(ParseSummary(ok.dump(), "t.json"), ok);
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

TEST_F(SummaryTest, MarkdownListsTheRunsWithMujocoWarnings) {
  json quiet = RunJson("marscape", "roughness", 7);
  quiet["mujoco"] = {{"warnings", {{"contact_full", 0}, {"bad_qacc", 0}}}, {"max_contacts", 9}};
  json warned = RunJson("marscape", "pta", 7);
  warned["mujoco"] = {{"warnings", {{"contact_full", 122}, {"bad_qacc", 1}}}};
  const json none = {{"runs", {SummaryEntry(quiet, "q")}}};
  EXPECT_THAT(SummaryMarkdown(none),
              HasSubstr("## MuJoCo warnings\n\nNone in any run that recorded them.\n"));
  const json old = {{"runs", {SummaryEntry(RunJson("marscape", "roughness", 7), "o")}}};
  EXPECT_THAT(SummaryMarkdown(old),
              HasSubstr("## MuJoCo warnings\n\nNot recorded for 1 of 1 runs"));
  const json some = {{"runs", {SummaryEntry(quiet, "q"), SummaryEntry(warned, "w")}}};
  const std::string md = SummaryMarkdown(some);
  EXPECT_THAT(md, HasSubstr("## MuJoCo warnings\n\n- marscape, pta, seed 7: bad_qacc x1, "
                            "contact_full x122\n"));
  EXPECT_THAT(md, Not(HasSubstr("roughness, seed 7:")));
}

TEST_F(SummaryTest, MarkdownNamesTheSeedWhenAScenarioHasSeveral) {
  const json s = {{"runs", {RunJson("flat", "pta", 1), RunJson("flat", "pta", 2)}}};
  EXPECT_THAT(SummaryMarkdown(s), HasSubstr("## flat\n\n|  | pta (seed 1) | pta (seed 2) |\n"));
}

// Two methods on six seeds: roughness strikes fewer wheels on every seed (verdict), their
// times differ by +-1 s alternately (no difference shown).
json SixSeeds() {
  json runs = json::array();
  for (int seed = 1; seed <= 6; ++seed) {
    json r = RunJson("rockyard", "roughness", seed), p = RunJson("rockyard", "pta", seed);
    r["outcome"]["wheel_strikes"] = seed;
    p["outcome"]["wheel_strikes"] = seed + 9;
    r["outcome"]["time_s"] = 40.0 + (seed % 2 ? 1 : -1);
    p["outcome"]["time_s"] = 40.0;
    runs.push_back(SummaryEntry(r, "r" + std::to_string(seed)));
    runs.push_back(SummaryEntry(p, "p" + std::to_string(seed)));
  }
  return {{"version", "v9"}, {"runs", runs}};
}

TEST_F(SummaryTest, FromRunFilesAttachesTheStatisticsAndReadAcceptsSummariesWithout) {
  std::vector<fs::path> files;
  json plain = SixSeeds();
  for (const json& run : plain["runs"]) {
    files.push_back(WriteRun(run["dir"].get<std::string>(), run.dump()));
  }
  const json s = SummaryFromRunFiles(files, dir_);
  ASSERT_TRUE(s.contains("statistics"));
  EXPECT_EQ(s["statistics"], SummaryStatistics(s));
  EXPECT_EQ(s["statistics"]["paired"][0]["metrics"]["wheel_strikes"]["verdict"],
            "roughness better");
  // Round trip with the statistics, and a summary without them (older writers) reads too.
  WriteSummary(dir_ / "summary.json", s);
  EXPECT_EQ(ReadSummary(dir_ / "summary.json"), s);
  json without = s;
  without.erase("statistics");
  WriteSummary(dir_ / "old.json", without);
  EXPECT_EQ(ReadSummary(dir_ / "old.json"), without);
  // statistics of the wrong type is an error naming the key.
  json bad = s;
  bad["statistics"] = 3;
  WriteSummary(dir_ / "bad.json", bad);
  EXPECT_THAT(InputErrorOf([&] { ReadSummary(dir_ / "bad.json"); }),
              HasSubstr("bad.json: statistics: expected an object"));
}

TEST_F(SummaryTest, MarkdownWithSeveralSeedsBeginsWithVerdictsAndTransposesTheRunTable) {
  const json s = SixSeeds();
  const std::string md = SummaryMarkdown(s);
  // Strikes: d = -9 on every seed; Wilcoxon exact p = 2 / 2^6 = 0.03125.
  EXPECT_THAT(md, HasSubstr("## Verdicts\n\n"));
  EXPECT_THAT(md, HasSubstr("- rockyard, roughness vs pta: wheel_strikes: roughness better (mean "
                            "paired difference -9 [-9, -9], Wilcoxon p = 0.031, "
                            "P(roughness better) = 1.00, 6 seeds)\n"));
  // Time: +1, -1 alternately; equal otherwise.
  EXPECT_THAT(md, HasSubstr("- rockyard, roughness vs pta: no difference shown: reached_goal, "
                            "time_s, collisions, hazard_cells_entered, vibration_rms, score, "
                            "map_quality.auc, map_quality.spearman\n"));
  EXPECT_LT(md.find("## Verdicts"), md.find("## Statistics per method"));
  EXPECT_LT(md.find("## Statistics per method"), md.find("## Paired differences"));
  // Per method: goal rate with Wilson (6/6: 0.61-1.00) and mean [interval].
  EXPECT_THAT(md, HasSubstr("| method | seeds | goal rate | time, s (goal runs) | distance, m | "
                            "collisions | wheel strikes |"));
  EXPECT_THAT(md, HasSubstr("| pta | 6 | 6/6 (0.61-1.00) | 40 [40, 40] | 73.5 [73.5, 73.5] | "
                            "0 [0, 0] | 12.5 ["));
  EXPECT_THAT(md, HasSubstr("| roughness vs pta | wheel_strikes | 6 | -9 [-9, -9] | -9 [-9, -9] | "
                            "0.031 | 1.00 | 2 | roughness better |\n"));
  EXPECT_THAT(md, HasSubstr("| roughness vs pta | reached_goal | 6 | 0 [0, 0] | 0 [0, 0] | 1 "
                            "(McNemar 1) | 0.50 | n/a | no difference shown |\n"));
  EXPECT_THAT(md, HasSubstr("| roughness vs pta | distance_m | 6 |"));
  // Six seeds: one row per run, by method then seed.
  EXPECT_THAT(md, HasSubstr("## rockyard (12 runs, one row per run)\n\n| scenario | method | "
                            "seed | status | time, s | collisions | wheel strikes | hazard cells "
                            "| vibration rms | BARN | AUC | Spearman |\n"));
  EXPECT_THAT(md, HasSubstr("| rockyard | roughness | 1 | goal | 41 | 0 | 1 | 2 | 0.9 | 0.61 | "
                            "0.93 | 0.7 |\n| rockyard | roughness | 2 | goal | 39 |"));
  EXPECT_THAT(md, HasSubstr("| rockyard | pta | 6 | goal | 40 | 0 | 15 | 2 | 0.9 | 0.61 | 0.93 | "
                            "0.7 |\n"));
  EXPECT_THAT(md, HasSubstr("| method | seed | rock_a truth hazard fraction | rock_a mean | "
                            "rock_a max |\n"));
  EXPECT_THAT(md, Not(HasSubstr("pta (seed 1)")));
  // The statistics attached to the summary are the ones shown.
  json with = s;
  with["statistics"] = SummaryStatistics(s);
  EXPECT_EQ(SummaryMarkdown(with), md);
}

TEST_F(SummaryTest, MarkdownOfSingleSeedsHasNoStatistics) {
  const json s = {{"runs", {RunJson("flat", "pta", 1), RunJson("flat", "roughness", 1)}}};
  const std::string md = SummaryMarkdown(s);
  EXPECT_THAT(md, Not(HasSubstr("Verdicts")));
  EXPECT_THAT(md, Not(HasSubstr("Statistics")));
  EXPECT_THAT(md,
              HasSubstr("# rover-bench summary\n\n## flat (seed 1)\n\n|  | pta | roughness |\n"));
}

}  // namespace
}  // namespace rover::bench
