#include "rover/bench/score/map_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace rover::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void CheckSameGrid(const Raster& score, const Raster& layer, const char* name) {
  const CellBox& a = score.box;
  const CellBox& b = layer.box;
  const bool same_box = a.i_min == b.i_min && a.j_min == b.j_min && a.i_max == b.i_max &&
                        a.j_max == b.j_max;
  const bool same_cell = std::abs(score.cell_size - layer.cell_size) <=
                         1e-9 * std::max(std::abs(score.cell_size), std::abs(layer.cell_size));
  const bool same_shape = score.values.rows() == layer.values.rows() &&
                          score.values.cols() == layer.values.cols() &&
                          score.values.rows() == a.rows() && score.values.cols() == a.cols();
  if (!same_box || !same_cell || !same_shape) {
    std::ostringstream m;
    m << "EvaluateMap: the score raster (cells [" << a.i_min << ", " << a.i_max << ") x ["
      << a.j_min << ", " << a.j_max << ") of " << score.cell_size << " m, "
      << score.values.rows() << " x " << score.values.cols() << " values) and " << name
      << " (cells [" << b.i_min << ", " << b.i_max << ") x [" << b.j_min << ", " << b.j_max
      << ") of " << layer.cell_size << " m, " << layer.values.rows() << " x "
      << layer.values.cols() << " values) must cover the same box at the same cell size";
    throw std::invalid_argument(m.str());
  }
}

double Ratio(int64_t a, int64_t b) {
  return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : kNaN;
}

// The full ROC of the definition in the header, then thinned to kMaxRocPoints.
RocCurve Roc(const std::vector<double>& scores, const std::vector<bool>& positive,
             int64_t n_pos, int64_t n_neg) {
  RocCurve roc;
  if (n_pos == 0 || n_neg == 0) return roc;
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  roc.fpr.push_back(0.0);
  roc.tpr.push_back(0.0);
  int64_t tp = 0, fp = 0;
  for (size_t k = 0; k < order.size();) {
    const double s = scores[order[k]];
    for (; k < order.size() && scores[order[k]] == s; ++k) positive[order[k]] ? ++tp : ++fp;
    roc.fpr.push_back(static_cast<double>(fp) / static_cast<double>(n_neg));
    roc.tpr.push_back(static_cast<double>(tp) / static_cast<double>(n_pos));
  }
  const size_t n = roc.fpr.size();
  if (n > static_cast<size_t>(kMaxRocPoints)) {
    RocCurve thin;
    for (int k = 0; k < kMaxRocPoints; ++k) {
      const size_t at = static_cast<size_t>(std::llround(static_cast<double>(k) *
                                                         static_cast<double>(n - 1) /
                                                         (kMaxRocPoints - 1)));
      thin.fpr.push_back(roc.fpr[at]);
      thin.tpr.push_back(roc.tpr[at]);
    }
    roc = std::move(thin);
  }
  return roc;
}

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

std::vector<double> MidRanks(const std::vector<double>& values) {
  for (size_t k = 0; k < values.size(); ++k) {
    if (std::isnan(values[k])) {
      throw std::invalid_argument("MidRanks: values[" + std::to_string(k) +
                                  "] is NaN (leave unknown cells out before ranking)");
    }
  }
  std::vector<size_t> order(values.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (size_t k = 0; k < order.size();) {
    size_t end = k;
    while (end < order.size() && values[order[end]] == values[order[k]]) ++end;
    // Ranks k + 1 ... end share their mean.
    const double mid = 0.5 * static_cast<double>(k + 1 + end);
    for (size_t m = k; m < end; ++m) ranks[order[m]] = mid;
    k = end;
  }
  return ranks;
}

double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive) {
  if (scores.size() != positive.size()) {
    throw std::invalid_argument("RocAuc: " + std::to_string(scores.size()) + " scores but " +
                                std::to_string(positive.size()) + " labels");
  }
  const std::vector<double> ranks = MidRanks(scores);
  double rank_sum = 0;
  int64_t n_pos = 0;
  for (size_t k = 0; k < ranks.size(); ++k) {
    if (positive[k]) rank_sum += ranks[k], ++n_pos;
  }
  const int64_t n_neg = static_cast<int64_t>(scores.size()) - n_pos;
  if (n_pos == 0 || n_neg == 0) return kNaN;
  const double np = static_cast<double>(n_pos), nn = static_cast<double>(n_neg);
  return (rank_sum - 0.5 * np * (np + 1.0)) / (np * nn);
}

double SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    throw std::invalid_argument("SpearmanCorrelation: " + std::to_string(a.size()) + " and " +
                                std::to_string(b.size()) + " values");
  }
  if (a.size() < 2) return kNaN;
  const std::vector<double> ra = MidRanks(a), rb = MidRanks(b);
  // Both rank vectors have mean (n + 1) / 2.
  const double mean = 0.5 * static_cast<double>(a.size() + 1);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t k = 0; k < ra.size(); ++k) {
    const double da = ra[k] - mean, db = rb[k] - mean;
    sab += da * db, saa += da * da, sbb += db * db;
  }
  if (saa == 0.0 || sbb == 0.0) return kNaN;
  return sab / std::sqrt(saa * sbb);
}

MapQuality EvaluateMap(const Raster& score, const sim::GroundTruth& truth, double threshold) {
  if (std::isnan(threshold)) throw std::invalid_argument("EvaluateMap: threshold is NaN");
  CheckSameGrid(score, truth.hazard, "truth.hazard");
  CheckSameGrid(score, truth.severity, "truth.severity");

  MapQuality q;
  std::vector<double> scores, severities;
  std::vector<bool> positive;
  int64_t tp = 0, fp = 0, fn = 0;
  for (int64_t row = 0; row < score.values.rows(); ++row) {
    for (int64_t col = 0; col < score.values.cols(); ++col) {
      const float h = truth.hazard.values(row, col), sev = truth.severity.values(row, col);
      if (std::isnan(h) || std::isnan(sev)) continue;
      ++q.cells;
      const float s = score.values(row, col);
      if (std::isnan(s)) continue;
      const bool is_hazard = h >= 0.5f;
      const bool predicted = static_cast<double>(s) >= threshold;
      tp += is_hazard && predicted;
      fp += !is_hazard && predicted;
      fn += is_hazard && !predicted;
      scores.push_back(s);
      severities.push_back(sev);
      positive.push_back(is_hazard);
    }
  }
  q.known_cells = static_cast<int64_t>(scores.size());
  q.hazard_cells = tp + fn;
  q.predicted_hazard_cells = tp + fp;
  q.known_fraction = Ratio(q.known_cells, q.cells);
  q.precision = Ratio(tp, tp + fp);
  q.recall = Ratio(tp, tp + fn);
  q.f1 = Ratio(2 * tp, 2 * tp + fp + fn);
  q.auc = RocAuc(scores, positive);
  q.spearman = SpearmanCorrelation(scores, severities);
  q.roc = Roc(scores, positive, q.hazard_cells, q.known_cells - q.hazard_cells);
  return q;
}

nlohmann::json MapQualityJson(const MapQuality& q, double threshold, bool with_roc) {
  nlohmann::json j = {{"auc", NumberOrNull(q.auc)},
                      {"precision", NumberOrNull(q.precision)},
                      {"recall", NumberOrNull(q.recall)},
                      {"f1", NumberOrNull(q.f1)},
                      {"spearman", NumberOrNull(q.spearman)},
                      {"known_fraction", NumberOrNull(q.known_fraction)},
                      {"threshold", NumberOrNull(threshold)},
                      {"cells", q.cells},
                      {"known_cells", q.known_cells},
                      {"hazard_cells", q.hazard_cells},
                      {"predicted_hazard_cells", q.predicted_hazard_cells}};
  if (with_roc) j["roc"] = {{"fpr", q.roc.fpr}, {"tpr", q.roc.tpr}};
  return j;
}

}  // namespace rover::bench
