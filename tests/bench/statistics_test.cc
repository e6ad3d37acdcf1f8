// Statistics over seeds (rover/bench/score/statistics.h), each checked against an independent answer:
// published values, closed forms evaluated here, or brute-force enumeration done in the test.
#include "rover/bench/score/statistics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace rover::bench {
namespace {

using nlohmann::json;

// The type 7 quantile, written out again for the tests.
double Type7(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * p;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - std::floor(h)) * (v[hi] - v[lo]);
}

double PlainMedian(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// All n^n resamples of `values` (as lists of values), by counting in base n.
std::vector<std::vector<double>> AllResamples(const std::vector<double>& values) {
  const size_t n = values.size();
  size_t total = 1;
  for (size_t k = 0; k < n; ++k) total *= n;
  std::vector<std::vector<double>> out;
  for (size_t code = 0; code < total; ++code) {
    std::vector<double> r;
    size_t c = code;
    for (size_t k = 0; k < n; ++k, c /= n) r.push_back(values[c % n]);
    out.push_back(r);
  }
  return out;
}

double Average(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

TEST(StatisticsWilson, MatchesTheClosedFormAndHandComputedValues) {
  // Hand-computed values (z = 1.96): k=0,n=10 -> [0, 0.2775]; 10/10 -> [0.7225, 1];
  // 5/10 -> [0.2366, 0.7634].
  Interval i = WilsonInterval(0, 10);
  EXPECT_NEAR(i.lo, 0.0, 1e-12);
  EXPECT_NEAR(i.hi, 0.2775, 5e-5);
  i = WilsonInterval(10, 10);
  EXPECT_NEAR(i.lo, 0.7225, 5e-5);
  EXPECT_NEAR(i.hi, 1.0, 1e-12);
  i = WilsonInterval(5, 10);
  EXPECT_NEAR(i.lo, 0.2366, 5e-5);
  EXPECT_NEAR(i.hi, 0.7634, 5e-5);
  // The textbook form (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n) for 18 / 20:
  // 0.69897, 0.97213 (evaluated separately).
  i = WilsonInterval(18, 20);
  EXPECT_NEAR(i.lo, 0.6989663547715128, 1e-12);
  EXPECT_NEAR(i.hi, 0.9721335187862319, 1e-12);
  i = WilsonInterval(0, 0);
  EXPECT_TRUE(std::isnan(i.lo) && std::isnan(i.hi));
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(-1, 2), std::invalid_argument);
}

TEST(StatisticsPrng, SplitMix64MatchesItsReferenceOutputAndIndexDrawsAreUniform) {
  SplitMix64 rng(0);
  // The reference implementation's first outputs from state 0.
  EXPECT_EQ(rng.Next(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(rng.Next(), 0x6E789E6AA1B965F4ULL);
  // Index draws stay in range and are close to uniform (each count within 5 sigma).
  SplitMix64 r2(42);
  std::vector<int> counts(7, 0);
  const int draws = 70000;
  for (int k = 0; k < draws; ++k) {
    const uint64_t x = UniformIndex(r2, 7);
    ASSERT_LT(x, 7u);
    ++counts[x];
  }
  const double expected = draws / 7.0, sigma = std::sqrt(draws * (1.0 / 7) * (6.0 / 7));
  for (int c : counts) EXPECT_NEAR(c, expected, 5 * sigma);
  // A range just above 2^63 rejects almost half of the draws and still returns in range.
  const uint64_t big = (uint64_t{1} << 63) + 12345;
  for (int k = 0; k < 100; ++k) EXPECT_LT(UniformIndex(r2, big), big);
  EXPECT_EQ(UniformIndex(r2, 1), 0u);
  EXPECT_THROW(UniformIndex(r2, 0), std::invalid_argument);
  // FNV-1a 64 of "a" (published test vector).
  EXPECT_EQ(Fnv1a64("a"), 0xAF63DC4C8601EC8CULL);
  EXPECT_EQ(Fnv1a64(""), 0xCBF29CE484222325ULL);
  EXPECT_NE(BootstrapSeed("a"), BootstrapSeed("b"));
}

TEST(StatisticsQuantile, IsType7) {
  // numpy.percentile([1, 2, 3, 4], 25) = 1.75, 97.5 -> 3.925.
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4}, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4}, 0.975), 3.925);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4}, 1.0), 4);
  EXPECT_DOUBLE_EQ(Quantile({5}, 0.025), 5);
  EXPECT_DOUBLE_EQ(Median({3, 1, 2, 10}), 2.5);
  EXPECT_DOUBLE_EQ(Median({3, 1, 2}), 2);
  EXPECT_TRUE(std::isnan(Median({})));
  EXPECT_DOUBLE_EQ(SampleSd({2, 4, 4, 4, 5, 5, 7, 9}), std::sqrt(32.0 / 7));
}

TEST(StatisticsBootstrap, SmallSamplesAreEnumeratedExactly) {
  for (const std::vector<double>& values :
       {std::vector<double>{1, 2, 7}, std::vector<double>{3, 1, 4, 10}}) {
    std::vector<double> means, medians;
    for (const auto& r : AllResamples(values)) {
      means.push_back(Average(r));
      medians.push_back(PlainMedian(r));
    }
    const BootstrapResult b = Bootstrap(values, "test");
    EXPECT_TRUE(b.exact);
    EXPECT_EQ(b.resamples, static_cast<int64_t>(means.size()));
    EXPECT_EQ(b.n, static_cast<int64_t>(values.size()));
    EXPECT_DOUBLE_EQ(b.mean, Average(values));
    EXPECT_DOUBLE_EQ(b.median, PlainMedian(values));
    EXPECT_NEAR(b.mean_ci.lo, Type7(means, 0.025), 1e-12);
    EXPECT_NEAR(b.mean_ci.hi, Type7(means, 0.975), 1e-12);
    EXPECT_NEAR(b.median_ci.lo, Type7(medians, 0.025), 1e-12);
    EXPECT_NEAR(b.median_ci.hi, Type7(medians, 0.975), 1e-12);
    // The label does not matter when nothing is random.
    const BootstrapResult other = Bootstrap(values, "another label");
    EXPECT_EQ(other.mean_ci.lo, b.mean_ci.lo);
    EXPECT_EQ(other.median_ci.hi, b.median_ci.hi);
  }
  // n = 3, {1, 2, 7}: the smallest resample mean is 1 (all ones, 1 of 27), the largest 7.
  const BootstrapResult b = Bootstrap({1, 2, 7}, "x");
  EXPECT_GE(b.mean_ci.lo, 1);
  EXPECT_LE(b.mean_ci.hi, 7);
  // 6^6 > 10000: random.
  EXPECT_FALSE(Bootstrap({1, 2, 3, 4, 5, 6}, "x").exact);
  EXPECT_TRUE(Bootstrap({1, 2, 3, 4, 5}, "x").exact);
}

TEST(StatisticsBootstrap, EmptyAndSingleSamples) {
  const BootstrapResult e = Bootstrap({}, "x");
  EXPECT_EQ(e.n, 0);
  EXPECT_TRUE(std::isnan(e.mean) && std::isnan(e.mean_ci.lo) && std::isnan(e.median_ci.hi));
  const BootstrapResult one = Bootstrap({4.5}, "x");
  EXPECT_EQ(one.mean_ci.lo, 4.5);
  EXPECT_EQ(one.mean_ci.hi, 4.5);
  EXPECT_EQ(one.median, 4.5);
}

TEST(StatisticsBootstrap, StratifiedResamplesEachStratumWithItsOwnSize) {
  const std::vector<double> s1 = {1, 5}, s2 = {2, 3, 9};
  // Independent enumeration: every resample of s1 (4) with every resample of s2 (27).
  std::vector<double> means, medians;
  for (const auto& r1 : AllResamples(s1)) {
    for (const auto& r2 : AllResamples(s2)) {
      std::vector<double> all = r1;
      all.insert(all.end(), r2.begin(), r2.end());
      means.push_back(Average(all));
      medians.push_back(PlainMedian(all));
    }
  }
  ASSERT_EQ(means.size(), 108u);
  const BootstrapResult b = StratifiedBootstrap({s1, s2}, "x");
  EXPECT_TRUE(b.exact);
  EXPECT_EQ(b.resamples, 108);
  EXPECT_DOUBLE_EQ(b.mean, 4);
  EXPECT_DOUBLE_EQ(b.median, 3);
  EXPECT_NEAR(b.mean_ci.lo, Type7(means, 0.025), 1e-12);
  EXPECT_NEAR(b.mean_ci.hi, Type7(means, 0.975), 1e-12);
  EXPECT_NEAR(b.median_ci.lo, Type7(medians, 0.025), 1e-12);
  EXPECT_NEAR(b.median_ci.hi, Type7(medians, 0.975), 1e-12);
  // Hand-checked ends (enumeration in Python): stratified mean [1.8, 6.33], median [2, 9];
  // the unstratified bootstrap of the pooled five values (5^5 = 3125 resamples, which may put
  // any value in any place) is wider: mean [1.8, 6.6], median [1, 9].
  EXPECT_NEAR(b.mean_ci.hi, 6.33, 1e-12);
  EXPECT_EQ(b.median_ci.lo, 2);
  const BootstrapResult flat = Bootstrap({1, 5, 2, 3, 9}, "x");
  EXPECT_EQ(flat.resamples, 3125);
  EXPECT_NEAR(flat.mean_ci.hi, 6.6, 1e-12);
  EXPECT_EQ(flat.median_ci.lo, 1);
}

TEST(StatisticsBootstrap, LargeNormalSampleGivesTheNormalInterval) {
  std::mt19937_64 gen(7);
  std::normal_distribution<double> normal(10.0, 2.0);
  std::vector<double> x(400);
  for (double& v : x) v = normal(gen);
  const double mean = Average(x), se = SampleSd(x) / std::sqrt(400.0);
  const BootstrapResult b = Bootstrap(x, "normal");
  EXPECT_FALSE(b.exact);
  EXPECT_EQ(b.resamples, kBootstrapResamples);
  // Monte Carlo error of each end is about 0.03 se; allow 0.1 se.
  EXPECT_NEAR(b.mean_ci.lo, mean - 1.96 * se, 0.1 * se);
  EXPECT_NEAR(b.mean_ci.hi, mean + 1.96 * se, 0.1 * se);
  // The median's interval is wider (efficiency 2 / pi: se * sqrt(pi / 2) ~ 1.25 se).
  EXPECT_GT(b.median_ci.hi - b.median_ci.lo, b.mean_ci.hi - b.mean_ci.lo);
  // Deterministic: same label, same interval bit for bit; another label, another draw.
  const BootstrapResult again = Bootstrap(x, "normal");
  EXPECT_EQ(again.mean_ci.lo, b.mean_ci.lo);
  EXPECT_EQ(again.median_ci.hi, b.median_ci.hi);
  EXPECT_NE(Bootstrap(x, "other").mean_ci.lo, b.mean_ci.lo);
}

TEST(StatisticsWilcoxon, DarwinsDataGiveThePublishedExactPValue) {
  // Darwin's Zea mays differences (Fisher 1935); scipy.stats.wilcoxon's documented example:
  // statistic 24, exact two-sided p = 0.041259765625 (= 169 / 4096).
  const std::vector<double> d = {6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75};
  const WilcoxonResult w = WilcoxonSignedRank(d);
  EXPECT_EQ(w.n, 15);
  EXPECT_EQ(w.t_minus, 24);
  EXPECT_EQ(w.t_plus, 96);
  EXPECT_TRUE(w.exact);
  EXPECT_EQ(w.p, 0.041259765625);
  // The same with the signs flipped.
  std::vector<double> neg = d;
  for (double& v : neg) v = -v;
  EXPECT_EQ(WilcoxonSignedRank(neg).p, 0.041259765625);
}

TEST(StatisticsWilcoxon, TableCriticalValueForTenPairs) {
  // Tables of the signed-rank test: n = 10, two-sided alpha 0.05, critical T = 8.
  // d = 1..10 with the ranks summing to T made negative.
  auto with_negatives = [](std::vector<int> negative) {
    std::vector<double> d;
    for (int k = 1; k <= 10; ++k) {
      const bool neg = std::find(negative.begin(), negative.end(), k) != negative.end();
      d.push_back(neg ? -k : k);
    }
    return d;
  };
  const double p8 = WilcoxonSignedRank(with_negatives({1, 3, 4})).p;  // T = 8
  const double p9 = WilcoxonSignedRank(with_negatives({4, 5})).p;     // T = 9
  EXPECT_LE(p8, 0.05);
  EXPECT_GT(p9, 0.05);
  // 2 * #{sign patterns with T+ <= 8} / 1024 = 2 * 25 / 1024; <= 9: 2 * 33 / 1024.
  EXPECT_EQ(p8, 50.0 / 1024);
  EXPECT_EQ(p9, 66.0 / 1024);
}

TEST(StatisticsWilcoxon, TiesAndZerosAgreeWithBruteForceOverAllSigns) {
  const std::vector<double> d = {0, 1, -1, 2, 2, -3, 0, 3, 3, 4.5, -2, 7, -0.5};
  // Independently: drop zeros, mid-ranks by counting, then all 2^n sign assignments.
  std::vector<double> nz;
  for (double v : d) {
    if (v != 0) nz.push_back(v);
  }
  const size_t n = nz.size();
  ASSERT_EQ(n, 11u);
  std::vector<double> rank(n);
  for (size_t i = 0; i < n; ++i) {
    int less = 0, equal = 0;
    for (size_t j = 0; j < n; ++j) {
      less += std::abs(nz[j]) < std::abs(nz[i]);
      equal += std::abs(nz[j]) == std::abs(nz[i]);
    }
    rank[i] = less + (equal + 1) / 2.0;
  }
  double t_plus = 0, total = 0;
  for (size_t i = 0; i < n; ++i) {
    total += rank[i];
    if (nz[i] > 0) t_plus += rank[i];
  }
  const double t = std::min(t_plus, total - t_plus);
  int64_t at_most = 0;
  for (uint32_t signs = 0; signs < (1u << n); ++signs) {
    double s = 0;
    for (size_t i = 0; i < n; ++i) {
      if (signs & (1u << i)) s += rank[i];
    }
    if (s <= t + 1e-9) ++at_most;
  }
  const double expected = std::min(1.0, 2.0 * static_cast<double>(at_most) / (1u << n));
  const WilcoxonResult w = WilcoxonSignedRank(d);
  EXPECT_EQ(w.n, 11);
  EXPECT_DOUBLE_EQ(w.t_plus, t_plus);
  EXPECT_DOUBLE_EQ(w.p, expected);
  EXPECT_LT(w.p, 1.0);
}

TEST(StatisticsWilcoxon, NoNonzeroDifferenceGivesOne) {
  EXPECT_EQ(WilcoxonSignedRank({}).p, 1);
  EXPECT_EQ(WilcoxonSignedRank({0, 0, 0}).p, 1);
  EXPECT_EQ(WilcoxonSignedRank({0, 0, 0}).n, 0);
  // One nonzero difference: both sign patterns are as extreme, p = 1.
  EXPECT_EQ(WilcoxonSignedRank({0, 3}).p, 1);
  EXPECT_THROW(WilcoxonSignedRank({1, NAN}), std::invalid_argument);
}

TEST(StatisticsWilcoxon, NormalApproximationAgreesWithTheExactValueAtSixty) {
  std::vector<double> d;
  for (int k = 1; k <= 60; ++k) {
    // A mild shift with ties: |d| in 1..20, three of each, some negative.
    const double mag = (k - 1) % 20 + 1;
    d.push_back(k % 3 == 0 ? -mag : mag * ((k % 7 == 0) ? -1 : 1));
  }
  const double exact = WilcoxonExactP(d), normal = WilcoxonNormalP(d);
  EXPECT_GT(exact, 1e-4);
  EXPECT_LT(exact, 0.5);
  EXPECT_NEAR(normal, exact, 0.005);
  // Above kWilcoxonExactMaxN the test uses the approximation.
  const WilcoxonResult w = WilcoxonSignedRank(d);
  EXPECT_FALSE(w.exact);
  EXPECT_EQ(w.p, normal);
  d.resize(kWilcoxonExactMaxN);
  EXPECT_TRUE(WilcoxonSignedRank(d).exact);
  EXPECT_EQ(WilcoxonSignedRank(d).p, WilcoxonExactP(d));
}

TEST(StatisticsMcNemar, ExactBinomialOnTheDiscordantPairs) {
  // Binomial coefficients from Pascal's triangle in integers.
  auto expected = [](int b, int c) {
    const int m = b + c, low = std::min(b, c);
    std::vector<uint64_t> row = {1};
    for (int i = 1; i <= m; ++i) {
      std::vector<uint64_t> next(static_cast<size_t>(i) + 1, 1);
      for (int k = 1; k < i; ++k) next[k] = row[k - 1] + row[k];
      row = next;
    }
    uint64_t tail = 0;
    for (int k = 0; k <= low; ++k) tail += row[k];
    return std::min(1.0, 2.0 * static_cast<double>(tail) / std::ldexp(1.0, m));
  };
  EXPECT_EQ(McNemarExactP(1, 6), 0.125);  // 2 * (1 + 7) / 128
  EXPECT_EQ(McNemarExactP(0, 10), 2.0 / 1024);
  EXPECT_EQ(McNemarExactP(0, 0), 1);
  EXPECT_EQ(McNemarExactP(3, 3), 1);
  for (auto [b, c] : std::vector<std::pair<int, int>>{{2, 9}, {12, 30}, {7, 0}, {20, 21}}) {
    EXPECT_DOUBLE_EQ(McNemarExactP(b, c), expected(b, c)) << b << " " << c;
  }
  EXPECT_THROW(McNemarExactP(-1, 2), std::invalid_argument);
}

TEST(StatisticsPower, SeedsNeededFromTheMeanAndSpreadOfTheDifferences) {
  // By hand, with z = 1.959964 + 0.841621 = 2.801585. d = {-1, 3}: mean 1, sample sd
  // 2.828427 (sqrt 8); (2.801585 * 2.828427)^2 = 62.79 -> 63.
  EXPECT_EQ(SeedsNeeded({-1, 3}), 63);
  // d = {0, 2, 0, 2}: mean 1, sample sd sqrt(4/3) = 1.154701; (2.801585 * 1.154701)^2 =
  // 10.465 -> 11.
  EXPECT_EQ(SeedsNeeded({0, 2, 0, 2}), 11);
  // A constant nonzero difference needs the minimum, 2.
  EXPECT_EQ(SeedsNeeded({5, 5, 5}), 2);
  EXPECT_TRUE(std::isnan(SeedsNeeded({-1, 1})));  // mean 0
  EXPECT_TRUE(std::isnan(SeedsNeeded({4})));      // n < 2
  EXPECT_TRUE(std::isnan(SeedsNeeded({})));
}

TEST(StatisticsImprovement, TiesCountOneHalfAndTheDirectionDecides) {
  const std::vector<double> d = {-1, 0, 2, -3};
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement(d, Direction::kLowerBetter), 2.5 / 4);
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement(d, Direction::kHigherBetter), 1.5 / 4);
  EXPECT_TRUE(std::isnan(ProbabilityOfImprovement(d, Direction::kNone)));
  EXPECT_TRUE(std::isnan(ProbabilityOfImprovement({}, Direction::kLowerBetter)));
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({0, 0}, Direction::kLowerBetter), 0.5);
}

TEST(StatisticsMetrics, DirectionsOfEveryMetric) {
  std::map<std::string, Direction> got;
  for (const Metric& m : Metrics()) got[m.name] = m.direction;
  const std::map<std::string, Direction> expected = {
      {"reached_goal", Direction::kHigherBetter},
      {"time_s", Direction::kLowerBetter},
      {"distance_m", Direction::kNone},
      {"collisions", Direction::kLowerBetter},
      {"wheel_strikes", Direction::kLowerBetter},
      {"hazard_cells_entered", Direction::kLowerBetter},
      {"vibration_rms", Direction::kLowerBetter},
      {"recoveries", Direction::kLowerBetter},
      {"score", Direction::kHigherBetter},
      {"map_quality.auc", Direction::kHigherBetter},
      {"map_quality.spearman", Direction::kHigherBetter}};
  EXPECT_EQ(got, expected);
  for (const Metric& m : Metrics()) EXPECT_EQ(m.goal_only, std::string(m.name) == "time_s");
}

// --- SummaryStatistics ---

json MakeRun(const std::string& scenario, const std::string& method, int seed, bool goal,
             double time, int strikes, double auc) {
  json run = {{"scenario", scenario},
              {"method", method},
              {"seed", seed},
              {"outcome",
               {{"status", goal ? "goal" : "stuck"},
                {"reached_goal", goal},
                {"time_s", time},
                {"distance_m", 50.0 + seed},
                {"collisions", 0},
                {"wheel_strikes", strikes},
                {"hazard_cells_entered", 1},
                {"vibration_rms", 0.5},
                {"score", goal ? 0.4 : 0.0}}},
              {"map_quality", {{"auc", auc}, {"spearman", nullptr}}}};
  return run;
}

const json* Find(const json& list, const std::string& scenario, const std::string& method) {
  for (const json& e : list) {
    if (e.at("scenario") == scenario && e.at("method") == method) return &e;
  }
  return nullptr;
}

const json* FindPair(const json& list, const std::string& scenario) {
  for (const json& e : list) {
    if (e.at("scenario") == scenario) return &e;
  }
  return nullptr;
}

// Two methods on two scenarios; A strikes less on every seed, the AUC differences straddle 0;
// B reaches the goal only on even seeds; blind has no map.
json TwoMethods() {
  json runs = json::array();
  for (const std::string s : {"rocks", "ledge"}) {
    for (int seed = 1; seed <= 6; ++seed) {
      runs.push_back(
          MakeRun(s, "A", seed, true, 30.0 + seed, seed, 0.8 + (seed % 2 ? 0.01 : -0.01)));
      runs.push_back(MakeRun(s, "B", seed, seed % 2 == 0, 40.0 - seed, seed + 3 + seed % 2, 0.8));
    }
  }
  json blind = MakeRun("rocks", "blind", 1, true, 33.0, 1, 0.0);
  blind["map_quality"] = nullptr;
  runs.push_back(blind);
  return {{"runs", runs}};
}

TEST(StatisticsSummary, PerMethodGoalRatesMetricsAndNullHandling) {
  const json st = SummaryStatistics(TwoMethods());
  const json& pm = st.at("per_method");
  // rocks A, rocks B, rocks blind, ledge A, ledge B, then all A, all B, all blind.
  ASSERT_EQ(pm.size(), 8u);
  EXPECT_EQ(pm[0].at("scenario"), "rocks");
  EXPECT_EQ(pm[2].at("method"), "blind");
  EXPECT_EQ(pm[5].at("scenario"), "all");
  EXPECT_EQ(pm[5].at("method"), "A");
  const json& b = *Find(pm, "rocks", "B");
  EXPECT_EQ(b.at("n"), 6);
  EXPECT_EQ(b.at("goal").at("k"), 3);
  const Interval w = WilsonInterval(3, 6);
  EXPECT_EQ(b.at("goal").at("wilson")[0].get<double>(), w.lo);
  // time_s only over the runs that reached the goal: seeds 2, 4, 6 -> 38, 36, 34.
  EXPECT_EQ(b.at("metrics").at("time_s").at("n"), 3);
  EXPECT_DOUBLE_EQ(b.at("metrics").at("time_s").at("mean").get<double>(), 36.0);
  EXPECT_EQ(b.at("metrics").at("wheel_strikes").at("n"), 6);
  // Spearman is null everywhere and recoveries absent: no entry. reached_goal is the goal rate.
  EXPECT_FALSE(b.at("metrics").contains("map_quality.spearman"));
  EXPECT_FALSE(b.at("metrics").contains("recoveries"));
  EXPECT_FALSE(b.at("metrics").contains("reached_goal"));
  // blind: map_quality null -> no AUC.
  EXPECT_FALSE(Find(pm, "rocks", "blind")->at("metrics").contains("map_quality.auc"));
  // Pooled over both scenarios, stratified: 12 runs of A.
  const json& all_a = *Find(pm, "all", "A");
  EXPECT_EQ(all_a.at("n"), 12);
  EXPECT_EQ(all_a.at("metrics").at("wheel_strikes").at("n"), 12);
  EXPECT_DOUBLE_EQ(all_a.at("metrics").at("wheel_strikes").at("mean").get<double>(), 3.5);
  // A single run: its interval is the point itself.
  const json& blind = *Find(pm, "rocks", "blind");
  EXPECT_EQ(blind.at("metrics").at("time_s").at("mean_ci"), json({33.0, 33.0}));
  // Recoveries present in some runs only.
  json s = TwoMethods();
  s["runs"][0]["outcome"]["recoveries"] = 2;
  const json st2 = SummaryStatistics(s);
  EXPECT_EQ(Find(st2.at("per_method"), "rocks", "A")->at("metrics").at("recoveries").at("n"), 1);
}

TEST(StatisticsSummary, PairedDifferencesVerdictsAndMcNemar) {
  const json st = SummaryStatistics(TwoMethods());
  const json& paired = st.at("paired");
  // rocks: A-B, A-blind, B-blind; ledge: A-B; all: A-B, A-blind, B-blind.
  ASSERT_EQ(paired.size(), 7u);
  const json& p = paired[0];
  EXPECT_EQ(p.at("scenario"), "rocks");
  EXPECT_EQ(p.at("a"), "A");
  EXPECT_EQ(p.at("b"), "B");
  EXPECT_EQ(p.at("n_pairs"), 6);
  const json& ws = p.at("metrics").at("wheel_strikes");
  // d = -3 - (seed % 2): -4, -3, -4, -3, -4, -3.
  EXPECT_DOUBLE_EQ(ws.at("mean_diff").get<double>(), -3.5);
  EXPECT_EQ(ws.at("verdict"), "A better");
  EXPECT_EQ(ws.at("p_improvement"), 1.0);
  EXPECT_EQ(ws.at("direction"), "lower");
  EXPECT_EQ(ws.at("wilcoxon_p"), 2.0 / 64);  // all six negative: 2 / 2^6
  // AUC differences +0.01, -0.01 alternate: the interval straddles zero.
  EXPECT_EQ(p.at("metrics").at("map_quality.auc").at("verdict"), "no difference shown");
  // Distance has no direction: no verdict, no probability of improvement.
  EXPECT_FALSE(p.at("metrics").at("distance_m").contains("verdict"));
  EXPECT_TRUE(p.at("metrics").at("distance_m").at("p_improvement").is_null());
  // Constant difference 0 (collisions): null seeds_needed, p = 1.
  EXPECT_TRUE(p.at("metrics").at("collisions").at("seeds_needed").is_null());
  EXPECT_EQ(p.at("metrics").at("collisions").at("wilcoxon_p"), 1.0);
  // time_s paired only where both reached the goal: seeds 2, 4, 6.
  EXPECT_EQ(p.at("metrics").at("time_s").at("n"), 3);
  // reached_goal: A reached on 3 seeds where B did not, never the reverse.
  const json& rg = p.at("metrics").at("reached_goal");
  EXPECT_EQ(rg.at("a_only"), 3);
  EXPECT_EQ(rg.at("b_only"), 0);
  EXPECT_EQ(rg.at("mcnemar_p"), 0.25);  // 2 * (1/2)^3
  // The bootstrap interval of the goal difference (0 or 1 per seed, mean 0.5) excludes zero,
  // but 3 discordant pairs cannot make McNemar's test significant: no verdict.
  EXPECT_GT(rg.at("mean_diff_ci")[0].get<double>(), 0.0);
  EXPECT_EQ(rg.at("verdict"), "no difference shown");
  // Likewise a continuous metric from 3 seeds: A fewer strikes on each (interval below zero)
  // but Wilcoxon's exact p = 2 / 2^3 = 0.25: no verdict.
  json three = TwoMethods();
  json kept = json::array();
  for (const json& r : three["runs"]) {
    if (r["scenario"] == "rocks" && r["seed"].get<int>() <= 3) kept.push_back(r);
  }
  three["runs"] = kept;
  const json st3 = SummaryStatistics(three);
  const json& ws3 = st3.at("paired")[0].at("metrics").at("wheel_strikes");
  ASSERT_EQ(ws3.at("n"), 3);
  ASSERT_LT(ws3.at("mean_diff_ci")[1].get<double>(), 0.0);
  EXPECT_EQ(ws3.at("wilcoxon_p"), 0.25);
  EXPECT_EQ(ws3.at("verdict"), "no difference shown");
  // A vs blind on rocks: one pair only, never a verdict.
  const json& ab = paired[1];
  EXPECT_EQ(ab.at("b"), "blind");
  EXPECT_EQ(ab.at("n_pairs"), 1);
  EXPECT_EQ(ab.at("metrics").at("wheel_strikes").at("verdict"), "no difference shown");
  EXPECT_FALSE(ab.at("metrics").contains("map_quality.auc"));
  // Pooled: 12 pairs, stratified.
  const json& all = *FindPair(paired, "all");
  EXPECT_EQ(all.at("n_pairs"), 12);
  EXPECT_EQ(all.at("metrics").at("wheel_strikes").at("n"), 12);
  EXPECT_EQ(all.at("metrics").at("wheel_strikes").at("verdict"), "A better");
  EXPECT_EQ(all.at("metrics").at("reached_goal").at("a_only"), 6);
  // B better shows with B's name.
  json s = TwoMethods();
  for (json& r : s["runs"]) {
    if (r["method"] == "B") r["outcome"]["wheel_strikes"] = 0;
  }
  EXPECT_EQ(SummaryStatistics(s).at("paired")[0].at("metrics").at("wheel_strikes").at("verdict"),
            "B better");
}

// Every number of `j` (recursively) is finite; counts the nulls.
void ExpectFinite(const json& j, int* nulls) {
  if (j.is_null()) ++*nulls;
  if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>()));
  }
  if (j.is_structured()) {
    for (const json& v : j) ExpectFinite(v, nulls);
  }
}

TEST(StatisticsSummary, NaNAndInfinityAreNullAndNonFiniteInputsAreSkipped) {
  json s = TwoMethods();
  s["runs"][0]["map_quality"]["auc"] = NAN;  // in memory only; JSON text cannot hold it
  s["runs"][2]["outcome"]["vibration_rms"] = INFINITY;
  const json st = SummaryStatistics(s);
  int nulls = 0;
  ExpectFinite(st, &nulls);
  EXPECT_GT(nulls, 0);  // e.g. seeds_needed of collisions, Wilson of nothing
  const json& a = *Find(st.at("per_method"), "rocks", "A");
  EXPECT_EQ(a.at("metrics").at("map_quality.auc").at("n"), 5);
  EXPECT_EQ(a.at("metrics").at("vibration_rms").at("n"), 5);
  EXPECT_EQ(st.at("paired")[0].at("metrics").at("map_quality.auc").at("n"), 5);
}

TEST(StatisticsSummary, DeterministicAndIndependentOfTheOrderOfRuns) {
  // Enough seeds that the bootstrap is random, not enumerated.
  json runs = json::array();
  for (int seed = 0; seed < 12; ++seed) {
    runs.push_back(MakeRun("rocks", "A", seed, true, 30 + seed % 5, seed % 4, 0.7 + 0.01 * seed));
    runs.push_back(MakeRun("rocks", "B", seed, seed % 3 != 0, 33 - seed % 3, 2 + seed % 3, 0.75));
    runs.push_back(MakeRun("ledge", "A", seed, true, 20 + seed % 2, seed % 2, 0.9));
    runs.push_back(MakeRun("ledge", "B", seed, true, 21 + seed % 3, seed % 5, 0.85 + 0.001 * seed));
  }
  const json base = {{"runs", runs}};
  const json st = SummaryStatistics(base);
  EXPECT_EQ(SummaryStatistics(base).dump(), st.dump());
  ASSERT_FALSE(Find(st.at("per_method"), "rocks", "A")->at("metrics").at("time_s").at("exact"));
  // Shuffle everything after the first four runs (which fix the order of first appearance):
  // the whole statistics object is the same, bit for bit.
  std::mt19937 gen(3);
  for (int trial = 0; trial < 3; ++trial) {
    json shuffled = runs;
    std::vector<json> rest(shuffled.begin() + 4, shuffled.end());
    std::shuffle(rest.begin(), rest.end(), gen);
    for (size_t k = 0; k < rest.size(); ++k) shuffled[4 + k] = rest[k];
    ASSERT_NE(shuffled, runs);
    EXPECT_EQ(SummaryStatistics({{"runs", shuffled}}).dump(), st.dump());
  }
  // A full reversal changes the order of the entries and swaps A and B, not the numbers.
  json reversed = json::array();
  for (auto it = runs.rbegin(); it != runs.rend(); ++it) reversed.push_back(*it);
  const json rt = SummaryStatistics({{"runs", reversed}});
  for (const std::string s : {"rocks", "ledge", "all"}) {
    for (const std::string m : {"A", "B"}) {
      EXPECT_EQ(*Find(rt.at("per_method"), s, m), *Find(st.at("per_method"), s, m)) << s << m;
    }
    const json& fwd = *FindPair(st.at("paired"), s);
    const json& bwd = *FindPair(rt.at("paired"), s);
    EXPECT_EQ(bwd.at("a"), "B");
    const json& f = fwd.at("metrics").at("wheel_strikes");
    const json& b = bwd.at("metrics").at("wheel_strikes");
    EXPECT_EQ(b.at("mean_diff").get<double>(), -f.at("mean_diff").get<double>());
    EXPECT_EQ(b.at("wilcoxon_p"), f.at("wilcoxon_p"));
    EXPECT_DOUBLE_EQ(b.at("p_improvement").get<double>(), 1 - f.at("p_improvement").get<double>());
    EXPECT_EQ(b.at("verdict"), f.at("verdict"));  // names, not positions
  }
}

}  // namespace
}  // namespace rover::bench
