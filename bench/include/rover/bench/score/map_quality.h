// Map quality of a method against the ground truth (docs/algorithms.md §8): ROC AUC of its
// score against hazard, precision / recall / F1 at its own threshold, and the Spearman rank
// correlation of its score with severity.
//
// Exact definitions used (the spec asks to record them):
// - Cells: the cells of the box whose truth is known (truth.hazard and truth.severity not NaN;
//   the ground truth leaves the cells whose wheel window leaves the terrain unknown). A cell
//   whose score is NaN is unknown to the method and excluded from every statistic below;
//   known_fraction = known_cells / cells (NaN when cells = 0).
// - Positive class: truth.hazard >= 0.5 (the raster holds 0 or 1). hazard_cells counts the
//   positives among the known cells.
// - Predicted hazard: score >= threshold (roughness >= 0.5; PTA: its score >= its obstacle
//   threshold). With TP, FP, FN over the known cells: precision = TP / (TP + FP), NaN when no
//   cell is predicted hazard; recall = TP / (TP + FN), NaN when there is no hazard cell;
//   F1 = 2 TP / (2 TP + FP + FN) (the harmonic mean of precision and recall where both are
//   defined; 0 when exactly one side is empty), NaN only when both are empty.
// - AUC: the Mann-Whitney statistic with mid-ranks, AUC = (R+ - n+ (n+ + 1) / 2) / (n+ n-),
//   R+ the sum of the mid-ranks (1-based, ties share the mean of their ranks) of the
//   positives' scores among all known cells. It equals P(s+ > s-) + P(s+ = s-) / 2 over all
//   positive-negative pairs: ties count one half, exactly. NaN when n+ = 0 or n- = 0.
// - ROC: the points (FPR, TPR) for the thresholds "score >= t" at every distinct score, from
//   (0, 0) to (1, 1) in order of decreasing t; the trapezoid area under all of them equals AUC.
//   At most kMaxRocPoints are kept (the first, the last and evenly spaced ones between), for
//   plotting only; empty when AUC is NaN.
// - Spearman: Pearson's correlation of the mid-ranks of score and of truth.severity over the
//   known cells. NaN with fewer than 2 known cells or when either side is constant.
// Scores and truth are compared as the float values of the rasters (no rounding).
#ifndef ROVER_BENCH_SCORE_MAP_QUALITY_H_
#define ROVER_BENCH_SCORE_MAP_QUALITY_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "rover/core/raster.h"
#include "rover/sim/ground_truth.h"

namespace rover::bench {

struct RocCurve {
  std::vector<double> fpr, tpr;  // same length, both non-decreasing, (0, 0) ... (1, 1)
};

inline constexpr int kMaxRocPoints = 201;

struct MapQuality {
  double auc = 0, precision = 0, recall = 0, f1 = 0, spearman = 0, known_fraction = 0;
  int64_t cells = 0;                   // truth known
  int64_t known_cells = 0;             // truth and score known
  int64_t hazard_cells = 0;            // known cells that are hazard
  int64_t predicted_hazard_cells = 0;  // known cells with score >= threshold
  RocCurve roc;
};

// The quality of `score` (a method's map, NaN = unknown) against `truth` as defined above.
// Throws std::invalid_argument unless score, truth.hazard and truth.severity cover the same box
// at the same cell size, or if threshold is NaN.
MapQuality EvaluateMap(const Raster& score, const sim::GroundTruth& truth, double threshold);

// run.json's map_quality: auc, precision, recall, f1, spearman, known_fraction (NaN as null),
// the four counts, the threshold, and the ROC curve as {"fpr": [...], "tpr": [...]} when
// with_roc.
nlohmann::json MapQualityJson(const MapQuality& quality, double threshold, bool with_roc);

// The building blocks, exposed for tests and for other scores. Mid-ranks (1-based) of
// `values`; ties get the mean of the ranks they span. Throws std::invalid_argument on a NaN
// value (in all three).
std::vector<double> MidRanks(const std::vector<double>& values);
// Mann-Whitney AUC of scores against labels (true = positive), as defined above.
double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive);
// Spearman's rank correlation as defined above.
double SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_MAP_QUALITY_H_
