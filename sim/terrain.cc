#include "rover/core/units.h"
#include "rover/sim/terrain.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace rover::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kRadiansPerDegree;

// SplitMix64: a tiny, portable generator, so the same seed gives the same terrain on every
// platform (std:: distributions are implementation-defined).
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  uint64_t state_;
};

uint64_t FeatureSeed(uint64_t seed, size_t index) {
  return seed * 0x100000001B3ull + 0x51ED270B27D1A3ull * (index + 1);
}

// Rotates (x - cx, y - cy) into the feature's frame: u along yaw, v to its left.
// (x, y) in the frame centred at (cx, cy) and turned by the yaw whose cosine and sine are c, s.
void ToLocal(double x, double y, double cx, double cy, double c, double s, double* u, double* v) {
  const double dx = x - cx, dy = y - cy;
  *u = c * dx + s * dy;
  *v = -s * dx + c * dy;
}

// 1 inside [-half, half], easing to 0 over `ramp` beyond (C1-continuous).
double Window(double t, double half, double ramp) {
  const double a = std::abs(t) - half;
  if (a <= 0) return 1.0;
  if (a >= ramp) return 0.0;
  const double c = std::cos(0.5 * kPi * a / ramp);
  return c * c;
}

// The Golombek-Rapp size-frequency of a rock field (see PlaceRockField): bin(d, expected) for
// each 1 cm bin of diameter d, largest first, with the expected number of rocks in it.
template <typename Bin>
void ForEachRockBin(const Feature& f, Bin&& bin) {
  const double q = 1.79 + 0.152 / f.k;
  const double area = kPi * f.radius * f.radius;
  const double width = 0.01;
  for (double d = f.max_diameter - 0.5 * width; d > f.min_diameter; d -= width) {
    bin(d, area * f.k * q * std::exp(-q * d) * width / (kPi * d * d / 4.0));
  }
}

void Require(bool ok, const Feature& f, const std::string& what) {
  if (!ok) throw std::invalid_argument("terrain feature '" + f.name + "': " + what);
}

// The post interval a coordinate falls in: index i of its first post (0 <= i <= n - 2) and the
// fraction t in [0, 1] beyond it, from the coordinate u in post spacings (u = 0 at the first
// post). Within 1e-7 spacing of a post, u is that post: the rounding of u = (x - west) / dx
// would otherwise give a weight of 1e-16 to the next post, and the post's height would not be
// exactly its own.
void Interval(double u, int64_t n, int64_t* i, double* t) {
  const double k = std::round(u);
  if (std::abs(u - k) < 1e-7) u = k;
  u = std::clamp(u, 0.0, static_cast<double>(n - 1));
  *i = std::min(static_cast<int64_t>(std::floor(u)), n - 2);
  *t = u - static_cast<double>(*i);
}

}  // namespace

double HeightPosts::HeightAt(double x, double y) const {
  int64_t c = 0, r = 0;
  double t = 0, s = 0;
  Interval((x - west) / dx, heights.cols(), &c, &t);
  Interval((north - y) / dy, heights.rows(), &r, &s);
  // (1 - t) a + t b is exactly a at t = 0 and exactly b at t = 1.
  const auto h = [&](int64_t rr, int64_t cc) { return static_cast<double>(heights(rr, cc)); };
  const double upper = (1.0 - t) * h(r, c) + t * h(r, c + 1);
  const double lower = (1.0 - t) * h(r + 1, c) + t * h(r + 1, c + 1);
  return (1.0 - s) * upper + s * lower - datum;
}

double MostRocksOfField(const Feature& f) {
  double most = 0;
  ForEachRockBin(f, [&](double, double expected) { most += std::ceil(expected); });
  return most;
}

Terrain::Terrain(TerrainSpec spec) : spec_(std::move(spec)) {
  if (!(spec_.size_x > 0 && spec_.size_y > 0 && spec_.resolution > 0)) {
    throw std::invalid_argument("terrain: size and resolution must be > 0");
  }
  if (spec_.posts != nullptr) {
    const HeightPosts& p = *spec_.posts;
    if (spec_.hills || !(p.dx > 0 && p.dy > 0) || p.heights.rows() < 2 || p.heights.cols() < 2 ||
        !p.heights.allFinite() || !std::isfinite(p.datum)) {
      throw std::invalid_argument(
          "terrain: a base of posts needs no hills, spacings > 0, at least 2 x 2 finite "
          "heights and a finite datum");
    }
  }
  Random base(FeatureSeed(spec_.seed, 1u << 20));
  for (double& p : hills_phase_) p = base.Uniform(0, 2 * kPi);
  noise_.resize(spec_.features.size());
  shapes_.resize(spec_.features.size());
  for (size_t n = 0; n < spec_.features.size(); ++n) {
    const Feature& f = spec_.features[n];
    const double yaw = f.yaw_deg * kDeg;
    // What FeatureHeight needs at every point but depends on the feature alone, computed with
    // the same expressions (so the same values).
    Shape& shape = shapes_[n];
    shape.cos_yaw = std::cos(yaw);
    shape.sin_yaw = std::sin(yaw);
    if (f.type == FeatureType::kBumps) {  // bumps are never turned
      shape.cos_yaw = std::cos(0.0);
      shape.sin_yaw = std::sin(0.0);
    }
    shape.rise = std::tan(f.slope_deg * kDeg) * f.size_x / 1.5;
    // Beyond this squared distance from the centre a hill or a crater adds exactly 0 (the
    // hill's cosine ends at its radius; the crater's rim Gaussian exp(-w^2) underflows to 0 for
    // w^2 > 746), with a relative margin of 1e-9, far above the rounding of dx^2 + dy^2.
    shape.zero_r2 = std::numeric_limits<double>::infinity();
    if (f.type == FeatureType::kHill) shape.zero_r2 = f.radius * f.radius * (1.0 + 1e-9);
    if (f.type == FeatureType::kCrater) {
      const double r = f.radius * (1.0 + 0.25 * std::sqrt(746.0));
      shape.zero_r2 = r * r * (1.0 + 1e-9);
    }
    FeatureExtent e{f.name, f.type};
    auto box_extent = [&](double lx, double ly, double margin) {
      const double hx = 0.5 * (std::abs(lx * std::cos(yaw)) + std::abs(ly * std::sin(yaw)));
      const double hy = 0.5 * (std::abs(lx * std::sin(yaw)) + std::abs(ly * std::cos(yaw)));
      e.x_min = f.center_x - hx - margin, e.x_max = f.center_x + hx + margin;
      e.y_min = f.center_y - hy - margin, e.y_max = f.center_y + hy + margin;
    };
    switch (f.type) {
      case FeatureType::kHill:
        Require(f.radius > 0, f, "radius must be > 0");
        box_extent(2 * f.radius, 2 * f.radius, 0);
        break;
      case FeatureType::kCrater:
        Require(f.radius > 0 && f.depth >= 0 && f.rim_height >= 0, f,
                "radius must be > 0, depth and rim_height >= 0");
        box_extent(2 * f.radius, 2 * f.radius, 0.3 * f.radius);
        break;
      case FeatureType::kBumps:
        Require(f.size_x > 0 && f.size_y > 0 && f.wavelength > 0, f,
                "size and wavelength must be > 0");
        box_extent(f.size_x, f.size_y, 0);
        break;
      case FeatureType::kRoughSlope: {
        Require(f.size_x > 0 && f.size_y > 0 && f.slope_deg >= 0 && f.slope_deg < 80 &&
                    f.roughness >= 0,
                f, "size must be > 0, 0 <= slope < 80 deg, roughness >= 0");
        box_extent(f.size_x, f.size_y, 0);
        // Roughness: a sum of plane waves of random direction and phase, wavelengths 0.3 to
        // 2 m, scaled to the requested RMS.
        Random rng(FeatureSeed(spec_.seed, n));
        const int waves = 48;
        for (int w = 0; w < waves; ++w) {
          const double lambda = 0.3 * std::pow(2.0 / 0.3, rng.Uniform());
          const double dir = rng.Uniform(0, 2 * kPi);
          const double k = 2 * kPi / lambda;
          noise_[n].push_back({k * std::cos(dir), k * std::sin(dir), rng.Uniform(0, 2 * kPi),
                               f.roughness * std::sqrt(2.0 / waves)});
        }
        break;
      }
      case FeatureType::kStep:
        Require(f.size_x > 0 && f.size_y > 0, f, "size must be > 0");
        box_extent(f.size_x, f.size_y, 0);
        break;
      case FeatureType::kRock:
        Require(f.size_x > 0 && f.size_y > 0 && f.height > 0, f, "size must be > 0");
        box_extent(f.size_x, f.size_y, 0);
        break;
      case FeatureType::kRockField:
        Require(f.radius > 0 && f.k > 0 && f.k < 1 && f.min_diameter > 0 &&
                    f.max_diameter > f.min_diameter,
                f, "radius > 0, 0 < k < 1 and 0 < min_diameter < max_diameter expected");
        box_extent(2 * f.radius, 2 * f.radius, 0);
        break;
    }
    extents_.push_back(e);
  }
  // Rocks stand on the ground (all non-rock features), so they are placed after it exists.
  for (size_t n = 0; n < spec_.features.size(); ++n) {
    const Feature& f = spec_.features[n];
    if (f.type == FeatureType::kRock) {
      rocks_.push_back({f.name, f.center_x, f.center_y, f.yaw_deg * kDeg, f.size_x, f.size_y,
                        f.height, GroundHeight(f.center_x, f.center_y), f.shape});
    } else if (f.type == FeatureType::kRockField) {
      PlaceRockField(f, n);
    }
  }
}

double Terrain::FeatureHeight(const Feature& f, size_t index, double x, double y) const {
  const double dx = x - f.center_x, dy = y - f.center_y;
  const Shape& shape = shapes_[index];
  if (dx * dx + dy * dy > shape.zero_r2) return 0.0;
  switch (f.type) {
    case FeatureType::kHill: {
      // A raised cosine: flat at the summit and at the foot.
      const double r = std::hypot(dx, dy);
      return r < f.radius ? 0.5 * f.height * (1.0 + std::cos(kPi * r / f.radius)) : 0.0;
    }
    case FeatureType::kCrater: {
      // A parabolic bowl of `depth` inside `radius` and a Gaussian raised rim on its edge.
      const double r = std::hypot(dx, dy), t = r / f.radius;
      const double bowl = t < 1.0 ? -f.depth * (1.0 - t * t) : 0.0;
      const double w = (r - f.radius) / (0.25 * f.radius);
      return bowl + f.rim_height * std::exp(-w * w);
    }
    case FeatureType::kBumps: {
      // Egg-crate bumps, peak to trough `height`, easing out over half a wavelength.
      double u, v;
      ToLocal(x, y, f.center_x, f.center_y, shape.cos_yaw, shape.sin_yaw, &u, &v);
      const double w = Window(u, 0.5 * f.size_x - 0.5 * f.wavelength, 0.5 * f.wavelength) *
                       Window(v, 0.5 * f.size_y - 0.5 * f.wavelength, 0.5 * f.wavelength);
      if (w == 0.0) return 0.0;
      const double k = 2 * kPi / f.wavelength;
      return w * 0.5 * f.height * std::sin(k * dx) * std::sin(k * dy);
    }
    case FeatureType::kRoughSlope: {
      // A hillside: the ground rises along yaw across the footprint's length L by
      // H = tan(slope) L / 1.5 on a smoothstep, whose steepest gradient is tan(slope) at the
      // footprint's centre line, to a terrace beyond; the sides ease down over L (about as
      // steep). Inside the footprint, roughness of `roughness` RMS.
      double u, v;
      ToLocal(x, y, f.center_x, f.center_y, shape.cos_yaw, shape.sin_yaw, &u, &v);
      const double t = std::clamp(u / f.size_x + 0.5, 0.0, 1.0);
      const double rise = shape.rise;
      const double ramp = rise * t * t * (3.0 - 2.0 * t);
      const double side = Window(v, 0.5 * f.size_y, f.size_x);
      double noise = 0.0;
      const double inside =
          Window(u, 0.5 * f.size_x - 0.5, 0.5) * Window(v, 0.5 * f.size_y - 0.5, 0.5);
      if (inside > 0.0) {
        for (const Wave& w : noise_[index]) {
          noise += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
        }
      }
      return ramp * side + inside * noise;
    }
    case FeatureType::kStep: {
      // A raised platform: its edges are ledges of `height`.
      double u, v;
      ToLocal(x, y, f.center_x, f.center_y, shape.cos_yaw, shape.sin_yaw, &u, &v);
      return std::abs(u) < 0.5 * f.size_x && std::abs(v) < 0.5 * f.size_y ? f.height : 0.0;
    }
    case FeatureType::kRock:
    case FeatureType::kRockField:
      return 0.0;  // solids, not ground
  }
  return 0.0;
}

double Terrain::GroundHeight(double x, double y) const {
  double z = 0.0;
  if (spec_.posts != nullptr) {
    z = spec_.posts->HeightAt(x, y);
  } else if (spec_.hills) {
    const double k = 2 * kPi / spec_.hills_wavelength;
    z = spec_.hills_amplitude *
        (0.7 * std::sin(k * x + hills_phase_[0]) * std::cos(0.8 * k * y + hills_phase_[1]) +
         0.3 * std::sin(2.3 * k * x + 1.7 * k * y + hills_phase_[2]) *
             std::cos(1.9 * k * y + hills_phase_[3]));
  }
  for (size_t n = 0; n < spec_.features.size(); ++n) {
    z += FeatureHeight(spec_.features[n], n, x, y);
  }
  return z;
}

double Terrain::RockTop(const Rock& r, double x, double y) const {
  double u, v;
  ToLocal(x, y, r.x, r.y, std::cos(r.yaw), std::sin(r.yaw), &u, &v);
  const double a = 0.5 * r.length, b = 0.5 * r.width;
  if (std::abs(u) >= a || std::abs(v) >= b) return -std::numeric_limits<double>::infinity();
  if (r.shape == RockShape::kBox) return r.base_z + r.height;
  const double q = (u / a) * (u / a) + (v / b) * (v / b);
  if (q >= 1.0) return -std::numeric_limits<double>::infinity();
  return r.base_z + r.height * std::sqrt(1.0 - q);
}

double Terrain::SurfaceHeight(double x, double y) const {
  double z = GroundHeight(x, y);
  for (const Rock& r : rocks_) {
    const double reach = 0.5 * std::hypot(r.length, r.width);
    if (std::abs(x - r.x) > reach || std::abs(y - r.y) > reach) continue;
    z = std::max(z, RockTop(r, x, y));
  }
  return z;
}

void Terrain::PlaceRockField(const Feature& f, size_t index) {
  // Golombek-Rapp: the fraction of area covered by rocks of diameter >= D is
  // F_k(D) = k exp(-q D), q = 1.79 + 0.152 / k. Rocks of diameter in [D, D + dD] cover
  // k q exp(-q D) dD of the area, i.e. that over (pi D^2 / 4) rocks per m^2. Drawn per 1 cm
  // bin, largest first, placed uniformly in the disc without overlapping.
  Random rng(FeatureSeed(spec_.seed, index));
  const double area = kPi * f.radius * f.radius;
  std::vector<double> diameters;
  ForEachRockBin(f, [&](double d, double expected) {
    int count = static_cast<int>(expected);
    if (rng.Uniform() < expected - count) ++count;
    for (int c = 0; c < count; ++c) diameters.push_back(d);
  });
  // The field's rocks so far, by the cells of a square grid over the field that each one's
  // footprint disc (with the 2 cm gap) overlaps: a candidate is tested only against the rocks
  // listed in the cells its own disc overlaps, which hold every rock it could touch, so the
  // same candidates are accepted, in the same order, as when testing all of them. The cell
  // side, the mean spacing of the rocks (not below the smallest rock), keeps a rock in a few
  // cells and a cell to a few rocks: placement is O(n), not O(n^2).
  const double side =
      std::max(f.min_diameter,
               std::sqrt(area / static_cast<double>(std::max<size_t>(diameters.size(), 1))));
  const double x0 = f.center_x - f.radius, y0 = f.center_y - f.radius;
  const int64_t n = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(2 * f.radius / side)));
  std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(n * n));
  constexpr double kMargin = 1e-3;  // m, far above the rounding of the positions
  auto cell_of = [&](double v, double v0) {
    return std::clamp<int64_t>(static_cast<int64_t>(std::floor((v - v0) / side)), 0, n - 1);
  };
  // Calls visit(cell) for each cell the square [x -+ reach] x [y -+ reach] overlaps.
  auto for_cells = [&](double x, double y, double reach, auto&& visit) {
    const int64_t i0 = cell_of(x - reach, x0), i1 = cell_of(x + reach, x0);
    const int64_t j0 = cell_of(y - reach, y0), j1 = cell_of(y + reach, y0);
    for (int64_t j = j0; j <= j1; ++j) {
      for (int64_t i = i0; i <= i1; ++i) {
        if (!visit(grid[static_cast<size_t>(j * n + i)])) return;
      }
    }
  };
  int placed = 0;
  for (double d : diameters) {
    for (int attempt = 0; attempt < 60; ++attempt) {
      const double r = (f.radius - 0.5 * d) * std::sqrt(rng.Uniform());
      const double a = rng.Uniform(0, 2 * kPi);
      const double x = f.center_x + r * std::cos(a), y = f.center_y + r * std::sin(a);
      bool free = true;
      for_cells(x, y, 0.5 * d + 0.02 + kMargin, [&](const std::vector<uint32_t>& rocks) {
        for (size_t k = 0; k < rocks.size() && free; ++k) {
          const Rock& o = rocks_[rocks[k]];
          free = std::hypot(x - o.x, y - o.y) > 0.5 * (d + o.length) + 0.02;
        }
        return free;
      });
      if (!free) continue;
      const double width = d * rng.Uniform(0.6, 1.0);
      const auto placed_index = static_cast<uint32_t>(rocks_.size());
      rocks_.push_back({f.name + "/" + std::to_string(placed++), x, y, rng.Uniform(0, kPi), d,
                        width, 0.5 * d, GroundHeight(x, y), RockShape::kEllipsoid});
      for_cells(x, y, 0.5 * d + kMargin, [&](std::vector<uint32_t>& rocks) {
        rocks.push_back(placed_index);
        return true;
      });
      break;
    }
  }
}

RasterValues Terrain::Sample(bool with_rocks) const {
  const auto cols = static_cast<int64_t>(std::llround(spec_.size_x / spec_.resolution));
  const auto rows = static_cast<int64_t>(std::llround(spec_.size_y / spec_.resolution));
  RasterValues z(rows, cols);
  for (int64_t r = 0; r < rows; ++r) {
    const double y = 0.5 * spec_.size_y - (static_cast<double>(r) + 0.5) * spec_.resolution;
    for (int64_t c = 0; c < cols; ++c) {
      const double x = -0.5 * spec_.size_x + (static_cast<double>(c) + 0.5) * spec_.resolution;
      z(r, c) = static_cast<float>(with_rocks ? SurfaceHeight(x, y) : GroundHeight(x, y));
    }
  }
  return z;
}

}  // namespace rover::sim
