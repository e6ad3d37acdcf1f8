#include "rover/bench/cli/report_command.h"

#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>

#include "rover/bench/common/input_error.h"
#include "rover/bench/report/html_report.h"
#include "rover/bench/score/summary.h"

namespace rover::bench {

namespace fs = std::filesystem;

int RunReport(const ReportOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) {
    throw InputError("report: " + o.dir.string() +
                     ": expected a directory holding summary.json (the --out of a suite, a "
                     "merge or a run)");
  }
  const fs::path summary_file = o.dir / "summary.json";
  const nlohmann::json summary = ReadSummary(summary_file);
  const fs::path page = o.dir / "index.html";
  const std::string title = o.title.empty() ? ReportTitle(o.dir) : o.title;
  try {
    WriteHtmlReport(page, summary, o.dir, title, summary_file.string());
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {  // a read-only directory, a full disk
    throw InputError("report: " + page.string() + ": cannot write the page (" + e.what() + ")");
  }
  if (!o.quiet) {
    std::cout << page.string() << ": " << summary["runs"].size() << " runs\n";
  }
  return 0;
}

}  // namespace rover::bench
