#include "rover/sim/mujoco_model.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <stdexcept>

namespace rover::sim {
namespace {

constexpr const char* kWarningNames[mjNWARNING] = {
    "near-singular inertia (mjWARN_INERTIA)",     "contact buffer full (mjWARN_CONTACTFULL)",
    "constraint buffer full (mjWARN_CNSTRFULL)",  "visual geom buffer full (mjWARN_VGEOMFULL)",
    "bad qpos (mjWARN_BADQPOS)",                  "bad qvel (mjWARN_BADQVEL)",
    "bad qacc (mjWARN_BADQACC)",                  "bad ctrl (mjWARN_BADCTRL)"};

constexpr const char* kWarningKeys[mjNWARNING] = {
    "inertia",  "contact_full", "constraint_full", "vgeom_full",
    "bad_qpos", "bad_qvel",     "bad_qacc",        "bad_ctrl"};

std::atomic<int64_t> g_other_warnings{0};

// MuJoCo calls these from C; an exception unwinds through its frames (built with unwind
// tables, as MuJoCo's own Python bindings rely on).
void ThrowMujocoError(const char* message) {
  throw MujocoError(std::string("MuJoCo error: ") + message);
}
void CountMujocoWarning(const char*) { ++g_other_warnings; }

ModelPtr Compile(const char* filename, const mjVFS* vfs, const std::string& what) {
  ContainMujoco();
  char error[1024] = "";
  ModelPtr m(mj_loadXML(filename, vfs, error, sizeof(error)));
  if (!m) throw std::runtime_error(what + ": MuJoCo could not compile the model: " + error);
  return m;
}

struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

}  // namespace

namespace {

// The MJCF text and the files in MuJoCo's virtual file system, then compiled; with `release`,
// each file's bytes are freed once copied in (a large heightfield is not held twice).
ModelPtr CompileInMemory(const std::string& xml, std::vector<VirtualFile>* files, bool release) {
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  auto add = [&](const std::string& name, const std::string& bytes) {
    if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(bytes.size())) != 0) {
      throw std::runtime_error("cannot add '" + name + "' to MuJoCo's virtual file system");
    }
    const int k = mj_findFileVFS(vfs.get(), name.c_str());
    std::copy(bytes.begin(), bytes.end(), static_cast<char*>(vfs->filedata[k]));
  };
  add("model.xml", xml);
  for (VirtualFile& f : *files) {
    add(f.name, f.bytes);
    if (release) std::string().swap(f.bytes);
  }
  return Compile("model.xml", vfs.get(), "MJCF text");
}

}  // namespace

ModelPtr LoadModelFromString(const std::string& xml, const std::vector<VirtualFile>& files) {
  std::vector<VirtualFile> copy = files;
  return CompileInMemory(xml, &copy, true);
}

ModelPtr LoadModelFromString(const std::string& xml, std::vector<VirtualFile>&& files) {
  return CompileInMemory(xml, &files, true);
}

ModelPtr LoadModelFromFile(const std::filesystem::path& path) {
  return Compile(path.c_str(), nullptr, path.string());
}

void ContainMujoco() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = CountMujocoWarning;
  });
}

int64_t OtherMujocoWarnings() { return g_other_warnings.load(); }

const char* WarningKey(int k) { return k >= 0 && k < mjNWARNING ? kWarningKeys[k] : "unknown"; }

DataPtr MakeData(const mjModel* m) {
  ContainMujoco();
  DataPtr d(mj_makeData(m));
  if (!d) throw std::runtime_error("MuJoCo could not allocate mjData");
  return d;
}

std::string TakeWarnings(mjData* d, WarningCounts* counts) {
  std::string text;
  for (int w = 0; w < mjNWARNING; ++w) {
    if (d->warning[w].number == 0) continue;
    if (counts != nullptr) (*counts)[w] += d->warning[w].number;
    text += (text.empty() ? "" : "; ") + std::string(kWarningNames[w]) + " x" +
            std::to_string(d->warning[w].number) + " (info " +
            std::to_string(d->warning[w].lastinfo) + ")";
    d->warning[w].number = 0;
  }
  return text;
}

}  // namespace rover::sim
