// Line plots drawn with OpenCV for the run reports: the methods' ROC curves against the ground
// truth and x-y plots such as speed along the run (title, axes with ticks and labels, a light
// grid, a legend). Images are 8-bit BGR cv::Mat on white.
#ifndef ROVER_BENCH_REPORT_PLOTS_H_
#define ROVER_BENCH_REPORT_PLOTS_H_

#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace rover::bench {

struct PlotSeries {
  std::string label;      // the legend's text, e.g. "roughness (AUC 0.93)"
  std::vector<double> x;  // as many as y; a non-finite x or y breaks the line there
  std::vector<double> y;
  cv::Scalar color;  // BGR
  bool dashed = false;
  int thickness = 2;  // px
};

// Where a plot put its axes, for callers that annotate it further (and tests).
struct PlotLayout {
  // The plot area, inside its 1 px frame: x_min is at its left column, x_max at its right
  // column, y_min at its bottom row and y_max at its top row.
  cv::Rect axes;
  double x_min = 0.0, x_max = 1.0, y_min = 0.0, y_max = 1.0;
  cv::Rect legend;  // the legend's box
};

// Data -> pixel of a plot, in OpenCV's convention (pixel centres at integer coordinates): the
// pixel holding the point is (lround(x), lround(y)).
cv::Point2d PlotToPixel(const PlotLayout& layout, double x, double y);

// The axes' ranges of RenderLinePlot; NaN = from the data, widened to a multiple of the ticks.
struct PlotRange {
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
};

// ROC: x = false-positive rate, y = true-positive rate, both on [0, 1] with square axes, the
// chance diagonal dashed grey, each curve labelled by its series' label (the caller puts the
// AUC in it, e.g. "roughness (AUC 0.93)"), the legend in the lower right of the axes. Throws
// std::invalid_argument on no curves, a curve without points, x and y of different sizes, or
// a finite value outside [0, 1].
cv::Mat RenderRocPlot(const std::vector<PlotSeries>& curves, const std::string& title,
                      PlotLayout* layout = nullptr);

// A generic x-y line plot (e.g. speed vs distance along the run for each method, commanded
// dashed and actual solid): axes from `range` or the data, the units in the axis labels (e.g.
// "distance [m]"), the legend right of the axes. Throws std::invalid_argument on no series, x
// and y of different sizes, no finite point at all, or a given range that is empty.
cv::Mat RenderLinePlot(const std::vector<PlotSeries>& series, const std::string& title,
                       const std::string& x_label, const std::string& y_label,
                       const PlotRange& range = {}, PlotLayout* layout = nullptr);

// A fixed colour per method for all pictures, by its place in the registry (roughness blue,
// pta orange, blind grey, oracle green, roughness_hazard red, gestalt purple, ...); a name
// that is not a registered method dark purple.
cv::Scalar MethodColor(const std::string& method);

}  // namespace rover::bench

#endif  // ROVER_BENCH_REPORT_PLOTS_H_
