// libFuzzer target: the scenario reader (rover/scenarios/scenario.h) on the input as a
// scenario file, with the part after the first NUL byte, if any, as one `--set KEY=VALUE`;
// a scenario read is expanded (ExpandedYaml) and read back, which must give the same scenario.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.h"
#include "rover/scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input = rover::fuzz::AsText(data, size);
  const size_t nul = input.find('\0');
  const std::string_view yaml = input.substr(0, nul);
  std::vector<rover::scenarios::Setting> sets;
  if (nul != std::string_view::npos) {
    const std::string_view set = input.substr(nul + 1);
    const size_t eq = set.find('=');
    if (eq == std::string_view::npos || eq == 0) return 0;  // main.cc refuses it first
    sets.emplace_back(std::string(set.substr(0, eq)), std::string(set.substr(eq + 1)));
  }
  rover::fuzz::RunReader("fuzz_scenario", [&] {
    const rover::scenarios::Scenario s = rover::scenarios::ParseScenario(yaml, "input.yaml", sets);
    const std::string expanded = rover::scenarios::ExpandedYaml(s);
    if (!(rover::scenarios::ParseScenario(expanded, "expanded.yaml") == s)) {
      std::fprintf(stderr, "fuzz_scenario: finding: the expanded scenario reads back different:\n%s",
                   expanded.c_str());
      std::abort();
    }
  });
  return 0;
}
