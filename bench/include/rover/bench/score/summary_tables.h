// The statistics tables of a summary as data: summary.md (rover/bench/score/summary.h) writes
// them as Markdown and the HTML report (rover/bench/report/html_report.h) as sortable HTML
// tables, so both show the same cells.
#ifndef ROVER_BENCH_SCORE_SUMMARY_TABLES_H_
#define ROVER_BENCH_SCORE_SUMMARY_TABLES_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace rover::bench {

// A value of a summary as table text: "n/a" for missing or null, strings as they are, booleans
// "yes" / "no", integers as they are, other numbers to 4 significant digits.
std::string CellText(const nlohmann::json* v);

// A table cell: its text and, when it stands for a number, that number (the point of "mean
// [lo, hi]", the rate of "k/n (lo-hi)"), by which the report sorts a column.
struct TableCell {
  std::string text;
  std::optional<double> value;
  bool method = false;  // the text is a method's name (the report shows the method's colour)
};
// CellText(v), with v's value when it is a number.
TableCell NumberCell(const nlohmann::json* v);

// One table per scenario, in order of appearance in the statistics, the pooled one last.
struct SummaryTable {
  std::string scenario;  // the scenario's label: its name, or "all scenarios" for the pooled one
  std::vector<std::string> heads;
  std::vector<std::vector<TableCell>> rows;
};

// One line of the verdicts: for a method pair in a scenario either a directed metric with a
// verdict "<method> better" and the numbers behind it, or (verdict "no difference shown") the
// pair's directed metrics that have none. Lines of a pair: its verdicts in metric order, then
// its "no difference shown" line.
struct VerdictLine {
  std::string scenario;              // label, as SummaryTable::scenario
  std::string a, b;                  // the pair: differences are a - b
  std::vector<std::string> metrics;  // one; or, for "no difference shown", all of them
  std::string verdict;
  TableCell mean_diff;  // "d [lo, hi]": the mean paired difference and its interval
  std::string test;     // "Wilcoxon" or "McNemar" (reached_goal): the test of `p`
  TableCell p;          // the paired test's p
  TableCell p_better;   // P(a better than b)
  TableCell seeds;      // the pairs compared
};

// The explanations printed above the tables.
extern const char kVerdictsExplained[];
extern const char kPerMethodExplained[];
extern const char kPairedExplained[];

// The statistics the tables show for `summary`: its `statistics` when that is an object, else
// SummaryStatistics(summary); null when no (scenario, method) has 2 or more seeds (then there
// are no tables).
nlohmann::json TableStatistics(const nlohmann::json& summary);

// From a summary's `statistics` (rover/bench/score/statistics.h); entries without a scenario
// are passed over, missing values are "n/a". Empty when there is nothing to show.
std::vector<VerdictLine> VerdictLines(const nlohmann::json& stats);
// Per scenario: one row per method: method, seeds, goal rate "k/n (Wilson lo-hi)", and "mean
// [lo, hi]" of each metric some method of the scenario has.
std::vector<SummaryTable> PerMethodTables(const nlohmann::json& stats);
// Per scenario: one row per method pair and metric: "A vs B", metric, n, mean and median
// difference with intervals, Wilcoxon p (and McNemar's for reached_goal), P(A better), seeds
// needed, verdict ("-" for a metric without direction).
std::vector<SummaryTable> PairedTables(const nlohmann::json& stats);

// The names of the runs' features, in order of first appearance over the runs.
std::vector<std::string> FeatureNames(const std::vector<const nlohmann::json*>& runs);
// The feature scores of the runs: one row per run, in the order given: method, seed, and per
// feature (FeatureNames) the truth's hazard fraction and the run's mean and max score over the
// cells whose centre is inside. No rows when no run has features.
SummaryTable FeatureTable(const std::vector<const nlohmann::json*>& runs);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_SUMMARY_TABLES_H_
