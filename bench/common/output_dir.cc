#include "rover/bench/common/output_dir.h"

#include <unistd.h>

#include <system_error>

#include "rover/bench/common/input_error.h"

namespace rover::bench {
namespace fs = std::filesystem;
namespace {
const std::string kStagingPrefix = ".staging-";
}  // namespace

bool StagedOutput::IsStagingFolder(const fs::path& p) {
  return p.filename().string().rfind(kStagingPrefix, 0) == 0;
}

StagedOutput::StagedOutput(fs::path dir, const std::string& tag) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw InputError("--out " + dir_.string() + ": cannot create the output directory (" +
                     (ec ? ec.message() : std::string("exists and is not a directory")) + ")");
  }
  staging_ = dir_ / (kStagingPrefix + std::to_string(::getpid()) + (tag.empty() ? "" : "-" + tag));
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    throw InputError("--out " + dir_.string() + ": the directory is not writable (" +
                     ec.message() + ")");
  }
}

StagedOutput::~StagedOutput() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

fs::path StagedOutput::Path(const fs::path& relative) {
  const fs::path p = staging_ / relative;
  fs::create_directories(p.parent_path());
  files_.push_back(relative);
  return p;
}

void StagedOutput::Commit() {
  for (const fs::path& rel : files_) {
    const fs::path target = dir_ / rel;
    fs::create_directories(target.parent_path());
    fs::rename(staging_ / rel, target);  // same file system: atomic per file
  }
}

}  // namespace rover::bench
