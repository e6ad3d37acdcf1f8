#include "rover/bench/cli/map_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <span>
#include <sstream>

#include <nlohmann/json.hpp>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/output_dir.h"
#include "rover/bench/io/point_cloud.h"
#include "rover/bench/io/raster_io.h"
#include "rover/bench/report/map_image.h"
#include "rover/bench/report/regions.h"
#include "rover/bench/run/closed_loop.h"
#include "rover/bench/version.h"
#include "rover/core/grid_index.h"
#include "rover/core/pta.h"
#include "rover/core/roughness.h"
#include "rover/core/terrain_method.h"
#include "rover/scenarios/memory_limit.h"
#include "rover/scenarios/params_table.h"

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
// What each cell of the box costs besides the maps' own cells, in the memory estimate: a float
// per layer written and the pictures' pixels, for a few layers.
constexpr double kRasterBytesPerCell = 64;

struct Input {
  std::vector<Point> points;
  nlohmann::json json;  // what was read, for map.json
  std::optional<CellBox> extent;  // DEM: the cells the raster covers
  std::string crs_wkt;  // DEM: its CRS, which the layers are written in ("" = the local frame)
};

// Where a DEM's pixels are, before any is read: from its georeferencing, or --resolution with
// the lower-left corner at the world origin.
struct DemGeometry {
  RasterFile file;
  DemSamples samples;
  double west = 0, south = 0;    // m, the raster's south-west corner
  double pixel_x = 0, pixel_y = 0;  // m
};

// Opens the DEM and checks --resolution, --z-scale and the cell size against it. Runs before
// the parameters are validated, so that a cell too small for the DEM is reported as such
// rather than as a parameter (omega) that the user never set and that is only out of range
// because of that cell size.
DemGeometry OpenDemInput(const MapOptions& o, double cell_size) {
  if (o.resolution != 0.0 && !(o.resolution > 0.0 && std::isfinite(o.resolution))) {
    std::ostringstream m;
    m << "--resolution: expected the DEM pixel spacing in metres (> 0), found " << o.resolution;
    throw InputError(m.str());
  }
  DemGeometry g{OpenRasterFile(o.dem), {}};
  g.samples = DemSamplesOf(g.file);
  if (o.z_given && !g.samples.counts) {
    throw InputError("--dem " + o.dem.string() + ": --z-scale and --z-offset apply to 16-bit " +
                     "counts without units; this file holds heights (" + g.file.Describe() +
                     (g.file.scale || g.file.offset || !g.file.unit.empty()
                          ? ", scaled by the file)"
                          : ", in metres)"));
  }
  if (g.file.georef) {
    const RasterGeoreference& r = *g.file.georef;
    g.west = r.west;
    g.south = r.north - static_cast<double>(g.file.rows) * r.pixel_y;
    g.pixel_x = r.pixel_x;
    g.pixel_y = r.pixel_y;
    if (o.resolution != 0.0 && (std::abs(o.resolution - r.pixel_x) > 1e-9 * r.pixel_x ||
                                std::abs(o.resolution - r.pixel_y) > 1e-9 * r.pixel_y)) {
      std::ostringstream m;
      m << "--resolution " << o.resolution << " contradicts --dem " << o.dem.string()
        << ", whose georeferencing gives pixels of " << r.pixel_x << " x " << r.pixel_y
        << " m: leave --resolution out";
      throw InputError(m.str());
    }
  } else {
    if (o.resolution == 0.0) {
      throw InputError("--dem " + o.dem.string() +
                       ": --resolution R is required (the DEM pixel spacing in metres, > 0): "
                       "the file has no georeferencing");
    }
    g.pixel_x = g.pixel_y = o.resolution;
  }
  // A non-positive or non-finite cell size is left to ValidateParams, which names it.
  const double pixel = std::max(g.pixel_x, g.pixel_y);
  if (cell_size > 0.0 && std::isfinite(cell_size) && cell_size < 2.0 * pixel - 1e-12) {
    std::ostringstream m;
    m << "--cell " << cell_size << ": a cell must span at least 2 DEM pixels (" << 2.0 * pixel
      << " m with pixels of " << pixel << " m)";
    throw InputError(m.str());
  }
  return g;
}

Input ReadDemInput(const MapOptions& o, const DemGeometry& g, double cell_size) {
  const double px = g.pixel_x, py = g.pixel_y;
  const auto rows = g.file.rows, cols = g.file.cols;
  const double east = g.west + static_cast<double>(cols) * px;
  const double north = g.south + static_cast<double>(rows) * py;
  if (std::max({std::abs(g.west), std::abs(east), std::abs(g.south), std::abs(north)}) >
      kMaxMapCoordinate) {
    std::ostringstream m;
    m << "--dem " << o.dem.string() << ": " << cols << " x " << rows << " pixels of " << px
      << " x " << py << " m span x in [" << g.west << ", " << east << "], y in [" << g.south
      << ", " << north << "] m; expected within +-" << kMaxMapCoordinate
      << " m (the maps' coordinate range)";
    throw InputError(m.str());
  }
  // Each pixel becomes a point, and the maps cover the DEM's cells: counted in the reader's
  // memory estimate before it decodes a pixel.
  const double cells_per_pixel = (px / cell_size) * (py / cell_size);
  const RasterValues heights = ReadDemHeights(
      g.file, o.z_scale, o.z_offset, sizeof(Point) + cells_per_pixel * kRasterBytesPerCell);
  Input in;
  in.points.reserve(static_cast<size_t>(rows * cols));
  int64_t nodata = 0;
  for (int64_t r = 0; r < rows; ++r) {
    // North-up: row 0 is the largest y.
    const double y = g.south + (static_cast<double>(rows - 1 - r) + 0.5) * py;
    for (int64_t c = 0; c < cols; ++c) {
      const float z = heights(r, c);
      if (std::isnan(z)) {
        ++nodata;
        continue;
      }
      in.points.push_back({g.west + (static_cast<double>(c) + 0.5) * px, y, z, 0.0});
    }
  }
  in.extent = CellBox{static_cast<int64_t>(std::floor(g.west / cell_size + 1e-9)),
                      static_cast<int64_t>(std::floor(g.south / cell_size + 1e-9)),
                      static_cast<int64_t>(std::ceil(east / cell_size - 1e-9)),
                      static_cast<int64_t>(std::ceil(north / cell_size - 1e-9))};
  in.json = {{"kind", "dem"},
             {"file", o.dem.string()},
             {"format", g.file.format},
             {"rows", rows},
             {"cols", cols},
             {"georeferenced", g.file.georef.has_value()},
             {"pixel_size", {px, py}},
             {"extent", {g.west, g.south, east, north}},
             {"heights", g.samples.counts ? "counts * z_scale + z_offset" : "the file's, m"},
             {"z_scale", o.z_scale},
             {"z_offset", o.z_offset},
             {"nodata_pixels", nodata}};
  if (px == py) in.json["resolution"] = px;
  if (g.file.georef) {
    in.json["crs"] = g.file.georef->crs_name;
    // The layers are written in the DEM's CRS when its coordinates are the maps' (metres).
    if (g.file.georef->crs_unit_metres == 1.0) in.crs_wkt = g.file.georef->crs_wkt;
  }
  in.json["pixels_per_cell"] = (cell_size / px) * (cell_size / py);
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
  int64_t hazards = 0;  // known cells with a score >= the method's threshold
};

LayerStats Stats(const Raster& r, double threshold) {
  LayerStats s;
  s.cells = r.rows() * r.cols();
  double sum = 0;
  for (float v : r.values.reshaped()) {
    if (std::isnan(v)) continue;
    ++s.known;
    sum += v;
    s.max = std::max(s.max, static_cast<double>(v));
    s.hazards += v >= threshold;
  }
  s.mean = s.known > 0 ? sum / s.known : 0.0;
  return s;
}

double HazardPercent(const LayerStats& s) {
  return 100.0 * static_cast<double>(s.hazards) /
         static_cast<double>(std::max<int64_t>(1, s.known));
}

nlohmann::json StatsJson(const LayerStats& s, double threshold) {
  const double known = static_cast<double>(std::max<int64_t>(s.known, 1));
  return {{"known_cells", s.known},
          {"known_fraction", s.cells ? static_cast<double>(s.known) / s.cells : 0.0},
          {"mean", s.mean},
          {"max", s.max},
          {"hazard_threshold", threshold},
          {"hazard_fraction", static_cast<double>(s.hazards) / known}};
}

// One map the command builds: the method and its state.
struct MapRun {
  const MethodInfo* info = nullptr;
  MethodContext context;
  std::unique_ptr<TerrainMethod> method;
  double ingest_s = 0, update_s = 0;
};

// The methods of --method: each must build its map from points alone.
std::vector<const MethodInfo*> MapMethods(const std::string& list) {
  std::vector<const MethodInfo*> methods = ParseMethods(list);
  for (const MethodInfo* m : methods) {
    if (!m->has_map || !m->uses_points || m->needs_truth) {
      throw InputError("--method " + list + ": " + m->name +
                       " does not build a map from points (it needs the simulator)");
    }
  }
  return methods;
}

std::string InputName(const MapOptions& o) { return (o.dem.empty() ? o.points : o.dem).string(); }

std::string ReadableNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The cells the maps will cover: the DEM's, or those of the points the maps take.
CellBox BoxOfInput(const Input& in, double cell_size) {
  if (in.extent) return *in.extent;
  CellBox box{std::numeric_limits<int64_t>::max(), std::numeric_limits<int64_t>::max(),
              std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::min()};
  for (const Point& p : in.points) {
    if (!InMapDomain(p.x, p.y, p.z, p.t)) continue;
    const CellIndex c = CellOf(p.x, p.y, cell_size);
    box = {std::min(box.i_min, c.i), std::min(box.j_min, c.j), std::max(box.i_max, c.i + 1),
           std::max(box.j_max, c.j + 1)};
  }
  return box.i_min <= box.i_max ? box : CellBox{};
}

// Before any map takes a point: the box must fit one raster, and the maps' chunks and the
// rasters the memory limit. A method's memory per chunk is measured on a map of one point.
void CheckMapSize(const MapOptions& o, const Input& in, const std::vector<MapRun>& runs,
                  double cell_size) {
  const CellBox box = BoxOfInput(in, cell_size);
  if (box.empty()) return;  // no usable point: reported after the maps
  const double cols = static_cast<double>(box.cols()), rows = static_cast<double>(box.rows());
  if (cols * rows > static_cast<double>(kMaxRasterCells)) {
    std::ostringstream m;
    m << InputName(o) << ": the points span " << cols * cell_size << " m x " << rows * cell_size
      << " m, " << box.cols() << " x " << box.rows() << " cells at " << cell_size
      << " m; at most " << kMaxRasterCells
      << " cells fit in one raster (use a larger --cell, or crop the input)";
    throw InputError(m.str());
  }
  const double box_chunks = (cols / kChunkSide + 1) * (rows / kChunkSide + 1);
  const double chunks = std::min(box_chunks, static_cast<double>(in.points.size()));
  double bytes = cols * rows * kRasterBytesPerCell * static_cast<double>(runs.size());
  for (const MapRun& run : runs) {
    std::unique_ptr<TerrainMethod> probe = MakeMethod(*run.info, run.context);
    const Point one{0.5 * cell_size, 0.5 * cell_size, 0.0, 0.0};
    probe->AddPoints(std::span<const Point>(&one, 1));
    probe->Finish();
    bytes += chunks * static_cast<double>(probe->counters().memory_bytes);
  }
  std::ostringstream what;
  what << "maps of " << box.cols() << " x " << box.rows() << " cells (" << in.points.size()
       << " points at --cell " << cell_size << " m)";
  CheckInputMemory(InputName(o), what.str(), bytes);
}

// One --layers entry: (method, layer, file name). `all`, `NAME`, `METHOD.NAME`, `METHOD.all`;
// an unqualified name is the first listed method's that has it. The first method's layers go
// to layers/NAME.tif, the others' to layers/METHOD.NAME.tif; a method's layer of its own name
// is METHOD.tif already.
struct LayerRequest {
  const MapRun* run = nullptr;
  std::string layer, file;
};

std::vector<LayerRequest> LayersToWrite(const std::vector<std::string>& specs,
                                        const std::vector<MapRun>& runs) {
  std::vector<LayerRequest> out;
  auto add = [&](const MapRun& run, const std::string& layer) {
    if (layer == run.info->name) return;
    const std::string file = &run == &runs.front() ? layer : run.info->name + "." + layer;
    for (const LayerRequest& r : out) {
      if (r.file == "layers/" + file + ".tif") return;
    }
    out.push_back({&run, layer, "layers/" + file + ".tif"});
  };
  auto known = [&] {
    std::string s;
    for (const MapRun& run : runs) {
      for (const std::string& l : run.method->LayerNames()) {
        s += (s.empty() ? "" : ", ") + run.info->name + "." + l;
      }
    }
    return s;
  };
  for (const std::string& spec : specs) {
    const size_t dot = spec.find('.');
    const std::string method = dot == std::string::npos ? "" : spec.substr(0, dot);
    const std::string layer = dot == std::string::npos ? spec : spec.substr(dot + 1);
    bool found = false;
    for (const MapRun& run : runs) {
      if (!method.empty() && run.info->name != method) continue;
      for (const std::string& l : run.method->LayerNames()) {
        if (layer != "all" && l != layer) continue;
        add(run, l);
        found = true;
      }
      if (found && layer != "all" && method.empty()) break;  // the first method that has it
    }
    if (!found) {
      throw InputError("--layers: unknown layer '" + spec +
                       "', expected 'all', METHOD.all or one of " + known() +
                       " (the method may be left out)");
    }
  }
  return out;
}

}  // namespace

int RunMap(const MapOptions& o) {
  const Clock::time_point start = Clock::now();
  if (o.dem.empty() == o.points.empty()) {
    throw InputError("map: give exactly one input, --dem FILE or --points FILE");
  }
  if (o.out.empty()) throw InputError("map: --out DIR is required");

  AlgorithmParams params;
  if (o.cell) {
    params.map.cell_size = params.pta.cell_size = *o.cell;
    // The methods' own defaults follow the grid (e.g. gestalt's patch within 16 cells).
    RoverLimits limits;
    limits.cell_size = *o.cell;
    for (const MethodInfo* m : MethodsWithOwnSection()) {
      params.methods[m->section] = m->default_params(limits);
    }
  }
  for (const auto& [key, value] : o.sets) SetParam(params, key, value);
  std::optional<DemGeometry> dem;
  if (!o.dem.empty()) dem = OpenDemInput(o, params.map.cell_size);
  ValidateParams(params);
  if (params.map.cell_size != params.pta.cell_size) {
    throw InputError("map.cell_size and pta.cell_size differ (" +
                     std::to_string(params.map.cell_size) + " vs " +
                     std::to_string(params.pta.cell_size) +
                     " m): the two maps share one raster; use --cell to set both");
  }
  const double cs = params.map.cell_size;
  if (dem) {
    // n pixel centres across a cell have an (x) variance of (n^2 - 1) / 12 pixel^2 along that
    // axis: at or below omega, Eq. 9 gives every cell coverage 0 and so roughness near 1.
    const double nx = std::floor(cs / dem->pixel_x + 1e-9);
    const double ny = std::floor(cs / dem->pixel_y + 1e-9);
    const double variance = std::min((nx * nx - 1.0) / 12.0 * dem->pixel_x * dem->pixel_x,
                                     (ny * ny - 1.0) / 12.0 * dem->pixel_y * dem->pixel_y);
    if (variance <= params.map.omega) {
      std::cerr << "rover-bench: warning: with " << nx << " x " << ny
                << " DEM pixels per cell the (x, y) variance of a cell is " << variance
                << " m^2 <= map.omega = " << params.map.omega
                << " m^2, so every cell has coverage 0 (Eq. 9); use a larger --cell or a "
                   "smaller --set map.omega\n";
    }
  }
  const std::vector<Region> regions =
      o.features.empty() ? std::vector<Region>{} : ReadRegions(o.features);

  std::vector<MapRun> runs;
  for (const MethodInfo* info : MapMethods(o.methods)) {
    MethodContext context;
    context.map = params.map;
    context.pta = params.pta;
    if (const auto it = params.methods.find(info->section); it != params.methods.end()) {
      context.params = it->second;
    }
    try {
      runs.push_back({info, context, MakeMethod(*info, context)});
    } catch (const std::invalid_argument& e) {  // a parameter bad only with this grid
      throw InputError(info->section + " parameters: " + e.what());
    }
  }
  const std::vector<LayerRequest> extra_layers = LayersToWrite(o.layers, runs);

  Clock::time_point t = Clock::now();
  Input in = dem ? ReadDemInput(o, *dem, cs) : ReadPointsInput(o);
  const double read_s = Seconds(t);
  CheckMapSize(o, in, runs, cs);

  CellBox data_box;
  for (MapRun& run : runs) {
    t = Clock::now();
    run.method->AddPoints(in.points);
    run.ingest_s = Seconds(t);
    t = Clock::now();
    run.method->Finish();
    run.update_s = Seconds(t);
    data_box = Union(data_box, run.method->DataBounds());
  }

  const CellBox box = in.extent ? *in.extent : data_box;
  if (box.empty() || runs.front().method->counters().points_added == 0) {
    throw InputError(InputName(o) + ": no usable point (every point was NaN, infinite, beyond +-" +
                     ReadableNumber(kMaxMapCoordinate) + " m or missing)");
  }

  StagedOutput out(o.out);
  nlohmann::json files = nlohmann::json::object();
  auto tif = [&](const std::string& name, const Raster& r, const std::string& what) {
    WriteGeoTiff(out.Path(name), r, what, in.crs_wkt);
    files[name] = what;
  };
  // Each method's hazard score, its picture in the paper's style, and its statistics; then
  // the pictures side by side.
  nlohmann::json j;
  std::vector<cv::Mat> panels;
  std::vector<std::pair<std::string, Raster>> scores;
  std::ostringstream caption;
  caption << (o.dem.empty() ? o.points : o.dem).filename().string() << "  |  cell " << cs
          << " m  |  " << in.points.size() << " points" << std::fixed << std::setprecision(1);
  for (const MapRun& run : runs) {
    const std::string& name = run.info->name;
    const double threshold = run.method->hazard_threshold();
    const Raster score = run.method->Hazard(box);
    std::ostringstream what;
    what << run.info->title << ": hazard score in [0, 1], hazard where >= " << threshold
         << ", NaN unknown";
    tif(name + ".tif", score, what.str());
    PanelStyle style;
    style.title = run.info->title;
    style.kind = run.info->palette == ScorePalette::kThresholded ? PanelKind::kPta
                                                                 : PanelKind::kRoughness;
    style.pta_threshold = threshold;
    PanelLayout layout;
    cv::Mat png = RenderLayerPanel(score, style, &layout);
    DrawRegions(png, layout, score, regions);
    WritePng(out.Path(name + ".png"), png);
    files[name + ".png"] = run.info->title + " picture";
    panels.push_back(png);
    const LayerStats stats = Stats(score, threshold);
    caption << "  |  " << name << " hazard " << HazardPercent(stats) << "%";
    j[name] = StatsJson(stats, threshold);
    scores.emplace_back(name, score);
  }
  for (const LayerRequest& l : extra_layers) {
    tif(l.file, l.run->method->Layer(l.layer, box), l.run->info->name + " layer " + l.layer);
  }
  WritePng(out.Path("comparison.png"), SideBySide(panels, caption.str()));
  files["comparison.png"] = "the methods' pictures side by side";

  j["origin"] = {box.i_min * cs, box.j_min * cs};
  j["cell_size"] = cs;
  j["rows"] = box.rows();
  j["cols"] = box.cols();
  j["cell_box"] = {{"i_min", box.i_min}, {"j_min", box.j_min}, {"i_max", box.i_max},
                   {"j_max", box.j_max}};
  j["methods"] = nlohmann::json::array();
  for (const MapRun& run : runs) j["methods"].push_back(run.info->name);
  j["input"] = in.json;
  // Every method is given the same points; the first one's counters speak for them all.
  // Point cloud readers drop non-finite points themselves; the maps drop any others, and the
  // finite ones beyond kMaxMapCoordinate (FLT_MAX markers, a corrupt binary cloud).
  const MethodCounters counted = runs.front().method->counters();
  j["input"]["points_used"] = counted.points_added;
  const int64_t out_of_range = counted.points_out_of_range;
  const int64_t dropped = counted.points_dropped - out_of_range +
                          in.json.value("dropped_nonfinite", int64_t{0});
  j["input"]["dropped_nonfinite"] = dropped;
  j["input"]["dropped_out_of_range"] = out_of_range;
  j["params"] = ParamsToJson(params);
  if (!regions.empty()) {
    std::vector<double> thresholds;
    for (const MapRun& run : runs) thresholds.push_back(run.method->hazard_threshold());
    j["features"] = RegionStats(regions, scores, thresholds);
  }
  j["files"] = files;
  nlohmann::json perf = {{"read_s", read_s}};
  for (const MapRun& run : runs) {
    const double s = run.ingest_s + run.update_s;
    perf[run.info->name] = {
        {"ingest_s", run.ingest_s},
        {"update_s", run.update_s},
        {"points_per_s", s > 0 ? static_cast<double>(in.points.size()) / s : 0.0},
        {"map_mb", static_cast<double>(run.method->counters().memory_bytes) / 1e6}};
  }
  perf["wall_time_s"] = Seconds(start);
  j["perf"] = perf;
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
              << " points -> " << box.cols() << " x " << box.rows() << " cells of " << cs << " m";
    for (const auto& [name, score] : scores) {
      const LayerStats stats = Stats(score, j[name]["hazard_threshold"].get<double>());
      std::cout << "; " << name << " known "
                << 100.0 * static_cast<double>(stats.known) /
                       static_cast<double>(std::max<int64_t>(1, stats.cells))
                << "%, hazard " << HazardPercent(stats) << "%";
    }
    std::cout << "\n";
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
