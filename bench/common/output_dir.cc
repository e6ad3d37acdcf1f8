#include "rover/bench/common/output_dir.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <fstream>
#include <sstream>
#include <system_error>

#include "rover/bench/common/input_error.h"

namespace rover::bench {
namespace fs = std::filesystem;
namespace {

const std::string kStagingPrefix = ".staging-";
// Inside every staging folder: "<host> <pid>\n", the process that owns it.
const char kOwnerFile[] = ".owner";

std::string HostName() {
  char name[HOST_NAME_MAX + 1] = "";
  if (gethostname(name, sizeof(name)) != 0) return "localhost";
  name[HOST_NAME_MAX] = '\0';
  return name;
}

// Whether the staging folder `p` was left by a process of this host that no longer runs. A
// folder without an owner file, or another host's (a shared file system), is left alone.
bool Abandoned(const fs::path& p, const std::string& host) {
  std::ifstream in(p / kOwnerFile);
  std::string owner_host;
  long pid = 0;
  if (!(in >> owner_host >> pid) || owner_host != host || pid <= 0) return false;
  if (pid == static_cast<long>(::getpid())) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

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
  const std::string host = HostName();
  RemoveAbandonedStaging(dir_, host);
  staging_ = dir_ / (kStagingPrefix + host + "-" + std::to_string(::getpid()) +
                     (tag.empty() ? "" : "-" + tag));
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    throw InputError("--out " + dir_.string() + ": the directory is not writable (" +
                     ec.message() + ")");
  }
  std::ofstream owner(staging_ / kOwnerFile);
  owner << host << " " << ::getpid() << "\n";
  if (!owner) {
    throw InputError("--out " + dir_.string() + ": the directory is not writable");
  }
}

void StagedOutput::RemoveAbandonedStaging(const fs::path& dir, const std::string& host) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_directory(type_ec) || !IsStagingFolder(it->path())) continue;
    if (Abandoned(it->path(), host)) {
      std::error_code rm_ec;
      fs::remove_all(it->path(), rm_ec);
    }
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
  // Every target must be free to take its file: no directory where a file goes, no file where
  // a directory goes. Checked before anything moves.
  for (const fs::path& rel : files_) {
    std::error_code ec;
    const fs::path target = dir_ / rel;
    if (fs::is_directory(target, ec)) {
      throw InputError(target.string() + ": is a directory; cannot write the file there");
    }
    for (fs::path up = target.parent_path(); up != dir_ && !up.empty(); up = up.parent_path()) {
      if (fs::exists(up, ec) && !fs::is_directory(up, ec)) {
        throw InputError(up.string() + ": is a file; cannot write " + target.string());
      }
    }
  }
  // Move the files it replaces aside (into the staging folder), then the new ones in; a
  // failure on the way puts everything back as it was.
  const fs::path replaced = staging_ / ".replaced";
  std::vector<fs::path> moved_aside, moved_in, made_dirs;
  auto roll_back = [&]() {
    std::error_code ec;
    for (auto it = moved_in.rbegin(); it != moved_in.rend(); ++it) {
      fs::rename(dir_ / *it, staging_ / *it, ec);
    }
    for (const fs::path& rel : moved_aside) fs::rename(replaced / rel, dir_ / rel, ec);
    for (auto it = made_dirs.rbegin(); it != made_dirs.rend(); ++it) fs::remove(*it, ec);
  };
  try {
    for (const fs::path& rel : files_) {
      const fs::path target = dir_ / rel;
      std::vector<fs::path> missing;
      for (fs::path up = target.parent_path(); up != dir_ && !fs::exists(up);
           up = up.parent_path()) {
        missing.push_back(up);
      }
      for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        fs::create_directory(*it);
        made_dirs.push_back(*it);
      }
      if (fs::exists(fs::symlink_status(target))) {
        fs::create_directories((replaced / rel).parent_path());
        fs::rename(target, replaced / rel);
        moved_aside.push_back(rel);
      }
      fs::rename(staging_ / rel, target);  // same file system: atomic per file
      moved_in.push_back(rel);
    }
  } catch (const fs::filesystem_error& e) {
    roll_back();
    throw InputError("--out " + dir_.string() + ": cannot put the output in place (" +
                     e.code().message() + " at " + e.path1().string() +
                     "); nothing was changed");
  }
}

}  // namespace rover::bench
