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

// The names of the runs' features, in order of first appearance over the runs.
std::vector<std::string> FeatureNames(const std::vector<const json*>& runs) {
  std::vector<std::string> names;
  std::set<std::string> named;
  for (const json* r : runs) {
    const auto f = r->find("features");
    if (f == r->end() || !f->is_object()) continue;
    for (const auto& [name, v] : f->items()) {
      if (named.insert(name).second) names.push_back(name);
    }
  }
  return names;
}

// A field of a run shown in a table: its label, and where it is in the run (group.name).
struct FieldSpec {
  const char* label;
  const char* group;
  const char* name;
};

// A table cell: "n/a" for missing or null, integers as they are, other numbers to 4
// significant digits.
std::string Cell(const json* v) {
  if (v == nullptr || v->is_null()) return "n/a";
  if (v->is_string()) return v->get<std::string>();
  if (v->is_boolean()) return v->get<bool>() ? "yes" : "no";
  if (v->is_number_integer()) return std::to_string(v->get<int64_t>());
  if (v->is_number()) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.4g", v->get<double>());
    return buf;
  }
  return Found(*v);
}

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

const json* Key(const json& object, const char* name) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(name);
  return it == object.end() ? nullptr : &*it;
}

// A number with printf format `format`, "n/a" for missing or null.
std::string Formatted(const json* v, const char* format) {
  if (v == nullptr || !v->is_number()) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof(buf), format, v->get<double>());
  return buf;
}

// "point [lo, hi]" from a statistics entry.
std::string WithInterval(const json& entry, const char* point, const std::string& interval) {
  std::string out = Cell(Key(entry, point));
  const json* ci = Key(entry, interval.c_str());
  if (ci != nullptr && ci->is_array() && ci->size() == 2) {
    out += " [" + Cell(&(*ci)[0]) + ", " + Cell(&(*ci)[1]) + "]";
  }
  return out;
}

std::string ScenarioLabel(const std::string& scenario) {
  return scenario == "all" ? "all scenarios" : scenario;
}

// The short column label of a statistics metric.
const char* MetricLabel(std::string_view name) {
  static const std::pair<const char*, const char*> kLabels[] = {
      {"reached_goal", "reached goal"},
      {"time_s", "time, s (goal runs)"},
      {"distance_m", "distance, m"},
      {"collisions", "collisions"},
      {"wheel_strikes", "wheel strikes"},
      {"hazard_cells_entered", "hazard cells"},
      {"vibration_rms", "vibration rms"},
      {"recoveries", "recoveries"},
      {"score", "BARN"},
      {"map_quality.auc", "AUC"},
      {"map_quality.spearman", "Spearman"},
  };
  for (const auto& [n, label] : kLabels) {
    if (name == n) return label;
  }
  return "?";
}

// The entries of a statistics list grouped by scenario, in order of appearance.
std::vector<std::pair<std::string, std::vector<const json*>>> ByScenario(const json* list) {
  std::vector<std::pair<std::string, std::vector<const json*>>> groups;
  if (list == nullptr || !list->is_array()) return groups;
  for (const json& e : *list) {
    const json* s = Key(e, "scenario");
    if (s == nullptr || !s->is_string()) continue;
    const std::string name = s->get<std::string>();
    if (groups.empty() || groups.back().first != name) groups.push_back({name, {}});
    groups.back().second.push_back(&e);
  }
  return groups;
}

std::string Name(const json& entry, const char* key) {
  const json* v = Key(entry, key);
  return v != nullptr && v->is_string() ? v->get<std::string>() : "?";
}

void VerdictsMarkdown(std::ostringstream& md, const json& stats) {
  md << "## Verdicts\n\n"
     << "Paired by seed: the differences A - B of the runs of both methods on the same seed "
        "(time only where both reached the goal). \"<method> better\" only where the 95% "
        "bootstrap interval of the mean paired difference excludes zero and the paired test "
        "agrees at p < 0.05 (Wilcoxon signed-rank; McNemar's exact test for reached_goal; "
        "definitions: rover/bench/score/statistics.h); distance has no direction and gets no "
        "verdict.\n\n";
  bool any = false;
  for (const auto& [scenario, entries] : ByScenario(Key(stats, "paired"))) {
    for (const json* pair : entries) {
      const std::string a = Name(*pair, "a"), b = Name(*pair, "b");
      const std::string head = "- " + ScenarioLabel(scenario) + ", " + a + " vs " + b + ": ";
      const json* metrics = Key(*pair, "metrics");
      std::vector<std::string> none;
      for (const Metric& m : Metrics()) {
        const json* e = metrics != nullptr ? Key(*metrics, m.name) : nullptr;
        const json* verdict = e != nullptr ? Key(*e, "verdict") : nullptr;
        if (verdict == nullptr || !verdict->is_string()) continue;
        any = true;
        if (*verdict == "no difference shown") {
          none.push_back(m.name);
          continue;
        }
        md << head << m.name << ": " << verdict->get<std::string>() << " (mean paired difference "
           << WithInterval(*e, "mean_diff", "mean_diff_ci")
           << (Key(*e, "mcnemar_p") != nullptr
                   ? ", McNemar p = " + Formatted(Key(*e, "mcnemar_p"), "%.2g")
                   : ", Wilcoxon p = " + Formatted(Key(*e, "wilcoxon_p"), "%.2g"))
           << ", P(" << a
           << " better) = " << Formatted(Key(*e, "p_improvement"), "%.2f") << ", "
           << Cell(Key(*e, "n")) << " seeds)\n";
      }
      if (!none.empty()) {
        md << head << "no difference shown: ";
        for (size_t k = 0; k < none.size(); ++k) md << (k ? ", " : "") << none[k];
        md << "\n";
      }
    }
  }
  if (!any) md << "No two methods ran on the same seed.\n";
  md << "\n";
}

void PerMethodMarkdown(std::ostringstream& md, const json& stats) {
  md << "## Statistics per method\n\n"
     << "Goal rate: k/n (Wilson 95% interval); each metric: mean [95% bootstrap interval] over "
        "the runs that have it (time only over the runs that reached the goal). \"all "
        "scenarios\" pools the scenarios, the bootstrap stratified by scenario.\n\n";
  for (const auto& [scenario, entries] : ByScenario(Key(stats, "per_method"))) {
    std::vector<const char*> names;  // the metrics any method of the scenario has
    for (const Metric& m : Metrics()) {
      for (const json* e : entries) {
        const json* metrics = Key(*e, "metrics");
        if (metrics != nullptr && Key(*metrics, m.name) != nullptr) {
          names.push_back(m.name);
          break;
        }
      }
    }
    std::vector<std::string> heads = {"seeds", "goal rate"};
    for (const char* n : names) heads.push_back(MetricLabel(n));
    md << "### " << ScenarioLabel(scenario) << "\n\n";
    Row(md, "method", heads);
    Row(md, "---", std::vector<std::string>(heads.size(), "---"));
    for (const json* e : entries) {
      const json* goal = Key(*e, "goal");
      std::string rate = "n/a";
      if (goal != nullptr) {
        rate = Cell(Key(*goal, "k")) + "/" + Cell(Key(*goal, "n"));
        const json* w = Key(*goal, "wilson");
        if (w != nullptr && w->is_array() && w->size() == 2) {
          rate += " (" + Formatted(&(*w)[0], "%.2f") + "-" + Formatted(&(*w)[1], "%.2f") + ")";
        }
      }
      std::vector<std::string> cells = {Cell(Key(*e, "n")), rate};
      const json* metrics = Key(*e, "metrics");
      for (const char* n : names) {
        const json* m = metrics != nullptr ? Key(*metrics, n) : nullptr;
        cells.push_back(m != nullptr ? WithInterval(*m, "mean", "mean_ci") : "n/a");
      }
      Row(md, Name(*e, "method"), cells);
    }
    md << "\n";
  }
}

void PairedMarkdown(std::ostringstream& md, const json& stats) {
  const auto groups = ByScenario(Key(stats, "paired"));
  if (groups.empty()) return;
  md << "## Paired differences (A - B)\n\n"
     << "Over the seeds both methods ran: mean and median of the differences [95% bootstrap "
        "interval], the two-sided Wilcoxon signed-rank p (McNemar's exact p too for reached "
        "goal), P(A better than B), the seeds needed to detect the mean difference with 80% "
        "power at alpha 0.05.\n\n";
  const std::vector<std::string> heads = {
      "metric",     "n",           "mean diff [95%]", "median diff [95%]",
      "Wilcoxon p", "P(A better)", "seeds needed",    "verdict"};
  for (const auto& [scenario, entries] : groups) {
    md << "### " << ScenarioLabel(scenario) << "\n\n";
    Row(md, "A vs B", heads);
    Row(md, "---", std::vector<std::string>(heads.size(), "---"));
    for (const json* pair : entries) {
      const std::string label = Name(*pair, "a") + " vs " + Name(*pair, "b");
      const json* metrics = Key(*pair, "metrics");
      for (const Metric& m : Metrics()) {
        const json* e = metrics != nullptr ? Key(*metrics, m.name) : nullptr;
        if (e == nullptr) continue;
        std::string p = Formatted(Key(*e, "wilcoxon_p"), "%.2g");
        if (const json* mc = Key(*e, "mcnemar_p")) p += " (McNemar " + Formatted(mc, "%.2g") + ")";
        const json* verdict = Key(*e, "verdict");
        Row(md, label,
            {m.name, Cell(Key(*e, "n")), WithInterval(*e, "mean_diff", "mean_diff_ci"),
             WithInterval(*e, "median_diff", "median_diff_ci"), p,
             Formatted(Key(*e, "p_improvement"), "%.2f"), Cell(Key(*e, "seeds_needed")),
             verdict != nullptr ? Cell(verdict) : "-"});
      }
    }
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
    for (const FieldSpec& c : kColumns) cells.push_back(Cell(Field(*r, c.group, c.name)));
    Row(md, scenario, cells);
  }
  md << "\n";

  const std::vector<std::string> names = FeatureNames(runs);
  if (names.empty()) return;
  md << "### " << scenario << ": features (score over the cells whose centre is inside)\n\n";
  std::vector<std::string> fheads = {"seed"};
  for (const std::string& n : names) {
    fheads.push_back(n + " truth hazard fraction");
    fheads.push_back(n + " mean");
    fheads.push_back(n + " max");
  }
  Row(md, "method", fheads);
  Row(md, "---", std::vector<std::string>(fheads.size(), "---"));
  for (const json* r : runs) {
    std::vector<std::string> cells = {std::to_string(r->at("seed").get<uint64_t>())};
    for (const std::string& n : names) {
      const json* f = Field(*r, "features", n.c_str());
      const json* no = nullptr;
      cells.push_back(Cell(f != nullptr ? Key(*f, "truth_hazard_fraction") : no));
      cells.push_back(Cell(f != nullptr ? Key(*f, "mean_score") : no));
      cells.push_back(Cell(f != nullptr ? Key(*f, "max_score") : no));
    }
    Row(md, r->at("method").get<std::string>(), cells);
  }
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
  if (summary.contains("version")) md << "rover-bench " << Cell(&summary["version"]) << "\n\n";

  // Statistics first, when some method ran some scenario on several seeds.
  std::map<std::pair<std::string, std::string>, int> seeds_of;
  bool several = false;
  for (const json& run : summary.at("runs")) {
    const std::string scenario = run.at("scenario").get<std::string>();
    several |= ++seeds_of[{scenario, run.at("method").get<std::string>()}] >= 2;
  }
  if (several) {
    const json* attached = Key(summary, "statistics");
    const json stats =
        attached != nullptr && attached->is_object() ? *attached : SummaryStatistics(summary);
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
      for (const json* r : runs) cells.push_back(Cell(Field(*r, spec.group, spec.name)));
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
        cells.push_back(Cell(mean));
        cells.push_back(Cell(max));
      }
      cells[0] = Cell(truth);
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
