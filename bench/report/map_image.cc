#include "rover/bench/report/map_image.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "rover/bench/common/atomic_file.h"
#include "rover/bench/report/draw_internal.h"
#include "rover/core/units.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

using draw::CenteredText;
using draw::FormatTick;
using draw::FormatValue;
using draw::kBarWidth;
using draw::kFrame;
using draw::kLabelScale;
using draw::kLegendScale;
using draw::kPad;
using draw::kSubtleText;
using draw::kSwatchHeight;
using draw::kText;
using draw::kTickLength;
using draw::kTitleScale;
using draw::kTitleThickness;
using draw::kWhite;
using draw::MakeTicks;
using draw::Measure;
using draw::NiceCeil;
using draw::NiceFloor;
using draw::Swatch;
using draw::Text;
using draw::TextBox;
using draw::Ticks;

constexpr int kLegendGap = 36;  // map frame to legend column

cv::Vec3b Lerp(const cv::Vec3b& a, const cv::Vec3b& b, float t) {
  cv::Vec3b out;
  for (int k = 0; k < 3; ++k) {
    out[k] = static_cast<uint8_t>(std::lround(a[k] + (static_cast<float>(b[k]) - a[k]) * t));
  }
  return out;
}

std::string FormatMetres(double v) {
  char text[64];
  std::snprintf(text, sizeof(text), "%g m", v);
  return text;
}

// The viridis ramp, from OpenCV's colour map, as a 256-entry table.
const std::array<cv::Vec3b, 256>& ViridisTable() {
  static const std::array<cv::Vec3b, 256> table = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat colors;
    cv::applyColorMap(ramp, colors, cv::COLORMAP_VIRIDIS);
    std::array<cv::Vec3b, 256> t;
    for (int i = 0; i < 256; ++i) t[i] = colors.at<cv::Vec3b>(0, i);
    return t;
  }();
  return table;
}

void CheckRaster(const Raster& raster, const char* caller) {
  if (raster.box.empty()) throw std::invalid_argument(std::string(caller) + ": empty raster");
  if (!(raster.cell_size > 0.0) || !std::isfinite(raster.cell_size)) {
    throw std::invalid_argument(std::string(caller) + ": cell size is not positive");
  }
  if (raster.values.rows() != raster.rows() || raster.values.cols() != raster.cols()) {
    throw std::invalid_argument(std::string(caller) + ": values do not match the box");
  }
}

// The layer reduced by k x k blocks (k = 1: the values themselves): the max of the known
// values (roughness, PTA) or their mean (continuous); NaN when none is known.
RasterValues Reduce(const RasterValues& values, int k, PanelKind kind) {
  if (k == 1) return values;
  const Eigen::Index rows = (values.rows() + k - 1) / k;
  const Eigen::Index cols = (values.cols() + k - 1) / k;
  RasterValues out(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      double sum = 0.0;
      float max = -std::numeric_limits<float>::infinity();
      int known = 0;
      for (Eigen::Index rr = r * k; rr < std::min(values.rows(), (r + 1) * k); ++rr) {
        for (Eigen::Index cc = c * k; cc < std::min(values.cols(), (c + 1) * k); ++cc) {
          const float v = values(rr, cc);
          if (std::isnan(v)) continue;
          ++known;
          sum += v;
          max = std::max(max, v);
        }
      }
      out(r, c) = known == 0                       ? std::numeric_limits<float>::quiet_NaN()
                  : (kind == PanelKind::kContinuous || kind == PanelKind::kRelief)
                      ? static_cast<float>(sum / known)
                      : max;
    }
  }
  return out;
}

// Lambertian shading in [0, 1] of a north-up height grid of `spacing` metres, lit from azimuth
// 315 degrees (north-west) at 45 degrees elevation; central differences, one-sided at edges.
RasterValues Hillshade(const RasterValues& z, double spacing) {
  const Eigen::Index rows = z.rows(), cols = z.cols();
  RasterValues shade(rows, cols);
  const double el = 45.0 * kRadiansPerDegree, az = 315.0 * kRadiansPerDegree;
  const double lx = std::cos(el) * std::sin(az), ly = std::cos(el) * std::cos(az);
  const double lz = std::sin(el);
  auto at = [&](Eigen::Index r, Eigen::Index c, float fallback) {
    if (r < 0 || c < 0 || r >= rows || c >= cols) return fallback;
    const float v = z(r, c);
    return std::isnan(v) ? fallback : v;
  };
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      const float h = z(r, c);
      // x grows with the column, y with decreasing row (north-up).
      const double dzdx = (at(r, c + 1, h) - at(r, c - 1, h)) / (2.0 * spacing);
      const double dzdy = (at(r - 1, c, h) - at(r + 1, c, h)) / (2.0 * spacing);
      const double norm = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
      const double lit = (-dzdx * lx - dzdy * ly + lz) / norm;
      shade(r, c) = static_cast<float>(std::clamp(lit, 0.0, 1.0));
    }
  }
  return shade;
}

// The value range of a continuous layer's ramp.
void RampRange(const RasterValues& values, const PanelStyle& style, double* lo, double* hi) {
  double data_lo = std::numeric_limits<double>::infinity();
  double data_hi = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    const float v = values.data()[i];
    if (!std::isfinite(v)) continue;
    data_lo = std::min(data_lo, static_cast<double>(v));
    data_hi = std::max(data_hi, static_cast<double>(v));
  }
  if (!std::isfinite(data_lo)) {  // nothing known
    data_lo = 0.0;
    data_hi = 1.0;
  }
  *lo = std::isnan(style.min_value) ? data_lo : style.min_value;
  *hi = std::isnan(style.max_value) ? data_hi : style.max_value;
  if (!(*hi > *lo)) {  // a flat layer: centre it on the ramp
    const double mid = *lo;
    *lo = mid - 0.5;
    *hi = mid + 0.5;
  }
}

// What the legend column holds and how big it is.
struct Legend {
  std::string heading;
  // Colour bar (roughness, continuous): the colour at t in [0, 1], tick labels at t = 1, 0.5,
  // 0 (top to bottom).
  bool has_bar = false;
  cv::Vec3b (*bar_color)(float) = nullptr;
  std::array<std::string, 3> bar_labels;
  // Swatches below the bar, or alone.
  std::vector<std::pair<cv::Vec3b, std::string>> swatches;
  int bar_height = 0;
  int width = 0;
  int height = 0;
};

constexpr int kNorthHeight = 58;  // "N" and the arrow

Legend MakeLegend(const PanelStyle& style, double lo, double hi, int map_height) {
  Legend legend;
  switch (style.kind) {
    case PanelKind::kRoughness:
      legend.heading = "roughness";
      legend.has_bar = true;
      legend.bar_color = RoughnessColor;
      legend.bar_labels = {"1  rough", "0.5", "0  smooth"};
      legend.swatches = {{kUnknownColor, "unknown"}};
      break;
    case PanelKind::kPta: {
      legend.heading = "PTA";
      char obstacle[64];
      std::snprintf(obstacle, sizeof(obstacle), "obstacle (score > %g)", style.pta_threshold);
      legend.swatches = {
          {kObstacleColor, obstacle}, {kDrivableColor, "drivable"}, {kUnknownColor, "unknown"}};
      break;
    }
    case PanelKind::kTruthClass:
      legend.heading = "ground truth";
      legend.swatches = {{TruthClassColor(2), "hazard"},
                         {TruthClassColor(1), "rough"},
                         {TruthClassColor(0), "smooth"},
                         {kUnknownColor, "unknown"}};
      break;
    case PanelKind::kRelief:
    case PanelKind::kContinuous:
      legend.heading = style.units.empty() ? "value" : "[" + style.units + "]";
      legend.has_bar = true;
      legend.bar_color = style.kind == PanelKind::kRelief ? ReliefColor : RampColor;
      legend.bar_labels = {FormatValue(hi), FormatValue(0.5 * (lo + hi)), FormatValue(lo)};
      legend.swatches = {{kUnknownColor, "unknown"}};
      break;
  }
  int width = Measure(legend.heading, kLegendScale).width;
  int height = kNorthHeight + 24 + 18;  // north mark, gap, heading
  if (legend.has_bar) {
    legend.bar_height = std::clamp(map_height * 6 / 10, 160, 320);
    for (const std::string& label : legend.bar_labels) {
      width = std::max(width, kBarWidth + kTickLength + 6 + Measure(label, kLegendScale).width);
    }
    height += legend.bar_height + 22;
  }
  for (const auto& [color, label] : legend.swatches) {
    width = std::max(width, kBarWidth + 10 + Measure(label, kLegendScale).width);
    height += kSwatchHeight + 12;
  }
  legend.width = width;
  legend.height = height;
  return legend;
}

void DrawNorthMark(cv::Mat* image, int cx, int top) {
  CenteredText(image, "N", cx, top + 8, 0.6, kText, 2);
  const int y0 = top + 22;
  const std::vector<cv::Point> left = {{cx, y0}, {cx - 9, y0 + 30}, {cx, y0 + 23}};
  const std::vector<cv::Point> right = {{cx, y0}, {cx + 9, y0 + 30}, {cx, y0 + 23}};
  cv::fillConvexPoly(*image, left, kText, cv::LINE_AA);
  cv::polylines(*image, right, /*isClosed=*/true, kText, 1, cv::LINE_AA);
}

// Draws the legend with its top-left corner at (x, y).
void DrawLegend(cv::Mat* image, const Legend& legend, int x, int y) {
  DrawNorthMark(image, x + kBarWidth / 2, y);
  y += kNorthHeight + 24;
  Text(image, legend.heading, {x, y}, kLegendScale);
  y += 18;
  if (legend.has_bar) {
    draw::ColorBar(image, x, y, legend.bar_height, legend.bar_color,
                   {legend.bar_labels.begin(), legend.bar_labels.end()});
    y += legend.bar_height + 22;
  }
  for (const auto& [color, label] : legend.swatches) {
    Swatch(image, {x, y}, color, label);
    y += kSwatchHeight + 12;
  }
}

}  // namespace

// ---- colour maps --------------------------------------------------------------------------

cv::Vec3b TruthClassColor(float terrain_class) {
  if (terrain_class >= 1.5f) return kObstacleColor;
  if (terrain_class >= 0.5f) return cv::Vec3b(40, 200, 235);  // BGR yellow
  return kDrivableColor;
}

cv::Vec3b ReliefColor(float t) {
  // BGR stops: dark ochre, ochre, tan, pale sand.
  static const cv::Vec3b kStops[] = {{40, 70, 120}, {60, 120, 185}, {110, 170, 215},
                                     {190, 220, 240}};
  t = std::clamp(std::isnan(t) ? 0.0f : t, 0.0f, 1.0f) * 3.0f;
  const int k = std::min(static_cast<int>(t), 2);
  return Lerp(kStops[k], kStops[k + 1], t - static_cast<float>(k));
}

cv::Vec3b RoughnessColor(float roughness) {
  if (std::isnan(roughness)) return kUnknownColor;
  static const cv::Vec3b kSmooth = kDrivableColor;
  static const cv::Vec3b kMiddle(40, 215, 245);  // yellow
  static const cv::Vec3b kRough = kObstacleColor;
  const float t = std::clamp(roughness, 0.0f, 1.0f);
  return t <= 0.5f ? Lerp(kSmooth, kMiddle, 2.0f * t) : Lerp(kMiddle, kRough, 2.0f * t - 1.0f);
}

cv::Vec3b PtaColor(float score, double threshold) {
  if (std::isnan(score)) return kUnknownColor;
  return static_cast<double>(score) > threshold ? kObstacleColor : kDrivableColor;
}

cv::Vec3b RampColor(float t) {
  if (std::isnan(t)) return kUnknownColor;
  const float u = std::clamp(t, 0.0f, 1.0f);
  return ViridisTable()[static_cast<size_t>(std::lround(u * 255.0f))];
}

cv::Mat ColorizeRoughness(const Raster& roughness) {
  CheckRaster(roughness, "ColorizeRoughness");
  cv::Mat image(static_cast<int>(roughness.rows()), static_cast<int>(roughness.cols()), CV_8UC3);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      image.at<cv::Vec3b>(r, c) = RoughnessColor(roughness.values(r, c));
    }
  }
  return image;
}

cv::Mat ColorizePta(const Raster& scores, double threshold) {
  CheckRaster(scores, "ColorizePta");
  cv::Mat image(static_cast<int>(scores.rows()), static_cast<int>(scores.cols()), CV_8UC3);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      image.at<cv::Vec3b>(r, c) = PtaColor(scores.values(r, c), threshold);
    }
  }
  return image;
}

// ---- panels -------------------------------------------------------------------------------

cv::Mat RenderLayerPanel(const Raster& raster, const PanelStyle& style, PanelLayout* layout) {
  return draw::RenderLayerPanelWithLegendColumn(raster, style, {0, 0}, layout, nullptr);
}

cv::Mat draw::RenderLayerPanelWithLegendColumn(const Raster& raster, const PanelStyle& style,
                                               cv::Size extra_legend, PanelLayout* layout,
                                               cv::Point* extra_origin) {
  CheckRaster(raster, "RenderLayerPanel");
  const int max_pixels = std::max(50, style.max_map_pixels);
  const int64_t long_side = std::max(raster.rows(), raster.cols());
  PanelLayout out;
  if (long_side <= max_pixels) {
    out.cell_pixels = static_cast<int>(max_pixels / long_side);
  } else {
    out.cells_per_pixel = static_cast<int>((long_side + max_pixels - 1) / max_pixels);
  }
  const RasterValues shown = Reduce(raster.values, out.cells_per_pixel, style.kind);
  const int map_w = static_cast<int>(shown.cols()) * out.cell_pixels;
  const int map_h = static_cast<int>(shown.rows()) * out.cell_pixels;
  const double px_per_metre = out.cell_pixels / (out.cells_per_pixel * raster.cell_size);

  double lo = 0.0;
  double hi = 1.0;
  if (style.kind == PanelKind::kContinuous || style.kind == PanelKind::kRelief) {
    RampRange(shown, style, &lo, &hi);
  }
  // Relief: Lambertian shading of the shown heights, sun from the north-west 45 degrees up.
  RasterValues shade;
  if (style.kind == PanelKind::kRelief) {
    shade = Hillshade(shown, out.cells_per_pixel * raster.cell_size);
  }
  const Legend legend = MakeLegend(style, lo, hi, map_h);

  // World extent and ticks.
  const double west = raster.origin_x();
  const double east = west + static_cast<double>(raster.cols()) * raster.cell_size;
  const double south = raster.origin_y();
  const double north = south + static_cast<double>(raster.rows()) * raster.cell_size;
  const Ticks x_ticks = MakeTicks(west, east, px_per_metre, 70, /*horizontal=*/true);
  const Ticks y_ticks = MakeTicks(south, north, px_per_metre, 45, /*horizontal=*/false);

  // Scale bar: about a quarter of the map's width, at least 40 px.
  const double map_metres = map_w / px_per_metre;
  double bar_metres = NiceFloor(0.3 * map_metres);
  if (bar_metres * px_per_metre < 40.0) bar_metres = NiceCeil(40.0 / px_per_metre);
  const int bar_px = static_cast<int>(std::lround(bar_metres * px_per_metre));
  const std::string bar_label = FormatMetres(bar_metres);

  // Vertical layout: title, subtitle, "y [m]", map, x ticks, "x [m]", scale bar.
  const TextBox title_box = Measure(style.title, kTitleScale, kTitleThickness);
  char subtitle[160];
  if (out.cells_per_pixel > 1) {
    std::snprintf(subtitle, sizeof(subtitle), "%lld x %lld cells of %g m (1 pixel = %d x %d cells)",
                  static_cast<long long>(raster.cols()), static_cast<long long>(raster.rows()),
                  raster.cell_size, out.cells_per_pixel, out.cells_per_pixel);
  } else {
    std::snprintf(subtitle, sizeof(subtitle), "%lld x %lld cells of %g m",
                  static_cast<long long>(raster.cols()), static_cast<long long>(raster.rows()),
                  raster.cell_size);
  }
  const TextBox subtitle_box = Measure(subtitle, kLabelScale);
  const int title_y = kPad + title_box.height;  // baseline
  const int subtitle_y = title_y + title_box.baseline + 8 + subtitle_box.height;
  const int axis_label_y = subtitle_y + 30;
  const int map_y = axis_label_y + 22;
  const TextBox label_box = Measure("0123456789", kLabelScale);
  const int x_label_y = map_y + map_h + 1 + kTickLength + 6 + label_box.height;
  const int x_axis_y = x_label_y + 10 + label_box.height;
  const int bar_y = x_axis_y + 20;
  const int bottom = bar_y + 8 + kPad;

  // Horizontal layout: y tick labels, map, legend.
  const int map_x = kPad + std::max(y_ticks.max_label_width, Measure("y [m]", kLabelScale).width) +
                    1 + kTickLength + 6;
  const int legend_x = map_x + map_w + 1 + std::max(kLegendGap, x_ticks.max_label_width / 2 + 16);
  int width = legend_x + legend.width + kPad;
  width = std::max(width, map_x + bar_px + 10 + Measure(bar_label, kLabelScale).width + kPad);
  width = std::max({width, title_box.width + 2 * kPad, subtitle_box.width + 2 * kPad});
  int height = std::max(bottom, map_y + legend.height + kPad);
  // A second legend column, its first baseline level with the legend's heading.
  const cv::Point extra(legend_x + legend.width + kLegendGap, map_y + kNorthHeight + 24);
  if (extra_legend.width > 0) {
    width = std::max(width, extra.x + extra_legend.width + kPad);
    height = std::max(height, extra.y + extra_legend.height + kPad);
  }
  if (extra_origin != nullptr) *extra_origin = extra;

  cv::Mat panel(height, width, CV_8UC3, kWhite);
  Text(&panel, style.title, {(width - title_box.width) / 2, title_y}, kTitleScale, kText,
       kTitleThickness);
  Text(&panel, subtitle, {(width - subtitle_box.width) / 2, subtitle_y}, kLabelScale, kSubtleText);

  // The map, nearest neighbour: each shown value is a cell_pixels block.
  out.map = cv::Rect(map_x, map_y, map_w, map_h);
  cv::Mat map = panel(out.map);
  for (int r = 0; r < map_h; ++r) {
    auto* row = map.ptr<cv::Vec3b>(r);
    for (int c = 0; c < map_w; ++c) {
      const float v = shown(r / out.cell_pixels, c / out.cell_pixels);
      switch (style.kind) {
        case PanelKind::kRoughness:
          row[c] = RoughnessColor(v);
          break;
        case PanelKind::kPta:
          row[c] = PtaColor(v, style.pta_threshold);
          break;
        case PanelKind::kContinuous:
          row[c] = RampColor(static_cast<float>((v - lo) / (hi - lo)));
          break;
        case PanelKind::kTruthClass:
          row[c] = std::isnan(v) ? kUnknownColor : TruthClassColor(v);
          break;
        case PanelKind::kRelief: {
          if (std::isnan(v)) {
            row[c] = kUnknownColor;
            break;
          }
          const cv::Vec3b base = ReliefColor(static_cast<float>((v - lo) / (hi - lo)));
          const float light = 0.3f + 0.7f * shade(r / out.cell_pixels, c / out.cell_pixels);
          for (int k = 0; k < 3; ++k) {
            row[c][k] = static_cast<uint8_t>(std::clamp(base[k] * light, 0.0f, 255.0f));
          }
          break;
        }
      }
    }
  }
  cv::rectangle(panel, cv::Rect(map_x - 1, map_y - 1, map_w + 2, map_h + 2), kFrame, 1);

  // Axis ticks and labels in world metres.
  for (size_t k = 0; k < x_ticks.positions.size(); ++k) {
    const int x =
        map_x + static_cast<int>(std::lround((x_ticks.positions[k] - west) * px_per_metre));
    const int y = map_y + map_h;
    cv::line(panel, {x, y + 1}, {x, y + kTickLength}, kText);
    const TextBox box = Measure(x_ticks.labels[k], kLabelScale);
    Text(&panel, x_ticks.labels[k], {x - box.width / 2, x_label_y}, kLabelScale);
  }
  CenteredText(&panel, "x [m]", map_x + map_w / 2, x_axis_y - label_box.height / 2, kLabelScale);
  for (size_t k = 0; k < y_ticks.positions.size(); ++k) {
    const int y =
        map_y + static_cast<int>(std::lround((north - y_ticks.positions[k]) * px_per_metre));
    cv::line(panel, {map_x - 1 - kTickLength, y}, {map_x - 2, y}, kText);
    const TextBox box = Measure(y_ticks.labels[k], kLabelScale);
    Text(&panel, y_ticks.labels[k], {map_x - 1 - kTickLength - 6 - box.width, y + box.height / 2},
         kLabelScale);
  }
  Text(&panel, "y [m]", {kPad, axis_label_y}, kLabelScale);

  // Scale bar: a solid bar with end ticks, its length written beside it.
  out.scale_bar = cv::Rect(map_x, bar_y, bar_px, 6);
  out.scale_bar_metres = bar_metres;
  cv::rectangle(panel, out.scale_bar, kText, cv::FILLED);
  const TextBox bar_box = Measure(bar_label, kLabelScale);
  Text(&panel, bar_label, {map_x + bar_px + 10, bar_y + 3 + bar_box.height / 2}, kLabelScale);

  DrawLegend(&panel, legend, legend_x, map_y);
  if (layout != nullptr) *layout = out;
  return panel;
}

cv::Mat SideBySide(const std::vector<cv::Mat>& panels, const std::string& caption) {
  if (panels.empty()) throw std::invalid_argument("SideBySide: no panels");
  int width = kPanelMargin;
  int panels_height = 0;
  for (const cv::Mat& p : panels) {
    if (p.empty() || (p.type() != CV_8UC3 && p.type() != CV_8UC1)) {
      throw std::invalid_argument("SideBySide: a panel is empty or not 8-bit grey / BGR");
    }
    width += p.cols + kPanelMargin;
    panels_height = std::max(panels_height, p.rows);
  }
  constexpr double kCaptionScale = 0.5;
  constexpr int kLineHeight = 22;
  const std::vector<std::string> lines =
      caption.empty() ? std::vector<std::string>{}
                      : draw::WrapCaption(caption, width - 2 * kPanelMargin, kCaptionScale);
  const int caption_height =
      lines.empty() ? 0 : static_cast<int>(lines.size()) * kLineHeight + kPanelMargin / 2;
  cv::Mat image(kPanelMargin + panels_height + caption_height + kPanelMargin, width, CV_8UC3,
                kWhite);
  int x = kPanelMargin;
  for (const cv::Mat& p : panels) {
    cv::Mat bgr = p;
    if (p.type() == CV_8UC1) cv::cvtColor(p, bgr, cv::COLOR_GRAY2BGR);
    bgr.copyTo(image(cv::Rect(x, kPanelMargin, p.cols, p.rows)));
    x += p.cols + kPanelMargin;
  }
  int y = kPanelMargin + panels_height + kPanelMargin / 2;
  for (const std::string& line : lines) {
    y += kLineHeight;
    Text(&image, line, {kPanelMargin, y - 6}, kCaptionScale);
  }
  return image;
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  try {
    if (image.empty() || !cv::imencode(".png", image, bytes)) {
      throw std::runtime_error("cannot encode PNG " + path.string());
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot encode PNG " + path.string() + ": " + e.what());
  }
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      throw std::runtime_error("cannot write PNG " + path.string() + " (via " +
                               temporary.string() + ")");
    }
  });
}

}  // namespace rover::bench
