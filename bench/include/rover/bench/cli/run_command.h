// `rover-bench run` and `rover-bench suite` (docs/cli.md#run): the closed loop per method (and per
// scenario and seed for a suite), with run.json, trajectory.csv, pictures and summaries.
#ifndef ROVER_BENCH_CLI_RUN_COMMAND_H_
#define ROVER_BENCH_CLI_RUN_COMMAND_H_

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rover::bench {

struct RunOptions {
  std::filesystem::path scenario;
  std::string methods = "roughness,pta";
  std::vector<std::pair<std::string, std::string>> sets;
  std::optional<uint64_t> seed;
  std::filesystem::path out;
  std::string command_line;
  int jobs = 1;        // methods run at once
  bool quiet = false;  // no progress and no final table
  bool video = false;      // <method>/run.mp4 (rover/bench/run/run_video.h)
  bool no_report = false;  // no index.html
};

// Writes the world's directory, summary.json, summary.md and (unless no_report) index.html,
// all or nothing.
int RunRun(const RunOptions& options);

// The part of a suite one machine runs: shard `index` of `count` (1 <= index <= count).
struct Shard {
  int index = 1;
  int count = 1;
};

// "I/N" as a Shard. Throws InputError naming --shard and what was expected.
Shard ParseShard(const std::string& text);

// The shard world k (0-based, in suite order; a world is one (scenario, seed) entry with all
// its methods) belongs to: (k mod N) + 1. The same on every machine, and balanced: the shards'
// sizes differ by at most one world.
inline int ShardOfWorld(size_t world, int count) {
  return static_cast<int>(world % static_cast<size_t>(count)) + 1;
}

struct SuiteOptions {
  std::filesystem::path suite;
  std::filesystem::path out;
  std::string command_line;
  int jobs = 1;  // runs at once
  bool quiet = false;
  std::optional<std::string> shard;  // "I/N"; none: the whole suite
  bool resume = false;               // keep the worlds of `out` that are complete
  bool list = false;                 // print the world directories that would run, run nothing
  bool no_report = false;            // no index.html
};

// Runs the worlds of the suite (of its shard), writing each world's directory as soon as its
// runs are done (staged, run.json moved last), then summary.json, summary.md and (unless
// no_report) index.html (rover/bench/report/html_report.h) over every world of the shard.
int RunSuite(const SuiteOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_RUN_COMMAND_H_
