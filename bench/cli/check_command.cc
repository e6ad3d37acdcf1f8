#include "rover/bench/cli/check_command.h"

#include <cmath>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "rover/bench/common/input_error.h"
#include "rover/bench/score/outcome.h"
#include "rover/bench/score/summary.h"

namespace rover::bench {
namespace {

using nlohmann::json;
using RunKey = std::tuple<std::string, std::string, uint64_t>;

RunKey KeyOf(const json& run) {
  return {run.at("scenario").get<std::string>(), run.at("method").get<std::string>(),
          run.at("seed").get<uint64_t>()};
}

std::string KeyName(const RunKey& k) {
  return std::get<0>(k) + "/" + std::get<1>(k) + "/" + std::to_string(std::get<2>(k));
}

std::string Number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// The run's AUC, or NaN when it has no map or its AUC is undefined (null).
double AucOf(const json& run) {
  const auto mq = run.find("map_quality");
  if (mq == run.end() || !mq->is_object()) return NAN;
  const auto auc = mq->find("auc");
  if (auc == mq->end() || !auc->is_number()) return NAN;
  return auc->get<double>();
}

void CompareRun(const std::string& name, const json& base, const json& cur, double time_tol,
                double auc_tol, std::vector<std::string>* out) {
  const json& b = base.at("outcome");
  const json& c = cur.at("outcome");
  const std::string b_status = b.at("status").get<std::string>();
  const std::string c_status = c.at("status").get<std::string>();
  if (RunStatusRank(*ParseRunStatus(c_status)) > RunStatusRank(*ParseRunStatus(b_status))) {
    out->push_back(name + ": status " + b_status + " -> " + c_status);
  }
  if (b.at("reached_goal").get<bool>() && !c.at("reached_goal").get<bool>()) {
    out->push_back(name + ": reached_goal true -> false");
  }
  for (const char* field : {"collisions", "wheel_strikes"}) {
    const int64_t bv = b.at(field).get<int64_t>(), cv = c.at(field).get<int64_t>();
    if (cv > bv) {
      out->push_back(name + ": " + field + " " + std::to_string(bv) + " -> " +
                     std::to_string(cv));
    }
  }
  const double bt = b.at("time_s").get<double>(), ct = c.at("time_s").get<double>();
  // Times compare only between two runs that reached the goal: the time of a run that was
  // stuck or timed out is when it gave up, so a run that now reaches the goal later than the
  // old one gave up is better, not slower (and a worse status is flagged above).
  const bool both_reached = b.at("reached_goal").get<bool>() && c.at("reached_goal").get<bool>();
  // A relative slack of 1e-12 keeps a change of exactly the tolerance (10 -> 11 s at 10 %) a
  // pass despite the rounding of bt * (1 + tol).
  if (both_reached && ct > bt * (1.0 + time_tol) + 1e-12 * std::abs(bt)) {
    const double pct = bt != 0.0 ? 100.0 * (ct - bt) / bt : INFINITY;
    out->push_back(name + ": time_s " + Number(bt) + " -> " + Number(ct) + " (+" + Number(pct) +
                   " %, tolerance " + Number(100.0 * time_tol) + " %)");
  }
  const double ba = AucOf(base), ca = AucOf(cur);
  if (!std::isnan(ba)) {
    if (std::isnan(ca)) {
      out->push_back(name + ": map_quality.auc " + Number(ba) + " -> null");
    } else if (ca < ba - auc_tol - 1e-12) {
      out->push_back(name + ": map_quality.auc " + Number(ba) + " -> " + Number(ca) + " (" +
                     Number(ca - ba) + ", tolerance " + Number(auc_tol) + ")");
    }
  }
}

}  // namespace

CheckResult CompareSummaries(const json& baseline, const json& current, double time_tolerance,
                             double auc_tolerance) {
  if (!(time_tolerance >= 0.0) || !std::isfinite(time_tolerance)) {
    throw std::invalid_argument("--time-tolerance " + Number(time_tolerance) +
                                ": expected a finite fraction >= 0, e.g. 0.1");
  }
  if (!(auc_tolerance >= 0.0) || !std::isfinite(auc_tolerance)) {
    throw std::invalid_argument("--auc-tolerance " + Number(auc_tolerance) +
                                ": expected a finite value >= 0, e.g. 0.02");
  }
  std::map<RunKey, const json*> current_runs;
  for (const json& run : current.at("runs")) current_runs[KeyOf(run)] = &run;
  std::map<RunKey, bool> in_baseline;

  CheckResult result;
  for (const json& base : baseline.at("runs")) {
    const RunKey key = KeyOf(base);
    in_baseline[key] = true;
    const auto it = current_runs.find(key);
    if (it == current_runs.end()) {
      result.regressions.push_back(KeyName(key) + ": run missing from current");
      continue;
    }
    ++result.compared;
    CompareRun(KeyName(key), base, *it->second, time_tolerance, auc_tolerance,
               &result.regressions);
  }
  for (const json& run : current.at("runs")) {
    const RunKey key = KeyOf(run);
    if (!in_baseline.count(key)) result.notes.push_back(KeyName(key) + ": new run (not in baseline)");
  }
  return result;
}

int RunCheck(const CheckOptions& o) {
  // Tolerances first: a bad flag is reported before any file is read.
  if (!(o.time_tolerance >= 0.0) || !std::isfinite(o.time_tolerance)) {
    throw InputError("--time-tolerance " + Number(o.time_tolerance) +
                     ": expected a finite fraction >= 0, e.g. 0.1");
  }
  if (!(o.auc_tolerance >= 0.0) || !std::isfinite(o.auc_tolerance)) {
    throw InputError("--auc-tolerance " + Number(o.auc_tolerance) +
                     ": expected a finite value >= 0, e.g. 0.02");
  }
  const json baseline = ReadSummary(o.baseline);
  const json current = ReadSummary(o.current);
  const CheckResult r = CompareSummaries(baseline, current, o.time_tolerance, o.auc_tolerance);
  for (const std::string& line : r.regressions) std::cout << "REGRESSION " << line << "\n";
  for (const std::string& line : r.notes) std::cout << "note: " << line << "\n";
  if (!r.regressions.empty()) {
    std::cout << r.regressions.size() << " regression(s) in " << o.current.string()
              << " against " << o.baseline.string() << "\n";
    return 1;
  }
  std::cout << "OK: " << r.compared << " run(s) compared, no regression (time tolerance "
            << Number(100.0 * o.time_tolerance) << " %, AUC tolerance "
            << Number(o.auc_tolerance) << ")\n";
  return 0;
}

}  // namespace rover::bench
