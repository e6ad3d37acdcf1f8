// Internal to bench/report: the text, tick and legend helpers the pictures share (map panels,
// trajectory panels, plots), and the map panel with room for a second legend column. Not part
// of the report API; include only from bench/report/*.cc.
#ifndef ROVER_BENCH_REPORT_DRAW_INTERNAL_H_
#define ROVER_BENCH_REPORT_DRAW_INTERNAL_H_

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "rover/bench/report/map_image.h"
#include "rover/core/raster.h"

namespace rover::bench::draw {

inline constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
inline const cv::Scalar kText(30, 30, 30);
inline const cv::Scalar kSubtleText(90, 90, 90);
inline const cv::Scalar kWhite(255, 255, 255);
inline const cv::Scalar kFrame(60, 60, 60);

inline constexpr double kTitleScale = 0.75;
inline constexpr int kTitleThickness = 2;
inline constexpr double kLabelScale = 0.45;
inline constexpr double kLegendScale = 0.5;
inline constexpr int kPad = 16;
inline constexpr int kTickLength = 5;
inline constexpr int kBarWidth = 22;  // colour bar and swatch width
inline constexpr int kSwatchHeight = 16;

struct TextBox {
  int width = 0;
  int height = 0;    // above the baseline
  int baseline = 0;  // below it
};

TextBox Measure(const std::string& text, double scale, int thickness = 1);

// Draws `text` with its baseline's left end at `origin`.
void Text(cv::Mat* image, const std::string& text, cv::Point origin, double scale,
          const cv::Scalar& color = kText, int thickness = 1);

// Draws `text` horizontally centred on x, vertically centred on y.
void CenteredText(cv::Mat* image, const std::string& text, int x, int y, double scale,
                  const cv::Scalar& color = kText, int thickness = 1);

// 1, 2, 5 x 10^k: the largest such value <= v (v > 0).
double NiceFloor(double v);
// 1, 2, 5 x 10^k: the smallest such value >= v (v > 0).
double NiceCeil(double v);

// A coordinate on a grid of `step` (1, 2, 5 x 10^k) with just the decimals the step needs.
std::string FormatTick(double v, double step);
// Three significant digits ("%.3g").
std::string FormatValue(double v);

// Ticks along one axis: positions (in the axis' units) and their labels.
struct Ticks {
  double step = 1.0;
  std::vector<double> positions;
  std::vector<std::string> labels;
  int max_label_width = 0;
};

// Ticks on multiples of a nice step in [lo, hi], at least `min_spacing` px apart (and wider
// than their labels when `horizontal`), for an axis of `px_per_unit` pixels per unit.
Ticks MakeTicks(double lo, double hi, double px_per_unit, int min_spacing, bool horizontal);

// One legend entry: a colour swatch (kBarWidth x kSwatchHeight, top-left at `at`) and its label.
void Swatch(cv::Mat* image, cv::Point at, const cv::Vec3b& color, const std::string& label);

// A vertical colour bar of kBarWidth x `height` px with its top-left at (x, y), framed: the
// colour at t = 1 on top, t = 0 at the bottom; labels[k] is written beside the tick at
// t = 1 - k / (labels.size() - 1), top to bottom (at least 2 labels).
void ColorBar(cv::Mat* image, int x, int y, int height, cv::Vec3b (*color)(float),
              const std::vector<std::string>& labels);

// `caption` split at '\n' and wrapped at spaces (or inside words longer than a line) to lines
// no wider than `width` pixels at `scale`.
std::vector<std::string> WrapCaption(const std::string& caption, int width, double scale);

// Sub-pixel drawing: coordinates in OpenCV's convention (pixel centres at integers), passed to
// OpenCV in fixed point with kShift fractional bits.
inline constexpr int kShift = 4;
cv::Point Fixed(const cv::Point2d& p);

// Liang-Barsky: clips the segment ab to `box`; false (a, b unchanged) when none of it is inside
// or an end is not finite.
bool ClipSegment(const cv::Rect2d& box, cv::Point2d* a, cv::Point2d* b);

// An anti-aliased line from a to b, first clipped to the image grown by 40 px (so far-away or
// huge coordinates are safe; OpenCV clips the rest); nothing when an end is not finite.
void SmoothLine(cv::Mat* image, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                int thickness);

// RenderLayerPanel with room for a second legend column of extra_legend.width x
// extra_legend.height px right of the layer's legend (none when the width is 0: then the
// panel is RenderLayerPanel's, pixel for pixel). *extra_origin is the left end of the baseline
// of the extra column's first line, level with the layer legend's heading; the column reaches
// extra_legend.height px below it.
cv::Mat RenderLayerPanelWithLegendColumn(const Raster& raster, const PanelStyle& style,
                                         cv::Size extra_legend, PanelLayout* layout,
                                         cv::Point* extra_origin);

}  // namespace rover::bench::draw

#endif  // ROVER_BENCH_REPORT_DRAW_INTERNAL_H_
