// libFuzzer target: the summary.json reader of `rover-bench check`
// (rover/bench/score/summary.h, ParseSummary), then the comparison `check` makes, of the
// summary with itself.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "rover/bench/cli/check_command.h"
#include "rover/bench/score/summary.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rover::fuzz::RunReader("fuzz_summary", [&] {
    const nlohmann::json summary =
        rover::bench::ParseSummary(rover::fuzz::AsText(data, size), "input.json");
    rover::bench::CompareSummaries(summary, summary, 0.1, 0.02);
  });
  return 0;
}
