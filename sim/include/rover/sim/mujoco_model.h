// RAII ownership of MuJoCo's mjModel / mjData and loading MJCF from text, with MuJoCo's own
// error message on failure.
#ifndef ROVER_SIM_MUJOCO_MODEL_H_
#define ROVER_SIM_MUJOCO_MODEL_H_

#include <mujoco/mujoco.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace rover::sim {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// An in-memory file the MJCF refers to by name (a heightfield PNG, a mesh).
struct VirtualFile {
  std::string name;
  std::string bytes;
};

// Compiles MJCF text. Throws std::runtime_error with MuJoCo's message (and line) on failure.
ModelPtr LoadModelFromString(const std::string& xml, const std::vector<VirtualFile>& files = {});
// The same, taking the files: each one's bytes are freed once MuJoCo has its copy, so a large
// heightfield is not held twice while the model compiles.
ModelPtr LoadModelFromString(const std::string& xml, std::vector<VirtualFile>&& files);
// Compiles an MJCF file (relative assets resolve against its folder).
ModelPtr LoadModelFromFile(const std::filesystem::path& path);
DataPtr MakeData(const mjModel* m);

// The MuJoCo warnings (mjWARN_*) raised in `d` since the last call, as text, and resets their
// counters; empty when there were none. A diverging simulation shows up here
// (mjWARN_BADQACC and friends) and must end a run, never be silently reset.
std::string TakeWarnings(mjData* d);

}  // namespace rover::sim

#endif  // ROVER_SIM_MUJOCO_MODEL_H_
