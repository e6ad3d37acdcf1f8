// `rover-bench map`: the terrain methods' maps (by default the roughness map and PTA) of a DEM
// or a point cloud, offline, without the simulator.
#ifndef ROVER_BENCH_CLI_MAP_COMMAND_H_
#define ROVER_BENCH_CLI_MAP_COMMAND_H_

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rover::bench {

struct MapOptions {
  std::filesystem::path dem;     // any raster GDAL reads (one band of heights), or empty
  // m per DEM pixel: required with a DEM without georeferencing; with one that has it, 0 or
  // its own pixel size.
  double resolution = 0.0;
  double z_scale = 0.001;        // m per DEM count (16-bit DEMs without units)
  double z_offset = 0.0;         // m added to every DEM count's height (likewise)
  bool z_given = false;          // --z-scale or --z-offset given: the DEM must be of counts
  std::filesystem::path points;  // a PCD, PLY or text cloud, or empty
  std::optional<double> cell;    // m; sets map.cell_size and pta.cell_size
  std::vector<std::pair<std::string, std::string>> sets;  // --set KEY=VALUE, in order
  std::string methods = "roughness,pta";  // --method: the maps to build (from points alone)
  // Extra layers to write: "all", NAME, METHOD.NAME or METHOD.all (map_command.cc).
  std::vector<std::string> layers;
  std::filesystem::path features;   // optional JSON of named regions to label and score
  std::filesystem::path out;
  std::string command_line;         // recorded in map.json
  bool quiet = false;
};

// Runs the command. Returns 0; throws InputError on bad input (exit 2) and lets other
// exceptions through (exit 3). Writes nothing unless everything succeeded.
int RunMap(const MapOptions& options);

}  // namespace rover::bench

#endif  // ROVER_BENCH_CLI_MAP_COMMAND_H_
