#include "rover/bench/report/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include "rover/bench/common/atomic_file.h"
#include "rover/bench/common/input_error.h"
#include "rover/bench/report/plots.h"
#include "rover/bench/score/summary_tables.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The page's style and script: system fonts only, nothing fetched.
constexpr char kStyle[] = R"css(
:root { --ink: #1d2330; --muted: #5d6677; --line: #d9dde5; --band: #f4f6f9; --head: #e8ecf2;
        --accent: #8a3b12; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff; line-height: 1.4;
       font: 14px/1.4 system-ui, -apple-system, "Segoe UI", "DejaVu Sans", sans-serif; }
header.top { background: #2b1d16; color: #f6efe9; padding: 18px 28px 14px; }
header.top h1 { margin: 0 0 6px; font-size: 24px; font-weight: 600; }
header.top p { margin: 2px 0; color: #e3d5ca; }
header.top code { color: #fff; }
main { padding: 8px 28px 40px; max-width: 1800px; }
h2 { margin: 28px 0 8px; padding-bottom: 4px; border-bottom: 2px solid var(--accent);
     font-size: 20px; }
h3 { margin: 20px 0 6px; font-size: 16px; }
p.note { color: var(--muted); max-width: 1100px; margin: 4px 0 10px; }
nav.toc { background: var(--band); border: 1px solid var(--line); border-radius: 6px;
          padding: 8px 16px; margin: 16px 0; }
nav.toc h2 { border: 0; margin: 4px 0; font-size: 15px; }
nav.toc ol { margin: 4px 0; padding-left: 22px; }
nav.toc li { margin: 2px 0; }
nav.toc li span a { margin-right: 10px; }
a { color: #1a55a6; text-decoration: none; }
a:hover { text-decoration: underline; }
.legend span.m { margin-right: 14px; white-space: nowrap; }
.sw { display: inline-block; width: 11px; height: 11px; border-radius: 2px; margin-right: 5px;
      vertical-align: -1px; border: 1px solid rgba(0,0,0,.25); }
.scroll { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: 4px 0 12px; font-variant-numeric: tabular-nums;
        font-size: 13px; }
th, td { border: 1px solid var(--line); padding: 3px 6px; text-align: right;
         white-space: nowrap; vertical-align: top; }
th { white-space: normal; vertical-align: bottom; }
th { background: var(--head); position: sticky; top: 0; cursor: pointer; user-select: none;
     font-weight: 600; }
th:hover { background: #d7dee9; }
th[aria-sort=ascending]::after { content: " \25B2"; font-size: 10px; }
th[aria-sort=descending]::after { content: " \25BC"; font-size: 10px; }
td.t, th.t { text-align: left; }
td .ci { display: block; color: var(--muted); font-size: 12px; }
td.wrap { white-space: normal; min-width: 180px; }
tbody tr:nth-child(even) { background: var(--band); }
tbody tr:hover { background: #fff6d8; }
tr.none td { color: var(--muted); }
td.st-goal { color: #17692a; font-weight: 600; }
td.st-timeout, td.st-stuck, td.st-tipover, td.st-diverged, td.st-error {
  color: #b0221b; font-weight: 600; }
td.files a { margin-right: 8px; }
details { margin: 6px 0; }
summary { cursor: pointer; color: var(--accent); font-weight: 600; }
.filter { margin: 6px 0; }
.filter input { font: inherit; padding: 4px 8px; width: 320px; border: 1px solid var(--line);
                border-radius: 4px; }
.filter span { color: var(--muted); margin-left: 10px; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(300px, 1fr));
           gap: 12px; margin: 8px 0 14px; }
figure { margin: 0; border: 1px solid var(--line); border-radius: 6px; padding: 6px;
         background: #fff; }
figure img, figure video { width: 100%; height: auto; display: block; background: var(--band); }
figcaption { color: var(--muted); font-size: 13px; margin: 4px 2px 0; }
.card { border: 1px solid var(--line); border-radius: 6px; padding: 8px; }
.card h4 { margin: 0 0 6px; font-size: 14px; }
.card .gallery { grid-template-columns: 1fr; margin: 0; gap: 8px; }
.card figure { border: 0; padding: 0; }
)css";

constexpr char kScript[] = R"js(
(function () {
  'use strict';
  // A cell's number: its data-v, else its text; none for text cells (class t) and "n/a".
  function num(td) {
    if (!td || td.classList.contains('t')) return null;
    var v = td.getAttribute('data-v');
    var x = parseFloat(v === null ? td.textContent : v);
    return isNaN(x) ? null : x;
  }
  // Sorts the table of `th` by its column: numbers numerically, other cells by text; cells
  // without a number after those with one, either way. A second click reverses.
  function sortBy(th) {
    var row = th.parentNode, table = th.closest('table'), body = table.tBodies[0];
    var col = Array.prototype.indexOf.call(row.cells, th);
    var asc = th.getAttribute('aria-sort') !== 'ascending';
    Array.prototype.forEach.call(row.cells, function (h) { h.removeAttribute('aria-sort'); });
    th.setAttribute('aria-sort', asc ? 'ascending' : 'descending');
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = a.cells[col], y = b.cells[col], nx = num(x), ny = num(y), c;
      if (nx !== null && ny !== null) {
        c = nx - ny;
      } else if (nx !== null || ny !== null) {
        return nx !== null ? -1 : 1;
      } else {
        c = (x ? x.textContent : '').localeCompare(y ? y.textContent : '');
      }
      return asc ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  document.querySelectorAll('table.sortable thead th').forEach(function (th) {
    th.tabIndex = 0;
    th.title = 'sort by this column';
    th.addEventListener('click', function () { sortBy(th); });
    th.addEventListener('keydown', function (e) {
      if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); sortBy(th); }
    });
  });
  // The run filter: a run is shown when its row holds every word typed.
  var input = document.getElementById('run-filter');
  var count = document.getElementById('run-count');
  var runs = document.getElementById('runs-table');
  if (input && runs) {
    input.addEventListener('input', function () {
      var words = input.value.toLowerCase().split(/\s+/).filter(Boolean), shown = 0;
      Array.prototype.forEach.call(runs.tBodies[0].rows, function (r) {
        var text = r.textContent.toLowerCase();
        var ok = words.every(function (w) { return text.indexOf(w) >= 0; });
        r.hidden = !ok;
        if (ok) ++shown;
      });
      count.textContent = shown + ' of ' + runs.tBodies[0].rows.length + ' runs shown';
    });
  }
})();
)js";

std::string Hex(const cv::Scalar& bgr) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(bgr[2]),
                static_cast<int>(bgr[1]), static_cast<int>(bgr[0]));
  return buf;
}

// The method's name after a swatch of its colour (MethodColor).
std::string MethodHtml(const std::string& method) {
  return "<span class=\"sw\" style=\"background:" + Hex(MethodColor(method)) + "\"></span>" +
         HtmlEscape(method);
}

// The shortest text that reads back as `v`: an integer's digits, else JSON's.
std::string Number(double v) {
  if (v == std::trunc(v) && std::fabs(v) < 9007199254740992.0) {  // 2^53
    char buf[24];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  return json(v).dump();
}

bool IsNumber(const TableCell& cell) { return cell.value && std::isfinite(*cell.value); }

// A number's cell text with its interval ("34.72 [32.01, 38.07]") or goal rate's ("20/20
// (0.84-1.00)") set apart, muted; other text as it is.
std::string CellHtml(const TableCell& cell) {
  if (cell.method) return MethodHtml(cell.text);
  const size_t space = cell.text.find(' ');
  if (!IsNumber(cell) || space == std::string::npos ||
      (cell.text[space + 1] != '[' && cell.text[space + 1] != '(')) {
    return HtmlEscape(cell.text);
  }
  return HtmlEscape(cell.text.substr(0, space)) + " <span class=\"ci\">" +
         HtmlEscape(cell.text.substr(space + 1)) + "</span>";
}

// A <td>: a number right-aligned, with data-v (its sort key) unless its text is the number
// exactly; text left-aligned (class t); "n/a" right-aligned, no number; `extra_class` added.
std::string Td(const TableCell& cell, const std::string& extra_class = "") {
  std::string cls = extra_class;
  const bool number = IsNumber(cell);
  if (!number && cell.text != "n/a") cls += cls.empty() ? "t" : " t";
  std::string td = "<td";
  if (!cls.empty()) td += " class=\"" + HtmlEscape(cls) + "\"";
  if (number && Number(*cell.value) != cell.text) {
    td += " data-v=\"" + Number(*cell.value) + "\"";
  }
  return td + ">" + CellHtml(cell) + "</td>";
}

// The head of a sortable table; the heads of the columns in `text_columns` left-aligned.
void TableHead(std::string& out, const std::vector<std::string>& heads, const std::string& id,
               const std::vector<bool>& text_columns = {}) {
  out += "<div class=\"scroll\"><table class=\"sortable\"";
  if (!id.empty()) out += " id=\"" + id + "\"";
  out += "><thead><tr>";
  for (size_t k = 0; k < heads.size(); ++k) {
    const bool text = k < text_columns.size() && text_columns[k];
    out += (text ? "<th class=\"t\">" : "<th>") + HtmlEscape(heads[k]) + "</th>";
  }
  out += "</tr></thead><tbody>\n";
}

void TableEnd(std::string& out) { out += "</tbody></table></div>\n"; }

// Whether each column holds text: no cell of it a number.
std::vector<bool> TextColumns(const std::vector<std::vector<TableCell>>& rows, size_t columns) {
  std::vector<bool> text(columns, true);
  for (const std::vector<TableCell>& row : rows) {
    for (size_t k = 0; k < row.size() && k < columns; ++k) text[k] = text[k] && !IsNumber(row[k]);
  }
  return text;
}

void TableHtml(std::string& out, const SummaryTable& table, const std::string& id = "") {
  TableHead(out, table.heads, id, TextColumns(table.rows, table.heads.size()));
  for (const std::vector<TableCell>& row : table.rows) {
    out += "<tr>";
    for (const TableCell& cell : row) out += Td(cell);
    out += "</tr>\n";
  }
  TableEnd(out);
}

// A file of a run or world directory that the page links, relative to the page.
struct Linked {
  std::string path;    // relative to the page's directory, '/'-separated
  std::string name;    // the file's name
  uint32_t width = 0;  // PNG only, from its header (0 unknown)
  uint32_t height = 0;
};

// The size of a PNG from its IHDR chunk; {0, 0} when it is not a PNG.
std::pair<uint32_t, uint32_t> PngSize(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char b[24] = {};
  if (!in.read(reinterpret_cast<char*>(b), sizeof b)) return {0, 0};
  static const unsigned char kSignature[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(std::begin(kSignature), std::end(kSignature), b) ||
      std::string(reinterpret_cast<char*>(b + 12), 4) != "IHDR") {
    return {0, 0};
  }
  const auto be32 = [&](int k) {
    return (uint32_t{b[k]} << 24) | (uint32_t{b[k + 1]} << 16) | (uint32_t{b[k + 2]} << 8) |
           uint32_t{b[k + 3]};
  };
  return {be32(16), be32(20)};
}

std::optional<Linked> IfExists(const fs::path& dir, const fs::path& relative) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / relative, ec)) return std::nullopt;
  Linked l{relative.generic_string(), relative.filename().string()};
  if (relative.extension() == ".png") std::tie(l.width, l.height) = PngSize(dir / relative);
  return l;
}

bool EndsWith(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

// What a run directory holds that the page links.
struct RunFiles {
  std::optional<Linked> run_json;
  std::vector<Linked> pictures;  // trajectory.png, <method>.png, then the others by name
  std::vector<Linked> data;      // events.csv, trajectory.csv, then other CSV files by name
  std::vector<Linked> videos;    // run.webm, run.mp4
};

RunFiles FindRunFiles(const fs::path& dir, const fs::path& run_dir, const std::string& method) {
  RunFiles files;
  files.run_json = IfExists(dir, run_dir / "run.json");
  std::error_code ec;
  if (!fs::is_directory(dir / run_dir, ec)) return files;
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / run_dir, ec)) {
    if (e.is_regular_file(ec)) names.push_back(e.path().filename().string());
  }
  const auto rank = [&](const std::string& name) {
    if (name == "trajectory.png" || name == "events.csv" || name == "run.webm") return 0;
    if (name == method + ".png" || name == "trajectory.csv" || name == "run.mp4") return 1;
    return 2;
  };
  std::sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
    return std::make_pair(rank(a), a) < std::make_pair(rank(b), b);
  });
  for (const std::string& name : names) {
    std::vector<Linked>* to = nullptr;
    if (EndsWith(name, ".png")) to = &files.pictures;
    if (EndsWith(name, ".csv")) to = &files.data;
    if (name == "run.webm" || name == "run.mp4") to = &files.videos;
    if (to == nullptr) continue;
    if (std::optional<Linked> l = IfExists(dir, run_dir / name)) to->push_back(*l);
  }
  return files;
}

// One (scenario, seed) directory and its runs.
struct World {
  fs::path dir;  // relative to the page, "." for a `run` output
  std::vector<size_t> runs;
  std::vector<std::pair<Linked, std::string>> pictures;  // with captions
  bool media = false;  // it or one of its runs has a picture or a video
};

std::string LinkHtml(const Linked& l, const std::string& text = "") {
  return "<a href=\"" + HtmlEscape(UrlPath(l.path)) + "\">" +
         HtmlEscape(text.empty() ? l.name : text) + "</a>";
}

std::string ImgHtml(const Linked& l, const std::string& alt) {
  std::string img = "<a href=\"" + HtmlEscape(UrlPath(l.path)) + "\"><img src=\"" +
                    HtmlEscape(UrlPath(l.path)) + "\" alt=\"" + HtmlEscape(alt) + "\"";
  if (l.width > 0 && l.height > 0) {
    img += " width=\"" + std::to_string(l.width) + "\" height=\"" + std::to_string(l.height) + "\"";
  }
  return img + " loading=\"lazy\"></a>";
}

std::string VideoHtml(const std::vector<Linked>& videos) {
  std::string v = "<video controls preload=\"metadata\">";
  for (const Linked& l : videos) {
    v += "<source src=\"" + HtmlEscape(UrlPath(l.path)) + "\" type=\"video/" +
         (EndsWith(l.name, ".webm") ? "webm" : "mp4") + "\">";
  }
  return v + "</video>";
}

// The run's directory inside `dir` (its "dir" key), checked.
fs::path RunDir(const json& run, size_t k, const std::string& where) {
  const std::string key = "runs[" + std::to_string(k) + "].dir";
  const auto it = run.find("dir");
  if (it == run.end() || !it->is_string()) {
    throw InputError(where + ": " + key + ": expected the run's directory (a string) relative " +
                     "to the summary's directory, found " +
                     (it == run.end() ? std::string("nothing") : it->dump()));
  }
  const fs::path given = it->get<std::string>();
  const fs::path normal = given.lexically_normal();
  if (given.empty() || given.has_root_path() || (!normal.empty() && *normal.begin() == "..")) {
    throw InputError(where + ": " + key + ": expected a directory inside the summary's " +
                     "directory, found \"" + given.string() + "\"");
  }
  return normal;
}

struct RunColumn {
  const char* label;
  const char* group;
  const char* name;
};

constexpr RunColumn kRunColumns[] = {
    {"time, s", "outcome", "time_s"},
    {"distance, m", "outcome", "distance_m"},
    {"collisions", "outcome", "collisions"},
    {"wheel strikes", "outcome", "wheel_strikes"},
    {"hazard cells", "outcome", "hazard_cells_entered"},
    {"recoveries", "outcome", "recoveries"},
    {"vibration rms", "outcome", "vibration_rms"},
    {"max roll, deg", "outcome", "max_roll"},
    {"max pitch, deg", "outcome", "max_pitch"},
    {"BARN", "outcome", "score"},
    {"AUC", "map_quality", "auc"},
    {"F1", "map_quality", "f1"},
    {"Spearman", "map_quality", "spearman"},
    {"wall, s", "perf", "wall_time_s"},
};

const json* FieldOf(const json& run, const char* group, const char* name) {
  const auto g = run.find(group);
  if (g == run.end() || !g->is_object()) return nullptr;
  const auto f = g->find(name);
  return f == g->end() ? nullptr : &*f;
}

std::string Plural(size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// The world's title: "marscape, seed 7".
std::string WorldTitle(const json& first_run) {
  return first_run.at("scenario").get<std::string>() + ", seed " +
         std::to_string(first_run.at("seed").get<uint64_t>());
}

// What the page shows: the summary's runs grouped, the files found, the tables.
struct PageData {
  const json* summary = nullptr;
  std::vector<std::string> scenarios, methods;  // in order of appearance
  std::map<std::string, std::vector<const json*>> runs_of_scenario;
  std::vector<World> worlds;         // in order of appearance
  std::vector<RunFiles> files;       // per run
  std::vector<size_t> world_of_run;  // per run
  size_t media_worlds = 0;
  json stats;  // TableStatistics: null without statistics
  std::vector<SummaryTable> per_method, paired;
  std::vector<VerdictLine> verdicts;
  std::vector<std::string> verdict_scenarios;                  // of the verdicts, in order
  std::vector<std::pair<std::string, SummaryTable>> features;  // per scenario that has any
};

PageData Gather(const json& summary, const fs::path& dir, const std::string& where) {
  PageData p;
  p.summary = &summary;
  const json& runs = summary.at("runs");
  std::map<fs::path, size_t> world_of_dir;
  for (size_t k = 0; k < runs.size(); ++k) {
    const json& run = runs[k];
    const std::string scenario = run.at("scenario").get<std::string>();
    const std::string method = run.at("method").get<std::string>();
    if (!p.runs_of_scenario.count(scenario)) p.scenarios.push_back(scenario);
    p.runs_of_scenario[scenario].push_back(&run);
    if (std::find(p.methods.begin(), p.methods.end(), method) == p.methods.end()) {
      p.methods.push_back(method);
    }
    const fs::path run_dir = RunDir(run, k, where);
    fs::path world_dir = run_dir.parent_path();
    if (world_dir.empty()) world_dir = ".";
    const auto [it, fresh] = world_of_dir.emplace(world_dir, p.worlds.size());
    if (fresh) p.worlds.push_back({world_dir, {}, {}});
    p.worlds[it->second].runs.push_back(k);
    p.world_of_run.push_back(it->second);
    p.files.push_back(FindRunFiles(dir, run_dir, method));
  }
  static const std::pair<const char*, const char*> kWorldPictures[] = {
      {"truth.png", "ground truth"},
      {"terrain.png", "terrain"},
      {"roc.png", "ROC: hazard detection against the ground truth"},
      {"speed.png", "speed along the run"},
  };
  for (World& world : p.worlds) {
    for (const auto& [name, caption] : kWorldPictures) {
      // "./truth.png" as "truth.png"
      const fs::path rel = world.dir == "." ? fs::path(name) : world.dir / name;
      if (std::optional<Linked> l = IfExists(dir, rel)) world.pictures.push_back({*l, caption});
    }
    world.media = !world.pictures.empty();
    for (size_t k : world.runs) {
      world.media |= !p.files[k].pictures.empty() || !p.files[k].videos.empty();
    }
    p.media_worlds += world.media ? 1 : 0;
  }

  p.stats = TableStatistics(summary);
  if (!p.stats.is_null()) {
    p.per_method = PerMethodTables(p.stats);
    p.verdicts = VerdictLines(p.stats);
    p.paired = PairedTables(p.stats);
  }
  for (const VerdictLine& v : p.verdicts) {
    if (p.verdict_scenarios.empty() || p.verdict_scenarios.back() != v.scenario) {
      p.verdict_scenarios.push_back(v.scenario);
    }
  }
  for (const std::string& s : p.scenarios) {
    SummaryTable t = FeatureTable(p.runs_of_scenario[s]);
    if (!t.rows.empty()) p.features.emplace_back(s, std::move(t));
  }
  return p;
}

void AppendHeader(std::string& h, const PageData& p, const std::string& title) {
  const json& summary = *p.summary;
  h += "<header class=\"top\"><h1>rover-bench report: " + HtmlEscape(title) + "</h1>\n<p>" +
       Plural(summary["runs"].size(), "run", "runs") + " of " +
       Plural(p.scenarios.size(), "scenario", "scenarios") + " and " +
       Plural(p.methods.size(), "method", "methods") + " in " +
       Plural(p.worlds.size(), "world", "worlds") + " (a world: one scenario and seed)";
  if (const auto v = summary.find("version"); v != summary.end() && v->is_string()) {
    h += "; runs made by rover-bench <code>" + HtmlEscape(v->get<std::string>()) + "</code>";
  }
  h += ".</p>\n";
  if (p.stats.contains("confidence") && p.stats.contains("bootstrap_resamples")) {
    h += "<p>Intervals: " + HtmlEscape(CellText(&p.stats["confidence"])) + " confidence, " +
         HtmlEscape(CellText(&p.stats["bootstrap_resamples"])) + " bootstrap resamples.</p>\n";
  }
  h += "<p class=\"legend\">";
  for (const std::string& m : p.methods) h += "<span class=\"m\">" + MethodHtml(m) + "</span>";
  h += "</p></header>\n";
}

// " <span><a href="#prefix0">label 0</a>...</span>": the links to a section's tables.
std::string SubLinks(const std::string& prefix, const std::vector<std::string>& labels) {
  std::string s = " <span>";
  for (size_t k = 0; k < labels.size(); ++k) {
    s += "<a href=\"#" + prefix + std::to_string(k) + "\">" + HtmlEscape(labels[k]) + "</a>";
  }
  return s + "</span>";
}

std::vector<std::string> ScenariosOf(const std::vector<SummaryTable>& tables) {
  std::vector<std::string> labels;
  for (const SummaryTable& t : tables) labels.push_back(t.scenario);
  return labels;
}

void AppendContents(std::string& h, const PageData& p) {
  h += "<nav class=\"toc\"><h2>Contents</h2><ol>\n";
  if (!p.stats.is_null()) {
    h += "<li><a href=\"#statistics\">Statistics per method</a>" +
         SubLinks("statistics-", ScenariosOf(p.per_method)) + "</li>\n";
    h += "<li><a href=\"#verdicts\">Verdicts</a>" + SubLinks("verdicts-", p.verdict_scenarios) +
         "</li>\n";
    h += "<li><a href=\"#paired\">Paired differences (A - B)</a>" +
         SubLinks("paired-", ScenariosOf(p.paired)) + "</li>\n";
  }
  h +=
      "<li><a href=\"#runs\">Runs</a> (" + std::to_string((*p.summary)["runs"].size()) + ")</li>\n";
  if (!p.features.empty()) {
    std::vector<std::string> labels;
    for (const auto& f : p.features) labels.push_back(f.first);
    h += "<li><a href=\"#features\">Feature scores</a>" + SubLinks("features-", labels) + "</li>\n";
  }
  h += "<li><a href=\"#pictures\">Pictures and videos</a> (" +
       Plural(p.media_worlds, "world", "worlds") + ")</li>\n</ol></nav>\n";
}

void AppendVerdicts(std::string& h, const PageData& p) {
  h += "<section id=\"verdicts\"><h2>Verdicts</h2>\n<p class=\"note\">" +
       HtmlEscape(kVerdictsExplained) + "</p>\n";
  if (p.verdicts.empty()) h += "<p>No two methods ran on the same seed.</p>\n";
  for (size_t k = 0; k < p.verdict_scenarios.size(); ++k) {
    h += "<h3 id=\"verdicts-" + std::to_string(k) + "\">" + HtmlEscape(p.verdict_scenarios[k]) +
         "</h3>\n";
    TableHead(h,
              {"A", "B", "metric", "verdict", "mean paired difference [95%]", "test", "p",
               "P(A better)", "seeds"},
              "", {true, true, true, true, false, true});
    for (const VerdictLine& v : p.verdicts) {
      if (v.scenario != p.verdict_scenarios[k]) continue;
      std::string metrics;
      for (size_t m = 0; m < v.metrics.size(); ++m) metrics += (m ? ", " : "") + v.metrics[m];
      std::string verdict = HtmlEscape(v.verdict);
      for (const std::string* m : {&v.a, &v.b}) {
        if (v.verdict == *m + " better") verdict = MethodHtml(*m) + " better";
      }
      h += v.verdict == "no difference shown" ? "<tr class=\"none\">" : "<tr>";
      h += Td({v.a, std::nullopt, true}) + Td({v.b, std::nullopt, true}) + "<td class=\"t wrap\">" +
           HtmlEscape(metrics) + "</td><td class=\"t\">" + verdict + "</td>" + Td(v.mean_diff) +
           Td({v.test, std::nullopt}) + Td(v.p) + Td(v.p_better) + Td(v.seeds) + "</tr>\n";
    }
    TableEnd(h);
  }
  h += "</section>\n";
}

void AppendStatistics(std::string& h, const PageData& p) {
  if (p.stats.is_null()) {
    h += "<p class=\"note\">No statistics: no method ran a scenario on two or more seeds.</p>\n";
    return;
  }
  h += "<section id=\"statistics\"><h2>Statistics per method</h2>\n<p class=\"note\">" +
       HtmlEscape(kPerMethodExplained) + "</p>\n";
  for (size_t k = 0; k < p.per_method.size(); ++k) {
    h += "<h3 id=\"statistics-" + std::to_string(k) + "\">" + HtmlEscape(p.per_method[k].scenario) +
         "</h3>\n";
    TableHtml(h, p.per_method[k]);
  }
  h += "</section>\n";
  AppendVerdicts(h, p);
  h += "<section id=\"paired\"><h2>Paired differences (A - B)</h2>\n<p class=\"note\">" +
       HtmlEscape(kPairedExplained) + "</p>\n";
  for (size_t k = 0; k < p.paired.size(); ++k) {
    h += "<details id=\"paired-" + std::to_string(k) + "\"><summary>" +
         HtmlEscape(p.paired[k].scenario) + " (" + Plural(p.paired[k].rows.size(), "row", "rows") +
         ")</summary>\n";
    TableHtml(h, p.paired[k]);
    h += "</details>\n";
  }
  h += "</section>\n";
}

void AppendRuns(std::string& h, const PageData& p) {
  const json& runs = (*p.summary)["runs"];
  h += "<section id=\"runs\"><h2>Runs</h2>\n<p class=\"note\">One row per run, in the order "
       "they ran. The files are those of the run's directory; \"pictures\" goes to the "
       "pictures of its world.</p>\n<div class=\"filter\"><input id=\"run-filter\" "
       "type=\"search\" placeholder=\"filter: words of the row, e.g. crater pta timeout\" "
       "aria-label=\"filter the runs\"><span id=\"run-count\">" +
       std::to_string(runs.size()) + " of " + std::to_string(runs.size()) +
       " runs shown</span></div>\n";
  std::vector<std::string> heads = {"scenario", "seed", "method", "status"};
  for (const RunColumn& c : kRunColumns) heads.push_back(c.label);
  heads.push_back("end reason");
  heads.push_back("files");
  std::vector<bool> text_columns(heads.size(), false);
  for (size_t k : {size_t{0}, size_t{2}, size_t{3}, heads.size() - 2, heads.size() - 1}) {
    text_columns[k] = true;  // scenario, method, status, end reason, files
  }
  TableHead(h, heads, "runs-table", text_columns);
  for (size_t k = 0; k < runs.size(); ++k) {
    const json& run = runs[k];
    const std::string status = run["outcome"]["status"].get<std::string>();
    h += "<tr id=\"run-" + std::to_string(k) + "\">" +
         Td({run["scenario"].get<std::string>(), std::nullopt}) + Td(NumberCell(&run["seed"])) +
         Td({run["method"].get<std::string>(), std::nullopt, true}) +
         Td({status, std::nullopt}, "st-" + status);
    for (const RunColumn& c : kRunColumns) h += Td(NumberCell(FieldOf(run, c.group, c.name)));
    const json* reason = FieldOf(run, "outcome", "end_reason");
    h += Td(
        {reason != nullptr && reason->is_string() ? reason->get<std::string>() : "", std::nullopt});
    h += "<td class=\"t files\">";
    const RunFiles& f = p.files[k];
    if (f.run_json) h += LinkHtml(*f.run_json);
    for (const std::vector<Linked>* group : {&f.pictures, &f.videos, &f.data}) {
      for (const Linked& l : *group) h += LinkHtml(l);
    }
    if (p.worlds[p.world_of_run[k]].media) {
      h += "<a href=\"#world-" + std::to_string(p.world_of_run[k]) + "\">pictures</a>";
    }
    h += "</td></tr>\n";
  }
  TableEnd(h);
  h += "</section>\n";
}

void AppendFeatures(std::string& h, const PageData& p) {
  if (p.features.empty()) return;
  h += "<section id=\"features\"><h2>Feature scores</h2>\n<p class=\"note\">Per scenario "
       "and run: each named feature's share of ground-truth hazard cells, and the run's mean "
       "and max hazard score over the cells whose centre is inside it.</p>\n";
  for (size_t k = 0; k < p.features.size(); ++k) {
    h += "<details id=\"features-" + std::to_string(k) + "\"><summary>" +
         HtmlEscape(p.features[k].first) + " (" +
         Plural(p.features[k].second.rows.size(), "run", "runs") + ")</summary>\n";
    TableHtml(h, p.features[k].second);
    h += "</details>\n";
  }
  h += "</section>\n";
}

// One run's card: its video, then its pictures.
void AppendRunMedia(std::string& h, const PageData& p, size_t k, const std::string& world) {
  const RunFiles& f = p.files[k];
  if (f.pictures.empty() && f.videos.empty()) return;
  const std::string method = (*p.summary)["runs"][k]["method"].get<std::string>();
  h += "<div class=\"card\" id=\"media-" + std::to_string(k) + "\"><h4>" + MethodHtml(method) +
       " <a href=\"#run-" + std::to_string(k) + "\">(row)</a></h4><div class=\"gallery\">";
  if (!f.videos.empty()) {
    h += "<figure>" + VideoHtml(f.videos) + "<figcaption>";
    for (const Linked& l : f.videos) h += LinkHtml(l) + " ";
    h += "</figcaption></figure>";
  }
  for (const Linked& l : f.pictures) {
    h += "<figure>" + ImgHtml(l, world + ", " + method + ": " + l.name) + "<figcaption>" +
         HtmlEscape(l.name) + "</figcaption></figure>";
  }
  h += "</div></div>";
}

void AppendPictures(std::string& h, const PageData& p) {
  h += "<section id=\"pictures\"><h2>Pictures and videos</h2>\n";
  if (p.media_worlds == 0) {
    h += "<p class=\"note\">No pictures or videos in the run directories.</p>\n";
  } else {
    h += "<p class=\"note\">Per world: the ground truth, the ROC and speed plots of its runs, "
         "then each run's trajectory, map and video. A picture opens full size on a "
         "click.</p>\n";
  }
  for (size_t w = 0; w < p.worlds.size(); ++w) {
    const World& world = p.worlds[w];
    if (!world.media) continue;
    const std::string name = WorldTitle((*p.summary)["runs"][world.runs.front()]);
    h += "<article id=\"world-" + std::to_string(w) + "\"><h3>" + HtmlEscape(name) + " <small>(" +
         HtmlEscape(world.dir.generic_string()) + ")</small></h3>\n";
    if (!world.pictures.empty()) {
      h += "<div class=\"gallery\">";
      for (const auto& [l, caption] : world.pictures) {
        h += "<figure>" + ImgHtml(l, name + ": " + caption) + "<figcaption>" + HtmlEscape(caption) +
             "</figcaption></figure>";
      }
      h += "</div>\n";
    }
    h += "<div class=\"gallery\">";
    for (size_t k : world.runs) AppendRunMedia(h, p, k, name);
    h += "</div></article>\n";
  }
  h += "</section>\n";
}

}  // namespace

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string UrlPath(std::string_view path) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : path) {
    const unsigned char u = static_cast<unsigned char>(c);
    if ((u >= 'A' && u <= 'Z') || (u >= 'a' && u <= 'z') || (u >= '0' && u <= '9') || u == '-' ||
        u == '.' || u == '_' || u == '~' || u == '/') {
      out += c;
    } else {
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

std::string ReportTitle(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "results/reference/"
  const std::string name = p.filename().string();
  return name.empty() ? "rover-bench results" : name;
}

std::string HtmlReport(const json& summary, const fs::path& dir, const std::string& title,
                       const std::string& where) {
  const PageData p = Gather(summary, dir, where);
  std::string h;
  h.reserve(64 * 1024 + summary["runs"].size() * 2500);
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       "<title>rover-bench report: " +
       HtmlEscape(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  AppendHeader(h, p, title);
  h += "<main>\n";
  AppendContents(h, p);
  AppendStatistics(h, p);
  AppendRuns(h, p);
  AppendFeatures(h, p);
  AppendPictures(h, p);
  h += "</main>\n<script>" + std::string(kScript) + "</script>\n</body>\n</html>\n";
  return h;
}

void WriteHtmlReport(const fs::path& path, const json& summary, const fs::path& dir,
                     const std::string& title, const std::string& where) {
  const std::string page = HtmlReport(summary, dir, title, where);
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << page;
    out.close();
    if (!out) throw std::runtime_error(temporary.string() + ": cannot write");
  });
}

}  // namespace rover::bench
