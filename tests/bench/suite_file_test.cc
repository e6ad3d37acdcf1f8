// The suite file reader (rover/bench/common/suite_file.h) on its own, and `rover-bench suite`
// and `--seed` refusing bad input with exit 2 (issue 11): aliases that cycle or multiply, a
// key given twice, a negative seed.
#include "rover/bench/common/suite_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rover/bench/common/input_error.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseSuite(yaml, "s.yaml", "suites");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << yaml;
  return "";
}

TEST(SuiteFileTest, ReadsEntriesWithTheirMethodsSeedsAndSets) {
  const std::vector<SuiteEntry> entries = ParseSuite(
      "version: 1\nname: n\nruns:\n  - {scenario: a.yaml}\n"
      "  - {scenario: ../b.yaml, methods: [pta, blind], seeds: [3, 4], set: {map.K: 2}}\n",
      "s.yaml", "suites");
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].scenario, fs::path("suites/a.yaml"));
  EXPECT_EQ(entries[0].methods, "roughness,pta");
  EXPECT_EQ(entries[0].seeds, (std::vector<std::optional<uint64_t>>{std::nullopt}));
  EXPECT_EQ(entries[1].methods, "pta,blind");
  EXPECT_EQ(entries[1].seeds, (std::vector<std::optional<uint64_t>>{3, 4}));
  ASSERT_EQ(entries[1].sets.size(), 1u);
  EXPECT_EQ(entries[1].sets[0].first, "map.K");
  EXPECT_EQ(entries[1].sets[0].second, "2");
  EXPECT_EQ(entries[1].place, "s.yaml:5:5: runs.1");
}

// An anchor that holds its own alias recursed without end (a segfault); aliases of aliases
// made a 419-byte file take 3.9 GB before bad_alloc, under any key.
TEST(SuiteFileTest, AliasCyclesAndAliasBombsAreErrorsNamingThePlace) {
  EXPECT_THAT(ErrorOf("version: 1\nruns:\n  - &e {scenario: a.yaml, set: {x: *e}}\n"),
              AllOf(HasSubstr("s.yaml:3:"), HasSubstr("nested at most 64 deep")));
  std::string bomb = "version: 1\nruns: [{scenario: a.yaml}]\nname: &a [x, x, x, x, x, x, x, x]\n";
  for (char level = 'b'; level <= 'i'; ++level) {
    bomb += std::string("description") + level + ": &" + level + " [";
    for (int k = 0; k < 9; ++k) bomb += std::string(k ? ", *" : "*") + static_cast<char>(level - 1);
    bomb += "]\n";
  }
  EXPECT_THAT(ErrorOf(bomb), AllOf(HasSubstr("s.yaml:"), HasSubstr("values with aliases expanded")));
  // Aliases within the limits are read as their anchors.
  const std::vector<SuiteEntry> entries = ParseSuite(
      "version: 1\nruns:\n  - {scenario: a.yaml, seeds: &s [1, 2]}\n  - {scenario: b.yaml, "
      "seeds: *s}\n",
      "s.yaml", "");
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[1].seeds, entries[0].seeds);
}

// yaml-cpp keeps both of two equal keys and reads the first: the second `runs` was ignored.
TEST(SuiteFileTest, AKeyGivenTwiceIsAnError) {
  EXPECT_EQ(ErrorOf("version: 1\nruns: [{scenario: a.yaml}]\nruns: [{scenario: b.yaml}]\n"),
            "s.yaml:3:1: runs: expected each key once in a mapping, found a second runs");
  EXPECT_THAT(ErrorOf("runs:\n  - {scenario: a.yaml, seeds: [1], seeds: [2]}\n"),
              HasSubstr("s.yaml:2:36: runs.0.seeds: expected each key once"));
  EXPECT_THAT(ErrorOf("runs: [{scenario: a.yaml, set: {map.K: 2, map.K: 3}}]\n"),
              HasSubstr("runs.0.set.map.K: expected each key once"));
}

TEST(SuiteFileTest, BadSeedsAndShapesNameTheKey) {
  EXPECT_THAT(ErrorOf("runs: [{scenario: a.yaml, seeds: [-1]}]\n"),
              HasSubstr("runs.0.seeds: expected an integer >= 0"));
  EXPECT_THAT(ErrorOf("runs: []\n"), HasSubstr("runs: expected a non-empty list"));
  EXPECT_THAT(ErrorOf("[1, 2]\n"), HasSubstr("s.yaml:1:1: suite: expected a mapping"));
  EXPECT_THAT(ErrorOf("runs: [{scenario: [a]}]\n"), HasSubstr("runs.0.scenario"));
  EXPECT_THAT(ErrorOf("runs: [{scenario: a.yaml\n"), HasSubstr("s.yaml:"));
  EXPECT_THAT(ErrorOf("!a ,\n"), HasSubstr("suite: expected a mapping"));  // a hang in LoadAll
  EXPECT_EQ(ErrorOf("name: \"\xff\"\nruns: [{scenario: a.yaml}]\n"),
            "s.yaml:1:8: expected text in UTF-8, found a byte that is not");
}

class SuiteCommandInputTest : public rover::testing::TempDirTest {
 protected:
  rover::testing::CommandResult Run(const std::vector<std::string>& args) {
    return rover::testing::RunTool(ROVER_BENCH_EXE, args, dir_);
  }
  // Exit 2, one message on stderr holding every needle, nothing on stdout.
  void ExpectBadInput(const std::vector<std::string>& args,
                      const std::vector<std::string>& needles) {
    const rover::testing::CommandResult r = Run(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    const std::string first = r.err.substr(0, r.err.find('\n'));
    for (const std::string& n : needles) EXPECT_THAT(first, HasSubstr(n));
    EXPECT_EQ(r.err.rfind("rover-bench: "), 0u) << r.err;
    EXPECT_EQ(r.out, "");
  }
};

TEST_F(SuiteCommandInputTest, SuiteWithACycleOrADuplicateKeyIsExit2) {
  const fs::path scenario = fs::path(ROVER_SOURCE_DIR) / "scenarios" / "flat.yaml";
  const fs::path cycle = dir_ / "cycle.yaml", twice = dir_ / "twice.yaml";
  std::ofstream(cycle) << "version: 1\nruns:\n  - &e {scenario: " << scenario.string()
                       << ", set: {x: *e}}\n";
  std::ofstream(twice) << "version: 1\nruns: [{scenario: " << scenario.string()
                       << "}]\nruns: [{scenario: " << scenario.string() << "}]\n";
  ExpectBadInput({"suite", cycle.string(), "--list"}, {cycle.string() + ":3:", "64 deep"});
  ExpectBadInput({"suite", twice.string(), "--list"}, {twice.string() + ":3:1: runs"});
}

// CLI11 read "-1" as 2^64 - 1.
TEST_F(SuiteCommandInputTest, NegativeSeedIsExit2) {
  const fs::path scenario = fs::path(ROVER_SOURCE_DIR) / "scenarios" / "flat.yaml";
  for (const char* seed : {"-1", "-0", "1.5", "x"}) {
    ExpectBadInput({"scene", scenario.string(), "--seed", seed, "--out", (dir_ / "o").string()},
                   {"--seed", seed});
    EXPECT_FALSE(fs::exists(dir_ / "o")) << seed;
  }
}

}  // namespace
}  // namespace rover::bench
