#include "rover/bench/run/run_video.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "rover/bench/common/input_error.h"
#include "rover/bench/report/map_image.h"

namespace rover::bench {

namespace {

const cv::Scalar kStripColor(40, 40, 40);
const cv::Scalar kStripText(240, 240, 240);
const cv::Vec3b kPointColor(255, 255, 0);      // cyan (BGR)
const cv::Scalar kPathColor(255, 120, 0);      // blue
const cv::Scalar kRoverFill(255, 255, 255);    // white
const cv::Scalar kRoverEdge(0, 0, 0);

// OpenCV's FFmpeg backend warns on stderr for a FourCC it maps to another tag (VP90 in
// WebM); the bench prints nothing of its libraries'. Quiet while the writer opens.
class QuietOpenCv {
 public:
  QuietOpenCv() : level_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR)) {}
  ~QuietOpenCv() { cv::utils::logging::setLogLevel(level_); }

 private:
  cv::utils::logging::LogLevel level_;
};

std::string SpeedText(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

struct RunVideo::Writer {
  cv::VideoWriter video;
};

RunVideo::RunVideo(const std::filesystem::path& dir, const MethodInfo& method,
                   const CellBox& field, double cell_size, double fps, std::string title)
    : writer_(std::make_unique<Writer>()),
      method_(method),
      field_(field),
      cell_size_(cell_size),
      title_(std::move(title)) {
  if (field.empty()) throw InputError("--video: the field has no cells to film");
  const CellBox view = ViewFor(0.0, 0.0);
  const int64_t side = std::max(view.cols(), view.rows());
  scale_ = static_cast<int>(std::max<int64_t>(1, kVideoMapPixels / side));
  // Even sides: H.264 and VP9 take 4:2:0 frames.
  const auto even = [](int64_t v) { return static_cast<int>(v + (v & 1)); };
  size_ = cv::Size(even(view.cols() * scale_), even(kVideoStripPixels + view.rows() * scale_));
  std::filesystem::create_directories(dir);
  QuietOpenCv quiet;
  const std::array<std::pair<const char*, int>, 2> formats = {
      std::pair{"run.mp4", cv::VideoWriter::fourcc('a', 'v', 'c', '1')},
      std::pair{"run.webm", cv::VideoWriter::fourcc('V', 'P', '9', '0')}};
  for (const auto& [name, fourcc] : formats) {
    const std::filesystem::path path = dir / name;
    if (writer_->video.open(path.string(), cv::CAP_FFMPEG, fourcc, fps, size_, true)) {
      file_ = name;
      return;
    }
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  throw InputError("--video: OpenCV's video writer (FFmpeg) opens neither H.264 in MP4 nor VP9 "
                   "in WebM here; install libopencv-videoio-dev with FFmpeg's encoders");
}

RunVideo::~RunVideo() = default;

CellBox RunVideo::ViewFor(double x, double y) const {
  const auto axis = [&](int64_t lo, int64_t hi, double v) -> std::pair<int64_t, int64_t> {
    if (hi - lo <= kVideoMaxViewCells) return {lo, hi};
    const int64_t side = kVideoWindowCells;
    // The window's start on a grid of kVideoWindowStep cells, centred on v, inside [lo, hi).
    const int64_t centre = AxisIndex(v, cell_size_);
    int64_t start = centre - side / 2;
    start = lo + ((start - lo) / kVideoWindowStep) * kVideoWindowStep;
    start = std::clamp(start, lo, hi - side);
    return {start, start + side};
  };
  const auto [i_min, i_max] = axis(field_.i_min, field_.i_max, x);
  const auto [j_min, j_max] = axis(field_.j_min, field_.j_max, y);
  return {i_min, j_min, i_max, j_max};
}

cv::Point2d RunVideo::PixelOf(const CellBox& view, double x, double y) const {
  return {(x / cell_size_ - static_cast<double>(view.i_min)) * scale_,
          kVideoStripPixels + (static_cast<double>(view.j_max) - y / cell_size_) * scale_};
}

void RunVideo::Frame(const LoopFrame& f) {
  const CellBox view = ViewFor(f.x, f.y);
  if (!have_map_ || f.map_changed || !(view == view_)) {
    cv::Mat cells;
    if (f.method != nullptr) {
      const Raster hazard = f.method->Hazard(view);
      cells = method_.palette == ScorePalette::kThresholded
                  ? ColorizePta(hazard, f.method->hazard_threshold())
                  : ColorizeRoughness(hazard);
    } else {
      cells = cv::Mat(static_cast<int>(view.rows()), static_cast<int>(view.cols()), CV_8UC3,
                      cv::Scalar(kUnknownColor[0], kUnknownColor[1], kUnknownColor[2]));
    }
    cv::resize(cells, map_, cv::Size(), scale_, scale_, cv::INTER_NEAREST);
    view_ = view;
    have_map_ = true;
  }
  cv::Mat frame(size_, CV_8UC3, kStripColor);
  map_.copyTo(frame(cv::Rect(0, kVideoStripPixels, map_.cols, map_.rows)));

  // The last revolution's points.
  for (const Point& p : f.revolution) {
    const cv::Point2d q = PixelOf(view_, p.x, p.y);
    const int c = static_cast<int>(std::floor(q.x)), r = static_cast<int>(std::floor(q.y));
    if (c >= 0 && c < map_.cols && r >= kVideoStripPixels && r < kVideoStripPixels + map_.rows) {
      frame.at<cv::Vec3b>(r, c) = kPointColor;
    }
  }
  // The plan, then the rover on top.
  constexpr int kShift = 4;  // sub-pixel bits for OpenCV's anti-aliased drawing
  const auto fixed = [&](double x, double y) {
    const cv::Point2d q = PixelOf(view_, x, y);
    return cv::Point(static_cast<int>(std::lround(q.x * (1 << kShift))),
                     static_cast<int>(std::lround(q.y * (1 << kShift))));
  };
  if (f.path.size() >= 2) {
    std::vector<cv::Point> line;
    line.reserve(f.path.size());
    for (const Eigen::Vector2d& p : f.path) line.push_back(fixed(p.x(), p.y()));
    cv::polylines(frame, line, false, kPathColor, 2, cv::LINE_AA, kShift);
  }
  const double c = std::cos(f.yaw), s = std::sin(f.yaw);
  std::vector<cv::Point> outline;
  for (const auto& [along, across] : {std::pair{1.0, 1.0}, std::pair{1.0, -1.0},
                                      std::pair{-1.0, -1.0}, std::pair{-1.0, 1.0}}) {
    const double ax = along * f.half_length, ay = across * f.half_width;
    outline.push_back(fixed(f.x + c * ax - s * ay, f.y + s * ax + c * ay));
  }
  cv::fillConvexPoly(frame, outline, kRoverFill, cv::LINE_AA, kShift);
  cv::polylines(frame, outline, true, kRoverEdge, 1, cv::LINE_AA, kShift);
  cv::line(frame, fixed(f.x, f.y), fixed(f.x + c * f.half_length, f.y + s * f.half_length),
           kRoverEdge, 2, cv::LINE_AA, kShift);

  // The strip: what, when, how fast.
  frame(cv::Rect(0, 0, size_.width, kVideoStripPixels)).setTo(kStripColor);
  char when[64];
  std::snprintf(when, sizeof when, "t %6.1f s", f.t);
  const std::string line = title_ + "   " + when + "   speed " + SpeedText(f.speed) +
                           " m/s   command " + SpeedText(f.commanded_speed) + "   limit " +
                           SpeedText(f.speed_limit);
  cv::putText(frame, line, cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 0.55, kStripText, 1,
              cv::LINE_AA);
  writer_->video.write(frame);
  ++frames_;
}

std::string RunVideo::Close() {
  writer_->video.release();
  return file_;
}

}  // namespace rover::bench
