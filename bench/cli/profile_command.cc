#include "rover/bench/cli/profile_command.h"

#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rover/bench/common/format.h"
#include "rover/bench/common/input_error.h"
#include "rover/bench/score/summary.h"

namespace rover::bench {
namespace {

using nlohmann::json;

// perf.<name> of run `k` as a number; 0 when absent; InputError when of another type.
double Number(const json& perf, const std::string& name, size_t k) {
  const auto it = perf.find(name);
  if (it == perf.end() || it->is_null()) return 0.0;
  if (!it->is_number()) {
    throw InputError("runs[" + std::to_string(k) + "].perf." + name + ": expected a number");
  }
  return it->get<double>();
}

struct Totals {
  int runs = 0;
  double sim = 0, wall = 0, rays = 0, lidar_busy = 0, points = 0, map_s = 0, rss = 0;
  std::map<std::string, double> stage;
};

}  // namespace

std::string ProfileMarkdown(const json& summary) {
  std::vector<std::pair<std::string, std::string>> order;  // (scenario, method)
  std::map<std::pair<std::string, std::string>, Totals> totals;
  double all_wall = 0;
  int all_runs = 0;
  const json& runs = summary.at("runs");
  for (size_t k = 0; k < runs.size(); ++k) {
    const json& run = runs[k];
    const auto perf_it = run.find("perf");
    if (perf_it == run.end() || !perf_it->is_object()) continue;
    const json& perf = *perf_it;
    const std::pair<std::string, std::string> key{run.at("scenario").get<std::string>(),
                                                  run.at("method").get<std::string>()};
    if (!totals.count(key)) order.push_back(key);
    Totals& t = totals[key];
    ++t.runs;
    t.sim += Number(perf, "sim_time_s", k);
    t.wall += Number(perf, "wall_time_s", k);
    t.rays += Number(perf, "lidar_rays", k);
    t.points += Number(perf, "map_points", k);
    t.rss += Number(perf, "peak_rss_mb", k);
    const auto stages = perf.find("stages_s");
    if (stages != perf.end() && stages->is_object()) {
      for (const char* s : kProfileStages) t.stage[s] += Number(*stages, s, k);
      t.lidar_busy += Number(*stages, "lidar", k);
      t.map_s += Number(*stages, "map_ingest", k) + Number(*stages, "map_update", k);
    }
    all_wall += Number(perf, "wall_time_s", k);
    ++all_runs;
  }
  std::ostringstream md;
  md << "# rover-bench profile\n\n";
  if (all_runs == 0) {
    md << "No run has a perf block.\n";
    return md.str();
  }
  md << "Seconds of wall time per run (means), by stage. `lidar` is the casting threads' busy "
        "time, beside the main thread; the other stages are the main thread's.\n\n";
  md << "| scenario | method | runs | sim s | wall s | real-time factor";
  for (const char* s : kProfileStages) md << " | " << s;
  md << " | rays/s (busy) | map points/s | peak RSS MB |\n|---|---|---|---|---|---";
  for (size_t k = 0; k < std::size(kProfileStages) + 3; ++k) md << "|---";
  md << "|\n";
  for (const auto& key : order) {
    const Totals& t = totals.at(key);
    const double n = t.runs;
    md << "| " << key.first << " | " << key.second << " | " << t.runs << " | "
       << Fixed(t.sim / n, 1) << " | " << Fixed(t.wall / n, 2) << " | "
       << (t.wall > 0 ? Fixed(t.sim / t.wall, 2) : std::string("n/a"));
    for (const char* s : kProfileStages) md << " | " << Fixed(t.stage.at(s) / n, 2);
    md << " | " << (t.lidar_busy > 0 ? Fixed(t.rays / t.lidar_busy / 1e6, 2) + " M" : "n/a")
       << " | " << (t.map_s > 0 ? Fixed(t.points / t.map_s / 1e6, 2) + " M" : "n/a") << " | "
       << Fixed(t.rss / n, 0) << " |\n";
  }
  md << "\n" << all_runs << " runs, " << Fixed(all_wall, 1)
     << " s of run wall time in all (a suite with --jobs N takes about 1/N of it).\n";
  return md.str();
}

int RunProfile(const ProfileOptions& o) {
  std::filesystem::path file = o.summary;
  if (std::filesystem::is_directory(file)) file /= "summary.json";
  const json summary = ReadSummary(file);
  try {
    std::cout << ProfileMarkdown(summary);
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
  return 0;
}

}  // namespace rover::bench
