// Interrupted and failed commands leave nothing half-written (rover/bench/common/interrupt.h,
// output_dir.h): SIGINT and SIGTERM during `run` and `suite`, the staging of a killed process,
// and a commit that cannot complete.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/output_dir.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::ReadFileText;
using ::rover::testing::RunCommand;
using ::rover::testing::ShellQuoted;
using ::testing::HasSubstr;

const std::string kExe = ROVER_BENCH_EXE;
const fs::path kScenarios = fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci";

class InterruptTest : public ::rover::testing::TempDirTest {
 protected:
  // A child still running when a test fails is killed before its directory goes.
  void TearDown() override {
    if (child_ > 0 && !exited_) {
      kill(child_, SIGKILL);
      waitpid(child_, &status_, 0);
    }
    TempDirTest::TearDown();
  }
  // Starts `rover-bench args...` with stdout and stderr in files under dir_.
  pid_t Start(const std::vector<std::string>& args) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
      if (!freopen(out.c_str(), "w", stdout) || !freopen(err.c_str(), "w", stderr)) _exit(99);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(kExe.c_str()));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(kExe.c_str(), argv.data());
      _exit(98);
    }
    child_ = pid;
    exited_ = false;
    return pid;
  }
  // Waits up to `seconds` for `ready` to hold; false if the process ended or time ran out.
  template <typename Ready>
  bool WaitFor(pid_t pid, double seconds, Ready ready) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (ready()) return true;
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exited_ = true;
        status_ = status;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // The exit code (1000 + signal if killed by one), waiting at most 120 s (then -1).
  int Finish(pid_t pid) {
    for (int k = 0; k < 6000 && !exited_; ++k) {
      if (waitpid(pid, &status_, WNOHANG) == pid) exited_ = true;
      if (!exited_) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!exited_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 1000 + WTERMSIG(status_);
  }
  std::vector<std::string> StagingLeft(const fs::path& dir) const {
    std::vector<std::string> left;
    if (!fs::is_directory(dir)) return left;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().filename().string().rfind(".staging", 0) == 0) {
        left.push_back(e.path().filename().string());
      }
    }
    return left;
  }
  static bool HasStaging(const fs::path& dir) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      if (it->path().filename().string().rfind(".staging", 0) == 0) return true;
    }
    return false;
  }

  // `run` stopped by a signal mid-run: exit 128 + signal, one line, nothing in --out.
  void ExpectRunStopsCleanly(int sig, int code, const char* name) {
    const fs::path out = dir_ / "out";
    const pid_t pid =
        Start({"run", (kScenarios / "ci_flat_straight.yaml").string(), "--method", "roughness",
               "--set", "mission.timeout=60", "--quiet", "--out", out.string()});
    // The staging folder exists once the command has started its run; give the loop a moment.
    ASSERT_TRUE(WaitFor(pid, 60, [&] { return HasStaging(out); }))
        << ReadFileText(dir_ / "stderr.txt");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    kill(pid, sig);
    EXPECT_EQ(Finish(pid), code);
    const std::string err = ReadFileText(dir_ / "stderr.txt");
    EXPECT_THAT(err, HasSubstr(std::string("rover-bench: interrupted by ") + name));
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_TRUE(fs::is_empty(out)) << "nothing written, no staging left";
  }

  pid_t child_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

TEST_F(InterruptTest, RunStoppedBySigintExits130AndLeavesNothing) {
  ExpectRunStopsCleanly(SIGINT, 130, "SIGINT");
}

TEST_F(InterruptTest, RunStoppedBySigtermExits143AndLeavesNothing) {
  ExpectRunStopsCleanly(SIGTERM, 143, "SIGTERM");
}

TEST_F(InterruptTest, SuiteStoppedKeepsTheFinishedWorldsAndResumeContinues) {
  // A short world first, then two longer ones (20 s simulated in the corridor), so that the
  // signal sent when the first is written finds the second running.
  const fs::path suite = dir_ / "suite.yaml";
  std::ofstream(suite) << "version: 1\nname: three\nruns:\n  - {scenario: "
                       << (kScenarios / "ci_flat_straight.yaml").string()
                       << ", methods: [blind], seeds: [7], set: {mission.timeout: 8}}\n"
                       << "  - {scenario: " << (kScenarios / "ci_bump_corridor.yaml").string()
                       << ", methods: [roughness], seeds: [8, 9], set: {mission.timeout: 20}}\n";
  const fs::path out = dir_ / "out";
  const pid_t pid = Start({"suite", suite.string(), "--quiet", "--out", out.string()});
  const fs::path first = out / "ci_flat_straight-seed7" / "blind" / "run.json";
  ASSERT_TRUE(WaitFor(pid, 120, [&] { return fs::exists(first); }))
      << ReadFileText(dir_ / "stderr.txt");
  kill(pid, SIGINT);
  EXPECT_EQ(Finish(pid), 130);
  const std::string err = ReadFileText(dir_ / "stderr.txt");
  EXPECT_THAT(err, HasSubstr("interrupted by SIGINT"));
  EXPECT_THAT(err, HasSubstr("suite --resume continues"));
  EXPECT_TRUE(fs::is_regular_file(first)) << "the finished world stays";
  EXPECT_FALSE(fs::exists(out / "ci_bump_corridor-seed8")) << "stopped while running";
  EXPECT_FALSE(fs::exists(out / "ci_bump_corridor-seed9")) << "never started";
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(StagingLeft(out).empty());

  const auto r = RunCommand(ShellQuoted(kExe) + " suite " + ShellQuoted(suite.string()) +
                                " --resume --out " + ShellQuoted(out.string()),
                            dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("1 complete already (--resume)"));
  EXPECT_TRUE(fs::is_regular_file(out / "summary.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "ci_bump_corridor-seed9" / "roughness" / "run.json"));
}

TEST_F(InterruptTest, StagingOfAKilledProcessIsCleanedAndOnlyThat) {
  char host_buf[HOST_NAME_MAX + 1] = "";
  ASSERT_EQ(gethostname(host_buf, sizeof(host_buf)), 0);
  const std::string host = host_buf;
  // A pid no process has: the largest below pid_max that kill() does not find.
  pid_t dead = 4194000;
  while (kill(dead, 0) == 0 || errno != ESRCH) --dead;
  const fs::path out = dir_ / "out";
  auto stage = [&](const std::string& name, const std::string& owner) {
    fs::create_directories(out / name / "world");
    std::ofstream(out / name / "world" / "run.json") << "{}";
    std::ofstream(out / name / ".owner") << owner << "\n";
  };
  // Gone: its owner's lock is free. Alive: this test holds the lock. Another host's: its lock
  // says nothing here, kept. No owner file (an older binary's): kept but for --resume.
  stage(".staging-" + host + "-" + std::to_string(dead), host + " " + std::to_string(dead));
  const std::string live = ".staging-" + host + "-" + std::to_string(getpid());
  stage(live, host + " " + std::to_string(getpid()));
  const int lock = open((out / live / ".owner").c_str(), O_RDONLY);
  ASSERT_GE(lock, 0);
  ASSERT_EQ(flock(lock, LOCK_EX), 0);
  stage(".staging-elsewhere-" + std::to_string(dead), "elsewhere " + std::to_string(dead));
  fs::create_directories(out / ".staging-12345-world2");
  const auto r = RunCommand(ShellQuoted(kExe) + " scene " +
                                ShellQuoted((kScenarios / "ci_flat_straight.yaml").string()) +
                                " --quiet --out " + ShellQuoted(out.string()),
                            dir_);
  close(lock);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> left = StagingLeft(out);
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{".staging-12345-world2",
                                            ".staging-elsewhere-" + std::to_string(dead), live}));
  EXPECT_TRUE(fs::is_regular_file(out / "scene.json"));
}

TEST_F(InterruptTest, AnOutputDirectoryWithATrailingSlashCommits) {
  const fs::path out = dir_ / "out";
  const auto r = RunCommand(ShellQuoted(kExe) + " scene " +
                                ShellQuoted((kScenarios / "ci_flat_straight.yaml").string()) +
                                " --quiet --out " + ShellQuoted(out.string() + "/"),
                            dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(out / "scene.json"));
  EXPECT_TRUE(StagingLeft(out).empty());
}

TEST_F(InterruptTest, ACommitThatCannotCompleteChangesNothing) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out / "scene.json");  // a directory where the last file goes
  std::ofstream(out / "scene.xml") << "an older scene\n";
  const auto r = RunCommand(ShellQuoted(kExe) + " scene " +
                                ShellQuoted((kScenarios / "ci_flat_straight.yaml").string()) +
                                " --quiet --out " + ShellQuoted(out.string()),
                            dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("scene.json: is a directory"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // The older file is as it was, and nothing new arrived beside it.
  EXPECT_EQ(ReadFileText(out / "scene.xml"), "an older scene\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"scene.json", "scene.xml"}));
}

// A rename that fails after others succeeded (the staged file of the third is gone, which the
// check before moving cannot see): the files already replaced get their old contents back, the
// new file and the new folder go, and no staging is left.
TEST_F(InterruptTest, ACommitThatFailsHalfWayPutsBackWhatItReplaced) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  std::ofstream(out / "a.txt") << "old a\n";
  std::ofstream(out / "c.txt") << "old c\n";
  {
    StagedOutput staged(out);
    std::ofstream(staged.Path("a.txt")) << "new a\n";
    std::ofstream(staged.Path("sub/b.txt")) << "new b\n";
    std::ofstream(staged.Path("c.txt")) << "new c\n";
    fs::remove(staged.StagedPath("c.txt"));
    try {
      staged.Commit();
      ADD_FAILURE() << "Commit succeeded without c.txt";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("nothing was changed"));
    }
    EXPECT_EQ(ReadFileText(out / "a.txt"), "old a\n");
    EXPECT_EQ(ReadFileText(out / "c.txt"), "old c\n");
    EXPECT_FALSE(fs::exists(out / "sub"));
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.txt", "c.txt"}));
}

}  // namespace
}  // namespace rover::bench
