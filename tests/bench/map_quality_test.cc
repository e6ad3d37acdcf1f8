// Map quality (rover/bench/score/map_quality.h) against brute-force oracles: AUC as the all-pairs
// win rate with ties counted one half, Spearman from ranks counted directly and from the
// closed form without ties, and hand-made maps whose answers are known.
#include "rover/bench/score/map_quality.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rover::bench {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// All positive-negative pairs: 1 when the positive scores higher, 1/2 on a tie.
double AllPairsAuc(const std::vector<double>& s, const std::vector<bool>& pos) {
  double wins = 0;
  int64_t pairs = 0;
  for (size_t a = 0; a < s.size(); ++a) {
    if (!pos[a]) continue;
    for (size_t b = 0; b < s.size(); ++b) {
      if (pos[b]) continue;
      ++pairs;
      wins += s[a] > s[b] ? 1.0 : s[a] == s[b] ? 0.5 : 0.0;
    }
  }
  return pairs ? wins / static_cast<double>(pairs) : std::nan("");
}

// Mid-rank by counting: (values below) + (values equal, itself included, + 1) / 2.
std::vector<double> CountedRanks(const std::vector<double>& v) {
  std::vector<double> r(v.size());
  for (size_t k = 0; k < v.size(); ++k) {
    int64_t below = 0, equal = 0;
    for (double w : v) below += w < v[k], equal += w == v[k];
    r[k] = static_cast<double>(below) + 0.5 * static_cast<double>(equal + 1);
  }
  return r;
}

double Pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t k = 0; k < a.size(); ++k) ma += a[k] / n, mb += b[k] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    sab += (a[k] - ma) * (b[k] - mb), saa += (a[k] - ma) * (a[k] - ma),
        sbb += (b[k] - mb) * (b[k] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// A ground truth over a rows x cols box whose hazard and severity are the given values,
// row-major; the other layers are left empty (EvaluateMap reads only these two).
sim::GroundTruth Truth(int rows, int cols, const std::vector<float>& hazard,
                       const std::vector<float>& severity, double cell = 0.2) {
  sim::GroundTruth t;
  const CellBox box{-3, 5, -3 + cols, 5 + rows};
  t.hazard = Raster::Unknown(box, cell);
  t.severity = Raster::Unknown(box, cell);
  for (int k = 0; k < rows * cols; ++k) {
    t.hazard.values(k / cols, k % cols) = hazard[k];
    t.severity.values(k / cols, k % cols) = severity[k];
  }
  return t;
}

Raster Score(const sim::GroundTruth& t, const std::vector<float>& values) {
  Raster r = Raster::Unknown(t.hazard.box, t.hazard.cell_size);
  for (int64_t k = 0; k < r.rows() * r.cols(); ++k) {
    r.values(k / r.cols(), k % r.cols()) = values[k];
  }
  return r;
}

double TrapezoidArea(const RocCurve& roc) {
  double area = 0;
  for (size_t k = 1; k < roc.fpr.size(); ++k) {
    area += (roc.fpr[k] - roc.fpr[k - 1]) * 0.5 * (roc.tpr[k] + roc.tpr[k - 1]);
  }
  return area;
}

TEST(MapQualityTest, AucEqualsAllPairsWinRateOnRandomMapsWithTies) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 30; ++trial) {
    const int rows = 7 + trial % 5, cols = 9 + trial % 3, n = rows * cols;
    const int levels = 1 + trial % 6;  // few distinct scores: many ties
    std::uniform_int_distribution<int> level(0, levels);
    std::bernoulli_distribution unknown(0.2), hazard(0.1 + 0.03 * (trial % 10));
    std::vector<float> h(n), sev(n), s(n);
    std::vector<double> known_s;
    std::vector<bool> known_h;
    for (int k = 0; k < n; ++k) {
      h[k] = hazard(rng) ? 1.0f : 0.0f;
      sev[k] = static_cast<float>(level(rng));
      s[k] = unknown(rng) ? kNaN : static_cast<float>(level(rng)) / static_cast<float>(levels);
      if (k % 13 == 5) h[k] = sev[k] = kNaN;  // truth unknown too
      if (!std::isnan(s[k]) && !std::isnan(h[k])) {
        known_s.push_back(s[k]);
        known_h.push_back(h[k] > 0.5f);
      }
    }
    const sim::GroundTruth t = Truth(rows, cols, h, sev);
    const MapQuality q = EvaluateMap(Score(t, s), t, 0.5);
    const double oracle = AllPairsAuc(known_s, known_h);
    ASSERT_FALSE(std::isnan(oracle)) << trial;
    EXPECT_NEAR(q.auc, oracle, 1e-12) << trial;
    EXPECT_NEAR(RocAuc(known_s, known_h), oracle, 1e-12) << trial;
    // Few distinct scores: the ROC is not thinned and its area is the AUC.
    EXPECT_NEAR(TrapezoidArea(q.roc), oracle, 1e-12) << trial;
    EXPECT_EQ(q.roc.fpr.front(), 0.0);
    EXPECT_EQ(q.roc.tpr.front(), 0.0);
    EXPECT_EQ(q.roc.fpr.back(), 1.0);
    EXPECT_EQ(q.roc.tpr.back(), 1.0);
    EXPECT_EQ(q.known_cells, static_cast<int64_t>(known_s.size()));
  }
}

TEST(MapQualityTest, RocIsThinnedToAtMostKMaxRocPointsAndStaysMonotone) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int rows = 40, cols = 50, n = rows * cols;
  std::vector<float> h(n), sev(n, 0.0f), s(n);
  for (int k = 0; k < n; ++k) {
    h[k] = k % 4 == 0 ? 1.0f : 0.0f;
    s[k] = static_cast<float>(noise(rng) + h[k]);  // distinct scores: 2001 ROC points
  }
  const sim::GroundTruth t = Truth(rows, cols, h, sev);
  const MapQuality q = EvaluateMap(Score(t, s), t, 0.5);
  ASSERT_EQ(q.roc.fpr.size(), static_cast<size_t>(kMaxRocPoints));
  ASSERT_EQ(q.roc.tpr.size(), q.roc.fpr.size());
  EXPECT_EQ(q.roc.fpr.front(), 0.0);
  EXPECT_EQ(q.roc.tpr.back(), 1.0);
  EXPECT_EQ(q.roc.fpr.back(), 1.0);
  for (size_t k = 1; k < q.roc.fpr.size(); ++k) {
    EXPECT_GE(q.roc.fpr[k], q.roc.fpr[k - 1]);
    EXPECT_GE(q.roc.tpr[k], q.roc.tpr[k - 1]);
  }
  // A fine thinning of the curve still integrates close to the exact AUC.
  EXPECT_NEAR(TrapezoidArea(q.roc), q.auc, 5e-3);
  EXPECT_GT(q.auc, 0.7);  // means one standard deviation apart: about 0.76
  EXPECT_LT(q.auc, 0.82);
}

TEST(MapQualityTest, SpearmanHandCases) {
  EXPECT_DOUBLE_EQ(SpearmanCorrelation({1, 2, 3}, {10, 20, 30}), 1.0);
  EXPECT_DOUBLE_EQ(SpearmanCorrelation({1, 2, 3}, {3, 2, 1}), -1.0);
  EXPECT_DOUBLE_EQ(SpearmanCorrelation({1, 5, 100}, {0.1, 0.2, 0.3}), 1.0);  // ranks only
  // Ties: ranks (1, 2.5, 2.5, 4) and (1, 3, 2, 4) about 2.5: 4.5 / sqrt(4.5 * 5).
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 2, 3}, {1, 3, 2, 4}), 4.5 / std::sqrt(22.5), 1e-15);
  // No ties: 1 - 6 sum d^2 / (n (n^2 - 1)); d = (0, -2, 1, 1, 0): 1 - 36 / 120.
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 3, 4, 5}, {1, 4, 2, 3, 5}), 0.7, 1e-15);
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 1, 1}, {1, 2, 3})));  // constant side
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1}, {2})));
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({}, {})));
  EXPECT_THAT(MidRanks({3, 1, 3, 2, 3}), ::testing::ElementsAre(4, 1, 4, 2, 4));
  EXPECT_THROW(MidRanks({1, std::nan("")}), std::invalid_argument);
}

TEST(MapQualityTest, SpearmanMatchesDirectFormulasOnRandomData) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 5 + 7 * trial;
    std::vector<double> a(n), b(n), ta(n), tb(n);
    for (int k = 0; k < n; ++k) {
      a[k] = u(rng);
      b[k] = a[k] + 0.5 * u(rng);
      ta[k] = std::floor(4 * a[k]);  // tied versions
      tb[k] = std::floor(5 * b[k]);
    }
    // Without ties: the textbook closed form.
    double d2 = 0;
    const std::vector<double> ra = CountedRanks(a), rb = CountedRanks(b);
    for (int k = 0; k < n; ++k) d2 += (ra[k] - rb[k]) * (ra[k] - rb[k]);
    const double closed = 1.0 - 6.0 * d2 / (static_cast<double>(n) * (n * n - 1.0));
    EXPECT_NEAR(SpearmanCorrelation(a, b), closed, 1e-12) << trial;
    // With ties: Pearson of ranks counted directly.
    EXPECT_NEAR(SpearmanCorrelation(ta, tb), Pearson(CountedRanks(ta), CountedRanks(tb)), 1e-12)
        << trial;
  }
}

TEST(MapQualityTest, SpearmanOfTheMapUsesSeverityOverKnownCells) {
  // 2 x 3: severity 0.1 .. 0.6; score rises with severity except one unknown cell and one
  // whose score would spoil the order (left unknown in the second map).
  const sim::GroundTruth t =
      Truth(2, 3, {0, 0, 0, 1, 1, 1}, {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f});
  const MapQuality q = EvaluateMap(Score(t, {0.0f, kNaN, 0.2f, 0.9f, 0.95f, 0.99f}), t, 0.5);
  EXPECT_DOUBLE_EQ(q.spearman, 1.0);
  const MapQuality r = EvaluateMap(Score(t, {0.99f, kNaN, 0.2f, 0.9f, 0.95f, 0.0f}), t, 0.5);
  EXPECT_NEAR(r.spearman, SpearmanCorrelation({0.99, 0.2, 0.9, 0.95, 0.0}, {0.1, 0.3, 0.4, 0.5, 0.6}),
              1e-15);
  EXPECT_LT(r.spearman, 0.0);
}

TEST(MapQualityTest, PerfectInvertedAndConstantScores) {
  const std::vector<float> h = {1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0};
  const std::vector<float> sev = {2, 0.1f, 0.2f, 3, 0.3f, 0, 0.5f, 1.5f, 0.4f, 0.6f, 0.7f, 0.8f};
  const sim::GroundTruth t = Truth(3, 4, h, sev);
  std::vector<float> perfect(12), inverted(12), constant(12, 0.7f);
  for (int k = 0; k < 12; ++k) {
    perfect[k] = h[k] ? 0.6f + 0.1f * (k % 3) : 0.4f * (k % 3) / 3.0f;
    inverted[k] = 1.0f - perfect[k];
  }
  const MapQuality p = EvaluateMap(Score(t, perfect), t, 0.5);
  EXPECT_EQ(p.auc, 1.0);
  EXPECT_EQ(p.precision, 1.0);
  EXPECT_EQ(p.recall, 1.0);
  EXPECT_EQ(p.f1, 1.0);
  EXPECT_EQ(p.cells, 12);
  EXPECT_EQ(p.known_cells, 12);
  EXPECT_EQ(p.known_fraction, 1.0);
  EXPECT_EQ(p.hazard_cells, 3);
  EXPECT_EQ(p.predicted_hazard_cells, 3);

  const MapQuality i = EvaluateMap(Score(t, inverted), t, 0.5);
  EXPECT_EQ(i.auc, 0.0);
  EXPECT_EQ(i.precision, 0.0);  // 9 predicted, none a hazard
  EXPECT_EQ(i.recall, 0.0);
  EXPECT_EQ(i.f1, 0.0);
  EXPECT_EQ(i.predicted_hazard_cells, 9);

  const MapQuality c = EvaluateMap(Score(t, constant), t, 0.5);
  EXPECT_EQ(c.auc, 0.5);
  EXPECT_TRUE(std::isnan(c.spearman));
  EXPECT_DOUBLE_EQ(c.precision, 3.0 / 12.0);
  EXPECT_EQ(c.recall, 1.0);
  EXPECT_DOUBLE_EQ(c.f1, 2.0 * 3 / (2.0 * 3 + 9));
  EXPECT_THAT(c.roc.fpr, ::testing::ElementsAre(0.0, 1.0));
  EXPECT_THAT(c.roc.tpr, ::testing::ElementsAre(0.0, 1.0));

  // Nothing predicted: precision undefined, recall 0, F1 0.
  const MapQuality none = EvaluateMap(Score(t, constant), t, 0.71);
  EXPECT_TRUE(std::isnan(none.precision));
  EXPECT_EQ(none.recall, 0.0);
  EXPECT_EQ(none.f1, 0.0);
  // The threshold is inclusive: score >= threshold.
  EXPECT_EQ(EvaluateMap(Score(t, constant), t, 0.7f).predicted_hazard_cells, 12);
}

TEST(MapQualityTest, PrecisionRecallCountsOnAHandMap) {
  // hazard:  1 1 0 0 0 | 1 0 0 0 0; scores with the threshold 0.5: TP 2, FN 1, FP 1, TN 6.
  const std::vector<float> h = {1, 1, 0, 0, 0, 1, 0, 0, 0, 0};
  const sim::GroundTruth t = Truth(2, 5, h, std::vector<float>(10, 0.0f));
  const MapQuality q =
      EvaluateMap(Score(t, {0.9f, 0.5f, 0.6f, 0.1f, 0.0f, 0.3f, 0.2f, 0.1f, 0.4f, 0.0f}), t, 0.5);
  EXPECT_DOUBLE_EQ(q.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(q.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(q.f1, 2.0 / 3.0);
  EXPECT_TRUE(std::isnan(q.spearman));  // severity constant
}

TEST(MapQualityTest, AllUnknownAndOneClassAreUndefinedAndNullInJson) {
  const sim::GroundTruth t = Truth(2, 2, {1, 0, 0, 0}, {1, 0, 0, 0});
  const MapQuality q = EvaluateMap(Score(t, {kNaN, kNaN, kNaN, kNaN}), t, 0.5);
  EXPECT_EQ(q.cells, 4);
  EXPECT_EQ(q.known_cells, 0);
  EXPECT_EQ(q.known_fraction, 0.0);
  EXPECT_TRUE(std::isnan(q.auc));
  EXPECT_TRUE(std::isnan(q.precision));
  EXPECT_TRUE(std::isnan(q.recall));
  EXPECT_TRUE(std::isnan(q.f1));
  EXPECT_TRUE(std::isnan(q.spearman));
  EXPECT_TRUE(q.roc.fpr.empty());
  const nlohmann::json j = MapQualityJson(q, 0.5, true);
  for (const char* key : {"auc", "precision", "recall", "f1", "spearman"}) {
    EXPECT_TRUE(j.at(key).is_null()) << key;
  }
  EXPECT_EQ(j.at("known_fraction"), 0.0);
  EXPECT_EQ(j.at("cells"), 4);
  EXPECT_TRUE(j.at("roc").at("fpr").empty());

  // Only the hazard cell known: one class, AUC undefined; precision and recall are 1.
  const MapQuality one = EvaluateMap(Score(t, {0.8f, kNaN, kNaN, kNaN}), t, 0.5);
  EXPECT_TRUE(std::isnan(one.auc));
  EXPECT_EQ(one.known_fraction, 0.25);
  EXPECT_EQ(one.precision, 1.0);
  EXPECT_EQ(one.recall, 1.0);
  EXPECT_FALSE(MapQualityJson(one, 0.5, false).contains("roc"));

  // Truth unknown everywhere: no cells at all.
  const sim::GroundTruth none = Truth(1, 2, {kNaN, kNaN}, {kNaN, kNaN});
  const MapQuality z = EvaluateMap(Score(none, {0.1f, 0.2f}), none, 0.5);
  EXPECT_EQ(z.cells, 0);
  EXPECT_TRUE(std::isnan(z.known_fraction));
  EXPECT_TRUE(MapQualityJson(z, 0.5, false).at("known_fraction").is_null());
}

TEST(MapQualityTest, RejectsAScoreOnAnotherGrid) {
  const sim::GroundTruth t = Truth(2, 3, std::vector<float>(6, 0.0f), std::vector<float>(6, 0.0f));
  Raster shifted = Score(t, std::vector<float>(6, 0.0f));
  shifted.box.i_min += 1;
  shifted.box.i_max += 1;
  EXPECT_THROW(EvaluateMap(shifted, t, 0.5), std::invalid_argument);
  Raster coarse = Score(t, std::vector<float>(6, 0.0f));
  coarse.cell_size = 0.25;
  EXPECT_THROW(EvaluateMap(coarse, t, 0.5), std::invalid_argument);
  EXPECT_THROW(EvaluateMap(Score(t, std::vector<float>(6, 0.0f)), t, std::nan("")),
               std::invalid_argument);
  EXPECT_NO_THROW(EvaluateMap(Score(t, std::vector<float>(6, 0.0f)), t, 0.5));
}

}  // namespace
}  // namespace rover::bench
