// index.html: the results of a `suite`, `merge` or `run` as one page for a browser
// (docs/report.md). Self-contained and offline: inline CSS and a little inline JavaScript (table
// sorting, a filter over the runs), nothing from the network; the pictures and videos of the
// run directories are referenced by relative path, never inlined, and only those that exist.
//
// The page: a header (the title, the summary's version, counts); a table of contents; the
// statistics of the summary as in summary.md (rover/bench/score/summary_tables.h): statistics
// per method, the verdicts and the paired differences, one table per scenario; one table of
// every run (scenario, seed, method, outcome and map quality; links to the files of its run
// directory: run.json, the CSV files, every PNG, run.mp4 / run.webm); per world (one scenario
// and seed) its pictures (truth.png, terrain.png, roc.png, speed.png) and its runs' pictures
// and videos (<video controls>); per scenario the feature scores. Every table sorts by a click
// on a column head: by the cells' numbers where they have one (an interval by its point
// value), else by text; cells without a number ("n/a") last either way.
#ifndef ROVER_BENCH_REPORT_HTML_REPORT_H_
#define ROVER_BENCH_REPORT_HTML_REPORT_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace rover::bench {

// `text` with &, <, >, " and ' as character references: safe as element text and as a quoted
// attribute value.
std::string HtmlEscape(std::string_view text);

// A relative path as a URL path: each byte other than A-Z a-z 0-9 - . _ ~ / as %XX.
std::string UrlPath(std::string_view path);

// The page of a valid summary (ValidateSummary). `dir` is where the page goes: each run's
// directory is dir / its "dir", and files are linked by paths relative to `dir` when they exist
// there. `title` heads the page. Throws InputError naming `where` (the summary's file) and the
// key for a run without a "dir" string, or with one that is absolute or leads out of `dir`.
std::string HtmlReport(const nlohmann::json& summary, const std::filesystem::path& dir,
                       const std::string& title, const std::string& where);

// The title of the page of directory `dir`: its name ("reference" for results/reference/, the
// working directory's name for ".").
std::string ReportTitle(const std::filesystem::path& dir);

// Writes HtmlReport(summary, dir, title, where) to `path` whole or not at all
// (WriteFileAtomically).
void WriteHtmlReport(const std::filesystem::path& path, const nlohmann::json& summary,
                     const std::filesystem::path& dir, const std::string& title,
                     const std::string& where);

}  // namespace rover::bench

#endif  // ROVER_BENCH_REPORT_HTML_REPORT_H_
