// All-or-nothing output: files are written into a hidden staging folder beside the target and
// moved into place only when the command succeeded, so a failed or interrupted command leaves
// nothing half-written behind (docs/cli.md#exit-codes). The staging folder of a process that
// was killed (SIGKILL, a second Ctrl-C, a crash) is removed by the next command that stages
// into the same directory on the same host.
#ifndef ROVER_BENCH_COMMON_OUTPUT_DIR_H_
#define ROVER_BENCH_COMMON_OUTPUT_DIR_H_

#include <filesystem>
#include <string>
#include <vector>

namespace rover::bench {

class StagedOutput {
 public:
  // Creates `dir` if needed and a staging folder inside it, .staging-<host>-<pid>-<nonce>[-tag]
  // (created exclusively: two processes never share one, on one host or on a shared file
  // system), holding an owner file ("<host> <pid>") on which this object keeps an exclusive
  // flock. Removes the staging folders in `dir` of processes of this host that no longer run
  // (RemoveStaleStaging). Throws InputError if `dir` cannot be created or written.
  explicit StagedOutput(std::filesystem::path dir, const std::string& tag = "");
  // Removes the staging folder and whatever is still in it (everything, without Commit()).
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  // Where to write the file that will become dir/relative.
  std::filesystem::path Path(const std::filesystem::path& relative);
  // Where dir/relative is staged, for reading back a file already staged (stages nothing).
  std::filesystem::path StagedPath(const std::filesystem::path& relative) const {
    return staging_ / relative;
  }
  // Moves every staged file into dir, replacing files of the same name, in the order they were
  // staged (so a file staged last, e.g. run.json, appears only after the others are in place).
  // All or nothing: a target that cannot take its file (a directory where a file goes, a file
  // where a directory goes) is found before anything moves; each file replaces its target in
  // one rename; and a failure while moving puts back the files those already replaced (from
  // hard links kept in the staging folder) and removes the new ones. Throws InputError naming
  // the place; if an old file could not be put back, the message says where it is and the
  // staging folder is kept.
  void Commit();

  const std::filesystem::path& dir() const { return dir_; }
  // Whether `p` names a staging folder (of any StagedOutput, live or left by a killed process).
  static bool IsStagingFolder(const std::filesystem::path& p);
  // Removes the staging folders in `dir` whose owner was a process of this host and no longer
  // runs (nobody holds its lock), and with `ownerless_too` those without an owner file (older
  // binaries', or a process killed while creating one). Another host's are never touched.
  static void RemoveStaleStaging(const std::filesystem::path& dir, bool ownerless_too);
  const std::vector<std::filesystem::path>& files() const { return files_; }

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  std::vector<std::filesystem::path> files_;
  bool keep_staging_ = false;  // a failed Commit left old files in it
  int owner_fd_ = -1;          // the owner file, locked
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_OUTPUT_DIR_H_
