#include "rover/bench/report/map_image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rover/core/raster.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Colour classes by hand, independent of the exact palette.
bool IsGreen(const cv::Vec3b& bgr) { return bgr[1] > bgr[2] + 60 && bgr[1] > bgr[0] + 60; }
bool IsRed(const cv::Vec3b& bgr) { return bgr[2] > bgr[1] + 100 && bgr[2] > bgr[0] + 100; }
bool IsYellow(const cv::Vec3b& bgr) { return bgr[2] > 180 && bgr[1] > 180 && bgr[0] < 100; }
bool IsMidGrey(const cv::Vec3b& bgr) {
  return std::abs(bgr[0] - bgr[1]) < 8 && std::abs(bgr[1] - bgr[2]) < 8 && bgr[0] > 100 &&
         bgr[0] < 160;
}
bool IsWhite(const cv::Vec3b& bgr) { return bgr[0] > 245 && bgr[1] > 245 && bgr[2] > 245; }
bool IsDark(const cv::Vec3b& bgr) { return bgr[0] < 80 && bgr[1] < 80 && bgr[2] < 80; }

// The pixel at the centre of the block showing raster (row, col).
cv::Vec3b AtCell(const cv::Mat& panel, const PanelLayout& layout, int row, int col) {
  const int s = layout.cell_pixels;
  return panel.at<cv::Vec3b>(layout.map.y + row * s + s / 2, layout.map.x + col * s + s / 2);
}

std::string Describe(const cv::Vec3b& bgr) {
  return "BGR(" + std::to_string(bgr[0]) + "," + std::to_string(bgr[1]) + "," +
         std::to_string(bgr[2]) + ")";
}

int CountPixels(const cv::Mat& image, const cv::Rect& region, bool (*predicate)(const cv::Vec3b&)) {
  int n = 0;
  const cv::Rect r = region & cv::Rect(0, 0, image.cols, image.rows);
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) n += predicate(image.at<cv::Vec3b>(y, x)) ? 1 : 0;
  }
  return n;
}

// A style with a title and kind; the other fields keep their defaults.
PanelStyle Style(const std::string& title, PanelKind kind = PanelKind::kRoughness) {
  PanelStyle style;
  style.title = title;
  style.kind = kind;
  return style;
}

// 30 x 20 cells of 0.5 m: columns 0-9 roughness 0, 10-19 roughness 1, 20-29 unknown, except
// row 0 (north), which is 0.5 everywhere.
Raster ThreeRegions() {
  Raster r = Raster::Unknown({-10, 4, 20, 24}, 0.5);
  for (int row = 0; row < 20; ++row) {
    for (int col = 0; col < 30; ++col) {
      r.values(row, col) = row == 0 ? 0.5f : col < 10 ? 0.0f : col < 20 ? 1.0f : kNaN;
    }
  }
  return r;
}

TEST(MapImageTest, TruthClassPanelColoursEachClass) {
  // Columns 0-9 smooth (0), 10-19 rough (1), 20-29 hazard (2); row 0 unknown.
  Raster r = Raster::Unknown({0, 0, 30, 20}, 0.2);
  for (int row = 1; row < 20; ++row) {
    for (int col = 0; col < 30; ++col) r.values(row, col) = static_cast<float>(col / 10);
  }
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(r, Style("truth", PanelKind::kTruthClass), &layout);
  for (int row = 1; row < 20; row += 4) {
    EXPECT_TRUE(IsGreen(AtCell(panel, layout, row, 3))) << Describe(AtCell(panel, layout, row, 3));
    EXPECT_TRUE(IsYellow(AtCell(panel, layout, row, 13)))
        << Describe(AtCell(panel, layout, row, 13));
    EXPECT_TRUE(IsRed(AtCell(panel, layout, row, 23))) << Describe(AtCell(panel, layout, row, 23));
  }
  EXPECT_TRUE(IsMidGrey(AtCell(panel, layout, 0, 5)));
}

TEST(MapImageTest, ReliefIsLitFromTheNorthWest) {
  // A ridge along y: its west flank faces the north-west sun, its east flank faces away.
  Raster r = Raster::Unknown({0, 0, 40, 20}, 0.5);
  for (int row = 0; row < 20; ++row) {
    for (int col = 0; col < 40; ++col) r.values(row, col) = 4.0f - 0.4f * std::abs(col - 20);
  }
  PanelStyle style = Style("relief", PanelKind::kRelief);
  style.units = "m";
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(r, style, &layout);
  auto brightness = [&](int col) {
    const cv::Vec3b v = AtCell(panel, layout, 10, col);
    return v[0] + v[1] + v[2];
  };
  // Same height on both flanks, so the same base colour: only the light differs.
  EXPECT_GT(brightness(15), brightness(25) + 60);
  // Higher is paler on the ramp at equal light (two points on the west flank).
  EXPECT_GT(brightness(18), brightness(5));
}

TEST(MapImageTest, RoughnessPanelShowsTheCellColoursAtTheirBlocks) {
  const Raster raster = ThreeRegions();
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(raster, Style("Roughness (Loh et al.)"), &layout);
  ASSERT_EQ(panel.type(), CV_8UC3);
  ASSERT_GE(layout.cell_pixels, 2);
  EXPECT_EQ(layout.map.width, 30 * layout.cell_pixels);
  EXPECT_EQ(layout.map.height, 20 * layout.cell_pixels);
  ASSERT_TRUE((layout.map & cv::Rect(0, 0, panel.cols, panel.rows)) == layout.map);
  for (int row = 1; row < 20; row += 3) {
    for (int col : {0, 4, 9}) EXPECT_TRUE(IsGreen(AtCell(panel, layout, row, col))) << row;
    for (int col : {10, 15, 19}) EXPECT_TRUE(IsRed(AtCell(panel, layout, row, col))) << row;
    for (int col : {20, 25, 29}) {
      EXPECT_TRUE(IsMidGrey(AtCell(panel, layout, row, col)))
          << row << "," << col << " " << Describe(AtCell(panel, layout, row, col));
    }
  }
  // Row 0 is the north edge, at the top of the picture.
  for (int col : {0, 12, 29}) EXPECT_TRUE(IsYellow(AtCell(panel, layout, 0, col))) << col;
}

TEST(MapImageTest, CellsAreUniformBlocksWithoutBlur) {
  Raster raster = Raster::Unknown({0, 0, 17, 11}, 1.0);
  for (int i = 0; i < raster.values.size(); ++i) {
    raster.values.data()[i] = i % 3 == 0 ? kNaN : static_cast<float>(i % 5) / 4.0f;
  }
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(raster, Style("blocks"), &layout);
  const int s = layout.cell_pixels;
  ASSERT_GT(s, 1);
  for (int row = 0; row < 11; ++row) {
    for (int col = 0; col < 17; ++col) {
      const cv::Vec3b expected = RoughnessColor(raster.values(row, col));
      const cv::Rect block(layout.map.x + col * s, layout.map.y + row * s, s, s);
      int mismatches = 0;
      for (int y = block.y; y < block.y + s; ++y) {
        for (int x = block.x; x < block.x + s; ++x) {
          mismatches += panel.at<cv::Vec3b>(y, x) == expected ? 0 : 1;
        }
      }
      EXPECT_EQ(mismatches, 0) << row << "," << col;
    }
  }
}

TEST(MapImageTest, NorthWestCellIsTopLeft) {
  Raster raster = Raster::Unknown({-5, -5, 15, 5}, 0.25);
  raster.values.setZero();
  raster.at({-5, 4}) = 1.0f;   // west-most column, north-most row
  raster.at({14, -5}) = 1.0f;  // east-most column, south-most row
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(raster, Style("orientation"), &layout);
  EXPECT_TRUE(IsRed(panel.at<cv::Vec3b>(layout.map.y, layout.map.x)));
  EXPECT_TRUE(IsRed(panel.at<cv::Vec3b>(layout.map.br().y - 1, layout.map.br().x - 1)));
  EXPECT_TRUE(IsGreen(panel.at<cv::Vec3b>(layout.map.y, layout.map.br().x - 1)));
  EXPECT_TRUE(IsGreen(panel.at<cv::Vec3b>(layout.map.br().y - 1, layout.map.x)));
}

TEST(MapImageTest, PtaPanelSplitsAtTheThreshold) {
  Raster raster = Raster::Unknown({0, 0, 4, 1}, 1.0);
  raster.values << 0.99f, 0.5f, 0.95f, kNaN;
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(raster, Style("PTA (0.95)", PanelKind::kPta), &layout);
  EXPECT_TRUE(IsRed(AtCell(panel, layout, 0, 0)));
  EXPECT_TRUE(IsGreen(AtCell(panel, layout, 0, 1)));
  EXPECT_TRUE(IsGreen(AtCell(panel, layout, 0, 2)));  // not above the threshold
  EXPECT_TRUE(IsMidGrey(AtCell(panel, layout, 0, 3)));
  // The legend shows the three swatches right of the map.
  const cv::Rect legend(layout.map.br().x + 2, 0, panel.cols - layout.map.br().x - 2, panel.rows);
  auto is_obstacle = [](const cv::Vec3b& c) { return c == kObstacleColor; };
  auto is_drivable = [](const cv::Vec3b& c) { return c == kDrivableColor; };
  auto is_unknown = [](const cv::Vec3b& c) { return c == kUnknownColor; };
  EXPECT_GT(CountPixels(panel, legend, is_obstacle), 100);
  EXPECT_GT(CountPixels(panel, legend, is_drivable), 100);
  EXPECT_GT(CountPixels(panel, legend, is_unknown), 100);

  PanelStyle low_threshold = Style("PTA (0.4)", PanelKind::kPta);
  low_threshold.pta_threshold = 0.4;
  const cv::Mat low = RenderLayerPanel(raster, low_threshold, &layout);
  EXPECT_TRUE(IsRed(AtCell(low, layout, 0, 1)));
  EXPECT_TRUE(IsRed(AtCell(low, layout, 0, 2)));
  // A score equal to the threshold is not above it.
  EXPECT_EQ(PtaColor(0.5f, 0.5), kDrivableColor);
  EXPECT_EQ(PtaColor(std::nextafter(0.5f, 1.0f), 0.5), kObstacleColor);
  EXPECT_EQ(PtaColor(kNaN, 0.5), kUnknownColor);
}

TEST(MapImageTest, ColorizeGivesOnePixelPerCell) {
  const Raster raster = ThreeRegions();
  const cv::Mat rough = ColorizeRoughness(raster);
  ASSERT_EQ(rough.rows, 20);
  ASSERT_EQ(rough.cols, 30);
  EXPECT_TRUE(IsGreen(rough.at<cv::Vec3b>(5, 3)));
  EXPECT_TRUE(IsRed(rough.at<cv::Vec3b>(5, 13)));
  EXPECT_TRUE(IsMidGrey(rough.at<cv::Vec3b>(5, 23)));
  EXPECT_TRUE(IsYellow(rough.at<cv::Vec3b>(0, 3)));
  const cv::Mat pta = ColorizePta(raster, 0.7);
  EXPECT_TRUE(IsGreen(pta.at<cv::Vec3b>(5, 3)));
  EXPECT_TRUE(IsRed(pta.at<cv::Vec3b>(5, 13)));
  EXPECT_TRUE(IsMidGrey(pta.at<cv::Vec3b>(5, 23)));
  EXPECT_TRUE(IsGreen(pta.at<cv::Vec3b>(0, 13)));  // 0.5 <= 0.7
  // Out of range roughness is clamped.
  EXPECT_EQ(RoughnessColor(-3.0f), RoughnessColor(0.0f));
  EXPECT_EQ(RoughnessColor(7.0f), RoughnessColor(1.0f));
}

TEST(MapImageTest, ContinuousLayerUsesTheRampEnds) {
  Raster raster = Raster::Unknown({0, 0, 11, 1}, 2.0);
  for (int c = 0; c < 11; ++c) raster.values(0, c) = 100.0f + static_cast<float>(c);
  PanelLayout layout;
  PanelStyle height = Style("Height", PanelKind::kContinuous);
  height.units = "m";
  const cv::Mat panel = RenderLayerPanel(raster, height, &layout);
  const cv::Vec3b low = AtCell(panel, layout, 0, 0);
  const cv::Vec3b high = AtCell(panel, layout, 0, 10);
  // Viridis: dark violet at the minimum, yellow at the maximum.
  EXPECT_TRUE(low[2] < 100 && low[1] < 60 && low[0] > low[1]) << Describe(low);
  EXPECT_TRUE(IsYellow(high)) << Describe(high);
  EXPECT_EQ(low, RampColor(0.0f));
  EXPECT_EQ(high, RampColor(1.0f));
  // Brightness grows along the ramp.
  const cv::Vec3b middle = AtCell(panel, layout, 0, 5);
  EXPECT_LT(low[0] + low[1] + low[2], middle[0] + middle[1] + middle[2]);
  EXPECT_LT(middle[0] + middle[1] + middle[2], high[0] + high[1] + high[2]);

  // A fixed range clamps the values outside it.
  height.min_value = 102.0;
  height.max_value = 104.0;
  const cv::Mat fixed = RenderLayerPanel(raster, height, &layout);
  EXPECT_EQ(AtCell(fixed, layout, 0, 0), RampColor(0.0f));
  EXPECT_EQ(AtCell(fixed, layout, 0, 1), RampColor(0.0f));
  EXPECT_EQ(AtCell(fixed, layout, 0, 3), RampColor(0.5f));
  EXPECT_EQ(AtCell(fixed, layout, 0, 9), RampColor(1.0f));
}

TEST(MapImageTest, ScaleBarHasARoundLengthAndIsDrawn) {
  for (double cell_size : {0.05, 0.25, 1.0, 3.0}) {
    const Raster raster = ThreeRegions();
    Raster scaled = raster;
    scaled.cell_size = cell_size;
    PanelLayout layout;
    const cv::Mat panel = RenderLayerPanel(scaled, Style("scale"), &layout);
    const double metres = layout.scale_bar_metres;
    ASSERT_GT(metres, 0.0);
    const double mantissa = metres / std::pow(10.0, std::floor(std::log10(metres) + 1e-9));
    EXPECT_TRUE(std::abs(mantissa - 1.0) < 1e-6 || std::abs(mantissa - 2.0) < 1e-6 ||
                std::abs(mantissa - 5.0) < 1e-6)
        << metres;
    const double px_per_metre = layout.cell_pixels / cell_size;
    EXPECT_NEAR(layout.scale_bar.width, metres * px_per_metre, 1.0) << cell_size;
    EXPECT_GE(layout.scale_bar.width, 40);
    EXPECT_LE(layout.scale_bar.width, layout.map.width);
    // Below the map, and drawn: its middle row dark end to end, white just before it.
    EXPECT_GT(layout.scale_bar.y, layout.map.br().y);
    const int y = layout.scale_bar.y + layout.scale_bar.height / 2;
    int dark = 0;
    for (int x = layout.scale_bar.x; x < layout.scale_bar.br().x; ++x) {
      dark += IsDark(panel.at<cv::Vec3b>(y, x)) ? 1 : 0;
    }
    EXPECT_EQ(dark, layout.scale_bar.width);
    EXPECT_TRUE(IsWhite(panel.at<cv::Vec3b>(y, layout.scale_bar.x - 2)));
    EXPECT_TRUE(IsWhite(panel.at<cv::Vec3b>(y, layout.scale_bar.br().x + 3)));
    // Its label is written to its right.
    const cv::Rect label(layout.scale_bar.br().x + 4, layout.scale_bar.y - 12, 80, 30);
    EXPECT_GT(CountPixels(panel, label, IsDark), 10);
  }
}

TEST(MapImageTest, MapLongSideIsAtMostNineHundredPixels) {
  for (int cells : {7, 30, 100, 299, 450}) {
    const Raster raster = Raster::Unknown({0, 0, cells, cells / 2 + 1}, 1.0);
    PanelLayout layout;
    RenderLayerPanel(raster, Style("size"), &layout);
    EXPECT_LE(layout.map.width, 900) << cells;
    EXPECT_GE(layout.map.width, 450) << cells;
    EXPECT_EQ(layout.cells_per_pixel, 1);
    EXPECT_EQ(layout.map.width % cells, 0);
  }
}

TEST(MapImageTest, HugeMapsAreReducedKeepingRoughCells) {
  Raster raster = Raster::Unknown({0, 0, 2000, 100}, 0.1);
  raster.values.setZero();
  raster.values(40, 1000) = 1.0f;  // one rough cell in a smooth field
  raster.values.block(90, 0, 10, 30).setConstant(kNaN);
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(raster, Style("big"), &layout);
  ASSERT_EQ(layout.cells_per_pixel, 3);
  EXPECT_EQ(layout.cell_pixels, 1);
  EXPECT_EQ(layout.map.width, 667);
  EXPECT_EQ(layout.map.height, 34);
  EXPECT_TRUE(IsRed(panel.at<cv::Vec3b>(layout.map.y + 40 / 3, layout.map.x + 1000 / 3)));
  EXPECT_TRUE(IsGreen(panel.at<cv::Vec3b>(layout.map.y + 40 / 3, layout.map.x + 1003 / 3)));
  EXPECT_TRUE(IsMidGrey(panel.at<cv::Vec3b>(layout.map.y + 31, layout.map.x + 5)));
  // Partly known blocks show the known cells.
  EXPECT_TRUE(IsGreen(panel.at<cv::Vec3b>(layout.map.y + 29, layout.map.x + 5)));
}

TEST(MapImageTest, PanelHasTitleAndRoughnessLegend) {
  PanelLayout layout;
  const cv::Mat panel = RenderLayerPanel(ThreeRegions(), Style("Roughness"), &layout);
  EXPECT_GT(CountPixels(panel, cv::Rect(0, 0, panel.cols, layout.map.y - 30), IsDark), 50);
  const cv::Rect legend(layout.map.br().x + 2, layout.map.y, panel.cols - layout.map.br().x - 2,
                        panel.rows - layout.map.y);
  EXPECT_GT(CountPixels(panel, legend, IsRed), 100);
  EXPECT_GT(CountPixels(panel, legend, IsYellow), 50);
  EXPECT_GT(CountPixels(panel, legend, IsGreen), 100);
  EXPECT_GT(CountPixels(panel, legend, IsMidGrey), 100);
}

TEST(MapImageTest, SideBySideWidthIsPanelsPlusMargins) {
  const cv::Mat a(300, 200, CV_8UC3, cv::Scalar(0, 0, 255));
  const cv::Mat b(250, 340, CV_8UC3, cv::Scalar(0, 255, 0));
  const cv::Mat c(120, 90, CV_8UC1, cv::Scalar(40));
  const cv::Mat image = SideBySide({a, b, c}, "dem.png, cell 0.25 m, 120 x 80 cells");
  EXPECT_EQ(image.cols, 200 + 340 + 90 + 4 * kPanelMargin);
  EXPECT_GT(image.rows, 300 + 2 * kPanelMargin);
  EXPECT_EQ(image.type(), CV_8UC3);
  // The panels sit top-aligned with a margin between them.
  EXPECT_EQ(image.at<cv::Vec3b>(kPanelMargin + 10, kPanelMargin + 10), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(image.at<cv::Vec3b>(kPanelMargin + 10, 2 * kPanelMargin + 200 + 10),
            cv::Vec3b(0, 255, 0));
  EXPECT_EQ(image.at<cv::Vec3b>(kPanelMargin + 10, 3 * kPanelMargin + 540 + 10),
            cv::Vec3b(40, 40, 40));
  EXPECT_TRUE(IsWhite(image.at<cv::Vec3b>(kPanelMargin + 10, kPanelMargin + 200 + 5)));
  // The caption is written below the panels.
  EXPECT_GT(CountPixels(
                image, cv::Rect(0, kPanelMargin + 300, image.cols, image.rows - kPanelMargin - 300),
                IsDark),
            50);

  // A long caption wraps: same width, more height.
  std::string long_caption;
  for (int i = 0; i < 40; ++i) long_caption += "word" + std::to_string(i) + " ";
  const cv::Mat wrapped = SideBySide({a, b, c}, long_caption);
  EXPECT_EQ(wrapped.cols, image.cols);
  EXPECT_GT(wrapped.rows, image.rows);
  EXPECT_EQ(SideBySide({a}, "").cols, 200 + 2 * kPanelMargin);
  EXPECT_THROW(SideBySide({}, "x"), std::invalid_argument);
  EXPECT_THROW(SideBySide({cv::Mat()}, "x"), std::invalid_argument);
}

TEST(MapImageTest, WritePngRoundTripsAndFailsCleanly) {
  const fs::path dir =
      fs::temp_directory_path() / ("rover_map_image_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const cv::Mat panel = RenderLayerPanel(ThreeRegions(), Style("Roughness (Loh et al.)"));
  const fs::path path = dir / "panel.png";
  WritePng(path, panel);
  const cv::Mat back = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.size(), panel.size());
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(back, panel, cv::NORM_INF), 0.0);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  EXPECT_THROW(WritePng(dir / "missing" / "x.png", panel), std::runtime_error);
  EXPECT_THROW(WritePng(dir / "empty.png", cv::Mat()), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir / "empty.png"));
  fs::remove_all(dir);
}

TEST(MapImageTest, BadRastersAreRejected) {
  EXPECT_THROW(RenderLayerPanel(Raster::Unknown({0, 0, 0, 5}, 1.0), {}), std::invalid_argument);
  EXPECT_THROW(RenderLayerPanel(Raster::Unknown({0, 0, 3, 3}, 0.0), {}), std::invalid_argument);
  Raster mismatched = Raster::Unknown({0, 0, 3, 3}, 1.0);
  mismatched.values.resize(2, 3);
  EXPECT_THROW(RenderLayerPanel(mismatched, {}), std::invalid_argument);
}

}  // namespace
}  // namespace rover::bench
