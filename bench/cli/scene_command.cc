#include "rover/core/param_table.h"
#include "rover/bench/cli/scene_command.h"

#include <fstream>
#include <numbers>
#include <iostream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/output_dir.h"
#include "rover/bench/common/scenario_setup.h"
#include "rover/bench/version.h"
#include "rover/scenarios/scenario.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/scene.h"
#include "rover/sim/terrain.h"

namespace rover::bench {
namespace {

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int RunScene(const SceneOptions& o) {
  if (o.out.empty()) throw InputError("scene: --out DIR is required");
  const scenarios::Scenario s = scenarios::LoadScenario(o.scenario, o.sets, o.seed);
  if (o.hfield_resolution < 0) {
    throw InputError("--hfield-resolution: expected a spacing in m (> 0, or 0 for the "
                     "terrain's), found " + std::to_string(o.hfield_resolution));
  }
  std::optional<sim::Terrain> made;
  try {
    made.emplace(s.terrain);
  } catch (const std::invalid_argument& e) {
    throw InputError(o.scenario.string() + ": terrain: " + e.what());
  }
  const sim::Terrain& terrain = *made;
  sim::SceneParams params = SceneParamsFor(s);
  params.hfield_resolution = o.hfield_resolution;
  params.hfield_file = "terrain.bin";
  sim::SceneFiles files;
  try {
    files = sim::BuildScene(terrain, params);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());  // a --hfield-resolution that does not divide the terrain
  }
  // It must compile before anything is written.
  const sim::ModelPtr model = sim::LoadModelFromString(files.xml, sim::HeightfieldFiles(files));

  nlohmann::json j;
  j["scenario"] = s.name;
  j["seed"] = s.seed;
  j["files"] = {{"scene.xml", "MJCF: the terrain, its rocks and the rover at its start pose"},
                {files.hfield_name,
                 "heightfield: MuJoCo's custom binary format (int32 nrow, int32 ncol, float32 "
                 "heights, row 0 at -y), heights above z_min"}};
  if (files.physics_nrow > 0) {
    j["files"][files.physics_hfield_name] =
        "the contact heightfield (the wheels touch it; rays see the other): the same terrain "
        "at physics_resolution, same format, heights above physics_z_min";
  }
  j["terrain"] = {{"size", {s.terrain.size_x, s.terrain.size_y}},
                  {"resolution", s.terrain.resolution},
                  {"hfield_resolution", files.hfield_resolution},
                  {"hfield_rows", files.nrow},
                  {"hfield_cols", files.ncol},
                  {"z_min", files.z_min},
                  {"z_max", files.z_max},
                  {"rocks", files.num_rocks}};
  if (files.physics_nrow > 0) {
    j["terrain"]["physics_resolution"] = {files.physics_resolution_x, files.physics_resolution_y};
    j["terrain"]["physics_rows"] = files.physics_nrow;
    j["terrain"]["physics_cols"] = files.physics_ncol;
    j["terrain"]["physics_z_min"] = files.physics_z_min;
  }
  const double yaw_deg = DegreesFromRadians(s.rover.start_yaw);
  j["rover"] = {{"start", {s.rover.start_x, s.rover.start_y, yaw_deg}},
                {"start_z", files.start_z}};
  j["model"] = {{"nbody", model->nbody},
                {"ngeom", model->ngeom},
                {"timestep", model->opt.timestep}};
  j["scenario_expanded"] = scenarios::ExpandedJson(s);
  j["version"] = ROVER_BENCH_VERSION;
  j["command"] = o.command_line;

  StagedOutput out(o.out);
  WriteBytes(out.Path("scene.xml"), files.xml);
  WriteBytes(out.Path(files.hfield_name), files.hfield_bytes);
  if (files.physics_nrow > 0) {
    WriteBytes(out.Path(files.physics_hfield_name), files.physics_hfield_bytes);
  }
  WriteBytes(out.Path("scene.json"), j.dump(2) + "\n");
  out.Commit();
  if (!o.quiet) {
    std::cout << "scene: " << s.name << ": " << files.ncol << " x " << files.nrow
              << " heightfield at " << files.hfield_resolution << " m, " << files.num_rocks
              << " rocks; wrote " << out.files().size() << " files to " << o.out.string()
              << "\n";
  }
  return 0;
}

}  // namespace rover::bench
