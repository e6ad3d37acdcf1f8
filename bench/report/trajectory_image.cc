#include "rover/bench/report/trajectory_image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/bench/report/draw_internal.h"

namespace rover::bench {
namespace {

using draw::Fixed;
using draw::kBarWidth;
using draw::kLegendScale;
using draw::kPad;
using draw::kShift;
using draw::Measure;
using draw::Text;

constexpr double kFixed = 1 << kShift;  // a pixel in OpenCV's fixed point

const cv::Scalar kOutline(25, 25, 25);
const cv::Scalar kPlanned(190, 190, 190);  // light grey, visible on the maps and on white
constexpr int kPathThickness = 4;          // px, the speed-coloured line
constexpr int kOutlineThickness = 7;       // px, the dark line under it
constexpr int kMarkHalf = 7;               // px, half the size of a collision X / wheel strike
constexpr int kKeyRow = 26;                // px between the marks' key entries
constexpr int kSpeedBarHeight = 180;       // px
constexpr double kMinStep = 1.5;           // px between the samples drawn

cv::Scalar ToScalar(const cv::Vec3b& c) { return cv::Scalar(c[0], c[1], c[2]); }

// Drawing on the map's pixels only: points in world metres become coordinates of the map's
// sub-image (OpenCV's convention: pixel centres at integer coordinates), which clips the rest.
class MapCanvas {
 public:
  MapCanvas(cv::Mat* panel, const PanelLayout& layout, const Raster& raster)
      : image_((*panel)(layout.map)), layout_(layout), raster_(raster) {}

  cv::Point2d Local(double x, double y) const {
    const cv::Point2d p = WorldToPanel(layout_, raster_, x, y);
    return {p.x - layout_.map.x - 0.5, p.y - layout_.map.y - 0.5};
  }
  // Whether a mark reaching `reach` px around p may touch the map (p finite and near it).
  bool Near(const cv::Point2d& p, double reach) const {
    return std::isfinite(p.x) && std::isfinite(p.y) && p.x > -reach && p.y > -reach &&
           p.x < image_.cols + reach && p.y < image_.rows + reach;
  }
  void Line(const cv::Point2d& a, const cv::Point2d& b, const cv::Scalar& color, int thickness) {
    draw::SmoothLine(&image_, a, b, color, thickness);
  }
  cv::Mat& image() { return image_; }

 private:
  cv::Mat image_;
  const PanelLayout& layout_;
  const Raster& raster_;
};

// ---- marks, drawn centred at c (image coordinates, pixel centres at integers) ---------------

void CollisionMark(cv::Mat& image, const cv::Point2d& c) {
  const double h = kMarkHalf;
  for (const auto& [thickness, color] :
       {std::pair{6, kOutline}, std::pair{3, ToScalar(kCollisionColor)}}) {
    cv::line(image, Fixed(c + cv::Point2d(-h, -h)), Fixed(c + cv::Point2d(h, h)), color, thickness,
             cv::LINE_AA, kShift);
    cv::line(image, Fixed(c + cv::Point2d(-h, h)), Fixed(c + cv::Point2d(h, -h)), color, thickness,
             cv::LINE_AA, kShift);
  }
}

void WheelStrikeMark(cv::Mat& image, const cv::Point2d& c) {
  const double h = kMarkHalf;
  // An upward triangle whose centroid is at c.
  const std::vector<cv::Point> corners = {Fixed(c + cv::Point2d(0, -h * 4 / 3)),
                                          Fixed(c + cv::Point2d(h, h * 2 / 3)),
                                          Fixed(c + cv::Point2d(-h, h * 2 / 3))};
  cv::fillConvexPoly(image, corners, ToScalar(kWheelStrikeColor), cv::LINE_AA, kShift);
  cv::polylines(image, corners, /*isClosed=*/true, kOutline, 1, cv::LINE_AA, kShift);
}

void HazardMark(cv::Mat& image, const cv::Point2d& c) {
  cv::circle(image, Fixed(c), static_cast<int>(2.5 * kFixed), cv::Scalar(0, 0, 0), cv::FILLED,
             cv::LINE_AA, kShift);
}

// A recovery of the navigator: a blue ring where it started.
void RecoveryMark(cv::Mat& image, const cv::Point2d& c) {
  cv::circle(image, Fixed(c), static_cast<int>(kMarkHalf * kFixed), kOutline, 4, cv::LINE_AA,
             kShift);
  cv::circle(image, Fixed(c), static_cast<int>(kMarkHalf * kFixed), cv::Scalar(230, 120, 20), 2,
             cv::LINE_AA, kShift);
}

void StartMark(cv::Mat& image, const cv::Point2d& c) {
  cv::circle(image, Fixed(c), static_cast<int>(7 * kFixed), draw::kWhite, cv::FILLED, cv::LINE_AA,
             kShift);
  cv::circle(image, Fixed(c), static_cast<int>(7 * kFixed), kOutline, 2, cv::LINE_AA, kShift);
}

void WaypointMark(cv::Mat& image, const cv::Point2d& c) {
  const double h = 6.0;
  const std::vector<cv::Point> corners = {
      Fixed(c + cv::Point2d(0, -h)), Fixed(c + cv::Point2d(h, 0)), Fixed(c + cv::Point2d(0, h)),
      Fixed(c + cv::Point2d(-h, 0))};
  cv::fillConvexPoly(image, corners, draw::kWhite, cv::LINE_AA, kShift);
  cv::polylines(image, corners, /*isClosed=*/true, kOutline, 2, cv::LINE_AA, kShift);
}

// A ring of `radius` px (at least 6) with a dot at its centre.
void GoalMark(cv::Mat& image, const cv::Point2d& c, double radius) {
  const int r = static_cast<int>(std::lround(std::max(radius, 6.0) * kFixed));
  cv::circle(image, Fixed(c), r, draw::kWhite, 5, cv::LINE_AA, kShift);
  cv::circle(image, Fixed(c), r, kOutline, 2, cv::LINE_AA, kShift);
  cv::circle(image, Fixed(c), static_cast<int>(2.5 * kFixed), kOutline, cv::FILLED, cv::LINE_AA,
             kShift);
}

void PlannedKey(cv::Mat& image, const cv::Point2d& c) {
  cv::line(image, Fixed(c + cv::Point2d(-11, 0)), Fixed(c + cv::Point2d(11, 0)), kPlanned, 2,
           cv::LINE_AA, kShift);
}

void PathKey(cv::Mat& image, const cv::Point2d& c) {
  const cv::Point a = Fixed(c + cv::Point2d(-11, 0)), b = Fixed(c + cv::Point2d(11, 0));
  cv::line(image, a, b, kOutline, kOutlineThickness, cv::LINE_AA, kShift);
  cv::line(image, a, b, ToScalar(SpeedColor(0.6f)), kPathThickness, cv::LINE_AA, kShift);
}

// The second legend column: the speed colour bar and the key of the marks.
struct KeyEntry {
  void (*draw)(cv::Mat&, const cv::Point2d&);
  std::string label;
};

struct SpeedLegend {
  std::string heading = "speed [m/s]";
  int bar_height = 0;
  std::vector<std::string> bar_labels;
  std::vector<KeyEntry> keys;
  cv::Size size;
};

SpeedLegend MakeSpeedLegend(const TrajectoryOverlay& overlay) {
  SpeedLegend legend;
  legend.bar_height = kSpeedBarHeight;
  legend.bar_labels = {draw::FormatValue(overlay.max_speed),
                       draw::FormatValue(0.5 * overlay.max_speed), "0"};
  legend.keys.push_back({PathKey, "driven path"});
  if (!overlay.planned_paths.empty()) legend.keys.push_back({PlannedKey, "planned path"});
  legend.keys.push_back({StartMark, "start"});
  if (overlay.waypoints.size() > 1) legend.keys.push_back({WaypointMark, "waypoint"});
  if (!overlay.waypoints.empty()) {
    char goal[64];
    std::snprintf(goal, sizeof(goal), "goal (r = %g m)", overlay.goal_radius);
    legend.keys.push_back(
        {[](cv::Mat& image, const cv::Point2d& c) { GoalMark(image, c, 8.0); }, goal});
  }
  legend.keys.push_back({CollisionMark, "collision"});
  legend.keys.push_back({WheelStrikeMark, "wheel strike"});
  legend.keys.push_back({HazardMark, "hazard cell entered"});
  legend.keys.push_back({RecoveryMark, "recovery"});

  int width = Measure(legend.heading, kLegendScale).width;
  for (const std::string& label : legend.bar_labels) {
    width = std::max(width, kBarWidth + draw::kTickLength + 6 + Measure(label, kLegendScale).width);
  }
  for (const KeyEntry& key : legend.keys) {
    width = std::max(width, kBarWidth + 10 + Measure(key.label, kLegendScale).width);
  }
  const int height = 18 + legend.bar_height + 30 + static_cast<int>(legend.keys.size()) * kKeyRow;
  legend.size = {width, height};
  return legend;
}

// Draws the column with its heading's baseline starting at `origin`.
void DrawSpeedLegend(cv::Mat* panel, const SpeedLegend& legend, cv::Point origin) {
  Text(panel, legend.heading, origin, kLegendScale);
  int y = origin.y + 18;
  draw::ColorBar(panel, origin.x, y, legend.bar_height, SpeedColor, legend.bar_labels);
  y += legend.bar_height + 30;
  for (const KeyEntry& key : legend.keys) {
    const cv::Point2d centre(origin.x + kBarWidth / 2.0, y + draw::kSwatchHeight / 2.0);
    key.draw(*panel, centre);
    const draw::TextBox text = Measure(key.label, kLegendScale);
    Text(panel, key.label, {origin.x + kBarWidth + 10, y + (draw::kSwatchHeight + text.height) / 2},
         kLegendScale);
    y += kKeyRow;
  }
}

// `decimals` after the point, or 3 significant digits for absurd values (a diverged run).
std::string Number(double v, int decimals) {
  char text[64];
  if (std::abs(v) < 1e7) {
    std::snprintf(text, sizeof(text), "%.*f", decimals, v);
  } else {
    std::snprintf(text, sizeof(text), "%.3g", v);
  }
  return text;
}

// Two lines: the events' counts; the distance, time and speeds driven.
std::string Caption(const TrajectoryOverlay& overlay) {
  int collisions = 0, strikes = 0, hazards = 0, recoveries = 0;
  for (const RunEventMark& e : overlay.events) {
    collisions += e.kind == RunEventMark::kCollision;
    strikes += e.kind == RunEventMark::kWheelStrike;
    hazards += e.kind == RunEventMark::kHazardEntered;
    recoveries += e.kind == RunEventMark::kRecovery;
  }
  double distance = 0.0, max_speed = 0.0;
  for (size_t k = 1; k < overlay.samples.size(); ++k) {
    const TrajectorySample& a = overlay.samples[k - 1];
    const TrajectorySample& b = overlay.samples[k];
    const double d = std::hypot(b.x - a.x, b.y - a.y);
    if (std::isfinite(d)) distance += d;
  }
  for (const TrajectorySample& s : overlay.samples) {
    if (std::isfinite(s.speed)) max_speed = std::max(max_speed, s.speed);
  }
  char text[256];
  std::snprintf(text, sizeof(text),
                "collisions: %d   wheel strikes: %d   hazard cells entered: %d   recoveries: %d",
                collisions, strikes, hazards, recoveries);
  std::string caption = text;
  if (overlay.samples.size() >= 2) {
    const double time = overlay.samples.back().t - overlay.samples.front().t;
    caption += "\ndriven " + Number(distance, 1) + " m in " + Number(time, 1) + " s (mean " +
               Number(time > 0.0 ? distance / time : 0.0, 2) + " m/s, max " + Number(max_speed, 2) +
               " m/s)";
  }
  return caption;
}

}  // namespace

cv::Vec3b SpeedColor(float t) {
  // BGR stops: deep blue, violet, magenta.
  static const cv::Vec3b kStops[] = {{200, 60, 0}, {235, 40, 140}, {210, 30, 250}};
  t = std::clamp(std::isnan(t) ? 0.0f : t, 0.0f, 1.0f) * 2.0f;
  const int k = std::min(static_cast<int>(t), 1);
  const float u = t - static_cast<float>(k);
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<uint8_t>(
        std::lround(kStops[k][c] + (static_cast<float>(kStops[k + 1][c]) - kStops[k][c]) * u));
  }
  return out;
}

cv::Point2d WorldToPanel(const PanelLayout& layout, const Raster& raster, double x, double y) {
  const double px_per_cell =
      static_cast<double>(layout.cell_pixels) / static_cast<double>(layout.cells_per_pixel);
  const double col = x / raster.cell_size - static_cast<double>(raster.box.i_min);
  const double row = static_cast<double>(raster.box.j_max) - y / raster.cell_size;
  return {layout.map.x + col * px_per_cell, layout.map.y + row * px_per_cell};
}

cv::Mat RenderTrajectoryPanel(const Raster& map, const PanelStyle& style,
                              const TrajectoryOverlay& overlay, PanelLayout* layout) {
  if (!(overlay.max_speed > 0.0) || !std::isfinite(overlay.max_speed)) {
    throw std::invalid_argument("RenderTrajectoryPanel: max_speed " +
                                std::to_string(overlay.max_speed) + " m/s is not positive");
  }
  if (!(overlay.goal_radius >= 0.0) || !std::isfinite(overlay.goal_radius)) {
    throw std::invalid_argument("RenderTrajectoryPanel: goal_radius " +
                                std::to_string(overlay.goal_radius) + " m is negative");
  }
  const SpeedLegend legend = MakeSpeedLegend(overlay);
  PanelLayout out;
  cv::Point origin;
  cv::Mat panel = draw::RenderLayerPanelWithLegendColumn(map, style, legend.size, &out, &origin);
  DrawSpeedLegend(&panel, legend, origin);

  MapCanvas canvas(&panel, out, map);
  const double px_per_metre = out.cell_pixels / (out.cells_per_pixel * map.cell_size);

  // Planned paths, thin and grey, under everything.
  // Points under kMinStep px from the last one drawn are skipped, except a path's last.
  for (const auto& path : overlay.planned_paths) {
    cv::Point2d last;
    for (size_t k = 0; k < path.size(); ++k) {
      const cv::Point2d p = canvas.Local(path[k].x(), path[k].y());
      if (k > 0 && k + 1 < path.size() && std::hypot(p.x - last.x, p.y - last.y) < kMinStep) {
        continue;
      }
      if (k > 0) canvas.Line(last, p, kPlanned, 2);
      last = p;
    }
  }

  // The driven path: a dark outline, then each sample's halves of its segments in its colour.
  // A sample closer than kMinStep px to the last one drawn is skipped (a run logged at 100 Hz
  // has several per pixel), unless it ends the line; a non-finite sample breaks the line.
  struct Vertex {
    cv::Point2d p;
    size_t sample;
  };
  std::vector<std::vector<Vertex>> polylines(1);
  std::optional<Vertex> skipped;
  auto end_line = [&] {
    if (skipped) polylines.back().push_back(*skipped);
    skipped.reset();
    if (!polylines.back().empty()) polylines.emplace_back();
  };
  for (size_t k = 0; k < overlay.samples.size(); ++k) {
    const cv::Point2d p = canvas.Local(overlay.samples[k].x, overlay.samples[k].y);
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      end_line();
      continue;
    }
    std::vector<Vertex>& line = polylines.back();
    if (line.empty() || std::hypot(p.x - line.back().p.x, p.y - line.back().p.y) >= kMinStep) {
      line.push_back({p, k});
      skipped.reset();
    } else {
      skipped = Vertex{p, k};
    }
  }
  end_line();
  auto color = [&](const Vertex& v) {
    return ToScalar(
        SpeedColor(static_cast<float>(overlay.samples[v.sample].speed / overlay.max_speed)));
  };
  for (const std::vector<Vertex>& line : polylines) {
    for (size_t k = 1; k < line.size(); ++k) {
      canvas.Line(line[k - 1].p, line[k].p, kOutline, kOutlineThickness);
    }
  }
  for (const std::vector<Vertex>& line : polylines) {
    if (line.size() == 1) canvas.Line(line[0].p, line[0].p, color(line[0]), kPathThickness);
    for (size_t k = 1; k < line.size(); ++k) {
      const cv::Point2d middle = 0.5 * (line[k - 1].p + line[k].p);
      canvas.Line(line[k - 1].p, middle, color(line[k - 1]), kPathThickness);
      canvas.Line(middle, line[k].p, color(line[k]), kPathThickness);
    }
  }

  // Marks: hazard entries, wheel strikes, collisions (most important on top), then the start,
  // the waypoints and the goal.
  constexpr double kReach = 2.0 * kMarkHalf;
  for (RunEventMark::Kind kind : {RunEventMark::kRecovery, RunEventMark::kHazardEntered,
                                  RunEventMark::kWheelStrike, RunEventMark::kCollision}) {
    for (const RunEventMark& e : overlay.events) {
      if (e.kind != kind) continue;
      const cv::Point2d p = canvas.Local(e.x, e.y);
      if (!canvas.Near(p, kReach)) continue;
      switch (kind) {
        case RunEventMark::kHazardEntered:
          HazardMark(canvas.image(), p);
          break;
        case RunEventMark::kWheelStrike:
          WheelStrikeMark(canvas.image(), p);
          break;
        case RunEventMark::kCollision:
          CollisionMark(canvas.image(), p);
          break;
        case RunEventMark::kRecovery:
          RecoveryMark(canvas.image(), p);
          break;
      }
    }
  }
  const cv::Point2d start = canvas.Local(overlay.start.x(), overlay.start.y());
  if (canvas.Near(start, kReach)) StartMark(canvas.image(), start);
  for (size_t k = 0; k + 1 < overlay.waypoints.size(); ++k) {
    const cv::Point2d p = canvas.Local(overlay.waypoints[k].x(), overlay.waypoints[k].y());
    if (canvas.Near(p, kReach)) WaypointMark(canvas.image(), p);
  }
  if (!overlay.waypoints.empty()) {
    const cv::Point2d goal =
        canvas.Local(overlay.waypoints.back().x(), overlay.waypoints.back().y());
    const double radius = overlay.goal_radius * px_per_metre;
    if (canvas.Near(goal, std::max(radius, 6.0) + 4.0) && radius < 1e5) {
      GoalMark(canvas.image(), goal, radius);
    }
  }

  // The caption below everything.
  constexpr double kCaptionScale = 0.5;
  constexpr int kLineHeight = 22;
  const std::vector<std::string> lines =
      draw::WrapCaption(Caption(overlay), panel.cols - 2 * kPad, kCaptionScale);
  cv::Mat image(panel.rows + static_cast<int>(lines.size()) * kLineHeight + kPad / 2, panel.cols,
                CV_8UC3, draw::kWhite);
  panel.copyTo(image(cv::Rect(0, 0, panel.cols, panel.rows)));
  int y = panel.rows - kPad / 2;
  for (const std::string& line : lines) {
    y += kLineHeight;
    Text(&image, line, {kPad, y - 6}, kCaptionScale);
  }
  if (layout != nullptr) *layout = out;
  return image;
}

}  // namespace rover::bench
