#include "rover/bench/score/summary.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/json_input.h"
#include "rover/bench/score/outcome.h"
#include "rover/bench/score/statistics.h"
#include "rover/bench/score/summary_tables.h"
#include "rover/bench/version.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Found(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

[[noreturn]] void Fail(const std::string& where, const std::string& key,
                       const std::string& expected, const json* found) {
  throw InputError(where + ": " + key + ": expected " + expected + ", found " +
                   (found ? Found(*found) : std::string("nothing (the key is missing)")));
}

const json& Require(const json& object, const char* name, const std::string& where,
                    const std::string& prefix, const std::string& expected) {
  const auto it = object.find(name);
  if (it == object.end()) Fail(where, prefix + name, expected, nullptr);
  return *it;
}

void ValidateRun(const json& run, const std::string& where, const std::string& p) {
  if (!run.is_object()) Fail(where, p, "an object (one run)", &run);
  for (const char* name : {"scenario", "method"}) {
    const json& v = Require(run, name, where, p + ".", "a string");
    if (!v.is_string()) Fail(where, p + "." + name, "a string", &v);
  }
  const json& seed = Require(run, "seed", where, p + ".", "an integer >= 0");
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<int64_t>() >= 0)) {
    Fail(where, p + ".seed", "an integer >= 0", &seed);
  }
  const std::string po = p + ".outcome";
  const json& outcome = Require(run, "outcome", where, p + ".", "an object");
  if (!outcome.is_object()) Fail(where, po, "an object", &outcome);
  const json& status = Require(outcome, "status", where, po + ".",
                               "one of goal, timeout, stuck, tipover, diverged, error");
  if (!status.is_string() || !ParseRunStatus(status.get<std::string>())) {
    Fail(where, po + ".status", "one of goal, timeout, stuck, tipover, diverged, error", &status);
  }
  const json& reached = Require(outcome, "reached_goal", where, po + ".", "true or false");
  if (!reached.is_boolean()) Fail(where, po + ".reached_goal", "true or false", &reached);
  const json& time = Require(outcome, "time_s", where, po + ".", "a number (s)");
  if (!time.is_number()) Fail(where, po + ".time_s", "a number (s)", &time);
  for (const char* name : {"collisions", "wheel_strikes"}) {
    const json& v = Require(outcome, name, where, po + ".", "an integer >= 0");
    if (!v.is_number_integer() || v.get<int64_t>() < 0) {
      Fail(where, po + "." + name, "an integer >= 0", &v);
    }
  }
  const auto mq = run.find("map_quality");
  if (mq != run.end() && !mq->is_null()) {
    if (!mq->is_object()) Fail(where, p + ".map_quality", "an object or null", &*mq);
    const auto auc = mq->find("auc");
    if (auc != mq->end() && !auc->is_null() && !auc->is_number()) {
      Fail(where, p + ".map_quality.auc", "a number or null", &*auc);
    }
  }
}

std::string RunKey(const json& run) {
  return run.at("scenario").get<std::string>() + "/" + run.at("method").get<std::string>() +
         "/" + std::to_string(run.at("seed").get<uint64_t>());
}

}  // namespace

void ValidateSummary(const json& summary, const std::string& where) {
  if (!summary.is_object()) Fail(where, "(top level)", "an object with \"runs\"", &summary);
  const json& runs = Require(summary, "runs", where, "", "an array of runs");
  if (!runs.is_array()) Fail(where, "runs", "an array of runs", &runs);
  std::set<std::string> seen;
  for (size_t k = 0; k < runs.size(); ++k) {
    const std::string p = "runs[" + std::to_string(k) + "]";
    ValidateRun(runs[k], where, p);
    const std::string key = RunKey(runs[k]);
    if (!seen.insert(key).second) {
      throw InputError(where + ": " + p + ": a second run " + key +
                       " (runs are matched by scenario/method/seed, which must be unique)");
    }
  }
  const auto statistics = summary.find("statistics");
  if (statistics != summary.end() && !statistics->is_object()) {
    Fail(where, "statistics", "an object (see rover/bench/score/statistics.h)", &*statistics);
  }
}

json SummaryEntry(const json& run, const std::string& dir) {
  json entry = run;
  entry.erase("scenario_expanded");
  entry["dir"] = dir;
  return entry;
}

json ReadRunFile(const fs::path& file) {
  json run = ReadJsonInput(file);
  ValidateRun(run, file.string(), "run");
  return run;
}

json SummaryFromRunFiles(const std::vector<fs::path>& run_files, const fs::path& relative_to) {
  json summary = {{"version", std::string(ROVER_BENCH_VERSION)}, {"runs", json::array()}};
  std::map<std::string, fs::path> first_file;  // run key -> the run.json that has it
  for (const fs::path& file : run_files) {
    const json run = ReadRunFile(file);
    const auto [it, fresh] = first_file.emplace(RunKey(run), file);
    if (!fresh) {
      throw InputError(file.string() + ": a second run " + it->first + " (the first is " +
                       it->second.string() + "; runs are matched by scenario/method/seed, which "
                       "must be unique)");
    }
    fs::path dir = file.parent_path();
    if (!relative_to.empty()) {
      dir = fs::weakly_canonical(fs::absolute(dir))
                .lexically_relative(fs::weakly_canonical(fs::absolute(relative_to)));
    }
    if (dir.empty()) dir = ".";
    summary["runs"].push_back(SummaryEntry(run, dir.generic_string()));
  }
  ValidateSummary(summary, "summary of the run.json files");
  summary["statistics"] = SummaryStatistics(summary);
  return summary;
}

json ReadSummary(const fs::path& path) {
  json summary = ReadJsonInput(path);
  ValidateSummary(summary, path.string());
  return summary;
}

json ParseSummary(std::string_view text, const std::string& where) {
  json summary = ParseJsonInput(text, where);
  ValidateSummary(summary, where);
  return summary;
}

void WriteSummary(const fs::path& path, const json& summary) {
  std::ofstream out(path, std::ios::binary);
  out << summary.dump(2) << "\n";
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

namespace {

// A field of a run shown in a table: its label, and where it is in the run (group.name).
struct FieldSpec {
  const char* label;
  const char* group;
  const char* name;
};

const json* Field(const json& run, const char* group, const char* name) {
  const auto g = run.find(group);
  if (g == run.end() || !g->is_object()) return nullptr;
  const auto f = g->find(name);
  return f == g->end() ? nullptr : &*f;
}

void Row(std::ostringstream& md, const std::string& label, const std::vector<std::string>& cells) {
  md << "| " << label;
  for (const std::string& c : cells) md << " | " << c;
  md << " |\n";
}

// More than this many seeds in a scenario: its run table has one row per run.
constexpr size_t kMaxSeedColumns = 4;

// Markdown of a table: a header row, a separator row and its rows.
void TableMarkdown(std::ostringstream& md, const SummaryTable& table) {
  const std::vector<std::string> rest(table.heads.begin() + 1, table.heads.end());
  Row(md, table.heads[0], rest);
  Row(md, "---", std::vector<std::string>(rest.size(), "---"));
  for (const std::vector<TableCell>& row : table.rows) {
    std::vector<std::string> cells;
    for (size_t k = 1; k < row.size(); ++k) cells.push_back(row[k].text);
    Row(md, row[0].text, cells);
  }
}

void VerdictsMarkdown(std::ostringstream& md, const json& stats) {
  md << "## Verdicts\n\n" << kVerdictsExplained << "\n\n";
  const std::vector<VerdictLine> lines = VerdictLines(stats);
  for (const VerdictLine& line : lines) {
    md << "- " << line.scenario << ", " << line.a << " vs " << line.b << ": ";
    if (line.verdict == "no difference shown") {
      md << line.verdict << ": ";
      for (size_t k = 0; k < line.metrics.size(); ++k) md << (k ? ", " : "") << line.metrics[k];
      md << "\n";
      continue;
    }
    md << line.metrics[0] << ": " << line.verdict << " (mean paired difference "
       << line.mean_diff.text << ", " << line.test << " p = " << line.p.text << ", P(" << line.a
       << " better) = " << line.p_better.text << ", " << line.seeds.text << " seeds)\n";
  }
  if (lines.empty()) md << "No two methods ran on the same seed.\n";
  md << "\n";
}

void PerMethodMarkdown(std::ostringstream& md, const json& stats) {
  md << "## Statistics per method\n\n" << kPerMethodExplained << "\n\n";
  for (const SummaryTable& table : PerMethodTables(stats)) {
    md << "### " << table.scenario << "\n\n";
    TableMarkdown(md, table);
    md << "\n";
  }
}

void PairedMarkdown(std::ostringstream& md, const json& stats) {
  const std::vector<SummaryTable> tables = PairedTables(stats);
  if (tables.empty()) return;
  md << "## Paired differences (A - B)\n\n" << kPairedExplained << "\n\n";
  for (const SummaryTable& table : tables) {
    md << "### " << table.scenario << "\n\n";
    TableMarkdown(md, table);
    md << "\n";
  }
}

// The run table of a scenario with many seeds: one row per run, by method then seed.
void TransposedRunsMarkdown(std::ostringstream& md, const std::string& scenario,
                            std::vector<const json*> runs) {
  std::map<std::string, size_t> method_rank;
  for (const json* r : runs)
    method_rank.emplace(r->at("method").get<std::string>(), method_rank.size());
  std::stable_sort(runs.begin(), runs.end(), [&](const json* x, const json* y) {
    const size_t mx = method_rank.at(x->at("method").get<std::string>());
    const size_t my = method_rank.at(y->at("method").get<std::string>());
    if (mx != my) return mx < my;
    return x->at("seed").get<uint64_t>() < y->at("seed").get<uint64_t>();
  });
  static const FieldSpec kColumns[] = {
      {"status", "outcome", "status"},
      {"time, s", "outcome", "time_s"},
      {"collisions", "outcome", "collisions"},
      {"wheel strikes", "outcome", "wheel_strikes"},
      {"hazard cells", "outcome", "hazard_cells_entered"},
      {"vibration rms", "outcome", "vibration_rms"},
      {"BARN", "outcome", "score"},
      {"AUC", "map_quality", "auc"},
      {"Spearman", "map_quality", "spearman"},
  };
  md << "## " << scenario << " (" << runs.size() << " runs, one row per run)\n\n";
  std::vector<std::string> heads = {"method", "seed"};
  for (const FieldSpec& c : kColumns) heads.push_back(c.label);
  Row(md, "scenario", heads);
  Row(md, "---", std::vector<std::string>(heads.size(), "---"));
  for (const json* r : runs) {
    std::vector<std::string> cells = {r->at("method").get<std::string>(),
                                      std::to_string(r->at("seed").get<uint64_t>())};
    for (const FieldSpec& c : kColumns) cells.push_back(CellText(Field(*r, c.group, c.name)));
    Row(md, scenario, cells);
  }
  md << "\n";

  const SummaryTable features = FeatureTable(runs);
  if (features.rows.empty()) return;
  md << "### " << scenario << ": features (score over the cells whose centre is inside)\n\n";
  TableMarkdown(md, features);
  md << "\n";
}

}  // namespace

std::string SummaryMarkdown(const json& summary) {
  // Scenarios in order of first appearance, each with its runs in order.
  std::vector<std::string> scenarios;
  std::map<std::string, std::vector<const json*>> runs_of;
  for (const json& run : summary.at("runs")) {
    const std::string s = run.at("scenario").get<std::string>();
    if (!runs_of.count(s)) scenarios.push_back(s);
    runs_of[s].push_back(&run);
  }
  static const FieldSpec kRows[] = {
      {"status", "outcome", "status"},
      {"reached goal", "outcome", "reached_goal"},
      {"time, s", "outcome", "time_s"},
      {"distance, m", "outcome", "distance_m"},
      {"mean speed, m/s", "outcome", "mean_speed"},
      {"collisions", "outcome", "collisions"},
      {"wheel strikes", "outcome", "wheel_strikes"},
      {"hazard cells entered", "outcome", "hazard_cells_entered"},
      {"max roll, deg", "outcome", "max_roll"},
      {"max pitch, deg", "outcome", "max_pitch"},
      {"vibration rms", "outcome", "vibration_rms"},
      {"score (BARN)", "outcome", "score"},
      {"map AUC", "map_quality", "auc"},
      {"map F1", "map_quality", "f1"},
      {"map Spearman", "map_quality", "spearman"},
      {"map known fraction", "map_quality", "known_fraction"},
  };

  std::ostringstream md;
  md << "# rover-bench summary\n\n";
  if (summary.contains("version")) md << "rover-bench " << CellText(&summary["version"]) << "\n\n";

  // Statistics first, when some method ran some scenario on several seeds.
  if (const json stats = TableStatistics(summary); !stats.is_null()) {
    VerdictsMarkdown(md, stats);
    PerMethodMarkdown(md, stats);
    PairedMarkdown(md, stats);
  }

  for (const std::string& s : scenarios) {
    const std::vector<const json*>& runs = runs_of[s];
    std::set<uint64_t> seeds;
    for (const json* r : runs) seeds.insert(r->at("seed").get<uint64_t>());
    if (seeds.size() > kMaxSeedColumns) {
      TransposedRunsMarkdown(md, s, runs);
      continue;
    }
    std::vector<std::string> heads;
    for (const json* r : runs) {
      std::string h = r->at("method").get<std::string>();
      if (seeds.size() > 1) h += " (seed " + std::to_string(r->at("seed").get<uint64_t>()) + ")";
      heads.push_back(h);
    }
    md << "## " << s;
    if (seeds.size() == 1) md << " (seed " << *seeds.begin() << ")";
    md << "\n\n";
    Row(md, "", heads);
    Row(md, "---", std::vector<std::string>(heads.size(), "---"));
    for (const FieldSpec& spec : kRows) {
      std::vector<std::string> cells;
      for (const json* r : runs) cells.push_back(CellText(Field(*r, spec.group, spec.name)));
      Row(md, spec.label, cells);
    }
    md << "\n";

    const std::vector<std::string> names = FeatureNames(runs);
    if (names.empty()) continue;
    std::vector<std::string> fheads = {"truth hazard fraction"};
    for (const std::string& h : heads) {
      fheads.push_back(h + " mean");
      fheads.push_back(h + " max");
    }
    md << "### " << s << ": features (score over the cells whose centre is inside)\n\n";
    Row(md, "feature", fheads);
    Row(md, "---", std::vector<std::string>(fheads.size(), "---"));
    for (const std::string& name : names) {
      const json* truth = nullptr;
      std::vector<std::string> cells = {""};
      for (const json* r : runs) {
        const json* f = Field(*r, "features", name.c_str());
        const json* mean = nullptr;
        const json* max = nullptr;
        if (f != nullptr && f->is_object()) {
          if (f->contains("mean_score")) mean = &(*f)["mean_score"];
          if (f->contains("max_score")) max = &(*f)["max_score"];
          if (truth == nullptr && f->contains("truth_hazard_fraction")) {
            truth = &(*f)["truth_hazard_fraction"];
          }
        }
        cells.push_back(CellText(mean));
        cells.push_back(CellText(max));
      }
      cells[0] = CellText(truth);
      Row(md, name, cells);
    }
    md << "\n";
  }

  // MuJoCo's warnings, which a run counts instead of printing (run.json's "mujoco" block).
  std::vector<std::string> warned;
  size_t recorded = 0;
  for (const json& run : summary.at("runs")) {
    const json* w = Field(run, "mujoco", "warnings");
    if (w == nullptr || !w->is_object()) continue;
    ++recorded;
    std::string kinds;
    for (const auto& [kind, n] : w->items()) {
      if (!n.is_number_integer() || n.get<int64_t>() <= 0) continue;
      kinds += (kinds.empty() ? "" : ", ") + kind + " x" + std::to_string(n.get<int64_t>());
    }
    if (kinds.empty()) continue;
    warned.push_back("- " + run.at("scenario").get<std::string>() + ", " +
                     run.at("method").get<std::string>() + ", seed " +
                     std::to_string(run.at("seed").get<uint64_t>()) + ": " + kinds + "\n");
  }
  md << "## MuJoCo warnings\n\n";
  const size_t runs = summary.at("runs").size();
  if (recorded < runs) {
    md << "Not recorded for " << runs - recorded << " of " << runs
       << " runs (run.json without a \"mujoco\" block: an older binary's).\n";
  }
  if (warned.empty() && recorded > 0) md << "None in any run that recorded them.\n";
  for (const std::string& line : warned) md << line;
  return md.str();
}

void WriteSummaryMarkdown(const fs::path& path, const json& summary) {
  std::ofstream out(path, std::ios::binary);
  out << SummaryMarkdown(summary);
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

}  // namespace rover::bench
