#include "rover/testing/analytic_terrain.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include "rover/core/grid_index.h"

namespace rover::testing {

HeightFn Plane(double a, double b, double c) {
  return [=](double x, double y) { return a * x + b * y + c; };
}

HeightFn TiltedPlane(double tilt_rad, double azimuth_rad, double c) {
  const double g = std::tan(tilt_rad);
  return Plane(g * std::cos(azimuth_rad), g * std::sin(azimuth_rad), c);
}

HeightFn Step(double x0, double y0, double yaw_rad, double height) {
  const double ux = std::cos(yaw_rad), uy = std::sin(yaw_rad);
  return [=](double x, double y) {
    return (x - x0) * ux + (y - y0) * uy >= 0.0 ? height : 0.0;
  };
}

HeightFn Bumps(double height, double wavelength) {
  const double k = 2.0 * std::numbers::pi / wavelength;
  return [=](double x, double y) { return 0.5 * height * std::sin(k * x) * std::sin(k * y); };
}

HeightFn Box(double cx, double cy, double lx, double ly, double height) {
  return [=](double x, double y) {
    return std::abs(x - cx) < 0.5 * lx && std::abs(y - cy) < 0.5 * ly ? height : 0.0;
  };
}

std::vector<Point> SampleGrid(const HeightFn& f, double x0, double y0, int nx, int ny,
                              double resolution) {
  std::vector<Point> points;
  points.reserve(static_cast<size_t>(nx) * ny);
  for (int r = 0; r < ny; ++r) {
    for (int c = 0; c < nx; ++c) {
      const double x = x0 + (c + 0.5) * resolution;
      const double y = y0 + (r + 0.5) * resolution;
      points.push_back({x, y, f(x, y), 0.0});
    }
  }
  return points;
}

std::vector<Point> LidarRing(double sx, double sy, double height, double elevation_rad,
                             int firings) {
  const double range_xy = height / std::tan(-elevation_rad);
  std::vector<Point> points;
  for (int k = 0; k < firings; ++k) {
    const double az = 2.0 * std::numbers::pi * k / firings;
    points.push_back({sx + range_xy * std::cos(az), sy + range_xy * std::sin(az), 0.0, 0.0});
  }
  return points;
}

std::vector<std::vector<Point>> ScanBatches(unsigned seed, int scans, int points_per_scan) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  const HeightFn bumps = Bumps(0.1, 1.3), block = Box(3.0, 1.0, 0.5, 0.7, 0.5);
  const HeightFn step = Step(6.0, 0.0, 0.3, 0.25);
  auto ground = [&](double x, double y) { return bumps(x, y) + block(x, y) + step(x, y); };
  std::vector<std::vector<Point>> batches;
  std::vector<Point> late, later;  // points of the last scan that arrive after this one's
  for (int k = 0; k < scans; ++k) {
    if (batches.empty() || unit(rng) > 0.2) batches.emplace_back();
    std::vector<Point>& batch = batches.back();
    const double sx = 0.15 * k, t0 = 0.1 * k;
    for (int n = 0; n < points_per_scan; ++n) {
      const double range = 5.0 * unit(rng) * unit(rng) + 0.3;
      const double az = 2.0 * std::numbers::pi * unit(rng);
      const double x = sx + range * std::cos(az), y = range * std::sin(az);
      const Point p{x, y, ground(x, y) + noise(rng), t0 + 0.1 * (n + unit(rng)) / points_per_scan};
      (unit(rng) < 0.02 ? later : batch).push_back(p);
    }
    batch.insert(batch.end(), late.begin(), late.end());
    late.swap(later);
    later.clear();
  }
  batches.back().insert(batches.back().end(), late.begin(), late.end());
  return batches;
}

std::vector<std::pair<size_t, size_t>> SpansAroundIngestBlock(size_t n) {
  constexpr size_t kSizes[] = {1, 63, 64, 65, 129, 700};
  std::vector<std::pair<size_t, size_t>> spans;
  for (size_t begin = 0, k = 0; begin < n; ++k) {
    const size_t count = std::min(n - begin, kSizes[k % std::size(kSizes)]);
    spans.push_back({begin, count});
    begin += count;
  }
  return spans;
}

::testing::AssertionResult ChangesAreListed(const std::vector<Raster>& before,
                                            const std::vector<Raster>& after,
                                            const std::vector<ChunkCells>& listed, int* changed) {
  *changed = 0;
  if (before.empty()) return ::testing::AssertionSuccess();
  const CellBox& box = before.front().box;
  Raster in_list = Raster::Unknown(box, before.front().cell_size);
  for (const ChunkCells& chunk : listed) {
    chunk.ForEachCell([&](CellIndex c) {
      if (box.Contains(c)) in_list.at(c) = 1.0f;
    });
  }
  for (size_t l = 0; l < after.size(); ++l) {
    for (Eigen::Index q = 0; q < in_list.values.size(); ++q) {
      const float x = before[l].values.data()[q], y = after[l].values.data()[q];
      if (x == y || (std::isnan(x) && std::isnan(y))) continue;
      ++*changed;
      if (in_list.values.data()[q] != 1.0f) {
        return ::testing::AssertionFailure() << "layer " << l << ": a cell changed from " << x
                                             << " to " << y << " but is not listed";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult RastersNear(const Raster& expected, const Raster& actual,
                                       double tolerance) {
  if (!(expected.box == actual.box)) {
    return ::testing::AssertionFailure() << "boxes differ";
  }
  int mismatches = 0;
  std::ostringstream first;
  for (int64_t r = 0; r < expected.rows(); ++r) {
    for (int64_t c = 0; c < expected.cols(); ++c) {
      const float e = expected.values(r, c), a = actual.values(r, c);
      const bool bad = std::isnan(e) != std::isnan(a) ||
                       (!std::isnan(e) && !(std::abs(e - a) <= tolerance));
      if (bad && mismatches++ < 5) {
        first << " (row " << r << ", col " << c << "): expected " << e << " got " << a << ";";
      }
    }
  }
  if (mismatches == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << mismatches << " cells differ beyond " << tolerance
                                       << ":" << first.str();
}

std::vector<Point> WithHugeCoordinates(const std::vector<Point>& good, size_t every, int* bad) {
  const double flt_max = std::numeric_limits<float>::max();
  const double wild[] = {flt_max, -flt_max, 1e30, kMaxMapCoordinate + 1.0};
  std::vector<Point> all;
  *bad = 0;
  for (size_t k = 0; k < good.size(); ++k) {
    all.push_back(good[k]);
    if (k % every != 0) continue;
    for (double v : wild) {
      for (int axis = 0; axis < 3; ++axis) {
        Point p = good[k];
        (axis == 0 ? p.x : axis == 1 ? p.y : p.z) = v;
        all.push_back(p);
        ++*bad;
      }
    }
  }
  return all;
}

}  // namespace rover::testing
