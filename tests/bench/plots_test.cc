#include "rover/bench/report/plots.h"
#include "rover/core/terrain_method.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace rover::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const cv::Scalar kBlue(200, 40, 0);
const cv::Vec3b kBlueVec(200, 40, 0);

bool Near(const cv::Vec3b& a, const cv::Vec3b& b, int tolerance) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(a[k] - b[k]) > tolerance) return false;
  }
  return true;
}
bool IsWhite(const cv::Vec3b& c) { return c[0] > 245 && c[1] > 245 && c[2] > 245; }
// The dashed diagonal's grey, darker than the grid.
bool IsDiagonalGrey(const cv::Vec3b& c) {
  return std::abs(c[0] - c[1]) < 12 && std::abs(c[1] - c[2]) < 12 && c[0] < 215 && c[0] > 90;
}
std::string Describe(const cv::Vec3b& bgr) {
  return "BGR(" + std::to_string(bgr[0]) + "," + std::to_string(bgr[1]) + "," +
         std::to_string(bgr[2]) + ")";
}

// Whether some pixel within `r` px of (x, y) satisfies `f`.
template <typename F>
bool AnyAround(const cv::Mat& image, double x, double y, int r, F f) {
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  for (int yy = cy - r; yy <= cy + r; ++yy) {
    for (int xx = cx - r; xx <= cx + r; ++xx) {
      if (xx >= 0 && yy >= 0 && xx < image.cols && yy < image.rows &&
          f(image.at<cv::Vec3b>(yy, xx))) {
        return true;
      }
    }
  }
  return false;
}

TEST(PlotsTest, RocCurvePointsLandAtTheirPixels) {
  const PlotSeries curve{"roughness (AUC 0.82)", {0.0, 0.2, 0.5, 1.0}, {0.0, 0.7, 0.9, 1.0}, kBlue};
  PlotLayout layout;
  const cv::Mat image = RenderRocPlot({curve}, "ROC against the ground truth", &layout);
  ASSERT_EQ(image.type(), CV_8UC3);
  const cv::Rect a = layout.axes;
  ASSERT_GT(a.width, 200);
  EXPECT_EQ(a.width, a.height);  // square
  ASSERT_TRUE((a & cv::Rect(0, 0, image.cols, image.rows)) == a);
  EXPECT_EQ(layout.x_min, 0.0);
  EXPECT_EQ(layout.x_max, 1.0);
  EXPECT_EQ(layout.y_min, 0.0);
  EXPECT_EQ(layout.y_max, 1.0);
  // (fpr, tpr) at x = left + fpr * (w - 1), y = bottom - tpr * (h - 1).
  for (size_t k = 0; k < curve.x.size(); ++k) {
    const double x = a.x + curve.x[k] * (a.width - 1);
    const double y = a.y + a.height - 1 - curve.y[k] * (a.height - 1);
    const cv::Point2d p = PlotToPixel(layout, curve.x[k], curve.y[k]);
    EXPECT_NEAR(p.x, x, 1e-9);
    EXPECT_NEAR(p.y, y, 1e-9);
    const cv::Vec3b v =
        image.at<cv::Vec3b>(static_cast<int>(std::lround(y)), static_cast<int>(std::lround(x)));
    EXPECT_TRUE(Near(v, kBlueVec, 40)) << k << " " << Describe(v);
  }
  // Between the vertices the curve is straight: the middle of (0.2, 0.7)-(0.5, 0.9).
  const cv::Point2d m = PlotToPixel(layout, 0.35, 0.8);
  EXPECT_TRUE(
      AnyAround(image, m.x, m.y, 0, [](const cv::Vec3b& c) { return Near(c, kBlueVec, 40); }));
  // Away from the curve (above it), the plot is white or grid.
  const cv::Point2d above = PlotToPixel(layout, 0.1, 0.9);
  EXPECT_FALSE(AnyAround(image, above.x, above.y, 3,
                         [](const cv::Vec3b& c) { return Near(c, kBlueVec, 60); }));
}

TEST(PlotsTest, RocDiagonalIsDashedAlongFprEqualsTpr) {
  PlotLayout layout;
  const cv::Mat image =
      RenderRocPlot({{"pta (AUC 0.70)", {0.0, 0.1, 1.0}, {0.0, 0.6, 1.0}, kBlue}}, "ROC", &layout);
  int on = 0, off = 0;
  constexpr int kSteps = 200;
  for (int k = 0; k <= kSteps; ++k) {
    const double t = 0.3 + 0.6 * k / kSteps;  // clear of the curve near the origin
    const cv::Point2d p = PlotToPixel(layout, t, t);
    const cv::Vec3b v =
        image.at<cv::Vec3b>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x)));
    if (IsDiagonalGrey(v)) {
      ++on;
    } else if (IsWhite(v) || v[0] > 220) {
      ++off;
    }
  }
  // Dashes of 9 px and gaps of 6 px: about 60 % on.
  EXPECT_GT(on, kSteps * 4 / 10) << on << " on, " << off << " off";
  EXPECT_GT(off, kSteps * 2 / 10) << on << " on, " << off << " off";
  // Not beside it: 0.05 above and below the diagonal is white (or the light grid).
  for (double t : {0.35, 0.45, 0.55, 0.65, 0.75}) {
    for (double d : {-0.05, 0.05}) {
      const cv::Point2d p = PlotToPixel(layout, t, t + d);
      EXPECT_FALSE(AnyAround(image, p.x, p.y, 1, IsDiagonalGrey)) << t << " " << d;
    }
  }
  // The legend sits inside the axes, in their lower right, inside the picture.
  EXPECT_TRUE((layout.legend & layout.axes) == layout.legend);
  EXPECT_GT(layout.legend.x, layout.axes.x + layout.axes.width / 3);
  EXPECT_GT(layout.legend.y, layout.axes.y + layout.axes.height / 2);
  // It shows the curve's colour.
  int blue = 0;
  for (int y = layout.legend.y; y < layout.legend.br().y; ++y) {
    for (int x = layout.legend.x; x < layout.legend.br().x; ++x) {
      blue += Near(image.at<cv::Vec3b>(y, x), kBlueVec, 30) ? 1 : 0;
    }
  }
  EXPECT_GT(blue, 20);
}

TEST(PlotsTest, EmptyOrBadInputThrows) {
  EXPECT_THROW(RenderRocPlot({}, "ROC"), std::invalid_argument);
  EXPECT_THROW(RenderRocPlot({{"empty", {}, {}, kBlue}}, "ROC"), std::invalid_argument);
  EXPECT_THROW(RenderRocPlot({{"sizes", {0.0, 1.0}, {0.0}, kBlue}}, "ROC"), std::invalid_argument);
  EXPECT_THROW(RenderRocPlot({{"range", {0.0, 1.5}, {0.0, 1.0}, kBlue}}, "ROC"),
               std::invalid_argument);
  EXPECT_THROW(RenderLinePlot({}, "speed", "distance [m]", "speed [m/s]"), std::invalid_argument);
  EXPECT_THROW(RenderLinePlot({{"nan", {kNaN, 1.0}, {1.0, kNaN}, kBlue}}, "speed", "x", "y"),
               std::invalid_argument);
  EXPECT_THROW(RenderLinePlot({{"sizes", {1.0}, {}, kBlue}}, "speed", "x", "y"),
               std::invalid_argument);
  PlotRange empty;
  empty.x_min = 5.0;
  empty.x_max = 5.0;
  EXPECT_THROW(RenderLinePlot({{"a", {1.0, 2.0}, {1.0, 2.0}, kBlue}}, "t", "x", "y", empty),
               std::invalid_argument);
}

TEST(PlotsTest, LinePlotRangesAndPoints) {
  // Speed along a run of 37 m: auto-ranged axes hold the data on round values.
  std::vector<double> x, actual, commanded;
  for (int k = 0; k <= 74; ++k) {
    x.push_back(0.5 * k);
    commanded.push_back(k < 40 ? 2.6 : 1.2);
    actual.push_back(std::min(0.1 * k, 0.8 * commanded.back()));
  }
  const PlotSeries a{"roughness actual", x, actual, kBlue};
  PlotSeries c{"roughness commanded", x, commanded, cv::Scalar(0, 140, 255)};
  c.dashed = true;
  PlotLayout layout;
  const cv::Mat image =
      RenderLinePlot({a, c}, "Speed along the run", "distance [m]", "speed [m/s]", {}, &layout);
  EXPECT_LE(layout.x_min, 0.0);
  EXPECT_GE(layout.x_max, 37.0);
  EXPECT_LT(layout.x_max, 37.0 * 1.3);
  EXPECT_LE(layout.y_min, 0.0);
  EXPECT_GE(layout.y_max, 2.6);
  EXPECT_LT(layout.y_max, 2.6 * 1.3);
  // A point of the actual speed (on its ramp, away from the commanded line) is drawn there.
  const cv::Point2d p = PlotToPixel(layout, 5.0, 1.0);
  EXPECT_TRUE(
      AnyAround(image, p.x, p.y, 0, [](const cv::Vec3b& v) { return Near(v, kBlueVec, 40); }))
      << Describe(image.at<cv::Vec3b>(static_cast<int>(std::lround(p.y)),
                                      static_cast<int>(std::lround(p.x))));
  // The dashed commanded line at 1.2 m/s from 20 m on: both dash and gap along it.
  int dash = 0, gap = 0;
  for (double d = 21.0; d < 36.0; d += 0.1) {
    const cv::Point2d q = PlotToPixel(layout, d, 1.2);
    const cv::Vec3b v =
        image.at<cv::Vec3b>(static_cast<int>(std::lround(q.y)), static_cast<int>(std::lround(q.x)));
    if (Near(v, cv::Vec3b(0, 140, 255), 40)) {
      ++dash;
    } else if (v[0] > 200) {
      ++gap;
    }
  }
  // 150 samples, 1.6 px apart: 9 px dashes and 6 px gaps (narrowed by anti-aliasing).
  EXPECT_GT(dash, 50) << dash << " on, " << gap << " off";
  EXPECT_GT(gap, 10) << dash << " on, " << gap << " off";
  // The legend is right of the axes and inside the picture.
  EXPECT_GT(layout.legend.x, layout.axes.br().x);
  EXPECT_TRUE((layout.legend & cv::Rect(0, 0, image.cols, image.rows)) == layout.legend);

  // A given range is kept; points outside it are clipped, without drawing outside the axes.
  PlotRange range;
  range.x_min = 0.0;
  range.x_max = 20.0;
  range.y_min = 0.0;
  range.y_max = 2.0;
  PlotLayout fixed;
  const cv::Mat clipped =
      RenderLinePlot({a, c}, "Speed", "distance [m]", "speed [m/s]", range, &fixed);
  EXPECT_EQ(fixed.x_min, 0.0);
  EXPECT_EQ(fixed.x_max, 20.0);
  EXPECT_EQ(fixed.y_max, 2.0);
  // Right of the axes (beyond the frame and the lines' few pixels), only the legend is coloured.
  for (int y = 0; y < clipped.rows; ++y) {
    for (int xx = fixed.axes.br().x + 5; xx < clipped.cols; ++xx) {
      if (fixed.legend.contains({xx, y})) continue;
      const cv::Vec3b v = clipped.at<cv::Vec3b>(y, xx);
      ASSERT_FALSE(Near(v, kBlueVec, 40) || Near(v, cv::Vec3b(0, 140, 255), 40)) << xx << "," << y;
    }
  }
  // A huge value does not break the plot.
  EXPECT_NO_THROW(
      RenderLinePlot({{"huge", {0.0, 1.0, 2.0}, {0.0, 1e300, 1.0}, kBlue}}, "h", "x", "y", range));
}

TEST(PlotsTest, MethodsHaveFixedDistinctColours) {
  // Every registered method (and a name that is none) its own colour, the same every time.
  std::set<std::vector<double>> colours;
  std::vector<std::string> names = {"not_a_method"};
  for (const MethodInfo* m : RegisteredMethods()) names.push_back(m->name);
  ASSERT_GE(names.size(), 7u);
  for (const std::string& m : names) {
    const cv::Scalar c = MethodColor(m);
    EXPECT_EQ(c, MethodColor(m));
    colours.insert({c[0], c[1], c[2]});
  }
  EXPECT_EQ(colours.size(), names.size());
  EXPECT_EQ(MethodColor("roughness"), cv::Scalar(180, 119, 31));  // blue, as ever
}

}  // namespace
}  // namespace rover::bench
