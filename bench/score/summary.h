// summary.json and summary.md: the runs of a `run` or a `suite` side by side (INTERFACE.md).
//
// summary.json = {"version": "<git describe of the writer>",
//                 "runs": [{"scenario", "method", "seed", "dir", "outcome": {...},
//                           "map_quality": {...} | null, "features": {...}, "perf": {...}},
//                          ...]}
// Each run is its run.json without `scenario_expanded` (the expanded scenario stays in the run
// directory), plus `dir`: the run's directory, relative to the summary's own directory when the
// caller gives one. Runs keep the order they were given in.
#ifndef ROVER_BENCH_SCORE_SUMMARY_H_
#define ROVER_BENCH_SCORE_SUMMARY_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rover::bench {

// Checks the parts of a summary that `check` and summary.md rely on; throws InputError naming
// `where` (a file name) and the key, e.g. "base.json: runs[2].outcome.time_s: expected a
// number, found \"fast\"". Required per run: scenario and method (strings), seed (an integer
// >= 0), outcome.status (one of RunStatusName), outcome.reached_goal (bool), outcome.time_s
// (number), outcome.collisions and outcome.wheel_strikes (integers >= 0); map_quality, when
// present and not null, an object whose auc is a number or null. No two runs may share
// (scenario, method, seed). Other keys are free.
void ValidateSummary(const nlohmann::json& summary, const std::string& where);

// A run.json (already parsed) as a summary entry: scenario_expanded dropped, `dir` added.
nlohmann::json SummaryEntry(const nlohmann::json& run, const std::string& dir);

// Reads each run.json and makes the summary of them. `dir` of each run is its run.json's
// parent directory, relative to `relative_to` when that is not empty. Throws InputError naming
// the run.json that is missing, not JSON or not a valid run (see ValidateSummary).
nlohmann::json SummaryFromRunFiles(const std::vector<std::filesystem::path>& run_files,
                                   const std::filesystem::path& relative_to = {});

// Reads and validates a summary.json. Throws InputError naming the file.
nlohmann::json ReadSummary(const std::filesystem::path& path);
// Writes it indented, one key per line (stable: keys sorted).
void WriteSummary(const std::filesystem::path& path, const nlohmann::json& summary);

// summary.md: per scenario (in order of first appearance) a table with one column per run
// (method, plus the seed when a scenario has several seeds) and one row per outcome and map
// quality field; then, when runs carry `features`, a table of each feature's mean / max score
// per method beside the truth's hazard fraction.
std::string SummaryMarkdown(const nlohmann::json& summary);
void WriteSummaryMarkdown(const std::filesystem::path& path, const nlohmann::json& summary);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_SUMMARY_H_
