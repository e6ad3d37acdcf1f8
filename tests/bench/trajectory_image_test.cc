#include "rover/bench/report/trajectory_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/bench/report/map_image.h"
#include "rover/core/raster.h"

namespace rover::bench {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsGreen(const cv::Vec3b& bgr) { return bgr[1] > bgr[2] + 60 && bgr[1] > bgr[0] + 60; }
bool IsRed(const cv::Vec3b& bgr) { return bgr[2] > bgr[1] + 100 && bgr[2] > bgr[0] + 100; }
bool IsDark(const cv::Vec3b& bgr) { return bgr[0] < 70 && bgr[1] < 70 && bgr[2] < 70; }
bool Near(const cv::Vec3b& a, const cv::Vec3b& b, int tolerance = 3) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(a[k] - b[k]) > tolerance) return false;
  }
  return true;
}
std::string Describe(const cv::Vec3b& bgr) {
  return "BGR(" + std::to_string(bgr[0]) + "," + std::to_string(bgr[1]) + "," +
         std::to_string(bgr[2]) + ")";
}

// The pixel holding world point (x, y), offset by (dx, dy) pixels.
cv::Vec3b At(const cv::Mat& panel, const PanelLayout& layout, const Raster& raster, double x,
             double y, int dx = 0, int dy = 0) {
  const cv::Point2d p = WorldToPanel(layout, raster, x, y);
  return panel.at<cv::Vec3b>(static_cast<int>(std::floor(p.y)) + dy,
                             static_cast<int>(std::floor(p.x)) + dx);
}

PanelStyle Style(const std::string& title) {
  PanelStyle style;
  style.title = title;
  return style;
}

// A smooth (green) square field of 10 m: 40 x 40 cells of 0.25 m, its south-west corner at
// the origin.
Raster Field() {
  Raster r = Raster::Unknown({0, 0, 40, 40}, 0.25);
  r.values.setZero();
  return r;
}

TEST(TrajectoryImageTest, WorldToPanelMapsCellCentresToTheCentresOfTheirBlocks) {
  // A checkerboard, so that each block's colour tells which cell it shows.
  Raster r = Raster::Unknown({-10, 4, 20, 24}, 0.5);
  for (int row = 0; row < 20; ++row) {
    for (int col = 0; col < 30; ++col) r.values(row, col) = static_cast<float>((row + col) % 2);
  }
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(r, Style("cells"), &layout);
  const int s = layout.cell_pixels;
  ASSERT_GT(s, 1);
  ASSERT_EQ(layout.cells_per_pixel, 1);
  for (int row : {0, 7, 19}) {
    for (int col : {0, 12, 29}) {
      // The centre of cell (row, col) in world metres, row 0 north.
      const double x = (-10 + col + 0.5) * 0.5;
      const double y = (24 - row - 0.5) * 0.5;
      const cv::Point2d p = WorldToPanel(layout, r, x, y);
      EXPECT_NEAR(p.x, layout.map.x + col * s + s / 2.0, 1e-9) << row << "," << col;
      EXPECT_NEAR(p.y, layout.map.y + row * s + s / 2.0, 1e-9) << row << "," << col;
      const cv::Vec3b shown = At(panel, layout, r, x, y);
      EXPECT_TRUE((row + col) % 2 == 0 ? IsGreen(shown) : IsRed(shown)) << Describe(shown);
    }
  }
  // The map's corners are the raster's.
  const cv::Point2d nw = WorldToPanel(layout, r, -5.0, 12.0);
  EXPECT_NEAR(nw.x, layout.map.x, 1e-9);
  EXPECT_NEAR(nw.y, layout.map.y, 1e-9);
  const cv::Point2d se = WorldToPanel(layout, r, 10.0, 2.0);
  EXPECT_NEAR(se.x, layout.map.br().x, 1e-9);
  EXPECT_NEAR(se.y, layout.map.br().y, 1e-9);
}

TEST(TrajectoryImageTest, WorldToPanelOnReducedMaps) {
  // 2000 x 100 cells: 3 x 3 cells per pixel, reduced from the north-west corner.
  Raster r = Raster::Unknown({0, 0, 2000, 100}, 0.1);
  r.values.setZero();
  r.values(40, 1000) = 1.0f;
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(r, Style("big"), &layout);
  ASSERT_EQ(layout.cells_per_pixel, 3);
  ASSERT_EQ(layout.cell_pixels, 1);
  // The centre of the 3 x 3 block of cells of pixel (m, n) is that pixel's centre.
  for (int m : {0, 13, 33}) {
    for (int n : {0, 333, 666}) {
      const double x = (3 * n + 1.5) * 0.1;
      const double y = (100 - 3 * m - 1.5) * 0.1;
      const cv::Point2d p = WorldToPanel(layout, r, x, y);
      EXPECT_NEAR(p.x, layout.map.x + n + 0.5, 1e-9);
      EXPECT_NEAR(p.y, layout.map.y + m + 0.5, 1e-9);
    }
  }
  // The one rough cell shows at the pixel holding its centre.
  const double x = 1000.5 * 0.1, y = (100 - 40 - 0.5) * 0.1;
  EXPECT_TRUE(IsRed(At(panel, layout, r, x, y)));
  EXPECT_TRUE(IsGreen(At(panel, layout, r, x, y, 2, 0)));
}

TEST(TrajectoryImageTest, SamplesAreDrawnInTheirSpeedColourWithADarkOutline) {
  const Raster map = Field();
  TrajectoryOverlay overlay;
  overlay.max_speed = 3.0;
  overlay.start = {1.0, 9.0};
  // West to east along y = 5 m, faster and faster.
  overlay.samples = {
      {0.0, 2.0, 5.0, 0.5, 1.0}, {1.0, 5.0, 5.0, 1.5, 2.0}, {2.0, 8.0, 5.0, 3.0, 3.0}};
  PanelLayout layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("trajectory"), overlay, &layout);
  ASSERT_EQ(layout.cells_per_pixel, 1);
  const cv::Vec3b slow = SpeedColor(0.5f / 3.0f), middle = SpeedColor(0.5f),
                  fast = SpeedColor(1.0f);
  EXPECT_TRUE(Near(At(panel, layout, map, 2.0, 5.0), slow))
      << Describe(At(panel, layout, map, 2.0, 5.0));
  EXPECT_TRUE(Near(At(panel, layout, map, 5.0, 5.0), middle))
      << Describe(At(panel, layout, map, 5.0, 5.0));
  EXPECT_TRUE(Near(At(panel, layout, map, 8.0, 5.0), fast))
      << Describe(At(panel, layout, map, 8.0, 5.0));
  // Each sample owns the half of a segment next to it.
  EXPECT_TRUE(Near(At(panel, layout, map, 4.0, 5.0), middle));
  EXPECT_TRUE(Near(At(panel, layout, map, 3.0, 5.0), slow));
  EXPECT_TRUE(Near(At(panel, layout, map, 7.0, 5.0), fast));
  // The colours differ: the ramp is not flat.
  EXPECT_FALSE(Near(slow, fast, 40));
  // A dark outline 3.5 to 4.5 px off the line's centre (OpenCV's anti-aliased lines are about
  // 2 px wider than their thickness), and the map untouched 1 m away.
  EXPECT_TRUE(IsDark(At(panel, layout, map, 5.0, 5.0, 0, 4)))
      << Describe(At(panel, layout, map, 5.0, 5.0, 0, 4));
  EXPECT_TRUE(IsDark(At(panel, layout, map, 5.0, 5.0, 0, -4)))
      << Describe(At(panel, layout, map, 5.0, 5.0, 0, -4));
  EXPECT_EQ(At(panel, layout, map, 5.0, 6.0), RoughnessColor(0.0f));
  EXPECT_EQ(At(panel, layout, map, 5.0, 4.0), RoughnessColor(0.0f));
  // Past the last sample there is no line.
  EXPECT_EQ(At(panel, layout, map, 9.0, 5.0), RoughnessColor(0.0f));
  // Faster than max_speed is clamped; NaN is stopped.
  EXPECT_EQ(SpeedColor(2.0f), SpeedColor(1.0f));
  EXPECT_EQ(SpeedColor(std::numeric_limits<float>::quiet_NaN()), SpeedColor(0.0f));
}

TEST(TrajectoryImageTest, DenseSamplesKeepTheirColoursAndTheLineItsEnds) {
  // 100 Hz at 0.5 m/s: 5 mm apart, under half a pixel; the speed grows along x.
  const Raster map = Field();
  TrajectoryOverlay overlay;
  overlay.start = {1.0, 9.0};
  for (int k = 0; k <= 1200; ++k) {
    const double x = 2.0 + 0.005 * k;
    overlay.samples.push_back({0.01 * k, x, 5.0, 0.5 * (x - 2.0), 3.0});
  }
  PanelLayout layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("dense"), overlay, &layout);
  for (double x : {2.5, 4.0, 6.5, 7.9}) {
    const cv::Vec3b expected = SpeedColor(static_cast<float>(0.5 * (x - 2.0) / 3.0));
    EXPECT_TRUE(Near(At(panel, layout, map, x, 5.0), expected, 6))
        << x << " " << Describe(At(panel, layout, map, x, 5.0)) << " vs " << Describe(expected);
  }
  // The line ends at the last sample (x = 8 m): drawn there, not 10 px further.
  EXPECT_TRUE(Near(At(panel, layout, map, 8.0, 5.0, -1, 0), SpeedColor(1.0f), 6));
  EXPECT_EQ(At(panel, layout, map, 8.0, 5.0, 10, 0), RoughnessColor(0.0f));
}

TEST(TrajectoryImageTest, MarksAreCentredAtTheirPoints) {
  const Raster map = Field();
  TrajectoryOverlay overlay;
  overlay.start = {2.0, 8.0};
  overlay.waypoints = {{8.0, 8.0}, {5.0, 2.0}};
  overlay.goal_radius = 1.0;
  overlay.events = {{5.0, 5.0, RunEventMark::kCollision},
                    {2.0, 2.0, RunEventMark::kWheelStrike},
                    {8.0, 3.0, RunEventMark::kHazardEntered}};
  PanelLayout layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("marks"), overlay, &layout);
  // Collision: a red X, its centre and its four arms red, straight out from it the map.
  EXPECT_TRUE(IsRed(At(panel, layout, map, 5.0, 5.0))) << Describe(At(panel, layout, map, 5, 5));
  for (int d : {-5, 5}) {
    for (int e : {-5, 5}) EXPECT_TRUE(IsRed(At(panel, layout, map, 5.0, 5.0, d, e)));
  }
  for (int d : {-9, 9}) {
    EXPECT_TRUE(IsGreen(At(panel, layout, map, 5.0, 5.0, d, 0)));
    EXPECT_TRUE(IsGreen(At(panel, layout, map, 5.0, 5.0, 0, d)));
  }
  EXPECT_TRUE(IsGreen(At(panel, layout, map, 5.0, 5.0, 12, 12)));
  // Wheel strike: orange around its point; hazard entry: a black dot.
  EXPECT_TRUE(Near(At(panel, layout, map, 2.0, 2.0), kWheelStrikeColor, 2));
  EXPECT_TRUE(Near(At(panel, layout, map, 2.0, 2.0, 0, -3), kWheelStrikeColor, 2));
  EXPECT_TRUE(IsGreen(At(panel, layout, map, 2.0, 2.0, 0, 12)));
  EXPECT_TRUE(IsDark(At(panel, layout, map, 8.0, 3.0)));
  EXPECT_TRUE(IsGreen(At(panel, layout, map, 8.0, 3.0, 6, 0)));
  // Start: a white disc.
  const cv::Vec3b start = At(panel, layout, map, 2.0, 8.0);
  EXPECT_TRUE(start[0] > 245 && start[1] > 245 && start[2] > 245) << Describe(start);
  // Goal: a ring of goal_radius (1 m = 4 cells) around a dark dot, empty between them.
  const int ring = 4 * layout.cell_pixels;
  EXPECT_TRUE(IsDark(At(panel, layout, map, 5.0, 2.0)));
  EXPECT_TRUE(IsGreen(At(panel, layout, map, 5.0, 2.0, ring / 2, 0)));
  for (int sign : {-1, 1}) {
    EXPECT_TRUE(IsDark(At(panel, layout, map, 5.0, 2.0, sign * ring, 0)) ||
                IsDark(At(panel, layout, map, 5.0, 2.0, sign * ring - 1, 0)));
    EXPECT_TRUE(IsDark(At(panel, layout, map, 5.0, 2.0, 0, sign * ring)) ||
                IsDark(At(panel, layout, map, 5.0, 2.0, 0, sign * ring - 1)));
    EXPECT_TRUE(IsGreen(At(panel, layout, map, 5.0, 2.0, sign * (ring + 6), 0)));
  }
  // An intermediate waypoint: a mark there (not the map's green).
  EXPECT_FALSE(IsGreen(At(panel, layout, map, 8.0, 8.0)));
}

TEST(TrajectoryImageTest, PointsOutsideTheMapDrawNothingOutsideIt) {
  const Raster map = Field();
  // Everything outside the map, non-finite, huge, or crossing the map from far away.
  TrajectoryOverlay outside;
  outside.start = {-50.0, 5.0};
  outside.waypoints = {{1e300, 1e300}, {-1e12, 3.0}};
  outside.goal_radius = 1e9;
  outside.samples = {{0, -30.0, 5.0, 1, 1},  {1, 40.0, 5.0, 2, 2},  {2, kNaN, 0.0, 1, 1},
                     {3, kInf, -kInf, 1, 1}, {4, 1e15, 1e15, 3, 3}, {5, -1e200, 7.0, 1, 1},
                     {6, 1e200, 7.0, 2, 2},  {7, 5.0, 1e300, 2, 2}, {8, 5.0, -1e300, 2, 2}};
  outside.events = {{-0.05, 7.5, RunEventMark::kCollision},  // 4.4 px west of the map
                    {11.0, -1.0, RunEventMark::kWheelStrike},
                    {kNaN, kInf, RunEventMark::kHazardEntered},
                    {1e300, -1e300, RunEventMark::kCollision}};
  outside.planned_paths = {{{-100.0, -100.0}, {100.0, 100.0}}, {{kNaN, 0.0}, {1e20, 1e20}}};
  // The same legend and caption length with nothing near the map.
  TrajectoryOverlay reference;
  reference.start = {-50.0, 5.0};
  reference.waypoints = {{-1e3, -1e3}, {-1e3, -1e3}};
  reference.goal_radius = 1e9;
  reference.planned_paths = {{}};
  reference.samples = {{0, -1e3, -1e3, 1, 1}, {1, -1e3, -1e3, 1, 1}};
  reference.events = {{-1e3, 0, RunEventMark::kCollision},
                      {-1e3, 0, RunEventMark::kWheelStrike},
                      {-1e3, 0, RunEventMark::kHazardEntered},
                      {-1e3, 0, RunEventMark::kCollision}};
  PanelLayout layout, reference_layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("outside"), outside, &layout);
  const cv::Mat expected =
      RenderTrajectoryPanel(map, Style("outside"), reference, &reference_layout);
  ASSERT_EQ(panel.size(), expected.size());
  ASSERT_EQ(layout.map, reference_layout.map);
  // Every pixel outside the map's rect is the reference's, except the caption (the driven
  // distance differs) in the last rows.
  int differing = 0;
  for (int y = 0; y < panel.rows - 60; ++y) {
    for (int x = 0; x < panel.cols; ++x) {
      if (layout.map.contains({x, y})) continue;
      differing += panel.at<cv::Vec3b>(y, x) != expected.at<cv::Vec3b>(y, x) ? 1 : 0;
    }
  }
  EXPECT_EQ(differing, 0);
  // Inside, the segments that cross the map are drawn: the 2 m/s line along y = 5 m.
  EXPECT_TRUE(Near(At(panel, layout, map, 6.0, 5.0), SpeedColor(2.0f / 3.0f)))
      << Describe(At(panel, layout, map, 6.0, 5.0));
  EXPECT_TRUE(Near(At(panel, layout, map, 2.0, 5.0), SpeedColor(1.0f / 3.0f)));
  // The planned path from (-100, -100) to (100, 100) crosses the map as a light grey line.
  for (double t : {1.0, 3.0, 8.5}) {
    const cv::Vec3b v = At(panel, layout, map, t, t);
    EXPECT_TRUE(std::abs(v[0] - v[1]) < 8 && std::abs(v[1] - v[2]) < 8 && v[0] > 160 && v[0] < 220)
        << t << " " << Describe(v);
  }
  // The collision just west of the map shows the ends of its arms inside it.
  const int collision_y = static_cast<int>(WorldToPanel(layout, map, 0.0, 7.5).y);
  int red = 0;
  for (int y = collision_y - 10; y <= collision_y + 10; ++y) {
    for (int x = layout.map.x; x < layout.map.x + 4; ++x) red += IsRed(panel.at<cv::Vec3b>(y, x));
  }
  EXPECT_GT(red, 2);
}

TEST(TrajectoryImageTest, HugeMapsAreReducedAndTheTrajectoryFollows) {
  Raster map = Raster::Unknown({-1000, -500, 1000, 500}, 0.1);  // 2000 x 1000 cells
  map.values.setZero();
  TrajectoryOverlay overlay;
  overlay.start = {-90.0, -40.0};
  overlay.waypoints = {{90.0, 40.0}};
  overlay.samples = {
      {0, -90.0, -40.0, 1.0, 1.0}, {10, 0.0, 0.0, 2.0, 2.0}, {20, 90.0, 40.0, 3.0, 3.0}};
  overlay.events = {{-45.0, -20.0, RunEventMark::kCollision}};
  PanelLayout layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("huge"), overlay, &layout);
  ASSERT_GT(layout.cells_per_pixel, 1);
  EXPECT_LE(std::max(layout.map.width, layout.map.height), 900);
  EXPECT_TRUE(Near(At(panel, layout, map, 0.0, 0.0), SpeedColor(2.0f / 3.0f)))
      << Describe(At(panel, layout, map, 0.0, 0.0));
  EXPECT_TRUE(Near(At(panel, layout, map, 45.0, 20.0), SpeedColor(1.0f)));
  EXPECT_TRUE(IsRed(At(panel, layout, map, -45.0, -20.0)));
  EXPECT_TRUE(IsGreen(At(panel, layout, map, 0.0, 30.0)));
}

TEST(TrajectoryImageTest, BadOverlaysAreRejected) {
  const Raster map = Field();
  TrajectoryOverlay overlay;
  overlay.max_speed = 0.0;
  EXPECT_THROW(RenderTrajectoryPanel(map, Style("x"), overlay), std::invalid_argument);
  overlay.max_speed = kNaN;
  EXPECT_THROW(RenderTrajectoryPanel(map, Style("x"), overlay), std::invalid_argument);
  overlay.max_speed = 3.0;
  overlay.goal_radius = -1.0;
  EXPECT_THROW(RenderTrajectoryPanel(map, Style("x"), overlay), std::invalid_argument);
  overlay.goal_radius = 1.5;
  EXPECT_THROW(RenderTrajectoryPanel(Raster::Unknown({0, 0, 0, 4}, 1.0), Style("x"), overlay),
               std::invalid_argument);
  // No samples, no events, no waypoints: just the map.
  PanelLayout layout;
  const cv::Mat panel = RenderTrajectoryPanel(map, Style("empty"), overlay, &layout);
  EXPECT_EQ(At(panel, layout, map, 5.0, 5.0), RoughnessColor(0.0f));
}

}  // namespace
}  // namespace rover::bench
