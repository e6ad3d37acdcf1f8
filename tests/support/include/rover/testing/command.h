// Running a command-line tool from a test (its exit code, with stdout and stderr captured) and
// a fixture giving each test an empty directory of its own.
#ifndef ROVER_TESTS_SUPPORT_COMMAND_H_
#define ROVER_TESTS_SUPPORT_COMMAND_H_

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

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

// `s` as one word for the shell, whatever it holds.
inline std::string ShellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `command_line` through the shell, its output captured in files under `scratch` (removed
// afterwards).
inline CommandResult RunCommand(const std::string& command_line,
                                const std::filesystem::path& scratch) {
  std::filesystem::create_directories(scratch);
  const std::filesystem::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const int status = std::system((command_line + " >" + ShellQuoted(out.string()) + " 2>" +
                                  ShellQuoted(err.string()))
                                     .c_str());
  CommandResult r;
  r.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileText(out);
  r.err = ReadFileText(err);
  std::error_code ec;
  std::filesystem::remove(out, ec);
  std::filesystem::remove(err, ec);
  return r;
}

// Runs `exe args...`, every word quoted.
inline CommandResult RunTool(const std::string& exe, const std::vector<std::string>& args,
                             const std::filesystem::path& scratch) {
  std::string command = ShellQuoted(exe);
  for (const std::string& a : args) command += " " + ShellQuoted(a);
  return RunCommand(command, scratch);
}

// An empty directory of that name under the system's temporary directory.
inline std::filesystem::path FreshTempDir(const std::string& name) {
  // The pid keeps two test processes that run the same test (two checkouts) apart.
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Each test gets dir_: an empty directory named after the suite, the process and the test,
// removed after the test.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = FreshTempDir(std::string("rover_") + info->test_suite_name() + "-" +
                        std::to_string(::getpid()) + "-" + info->name());
    ASSERT_TRUE(std::filesystem::is_directory(dir_));
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::filesystem::path dir_;
};

}  // namespace rover::testing

#endif  // ROVER_TESTS_SUPPORT_COMMAND_H_
