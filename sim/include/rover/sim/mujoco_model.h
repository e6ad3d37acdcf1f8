// RAII ownership of MuJoCo's mjModel / mjData and loading MJCF from text, with MuJoCo's own
// error message on failure; MuJoCo's error and warning channels, contained.
#ifndef ROVER_SIM_MUJOCO_MODEL_H_
#define ROVER_SIM_MUJOCO_MODEL_H_

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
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

// A MuJoCo error (mju_error: a stack or arena too small, a bad model at run time) as an
// exception, instead of MuJoCo's "Press Enter to exit" and exit(1).
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Installs MuJoCo's handlers once per process (idempotent, thread-safe; the loaders and
// MakeData call it): an error throws MujocoError with MuJoCo's message; a warning is neither
// printed nor written to MUJOCO_LOG.TXT: its count stays in mjData::warning, where
// TakeWarnings reads it. Warnings MuJoCo raises without an mjData (none in 2.2.2's step) are
// counted by OtherMujocoWarnings.
void ContainMujoco();
// Warnings that reached the handler, in this process; each mjData's are in its own counters.
int64_t OtherMujocoWarnings();

// Per kind of warning (mjWARN_*), how many times MuJoCo raised it.
using WarningCounts = std::array<int64_t, mjNWARNING>;
// The short name of warning kind k: "inertia", "contact_full", "constraint_full",
// "vgeom_full", "bad_qpos", "bad_qvel", "bad_qacc", "bad_ctrl".
const char* WarningKey(int k);

// The MuJoCo warnings (mjWARN_*) raised in `d` since the last call, as text, and resets their
// counters; empty when there were none. With `counts`, adds each kind's count to it. A
// diverging simulation shows up here (mjWARN_BADQACC and friends) and must end a run, never be
// silently reset.
std::string TakeWarnings(mjData* d, WarningCounts* counts = nullptr);

}  // namespace rover::sim

#endif  // ROVER_SIM_MUJOCO_MODEL_H_
