#include "rover/bench/common/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

#include "rover/bench/common/input_error.h"

namespace rover::bench {
namespace fs = std::filesystem;
namespace {

const std::string kStagingPrefix = ".staging-";
// Inside every staging folder: "<host> <pid>\n", the process that owns it, which holds an
// exclusive flock on the file for as long as it lives (the kernel drops it when the process
// dies, however it dies).
const char kOwnerFile[] = ".owner";

std::string HostName() {
  char name[HOST_NAME_MAX + 1] = "";
  if (gethostname(name, sizeof(name)) != 0) return "localhost";
  name[HOST_NAME_MAX] = '\0';
  return name;
}

enum class Owner { kNone, kLive, kGone, kElsewhere };

// The owner of staging folder `p`: none (no owner file: an older binary's, or one killed while
// creating it), live (its lock is held), gone (a process of this host whose lock nobody
// holds), or elsewhere (another host's, on a shared file system: its lock cannot be trusted).
Owner OwnerOf(const fs::path& p, const std::string& host) {
  std::ifstream in(p / kOwnerFile);
  if (!in) return Owner::kNone;
  std::string owner_host;
  if (!(in >> owner_host)) return Owner::kNone;
  if (owner_host != host) return Owner::kElsewhere;
  const int fd = ::open((p / kOwnerFile).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Owner::kLive;  // cannot tell: leave it
  const bool free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  ::close(fd);
  return free ? Owner::kGone : Owner::kLive;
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
  RemoveStaleStaging(dir_, false);
  // A name no other process can have (a nonce beside the pid: pids repeat across containers
  // that share a host name), created exclusively.
  std::random_device random;
  for (int attempt = 0;; ++attempt) {
    char nonce[16];
    std::snprintf(nonce, sizeof(nonce), "%08x", random());
    staging_ = dir_ / (kStagingPrefix + host + "-" + std::to_string(::getpid()) + "-" + nonce +
                       (tag.empty() ? "" : "-" + tag));
    if (fs::create_directory(staging_, ec) && !ec) break;
    if (ec || attempt == 10) {
      throw InputError("--out " + dir_.string() + ": the directory is not writable (" +
                       (ec ? ec.message() : std::string("cannot create a staging folder")) +
                       ")");
    }
  }
  const std::string owner = host + " " + std::to_string(::getpid()) + "\n";
  owner_fd_ = ::open((staging_ / kOwnerFile).c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (owner_fd_ < 0 || ::flock(owner_fd_, LOCK_EX) != 0 ||
      ::write(owner_fd_, owner.data(), owner.size()) != static_cast<ssize_t>(owner.size())) {
    throw InputError("--out " + dir_.string() + ": the directory is not writable");
  }
}

void StagedOutput::RemoveStaleStaging(const fs::path& dir, bool ownerless_too) {
  const std::string host = HostName();
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_directory(type_ec) || !IsStagingFolder(it->path())) continue;
    const Owner owner = OwnerOf(it->path(), host);
    if (owner == Owner::kGone || (ownerless_too && owner == Owner::kNone)) {
      std::error_code rm_ec;
      fs::remove_all(it->path(), rm_ec);
    }
  }
}

StagedOutput::~StagedOutput() {
  if (!keep_staging_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
  if (owner_fd_ >= 0) ::close(owner_fd_);
}

fs::path StagedOutput::Path(const fs::path& relative) {
  const fs::path p = staging_ / relative;
  fs::create_directories(p.parent_path());
  files_.push_back(relative);
  return p;
}

void StagedOutput::Commit() {
  // Every target must be free to take its file: no directory where a file goes, no file where
  // a directory goes. Checked before anything moves. (The walk is over the components of the
  // relative path, so `dir` may be written any way, e.g. with a trailing slash.)
  for (const fs::path& rel : files_) {
    std::error_code ec;
    const fs::path target = dir_ / rel;
    if (fs::is_directory(target, ec)) {
      throw InputError(target.string() + ": is a directory; cannot write the file there");
    }
    for (fs::path up = rel.parent_path(); !up.empty(); up = up.parent_path()) {
      if (fs::exists(dir_ / up, ec) && !fs::is_directory(dir_ / up, ec)) {
        throw InputError((dir_ / up).string() + ": is a file; cannot write " + target.string());
      }
    }
  }
  // Each file replaces its target in one rename (atomic: the target is the old file or the new
  // one at every moment, whatever kills the process); a hard link to the old file, kept in the
  // staging folder, lets a failure later put it back.
  const fs::path replaced = staging_ / ".replaced";
  struct Moved {
    fs::path rel;
    bool had_old = false;
  };
  std::vector<Moved> moved;
  std::vector<fs::path> made_dirs;
  auto roll_back = [&]() {
    bool clean = true;
    for (auto it = moved.rbegin(); it != moved.rend(); ++it) {
      std::error_code ec;
      if (it->had_old) {
        fs::rename(replaced / it->rel, dir_ / it->rel, ec);
      } else {
        fs::remove(dir_ / it->rel, ec);
      }
      if (ec) clean = false;
    }
    for (auto it = made_dirs.rbegin(); it != made_dirs.rend(); ++it) {
      std::error_code ec;
      fs::remove(*it, ec);
    }
    return clean;
  };
  try {
    for (const fs::path& rel : files_) {
      const fs::path target = dir_ / rel;
      std::vector<fs::path> missing;
      for (fs::path up = rel.parent_path(); !up.empty() && !fs::exists(dir_ / up);
           up = up.parent_path()) {
        missing.push_back(dir_ / up);
      }
      for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        fs::create_directory(*it);
        made_dirs.push_back(*it);
      }
      Moved m{rel, fs::is_regular_file(fs::symlink_status(target))};
      if (m.had_old) {
        fs::create_directories((replaced / rel).parent_path());
        std::error_code link_ec;  // a file system without hard links: a copy instead
        fs::create_hard_link(target, replaced / rel, link_ec);
        if (link_ec) fs::copy_file(target, replaced / rel);
      }
      fs::rename(staging_ / rel, target);
      moved.push_back(m);
    }
  } catch (const fs::filesystem_error& e) {
    const std::string where = e.code().message() + " at " + e.path1().string();
    if (roll_back()) {
      throw InputError("--out " + dir_.string() + ": cannot put the output in place (" + where +
                       "); nothing was changed");
    }
    keep_staging_ = true;  // it holds the old files that could not be put back
    throw InputError("--out " + dir_.string() + ": cannot put the output in place (" + where +
                     "), and some replaced files could not be put back: they are in " +
                     replaced.string());
  }
}

}  // namespace rover::bench
