// `rover-bench terrain`: a scenario's terrain as a person reads it, before any simulation: a
// shaded relief with the named features labelled, the ground truth of docs/algorithms.md §8
// (smooth / rough / hazard per map cell) and their numbers per feature.
#ifndef ROVER_BENCH_CLI_TERRAIN_COMMAND_H_
#define ROVER_BENCH_CLI_TERRAIN_COMMAND_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rover::bench {

struct TerrainOptions {
  std::filesystem::path scenario;
  std::vector<std::pair<std::string, std::string>> sets;  // --set KEY=VALUE, in order
  std::optional<uint64_t> seed;
  std::filesystem::path out;
  std::string command_line;
  bool quiet = false;
};

// Writes DIR/terrain.png, DIR/truth.png, DIR/truth.tif (class 0/1/2, NaN unknown) and
// DIR/terrain.json. Throws InputError on a bad scenario (exit 2); writes nothing on failure.
int RunTerrain(const TerrainOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_TERRAIN_COMMAND_H_
