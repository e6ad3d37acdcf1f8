// The suite file of `rover-bench suite` (docs/cli.md#suite): version 1, a name, a description and a
// non-empty list `runs` of {scenario, methods, seeds, set}. Read here into its entries; the
// suite command loads each entry's scenario and runs it.
#ifndef ROVER_BENCH_COMMON_SUITE_FILE_H_
#define ROVER_BENCH_COMMON_SUITE_FILE_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rover::bench {

// One entry of `runs`.
struct SuiteEntry {
  std::filesystem::path scenario;  // the suite file's directory / the entry's scenario
  std::string methods = "roughness,pta";  // as listed: comma-separated, or all
  std::vector<std::pair<std::string, std::string>> sets;  // --set KEY, VALUE as YAML text
  std::vector<std::optional<uint64_t>> seeds;  // none given: {nullopt}, the scenario's own
  std::string key;                             // "runs.3", for messages
  std::string place;                           // "suite.yaml:12:5: runs.3", for messages
};

// Reads a suite file. Throws InputError naming the file, line:column and key: unreadable, not
// YAML, aliases that nest deeper or expand to more values than a scenario may
// (rover/scenarios/yaml_limits.h), a key given twice in one mapping, an unknown key, a
// version other than 1, no runs, or an entry without a scenario or with methods, seeds or set
// of the wrong shape (seeds are integers >= 0).
std::vector<SuiteEntry> ReadSuite(const std::filesystem::path& file);

// The same for a suite's text: `source` names it in messages, and the scenarios are relative
// to `base`.
std::vector<SuiteEntry> ParseSuite(std::string_view yaml, const std::string& source,
                                   const std::filesystem::path& base);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_SUITE_FILE_H_
