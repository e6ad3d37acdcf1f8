#include "rover/bench/cli/run_command.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>
#include <thread>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/interrupt.h"
#include "rover/bench/common/output_dir.h"
#include "rover/bench/common/suite_file.h"
#include "rover/bench/report/html_report.h"
#include "rover/bench/report/map_image.h"
#include "rover/bench/report/plots.h"
#include "rover/bench/report/regions.h"
#include "rover/bench/report/trajectory_image.h"
#include "rover/bench/run/closed_loop.h"
#include "rover/bench/run/run_video.h"
#include "rover/bench/score/features.h"
#include "rover/bench/score/map_quality.h"
#include "rover/bench/score/outcome.h"
#include "rover/bench/score/summary.h"
#include "rover/bench/version.h"
#include "rover/scenarios/scenario.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;


// One finished run and what it is scored by.
struct ScoredRun {
  RunRecord record;
  std::optional<MapQuality> quality;  // none for blind
  ordered_json json;                  // run.json
  std::string video;                  // the film's file name in the method's directory, if any
};

ScoredRun Score(const World& world, RunRecord rec) {
  ScoredRun run;
  const scenarios::Scenario& s = world.scenario;
  ordered_json j;
  j["scenario"] = rec.scenario;
  j["method"] = rec.method;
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
  ordered_json warnings = ordered_json::object();
  for (int k = 0; k < mjNWARNING; ++k) warnings[sim::WarningKey(k)] = rec.mujoco_warnings[k];
  j["mujoco"] = {{"warnings", warnings},
                 {"max_contacts", rec.max_contacts},
                 {"nconmax", rec.nconmax},
                 {"max_constraints", rec.max_constraints},
                 {"njmax", rec.njmax}};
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
  // CPU seconds: what the stages cost whatever else the machine was doing (LoopPerf).
  perf["cpu_s"] = {{"main_thread", p.main_cpu_s},   {"physics", p.physics_cpu_s},
                   {"lidar", p.lidar_cpu_s},        {"map_ingest", p.map_ingest_cpu_s},
                   {"map_update", p.map_update_cpu_s}, {"speed_map", p.speed_map_cpu_s},
                   {"planner", p.planner_cpu_s}};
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

PanelStyle MapStyle(const World& world, const MethodInfo& method) {
  PanelStyle style;
  const std::string& name = world.scenario.name;
  if (!method.has_map) {
    style.title = name + ": ground truth (" + method.name + " uses no map)";
    style.kind = PanelKind::kTruthClass;
    return style;
  }
  style.title = name + ": " + method.title + " after the run";
  style.kind =
      method.palette == ScorePalette::kThresholded ? PanelKind::kPta : PanelKind::kRoughness;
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

// DIR/<method>/...: trajectory.csv, events.csv, the map and the trajectory pictures (run.json
// is written by WriteWorld, last).
void WriteRunFiles(StagedOutput& out, const fs::path& dir, const World& world,
                   const ScoredRun& run) {
  const RunRecord& rec = run.record;
  const MethodInfo& method = *FindMethod(rec.method);
  const fs::path m = dir / rec.method;
  // The film is already in the staging folder (written as the run went): taken with the rest.
  if (!run.video.empty()) out.Path(m / run.video);
  WriteText(out.Path(m / "trajectory.csv"), TrajectoryCsv(rec));
  WriteText(out.Path(m / "events.csv"), EventsCsv(rec));
  const std::vector<Region> regions = FeatureRegions(world.terrain);
  PanelStyle style = MapStyle(world, method);
  style.pta_threshold = rec.score_threshold;
  const Raster& map = rec.score.values.size() > 0 ? rec.score : world.truth.terrain_class;
  if (method.has_map) {
    PanelLayout layout;
    cv::Mat panel = RenderLayerPanel(map, style, &layout);
    DrawRegions(panel, layout, map, regions);
    WritePng(out.Path(m / (rec.method + ".png")), panel);
  }
  PanelStyle trajectory_style = style;
  trajectory_style.title = world.scenario.name + ": " + rec.method + ", " +
                           std::string(RunStatusName(rec.status)) + " (" + rec.end_reason + ")";
  WritePng(out.Path(m / "trajectory.png"),
           RenderTrajectoryPanel(map, trajectory_style, OverlayOf(world, rec)));
}

// DIR/truth.png, DIR/roc.png and DIR/speed.png for the runs of one scenario and seed.
void WriteComparisonFiles(StagedOutput& out, const fs::path& dir, const World& world,
                          const std::vector<const ScoredRun*>& runs) {
  PanelStyle truth_style;
  truth_style.title = world.scenario.name + ": ground truth (docs/algorithms.md section 8)";
  truth_style.kind = PanelKind::kTruthClass;
  PanelLayout layout;
  cv::Mat truth = RenderLayerPanel(world.truth.terrain_class, truth_style, &layout);
  DrawRegions(truth, layout, world.truth.terrain_class, FeatureRegions(world.terrain));
  WritePng(out.Path(dir / "truth.png"), truth);

  std::vector<PlotSeries> roc, speed;
  for (const ScoredRun* r : runs) {
    const std::string& name = r->record.method;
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

// A world's files: every run's files and the comparison pictures, then the run.json files, so
// that once committed in staging order a run.json implies the rest of the world is in place.
void WriteWorld(StagedOutput& out, const fs::path& dir, const World& world,
                const std::vector<ScoredRun>& runs) {
  std::vector<const ScoredRun*> of_world;
  for (const ScoredRun& run : runs) {
    WriteRunFiles(out, dir, world, run);
    of_world.push_back(&run);
  }
  WriteComparisonFiles(out, dir, world, of_world);
  for (const ScoredRun& run : runs) {
    WriteText(out.Path(dir / run.record.method / "run.json"),
              run.json.dump(2) + "\n");
  }
}

bool Interactive(bool quiet) { return !quiet && isatty(STDERR_FILENO); }

// One world to run: its scenario, its directory (relative to --out) and its methods, and the
// suite_index of its first run (the task index in the whole, unsharded suite; the world's runs
// follow in method order).
struct WorldPlan {
  scenarios::Scenario scenario;
  fs::path dir;
  std::vector<const MethodInfo*> methods;
  size_t first_run = 0;
};

// Called with a world's runs (in method order) once the last of them is done, on the thread
// that finished it: calls for distinct worlds may overlap.
using WorldDone =
    std::function<void(const WorldPlan& plan, const World& world, std::vector<ScoredRun>& runs)>;

// Where a run's film goes (the method's directory in a staging folder), or empty for none.
// Called on the thread that runs it: calls may overlap.
using VideoDir = std::function<fs::path(const WorldPlan& plan, const MethodInfo& method)>;

// Runs the methods of every world, `jobs` runs at a time, in order. A world is built when its
// first run starts and dropped once `done` has had its runs, so memory follows the worlds in
// flight, not the suite. The first failure stops the taking of new runs and is rethrown after
// the runs in flight have ended (their worlds, if complete, still reach `done`).
void RunWorlds(const std::vector<WorldPlan>& plans, int jobs, bool quiet, const WorldDone& done,
               const VideoDir& video_dir = {}) {
  struct Task {
    size_t world = 0;
    size_t method = 0;
  };
  struct WorldState {
    std::once_flag built;
    std::unique_ptr<World> world;
    std::vector<std::optional<ScoredRun>> runs;
    std::atomic<size_t> left{0};
  };
  std::vector<Task> tasks;
  std::vector<WorldState> states(plans.size());
  for (size_t w = 0; w < plans.size(); ++w) {
    for (size_t m = 0; m < plans[w].methods.size(); ++m) tasks.push_back({w, m});
    states[w].runs.resize(plans[w].methods.size());
    states[w].left = plans[w].methods.size();
  }
  std::atomic<size_t> next{0};
  std::atomic<size_t> finished{0};
  std::mutex io;
  // Runs side by side share the cores: each casts its LiDAR on its share of them (at most the
  // default 2; the points are the same for any count), so that `jobs` runs do not put 3 x jobs
  // threads on the machine's cores.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int lidar_threads = std::clamp(cores / std::max(1, jobs), 1, LoopOptions().lidar_threads);
  std::exception_ptr failure;
  const bool tty = Interactive(quiet);
  auto worker = [&]() {
    for (size_t k = next++; k < tasks.size(); k = next++) {
      try {
        ThrowIfInterrupted("the runs in progress were stopped and are not written");
        const Task& task = tasks[k];
        const WorldPlan& plan = plans[task.world];
        WorldState& state = states[task.world];
        const MethodInfo& method = *plan.methods[task.method];
        std::call_once(state.built,
                       [&]() { state.world = std::make_unique<World>(plan.scenario); });
        ThrowIfInterrupted("the runs in progress were stopped and are not written");
        const World& world = *state.world;
        LoopOptions options;
        options.lidar_threads = lidar_threads;
        const std::string label =
            world.scenario.name + " " + method.name + " seed " +
            std::to_string(world.scenario.seed);
        if (tty && jobs == 1) {
          options.progress = [&io, label, &world](double t, double x, double y, double v) {
            std::lock_guard<std::mutex> lock(io);
            std::fprintf(stderr, "\r  %s: t %5.0f / %.0f s  x %7.1f  y %7.1f  v %4.2f m/s   ",
                         label.c_str(), t, world.scenario.mission.timeout, x, y, v);
          };
        }
        std::optional<RunVideo> video;
        if (video_dir) {
          const fs::path dir = video_dir(plan, method);
          if (!dir.empty()) {
            video.emplace(dir, method, world.box, world.scenario.map.cell_size,
                          1.0 / options.frame_period, label);
            options.observe_frame = [&video](const LoopFrame& f) { video->Frame(f); };
          }
        }
        ScoredRun run = Score(world, RunClosedLoop(world, method, options));
        if (video) run.video = video->Close();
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
        state.runs[task.method] = std::move(run);
        if (--state.left == 0) {  // the world's last run: every other one is stored
          std::vector<ScoredRun> runs;
          for (std::optional<ScoredRun>& r : state.runs) runs.push_back(std::move(*r));
          state.runs.clear();
          done(plan, world, runs);
          state.world.reset();
        }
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
}

void CheckJobs(int jobs) {
  if (jobs < 1 || jobs > 64) {
    throw InputError("--jobs " + std::to_string(jobs) + ": expected 1 to 64");
  }
}

// run.json with "suite_index" after "seed": the run's place in the whole, unsharded suite, by
// which `merge` puts the runs of several shards back in suite order.
ordered_json WithSuiteIndex(const ordered_json& run, size_t suite_index) {
  ordered_json j;
  for (const auto& [key, value] : run.items()) {
    j[key] = value;
    if (key == "seed") j["suite_index"] = suite_index;
  }
  return j;
}

// Whether --resume keeps the world: every method's run.json parses, is a valid run of this
// scenario, method and seed at this suite_index, made by this binary from the same expanded
// scenario, and the comparison pictures its runs call for are there. (run.json is committed
// last, so a complete one implies its run directory is complete.)
bool WorldComplete(const fs::path& out, const WorldPlan& plan) {
  const fs::path dir = out / plan.dir;
  if (!fs::is_regular_file(dir / "truth.png")) return false;
  const nlohmann::json expanded = scenarios::ExpandedJson(plan.scenario);
  bool roc = false, speed = false;
  for (size_t m = 0; m < plan.methods.size(); ++m) {
    const std::string& method = plan.methods[m]->name;
    nlohmann::json run;
    try {
      run = ReadRunFile(dir / method / "run.json");
    } catch (const InputError&) {
      return false;  // missing, cut short or not a run: to be run again
    }
    if (run["scenario"] != plan.scenario.name || run["method"] != method ||
        run["seed"] != plan.scenario.seed || run["version"] != ROVER_BENCH_VERSION ||
        run["suite_index"] != plan.first_run + m || run["scenario_expanded"] != expanded) {
      return false;
    }
    const nlohmann::json& quality = run["map_quality"];
    if (quality.is_object() && quality.contains("auc") && quality["auc"].is_number()) roc = true;
    if (run["outcome"]["status"] != "diverged") speed = true;
  }
  return (!roc || fs::is_regular_file(dir / "roc.png")) &&
         (!speed || fs::is_regular_file(dir / "speed.png"));
}

}  // namespace

Shard ParseShard(const std::string& text) {
  const auto bad = [&]() {
    return InputError("--shard " + text + ": expected I/N, whole numbers with 1 <= I <= N " +
                      "(run shard I of N), e.g. --shard 2/4");
  };
  const size_t slash = text.find('/');
  if (slash == std::string::npos) throw bad();
  const std::string parts[] = {text.substr(0, slash), text.substr(slash + 1)};
  int values[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const std::string& p = parts[k];
    if (p.empty() || p.size() > 6 ||
        !std::all_of(p.begin(), p.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      throw bad();
    }
    values[k] = std::stoi(p);
  }
  if (values[0] < 1 || values[0] > values[1]) throw bad();
  return {values[0], values[1]};
}

int RunRun(const RunOptions& o) {
  if (o.out.empty()) throw InputError("run: --out DIR is required");
  CheckJobs(o.jobs);
  const std::vector<WorldPlan> plans = {
      {scenarios::LoadScenario(o.scenario, o.sets, o.seed), ".", ParseMethods(o.methods), 0}};
  // All or nothing: the world is staged with the summary and committed with it.
  StagedOutput out(o.out);
  std::vector<fs::path> run_files;
  VideoDir video_dir;
  if (o.video) {
    video_dir = [&out](const WorldPlan& plan, const MethodInfo& method) {
      return out.StagedPath(plan.dir / method.name);
    };
  }
  RunWorlds(
      plans, o.jobs, o.quiet,
      [&](const WorldPlan& plan, const World& world, std::vector<ScoredRun>& runs) {
        WriteWorld(out, plan.dir, world, runs);
        for (const ScoredRun& run : runs) {
          run_files.push_back(out.StagedPath(plan.dir / run.record.method / "run.json"));
        }
      },
      video_dir);
  const nlohmann::json summary = SummaryFromRunFiles(run_files, out.StagedPath(""));
  WriteSummary(out.Path("summary.json"), summary);
  WriteSummaryMarkdown(out.Path("summary.md"), summary);
  if (!o.no_report) {
    WriteHtmlReport(out.Path("index.html"), summary, out.StagedPath(""), ReportTitle(o.out),
                    (o.out / "summary.json").string());
  }
  ThrowIfInterrupted("nothing was written");
  out.Commit();
  if (!o.quiet) std::cout << SummaryMarkdown(summary);
  return 0;
}

int RunSuite(const SuiteOptions& o) {
  const Shard shard = o.shard ? ParseShard(*o.shard) : Shard{};
  if (o.out.empty() && (!o.list || o.resume)) {
    throw InputError("suite: --out DIR is required");
  }
  CheckJobs(o.jobs);
  const std::string file = o.suite.string();
  std::vector<WorldPlan> plans;
  size_t suite_runs = 0;
  for (const SuiteEntry& e : ReadSuite(o.suite)) {
    std::vector<const MethodInfo*> method_list;
    try {
      method_list = ParseMethods(e.methods);
    } catch (const InputError& err) {
      throw InputError(file + ": " + e.key + ".methods: " + err.what());
    }
    for (const std::optional<uint64_t>& seed : e.seeds) {
      WorldPlan plan{scenarios::LoadScenario(e.scenario, e.sets, seed), {}, method_list,
                     suite_runs};
      plan.dir = plan.scenario.name + "-seed" + std::to_string(plan.scenario.seed);
      for (const WorldPlan& other : plans) {
        if (other.dir == plan.dir) {
          throw InputError(e.place + ": expected runs of distinct (scenario, seed): " +
                           plan.dir.string() + " is listed twice");
        }
      }
      suite_runs += method_list.size();
      plans.push_back(std::move(plan));
    }
  }

  // This machine's worlds, then those of them still to run.
  std::vector<WorldPlan> mine, to_run;
  for (size_t k = 0; k < plans.size(); ++k) {
    if (ShardOfWorld(k, shard.count) == shard.index) mine.push_back(plans[k]);
  }
  for (const WorldPlan& plan : mine) {
    if (!o.resume || !WorldComplete(o.out, plan)) to_run.push_back(plan);
  }
  if (o.list) {
    for (const WorldPlan& plan : to_run) std::cout << plan.dir.generic_string() << "\n";
    return 0;
  }
  if (!o.quiet && (shard.count > 1 || o.resume)) {
    size_t runs = 0;
    for (const WorldPlan& plan : to_run) runs += plan.methods.size();
    std::string line = "suite: ";
    if (shard.count > 1) line += "shard " + *o.shard + ": ";
    line += std::to_string(mine.size()) + " of " + std::to_string(plans.size()) + " worlds";
    if (o.resume) {
      line += ", " + std::to_string(mine.size() - to_run.size()) + " complete already (--resume)";
    }
    line += "; running " + std::to_string(to_run.size()) + " (" + std::to_string(runs) + " runs)";
    std::cerr << line << "\n";
  }

  // --resume takes the directory over: the staging folders of a killed command go (their
  // worlds never reached the directory).
  std::error_code ec;
  if (o.resume && fs::is_directory(o.out, ec)) StagedOutput::RemoveStaleStaging(o.out, true);
  // Each world is committed as soon as its runs are done, from its own staging folder, so a
  // failure later leaves the completed worlds in place and the interrupted ones not at all.
  StagedOutput out(o.out);  // the summary's staging folder, committed at the end
  std::mutex commit_mutex;
  bool first_commit = true;
  std::atomic<size_t> committed{0};
  try {
    RunWorlds(to_run, o.jobs, o.quiet,
              [&](const WorldPlan& plan, const World& world, std::vector<ScoredRun>& runs) {
                for (size_t m = 0; m < runs.size(); ++m) {
                  runs[m].json = WithSuiteIndex(runs[m].json, plan.first_run + m);
                }
                StagedOutput world_out(o.out, "world" + std::to_string(plan.first_run));
                WriteWorld(world_out, plan.dir, world, runs);
                {
                  // The directory is changing: the summary of an earlier suite no longer holds.
                  std::lock_guard<std::mutex> lock(commit_mutex);
                  if (first_commit) {
                    fs::remove(o.out / "summary.json");
                    fs::remove(o.out / "summary.md");
                    fs::remove(o.out / "index.html");
                    first_commit = false;
                  }
                }
                for (const MethodInfo* m : plan.methods) {
                  fs::remove(o.out / plan.dir / m->name / "run.json");
                }
                world_out.Commit();
                ++committed;
              });
  } catch (const Interrupted& e) {
    // The worlds committed so far stay; the summary is not written (it would not cover the
    // suite), so `suite --resume` is how it goes on.
    const size_t kept = mine.size() - to_run.size() + committed;
    throw Interrupted(e.signal(), std::string(e.what()) + "; " + std::to_string(kept) + " of " +
                                      std::to_string(mine.size()) + " worlds complete in " +
                                      o.out.string() + " (suite --resume continues)");
  }

  // The summary over every world of the shard, those of this command and those kept.
  std::vector<fs::path> run_files;
  for (const WorldPlan& plan : mine) {
    for (const MethodInfo* m : plan.methods) {
      run_files.push_back(o.out / plan.dir / m->name / "run.json");
    }
  }
  const nlohmann::json summary = SummaryFromRunFiles(run_files, o.out);
  WriteSummary(out.Path("summary.json"), summary);
  WriteSummaryMarkdown(out.Path("summary.md"), summary);
  if (!o.no_report) {
    WriteHtmlReport(out.Path("index.html"), summary, o.out, ReportTitle(o.out),
                    (o.out / "summary.json").string());
  }
  if (const int sig = PendingInterrupt(); sig != 0) {
    throw Interrupted(sig, "the summary was not written; the " + std::to_string(mine.size()) +
                               " worlds are complete in " + o.out.string() +
                               " (suite --resume writes it)");
  }
  out.Commit();
  if (!o.quiet) std::cout << SummaryMarkdown(summary);
  return 0;
}

}  // namespace rover::bench
