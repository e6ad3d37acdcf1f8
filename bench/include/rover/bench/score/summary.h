// summary.json and summary.md: the runs of a `run` or a `suite` side by side
// (docs/outputs.md#summaryjson).
//
// summary.json = {"version": "<git describe of the writer>",
//                 "runs": [{"scenario", "method", "seed", "dir", "outcome": {...},
//                           "map_quality": {...} | null, "features": {...}, "perf": {...}},
//                          ...],
//                 "statistics": {...}}
// Each run is its run.json without `scenario_expanded` (the expanded scenario stays in the run
// directory), plus `dir`: the run's directory, relative to the summary's own directory when the
// caller gives one. Runs keep the order they were given in. `statistics` is
// SummaryStatistics(summary) (rover/bench/score/statistics.h): intervals per method and paired
// comparisons over the seeds; optional when a summary is read (older summaries have none).
#ifndef ROVER_BENCH_SCORE_SUMMARY_H_
#define ROVER_BENCH_SCORE_SUMMARY_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace rover::bench {

// Checks the parts of a summary that `check` and summary.md rely on; throws InputError naming
// `where` (a file name) and the key, e.g. "base.json: runs[2].outcome.time_s: expected a
// number, found \"fast\"". Required per run: scenario and method (strings), seed (an integer
// >= 0), outcome.status (one of RunStatusName), outcome.reached_goal (bool), outcome.time_s
// (number), outcome.collisions and outcome.wheel_strikes (integers >= 0); map_quality, when
// present and not null, an object whose auc is a number or null. No two runs may share
// (scenario, method, seed). statistics, when present, an object (its content is not checked).
// Other keys are free.
void ValidateSummary(const nlohmann::json& summary, const std::string& where);

// Reads one run.json and checks it as a run of a summary (the rules of ValidateSummary).
// Throws InputError naming the file: missing, not JSON, or not a valid run.
nlohmann::json ReadRunFile(const std::filesystem::path& file);

// A run.json (already parsed) as a summary entry: scenario_expanded dropped, `dir` added.
nlohmann::json SummaryEntry(const nlohmann::json& run, const std::string& dir);

// Reads each run.json and makes the summary of them, with its `statistics` computed from the
// runs. `dir` of each run is its run.json's parent directory, relative to `relative_to` when
// that is not empty. Throws InputError naming
// the run.json that is missing, not JSON or not a valid run (see ValidateSummary).
nlohmann::json SummaryFromRunFiles(const std::vector<std::filesystem::path>& run_files,
                                   const std::filesystem::path& relative_to = {});

// Reads and validates a summary.json. Throws InputError naming the file: missing, not JSON
// (a syntax error, a number beyond double's range such as 1e999, arrays or objects nested more
// than 64 deep) or not a valid summary.
nlohmann::json ReadSummary(const std::filesystem::path& path);
// The same for a summary's text; `where` names it in messages.
nlohmann::json ParseSummary(std::string_view text, const std::string& where);
// Writes it indented, one key per line (stable: keys sorted).
void WriteSummary(const std::filesystem::path& path, const nlohmann::json& summary);

// summary.md. When some (scenario, method) has 2 or more seeds it begins with the statistics
// (the summary's `statistics` when it is an object, else SummaryStatistics(summary)):
// - "## Verdicts": per scenario and pooled ("all scenarios"), per method pair, one line per
//   directed metric with a verdict, e.g. "- rocks, roughness vs pta: wheel_strikes: roughness
//   better (mean paired difference -3.5 [-4, -3], Wilcoxon p = 0.031, P(roughness better) =
//   1.00, 6 seeds)", then one line "- rocks, roughness vs pta: no difference shown: time_s,
//   ..." listing the other directed metrics;
// - "## Statistics per method": per scenario (and "all scenarios") a table with one row per
//   method: seeds, goal rate "k/n (Wilson lo-hi)", and "mean [lo, hi]" per metric;
// - "## Paired differences (A - B)": per scenario a table with one row per method pair and
//   metric: n, mean and median difference with intervals, Wilcoxon p (and McNemar's for
//   reached_goal), P(A better), seeds needed, verdict.
// Then per scenario (in order of first appearance) its runs: with up to kMaxSeedColumns (4)
// seeds a table with one column per run (method, plus the seed when a scenario has several
// seeds) and one row per outcome and map quality field, then, when runs carry `features`, a
// table of each feature's mean / max score per method beside the truth's hazard fraction; with
// more seeds the same transposed, one row per run (scenario, method, seed, status, time,
// collisions, wheel strikes, hazard cells, vibration, BARN, AUC, Spearman; runs by method then
// seed), and the features table one row per run.
std::string SummaryMarkdown(const nlohmann::json& summary);
void WriteSummaryMarkdown(const std::filesystem::path& path, const nlohmann::json& summary);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_SUMMARY_H_
