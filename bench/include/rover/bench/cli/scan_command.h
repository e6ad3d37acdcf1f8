// `rover-bench scan` (docs/cli.md#scan): the rover is placed at its start pose and settles on the
// ground; then the HDL-32E scans for N revolutions, each physics step firing the lasers due in
// it. Writes DIR/scan.pcd (x y z intensity ring t) and DIR/scan.json.
#ifndef ROVER_BENCH_CLI_SCAN_COMMAND_H_
#define ROVER_BENCH_CLI_SCAN_COMMAND_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rover::bench {

struct ScanOptions {
  std::filesystem::path scenario;
  std::vector<std::pair<std::string, std::string>> sets;
  std::optional<uint64_t> seed;
  int revolutions = 1;
  std::string frame = "world";  // or "sensor": points in the sensor frame at the scan start
  double settle_s = 1.5;        // simulated seconds the rover settles before the scan
  std::filesystem::path out;
  std::string command_line;
  bool quiet = false;
};

int RunScan(const ScanOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_SCAN_COMMAND_H_
