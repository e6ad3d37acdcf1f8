// rover-bench: the command line of the bench (docs/cli.md). Exit codes: 0 done, 1 regression
// found (check), 2 bad input, 3 internal failure.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <unistd.h>

#include "rover/bench/cli/check_command.h"
#include "rover/bench/cli/map_command.h"
#include "rover/bench/cli/merge_command.h"
#include "rover/bench/cli/profile_command.h"
#include "rover/bench/cli/report_command.h"
#include "rover/bench/cli/run_command.h"
#include "rover/bench/cli/scan_command.h"
#include "rover/bench/cli/scene_command.h"
#include "rover/bench/cli/terrain_command.h"
#include "rover/bench/common/input_error.h"
#include "rover/bench/common/interrupt.h"
#include "rover/bench/version.h"
#include "rover/core/terrain_method.h"

namespace {

// "roughness, pta, ...": the registered methods, for --help.
std::string MethodList() {
  std::string s;
  for (const rover::MethodInfo* m : rover::RegisteredMethods()) {
    s += (s.empty() ? "" : ", ") + m->name;
  }
  return s;
}

// KEY=VALUE of --set.
std::pair<std::string, std::string> SplitSetting(const std::string& s) {
  const size_t eq = s.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw rover::bench::InputError("--set " + s + ": expected KEY=VALUE, e.g. map.K=2");
  }
  return {s.substr(0, eq), s.substr(eq + 1)};
}

// The arguments every scenario subcommand shares: the file, --set overrides and --seed.
struct ScenarioArgs {
  std::vector<std::string> sets;
  uint64_t seed = 0;
  CLI::Option* seed_option = nullptr;
};

void AddScenarioOptions(CLI::App* cmd, std::filesystem::path* scenario, ScenarioArgs* args) {
  cmd->add_option("scenario", *scenario, "scenario file (YAML)")->required();
  cmd->add_option("--set", args->sets,
                  "KEY=VALUE: override any scenario key by its dotted path, e.g. "
                  "--set terrain.size=[20,20]");
  // Digits only: CLI11 alone reads "-1" as 2^64 - 1.
  const CLI::Validator digits(
      [](std::string& text) {
        const bool ok = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
          return c >= '0' && c <= '9';
        });
        return ok ? std::string() : "expected an integer in [0, 2^64 - 1], found '" + text + "'";
      },
      "UINT");
  args->seed_option =
      cmd->add_option("--seed", args->seed, "overrides the scenario's seed")->check(digits);
}

// Moves the parsed --set and --seed into a subcommand's options.
template <typename Options>
void TakeScenarioArgs(const ScenarioArgs& args, Options* options) {
  for (const std::string& s : args.sets) options->sets.push_back(SplitSetting(s));
  if (args.seed_option->count() > 0) options->seed = args.seed;
}

}  // namespace

int main(int argc, char** argv) {
  std::string command_line;
  for (int k = 0; k < argc; ++k) command_line += (k ? " " : "") + std::string(argv[k]);

  CLI::App app{"rover-bench: simulation-in-the-loop test bench for rover terrain assessment "
               "(roughness map of Loh et al. vs PTA)"};
  app.set_version_flag("--version", std::string(ROVER_BENCH_VERSION));
  app.require_subcommand(1);

  rover::bench::MapOptions map;
  std::vector<std::string> map_sets;
  double cell = 0.0;
  CLI::App* map_cmd = app.add_subcommand(
      "map", "The terrain methods' maps (default roughness and PTA) of a DEM or a point cloud, "
             "offline (no simulator)");
  auto* dem_opt = map_cmd->add_option("--dem", map.dem,
                                      "DEM: any raster GDAL reads, one band of heights "
                                      "(GeoTIFF, PNG, PDS3, PDS4, ISIS3 cube, ...): 16-bit "
                                      "counts (height = value * z-scale + z-offset) or floats "
                                      "in metres; north-up; where the file says where its "
                                      "pixels are, there, else its lower-left corner at the "
                                      "world origin");
  map_cmd->add_option("--resolution", map.resolution,
                      "DEM pixel spacing, m: required for a DEM without georeferencing, and "
                      "must agree with one that has it")
      ->needs(dem_opt);
  auto* z_scale_opt = map_cmd->add_option("--z-scale", map.z_scale,
                                          "m per DEM count (16-bit DEMs without units)")
      ->default_val(0.001)->needs(dem_opt);
  auto* z_offset_opt = map_cmd->add_option("--z-offset", map.z_offset,
                                           "m added to every height (16-bit DEMs without units)")
      ->default_val(0.0)->needs(dem_opt);
  auto* points_opt = map_cmd->add_option("--points", map.points,
                                         "point cloud: PCD (ascii, binary, binary_compressed), "
                                         "PLY (ascii, binary), or text 'x y z [t]' per line");
  dem_opt->excludes(points_opt);
  auto* cell_opt = map_cmd->add_option("--cell", cell, "cell size, m (default 0.2)");
  map_cmd->add_option("--method", map.methods,
                      "the maps to build, of those that need no simulator (" + MethodList() +
                          "): a comma-separated list (default roughness,pta)");
  map_cmd->add_option("--set", map_sets,
                      "KEY=VALUE: any parameter, map.<name>, pta.<name> or a method's own "
                      "section, e.g. --set map.K=2 --set pta.delta=0.25");
  map_cmd->add_option("--layers", map.layers,
                      "extra layers to write: 'all', NAME, METHOD.NAME or METHOD.all; the first "
                      "method's go to layers/NAME.tif, the others' to layers/METHOD.NAME.tif "
                      "(roughness: s_center, plane_height, normal_z, coverage, slope, ...)")
      ->delimiter(',');
  map_cmd->add_option("--features", map.features,
                      "JSON of named regions to label on the pictures and score in map.json");
  map_cmd->add_option("--out", map.out, "output directory")->required();
  map_cmd->add_flag("--quiet", map.quiet, "print nothing on success");

  rover::bench::SceneOptions scene;
  ScenarioArgs scene_args;
  CLI::App* scene_cmd = app.add_subcommand(
      "scene", "The MuJoCo world of a scenario as files: scene.xml (MJCF), its heightfield, "
               "scene.json; opens in mujoco-simulate");
  AddScenarioOptions(scene_cmd, &scene.scenario, &scene_args);
  scene_cmd->add_option("--hfield-resolution", scene.hfield_resolution,
                        "physics heightfield vertex spacing, m (default: terrain.resolution)");
  scene_cmd->add_option("--out", scene.out, "output directory")->required();
  scene_cmd->add_flag("--quiet", scene.quiet, "print nothing on success");

  rover::bench::TerrainOptions terrain;
  ScenarioArgs terrain_args;
  CLI::App* terrain_cmd = app.add_subcommand(
      "terrain", "A scenario's terrain before any run: terrain.png (shaded relief, features "
                 "labelled), truth.png / truth.tif (ground truth per map cell), terrain.json");
  AddScenarioOptions(terrain_cmd, &terrain.scenario, &terrain_args);
  terrain_cmd->add_option("--out", terrain.out, "output directory")->required();
  terrain_cmd->add_flag("--quiet", terrain.quiet, "print nothing on success");

  rover::bench::RunOptions run;
  ScenarioArgs run_args;
  CLI::App* run_cmd = app.add_subcommand(
      "run", "The closed loop, once per method: run.json, trajectory.csv and pictures per "
             "method, truth.png, roc.png, speed.png, summary.json, summary.md and index.html");
  AddScenarioOptions(run_cmd, &run.scenario, &run_args);
  run_cmd->add_option("--method", run.methods,
                      MethodList() + ", a comma-separated list, or all (default roughness,pta)");
  run_cmd->add_option("--out", run.out, "output directory")->required();
  run_cmd->add_option("--jobs", run.jobs, "methods run at once (default 1)");
  run_cmd->add_flag("--video", run.video,
                    "also film each method's run: <method>/run.mp4 (H.264; run.webm, VP9, where "
                    "H.264 cannot be encoded), the map as it builds, the last revolution's "
                    "points, the rover and its plan, 10 frames per simulated second");
  run_cmd->add_flag("--quiet", run.quiet, "no progress and no table");
  run_cmd->add_flag("--no-report", run.no_report, "do not write index.html");

  rover::bench::SuiteOptions suite;
  CLI::App* suite_cmd = app.add_subcommand(
      "suite", "Every (scenario, method, seed) a suite file lists: one run directory each, "
               "summary.json, summary.md and index.html (the report)");
  suite_cmd->add_option("suite", suite.suite, "suite file (YAML)")->required();
  suite_cmd->add_option("--out", suite.out, "output directory (required unless --list)");
  suite_cmd->add_option("--jobs", suite.jobs, "runs at once (default 1)");
  suite_cmd->add_flag("--quiet", suite.quiet, "no progress and no table");
  suite_cmd->add_flag("--no-report", suite.no_report,
                      "do not write index.html (the report; `rover-bench report DIR` writes it "
                      "later)");
  std::string shard;
  CLI::Option* shard_opt = suite_cmd->add_option(
      "--shard", shard,
      "I/N: run shard I of N (1 <= I <= N) only. The suite's worlds (one per (scenario, seed) "
      "entry, with all its methods) are numbered k = 0, 1, ... in suite order; world k belongs "
      "to shard (k mod N) + 1, the same on every machine. Join the shards' --out directories "
      "with `rover-bench merge`");
  suite_cmd->add_flag("--resume", suite.resume,
                      "keep every world of --out whose run.json files are all complete (same "
                      "scenario, method, seed, suite_index and binary) with its pictures; "
                      "rerun the rest");
  suite_cmd->add_flag("--list", suite.list,
                      "print the world directories this command would run, one a line, and "
                      "run nothing");

  rover::bench::MergeOptions merge;
  CLI::App* merge_cmd = app.add_subcommand(
      "merge", "Joins the --out directories of suite shards into one that looks like the "
               "unsharded suite's: every world directory (hard links where possible), "
               "summary.json, summary.md and index.html");
  merge_cmd->add_option("inputs", merge.inputs, "the shards' output directories")->required();
  merge_cmd->add_option("--out", merge.out, "output directory")->required();
  merge_cmd->add_flag("--quiet", merge.quiet, "no table");
  merge_cmd->add_flag("--no-report", merge.no_report, "do not write index.html");

  rover::bench::ReportOptions report;
  CLI::App* report_cmd = app.add_subcommand(
      "report", "DIR/index.html: the results of a suite, merge or run as one page for a "
                "browser (statistics, verdicts, every run with links to its files, pictures, "
                "videos), from DIR/summary.json and the run directories it names");
  report_cmd->add_option("dir", report.dir, "the directory holding summary.json")->required();
  report_cmd->add_option("--title", report.title, "the page's title (default: DIR's name)");
  report_cmd->add_flag("--quiet", report.quiet, "print nothing on success");

  rover::bench::ProfileOptions profile;
  CLI::App* profile_cmd = app.add_subcommand(
      "profile", "Where the wall time of a run's or a suite's runs went, by stage, per "
                 "(scenario, method), from the perf blocks of its summary.json");
  profile_cmd->add_option("summary", profile.summary, "summary.json, or the directory holding it")
      ->required();

  rover::bench::ScanOptions scan;
  ScenarioArgs scan_args;
  CLI::App* scan_cmd = app.add_subcommand(
      "scan", "The rover settles at its start pose, then its HDL-32E scans: scan.pcd "
              "(x y z intensity ring t) and scan.json");
  AddScenarioOptions(scan_cmd, &scan.scenario, &scan_args);
  scan_cmd->add_option("--revolutions", scan.revolutions, "revolutions to scan (default 1)");
  scan_cmd->add_option("--frame", scan.frame, "world (default) or sensor");
  scan_cmd->add_option("--out", scan.out, "output directory")->required();
  scan_cmd->add_flag("--quiet", scan.quiet, "print nothing on success");

  rover::bench::CheckOptions check;
  CLI::App* check_cmd = app.add_subcommand(
      "check", "Compares two summary.json: exit 1 and one line per regression of CURRENT "
               "against BASELINE (status, reached_goal, collisions, wheel strikes, time, map "
               "AUC), else 0");
  check_cmd->add_option("baseline", check.baseline, "BASELINE summary.json")->required();
  check_cmd->add_option("current", check.current, "CURRENT summary.json")->required();
  check_cmd->add_option("--time-tolerance", check.time_tolerance,
                        "allowed relative growth of time_s (fraction, default 0.10)");
  check_cmd->add_option("--auc-tolerance", check.auc_tolerance,
                        "allowed drop of map_quality.auc (absolute, default 0.02)");

  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      std::cerr << "rover-bench: " << e.what() << "\n"
                << "Run with --help for the usage.\n";
      return 2;
    }
    if (map_cmd->parsed()) {
      if (cell_opt->count() > 0) map.cell = cell;
      map.z_given = z_scale_opt->count() + z_offset_opt->count() > 0;
      for (const std::string& s : map_sets) map.sets.push_back(SplitSetting(s));
      map.command_line = command_line;
      return rover::bench::RunMap(map);
    }
    if (terrain_cmd->parsed()) {
      TakeScenarioArgs(terrain_args, &terrain);
      terrain.command_line = command_line;
      return rover::bench::RunTerrain(terrain);
    }
    if (run_cmd->parsed()) {
      rover::bench::InstallInterruptHandlers();
      TakeScenarioArgs(run_args, &run);
      run.command_line = command_line;
      return rover::bench::RunRun(run);
    }
    if (suite_cmd->parsed()) {
      rover::bench::InstallInterruptHandlers();
      if (shard_opt->count() > 0) suite.shard = shard;
      suite.command_line = command_line;
      return rover::bench::RunSuite(suite);
    }
    if (merge_cmd->parsed()) return rover::bench::RunMerge(merge);
    if (report_cmd->parsed()) return rover::bench::RunReport(report);
    if (scan_cmd->parsed()) {
      TakeScenarioArgs(scan_args, &scan);
      scan.command_line = command_line;
      return rover::bench::RunScan(scan);
    }
    if (check_cmd->parsed()) return rover::bench::RunCheck(check);
    if (profile_cmd->parsed()) return rover::bench::RunProfile(profile);
    if (scene_cmd->parsed()) {
      TakeScenarioArgs(scene_args, &scene);
      scene.command_line = command_line;
      return rover::bench::RunScene(scene);
    }
  } catch (const rover::bench::Interrupted& e) {
    std::cerr << "rover-bench: interrupted by " << rover::bench::SignalName(e.signal()) << ": "
              << e.what() << "\n";
    return 128 + e.signal();
  } catch (const rover::bench::InputError& e) {
    std::cerr << "rover-bench: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rover-bench: internal error: " << e.what() << "\n";
    return 3;
  }
  return 3;
}
