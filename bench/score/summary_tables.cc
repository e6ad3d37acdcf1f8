#include "rover/bench/score/summary_tables.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string_view>
#include <utility>

#include "rover/bench/score/statistics.h"

namespace rover::bench {
namespace {

using nlohmann::json;

const json* Key(const json& object, const char* name) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(name);
  return it == object.end() ? nullptr : &*it;
}

std::optional<double> NumberOf(const json* v) {
  if (v == nullptr || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

// A number with printf format `format`, "n/a" for missing or null.
TableCell Formatted(const json* v, const char* format) {
  if (v == nullptr || !v->is_number()) return {"n/a", std::nullopt};
  char buf[32];
  std::snprintf(buf, sizeof(buf), format, v->get<double>());
  return {buf, v->get<double>()};
}

// "point [lo, hi]" from a statistics entry; its value the point.
TableCell WithInterval(const json& entry, const char* point, const char* interval) {
  TableCell out = NumberCell(Key(entry, point));
  const json* ci = Key(entry, interval);
  if (ci != nullptr && ci->is_array() && ci->size() == 2) {
    out.text += " [" + CellText(&(*ci)[0]) + ", " + CellText(&(*ci)[1]) + "]";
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

TableCell MethodCell(const std::string& name) { return {name, std::nullopt, true}; }

}  // namespace

const char kVerdictsExplained[] =
    "Paired by seed: the differences A - B of the runs of both methods on the same seed (time "
    "only where both reached the goal). \"<method> better\" only where the 95% bootstrap "
    "interval of the mean paired difference excludes zero and the paired test agrees at p < "
    "0.05 (Wilcoxon signed-rank; McNemar's exact test for reached_goal; definitions: "
    "rover/bench/score/statistics.h); distance has no direction and gets no verdict.";
const char kPerMethodExplained[] =
    "Goal rate: k/n (Wilson 95% interval); each metric: mean [95% bootstrap interval] over the "
    "runs that have it (time only over the runs that reached the goal). \"all scenarios\" pools "
    "the scenarios, the bootstrap stratified by scenario.";
const char kPairedExplained[] =
    "Over the seeds both methods ran: mean and median of the differences [95% bootstrap "
    "interval], the two-sided Wilcoxon signed-rank p (McNemar's exact p too for reached goal), "
    "P(A better than B), the seeds needed to detect the mean difference with 80% power at alpha "
    "0.05.";

std::string CellText(const json* v) {
  if (v == nullptr || v->is_null()) return "n/a";
  if (v->is_string()) return v->get<std::string>();
  if (v->is_boolean()) return v->get<bool>() ? "yes" : "no";
  if (v->is_number_unsigned()) return std::to_string(v->get<uint64_t>());
  if (v->is_number_integer()) return std::to_string(v->get<int64_t>());
  if (v->is_number()) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.4g", v->get<double>());
    return buf;
  }
  std::string s = v->dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

TableCell NumberCell(const json* v) { return {CellText(v), NumberOf(v)}; }

json TableStatistics(const json& summary) {
  std::map<std::pair<std::string, std::string>, int> seeds_of;
  bool several = false;
  for (const json& run : summary.at("runs")) {
    const std::string scenario = run.at("scenario").get<std::string>();
    several |= ++seeds_of[{scenario, run.at("method").get<std::string>()}] >= 2;
  }
  if (!several) return nullptr;
  const json* attached = Key(summary, "statistics");
  return attached != nullptr && attached->is_object() ? *attached : SummaryStatistics(summary);
}

std::vector<VerdictLine> VerdictLines(const json& stats) {
  std::vector<VerdictLine> lines;
  for (const auto& [scenario, entries] : ByScenario(Key(stats, "paired"))) {
    for (const json* pair : entries) {
      const json* metrics = Key(*pair, "metrics");
      VerdictLine none;
      none.scenario = ScenarioLabel(scenario);
      none.a = Name(*pair, "a");
      none.b = Name(*pair, "b");
      none.verdict = "no difference shown";
      for (const Metric& m : Metrics()) {
        const json* e = metrics != nullptr ? Key(*metrics, m.name) : nullptr;
        const json* verdict = e != nullptr ? Key(*e, "verdict") : nullptr;
        if (verdict == nullptr || !verdict->is_string()) continue;
        if (*verdict == "no difference shown") {
          none.metrics.push_back(m.name);
          continue;
        }
        VerdictLine line = none;
        line.metrics = {m.name};
        line.verdict = verdict->get<std::string>();
        line.mean_diff = WithInterval(*e, "mean_diff", "mean_diff_ci");
        const bool mcnemar = Key(*e, "mcnemar_p") != nullptr;
        line.test = mcnemar ? "McNemar" : "Wilcoxon";
        line.p = Formatted(Key(*e, mcnemar ? "mcnemar_p" : "wilcoxon_p"), "%.2g");
        line.p_better = Formatted(Key(*e, "p_improvement"), "%.2f");
        line.seeds = NumberCell(Key(*e, "n"));
        lines.push_back(std::move(line));
      }
      if (!none.metrics.empty()) lines.push_back(std::move(none));
    }
  }
  return lines;
}

std::vector<SummaryTable> PerMethodTables(const json& stats) {
  std::vector<SummaryTable> tables;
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
    SummaryTable table{ScenarioLabel(scenario), {"method", "seeds", "goal rate"}, {}};
    for (const char* n : names) table.heads.push_back(MetricLabel(n));
    for (const json* e : entries) {
      const json* goal = Key(*e, "goal");
      TableCell rate{"n/a", std::nullopt};
      if (goal != nullptr) {
        rate = {CellText(Key(*goal, "k")) + "/" + CellText(Key(*goal, "n")),
                NumberOf(Key(*goal, "rate"))};
        const json* w = Key(*goal, "wilson");
        if (w != nullptr && w->is_array() && w->size() == 2) {
          rate.text += " (" + Formatted(&(*w)[0], "%.2f").text + "-" +
                       Formatted(&(*w)[1], "%.2f").text + ")";
        }
      }
      std::vector<TableCell> cells = {MethodCell(Name(*e, "method")), NumberCell(Key(*e, "n")),
                                      rate};
      const json* metrics = Key(*e, "metrics");
      for (const char* n : names) {
        const json* m = metrics != nullptr ? Key(*metrics, n) : nullptr;
        cells.push_back(m != nullptr ? WithInterval(*m, "mean", "mean_ci")
                                     : TableCell{"n/a", std::nullopt});
      }
      table.rows.push_back(std::move(cells));
    }
    tables.push_back(std::move(table));
  }
  return tables;
}

std::vector<SummaryTable> PairedTables(const json& stats) {
  std::vector<SummaryTable> tables;
  for (const auto& [scenario, entries] : ByScenario(Key(stats, "paired"))) {
    SummaryTable table{ScenarioLabel(scenario),
                       {"A vs B", "metric", "n", "mean diff [95%]", "median diff [95%]",
                        "Wilcoxon p", "P(A better)", "seeds needed", "verdict"},
                       {}};
    for (const json* pair : entries) {
      const std::string label = Name(*pair, "a") + " vs " + Name(*pair, "b");
      const json* metrics = Key(*pair, "metrics");
      for (const Metric& m : Metrics()) {
        const json* e = metrics != nullptr ? Key(*metrics, m.name) : nullptr;
        if (e == nullptr) continue;
        TableCell p = Formatted(Key(*e, "wilcoxon_p"), "%.2g");
        if (const json* mc = Key(*e, "mcnemar_p")) {
          p.text += " (McNemar " + Formatted(mc, "%.2g").text + ")";
        }
        const json* verdict = Key(*e, "verdict");
        table.rows.push_back({{label, std::nullopt},
                              {m.name, std::nullopt},
                              NumberCell(Key(*e, "n")),
                              WithInterval(*e, "mean_diff", "mean_diff_ci"),
                              WithInterval(*e, "median_diff", "median_diff_ci"),
                              p,
                              Formatted(Key(*e, "p_improvement"), "%.2f"),
                              NumberCell(Key(*e, "seeds_needed")),
                              {verdict != nullptr ? CellText(verdict) : "-", std::nullopt}});
      }
    }
    tables.push_back(std::move(table));
  }
  return tables;
}

std::vector<std::string> FeatureNames(const std::vector<const json*>& runs) {
  std::vector<std::string> names;
  std::set<std::string> named;
  for (const json* r : runs) {
    const json* f = Key(*r, "features");
    if (f == nullptr || !f->is_object()) continue;
    for (const auto& [name, v] : f->items()) {
      if (named.insert(name).second) names.push_back(name);
    }
  }
  return names;
}

SummaryTable FeatureTable(const std::vector<const json*>& runs) {
  const std::vector<std::string> names = FeatureNames(runs);
  SummaryTable table{"", {"method", "seed"}, {}};
  if (names.empty()) return table;
  for (const std::string& n : names) {
    table.heads.push_back(n + " truth hazard fraction");
    table.heads.push_back(n + " mean");
    table.heads.push_back(n + " max");
  }
  for (const json* r : runs) {
    std::vector<TableCell> cells = {MethodCell(r->at("method").get<std::string>()),
                                    NumberCell(Key(*r, "seed"))};
    const json* features = Key(*r, "features");
    for (const std::string& n : names) {
      const json* f = features != nullptr ? Key(*features, n.c_str()) : nullptr;
      const json* none = nullptr;
      cells.push_back(NumberCell(f != nullptr ? Key(*f, "truth_hazard_fraction") : none));
      cells.push_back(NumberCell(f != nullptr ? Key(*f, "mean_score") : none));
      cells.push_back(NumberCell(f != nullptr ? Key(*f, "max_score") : none));
    }
    table.rows.push_back(std::move(cells));
  }
  return table;
}

}  // namespace rover::bench
