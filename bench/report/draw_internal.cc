#include "rover/bench/report/draw_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace rover::bench::draw {

TextBox Measure(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  return {size.width, size.height, baseline};
}

void Text(cv::Mat* image, const std::string& text, cv::Point origin, double scale,
          const cv::Scalar& color, int thickness) {
  cv::putText(*image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

void CenteredText(cv::Mat* image, const std::string& text, int x, int y, double scale,
                  const cv::Scalar& color, int thickness) {
  const TextBox box = Measure(text, scale, thickness);
  Text(image, text, {x - box.width / 2, y + box.height / 2}, scale, color, thickness);
}

double NiceFloor(double v) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * decade <= v * (1.0 + 1e-9)) return m * decade;
  }
  return decade;
}

double NiceCeil(double v) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= v * (1.0 - 1e-9)) return m * decade;
  }
  return 10.0 * decade;
}

std::string FormatTick(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (std::abs(v) < 1e-9 * step) v = 0.0;  // no "-0"
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, v);
  return text;
}

std::string FormatValue(double v) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.3g", v);
  return text;
}

Ticks MakeTicks(double lo, double hi, double px_per_unit, int min_spacing, bool horizontal) {
  Ticks ticks;
  ticks.step = NiceCeil(min_spacing / px_per_unit);
  for (int attempt = 0; attempt < 8; ++attempt) {
    ticks.positions.clear();
    ticks.labels.clear();
    ticks.max_label_width = 0;
    const double first = std::ceil(lo / ticks.step - 1e-9) * ticks.step;
    for (double v = first; v <= hi + 1e-9 * ticks.step; v += ticks.step) {
      ticks.positions.push_back(v);
      ticks.labels.push_back(FormatTick(v, ticks.step));
      ticks.max_label_width =
          std::max(ticks.max_label_width, Measure(ticks.labels.back(), kLabelScale).width);
      if (ticks.positions.size() > 200) break;
    }
    if (!horizontal || ticks.step * px_per_unit >= ticks.max_label_width + 14) break;
    ticks.step = NiceCeil(ticks.step * 1.5);
  }
  return ticks;
}

void Swatch(cv::Mat* image, cv::Point at, const cv::Vec3b& color, const std::string& label) {
  const cv::Rect box(at.x, at.y, kBarWidth, kSwatchHeight);
  cv::rectangle(*image, box, cv::Scalar(color[0], color[1], color[2]), cv::FILLED);
  cv::rectangle(*image, box, kFrame, 1);
  const TextBox text = Measure(label, kLegendScale);
  Text(image, label, {at.x + kBarWidth + 10, at.y + (kSwatchHeight + text.height) / 2},
       kLegendScale);
}

void ColorBar(cv::Mat* image, int x, int y, int height, cv::Vec3b (*color)(float),
              const std::vector<std::string>& labels) {
  const int h = height;
  for (int r = 0; r < h; ++r) {
    const cv::Vec3b c = color(1.0f - static_cast<float>(r) / (h - 1));
    cv::line(*image, {x, y + r}, {x + kBarWidth - 1, y + r}, cv::Scalar(c[0], c[1], c[2]));
  }
  cv::rectangle(*image, cv::Rect(x - 1, y - 1, kBarWidth + 2, h + 2), kFrame, 1);
  const int n = static_cast<int>(labels.size());
  for (int k = 0; k < n; ++k) {
    const int ty = y + (h - 1) * k / std::max(1, n - 1);
    cv::line(*image, {x + kBarWidth, ty}, {x + kBarWidth + kTickLength, ty}, kText);
    const TextBox text = Measure(labels[k], kLegendScale);
    Text(image, labels[k], {x + kBarWidth + kTickLength + 6, ty + text.height / 2}, kLegendScale);
  }
}

cv::Point Fixed(const cv::Point2d& p) {
  constexpr double kScale = 1 << kShift;
  return {static_cast<int>(std::lround(p.x * kScale)), static_cast<int>(std::lround(p.y * kScale))};
}

bool ClipSegment(const cv::Rect2d& box, cv::Point2d* a, cv::Point2d* b) {
  if (!std::isfinite(a->x) || !std::isfinite(a->y) || !std::isfinite(b->x) ||
      !std::isfinite(b->y)) {
    return false;
  }
  const double dx = b->x - a->x, dy = b->y - a->y;
  double t0 = 0.0, t1 = 1.0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a->x - box.x, box.br().x - a->x, a->y - box.y, box.br().y - a->y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return false;  // parallel to this edge and outside it
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const cv::Point2d start = *a;
  *a = {start.x + t0 * dx, start.y + t0 * dy};
  *b = {start.x + t1 * dx, start.y + t1 * dy};
  return true;
}

void SmoothLine(cv::Mat* image, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                int thickness) {
  constexpr double kMargin = 40.0;
  const cv::Rect2d box(-kMargin, -kMargin, image->cols + 2 * kMargin, image->rows + 2 * kMargin);
  if (!ClipSegment(box, &a, &b)) return;
  cv::line(*image, Fixed(a), Fixed(b), color, thickness, cv::LINE_AA, kShift);
}

std::vector<std::string> WrapCaption(const std::string& caption, int width, double scale) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= caption.size()) {
    const size_t end = std::min(caption.find('\n', start), caption.size());
    const std::string paragraph = caption.substr(start, end - start);
    std::string line;
    size_t i = 0;
    while (i < paragraph.size()) {
      const size_t space = std::min(paragraph.find(' ', i), paragraph.size());
      std::string word = paragraph.substr(i, space - i);
      i = space + 1;
      const std::string candidate = line.empty() ? word : line + " " + word;
      if (Measure(candidate, scale).width <= width) {
        line = candidate;
        continue;
      }
      if (!line.empty()) lines.push_back(line);
      line.clear();
      // A word wider than a line is cut.
      while (Measure(word, scale).width > width && word.size() > 1) {
        size_t n = word.size() - 1;
        while (n > 1 && Measure(word.substr(0, n), scale).width > width) --n;
        lines.push_back(word.substr(0, n));
        word = word.substr(n);
      }
      line = word;
    }
    lines.push_back(line);
    if (end == caption.size()) break;
    start = end + 1;
  }
  return lines;
}

}  // namespace rover::bench::draw
