// Running a command-line tool from a test: its exit code, with stdout and stderr captured.
#ifndef ROVER_TESTS_SUPPORT_COMMAND_H_
#define ROVER_TESTS_SUPPORT_COMMAND_H_

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rover::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string ReadFileText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `command_line` through the shell, its output captured in files under `scratch`.
inline CommandResult RunCommand(const std::string& command_line,
                                const std::filesystem::path& scratch) {
  std::filesystem::create_directories(scratch);
  const std::filesystem::path out = scratch / "stdout", err = scratch / "stderr";
  const int status =
      std::system((command_line + " > " + out.string() + " 2> " + err.string()).c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileText(out);
  r.err = ReadFileText(err);
  return r;
}

// An empty directory of that name under the system's temporary directory.
inline std::filesystem::path FreshTempDir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace rover::testing

#endif  // ROVER_TESTS_SUPPORT_COMMAND_H_
