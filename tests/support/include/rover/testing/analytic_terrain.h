// Analytic terrains with known planes, normals and steps, sampled the way a DEM is (one point
// per pixel centre) or the way a LiDAR ring is, plus NaN-aware raster comparisons.
#ifndef ROVER_TESTS_SUPPORT_ANALYTIC_TERRAIN_H_
#define ROVER_TESTS_SUPPORT_ANALYTIC_TERRAIN_H_

#include <gtest/gtest.h>

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "rover/core/chunked_grid.h"
#include "rover/core/point.h"
#include "rover/core/raster.h"

namespace rover::testing {

// A height field z = f(x, y), metres.
using HeightFn = std::function<double(double x, double y)>;

// z = a x + b y + c.
HeightFn Plane(double a, double b, double c);
// A plane tilted by `tilt_rad` towards azimuth `azimuth_rad` (0 = rising towards +x).
HeightFn TiltedPlane(double tilt_rad, double azimuth_rad, double c = 0.0);
// Flat at 0, `height` where the signed distance along direction `yaw_rad` from (x0, y0) is
// >= 0 (a straight ledge; yaw 0 puts the ledge edge on the line x = x0).
HeightFn Step(double x0, double y0, double yaw_rad, double height);
// Egg-crate bumps: (height / 2) * sin(2 pi x / wavelength) * sin(2 pi y / wavelength), so the
// peak-to-trough height is `height`.
HeightFn Bumps(double height, double wavelength);
// A rectangular block of `height` on flat ground at 0, centred at (cx, cy), side lengths
// (lx, ly), axis-aligned.
HeightFn Box(double cx, double cy, double lx, double ly, double height);

// One point at the centre of every pixel of a DEM of `resolution` covering
// [x0, x0 + nx * resolution) x [y0, y0 + ny * resolution), row by row, t = 0.
std::vector<Point> SampleGrid(const HeightFn& f, double x0, double y0, int nx, int ny,
                              double resolution);

// `good` with, after every `every`-th point, copies of it with one coordinate (x, y or z in
// turn) set to a finite but huge value: +-FLT_MAX, 1e30, and just beyond kMaxMapCoordinate.
// *bad counts the copies.
std::vector<Point> WithHugeCoordinates(const std::vector<Point>& good, size_t every, int* bad);

// One LiDAR ring over flat ground z = 0: a sensor at (sx, sy, height) firing at elevation
// `elevation_rad` (< 0), `firings` azimuths evenly over 360 degrees; points on the ground.
std::vector<Point> LidarRing(double sx, double sy, double height, double elevation_rad,
                             int firings);

// Point batches as a map receives them from a LiDAR on a rover driving east at 1.5 m/s over
// bumps (0.1 m), a 0.5 m block and a 0.25 m step, with 2 cm height noise: scan k (t in
// [0.1 k, 0.1 (k + 1))) holds `points_per_scan` points within 5 m of the sensor, denser near
// it; a batch holds one scan or, now and then, two; about 1 point in 50 arrives a scan late
// (out of order). Deterministic in `seed`. For tests of incremental updates against full ones.
std::vector<std::vector<Point>> ScanBatches(unsigned seed, int scans, int points_per_scan);

// [0, n) cut into consecutive spans of 1, 63, 64, 65, 129 and 700 points, over and over (the
// last one shorter): sizes on both sides of the maps' 64-point ingest block. {begin, count}.
std::vector<std::pair<size_t, size_t>> SpansAroundIngestBlock(size_t n);

// Feeds `points` to `blocks` through AddPoints, span by span of SpansAroundIngestBlock, and to
// `single` one AddPoint at a time, calling after_span(k) after span k (to update and compare the
// two maps mid-stream).
template <typename Map, typename AfterSpan>
void IngestInBlocksAndSingly(Map& blocks, Map& single, std::span<const Point> points,
                             AfterSpan&& after_span) {
  const auto spans = SpansAroundIngestBlock(points.size());
  for (size_t k = 0; k < spans.size(); ++k) {
    const auto [begin, n] = spans[k];
    blocks.AddPoints(points.subspan(begin, n));
    for (size_t q = begin; q < begin + n; ++q) single.AddPoint(points[q]);
    after_span(k);
  }
}

// Whether every cell whose value differs between before[l] and after[l] (rasters of the same
// box, layer by layer; NaN equals NaN) is in `listed`, the cells a map's last_updated() gave:
// how tests check that an update lists every cell it changed. *changed counts the differences.
::testing::AssertionResult ChangesAreListed(const std::vector<Raster>& before,
                                            const std::vector<Raster>& after,
                                            const std::vector<ChunkCells>& listed, int* changed);

// Equal shape, equal NaN positions, and finite values within `tolerance`.
::testing::AssertionResult RastersNear(const Raster& expected, const Raster& actual,
                                       double tolerance);

}  // namespace rover::testing

#endif  // ROVER_TESTS_SUPPORT_ANALYTIC_TERRAIN_H_
