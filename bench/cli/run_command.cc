#include "bench/cli/run_command.h"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "bench/common/input_error.h"
#include "bench/common/output_dir.h"
#include "bench/report/map_image.h"
#include "bench/report/plots.h"
#include "bench/report/regions.h"
#include "bench/report/trajectory_image.h"
#include "bench/run/closed_loop.h"
#include "bench/score/features.h"
#include "bench/score/map_quality.h"
#include "bench/score/outcome.h"
#include "bench/score/summary.h"
#include "rover/bench/version.h"
#include "scenarios/scenario.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;


// One finished run and what it is scored by.
struct ScoredRun {
  RunRecord record;
  std::optional<MapQuality> quality;  // none for blind
  ordered_json json;                  // run.json
};

ScoredRun Score(const World& world, RunRecord rec) {
  ScoredRun run;
  const scenarios::Scenario& s = world.scenario;
  ordered_json j;
  j["scenario"] = rec.scenario;
  j["method"] = MethodName(rec.method);
  j["seed"] = rec.seed;
  j["version"] = ROVER_BENCH_VERSION;
  ordered_json o;
  o["status"] = std::string(RunStatusName(rec.status));
  o["reached_goal"] = rec.reached_goal;
  o["time_s"] = rec.time_s;
  o["distance_m"] = rec.distance_m;
  o["mean_speed"] = rec.mean_speed;
  o["collisions"] = rec.collisions;
  o["wheel_strikes"] = rec.wheel_strikes;
  o["hazard_cells_entered"] = rec.hazard_cells_entered;
  o["recoveries"] = rec.recoveries;
  o["max_roll"] = rec.max_roll_deg;
  o["max_pitch"] = rec.max_pitch_deg;
  o["vibration_rms"] = rec.vibration_rms;
  o["score"] = BarnScore(rec.reached_goal, rec.collisions, rec.time_s, rec.t_opt);
  o["t_opt"] = rec.t_opt;
  o["end_reason"] = rec.end_reason;
  if (s.localization.active()) {
    o["final_yaw_error"] = rec.final_yaw_error_deg;
    o["final_position_error_m"] = rec.final_position_error_m;
  }
  j["outcome"] = o;
  if (rec.score.values.size() > 0) {
    run.quality = EvaluateMap(rec.score, world.truth, rec.score_threshold);
    j["map_quality"] = MapQualityJson(*run.quality, rec.score_threshold, /*with_roc=*/false);
    j["features"] = FeatureScores(FeatureRegions(world.terrain), rec.score, world.truth);
  } else {
    j["map_quality"] = nullptr;
    j["features"] = ordered_json::object();
  }
  const LoopPerf& p = rec.perf;
  ordered_json perf;
  perf["sim_time_s"] = p.sim_time_s;
  perf["wall_time_s"] = p.wall_time_s;
  perf["realtime_factor"] = p.wall_time_s > 0 ? p.sim_time_s / p.wall_time_s : 0.0;
  perf["lidar_rays"] = p.lidar_rays;
  perf["lidar_rays_per_s"] = p.lidar_s > 0 ? static_cast<double>(p.lidar_rays) / p.lidar_s : 0.0;
  perf["map_points_per_s"] =
      p.map_ingest_s + p.map_update_s > 0
          ? static_cast<double>(p.map_points) / (p.map_ingest_s + p.map_update_s)
          : 0.0;
  perf["peak_rss_mb"] = p.peak_rss_mb;
  perf["physics_steps"] = p.physics_steps;
  perf["lidar_hits"] = p.lidar_hits;
  perf["map_points"] = p.map_points;
  perf["map_updates"] = p.map_updates;
  perf["plans"] = p.plans;
  perf["stages_s"] = {{"setup", p.setup_s},
                      {"physics", p.physics_s},
                      {"lidar", p.lidar_s},
                      {"lidar_wait", p.lidar_wait_s},
                      {"map_ingest", p.map_ingest_s},
                      {"map_update", p.map_update_s},
                      {"speed_map", p.speed_map_s},
                      {"planner", p.planner_s},
                      {"control", p.control_s - p.planner_s},
                      {"ground_truth", world.truth_wall_s}};
  j["perf"] = perf;
  j["scenario_expanded"] = scenarios::ExpandedJson(s);
  run.json = std::move(j);
  run.record = std::move(rec);
  return run;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

std::string TrajectoryCsv(const RunRecord& rec) {
  std::ostringstream s;
  s << std::setprecision(9);
  s << "t,x,y,z,roll,pitch,yaw,speed,commanded_speed,speed_limit\n";
  for (const TrajectoryRow& r : rec.trajectory) {
    s << r.t << ',' << r.x << ',' << r.y << ',' << r.z << ',' << r.roll << ',' << r.pitch << ','
      << r.yaw << ',' << r.speed << ',' << r.commanded_speed << ',' << r.speed_limit << '\n';
  }
  return s.str();
}

std::string EventsCsv(const RunRecord& rec) {
  std::ostringstream s;
  s << std::setprecision(9);
  s << "t,kind,x,y,what\n";
  for (const RunEvent& e : rec.events) {
    s << e.t << ',' << EventName(e.kind) << ',' << e.x << ',' << e.y << ",\"" << e.what << "\"\n";
  }
  return s.str();
}

PanelStyle MapStyle(const World& world, Method method) {
  PanelStyle style;
  const std::string& name = world.scenario.name;
  switch (method) {
    case Method::kRoughness:
      style.title = name + ": roughness (Loh et al.) after the run";
      style.kind = PanelKind::kRoughness;
      break;
    case Method::kPta:
      style.title = name + ": PTA after the run";
      style.kind = PanelKind::kPta;
      style.pta_threshold = 1.0 - world.scenario.pta.alpha;
      break;
    case Method::kOracle:
      style.title = name + ": oracle (ground-truth severity as roughness)";
      style.kind = PanelKind::kRoughness;
      break;
    case Method::kBlind:
      style.title = name + ": ground truth (blind uses no map)";
      style.kind = PanelKind::kTruthClass;
      break;
  }
  return style;
}

TrajectoryOverlay OverlayOf(const World& world, const RunRecord& rec) {
  const scenarios::Scenario& s = world.scenario;
  TrajectoryOverlay o;
  for (const TrajectoryRow& r : rec.trajectory) {
    o.samples.push_back({r.t, r.x, r.y, r.speed, r.commanded_speed});
  }
  for (const RunEvent& e : rec.events) {
    RunEventMark::Kind kind = RunEventMark::kCollision;
    switch (e.kind) {
      case EventKind::kCollision:
        kind = RunEventMark::kCollision;
        break;
      case EventKind::kWheelStrike:
        kind = RunEventMark::kWheelStrike;
        break;
      case EventKind::kHazardEntered:
        kind = RunEventMark::kHazardEntered;
        break;
      case EventKind::kRecovery:
        kind = RunEventMark::kRecovery;
        break;
    }
    o.events.push_back({e.x, e.y, kind});
  }
  for (const scenarios::Waypoint& w : s.mission.waypoints) o.waypoints.emplace_back(w.x, w.y);
  o.start = {s.rover.start_x, s.rover.start_y};
  o.goal_radius = s.mission.goal_radius;
  o.max_speed = s.rover.max_speed;
  o.planned_paths = rec.paths;
  return o;
}

// DIR/<method>/...: run.json, trajectory.csv, events.csv, the map and the trajectory pictures.
void WriteRunFiles(StagedOutput& out, const fs::path& dir, const World& world,
                   const ScoredRun& run) {
  const RunRecord& rec = run.record;
  const fs::path m = dir / MethodName(rec.method);
  WriteText(out.Path(m / "run.json"), run.json.dump(2) + "\n");
  WriteText(out.Path(m / "trajectory.csv"), TrajectoryCsv(rec));
  WriteText(out.Path(m / "events.csv"), EventsCsv(rec));
  const std::vector<Region> regions = FeatureRegions(world.terrain);
  const PanelStyle style = MapStyle(world, rec.method);
  const Raster& map = rec.score.values.size() > 0 ? rec.score : world.truth.terrain_class;
  if (rec.method != Method::kBlind) {
    PanelLayout layout;
    cv::Mat panel = RenderLayerPanel(map, style, &layout);
    DrawRegions(panel, layout, map, regions);
    const char* file = rec.method == Method::kPta      ? "pta.png"
                       : rec.method == Method::kOracle ? "oracle.png"
                                                       : "roughness.png";
    WritePng(out.Path(m / file), panel);
  }
  PanelStyle trajectory_style = style;
  trajectory_style.title = world.scenario.name + ": " + MethodName(rec.method) + ", " +
                           std::string(RunStatusName(rec.status)) + " (" + rec.end_reason + ")";
  WritePng(out.Path(m / "trajectory.png"),
           RenderTrajectoryPanel(map, trajectory_style, OverlayOf(world, rec)));
}

// DIR/truth.png, DIR/roc.png and DIR/speed.png for the runs of one scenario and seed.
void WriteComparisonFiles(StagedOutput& out, const fs::path& dir, const World& world,
                          const std::vector<const ScoredRun*>& runs) {
  PanelStyle truth_style;
  truth_style.title = world.scenario.name + ": ground truth (ALGORITHMS.md 8)";
  truth_style.kind = PanelKind::kTruthClass;
  PanelLayout layout;
  cv::Mat truth = RenderLayerPanel(world.truth.terrain_class, truth_style, &layout);
  DrawRegions(truth, layout, world.truth.terrain_class, FeatureRegions(world.terrain));
  WritePng(out.Path(dir / "truth.png"), truth);

  std::vector<PlotSeries> roc, speed;
  for (const ScoredRun* r : runs) {
    const std::string name = MethodName(r->record.method);
    if (r->quality && !r->quality->roc.fpr.empty()) {
      std::ostringstream label;
      label << name << " (AUC " << std::fixed << std::setprecision(3) << r->quality->auc << ")";
      roc.push_back({label.str(), r->quality->roc.fpr, r->quality->roc.tpr, MethodColor(name)});
    }
    PlotSeries actual{name, {}, {}, MethodColor(name)};
    double along = 0;
    for (size_t k = 0; k < r->record.trajectory.size(); ++k) {
      const TrajectoryRow& row = r->record.trajectory[k];
      if (k > 0) {
        const TrajectoryRow& prev = r->record.trajectory[k - 1];
        along += std::hypot(row.x - prev.x, row.y - prev.y);
      }
      actual.x.push_back(along);
      actual.y.push_back(row.speed);
    }
    if (!actual.x.empty()) speed.push_back(std::move(actual));
  }
  if (!roc.empty()) {
    WritePng(out.Path(dir / "roc.png"),
             RenderRocPlot(roc, world.scenario.name + ": hazard detection against ground truth"));
  }
  if (!speed.empty()) {
    PlotRange range;
    range.y_min = 0;
    range.y_max = world.scenario.rover.max_speed * 1.1;
    WritePng(out.Path(dir / "speed.png"),
             RenderLinePlot(speed, world.scenario.name + ": speed along the run",
                            "distance driven [m]", "speed [m/s]", range));
  }
}

bool Interactive(bool quiet) { return !quiet && isatty(STDERR_FILENO); }

// The runs to make: one World per (scenario file, seed, overrides), methods on it.
struct Task {
  size_t world = 0;
  Method method = Method::kRoughness;
};

// Runs the tasks `jobs` at a time; results in task order.
std::vector<ScoredRun> RunTasks(const std::vector<World>& worlds, const std::vector<Task>& tasks,
                                int jobs, bool quiet) {
  std::vector<std::optional<ScoredRun>> results(tasks.size());
  std::atomic<size_t> next{0};
  std::atomic<size_t> finished{0};
  std::mutex io;
  std::exception_ptr failure;
  const bool tty = Interactive(quiet);
  auto worker = [&]() {
    for (size_t k = next++; k < tasks.size(); k = next++) {
      try {
        const Task& task = tasks[k];
        const World& world = worlds[task.world];
        LoopOptions options;
        const std::string label =
            world.scenario.name + " " + MethodName(task.method) + " seed " +
            std::to_string(world.scenario.seed);
        if (tty && jobs == 1) {
          options.progress = [&io, label, &world](double t, double x, double y, double v) {
            std::lock_guard<std::mutex> lock(io);
            std::fprintf(stderr, "\r  %s: t %5.0f / %.0f s  x %7.1f  y %7.1f  v %4.2f m/s   ",
                         label.c_str(), t, world.scenario.mission.timeout, x, y, v);
          };
        }
        ScoredRun run = Score(world, RunClosedLoop(world, task.method, options));
        const size_t n = ++finished;
        if (!quiet) {
          std::lock_guard<std::mutex> lock(io);
          if (tty && jobs == 1) std::fprintf(stderr, "\r%-90s\r", "");
          const RunRecord& r = run.record;
          std::fprintf(stderr, "[%zu/%zu] %s: %s in %.1f s, %d collisions, %d strikes "
                       "(wall %.1f s, %.1fx real time)\n",
                       n, tasks.size(), label.c_str(), RunStatusName(r.status).data(), r.time_s,
                       r.collisions, r.wheel_strikes, r.perf.wall_time_s,
                       r.perf.wall_time_s > 0 ? r.perf.sim_time_s / r.perf.wall_time_s : 0.0);
        }
        results[k] = std::move(run);
      } catch (...) {
        std::lock_guard<std::mutex> lock(io);
        if (!failure) failure = std::current_exception();
        next = tasks.size();
      }
    }
  };
  std::vector<std::thread> threads;
  const int n = std::clamp(jobs, 1, static_cast<int>(std::max<size_t>(1, tasks.size())));
  for (int k = 1; k < n; ++k) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  std::vector<ScoredRun> out;
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

void CheckJobs(int jobs) {
  if (jobs < 1 || jobs > 64) {
    throw InputError("--jobs " + std::to_string(jobs) + ": expected 1 to 64");
  }
}

// Writes every run and the comparison files of each world, then summary.json / summary.md.
nlohmann::json WriteAll(StagedOutput& out, const std::vector<World>& worlds,
                        const std::vector<fs::path>& world_dirs, const std::vector<Task>& tasks,
                        const std::vector<ScoredRun>& runs) {
  std::vector<fs::path> run_files;
  for (size_t w = 0; w < worlds.size(); ++w) {
    std::vector<const ScoredRun*> of_world;
    for (size_t k = 0; k < tasks.size(); ++k) {
      if (tasks[k].world != w) continue;
      WriteRunFiles(out, world_dirs[w], worlds[w], runs[k]);
      run_files.push_back(out.StagedPath(world_dirs[w] / MethodName(runs[k].record.method) /
                                         "run.json"));
      of_world.push_back(&runs[k]);
    }
    WriteComparisonFiles(out, world_dirs[w], worlds[w], of_world);
  }
  nlohmann::json summary = SummaryFromRunFiles(run_files, out.StagedPath(""));
  WriteSummary(out.Path("summary.json"), summary);
  WriteSummaryMarkdown(out.Path("summary.md"), summary);
  return summary;
}

}  // namespace

int RunRun(const RunOptions& o) {
  if (o.out.empty()) throw InputError("run: --out DIR is required");
  CheckJobs(o.jobs);
  const std::vector<Method> methods = ParseMethods(o.methods);
  const scenarios::Scenario s = scenarios::LoadScenario(o.scenario, o.sets, o.seed);
  StagedOutput out(o.out);
  std::vector<World> worlds;
  worlds.emplace_back(s);
  std::vector<Task> tasks;
  for (Method m : methods) tasks.push_back({0, m});
  const std::vector<ScoredRun> runs = RunTasks(worlds, tasks, o.jobs, o.quiet);
  const nlohmann::json summary = WriteAll(out, worlds, {fs::path(".")}, tasks, runs);
  out.Commit();
  if (!o.quiet) std::cout << SummaryMarkdown(summary);
  return 0;
}

int RunSuite(const SuiteOptions& o) {
  if (o.out.empty()) throw InputError("suite: --out DIR is required");
  CheckJobs(o.jobs);
  const std::string file = o.suite.string();
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw InputError(file + ": cannot read the suite file");
  } catch (const YAML::Exception& e) {
    throw InputError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  auto fail = [&](const YAML::Node& n, const std::string& key, const std::string& expected) {
    const YAML::Mark mark = n.Mark();
    throw InputError(file + ":" + std::to_string(mark.line + 1) + ":" +
                     std::to_string(mark.column + 1) + ": " + key + ": expected " + expected);
  };
  std::vector<World> worlds;
  std::vector<fs::path> world_dirs;
  std::vector<Task> tasks;
  // A node of the wrong kind where a scalar is read (a list as a version, a mapping as a
  // method) surfaces as a YAML exception: bad input, named by its place.
  try {
    if (!doc.IsMap()) fail(doc, "suite", "a mapping with `runs`");
    for (const auto& kv : doc) {
      const std::string key = kv.first.as<std::string>();
      if (key != "version" && key != "name" && key != "description" && key != "runs") {
        fail(kv.first, key, "one of version, name, description, runs");
      }
    }
    if (doc["version"] && doc["version"].as<std::string>() != "1") {
      fail(doc["version"], "version", "1");
    }
    const YAML::Node runs_node = doc["runs"];
    if (!runs_node || !runs_node.IsSequence() || runs_node.size() == 0) {
      fail(runs_node ? runs_node : doc, "runs", "a non-empty list of {scenario, methods, seeds}");
    }
    const fs::path base = o.suite.parent_path();
    for (size_t k = 0; k < runs_node.size(); ++k) {
      const YAML::Node e = runs_node[k];
      const std::string where = "runs." + std::to_string(k);
      if (!e.IsMap()) fail(e, where, "a mapping {scenario, methods, seeds, set}");
      for (const auto& kv : e) {
        const std::string key = kv.first.as<std::string>();
        if (key != "scenario" && key != "methods" && key != "seeds" && key != "set") {
          fail(kv.first, where + "." + key, "one of scenario, methods, seeds, set");
        }
      }
      if (!e["scenario"] || !e["scenario"].IsScalar()) {
        fail(e, where + ".scenario", "a scenario file, relative to the suite file");
      }
      const fs::path scenario_file = base / e["scenario"].as<std::string>();
      std::string methods = "roughness,pta";
      if (const YAML::Node m = e["methods"]) {
        if (m.IsScalar()) {
          methods = m.as<std::string>();
        } else if (m.IsSequence()) {
          methods.clear();
          for (const YAML::Node& x : m) {
            methods += (methods.empty() ? "" : ",") + x.as<std::string>();
          }
        } else {
          fail(m, where + ".methods", "a method, a list of methods or all");
        }
      }
      std::vector<Method> method_list;
      try {
        method_list = ParseMethods(methods);
      } catch (const InputError& err) {
        throw InputError(file + ": " + where + ".methods: " + err.what());
      }
      std::vector<std::pair<std::string, std::string>> sets;
      if (const YAML::Node set = e["set"]) {
        if (!set.IsMap()) fail(set, where + ".set", "a mapping of dotted keys to values");
        for (const auto& kv : set) {
          YAML::Emitter em;
          em << YAML::Flow << kv.second;
          sets.emplace_back(kv.first.as<std::string>(), em.c_str());
        }
      }
      std::vector<std::optional<uint64_t>> seeds;
      if (const YAML::Node sn = e["seeds"]) {
        if (!sn.IsSequence() || sn.size() == 0) fail(sn, where + ".seeds", "a list of integers");
        for (const YAML::Node& x : sn) {
          try {
            seeds.emplace_back(x.as<uint64_t>());
          } catch (const YAML::Exception&) {
            fail(x, where + ".seeds", "an integer >= 0");
          }
        }
      } else {
        seeds.emplace_back(std::nullopt);
      }
      for (const std::optional<uint64_t>& seed : seeds) {
        worlds.emplace_back(scenarios::LoadScenario(scenario_file, sets, seed));
        const scenarios::Scenario& sc = worlds.back().scenario;
        fs::path dir = sc.name + "-seed" + std::to_string(sc.seed);
        for (const fs::path& other : world_dirs) {
          if (other == dir) {
            fail(e, where,
                 "runs of distinct (scenario, seed): " + dir.string() + " is listed twice");
          }
        }
        world_dirs.push_back(dir);
        for (Method m : method_list) tasks.push_back({worlds.size() - 1, m});
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": expected a suite of version 1 " +
                     "(runs of {scenario, methods, seeds, set}): " + e.msg);
  }
  StagedOutput out(o.out);
  const std::vector<ScoredRun> runs = RunTasks(worlds, tasks, o.jobs, o.quiet);
  const nlohmann::json summary = WriteAll(out, worlds, world_dirs, tasks, runs);
  out.Commit();
  if (!o.quiet) std::cout << SummaryMarkdown(summary);
  return 0;
}

}  // namespace rover::bench
