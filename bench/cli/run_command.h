// `rover-bench run` and `rover-bench suite` (INTERFACE.md): the closed loop per method (and per
// scenario and seed for a suite), with run.json, trajectory.csv, pictures and summaries.
#ifndef ROVER_BENCH_CLI_RUN_COMMAND_H_
#define ROVER_BENCH_CLI_RUN_COMMAND_H_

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
};

int RunRun(const RunOptions& options);

struct SuiteOptions {
  std::filesystem::path suite;
  std::filesystem::path out;
  std::string command_line;
  int jobs = 1;  // runs at once
  bool quiet = false;
};

int RunSuite(const SuiteOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_RUN_COMMAND_H_
