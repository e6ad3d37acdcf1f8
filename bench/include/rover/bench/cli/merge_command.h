// `rover-bench merge DIR... --out DIR`: joins the outputs of `suite --shard I/N` into one
// directory that looks like the unsharded suite's output.
#ifndef ROVER_BENCH_CLI_MERGE_COMMAND_H_
#define ROVER_BENCH_CLI_MERGE_COMMAND_H_

#include <filesystem>
#include <vector>

namespace rover::bench {

struct MergeOptions {
  std::vector<std::filesystem::path> inputs;
  std::filesystem::path out;
  bool quiet = false;  // no table
  bool no_report = false;  // no index.html
};

// Finds each input's runs (from its summary.json, else from the run.json files under it),
// refuses a (scenario, method, seed) or a world directory found in two inputs, links (or
// copies) every world directory into `out` and writes summary.json, summary.md and (unless
// no_report) index.html over all the runs: in suite order (by "suite_index") when every run
// has one, else by scenario and method in order of first appearance over the inputs as given,
// and seed. All or nothing: staged and
// moved into place at the end. Throws InputError on bad input.
int RunMerge(const MergeOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_MERGE_COMMAND_H_
