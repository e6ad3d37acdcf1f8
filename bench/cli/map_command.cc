#include "bench/cli/map_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench/common/input_error.h"
#include "bench/common/output_dir.h"
#include "bench/io/point_cloud.h"
#include "bench/io/raster_io.h"
#include "bench/report/map_image.h"
#include "bench/report/regions.h"
#include "rover/bench/version.h"
#include "rover/core/grid_index.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "scenarios/params_table.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using scenarios::AlgorithmParams;
using scenarios::ParamsToJson;
using scenarios::SetParam;
using scenarios::ValidateParams;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// A raster over the whole box is allocated per layer: refuse inputs whose extent would make
// that absurd (an outlier point 1000 km away) with a message instead of running out of memory.
constexpr int64_t kMaxRasterCells = 64'000'000;

struct Input {
  std::vector<Point> points;
  nlohmann::json json;  // what was read, for map.json
  std::optional<CellBox> extent;  // DEM: the cells the raster covers
};

// Checks --resolution and the cell size against it. Runs before the parameters are validated,
// so that a cell too small for the DEM is reported as such rather than as a parameter (omega)
// that the user never set and that is only out of range because of that cell size.
void CheckDemGeometry(const MapOptions& o, double cell_size) {
  if (o.resolution == 0.0) {
    throw InputError("--dem " + o.dem.string() +
                     ": --resolution R is required (the DEM pixel spacing in metres, > 0)");
  }
  if (!(o.resolution > 0.0) || !std::isfinite(o.resolution)) {
    std::ostringstream m;
    m << "--resolution: expected the DEM pixel spacing in metres (> 0), found " << o.resolution;
    throw InputError(m.str());
  }
  // A non-positive or non-finite cell size is left to ValidateParams, which names it.
  if (cell_size > 0.0 && std::isfinite(cell_size) && cell_size < 2.0 * o.resolution - 1e-12) {
    std::ostringstream m;
    m << "--cell " << cell_size << ": a cell must span at least 2 DEM pixels ("
      << 2.0 * o.resolution << " m at --resolution " << o.resolution << ")";
    throw InputError(m.str());
  }
}

// The caller has run CheckDemGeometry.
Input ReadDemInput(const MapOptions& o, double cell_size) {
  const RasterValues heights = ReadDem(o.dem, o.z_scale, o.z_offset);
  Input in;
  const auto rows = heights.rows(), cols = heights.cols();
  in.points.reserve(static_cast<size_t>(rows * cols));
  int64_t nodata = 0;
  for (int64_t r = 0; r < rows; ++r) {
    // North-up: row 0 is the largest y; the raster's lower-left corner is the world origin.
    const double y = (static_cast<double>(rows - 1 - r) + 0.5) * o.resolution;
    for (int64_t c = 0; c < cols; ++c) {
      const float z = heights(r, c);
      if (std::isnan(z)) {
        ++nodata;
        continue;
      }
      in.points.push_back({(static_cast<double>(c) + 0.5) * o.resolution, y, z, 0.0});
    }
  }
  in.extent = CellBox{0, 0, static_cast<int64_t>(std::ceil(cols * o.resolution / cell_size - 1e-9)),
                      static_cast<int64_t>(std::ceil(rows * o.resolution / cell_size - 1e-9))};
  in.json = {{"kind", "dem"},         {"file", o.dem.string()},   {"rows", rows},
             {"cols", cols},          {"resolution", o.resolution}, {"z_scale", o.z_scale},
             {"z_offset", o.z_offset}, {"nodata_pixels", nodata}};
  const double per_axis = cell_size / o.resolution;
  in.json["pixels_per_cell"] = per_axis * per_axis;
  return in;
}

Input ReadPointsInput(const MapOptions& o) {
  PointCloud cloud = ReadPointCloud(o.points);
  Input in;
  in.points = std::move(cloud.points);
  in.json = {{"kind", "points"},
             {"file", o.points.string()},
             {"format", cloud.stats.format},
             {"points_read", cloud.stats.points_read},
             {"dropped_nonfinite", cloud.stats.dropped_nonfinite},
             {"has_time", cloud.stats.has_time}};
  return in;
}

CellBox Union(const CellBox& a, const CellBox& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.i_min, b.i_min), std::min(a.j_min, b.j_min), std::max(a.i_max, b.i_max),
          std::max(a.j_max, b.j_max)};
}

struct LayerStats {
  int64_t cells = 0, known = 0;
  double mean = 0, max = 0;
  int64_t at_least_half = 0;  // known cells with value >= 0.5
};

LayerStats Stats(const Raster& r) {
  LayerStats s;
  s.cells = r.rows() * r.cols();
  double sum = 0;
  for (float v : r.values.reshaped()) {
    if (std::isnan(v)) continue;
    ++s.known;
    sum += v;
    s.max = std::max(s.max, static_cast<double>(v));
    s.at_least_half += v >= 0.5f;
  }
  s.mean = s.known > 0 ? sum / s.known : 0.0;
  return s;
}

nlohmann::json StatsJson(const LayerStats& s, const char* fraction_name) {
  const double known = static_cast<double>(std::max<int64_t>(s.known, 1));
  return {{"known_cells", s.known},
          {"known_fraction", s.cells ? static_cast<double>(s.known) / s.cells : 0.0},
          {"mean", s.mean},
          {"max", s.max},
          {fraction_name, static_cast<double>(s.at_least_half) / known}};
}

std::vector<RoughnessLayer> LayersToWrite(const std::vector<std::string>& names) {
  std::vector<RoughnessLayer> layers;
  for (const std::string& n : names) {
    if (n == "all") {
      for (int l = 0; l < kNumRoughnessLayers; ++l) layers.push_back(static_cast<RoughnessLayer>(l));
      continue;
    }
    const auto layer = ParseRoughnessLayer(n);
    if (!layer) {
      std::string known;
      for (int l = 0; l < kNumRoughnessLayers; ++l) {
        known += (l ? ", " : "") + std::string(LayerName(static_cast<RoughnessLayer>(l)));
      }
      throw InputError("--layers: unknown layer '" + n + "', expected 'all' or one of " + known);
    }
    layers.push_back(*layer);
  }
  return layers;
}

}  // namespace

int RunMap(const MapOptions& o) {
  const Clock::time_point start = Clock::now();
  if (o.dem.empty() == o.points.empty()) {
    throw InputError("map: give exactly one input, --dem FILE --resolution R or --points FILE");
  }
  if (o.out.empty()) throw InputError("map: --out DIR is required");

  AlgorithmParams params;
  if (o.cell) params.map.cell_size = params.pta.cell_size = *o.cell;
  for (const auto& [key, value] : o.sets) SetParam(params, key, value);
  if (!o.dem.empty()) CheckDemGeometry(o, params.map.cell_size);
  ValidateParams(params);
  if (params.map.cell_size != params.pta.cell_size) {
    throw InputError("map.cell_size and pta.cell_size differ (" +
                     std::to_string(params.map.cell_size) + " vs " +
                     std::to_string(params.pta.cell_size) +
                     " m): the two maps share one raster; use --cell to set both");
  }
  const double cs = params.map.cell_size;
  if (!o.dem.empty()) {
    // n x n pixel centres per cell have an (x, y) variance of (n^2 - 1) / 12 pixel^2 along each
    // axis: at or below omega, Eq. 9 gives every cell coverage 0 and so roughness near 1.
    const double n = std::floor(cs / o.resolution + 1e-9);
    const double variance = (n * n - 1.0) / 12.0 * o.resolution * o.resolution;
    if (variance <= params.map.omega) {
      std::cerr << "rover-bench: warning: with " << n << " x " << n
                << " DEM pixels per cell the (x, y) variance of a cell is " << variance
                << " m^2 <= map.omega = " << params.map.omega
                << " m^2, so every cell has coverage 0 (Eq. 9); use a larger --cell or a "
                   "smaller --set map.omega\n";
    }
  }
  const std::vector<RoughnessLayer> extra_layers = LayersToWrite(o.layers);
  const std::vector<Region> regions =
      o.features.empty() ? std::vector<Region>{} : ReadRegions(o.features);

  Clock::time_point t = Clock::now();
  Input in = o.dem.empty() ? ReadPointsInput(o) : ReadDemInput(o, cs);
  const double read_s = Seconds(t);

  RoughnessMap roughness(params.map);
  PtaMap pta(params.pta);
  t = Clock::now();
  roughness.AddPoints(in.points);
  const double ingest_roughness_s = Seconds(t);
  t = Clock::now();
  const RoughnessUpdateStats rstats = roughness.Update();
  const double update_roughness_s = Seconds(t);
  t = Clock::now();
  pta.AddPoints(in.points);
  pta.Update();
  const double pta_s = Seconds(t);

  const CellBox box = in.extent ? *in.extent : Union(roughness.DataBounds(), pta.DataBounds());
  if (box.empty()) {
    throw InputError((o.dem.empty() ? o.points : o.dem).string() +
                     ": no usable point (every point was NaN, infinite or missing)");
  }
  if (box.rows() * box.cols() > kMaxRasterCells) {
    std::ostringstream m;
    m << (o.dem.empty() ? o.points : o.dem).string() << ": the points span "
      << box.cols() * cs << " m x " << box.rows() * cs << " m, " << box.cols() << " x "
      << box.rows() << " cells at " << cs << " m; at most " << kMaxRasterCells
      << " cells fit in one raster (use a larger --cell, or crop the input)";
    throw InputError(m.str());
  }

  const Raster r_roughness = roughness.Rasterize(RoughnessLayer::kRoughness, box);
  const Raster r_pta = pta.Rasterize(PtaLayer::kScore, box);
  const LayerStats s_rough = Stats(r_roughness);
  const LayerStats s_pta = Stats(pta.Rasterize(PtaLayer::kObstacle, box));

  StagedOutput out(o.out);
  nlohmann::json files = nlohmann::json::object();
  auto tif = [&](const std::string& name, const Raster& r, const std::string& what) {
    WriteGeoTiff(out.Path(name), r, what);
    files[name] = what;
  };
  tif("roughness.tif", r_roughness, "roughness r in [0, 1] (Loh et al. Eq. 23), NaN unknown");
  tif("pta.tif", r_pta,
      "PTA obstacle score in [0, 1]; obstacle where > " + std::to_string(1 - params.pta.alpha));
  for (RoughnessLayer l : extra_layers) {
    if (l == RoughnessLayer::kRoughness) continue;
    const std::string name = "layers/" + std::string(LayerName(l)) + ".tif";
    tif(name, roughness.Rasterize(l, box), std::string(LayerName(l)));
  }

  // Pictures in the paper's style, the two methods side by side.
  PanelStyle rough_style;
  rough_style.title = "Roughness (Loh et al.)";
  rough_style.kind = PanelKind::kRoughness;
  PanelStyle pta_style;
  pta_style.title = "PTA (Thrun et al.)";
  pta_style.kind = PanelKind::kPta;
  pta_style.pta_threshold = 1.0 - params.pta.alpha;
  PanelLayout rough_layout, pta_layout;
  cv::Mat rough_png = RenderLayerPanel(r_roughness, rough_style, &rough_layout);
  cv::Mat pta_png = RenderLayerPanel(r_pta, pta_style, &pta_layout);
  DrawRegions(rough_png, rough_layout, r_roughness, regions);
  DrawRegions(pta_png, pta_layout, r_pta, regions);
  WritePng(out.Path("roughness.png"), rough_png);
  WritePng(out.Path("pta.png"), pta_png);
  std::ostringstream caption;
  caption << (o.dem.empty() ? o.points : o.dem).filename().string() << "  |  cell " << cs
          << " m, K " << params.map.K << ", delta " << params.map.delta << " m  |  "
          << in.points.size() << " points, " << s_rough.known << " known cells  |  rough (r >= 0.5) "
          << std::fixed << std::setprecision(1)
          << 100.0 * s_rough.at_least_half / std::max<int64_t>(1, s_rough.known)
          << "%, PTA obstacle "
          << 100.0 * s_pta.at_least_half / std::max<int64_t>(1, s_pta.known) << "%";
  WritePng(out.Path("comparison.png"), SideBySide({rough_png, pta_png}, caption.str()));
  files["roughness.png"] = "roughness picture";
  files["pta.png"] = "PTA picture";
  files["comparison.png"] = "roughness and PTA side by side";

  nlohmann::json j;
  j["origin"] = {r_roughness.origin_x(), r_roughness.origin_y()};
  j["cell_size"] = cs;
  j["rows"] = box.rows();
  j["cols"] = box.cols();
  j["cell_box"] = {{"i_min", box.i_min}, {"j_min", box.j_min}, {"i_max", box.i_max},
                   {"j_max", box.j_max}};
  j["input"] = in.json;
  j["input"]["points_used"] = roughness.points_added();
  // Point cloud readers drop non-finite points themselves; the maps drop any others, and the
  // finite ones beyond kMaxMapCoordinate (FLT_MAX markers, a corrupt binary cloud).
  const int64_t out_of_range = roughness.points_out_of_range();
  const int64_t dropped = roughness.points_dropped() - out_of_range +
                          in.json.value("dropped_nonfinite", int64_t{0});
  j["input"]["dropped_nonfinite"] = dropped;
  j["input"]["dropped_out_of_range"] = out_of_range;
  j["params"] = ParamsToJson(params);
  j["roughness"] = StatsJson(s_rough, "rough_fraction");
  j["pta"] = StatsJson(s_pta, "obstacle_fraction");
  if (!regions.empty()) j["features"] = RegionStats(regions, r_roughness, r_pta, 1 - params.pta.alpha);
  j["files"] = files;
  j["perf"] = {{"read_s", read_s},
               {"roughness_ingest_s", ingest_roughness_s},
               {"roughness_update_s", update_roughness_s},
               {"roughness_cells_fitted", rstats.cells_fitted},
               {"pta_s", pta_s},
               {"ingest_points_per_s",
                ingest_roughness_s > 0 ? static_cast<double>(in.points.size()) / ingest_roughness_s : 0.0},
               {"roughness_map_mb", static_cast<double>(roughness.MemoryBytes()) / 1e6},
               {"pta_map_mb", static_cast<double>(pta.MemoryBytes()) / 1e6},
               {"wall_time_s", Seconds(start)}};
  j["version"] = ROVER_BENCH_VERSION;
  j["command"] = o.command_line;
  {
    std::ofstream f(out.Path("map.json"));
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write map.json in " + o.out.string());
  }
  out.Commit();

  if (!o.quiet) {
    std::cout << std::fixed << std::setprecision(1) << "map: " << in.points.size()
              << " points -> " << box.cols() << " x " << box.rows() << " cells of " << cs
              << " m; roughness known " << 100.0 * s_rough.known / s_rough.cells
              << "%, rough (r >= 0.5) "
              << 100.0 * s_rough.at_least_half / std::max<int64_t>(1, s_rough.known)
              << "%; PTA obstacle "
              << 100.0 * s_pta.at_least_half / std::max<int64_t>(1, s_pta.known) << "%\n";
    if (dropped > 0) std::cout << "map: dropped " << dropped << " non-finite points\n";
    if (out_of_range > 0) {
      std::cout << "map: dropped " << out_of_range << " points with a coordinate beyond +-"
                << std::defaultfloat << kMaxMapCoordinate << " m\n";
    }
    std::cout << "map: wrote " << out.files().size() << " files to " << o.out.string() << "\n";
  }
  return 0;
}

}  // namespace rover::bench
