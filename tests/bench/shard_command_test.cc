// `rover-bench suite --shard I/N`, `--resume` and `rover-bench merge` end to end: shards run
// through GNU Parallel and merged equal the unsharded suite; the shard rule is a partition;
// --resume reruns only incomplete worlds; bad input is exit 2; the Slurm array script.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::ReadFileText;
using ::rover::testing::RunCommand;
using ::rover::testing::ShellQuoted;
using ::testing::HasSubstr;

const std::string kExe = ROVER_BENCH_EXE;
const std::string kFlat =
    (fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / "ci_flat_straight.yaml").string();
const std::string kSlurmScript =
    (fs::path(ROVER_SOURCE_DIR) / "bench" / "tools" / "slurm_suite.sh").string();

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadFileText(p)); }

// A suite of ci_flat_straight with these methods and seeds, `timeout` s per run.
fs::path WriteSuite(const fs::path& dir, const std::string& methods,
                    const std::string& seeds, double timeout) {
  const fs::path file = dir / "suite.yaml";
  std::ofstream f(file);
  f << "version: 1\nname: shard-test\nruns:\n"
    << "  - {scenario: " << kFlat << ", methods: [" << methods << "], seeds: [" << seeds
    << "],\n     set: {mission.timeout: " << timeout << "}}\n";
  return file;
}

// The summary without what depends on the binary's version or on wall time.
nlohmann::json WithoutWallTime(nlohmann::json j) {
  if (j.is_object()) {
    nlohmann::json kept = nlohmann::json::object();
    for (const auto& [key, value] : j.items()) {
      if (key == "version" || key == "perf" || key.find("wall") != std::string::npos) continue;
      kept[key] = WithoutWallTime(value);
    }
    return kept;
  }
  if (j.is_array()) {
    for (nlohmann::json& v : j) v = WithoutWallTime(v);
  }
  return j;
}

// The files under `dir`, relative to it.
std::set<std::string> FilesUnder(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files.insert(e.path().lexically_relative(dir).generic_string());
  }
  return files;
}

std::map<std::string, fs::file_time_type> MTimes(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> times;
  for (const std::string& f : FilesUnder(dir)) times[f] = fs::last_write_time(dir / f);
  return times;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

class ShardCommandTest : public ::rover::testing::TempDirTest {};

TEST_F(ShardCommandTest, TwoShardsThroughGnuParallelMergeIntoTheUnshardedOutput) {
  const auto have = RunCommand("command -v parallel", dir_);
  ASSERT_EQ(have.exit_code, 0) << "GNU parallel is missing: run ./setup.sh";
  const fs::path suite = WriteSuite(dir_, "roughness, blind", "7, 8, 9", 4);
  const std::string s = ShellQuoted(suite.string()), exe = ShellQuoted(kExe);

  auto r = RunCommand(exe + " suite " + s + " --jobs 2 --quiet --out " +
                          ShellQuoted((dir_ / "whole").string()),
                      dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand("parallel --will-cite -j2 " + exe + " suite " + s + " --quiet --no-report " +
                     "--out " + ShellQuoted((dir_ / "shard").string()) +
                     "{} --shard {}/2 ::: 1 2",
                 dir_);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "shard1" / "index.html")) << "--no-report";
  // World k goes to shard (k mod 2) + 1: seeds 7 and 9 to shard 1, seed 8 to shard 2.
  EXPECT_TRUE(fs::is_directory(dir_ / "shard1" / "ci_flat_straight-seed7"));
  EXPECT_TRUE(fs::is_directory(dir_ / "shard1" / "ci_flat_straight-seed9"));
  EXPECT_FALSE(fs::exists(dir_ / "shard1" / "ci_flat_straight-seed8"));
  EXPECT_TRUE(fs::is_directory(dir_ / "shard2" / "ci_flat_straight-seed8"));
  EXPECT_EQ(ReadJson(dir_ / "shard1" / "summary.json")["runs"].size(), 4u);
  EXPECT_EQ(ReadJson(dir_ / "shard2" / "summary.json")["runs"].size(), 2u);

  r = RunCommand(exe + " merge " + ShellQuoted((dir_ / "shard1").string()) + " " +
                     ShellQuoted((dir_ / "shard2").string()) + " --quiet --out " +
                     ShellQuoted((dir_ / "all").string()),
                 dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json whole = ReadJson(dir_ / "whole" / "summary.json");
  const nlohmann::json merged = ReadJson(dir_ / "all" / "summary.json");
  ASSERT_EQ(merged["runs"].size(), 6u);
  EXPECT_EQ(WithoutWallTime(merged), WithoutWallTime(whole));
  for (size_t k = 0; k < merged["runs"].size(); ++k) {
    EXPECT_EQ(merged["runs"][k]["suite_index"], k) << "runs in suite order";
  }
  EXPECT_EQ(FilesUnder(dir_ / "all"), FilesUnder(dir_ / "whole"));
  // Both wrote the report, a row per run (tests/bench/html_report_test.cc tests the page).
  for (const char* out : {"whole", "all"}) {
    const std::string page = ReadFileText(dir_ / out / "index.html");
    size_t rows = 0;
    for (size_t at = page.find("<tr id=\"run-"); at != std::string::npos;
         at = page.find("<tr id=\"run-", at + 1)) {
      ++rows;
    }
    EXPECT_EQ(rows, 6u) << out;
  }
  for (const char* f : {"ci_flat_straight-seed8/roughness/trajectory.csv",
                        "ci_flat_straight-seed9/blind/events.csv"}) {
    EXPECT_EQ(ReadFileText(dir_ / "all" / f), ReadFileText(dir_ / "whole" / f)) << f;
  }
  EXPECT_GE(fs::hard_link_count(dir_ / "all" / "ci_flat_straight-seed7" / "truth.png"), 2u)
      << "same file system: merged files are hard links to the shards'";
  // The merge is as good a summary as the suite's: check finds no regression between them.
  r = RunCommand(exe + " check " + ShellQuoted((dir_ / "whole" / "summary.json").string()) +
                     " " + ShellQuoted((dir_ / "all" / "summary.json").string()),
                 dir_);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
}

TEST_F(ShardCommandTest, EveryWorldIsInExactlyOneShard) {
  const fs::path suite = WriteSuite(dir_, "blind", "1, 2, 3, 4, 5", 2);
  auto list = [&](const std::string& extra) {
    const auto r = RunCommand(ShellQuoted(kExe) + " suite " + ShellQuoted(suite.string()) +
                                  " --list " + extra,
                              dir_);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return Lines(r.out);
  };
  const std::vector<std::string> all = list("");
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all[0], "ci_flat_straight-seed1");
  for (int n : {1, 2, 3, 5, 7}) {
    std::map<std::string, int> shard_of;
    for (int i = 1; i <= n; ++i) {
      const std::vector<std::string> mine =
          list("--shard " + std::to_string(i) + "/" + std::to_string(n));
      EXPECT_LE(mine.size(), (all.size() + n - 1) / n) << i << "/" << n << ": balanced";
      EXPECT_GE(mine.size(), all.size() / n) << i << "/" << n << ": balanced";
      for (const std::string& w : mine) {
        EXPECT_TRUE(shard_of.emplace(w, i).second) << w << " in two shards of " << n;
      }
    }
    ASSERT_EQ(shard_of.size(), all.size()) << "every world in a shard of " << n;
    for (size_t k = 0; k < all.size(); ++k) {
      EXPECT_EQ(shard_of[all[k]], static_cast<int>(k % n) + 1) << all[k] << " of " << n;
    }
  }
  EXPECT_TRUE(FilesUnder(dir_) == std::set<std::string>{"suite.yaml"}) << "--list writes nothing";
}

TEST_F(ShardCommandTest, BadShardIsExitTwoAndWritesNothing) {
  const fs::path suite = WriteSuite(dir_, "blind", "1", 2);
  for (const char* shard : {"0/2", "3/2", "1/0", "a/b", "1", "1/2/3", "-1/2", "/2", ""}) {
    const auto r = RunCommand(ShellQuoted(kExe) + " suite " + ShellQuoted(suite.string()) +
                                  " --shard " + ShellQuoted(shard) + " --out " +
                                  ShellQuoted((dir_ / "out").string()),
                              dir_);
    EXPECT_EQ(r.exit_code, 2) << shard;
    EXPECT_THAT(r.err, HasSubstr("--shard")) << shard;
    if (std::string(shard).size() > 0) {
      EXPECT_THAT(r.err, HasSubstr("expected I/N, whole numbers with 1 <= I <= N")) << shard;
    }
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(ShardCommandTest, ResumeRerunsOnlyTheIncompleteWorlds) {
  const fs::path suite = WriteSuite(dir_, "blind, oracle", "7, 8, 9", 3);
  const fs::path out = dir_ / "out";
  const std::string cmd = ShellQuoted(kExe) + " suite " + ShellQuoted(suite.string()) +
                          " --out " + ShellQuoted(out.string());
  auto r = RunCommand(cmd + " --jobs 2 --quiet", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json before = ReadJson(out / "summary.json");
  {
    std::ofstream(out / "ci_flat_straight-seed7" / "marker.txt") << "kept\n";
  }
  const auto seed7 = MTimes(out / "ci_flat_straight-seed7");
  const auto seed8 = MTimes(out / "ci_flat_straight-seed8");
  const auto seed9 = MTimes(out / "ci_flat_straight-seed9");

  // Nothing to do: every world is kept, only the summary is written again.
  r = RunCommand(cmd + " --resume", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("3 of 3 worlds, 3 complete already (--resume); running 0"));
  EXPECT_EQ(MTimes(out / "ci_flat_straight-seed8"), seed8);

  // One run.json gone, another cut short, and the staging folder of a killed command: the
  // two worlds run again, the third is kept, the staging folder goes.
  fs::create_directories(out / ".staging-999999-world2" / "ci_flat_straight-seed8");
  fs::remove(out / "ci_flat_straight-seed8" / "oracle" / "run.json");
  std::ofstream(out / "ci_flat_straight-seed9" / "blind" / "run.json") << "{\"scenario\": ";
  r = RunCommand(cmd + " --resume --list", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Lines(r.out),
            (std::vector<std::string>{"ci_flat_straight-seed8", "ci_flat_straight-seed9"}));
  r = RunCommand(cmd + " --resume", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("1 complete already (--resume); running 2 (4 runs)"));
  EXPECT_EQ(MTimes(out / "ci_flat_straight-seed7"), seed7) << "the kept world is untouched";
  EXPECT_EQ(ReadFileText(out / "ci_flat_straight-seed7" / "marker.txt"), "kept\n");
  for (const auto& [world, times] : {std::pair{"ci_flat_straight-seed8", seed8},
                                     std::pair{"ci_flat_straight-seed9", seed9}}) {
    const auto now = MTimes(out / world);
    EXPECT_EQ(now.size(), times.size()) << world;
    for (const auto& [file, time] : times) {
      ASSERT_TRUE(now.count(file)) << world << "/" << file;
      EXPECT_NE(now.at(file), time) << world << "/" << file << " was written again";
    }
  }
  EXPECT_EQ(WithoutWallTime(ReadJson(out / "summary.json")), WithoutWallTime(before));
  EXPECT_TRUE(ReadJson(out / "ci_flat_straight-seed8" / "oracle" / "run.json").is_object());
  EXPECT_TRUE(FilesUnder(out).count("summary.md"));
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().rfind(".staging", 0), std::string::npos)
        << e.path() << " left behind";
  }
}

TEST_F(ShardCommandTest, MergeRefusesOverlappingInputs) {
  const fs::path suite = WriteSuite(dir_, "blind", "7", 2);
  const std::string exe = ShellQuoted(kExe);
  auto r = RunCommand(exe + " suite " + ShellQuoted(suite.string()) + " --quiet --out " +
                          ShellQuoted((dir_ / "a").string()),
                      dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::copy(dir_ / "a", dir_ / "b", fs::copy_options::recursive);
  r = RunCommand(exe + " merge " + ShellQuoted((dir_ / "a").string()) + " " +
                     ShellQuoted((dir_ / "b").string()) + " --out " +
                     ShellQuoted((dir_ / "m").string()),
                 dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("run ci_flat_straight/blind/7 is in two places"));
  EXPECT_THAT(r.err, HasSubstr((dir_ / "a" / "ci_flat_straight-seed7/blind/run.json").string()));
  EXPECT_THAT(r.err, HasSubstr((dir_ / "b" / "ci_flat_straight-seed7/blind/run.json").string()));
  EXPECT_FALSE(fs::exists(dir_ / "m"));
  // An input without summary.json (an unfinished shard) is searched for run.json files.
  fs::remove(dir_ / "b" / "summary.json");
  r = RunCommand(exe + " merge " + ShellQuoted((dir_ / "a").string()) + " " +
                     ShellQuoted((dir_ / "b").string()) + " --out " +
                     ShellQuoted((dir_ / "m").string()),
                 dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("is in two places"));
  r = RunCommand(exe + " merge " + ShellQuoted((dir_ / "b").string()) + " --quiet --out " +
                     ShellQuoted((dir_ / "m").string()),
                 dir_);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir_ / "m" / "summary.json")["runs"].size(), 1u);
  r = RunCommand(exe + " merge " + ShellQuoted((dir_ / "a").string()) + " --out " +
                     ShellQuoted((dir_ / "a").string()),
                 dir_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("is also an input"));
}

TEST_F(ShardCommandTest, SlurmArrayScriptParsesAndRunsOneTask) {
  auto r = RunCommand("bash -n " + ShellQuoted(kSlurmScript), dir_);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(ReadFileText(kSlurmScript), HasSubstr("#SBATCH --array="));
  const fs::path suite = WriteSuite(dir_, "blind", "7, 8", 2);
  const std::string args = " bash " + ShellQuoted(kSlurmScript) + " " +
                           ShellQuoted(suite.string()) + " " +
                           ShellQuoted((dir_ / "out").string()) + " " + ShellQuoted(kExe);
  r = RunCommand("env -u SLURM_ARRAY_TASK_ID" + args, dir_);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("not a Slurm array task"));
  r = RunCommand("SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_COUNT=2" + args, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir_ / "out" / "shard2" / "summary.json");
  ASSERT_EQ(s["runs"].size(), 1u);
  EXPECT_EQ(s["runs"][0]["seed"], 8);
  EXPECT_EQ(s["runs"][0]["suite_index"], 1);
}

}  // namespace
}  // namespace rover::bench
