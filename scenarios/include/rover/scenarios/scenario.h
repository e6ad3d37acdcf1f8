// Scenario files (version 1; every key in scenarios/FORMAT.md):
// parse, validate with file:line:column errors, apply `--set` overrides, fill the documented
// defaults, and expand back to a document that reproduces the scenario on its own.
//
// Use:
//   const rover::scenarios::Scenario s = rover::scenarios::LoadScenario(
//       "scenarios/marscape.yaml", {{"lidar.range_noise", "0"}}, /*seed_override=*/42);
//   const rover::sim::Terrain terrain(s.terrain);        // the world
//   run_json["scenario_expanded"] = rover::scenarios::ExpandedJson(s);
//
// Every problem with the input is a ScenarioError (an InputError: exit code 2) whose message is
// `FILE:LINE:COLUMN: dotted.key: expected ..., found ...` (1-based line and column), or
// `--set KEY=VALUE: dotted.key: expected ..., found ...` when a --set is to blame.
#ifndef ROVER_SCENARIOS_SCENARIO_H_
#define ROVER_SCENARIOS_SCENARIO_H_

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/core/terrain_method.h"
#include "rover/scenarios/input_error.h"
#include "rover/scenarios/params_table.h"
#include "rover/sim/terrain.h"

namespace rover::scenarios {

inline constexpr int kFormatVersion = 1;
// m: terrain.physics_resolution's default (FORMAT.md gives the measurements behind it).
inline constexpr double kDefaultPhysicsResolution = 0.1;

// A bad scenario: where (file and 1-based line and column, or the --set that is to blame) and
// which key, besides the full message.
class ScenarioError : public InputError {
 public:
  ScenarioError(const std::string& message, std::string source, int line, int column,
                std::string key)
      : InputError(message),
        source_(std::move(source)),
        line_(line),
        column_(column),
        key_(std::move(key)) {}
  // The file's path, or "--set KEY=VALUE".
  const std::string& source() const { return source_; }
  // 1-based; 0 when the source has no position (a --set, a file that cannot be read).
  int line() const { return line_; }
  int column() const { return column_; }
  // The dotted path of the offending key ("terrain.features.2.height"); empty for a file that
  // is not YAML.
  const std::string& key() const { return key_; }

 private:
  std::string source_;
  int line_ = 0, column_ = 0;
  std::string key_;
};

struct RoverConfig {
  double start_x = 0, start_y = 0;          // m, world frame
  double start_yaw = 0;                     // rad, from +x towards +y (degrees in files)
  double max_speed = 3.0;                   // m/s (K-Rex top speed)
  double roll_limit = 0.5235987755982988;   // rad (30 deg): tip-over hazard, ground truth
  double pitch_limit = 0.5235987755982988;  // rad (30 deg)
  double obstacle_height = 0.3;             // m: the highest step the rover drives over
};

struct Waypoint {
  double x = 0, y = 0;  // m
};

struct MissionConfig {
  std::vector<Waypoint> waypoints;  // visited in order; the last one is the goal
  double goal_radius = 1.5;         // m: a waypoint is reached within this distance
  double timeout = 120;             // s of simulated time
};

enum class LidarModel { kHdl32e };

struct LidarConfig {
  LidarModel model = LidarModel::kHdl32e;
  double rate_hz = 10;        // revolutions per second
  double max_range = 70;      // m
  double range_noise = 0.02;  // m, standard deviation of the Gaussian range error
};

// The pose the maps are built from: the true pose plus these errors (what a real rover's
// localization gets wrong), so that the paper's claim that surface normals are robust to pose
// error can be measured. Every draw derives from the scenario seed. All zero: the true pose.
struct LocalizationConfig {
  // Odometry drift: the estimated position wanders away from the true one by this fraction of
  // the distance travelled, in a direction drawn once per run (m per m, [0, 0.5]).
  double position_drift = 0;
  // Heading drift: the estimated yaw error grows by this much per metre travelled, with a sign
  // drawn once per run (rad per m; degrees per m in files, [0, 5]).
  double heading_drift = 0;
  // Jitter: zero-mean Gaussian errors redrawn every LiDAR revolution and held during it, of the
  // position (m, standard deviation per axis, [0, 1]) and of roll, pitch and yaw (rad; degrees
  // in files, [0, 10]).
  double position_noise = 0;
  double attitude_noise = 0;

  bool active() const {
    return position_drift > 0 || heading_drift > 0 || position_noise > 0 || attitude_noise > 0;
  }
};

// terrain.base {type: dem, ...} (FORMAT.md): the terrain stands on a crop of a DEM file, read
// through GDAL (rover/scenarios/raster_file.h) when the scenario is loaded; the crop's posts
// are terrain.posts. These are the keys as they take effect, and what identifies the file.
enum class DemDatum { kMedian, kMin, kFile };

struct DemBase {
  std::filesystem::path file;        // absolute (the key is relative to the scenario file)
  double origin_x = 0, origin_y = 0;  // m, the DEM's coordinates of the terrain's centre
  DemDatum datum = DemDatum::kMedian;  // which height becomes z = 0
  bool fill_nearest = false;           // nodata: nearest (else no-data posts are an error)
  // Only for a file without georeferencing: its pixel spacing (m).
  std::optional<double> resolution;
  // Only for a file of counts (16-bit integers without a scale or unit): height = count *
  // z_scale + z_offset.
  std::optional<double> z_scale, z_offset;
  uint64_t bytes = 0;   // the dataset's files, in GDAL's order (the label first)
  std::string sha256;   // of their contents
  // What was read (not keys; results and messages): the file's format and CRS, the crop's
  // first post (column, row) in the file, the height (m, in the file's heights) that became
  // z = 0, and the no-data posts that were filled.
  std::string format, crs;
  int64_t crop_col = 0, crop_row = 0;
  double datum_height = 0;
  int64_t filled_posts = 0;
};

struct Scenario {
  int version = kFormatVersion;
  std::string name;         // labels the results (run.json "scenario")
  std::string description;  // free text
  uint64_t seed = 7;        // every random draw derives from it
  // The world: size, resolution, base and features in order, each with its name. Its seed is
  // `seed`.
  sim::TerrainSpec terrain;
  // terrain.base of type dem: the file and how it was cropped (terrain.posts holds the posts).
  std::optional<DemBase> dem;
  // terrain.physics_resolution: the spacing (m, about) of the heightfield the rover's wheels
  // touch, sampled from the same terrain (sim::SceneParams::physics_resolution); the LiDAR
  // always sees the terrain at `resolution`. 0, or not coarser than `resolution`: one field.
  double physics_resolution = kDefaultPhysicsResolution;
  // terrain.wheel_contact: `analytic` (rover/sim/wheel_contact.h's collider for the wheels on the
  // heightfield) or `mujoco` (MuJoCo's); unset = `analytic` (kept unset so that
  // scenario_expanded shows it only when given). sim::SceneParams::wheel_contact.
  std::optional<bool> wheel_contact;
  RoverConfig rover;
  MissionConfig mission;
  LidarConfig lidar;
  LocalizationConfig localization;
  RoughnessParams map;          // docs/algorithms.md §1-6
  PtaParams pta;                // §7
  ControllerParams controller;  // §9
  // The own sections of the registered methods beyond map and pta (MethodInfo::section, e.g.
  // `gestalt`), by section name: every such section, at its defaults where the file is silent.
  std::map<std::string, ParamValues> method_params;
};

// Exact field-by-field equality (what the expanded round trip must preserve).
bool operator==(const Scenario& a, const Scenario& b);

// One --set: the dotted key ("terrain.features.2.height") and its value as YAML text ("0.3",
// "[0, 0, 90]").
using Setting = std::pair<std::string, std::string>;

// Reads, overrides (`sets` in order, then `seed_override`), validates and expands a scenario
// file. Throws ScenarioError on any bad input.
Scenario LoadScenario(const std::filesystem::path& file, const std::vector<Setting>& sets = {},
                      std::optional<uint64_t> seed_override = {});

// The same from text: `source` names it in messages, and its stem is the default name.
Scenario ParseScenario(std::string_view yaml, const std::string& source,
                       const std::vector<Setting>& sets = {},
                       std::optional<uint64_t> seed_override = {});

// The fully expanded scenario: every key with its effective value, in file units. Written out
// as JSON or YAML and loaded again it gives an identical Scenario.
nlohmann::json ExpandedJson(const Scenario& scenario);
// The same as a YAML document (keys in documentation order), for people to read and edit.
std::string ExpandedYaml(const Scenario& scenario);

// File names of the enums, for messages and results.
std::string_view FeatureTypeName(sim::FeatureType type);
std::string_view LidarModelName(LidarModel model);
std::string_view DemDatumName(DemDatum datum);

}  // namespace rover::scenarios

#endif  // ROVER_SCENARIOS_SCENARIO_H_
