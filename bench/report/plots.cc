#include "rover/bench/report/plots.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/bench/report/draw_internal.h"
#include "rover/core/terrain_method.h"

namespace rover::bench {
namespace {

using draw::kFrame;
using draw::kLabelScale;
using draw::kLegendScale;
using draw::kPad;
using draw::kText;
using draw::kTickLength;
using draw::kTitleScale;
using draw::kTitleThickness;
using draw::kWhite;
using draw::Measure;
using draw::Text;
using draw::TextBox;

const cv::Scalar kGrid(232, 232, 232);
const cv::Scalar kDiagonal(140, 140, 140);
constexpr double kDash = 9.0;  // px on, then
constexpr double kGap = 6.0;   // px off
constexpr int kLegendRow = 22;
constexpr int kLegendSample = 30;  // px of line in a legend entry
constexpr int kLegendInset = 10;   // px, the legend's padding

// What to draw: the axes' ranges and sizes, the texts, and where the legend goes.
struct Frame {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  int axes_width = 0, axes_height = 0;
  bool legend_inside = false;  // lower right inside the axes, else right of them
  bool diagonal = false;       // the ROC's chance line
};

void CheckSeries(const std::vector<PlotSeries>& series, const char* caller) {
  if (series.empty()) throw std::invalid_argument(std::string(caller) + ": no series");
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument(std::string(caller) + ": series \"" + s.label + "\" has " +
                                  std::to_string(s.x.size()) + " x and " +
                                  std::to_string(s.y.size()) + " y values");
    }
  }
}

// A polyline through the points, dashed or solid, broken at non-finite points. The dashes
// run on across the vertices.
void Polyline(cv::Mat* image, const std::vector<cv::Point2d>& points, const cv::Scalar& color,
              int thickness, bool dashed) {
  double phase = 0.0;  // px into the current dash + gap period
  for (size_t k = 1; k < points.size(); ++k) {
    const cv::Point2d a = points[k - 1], b = points[k];
    if (!std::isfinite(a.x + a.y + b.x + b.y)) {
      phase = 0.0;
      continue;
    }
    if (!dashed) {
      draw::SmoothLine(image, a, b, color, thickness);
      continue;
    }
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    if (length > 1e5) {  // far outside any picture: solid (clipped), no dash loop
      draw::SmoothLine(image, a, b, color, thickness);
      continue;
    }
    double s = 0.0;
    while (s < length) {
      const bool on = phase < kDash;
      const double step = std::min(length - s, on ? kDash - phase : kDash + kGap - phase);
      if (on) {
        draw::SmoothLine(image, a + (b - a) * (s / length), a + (b - a) * ((s + step) / length),
                         color, thickness);
      }
      s += step;
      phase += step;
      if (phase >= kDash + kGap - 1e-9) phase = 0.0;
    }
  }
}

// Text turned 90 degrees counter-clockwise (reading upwards), its box's top-left at `at`,
// drawn dark on the (white) image.
void VerticalText(cv::Mat* image, const std::string& text, cv::Point at, double scale) {
  const TextBox box = Measure(text, scale);
  cv::Mat strip(box.height + box.baseline + 4, box.width + 4, CV_8UC3, kWhite);
  Text(&strip, text, {2, 2 + box.height}, scale);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect where = cv::Rect(at, turned.size()) & cv::Rect(0, 0, image->cols, image->rows);
  cv::Mat target = (*image)(where);
  cv::min(target, turned(cv::Rect(where.tl() - at, where.size())), target);
}

cv::Mat Render(const std::vector<PlotSeries>& series, const Frame& f, PlotLayout* layout) {
  const int w = f.axes_width, h = f.axes_height;
  const double px_x = (w - 1) / (f.x_max - f.x_min);
  const double px_y = (h - 1) / (f.y_max - f.y_min);
  const draw::Ticks x_ticks = draw::MakeTicks(f.x_min, f.x_max, px_x, 60, /*horizontal=*/true);
  const draw::Ticks y_ticks = draw::MakeTicks(f.y_min, f.y_max, px_y, 40, /*horizontal=*/false);

  // Vertical: title, axes, x tick labels, x label.
  const TextBox title_box = Measure(f.title, kTitleScale, kTitleThickness);
  const TextBox label_box = Measure("0123456789", kLabelScale);
  const TextBox axis_box = Measure(f.x_label + f.y_label + "[]", kLegendScale);
  const int title_y = kPad + title_box.height;
  const int axes_y = title_y + title_box.baseline + 22;
  const int x_tick_y = axes_y + h + 1 + kTickLength + 6 + label_box.height;
  const int x_label_y = x_tick_y + 14 + axis_box.height;
  const int height = x_label_y + axis_box.baseline + kPad;

  // Horizontal: y label (turned), y tick labels, axes, legend.
  const int y_label_x = kPad;
  const int axes_x = y_label_x + axis_box.height + axis_box.baseline + 4 + 12 +
                     y_ticks.max_label_width + 6 + kTickLength + 1;
  int legend_width = 0;
  for (const PlotSeries& s : series) {
    legend_width = std::max(legend_width, Measure(s.label, kLegendScale).width);
  }
  legend_width += kLegendSample + 8 + 2 * kLegendInset;
  const int legend_height = static_cast<int>(series.size()) * kLegendRow + 2 * kLegendInset - 4;
  PlotLayout out;
  out.axes = cv::Rect(axes_x, axes_y, w, h);
  out.x_min = f.x_min, out.x_max = f.x_max, out.y_min = f.y_min, out.y_max = f.y_max;
  out.legend = f.legend_inside
                   ? cv::Rect(axes_x + w - legend_width - 10, axes_y + h - legend_height - 10,
                              legend_width, legend_height)
                   : cv::Rect(axes_x + w + 1 + 20, axes_y, legend_width, legend_height);
  int width = std::max(out.legend.br().x, axes_x + w + 1 + x_ticks.max_label_width / 2) + kPad;
  width = std::max(width, title_box.width + 2 * kPad);
  width = std::max(width, axes_x + w / 2 + Measure(f.x_label, kLegendScale).width / 2 + kPad);
  const int full_height = std::max(height, out.legend.br().y + kPad);

  cv::Mat image(full_height, width, CV_8UC3, kWhite);
  // The title centred on the axes, or on the picture when it is wider than the axes.
  const int title_x =
      title_box.width <= w ? axes_x + (w - title_box.width) / 2 : (width - title_box.width) / 2;
  Text(&image, f.title, {title_x, title_y}, kTitleScale, kText, kTitleThickness);

  // Grid, frame, ticks and their labels.
  for (size_t k = 0; k < x_ticks.positions.size(); ++k) {
    const int x = axes_x + static_cast<int>(std::lround((x_ticks.positions[k] - f.x_min) * px_x));
    cv::line(image, {x, axes_y}, {x, axes_y + h - 1}, kGrid);
    cv::line(image, {x, axes_y + h + 1}, {x, axes_y + h + kTickLength}, kText);
    const TextBox box = Measure(x_ticks.labels[k], kLabelScale);
    Text(&image, x_ticks.labels[k], {x - box.width / 2, x_tick_y}, kLabelScale);
  }
  for (size_t k = 0; k < y_ticks.positions.size(); ++k) {
    const int y =
        axes_y + h - 1 - static_cast<int>(std::lround((y_ticks.positions[k] - f.y_min) * px_y));
    cv::line(image, {axes_x, y}, {axes_x + w - 1, y}, kGrid);
    cv::line(image, {axes_x - 1 - kTickLength, y}, {axes_x - 2, y}, kText);
    const TextBox box = Measure(y_ticks.labels[k], kLabelScale);
    Text(&image, y_ticks.labels[k], {axes_x - 1 - kTickLength - 6 - box.width, y + box.height / 2},
         kLabelScale);
  }
  cv::rectangle(image, cv::Rect(axes_x - 1, axes_y - 1, w + 2, h + 2), kFrame, 1);
  const TextBox x_label_box = Measure(f.x_label, kLegendScale);
  Text(&image, f.x_label, {axes_x + (w - x_label_box.width) / 2, x_label_y}, kLegendScale);
  const TextBox y_label_box = Measure(f.y_label, kLegendScale);
  VerticalText(&image, f.y_label, {y_label_x, axes_y + (h - y_label_box.width) / 2 - 2},
               kLegendScale);

  // The curves, on the axes grown by a few pixels so that lines along the frame show whole.
  const cv::Rect area =
      cv::Rect(axes_x - 3, axes_y - 3, w + 6, h + 6) & cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat plot = image(area);
  auto local = [&](double x, double y) {
    const cv::Point2d p = PlotToPixel(out, x, y);
    return cv::Point2d(p.x - area.x, p.y - area.y);
  };
  if (f.diagonal) {
    Polyline(&plot, {local(0, 0), local(1, 1)}, kDiagonal, 1, /*dashed=*/true);
  }
  for (const PlotSeries& s : series) {
    std::vector<cv::Point2d> points(s.x.size());
    for (size_t k = 0; k < s.x.size(); ++k) points[k] = local(s.x[k], s.y[k]);
    if (points.size() == 1) points.push_back(points[0]);  // a lone point: a dot
    Polyline(&plot, points, s.color, std::max(1, s.thickness), s.dashed);
  }

  // The legend: a framed white box, one line sample and label per series.
  cv::rectangle(image, out.legend, kWhite, cv::FILLED);
  cv::rectangle(image, out.legend, kFrame, 1);
  for (size_t k = 0; k < series.size(); ++k) {
    const int y = out.legend.y + kLegendInset + static_cast<int>(k) * kLegendRow + 7;
    const int x = out.legend.x + kLegendInset;
    Polyline(&image, {cv::Point2d(x, y), cv::Point2d(x + kLegendSample, y)}, series[k].color,
             std::max(1, series[k].thickness), series[k].dashed);
    const TextBox box = Measure(series[k].label, kLegendScale);
    Text(&image, series[k].label, {x + kLegendSample + 8, y + box.height / 2}, kLegendScale);
  }
  if (layout != nullptr) *layout = out;
  return image;
}

// A data range widened to multiples of a nice step (about 6 of them); a flat range becomes
// one unit (or 1 % of the value) around it.
void NiceRange(double* lo, double* hi) {
  if (!(*hi > *lo)) {
    const double pad = *lo == 0.0 ? 0.5 : 0.01 * std::abs(*lo);
    *lo -= pad;
    *hi += pad;
  }
  const double step = draw::NiceCeil((*hi - *lo) / 6.0);
  *lo = std::floor(*lo / step + 1e-9) * step;
  *hi = std::ceil(*hi / step - 1e-9) * step;
}

}  // namespace

cv::Point2d PlotToPixel(const PlotLayout& layout, double x, double y) {
  const cv::Rect& a = layout.axes;
  return {a.x + (x - layout.x_min) / (layout.x_max - layout.x_min) * (a.width - 1),
          a.y + a.height - 1 - (y - layout.y_min) / (layout.y_max - layout.y_min) * (a.height - 1)};
}

cv::Mat RenderRocPlot(const std::vector<PlotSeries>& curves, const std::string& title,
                      PlotLayout* layout) {
  CheckSeries(curves, "RenderRocPlot");
  for (const PlotSeries& s : curves) {
    if (s.x.empty()) {
      throw std::invalid_argument("RenderRocPlot: curve \"" + s.label + "\" has no points");
    }
    for (size_t k = 0; k < s.x.size(); ++k) {
      for (double v : {s.x[k], s.y[k]}) {
        if (std::isfinite(v) && (v < -1e-9 || v > 1.0 + 1e-9)) {
          throw std::invalid_argument("RenderRocPlot: curve \"" + s.label + "\" point " +
                                      std::to_string(k) + " has a rate " + std::to_string(v) +
                                      " outside [0, 1]");
        }
      }
    }
  }
  Frame f;
  f.title = title;
  f.x_label = "false-positive rate";
  f.y_label = "true-positive rate";
  f.axes_width = f.axes_height = 440;
  f.legend_inside = true;
  f.diagonal = true;
  return Render(curves, f, layout);
}

cv::Mat RenderLinePlot(const std::vector<PlotSeries>& series, const std::string& title,
                       const std::string& x_label, const std::string& y_label,
                       const PlotRange& range, PlotLayout* layout) {
  CheckSeries(series, "RenderLinePlot");
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const PlotSeries& s : series) {
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) continue;
      x_lo = std::min(x_lo, s.x[k]), x_hi = std::max(x_hi, s.x[k]);
      y_lo = std::min(y_lo, s.y[k]), y_hi = std::max(y_hi, s.y[k]);
    }
  }
  if (!std::isfinite(x_lo)) {
    throw std::invalid_argument("RenderLinePlot: no finite point in any series");
  }
  NiceRange(&x_lo, &x_hi);
  NiceRange(&y_lo, &y_hi);
  Frame f;
  f.title = title;
  f.x_label = x_label;
  f.y_label = y_label;
  f.x_min = std::isnan(range.x_min) ? x_lo : range.x_min;
  f.x_max = std::isnan(range.x_max) ? x_hi : range.x_max;
  f.y_min = std::isnan(range.y_min) ? y_lo : range.y_min;
  f.y_max = std::isnan(range.y_max) ? y_hi : range.y_max;
  if (!(f.x_max > f.x_min) || !(f.y_max > f.y_min) || !std::isfinite(f.x_max - f.x_min) ||
      !std::isfinite(f.y_max - f.y_min)) {
    throw std::invalid_argument("RenderLinePlot: empty range x [" + std::to_string(f.x_min) + ", " +
                                std::to_string(f.x_max) + "], y [" + std::to_string(f.y_min) +
                                ", " + std::to_string(f.y_max) + "]");
  }
  f.axes_width = 640;
  f.axes_height = 360;
  return Render(series, f, layout);
}

cv::Scalar MethodColor(const std::string& method) {
  // By the method's place in the registry, so that every method of a picture has its own
  // colour and keeps it from picture to picture (BGR; roughness blue, pta orange, blind grey,
  // oracle green, then red, purple, brown, pink, olive, cyan).
  static const cv::Scalar kPalette[] = {{180, 119, 31}, {14, 127, 255},  {127, 127, 127},
                                        {44, 160, 44},  {40, 39, 214},   {189, 103, 148},
                                        {75, 86, 140},  {194, 119, 227}, {34, 189, 188},
                                        {207, 190, 23}};
  constexpr size_t kColors = sizeof kPalette / sizeof kPalette[0];
  const std::vector<const MethodInfo*> methods = RegisteredMethods();
  for (size_t k = 0; k < methods.size(); ++k) {
    if (methods[k]->name == method) return kPalette[k % kColors];
  }
  return {140, 60, 120};  // not a registered method: dark purple
}

}  // namespace rover::bench
