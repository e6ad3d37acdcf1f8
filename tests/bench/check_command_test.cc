// End-to-end tests of `rover-bench check BASELINE.json CURRENT.json` (docs/cli.md#check): the real
// binary compares summaries written here, each changed in one field, and its exit code and
// report lines are checked against the regression rules of bench/cli/check_command.h.

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rover/bench/cli/check_command.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

using RunResult = ::rover::testing::CommandResult;
using ::rover::testing::ReadFileText;

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// One run of a summary as `run` writes it.
json RunEntry(const std::string& scenario, const std::string& method, int seed) {
  return {{"scenario", scenario},
          {"method", method},
          {"seed", seed},
          {"dir", method},
          {"version", "test"},
          {"outcome",
           {{"status", "goal"}, {"reached_goal", true}, {"time_s", 40.0}, {"distance_m", 70.5},
            {"mean_speed", 1.76}, {"collisions", 0}, {"wheel_strikes", 1},
            {"hazard_cells_entered", 0}, {"max_roll", 8.1}, {"max_pitch", 11.3},
            {"vibration_rms", 0.9}, {"score", 0.5}}},
          {"map_quality",
           {{"auc", 0.90}, {"precision", 0.8}, {"recall", 0.9}, {"f1", 0.85}, {"spearman", 0.7},
            {"known_fraction", 0.4}}},
          {"perf", {{"wall_time_s", 9.8}}}};
}

json Baseline() {
  json runs = json::array({RunEntry("marscape", "roughness", 7), RunEntry("marscape", "pta", 7),
                           RunEntry("flat", "roughness", 1)});
  runs[1]["map_quality"]["auc"] = 0.85;
  return {{"version", "test"}, {"runs", runs}};
}

class CheckCommandTest : public rover::testing::TempDirTest {
 protected:
  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  RunResult Bench(const std::vector<std::string>& args) {
    return rover::testing::RunTool(ROVER_BENCH_EXE, args, dir_);
  }

  // `check` of Baseline() against a copy changed by `edit`, with extra flags.
  RunResult Check(const std::function<void(json&)>& edit,
                  const std::vector<std::string>& flags = {}) {
    json current = Baseline();
    edit(current);
    std::vector<std::string> args = {"check", Write("base.json", Baseline().dump(2)).string(),
                                     Write("current.json", current.dump(2)).string()};
    args.insert(args.end(), flags.begin(), flags.end());
    return Bench(args);
  }

  // Expects exit 1 with exactly `lines` as the REGRESSION lines, in order.
  void ExpectRegressions(const RunResult& r, const std::vector<std::string>& lines) {
    EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
    std::vector<std::string> found;
    for (const std::string& line : Lines(r.out)) {
      if (line.rfind("REGRESSION ", 0) == 0) found.push_back(line.substr(11));
    }
    EXPECT_EQ(found, lines) << r.out;
    EXPECT_EQ(r.err, "");
  }

  void ExpectPass(const RunResult& r) {
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_THAT(r.out, Not(HasSubstr("REGRESSION")));
    EXPECT_EQ(r.err, "");
  }

};

TEST_F(CheckCommandTest, IdenticalSummariesPassWithOneOkLine) {
  const RunResult r = Check([](json&) {});
  ExpectPass(r);
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u) << r.out;
  EXPECT_THAT(lines[0], HasSubstr("OK"));
  EXPECT_THAT(lines[0], HasSubstr("3 run(s)"));
}

TEST_F(CheckCommandTest, RunOrderAndPerfDoNotMatter) {
  ExpectPass(Check([](json& s) {
    std::swap(s["runs"][0], s["runs"][2]);
    s["runs"][1]["perf"]["wall_time_s"] = 99.0;
    s["version"] = "other";
  }));
}

TEST_F(CheckCommandTest, WorseStatusIsARegression) {
  ExpectRegressions(Check([](json& s) { s["runs"][2]["outcome"]["status"] = "stuck"; }),
                    {"flat/roughness/1: status goal -> stuck"});
}

TEST_F(CheckCommandTest, StatusRanksGoalBestDivergedWorst) {
  // In process (the ranking itself; the binary's reporting is tested above): baseline tipover,
  // timeout and stuck are better, diverged worse; stuck -> timeout is better too.
  const auto compare = [](const char* base, const char* cur) {
    json b = Baseline(), c = Baseline();
    b["runs"][0]["outcome"]["status"] = base;
    c["runs"][0]["outcome"]["status"] = cur;
    b["runs"][0]["outcome"]["reached_goal"] = c["runs"][0]["outcome"]["reached_goal"] = false;
    return CompareSummaries(b, c, 0.1, 0.02).regressions;
  };
  EXPECT_THAT(compare("tipover", "timeout"), ::testing::IsEmpty());
  EXPECT_THAT(compare("tipover", "stuck"), ::testing::IsEmpty());
  EXPECT_THAT(compare("stuck", "timeout"), ::testing::IsEmpty());
  EXPECT_THAT(compare("timeout", "stuck"),
              ::testing::ElementsAre("marscape/roughness/7: status timeout -> stuck"));
  EXPECT_THAT(compare("tipover", "diverged"),
              ::testing::ElementsAre("marscape/roughness/7: status tipover -> diverged"));
  ExpectRegressions(Check([](json& s) { s["runs"][0]["outcome"]["status"] = "diverged"; }),
                    {"marscape/roughness/7: status goal -> diverged"});
}

TEST_F(CheckCommandTest, ReachedGoalLostIsARegression) {
  ExpectRegressions(Check([](json& s) { s["runs"][0]["outcome"]["reached_goal"] = false; }),
                    {"marscape/roughness/7: reached_goal true -> false"});
}

TEST_F(CheckCommandTest, MoreCollisionsIsARegressionFewerIsNot) {
  ExpectRegressions(Check([](json& s) { s["runs"][1]["outcome"]["collisions"] = 2; }),
                    {"marscape/pta/7: collisions 0 -> 2"});
  json b = Baseline();
  b["runs"][1]["outcome"]["collisions"] = 3;
  json c = b;
  c["runs"][1]["outcome"]["collisions"] = 1;
  ExpectPass(Bench({"check", Write("b.json", b.dump()).string(),
                    Write("c.json", c.dump()).string()}));
}

TEST_F(CheckCommandTest, MoreWheelStrikesIsARegression) {
  ExpectRegressions(Check([](json& s) { s["runs"][0]["outcome"]["wheel_strikes"] = 4; }),
                    {"marscape/roughness/7: wheel_strikes 1 -> 4"});
  ExpectPass(Check([](json& s) { s["runs"][0]["outcome"]["wheel_strikes"] = 0; }));
}

TEST_F(CheckCommandTest, TimeToleranceIsRelativeAndItsBoundaryPasses) {
  // 40 s baseline, default 10 %: 44 s passes, 44.01 s does not.
  ExpectPass(Check([](json& s) { s["runs"][0]["outcome"]["time_s"] = 44.0; }));
  const RunResult over = Check([](json& s) { s["runs"][0]["outcome"]["time_s"] = 44.01; });
  ASSERT_EQ(over.exit_code, 1) << over.out;
  EXPECT_THAT(over.out, HasSubstr("REGRESSION marscape/roughness/7: time_s 40 -> 44.01"));
  EXPECT_EQ(Lines(over.out).size(), 2u) << over.out;  // the regression and the count
  // --time-tolerance 0.25: 50 s passes, 50.1 s does not.
  ExpectPass(Check([](json& s) { s["runs"][0]["outcome"]["time_s"] = 50.0; },
                   {"--time-tolerance", "0.25"}));
  EXPECT_EQ(Check([](json& s) { s["runs"][0]["outcome"]["time_s"] = 50.1; },
                  {"--time-tolerance", "0.25"}).exit_code, 1);
  // Faster is never a regression.
  ExpectPass(Check([](json& s) { s["runs"][0]["outcome"]["time_s"] = 20.0; },
                   {"--time-tolerance", "0"}));
}

TEST_F(CheckCommandTest, TimeOnlyComparesRunsThatBothReachedTheGoal) {
  // A baseline run stuck after 20 s that now reaches the goal in 40 s got better, not slower.
  json stuck = Baseline();
  stuck["runs"][0]["outcome"]["status"] = "stuck";
  stuck["runs"][0]["outcome"]["reached_goal"] = false;
  stuck["runs"][0]["outcome"]["time_s"] = 20.0;
  ExpectPass(Bench({"check", Write("stuck.json", stuck.dump(2)).string(),
                    Write("goal.json", Baseline().dump(2)).string()}));
  // The other way round it is the status that regressed, and time is not compared.
  ExpectRegressions(Bench({"check", Write("goal.json", Baseline().dump(2)).string(),
                           Write("stuck.json", stuck.dump(2)).string()}),
                    {"marscape/roughness/7: status goal -> stuck",
                     "marscape/roughness/7: reached_goal true -> false"});
}

TEST_F(CheckCommandTest, AucToleranceIsAbsoluteAndItsBoundaryPasses) {
  // marscape/pta/7 has AUC 0.85; default tolerance 0.02: 0.83 passes, 0.829 does not.
  ExpectPass(Check([](json& s) { s["runs"][1]["map_quality"]["auc"] = 0.83; }));
  const RunResult r = Check([](json& s) { s["runs"][1]["map_quality"]["auc"] = 0.829; });
  ASSERT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.out, HasSubstr("REGRESSION marscape/pta/7: map_quality.auc 0.85 -> 0.829"));
  ExpectPass(Check([](json& s) { s["runs"][1]["map_quality"]["auc"] = 0.75; },
                   {"--auc-tolerance", "0.1"}));
  EXPECT_EQ(Check([](json& s) { s["runs"][1]["map_quality"]["auc"] = 0.74; },
                  {"--auc-tolerance", "0.1"}).exit_code, 1);
  ExpectPass(Check([](json& s) { s["runs"][1]["map_quality"]["auc"] = 0.99; },
                   {"--auc-tolerance", "0"}));
}

TEST_F(CheckCommandTest, AucLostIsARegressionAucNeverKnownIsNot) {
  ExpectRegressions(Check([](json& s) { s["runs"][0]["map_quality"]["auc"] = nullptr; }),
                    {"marscape/roughness/7: map_quality.auc 0.9 -> null"});
  ExpectRegressions(Check([](json& s) { s["runs"][0]["map_quality"] = nullptr; }),
                    {"marscape/roughness/7: map_quality.auc 0.9 -> null"});
  // A blind run has no map in either summary.
  json b = Baseline();
  b["runs"][2]["map_quality"] = nullptr;
  json c = b;
  c["runs"][2].erase("map_quality");
  ExpectPass(Bench({"check", Write("b.json", b.dump()).string(),
                    Write("c.json", c.dump()).string()}));
}

TEST_F(CheckCommandTest, MissingRunIsARegressionNewRunIsANote) {
  ExpectRegressions(Check([](json& s) { s["runs"].erase(1); }),
                    {"marscape/pta/7: run missing from current"});
  const RunResult r = Check([](json& s) {
    s["runs"].push_back(RunEntry("marscape", "oracle", 7));
    s["runs"].push_back(RunEntry("marscape", "roughness", 8));  // another seed is another run
  });
  ExpectPass(r);
  EXPECT_THAT(r.out, HasSubstr("note: marscape/oracle/7: new run (not in baseline)"));
  EXPECT_THAT(r.out, HasSubstr("note: marscape/roughness/8: new run (not in baseline)"));
}

TEST_F(CheckCommandTest, EveryRegressionGetsItsOwnLine) {
  const RunResult r = Check([](json& s) {
    s["runs"][0]["outcome"]["collisions"] = 1;
    s["runs"][0]["outcome"]["time_s"] = 60.0;
    s["runs"][2]["outcome"]["status"] = "timeout";
    s["runs"][2]["outcome"]["reached_goal"] = false;
  });
  ASSERT_EQ(r.exit_code, 1);
  std::vector<std::string> found;
  for (const std::string& line : Lines(r.out)) {
    if (line.rfind("REGRESSION ", 0) == 0) found.push_back(line);
  }
  ASSERT_EQ(found.size(), 4u) << r.out;
  EXPECT_THAT(found[0], HasSubstr("marscape/roughness/7: collisions 0 -> 1"));
  EXPECT_THAT(found[1], HasSubstr("marscape/roughness/7: time_s 40 -> 60"));
  EXPECT_THAT(found[2], HasSubstr("flat/roughness/1: status goal -> timeout"));
  EXPECT_THAT(found[3], HasSubstr("flat/roughness/1: reached_goal true -> false"));
  EXPECT_THAT(r.out, HasSubstr("4 regression(s)"));
}

TEST_F(CheckCommandTest, MissingFileIsExit2NamingIt) {
  const fs::path base = Write("base.json", Baseline().dump());
  const fs::path missing = dir_ / "no_such_summary.json";
  for (const auto& args : {std::vector<std::string>{"check", base.string(), missing.string()},
                           std::vector<std::string>{"check", missing.string(), base.string()}}) {
    const RunResult r = Bench(args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr(missing.string()));
    EXPECT_EQ(r.out, "");
  }
}

TEST_F(CheckCommandTest, BadJsonIsExit2NamingTheFile) {
  const fs::path base = Write("base.json", Baseline().dump());
  const fs::path bad = Write("broken.json", "{\"runs\": [ {\"scenario\": ");
  const RunResult r = Bench({"check", base.string(), bad.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(bad.string()));
  EXPECT_THAT(r.err, HasSubstr("expected valid JSON"));
}

// 1e999 (exit 3 without the file's name before) and nesting 100,000 deep (a segfault before):
// exit 2, one message naming the file.
TEST_F(CheckCommandTest, HugeNumberAndDeepNestingAreExit2NamingTheFile) {
  const fs::path base = Write("base.json", Baseline().dump());
  const fs::path huge = Write("huge.json", "{\"runs\": [], \"time\": 1e999}");
  const fs::path deep =
      Write("deep.json", std::string(100000, '[') + std::string(100000, ']'));
  for (const fs::path& bad : {huge, deep}) {
    const RunResult r = Bench({"check", base.string(), bad.string()});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("rover-bench: " + bad.string() + ": "));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST_F(CheckCommandTest, InvalidSummaryIsExit2NamingTheFileAndKey) {
  const fs::path base = Write("base.json", Baseline().dump());
  struct Case {
    std::function<void(json&)> edit;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {[](json& s) { s["runs"][1]["outcome"].erase("time_s"); }, "runs[1].outcome.time_s"},
      {[](json& s) { s["runs"][0]["outcome"]["status"] = "crashed"; },
       "runs[0].outcome.status: expected one of goal, timeout"},
      {[](json& s) { s["runs"][2]["outcome"]["collisions"] = -1; }, "runs[2].outcome.collisions"},
      {[](json& s) { s["runs"][0]["seed"] = "seven"; }, "runs[0].seed"},
      {[](json& s) { s["runs"][1]["map_quality"]["auc"] = "high"; }, "runs[1].map_quality.auc"},
      {[](json& s) { s.erase("runs"); }, "runs: expected an array"},
      {[](json& s) { s["runs"][2] = s["runs"][0]; }, "runs[2]: a second run marscape/roughness/7"},
  };
  for (const Case& c : cases) {
    json current = Baseline();
    c.edit(current);
    const fs::path cur = Write("current.json", current.dump());
    const RunResult r = Bench({"check", base.string(), cur.string()});
    EXPECT_EQ(r.exit_code, 2) << c.needle;
    EXPECT_THAT(r.err, HasSubstr(cur.string() + ": " + c.needle));
  }
}

TEST_F(CheckCommandTest, BadToleranceIsExit2) {
  const RunResult r = Check([](json&) {}, {"--time-tolerance", "-0.1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--time-tolerance"));
  EXPECT_EQ(Check([](json&) {}, {"--auc-tolerance", "nan"}).exit_code, 2);
}

}  // namespace
}  // namespace rover::bench
