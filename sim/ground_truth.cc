#include "rover/sim/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <thread>
#include <vector>

#include "rover/core/param_check.h"
#include "rover/core/units.h"

namespace rover::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = kDegreesPerRadian;

// Runs fn(begin, end) over [0, n) split into `threads` contiguous parts.
template <typename Fn>
void ParallelFor(int64_t n, int threads, const Fn& fn) {
  const int64_t parts = std::clamp<int64_t>(threads, 1, std::max<int64_t>(n, 1));
  if (parts <= 1) {
    fn(int64_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(parts - 1));
  for (int64_t p = 1; p < parts; ++p) {
    pool.emplace_back([&fn, n, parts, p] { fn(n * p / parts, n * (p + 1) / parts); });
  }
  fn(int64_t{0}, n / parts);
  for (std::thread& t : pool) t.join();
}

// The true surface on the lattice ((a + 0.5) h, (b + 0.5) h), a in [a0, a0 + nx),
// b in [b0, b0 + ny); row-major in b (south to north). NaN = no surface there.
struct Lattice {
  double h = 0;
  int64_t a0 = 0, b0 = 0, nx = 0, ny = 0;
  std::vector<double> z;
  double X(int64_t k) const { return (static_cast<double>(a0 + k) + 0.5) * h; }
  double Y(int64_t k) const { return (static_cast<double>(b0 + k) + 0.5) * h; }
};

// The window as offsets from a cell's south-west sample: per row tb (from -pad), the columns
// [lo, hi) (offsets from -pad as well), and the sample positions relative to the cell centre.
struct Window {
  int m = 0;    // samples per cell side
  int pad = 0;  // lattice samples beyond the footprint on each side
  struct Row {
    int tb, lo, hi;
  };
  std::vector<Row> rows;
  std::vector<double> u, v;  // indexed by offset + pad
  double n = 0, suu = 0, svv = 0;
};

Window MakeWindow(double cell_size, int m, double h, double radius) {
  Window w;
  w.m = m;
  w.pad = static_cast<int>(std::ceil(radius / h)) + 1;
  const int span = m + 2 * w.pad;
  const double half = 0.5 * cell_size, r2 = radius * radius;
  for (int t = -w.pad; t < m + w.pad; ++t) {
    // Exactly antisymmetric about the centre: (t + 0.5 - m / 2) is a multiple of 1/2.
    w.u.push_back((static_cast<double>(t) + 0.5 - 0.5 * m) * h);
  }
  w.v = w.u;
  for (int tb = 0; tb < span; ++tb) {
    const double dy = std::max(0.0, std::abs(w.v[tb]) - half);
    int lo = -1, hi = -1;
    for (int ta = 0; ta < span; ++ta) {
      const double dx = std::max(0.0, std::abs(w.u[ta]) - half);
      if (dx * dx + dy * dy <= r2) {
        if (lo < 0) lo = ta;
        hi = ta + 1;
      }
    }
    if (lo < 0) continue;
    w.rows.push_back({tb, lo, hi});
    for (int ta = lo; ta < hi; ++ta) {
      w.n += 1;
      w.suu += w.u[ta] * w.u[ta];
      w.svv += w.v[tb] * w.v[tb];
    }
  }
  return w;
}

// Evaluates the window of every cell of `box` over the lattice into the result's layers.
void EvaluateWindows(const Lattice& lat, const Window& w, const CellBox& box, double cell_size,
                     const GroundTruthParams& p, GroundTruth* out) {
  const int64_t rows = box.rows(), cols = box.cols();
  for (Raster* r : {&out->hazard, &out->rough, &out->terrain_class, &out->severity, &out->step,
                    &out->slope, &out->rms}) {
    *r = Raster::Unknown(box, cell_size);
  }
  out->step_m.setConstant(rows, cols, kNaN);
  out->slope_deg.setConstant(rows, cols, kNaN);
  out->rms_m.setConstant(rows, cols, kNaN);
  out->sample_spacing = lat.h;
  out->window_samples = static_cast<int64_t>(w.n);
  const double slope_limit = std::min(p.roll_limit, p.pitch_limit);
  ParallelFor(rows, p.threads, [&](int64_t begin, int64_t end) {
    for (int64_t row = begin; row < end; ++row) {
      const int64_t cell_j = rows - 1 - row;  // offset from box.j_min
      const int64_t gb = cell_j * w.m;        // lattice row of the window's row tb = 0
      for (int64_t col = 0; col < cols; ++col) {
        const int64_t ga = col * w.m;
        const double* const base = lat.z.data() + gb * lat.nx + ga;
        const double z0 = base[(w.pad) * lat.nx + w.pad];  // a sample of the cell itself
        double sz = 0, suz = 0, svz = 0;
        for (const Window::Row& r : w.rows) {
          const double* zr = base + r.tb * lat.nx;
          double row_sum = 0, row_u = 0;
          for (int ta = r.lo; ta < r.hi; ++ta) {
            const double d = zr[ta] - z0;
            row_sum += d;
            row_u += w.u[ta] * d;
          }
          sz += row_sum;
          suz += row_u;
          svz += w.v[r.tb] * row_sum;
        }
        if (!std::isfinite(sz)) continue;  // the window leaves the surface: unknown
        const double a = suz / w.suu, b = svz / w.svv, c = sz / w.n;
        double r_max = -std::numeric_limits<double>::infinity();
        double r_min = std::numeric_limits<double>::infinity();
        double srr = 0;
        for (const Window::Row& r : w.rows) {
          const double* zr = base + r.tb * lat.nx;
          const double plane_v = b * w.v[r.tb] + c;
          for (int ta = r.lo; ta < r.hi; ++ta) {
            const double res = zr[ta] - z0 - (a * w.u[ta] + plane_v);
            r_max = std::max(r_max, res);
            r_min = std::min(r_min, res);
            srr += res * res;
          }
        }
        const double step = r_max - r_min;
        const double slope = std::atan(std::hypot(a, b));
        const double rms = std::sqrt(srr / w.n);
        const bool hazard = step > p.obstacle_height || slope > slope_limit;
        const bool rough = !hazard && rms > p.rough_rms;
        const double severity =
            std::max({step / p.obstacle_height, slope / slope_limit, rms / p.severity_rms_scale});
        out->step_m(row, col) = step;
        out->slope_deg(row, col) = slope * kRadToDeg;
        out->rms_m(row, col) = rms;
        out->hazard.values(row, col) = hazard ? 1.0f : 0.0f;
        out->rough.values(row, col) = rough ? 1.0f : 0.0f;
        out->terrain_class.values(row, col) = static_cast<float>(
            hazard ? TruthClass::kHazard : (rough ? TruthClass::kRough : TruthClass::kSmooth));
        out->severity.values(row, col) = static_cast<float>(severity);
        out->step.values(row, col) = static_cast<float>(step);
        out->slope.values(row, col) = static_cast<float>(slope * kRadToDeg);
        out->rms.values(row, col) = static_cast<float>(rms);
      }
    }
  });
}

// The lattice covering every window of `box`, heights from surface(x, y) (threaded by row).
template <typename Surface>
Lattice SampleLattice(const Surface& surface, const CellBox& box, const Window& w, double h,
                      int threads) {
  Lattice lat;
  lat.h = h;
  lat.a0 = box.i_min * w.m - w.pad;
  lat.b0 = box.j_min * w.m - w.pad;
  lat.nx = box.cols() * w.m + 2 * w.pad;
  lat.ny = box.rows() * w.m + 2 * w.pad;
  lat.z.assign(static_cast<size_t>(lat.nx * lat.ny), kNaN);
  ParallelFor(lat.ny, threads, [&](int64_t begin, int64_t end) {
    for (int64_t b = begin; b < end; ++b) {
      const double y = lat.Y(b);
      double* zr = lat.z.data() + b * lat.nx;
      for (int64_t a = 0; a < lat.nx; ++a) zr[a] = surface(lat.X(a), y);
    }
  });
  return lat;
}

// Checks shared by both overloads; returns the window for these settings.
Window Prepare(double surface_resolution, double cell_size, const GroundTruthParams& params,
               double* h) {
  ValidateGroundTruthParams(params);
  CheckRangeOpen("ComputeGroundTruth", "cell_size", cell_size, 0.0, 100.0, "m");
  CheckRangeOpen("ComputeGroundTruth", "surface_resolution", surface_resolution, 0.0, 100.0, "m");
  *h = GroundTruthSampleSpacing(surface_resolution, cell_size, params);
  const int m = static_cast<int>(std::llround(cell_size / *h));
  return MakeWindow(cell_size, m, *h, params.wheel_radius);
}

// The top of rock r at (x, y), -inf outside: Terrain::RockTop's arithmetic exactly, so the
// rasterized rocks equal Terrain::SurfaceHeight sample for sample (a test checks it).
double RockTopAt(const Rock& r, double x, double y) {
  const double c = std::cos(r.yaw), s = std::sin(r.yaw), dx = x - r.x, dy = y - r.y;
  const double u = c * dx + s * dy;
  const double v = -s * dx + c * dy;
  const double a = 0.5 * r.length, b = 0.5 * r.width;
  if (std::abs(u) >= a || std::abs(v) >= b) return -std::numeric_limits<double>::infinity();
  if (r.shape == RockShape::kBox) return r.base_z + r.height;
  const double q = (u / a) * (u / a) + (v / b) * (v / b);
  if (q >= 1.0) return -std::numeric_limits<double>::infinity();
  return r.base_z + r.height * std::sqrt(1.0 - q);
}

}  // namespace

void ValidateGroundTruthParams(const GroundTruthParams& p) {
  constexpr const char* kOwner = "GroundTruthParams";
  const double right = 0.5 * std::numbers::pi;
  CheckRangeOpen(kOwner, "wheel_radius", p.wheel_radius, 0.0, 10.0, "m");
  CheckRangeOpen(kOwner, "obstacle_height", p.obstacle_height, 0.0, 10.0, "m");
  CheckRangeOpen(kOwner, "roll_limit", p.roll_limit, 0.0, std::nextafter(right, 0.0), "rad");
  CheckRangeOpen(kOwner, "pitch_limit", p.pitch_limit, 0.0, std::nextafter(right, 0.0), "rad");
  CheckRangeOpen(kOwner, "rough_rms", p.rough_rms, 0.0, 10.0, "m");
  CheckRangeOpen(kOwner, "severity_rms_scale", p.severity_rms_scale, 0.0, 10.0, "m");
  CheckRange(kOwner, "max_sample_spacing", p.max_sample_spacing, 0.0, 100.0, "m");
  CheckRange(kOwner, "threads", p.threads, 1, 256, "");
}

double GroundTruthSampleSpacing(double surface_resolution, double cell_size,
                                const GroundTruthParams& params) {
  double h_max = std::min(surface_resolution, 0.25 * cell_size);
  if (params.max_sample_spacing > 0) h_max = std::min(h_max, params.max_sample_spacing);
  // The tiny tolerance keeps cell_size / 4 itself from rounding up to 5 samples per cell.
  const double m = std::max(4.0, std::ceil(cell_size / h_max * (1.0 - 1e-12)));
  return cell_size / m;
}

GroundTruth ComputeGroundTruth(const SurfaceFunction& surface, double surface_resolution,
                               const CellBox& box, double cell_size,
                               const GroundTruthParams& params) {
  double h = 0;
  const Window w = Prepare(surface_resolution, cell_size, params, &h);
  GroundTruth out;
  if (box.empty()) {
    EvaluateWindows(Lattice{}, w, CellBox{}, cell_size, params, &out);
    return out;
  }
  const Lattice lat = SampleLattice(surface, box, w, h, params.threads);
  EvaluateWindows(lat, w, box, cell_size, params, &out);
  return out;
}

GroundTruth ComputeGroundTruth(const Terrain& terrain, const CellBox& box, double cell_size,
                               const GroundTruthParams& params) {
  double h = 0;
  const Window w = Prepare(terrain.spec().resolution, cell_size, params, &h);
  GroundTruth out;
  if (box.empty()) {
    EvaluateWindows(Lattice{}, w, CellBox{}, cell_size, params, &out);
    return out;
  }
  const double x_half = 0.5 * terrain.spec().size_x, y_half = 0.5 * terrain.spec().size_y;
  // The ground first (outside the terrain: no surface), then every rock onto the samples it
  // can cover: one pass per rock instead of a loop over all rocks per sample.
  Lattice lat = SampleLattice(
      [&terrain, x_half, y_half](double x, double y) {
        return std::abs(x) <= x_half && std::abs(y) <= y_half ? terrain.GroundHeight(x, y) : kNaN;
      },
      box, w, h, params.threads);
  for (const Rock& r : terrain.rocks()) {
    const double reach = 0.5 * std::hypot(r.length, r.width);
    const auto first = [&](double lo, int64_t origin, int64_t size) {
      return std::clamp<int64_t>(static_cast<int64_t>(std::floor(lo / h - 0.5)) - origin - 1, 0,
                                 size);
    };
    const auto last = [&](double hi, int64_t origin, int64_t size) {
      return std::clamp<int64_t>(static_cast<int64_t>(std::ceil(hi / h - 0.5)) - origin + 2, 0,
                                 size);
    };
    const int64_t a_lo = first(r.x - reach, lat.a0, lat.nx);
    const int64_t a_hi = last(r.x + reach, lat.a0, lat.nx);
    const int64_t b_lo = first(r.y - reach, lat.b0, lat.ny);
    const int64_t b_hi = last(r.y + reach, lat.b0, lat.ny);
    for (int64_t b = b_lo; b < b_hi; ++b) {
      const double y = lat.Y(b);
      double* zr = lat.z.data() + b * lat.nx;
      for (int64_t a = a_lo; a < a_hi; ++a) {
        if (std::isnan(zr[a])) continue;
        zr[a] = std::max(zr[a], RockTopAt(r, lat.X(a), y));
      }
    }
  }
  EvaluateWindows(lat, w, box, cell_size, params, &out);
  return out;
}

}  // namespace rover::sim
