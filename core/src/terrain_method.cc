#include "rover/core/terrain_method.h"

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include "methods/builtin_methods.h"

namespace rover {
namespace {

struct Registry {
  std::mutex mutex;
  std::vector<std::unique_ptr<MethodInfo>> methods;  // stable addresses
};

bool ValidMethodName(std::string_view name) {
  return !name.empty() && name.size() <= 64 &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
         });
}

void Add(Registry& r, MethodInfo info) {
  if (!ValidMethodName(info.name)) {
    throw std::invalid_argument("RegisterMethod: name '" + info.name +
                                "' is not 1-64 characters of [a-z0-9_]");
  }
  if (info.name == "all") throw std::invalid_argument("RegisterMethod: 'all' is reserved");
  if (!info.make) throw std::invalid_argument("RegisterMethod: '" + info.name + "' has no make");
  const bool standing = info.section == "map" || info.section == "pta";
  if (info.default_params && info.section.empty()) {
    throw std::invalid_argument("RegisterMethod: '" + info.name +
                                "' gives default_params but no section to read them from");
  }
  if (!info.section.empty() && !standing && !info.default_params) {
    throw std::invalid_argument("RegisterMethod: '" + info.name + "' reads section '" +
                                info.section + "' but gives no default_params");
  }
  for (const auto& m : r.methods) {
    if (m->name == info.name) {
      throw std::invalid_argument("RegisterMethod: '" + info.name + "' is registered already");
    }
    if (!standing && !info.section.empty() && m->section == info.section) {
      throw std::invalid_argument("RegisterMethod: section '" + info.section + "' of '" +
                                  info.name + "' belongs to '" + m->name + "'");
    }
  }
  r.methods.push_back(std::make_unique<MethodInfo>(std::move(info)));
}

Registry& TheRegistry() {
  static Registry* r = [] {
    auto* reg = new Registry;
    for (MethodInfo& m : methods::BuiltinMethods()) Add(*reg, std::move(m));
    return reg;
  }();
  return *r;
}

}  // namespace

Raster TerrainMethod::Layer(std::string_view name, const CellBox&) const {
  throw std::out_of_range("no layer named '" + std::string(name) + "'");
}

std::unique_ptr<TerrainMethod> MakeMethod(const MethodInfo& info, MethodContext context) {
  if (context.params.empty() && info.default_params) {
    RoverLimits limits;
    limits.cell_size = context.map.cell_size;
    context.params = info.default_params(limits);
  }
  return info.make(context);
}

void RegisterMethod(MethodInfo info) {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  Add(r, std::move(info));
}

const MethodInfo* FindMethod(std::string_view name) {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  for (const auto& m : r.methods) {
    if (m->name == name) return m.get();
  }
  return nullptr;
}

std::vector<const MethodInfo*> RegisteredMethods() {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  std::vector<const MethodInfo*> out;
  for (const auto& m : r.methods) out.push_back(m.get());
  return out;
}

std::vector<const MethodInfo*> MethodsWithOwnSection() {
  std::vector<const MethodInfo*> out;
  for (const MethodInfo* m : RegisteredMethods()) {
    if (m->default_params && m->section != "map" && m->section != "pta") out.push_back(m);
  }
  return out;
}

}  // namespace rover
