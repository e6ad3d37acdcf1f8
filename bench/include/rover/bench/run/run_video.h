// `run --video`: a film of one run, one frame per LoopFrame (10 per simulated second by
// default): the method's map as it builds (its hazard score in the colours of its pictures,
// unknown grey), the points of the last LiDAR revolution, the planned path, the rover's outline
// at its true pose and, in a strip on top, time and speed against the commanded speed and the
// speed limit. H.264 in MP4 through OpenCV's FFmpeg writer (Chromium plays it), or VP9 in WebM
// where this OpenCV cannot encode H.264.
#ifndef ROVER_BENCH_RUN_RUN_VIDEO_H_
#define ROVER_BENCH_RUN_RUN_VIDEO_H_

#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "rover/bench/run/closed_loop.h"
#include "rover/core/grid_index.h"
#include "rover/core/terrain_method.h"

namespace rover::bench {

// Where the film shows the field: all of it when it is at most kVideoMaxViewCells cells a
// side, else a window of kVideoWindowCells a side that follows the rover (moving in steps of
// kVideoWindowStep cells, so that the map is not redrawn every frame).
inline constexpr int64_t kVideoMaxViewCells = 900;
inline constexpr int64_t kVideoWindowCells = 600;
inline constexpr int64_t kVideoWindowStep = 50;
// The frame's longest side of map is about this many pixels (an integer number per cell).
inline constexpr int kVideoMapPixels = 900;
inline constexpr int kVideoStripPixels = 48;  // the text strip on top

class RunVideo {
 public:
  // Opens `dir`/run.mp4 (or run.webm) for a film of `method` on the `field` cells of
  // `cell_size` m; `title` heads every frame. Throws InputError if no encoder opens.
  RunVideo(const std::filesystem::path& dir, const MethodInfo& method, const CellBox& field,
           double cell_size, double fps, std::string title);
  ~RunVideo();
  RunVideo(const RunVideo&) = delete;
  RunVideo& operator=(const RunVideo&) = delete;

  void Frame(const LoopFrame& frame);
  // Finishes the file. Returns its name in `dir` (run.mp4 or run.webm).
  std::string Close();

  int frames() const { return frames_; }
  cv::Size frame_size() const { return size_; }
  // The view (cells) the next frame shows for a rover at x, y (m).
  CellBox ViewFor(double x, double y) const;
  // Pixel of world point x, y (m) in a frame showing `view`.
  cv::Point2d PixelOf(const CellBox& view, double x, double y) const;

 private:
  struct Writer;
  std::unique_ptr<Writer> writer_;
  std::string file_;
  const MethodInfo& method_;
  CellBox field_;
  double cell_size_;
  std::string title_;
  int scale_ = 1;  // pixels per cell side
  cv::Size size_;
  CellBox view_;   // of the cached map
  cv::Mat map_;    // the method's map over view_, scaled (CV_8UC3)
  bool have_map_ = false;
  int frames_ = 0;
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_RUN_RUN_VIDEO_H_
