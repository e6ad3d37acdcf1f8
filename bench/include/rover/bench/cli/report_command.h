// `rover-bench report DIR`: DIR/index.html, the page of DIR/summary.json and the run
// directories it names (rover/bench/report/html_report.h, docs/report.md). `suite`, `merge` and
// `run` write the same page after summary.md unless given --no-report.
#ifndef ROVER_BENCH_CLI_REPORT_COMMAND_H_
#define ROVER_BENCH_CLI_REPORT_COMMAND_H_

#include <filesystem>
#include <string>

namespace rover::bench {

struct ReportOptions {
  std::filesystem::path dir;  // holds summary.json; gets index.html
  std::string title;          // empty: ReportTitle(dir), the directory's name
  bool quiet = false;         // print nothing on success
};

// Reads DIR/summary.json (ReadSummary: InputError naming the file when it is missing or not a
// valid summary), writes DIR/index.html whole or not at all and prints its path. Throws
// InputError when DIR is not a directory or index.html cannot be written there. Returns 0.
int RunReport(const ReportOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_REPORT_COMMAND_H_
