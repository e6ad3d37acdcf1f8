// index.html (rover/bench/report/html_report.h) and `rover-bench report`: every run has its row,
// text from the summary is escaped, only files that exist are linked, the statistics tables
// hold summary.md's cells, and bad input is exit 2 naming the file.
#include "rover/bench/report/html_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rover/bench/common/input_error.h"
#include "rover/bench/score/statistics.h"
#include "rover/bench/score/summary.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::rover::testing::ReadFileText;
using ::rover::testing::RunTool;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kExe = ROVER_BENCH_EXE;

json RunEntry(const std::string& scenario, const std::string& method, int seed,
              const std::string& dir, double time_s) {
  return {{"scenario", scenario},
          {"method", method},
          {"seed", seed},
          {"dir", dir},
          {"outcome",
           {{"status", time_s < 50 ? "goal" : "timeout"},
            {"reached_goal", time_s < 50},
            {"time_s", time_s},
            {"distance_m", 20.5},
            {"collisions", seed % 2},
            {"wheel_strikes", 0},
            {"hazard_cells_entered", 1},
            {"vibration_rms", 0.25},
            {"score", 0.5},
            {"end_reason", "reached the goal"}}},
          {"map_quality", {{"auc", 0.9 + 0.01 * seed}, {"spearman", 0.4}}},
          {"features",
           {{"rock", {{"mean_score", 0.7}, {"max_score", 1.0}, {"truth_hazard_fraction", 0.5}}}}}};
}

// The decoded values of every href and src attribute of the page.
std::vector<std::string> Links(const std::string& html) {
  std::vector<std::string> links;
  const std::regex attr(R"re(\s(?:href|src)="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator();
       ++it) {
    const std::string raw = (*it)[1];
    std::string decoded;
    for (size_t k = 0; k < raw.size(); ++k) {
      if (raw[k] == '%' && k + 2 < raw.size()) {
        decoded += static_cast<char>(std::stoi(raw.substr(k + 1, 2), nullptr, 16));
        k += 2;
      } else if (raw.compare(k, 5, "&amp;") == 0) {
        decoded += '&';
        k += 4;
      } else {
        decoded += raw[k];
      }
    }
    links.push_back(decoded);
  }
  return links;
}

// The <tr> elements of the run table, each as the texts of its first four cells.
std::vector<std::vector<std::string>> RunRows(const std::string& html) {
  std::vector<std::vector<std::string>> rows;
  const std::regex row(R"re(<tr id="run-\d+">(.*?)</tr>)re");
  const std::regex cell(R"re(<td[^>]*>(.*?)</td>)re");
  const std::regex tag("<[^>]*>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), row); it != std::sregex_iterator();
       ++it) {
    const std::string body = (*it)[1];
    std::vector<std::string> cells;
    for (auto c = std::sregex_iterator(body.begin(), body.end(), cell);
         c != std::sregex_iterator() && cells.size() < 4; ++c) {
      cells.push_back(std::regex_replace(std::string((*c)[1]), tag, ""));
    }
    rows.push_back(cells);
  }
  return rows;
}

std::string Unescaped(std::string text) {
  static const std::pair<const char*, const char*> kEntities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&#39;", "'"}, {"&amp;", "&"}};
  for (const auto& [entity, c] : kEntities) {
    for (size_t at = text.find(entity); at != std::string::npos; at = text.find(entity, at + 1)) {
      text.replace(at, std::strlen(entity), c);
    }
  }
  return text;
}

// The text of every <td> and <th> of the page, tags dropped and references resolved.
std::set<std::string> CellTexts(const std::string& html) {
  std::set<std::string> texts;
  const std::regex cell(R"re(<t[dh][^>]*>(.*?)</t[dh]>)re");
  const std::regex tag("<[^>]*>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), cell); it != std::sregex_iterator();
       ++it) {
    texts.insert(Unescaped(std::regex_replace(std::string((*it)[1]), tag, "")));
  }
  return texts;
}

void WriteFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

class HtmlReportTest : public ::rover::testing::TempDirTest {};

TEST_F(HtmlReportTest, EveryRunHasOneRowInSummaryOrder) {
  json summary = {{"version", "v1"}, {"runs", json::array()}};
  std::vector<std::vector<std::string>> expected;
  for (const char* scenario : {"flat", "rocks"}) {
    for (int seed : {3, 1}) {
      for (const char* method : {"roughness", "pta", "blind"}) {
        const std::string world = std::string(scenario) + "-seed" + std::to_string(seed);
        summary["runs"].push_back(
            RunEntry(scenario, method, seed, world + "/" + method, 30 + seed));
        expected.push_back({scenario, std::to_string(seed), method, "goal"});
      }
    }
  }
  ValidateSummary(summary, "test");
  const std::string html = HtmlReport(summary, dir_, "t", "summary.json");
  EXPECT_EQ(RunRows(html), expected);
}

TEST_F(HtmlReportTest, EscapesEveryTextTakenFromTheSummary) {
  const std::string evil = "<script>alert(\"x\")</script>&'";
  json run = RunEntry(evil, "pta", 1, "w/pta", 12);
  run["outcome"]["end_reason"] = "<img src=x onerror=alert(1)>";
  const json summary = {{"version", "<b>v</b>"}, {"runs", json::array({run})}};
  ValidateSummary(summary, "test");
  const std::string html = HtmlReport(summary, dir_, "a <title> & more", "summary.json");
  const std::string escaped = "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;&#39;";
  EXPECT_THAT(html, HasSubstr(">" + escaped + "</td>"));
  EXPECT_TRUE(CellTexts(html).count(evil));
  EXPECT_THAT(html, HasSubstr("&lt;img src=x onerror=alert(1)&gt;"));
  EXPECT_THAT(html, HasSubstr("<code>&lt;b&gt;v&lt;/b&gt;</code>"));
  EXPECT_THAT(html, HasSubstr("<title>rover-bench report: a &lt;title&gt; &amp; more</title>"));
  EXPECT_THAT(html, Not(HasSubstr("<script>alert")));
  EXPECT_THAT(html, Not(HasSubstr("<img src=x")));
  EXPECT_THAT(html, Not(HasSubstr("<b>v")));
  // One script element: the page's own.
  size_t scripts = 0;
  for (size_t at = html.find("<script"); at != std::string::npos;
       at = html.find("<script", at + 1)) {
    ++scripts;
  }
  EXPECT_EQ(scripts, 1u);
  EXPECT_EQ(HtmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(UrlPath("w\xc3\xb6rld #1/a b?.png"), "w%C3%B6rld%20%231/a%20b%3F.png");
}

TEST_F(HtmlReportTest, LinksOnlyTheFilesThatExistAndEmbedsTheVideo) {
  // World "w x#1" (a space and a '#' in the name): run a has pictures, CSV files and a video;
  // b only its run.json; c no directory at all. The world has truth.png and roc.png only.
  const fs::path world = dir_ / "w x#1";
  cv::Mat picture(30, 40, CV_8UC3, cv::Scalar(10, 200, 30));
  fs::create_directories(world / "a");
  ASSERT_TRUE(cv::imwrite((world / "truth.png").string(), picture));
  ASSERT_TRUE(cv::imwrite((world / "roc.png").string(), picture));
  for (const char* f : {"trajectory.png", "a.png", "extra.png"}) {
    ASSERT_TRUE(cv::imwrite((world / "a" / f).string(), picture));
  }
  for (const char* f : {"run.json", "events.csv", "trajectory.csv", "run.webm", "notes.txt"}) {
    WriteFile(world / "a" / f, "x");
  }
  WriteFile(world / "b" / "run.json", "{}");
  const json summary = {{"runs", json::array({RunEntry("s", "a", 1, "w x#1/a", 10),
                                              RunEntry("s", "b", 1, "w x#1/b", 11),
                                              RunEntry("s", "c", 1, "w x#1/c", 12)})}};
  ValidateSummary(summary, "test");
  const std::string html = HtmlReport(summary, dir_, "t", "summary.json");

  std::set<std::string> files;
  for (const std::string& link : Links(html)) {
    if (link.rfind('#', 0) == 0) {
      EXPECT_THAT(html, HasSubstr("id=\"" + link.substr(1) + "\"")) << link;
      continue;
    }
    EXPECT_TRUE(fs::is_regular_file(dir_ / link)) << link << " is linked but does not exist";
    files.insert(link);
  }
  const std::set<std::string> expected = {
      "w x#1/truth.png",  "w x#1/roc.png",     "w x#1/a/run.json",   "w x#1/a/trajectory.png",
      "w x#1/a/a.png",    "w x#1/a/extra.png", "w x#1/a/events.csv", "w x#1/a/trajectory.csv",
      "w x#1/a/run.webm", "w x#1/b/run.json"};
  EXPECT_EQ(files, expected);
  EXPECT_THAT(html, HasSubstr("<video controls preload=\"metadata\"><source "
                              "src=\"w%20x%231/a/run.webm\" type=\"video/webm\"></video>"));
  EXPECT_THAT(html, HasSubstr("width=\"40\" height=\"30\"")) << "the PNG's own size";
  EXPECT_THAT(html, Not(HasSubstr("http://")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
}

TEST_F(HtmlReportTest, StatisticsTablesHoldTheCellsOfSummaryMd) {
  json summary = {{"runs", json::array()}};
  for (int seed = 1; seed <= 6; ++seed) {
    for (const char* method : {"roughness", "pta"}) {
      summary["runs"].push_back(RunEntry("rocks", method, seed,
                                         "r" + std::to_string(seed) + "/" + method,
                                         20 + seed * (method[0] == 'p' ? 2.0 : 1.0)));
    }
  }
  ValidateSummary(summary, "test");
  summary["statistics"] = SummaryStatistics(summary);
  const std::string md = SummaryMarkdown(summary);
  const std::string html = HtmlReport(summary, dir_, "t", "summary.json");

  // Every cell of summary.md's per-method and paired tables is a cell of the page.
  const std::set<std::string> page_cells = CellTexts(html);
  const size_t from = md.find("## Statistics per method");
  const size_t to = md.find("\n## rocks");
  ASSERT_NE(from, std::string::npos);
  ASSERT_NE(to, std::string::npos);
  std::istringstream lines(md.substr(from, to - from));
  size_t cells = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) != 0 || line.rfind("| ---", 0) == 0) continue;
    std::istringstream parts(line.substr(2));
    for (std::string cell; std::getline(parts, cell, '|');) {
      cell = cell.substr(0, cell.find_last_not_of(' ') + 1);
      if (cell.empty()) continue;
      cell = cell.substr(cell.find_first_not_of(' '));
      ++cells;
      EXPECT_TRUE(page_cells.count(cell))
          << "summary.md's cell \"" << cell << "\" is not a cell of the page";
    }
  }
  EXPECT_GT(cells, 100u);
  // The verdict of time: pta is slower on every seed (Wilcoxon p = 0.031 over 6 seeds).
  EXPECT_THAT(md, HasSubstr("rocks, roughness vs pta: time_s: roughness better"));
  EXPECT_THAT(html, HasSubstr("roughness better</td>"));
  // An interval sorts by its point: the mean time of roughness, 23.5 [..].
  EXPECT_THAT(html, HasSubstr("data-v=\"23.5\">23.5 <span class=\"ci\">["));
}

TEST_F(HtmlReportTest, ARunDirectoryOutsideTheSummarysDirectoryIsAnError) {
  for (const char* bad : {"../elsewhere/pta", "/etc", "a/../../b", ""}) {
    const json summary = {{"runs", json::array({RunEntry("s", "pta", 1, bad, 10)})}};
    try {
      HtmlReport(summary, dir_, "t", "x/summary.json");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("x/summary.json: runs[0].dir: expected a directory inside"))
          << bad;
    }
  }
  json run = RunEntry("s", "pta", 1, "w/pta", 10);
  run.erase("dir");
  try {
    HtmlReport({{"runs", json::array({run})}}, dir_, "t", "x/summary.json");
    ADD_FAILURE() << "a run without dir was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("x/summary.json: runs[0].dir: expected the run's directory"));
  }
}

TEST_F(HtmlReportTest, ReportCommandWritesIndexHtmlOrExitsTwoNamingTheFile) {
  const fs::path scratch = dir_.string() + "-scratch";  // outside: the listing below
  // No summary.json.
  auto r = RunTool(kExe, {"report", dir_.string()}, scratch);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr((dir_ / "summary.json").string() + ": cannot open the file"));
  // Not JSON, then not a summary.
  WriteFile(dir_ / "summary.json", "{\"runs\": [");
  r = RunTool(kExe, {"report", dir_.string()}, scratch);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr((dir_ / "summary.json").string() + ": expected valid JSON"));
  WriteFile(dir_ / "summary.json", "{\"runs\": [{\"scenario\": 3}]}");
  r = RunTool(kExe, {"report", dir_.string()}, scratch);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr((dir_ / "summary.json").string() + ": runs[0].scenario"));
  // Not a directory.
  r = RunTool(kExe, {"report", (dir_ / "summary.json").string()}, scratch);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected a directory holding summary.json"));
  // A run directory that leads out.
  WriteFile(dir_ / "summary.json",
            json{{"runs", json::array({RunEntry("s", "pta", 1, "../x", 1)})}}.dump());
  r = RunTool(kExe, {"report", dir_.string()}, scratch);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("runs[0].dir: expected a directory inside"));
  EXPECT_FALSE(fs::exists(dir_ / "index.html"));

  // A good one: written whole, nothing else left in the directory.
  WriteFile(dir_ / "summary.json",
            json{{"runs", json::array({RunEntry("s", "pta", 1, "w/pta", 1)})}}.dump());
  r = RunTool(kExe, {"report", dir_.string(), "--title", "My <suite>"}, scratch);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("index.html: 1 runs"));
  const std::string html = ReadFileText(dir_ / "index.html");
  EXPECT_THAT(html, HasSubstr("<h1>rover-bench report: My &lt;suite&gt;</h1>"));
  EXPECT_EQ(RunRows(html).size(), 1u);
  EXPECT_TRUE(html.size() > 1000 && html.substr(html.size() - 8) == "</html>\n");
  std::set<std::string> left;
  for (const auto& e : fs::directory_iterator(dir_)) left.insert(e.path().filename().string());
  EXPECT_EQ(left, (std::set<std::string>{"index.html", "summary.json"}));
  fs::remove_all(scratch);
}

}  // namespace
}  // namespace rover::bench
