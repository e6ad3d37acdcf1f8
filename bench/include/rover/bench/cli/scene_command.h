// `rover-bench scene`: the MuJoCo world of a scenario as files stock MuJoCo tools open
// (docs/cli.md#scene): DIR/scene.xml, the heightfield it references and DIR/scene.json.
#ifndef ROVER_BENCH_CLI_SCENE_COMMAND_H_
#define ROVER_BENCH_CLI_SCENE_COMMAND_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rover::bench {

struct SceneOptions {
  std::filesystem::path scenario;
  std::vector<std::pair<std::string, std::string>> sets;  // --set KEY=VALUE, in order
  std::optional<uint64_t> seed;                           // --seed overrides the scenario's
  // Spacing of the physics heightfield's vertices (m); 0 = the terrain's resolution.
  double hfield_resolution = 0;
  std::filesystem::path out;
  std::string command_line;  // recorded in scene.json
  bool quiet = false;
};

// Runs the command. Returns 0; throws InputError on bad input (exit 2) and lets other
// exceptions through (exit 3). Writes nothing unless everything succeeded.
int RunScene(const SceneOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_SCENE_COMMAND_H_
