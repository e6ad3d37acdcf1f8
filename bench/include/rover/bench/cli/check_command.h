// `rover-bench check BASELINE.json CURRENT.json`: compares two summary.json (docs/cli.md#check) and
// lists every regression of CURRENT against BASELINE.
#ifndef ROVER_BENCH_CLI_CHECK_COMMAND_H_
#define ROVER_BENCH_CLI_CHECK_COMMAND_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rover::bench {

struct CheckOptions {
  std::filesystem::path baseline;
  std::filesystem::path current;
  double time_tolerance = 0.10;  // fraction: time_s may grow by up to this share of baseline
  double auc_tolerance = 0.02;   // map_quality.auc may drop by up to this much (absolute)
};

struct CheckResult {
  std::vector<std::string> regressions;  // one line each: "scenario/method/seed: field ..."
  std::vector<std::string> notes;        // runs only in CURRENT
  int compared = 0;                      // runs present in both
};

// Runs are matched by (scenario, method, seed). A regression, for a matched run: the status
// rank is worse (RunStatusRank) or reached_goal went true -> false; collisions or
// wheel_strikes went up; time_s > baseline * (1 + time_tolerance); map_quality.auc <
// baseline - auc_tolerance, or became null / absent while the baseline had a number. A run of
// BASELINE missing from CURRENT is a regression too. Both summaries must be valid
// (ValidateSummary); tolerances must be finite and >= 0 (std::invalid_argument otherwise).
CheckResult CompareSummaries(const nlohmann::json& baseline, const nlohmann::json& current,
                             double time_tolerance, double auc_tolerance);

// Reads both files (InputError naming the file on a missing or bad one, exit 2), prints the
// regressions and notes, or one "OK" line, on stdout. Returns 1 if there is any regression,
// else 0.
int RunCheck(const CheckOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_CHECK_COMMAND_H_
