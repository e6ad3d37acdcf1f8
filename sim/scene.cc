#include "rover/sim/scene.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "rover/core/number_text.h"
#include "rover/sim/wheel_contact.h"

namespace rover::sim {
namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += ch;
    }
  }
  return out;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the rover model " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Vertices along one axis of `size` m at spacing about `res`: a whole number of cells.
int VertexCount(double size, double res, const char* axis) {
  const double cells = size / res;
  const double whole = std::round(cells);
  if (whole < 1 || std::abs(cells - whole) > 1e-6 * std::max(1.0, whole)) {
    std::ostringstream m;
    m << "scene: hfield_resolution " << res << " m does not divide the terrain's " << axis
      << " size " << size << " m into a whole number of cells";
    throw std::invalid_argument(m.str());
  }
  return static_cast<int>(whole) + 1;
}

// The terrain's ground sampled at nrow x ncol vertices over its whole extent, in MuJoCo's
// custom binary format, row 0 at -y. The file holds height - z_min (its minimum is exactly 0), so
// MuJoCo's rescaling divides by the maximum only: the hfield's elevation size is that maximum
// and its geom stands at z_min. A flat field is all zeros; MuJoCo leaves it at 0 and any
// elevation size works.
struct SampledField {
  int nrow = 0, ncol = 0;
  std::string bytes;
  double z_min = 0, z_max = 0;  // m
  double elevation = 1;         // m, size[2]
};
SampledField SampleField(const Terrain& terrain, int nrow, int ncol) {
  const TerrainSpec& spec = terrain.spec();
  const double hx = 0.5 * spec.size_x, hy = 0.5 * spec.size_y;
  SampledField f;
  f.nrow = nrow;
  f.ncol = ncol;
  std::vector<double> z(static_cast<size_t>(nrow) * ncol);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int r = 0; r < nrow; ++r) {
    const double y = -hy + spec.size_y * r / (nrow - 1);
    for (int c = 0; c < ncol; ++c) {
      const double x = -hx + spec.size_x * c / (ncol - 1);
      const double h = terrain.GroundHeight(x, y);
      z[static_cast<size_t>(r) * ncol + c] = h;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  }
  std::vector<float> data(z.size());
  float data_max = 0.0f;
  for (size_t k = 0; k < z.size(); ++k) {
    data[k] = static_cast<float>(z[k] - lo);
    data_max = std::max(data_max, data[k]);
  }
  f.z_min = lo;
  f.z_max = hi;
  f.elevation = data_max > 0.0f ? static_cast<double>(data_max) : 1.0;
  const int32_t header[2] = {nrow, ncol};
  f.bytes.resize(sizeof(header) + data.size() * sizeof(float));
  std::memcpy(f.bytes.data(), header, sizeof(header));
  std::memcpy(f.bytes.data() + sizeof(header), data.data(), data.size() * sizeof(float));
  return f;
}

// The rover's MJCF with its root body moved to (x, y, z) heading yaw and the model renamed.
std::string PlaceRoverText(std::string xml, const std::string& name, double x, double y,
                           double z, double yaw) {
  const std::string root = "<mujoco model=\"rover\">";
  const size_t m = xml.find(root);
  if (m == std::string::npos) throw std::runtime_error("rover model: no <mujoco model=\"rover\">");
  xml.replace(m, root.size(), "<mujoco model=\"" + Escape(name) + "\">");
  const std::string body = "<body name=\"rover\"";
  const size_t b = xml.find(body);
  if (b == std::string::npos) throw std::runtime_error("rover model: no <body name=\"rover\">");
  const size_t tag_end = xml.find('>', b);
  const size_t pos = xml.find(" pos=\"", b);
  if (pos == std::string::npos || pos > tag_end) {
    throw std::runtime_error("rover model: the root body has no pos attribute");
  }
  const size_t value = pos + 6;
  const size_t value_end = xml.find('"', value);
  const std::string placed = ShortestText(x) + " " + ShortestText(y) + " " + ShortestText(z) + "\" quat=\"" +
                             ShortestText(std::cos(0.5 * yaw)) + " 0 0 " + ShortestText(std::sin(0.5 * yaw));
  xml.replace(value, value_end - value, placed);
  return xml;
}

// Wheel centres (chassis frame) and radius of the rover model, from the model itself.
struct WheelGeometry {
  std::array<Eigen::Vector2d, kNumWheels> xy;
  double radius = 0;
};
WheelGeometry ReadWheels(const std::string& rover_xml) {
  const ModelPtr m = LoadModelFromString(rover_xml);
  const Rover rover(m.get());
  return {rover.wheel_positions(), rover.wheel_radius()};
}

}  // namespace

const std::string& BuiltInRoverModel() {
  static const std::string text =
#include "sim/rover_xml.inc"
      ;
  return text;
}

SceneFiles BuildScene(const Terrain& terrain, const SceneParams& p) {
  const TerrainSpec& spec = terrain.spec();
  const double res = p.hfield_resolution == 0 ? spec.resolution : p.hfield_resolution;
  if (!(res > 0) || !std::isfinite(res)) {
    throw std::invalid_argument("scene: hfield_resolution must be > 0 m (or 0 for the "
                                "terrain's), found " + ShortestText(p.hfield_resolution));
  }
  if (!(p.base_m > 0) || !std::isfinite(p.base_m)) {
    throw std::invalid_argument("scene: base_m must be > 0, found " + ShortestText(p.base_m));
  }
  if (!(p.drop_m >= 0) || !std::isfinite(p.drop_m)) {
    throw std::invalid_argument("scene: drop_m must be >= 0, found " + ShortestText(p.drop_m));
  }
  if (p.hfield_file.empty() || p.hfield_file.ends_with(".png")) {
    throw std::invalid_argument("scene: hfield_file must be a non-empty name not ending in "
                                ".png (it is MuJoCo's custom binary format), found '" +
                                p.hfield_file + "'");
  }

  SceneFiles out;
  out.ncol = VertexCount(spec.size_x, res, "x");
  out.nrow = VertexCount(spec.size_y, res, "y");
  out.hfield_resolution = spec.size_x / (out.ncol - 1);
  out.hfield_name = p.hfield_file;
  const double hx = 0.5 * spec.size_x, hy = 0.5 * spec.size_y;
  SampledField field = SampleField(terrain, out.nrow, out.ncol);
  out.hfield_bytes = std::move(field.bytes);
  out.z_min = field.z_min;
  out.z_max = field.z_max;

  // The contact field: the nearest whole number of cells at about physics_resolution, when
  // that is coarser than the ground's on either axis.
  std::optional<SampledField> physics;
  if (p.physics_resolution > 0) {
    const auto cells = [&](double size, int ground_vertices) {
      const double n = std::max(1.0, std::round(size / p.physics_resolution));
      return std::min(static_cast<int>(n), ground_vertices - 1) + 1;
    };
    const int ncol = cells(spec.size_x, out.ncol), nrow = cells(spec.size_y, out.nrow);
    if (ncol < out.ncol || nrow < out.nrow) {
      if (p.physics_hfield_file.empty() || p.physics_hfield_file.ends_with(".png") ||
          p.physics_hfield_file == p.hfield_file) {
        throw std::invalid_argument("scene: physics_hfield_file must be a non-empty name not "
                                    "ending in .png and not hfield_file, found '" +
                                    p.physics_hfield_file + "'");
      }
      physics = SampleField(terrain, nrow, ncol);
      out.physics_hfield_name = p.physics_hfield_file;
      out.physics_hfield_bytes = std::move(physics->bytes);
      out.physics_nrow = nrow;
      out.physics_ncol = ncol;
      out.physics_resolution_x = spec.size_x / (ncol - 1);
      out.physics_resolution_y = spec.size_y / (nrow - 1);
      out.physics_z_min = physics->z_min;
      out.physics_z_max = physics->z_max;
    }
  }

  // The rover: on the highest ground under any wheel (sampled over each wheel's square of
  // side 2 radius), wheel bottoms drop_m above it.
  const std::string rover_xml =
      p.rover_model.empty() ? BuiltInRoverModel() : ReadText(p.rover_model);
  const WheelGeometry wheels = ReadWheels(rover_xml);
  const double cy = std::cos(p.start_yaw), sy = std::sin(p.start_yaw);
  double ground = -std::numeric_limits<double>::infinity();
  constexpr int kSamples = 8;
  for (const Eigen::Vector2d& w : wheels.xy) {
    const double wx = p.start_x + cy * w.x() - sy * w.y();
    const double wy = p.start_y + sy * w.x() + cy * w.y();
    for (int i = 0; i <= kSamples; ++i) {
      for (int j = 0; j <= kSamples; ++j) {
        const double x = wx + wheels.radius * (2.0 * i / kSamples - 1.0);
        const double y = wy + wheels.radius * (2.0 * j / kSamples - 1.0);
        ground = std::max(ground, terrain.GroundHeight(std::clamp(x, -hx, hx),
                                                       std::clamp(y, -hy, hy)));
      }
    }
  }
  out.start_z = ground + wheels.radius + p.drop_m;

  std::ostringstream w;
  w << "\n  <!-- rover-bench scene: the terrain's ground as a heightfield (" << out.ncol << " x "
    << out.nrow << " vertices, " << ShortestText(out.hfield_resolution)
    << " m apart, row 0 at -y), its rocks as geoms; the rover above is models/rover.xml at its "
       "start pose. Angles in radians. -->\n"
    << "  <visual>\n    <map znear=\"0.01\" zfar=\"" << ShortestText(4 * std::max(hx, hy) + 100)
    << "\"/>\n  </visual>\n"
    << "  <asset>\n"
    << "    <hfield name=\"terrain\" file=\"" << Escape(p.hfield_file) << "\" size=\"" << ShortestText(hx)
    << " " << ShortestText(hy) << " " << ShortestText(field.elevation) << " " << ShortestText(p.base_m) << "\"/>\n";
  if (physics) {
    w << "    <hfield name=\"terrain_physics\" file=\"" << Escape(p.physics_hfield_file)
      << "\" size=\"" << ShortestText(hx) << " " << ShortestText(hy) << " " << ShortestText(physics->elevation) << " "
      << ShortestText(p.base_m) << "\"/>\n";
  }
  w << "    <material name=\"ground\" rgba=\"0.62 0.45 0.32 1\"/>\n"
    << "    <material name=\"rock\" rgba=\"0.45 0.4 0.36 1\"/>\n"
    << "  </asset>\n"
    << "  <worldbody>\n"
    << "    <light name=\"sun\" directional=\"true\" pos=\"0 0 50\" dir=\"-0.3 -0.2 -1\"/>\n"
    << "    <geom name=\"ground\" type=\"hfield\" hfield=\"terrain\" pos=\"0 0 "
    << ShortestText(field.z_min) << "\" group=\"0\" material=\"ground\""
    << (physics ? " contype=\"0\" conaffinity=\"0\"" : "") << "/>\n";
  if (physics) {
    w << "    <!-- the contact field: the same terrain at " << ShortestText(out.physics_resolution_x)
      << " x " << ShortestText(out.physics_resolution_y) << " m (" << physics->ncol << " x "
      << physics->nrow << " vertices), invisible to rays and viewers -->\n"
      << "    <geom name=\"ground_physics\" type=\"hfield\" hfield=\"terrain_physics\" "
         "pos=\"0 0 "
      << ShortestText(physics->z_min) << "\" group=\"4\" rgba=\"0 0 0 0\"/>\n";
  }
  for (const Rock& rock : terrain.rocks()) {
    const double a = 0.5 * rock.length, b = 0.5 * rock.width;
    const std::string quat =
        ShortestText(std::cos(0.5 * rock.yaw)) + " 0 0 " + ShortestText(std::sin(0.5 * rock.yaw));
    const double top = rock.base_z + rock.height;
    if (rock.shape == RockShape::kEllipsoid) {
      // The half-ellipsoid dome of Terrain: centred at the ground, its lower half buried.
      w << "    <geom name=\"rock:" << Escape(rock.name) << "\" type=\"ellipsoid\" size=\""
        << ShortestText(a) << " " << ShortestText(b) << " " << ShortestText(rock.height) << "\" pos=\"" << ShortestText(rock.x)
        << " " << ShortestText(rock.y) << " " << ShortestText(rock.base_z) << "\" quat=\"" << quat
        << "\" group=\"1\" material=\"rock\"/>\n";
    } else {
      // A box whose top is at ground + height and whose bottom is buried below the lowest
      // ground under its footprint (5 cm, so no gap shows on a slope).
      double bottom = rock.base_z;
      const double cr = std::cos(rock.yaw), sr = std::sin(rock.yaw);
      for (int i = 0; i <= kSamples; ++i) {
        for (int j = 0; j <= kSamples; ++j) {
          const double u = a * (2.0 * i / kSamples - 1.0), v = b * (2.0 * j / kSamples - 1.0);
          const double x = std::clamp(rock.x + cr * u - sr * v, -hx, hx);
          const double y = std::clamp(rock.y + sr * u + cr * v, -hy, hy);
          bottom = std::min(bottom, terrain.GroundHeight(x, y));
        }
      }
      bottom -= 0.05;
      w << "    <geom name=\"rock:" << Escape(rock.name) << "\" type=\"box\" size=\"" << ShortestText(a)
        << " " << ShortestText(b) << " " << ShortestText(0.5 * (top - bottom)) << "\" pos=\"" << ShortestText(rock.x) << " "
        << ShortestText(rock.y) << " " << ShortestText(0.5 * (top + bottom)) << "\" quat=\"" << quat
        << "\" group=\"1\" material=\"rock\"/>\n";
    }
    ++out.num_rocks;
  }
  w << "  </worldbody>\n";
  w << "  <custom>\n    <numeric name=\"" << kWheelContactField << "\" data=\""
    << (p.wheel_contact ? 1 : 0) << "\"/>\n  </custom>\n";

  std::string xml =
      PlaceRoverText(rover_xml, p.name, p.start_x, p.start_y, out.start_z, p.start_yaw);
  const size_t end = xml.rfind("</mujoco>");
  if (end == std::string::npos) throw std::runtime_error("rover model: no </mujoco>");
  xml.insert(end, w.str());
  out.xml = std::move(xml);
  return out;
}

std::vector<VirtualFile> HeightfieldFiles(const SceneFiles& files) {
  std::vector<VirtualFile> out = {{files.hfield_name, files.hfield_bytes}};
  if (files.physics_nrow > 0) {
    out.push_back({files.physics_hfield_name, files.physics_hfield_bytes});
  }
  return out;
}

Scene LoadScene(const Terrain& terrain, const SceneParams& params, RoverParams rover_params) {
  Scene s;
  s.files = BuildScene(terrain, params);
  // The heightfields' bytes go to MuJoCo rather than being copied (the model holds them).
  std::vector<VirtualFile> heightfields;
  heightfields.push_back({s.files.hfield_name, std::move(s.files.hfield_bytes)});
  if (s.files.physics_nrow > 0) {
    heightfields.push_back({s.files.physics_hfield_name, std::move(s.files.physics_hfield_bytes)});
  }
  s.files.hfield_bytes.clear();
  s.files.physics_hfield_bytes.clear();
  s.model = LoadModelFromString(s.files.xml, std::move(heightfields));
  s.rover = std::make_unique<Rover>(s.model.get(), rover_params);
  return s;
}

}  // namespace rover::sim
