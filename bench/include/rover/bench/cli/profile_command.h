// `rover-bench profile SUMMARY.json|DIR`: where the wall time of the runs of a `run` or a
// `suite` went, by stage, from the `perf` blocks of its summary.json: the table a change to
// the loop is measured with (issue 9), regenerated rather than retyped.
#ifndef ROVER_BENCH_CLI_PROFILE_COMMAND_H_
#define ROVER_BENCH_CLI_PROFILE_COMMAND_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace rover::bench {

struct ProfileOptions {
  std::filesystem::path summary;  // a summary.json, or the directory holding one
};

// The stages of run.json's perf.stages_s, in the table's order.
inline constexpr const char* kProfileStages[] = {
    "setup",      "physics",   "lidar",   "lidar_wait", "map_ingest",
    "map_update", "speed_map", "planner", "control",    "ground_truth"};

// A markdown table per (scenario, method), in order of first appearance, over the runs that
// have a perf block: runs, simulated and wall seconds (sums), the real-time factor (sum of
// simulated over sum of wall time), the mean seconds per run of each stage, the LiDAR's rays
// per second of its busy time, map points per second of ingest and update, and the mean peak
// RSS. `lidar` is the casting threads' busy time (beside the main thread when pipelined), the
// other stages the main thread's; `control` excludes the planner. A last line gives the runs'
// wall time summed over the whole summary (a suite with --jobs N takes about 1/N of it).
// Throws InputError naming the key when a perf block has a field of the wrong type.
std::string ProfileMarkdown(const nlohmann::json& summary);

// Reads the summary (ReadSummary: InputError naming the file), prints ProfileMarkdown on
// stdout. Returns 0.
int RunProfile(const ProfileOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_PROFILE_COMMAND_H_
