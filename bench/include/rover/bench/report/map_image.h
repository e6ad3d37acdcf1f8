// Pictures of map layers in the paper's style: colour maps, panels with title, legend, scale bar
// and north mark, panels side by side, PNG output. Images are 8-bit BGR cv::Mat.
#ifndef ROVER_BENCH_REPORT_MAP_IMAGE_H_
#define ROVER_BENCH_REPORT_MAP_IMAGE_H_

#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "rover/core/raster.h"

namespace rover::bench {

// ---- colour maps --------------------------------------------------------------------------

// The colour of unknown (NaN) cells in every map: mid grey.
inline const cv::Vec3b kUnknownColor(128, 128, 128);

// Roughness in [0, 1] (clamped): green (0, smooth) through yellow (0.5) to red (1, rough);
// NaN is kUnknownColor.
cv::Vec3b RoughnessColor(float roughness);

// PTA obstacle score in [0, 1]: red (obstacle) when score > threshold, green (drivable)
// otherwise; NaN is kUnknownColor.
inline constexpr double kDefaultPtaThreshold = 0.95;
cv::Vec3b PtaColor(float score, double threshold = kDefaultPtaThreshold);
inline const cv::Vec3b kObstacleColor(40, 40, 210);
inline const cv::Vec3b kDrivableColor(80, 170, 40);

// A perceptual ramp (viridis: dark blue-violet at 0, yellow at 1) for t in [0, 1] (clamped);
// NaN is kUnknownColor.
cv::Vec3b RampColor(float t);

// Ground-truth class colours: smooth green, rough yellow, hazard red, unknown grey.
cv::Vec3b TruthClassColor(float terrain_class);
// A terrain ramp for heights, t in [0, 1] (low dark ochre to high pale sand).
cv::Vec3b ReliefColor(float t);

// One pixel per cell (raster.rows() x raster.cols(), CV_8UC3), row 0 north.
cv::Mat ColorizeRoughness(const rover::Raster& roughness);
cv::Mat ColorizePta(const rover::Raster& scores, double threshold = kDefaultPtaThreshold);

// ---- panels -------------------------------------------------------------------------------

enum class PanelKind {
  kRoughness,   // roughness in [0, 1], colour bar 0 "smooth" .. 1 "rough"
  kPta,         // PTA scores, obstacle / drivable / unknown swatches
  kContinuous,  // any other layer (height, slope, ...) on the perceptual ramp
  kRelief,      // heights in m: shaded relief (hypsometric colours lit from the north-west)
  kTruthClass,  // ground truth classes: 0 smooth, 1 rough, 2 hazard (docs/algorithms.md §8)
};

struct PanelStyle {
  std::string title;  // e.g. "Roughness (Loh et al.)"
  PanelKind kind = PanelKind::kRoughness;
  // kPta: the score above which a cell is an obstacle.
  double pta_threshold = kDefaultPtaThreshold;
  // kContinuous: the values at the two ends of the ramp; NaN = the layer's min / max.
  double min_value = std::numeric_limits<double>::quiet_NaN();
  double max_value = std::numeric_limits<double>::quiet_NaN();
  std::string units;  // kContinuous: shown with the colour bar, e.g. "m" or "deg"
  // The map's long side in pixels is at most this (and, for maps of up to half as many
  // cells, more than half of it): each cell is an integer block of pixels; a map of more
  // cells than this is drawn with one pixel per block of k x k cells (see RenderLayerPanel).
  int max_map_pixels = 900;
};

// Where RenderLayerPanel put things, for callers that annotate panels further (and tests).
struct PanelLayout {
  cv::Rect map;             // the map's pixels (north up), inside a 1 px frame
  int cell_pixels = 1;      // side of the pixel block of one cell (1 when cells_per_pixel > 1)
  int cells_per_pixel = 1;  // side of the block of cells one pixel shows (1 unless huge)
  cv::Rect scale_bar;       // the scale bar's black bar
  double scale_bar_metres = 0.0;
};

// A panel: title on top, the map drawn north up with nearest-neighbour blocks, world x / y
// ticks in metres on its border, a north mark, a legend (roughness colour bar with ticks 0,
// 0.5, 1 labelled smooth / rough; PTA swatches obstacle / drivable / unknown; a continuous
// layer's ramp with its min / max), and a scale bar of a round length (1, 2, 5 x 10^k m),
// on a white background. A map of more cells than style.max_map_pixels on its long side is
// reduced by an integer factor k: a pixel shows the roughest cell / the highest score of its
// k x k cells (so obstacles stay visible), the mean for a continuous layer; unknown only when
// all k x k are. Throws std::invalid_argument on an empty raster, a cell size that is not
// positive, or values whose shape does not match the box.
cv::Mat RenderLayerPanel(const rover::Raster& raster, const PanelStyle& style,
                         PanelLayout* layout = nullptr);

// The white margin around and between panels in SideBySide, in pixels.
inline constexpr int kPanelMargin = 20;

// Panels (8-bit BGR or grey) left to right, top-aligned, on white, kPanelMargin around and
// between them, and the caption (wrapped to the width, '\n' breaks lines) at the bottom. The
// width is the sum of the panel widths plus (panels + 1) * kPanelMargin. Throws
// std::invalid_argument on no panels or a panel that is empty or not 8-bit 1/3-channel.
cv::Mat SideBySide(const std::vector<cv::Mat>& panels, const std::string& caption);

// Writes `image` as PNG under a temporary name beside `path`, renamed over it. Throws
// std::runtime_error on failure (the target is then left untouched).
void WritePng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace rover::bench

#endif  // ROVER_BENCH_REPORT_MAP_IMAGE_H_
