// Statistics over seeds (issue 8): confidence intervals per method and paired comparisons of
// methods. A seed makes the same world for every method, so the runs of one (scenario, seed)
// with different methods are paired. Pure functions, no I/O; every result is deterministic bit
// for bit and independent of the order the runs are given in.
//
// Exact definitions used:
// - Wilson score interval (95%) for k successes of n: with p = k / n, z = kZ95,
//   centre = (p + z^2 / (2n)) / (1 + z^2 / n), half = z sqrt(p (1 - p) / n + z^2 / (4 n^2)) /
//   (1 + z^2 / n), [centre - half, centre + half] clamped to [0, 1] (against rounding only).
//   n = 0 gives NaN bounds.
// - Quantile: type 7 of Hyndman and Fan (R's and numpy's default): for the N values sorted
//   ascending x[0..N-1] and probability p, h = (N - 1) p, q = x[floor h] + (h - floor h)
//   (x[floor h + 1] - x[floor h]) (x[N - 1] when floor h = N - 1).
// - Median: the middle value, the mean of the two middle values for an even count.
// - PRNG: splitmix64 (state += 0x9E3779B97F4A7C15, then the splitmix64 output mix); an index in
//   [0, m) is drawn by rejection: draws x < 2^64 mod m are rejected, the first other x gives
//   x mod m (unbiased: the accepted range is a multiple of m long). std:: distributions are not
//   used, their output is implementation-defined.
// - Seed of a bootstrap: Mix(kBootstrapSeed ^ Fnv1a64(label)), Mix the splitmix64 output mix
//   and Fnv1a64 the 64-bit FNV-1a hash of the label's bytes. SummaryStatistics labels are
//   "method|<scenario>|<method>|<metric>" and "paired|<scenario>|<m1>|<m2>|<metric>" with m1 < m2
//   (byte order), so each table has its own stream whatever the order of the runs.
// - Percentile bootstrap (95%): the 2.5% and 97.5% quantiles (type 7) of the statistic over the
//   resamples. The statistics are the mean and the median, computed on the same resamples. With
//   n values, when n^n <= kBootstrapResamples the n^n equally likely resamples are all
//   enumerated (the exact bootstrap: no randomness at all; n <= 5); otherwise
//   kBootstrapResamples resamples of n indices drawn with replacement by the PRNG above, in
//   order. n = 0 gives NaN; n = 1 gives the point itself.
// - Stratified bootstrap: each stratum (a scenario) is resampled separately with its own size,
//   strata in the order given, and the statistic is the pooled one (the mean / median of all
//   the resampled values together). Exact enumeration when the product of n_i^n_i <=
//   kBootstrapResamples. The point estimates are the pooled mean and median.
// - Wilcoxon signed-rank test, two-sided, on paired differences d: zeros are dropped
//   (Wilcoxon's convention), n is the count of the others; mid-ranks (1-based, ties share the
//   mean of their ranks) of |d|; T+ / T- the sums of the ranks of the positive / negative d,
//   T = min(T+, T-). p = min(1, 2 P(T+ <= T)) under the null that each sign is + or - with
//   probability 1/2 independently, the ranks fixed. For n <= kWilcoxonExactMaxN that
//   probability is exact: the distribution of T+ is computed by dynamic programming over the
//   sums of doubled mid-ranks (integers, so ties are exact), in dyadic double arithmetic that is
//   exact up to n = 53. Above, the normal approximation: mean n (n + 1) / 4, variance
//   n (n + 1) (2n + 1) / 24 - sum(t^3 - t) / 48 over the tie groups of size t, z =
//   max(0, |T+ - mean| - 0.5) / sd (continuity correction), p = erfc(z / sqrt 2) (capped at
//   1). p = 1 when there is no nonzero difference.
// - McNemar's exact test for a paired binary outcome: with b pairs where only A succeeded and c
//   where only B did, p = min(1, 2 P(X <= min(b, c))), X ~ Binomial(b + c, 1/2); p = 1 when
//   b + c = 0.
// - Probability of improvement P(A better than B) over the n paired differences d = A - B:
//   (#(A better) + 0.5 #(d = 0)) / n, "better" by the metric's direction (d > 0 when higher is
//   better, d < 0 when lower is better). NaN without direction or when n = 0.
// - Seeds needed: the number of paired seeds to detect the measured mean difference with 80%
//   power at two-sided alpha 0.05 (paired normal approximation):
//   n = ceil(((kZ95 + kZ80) sd_d / |mean_d|)^2), sd_d the sample standard deviation (n - 1 in
//   the denominator), at least 2 (no spread can be estimated from fewer). NaN when mean_d = 0
//   or there are fewer than 2 differences.
// - Verdict of a directed metric for A vs B: "<A> better" when the 95% bootstrap interval of
//   the mean paired difference A - B excludes zero on A's better side AND the paired test
//   agrees at two-sided level kVerdictAlpha (Wilcoxon signed-rank p < 0.05; McNemar's exact p
//   for reached_goal), "<B> better" likewise on B's side, else "no difference shown"; also "no
//   difference shown" with fewer than 2 pairs. Why both: the percentile bootstrap's interval is
//   too narrow for few pairs (with 3 seeds it excluded zero where Wilcoxon's exact p was 0.25;
//   with 2 seeds where p was 0.5). The paired test's exact level keeps a verdict from a handful
//   of seeds honest, and it needs at least 6 nonzero differences to reach p < 0.05. Metrics
//   with no direction have no verdict.
#ifndef ROVER_BENCH_SCORE_STATISTICS_H_
#define ROVER_BENCH_SCORE_STATISTICS_H_

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rover::bench {

inline constexpr double kZ95 = 1.959963984540054;   // the 97.5% quantile of N(0, 1)
inline constexpr double kZ80 = 0.8416212335729143;  // the 80% quantile of N(0, 1)
inline constexpr double kVerdictAlpha = 0.05;  // two-sided level of the paired test of a verdict
inline constexpr int64_t kBootstrapResamples = 10000;
inline constexpr uint64_t kBootstrapSeed = 0x726F7665722D6265;  // "rover-be"
inline constexpr int kWilcoxonExactMaxN = 50;

struct Interval {
  double lo = NAN, hi = NAN;
};

// The Wilson score 95% interval of k successes in n trials. Throws std::invalid_argument unless
// 0 <= k <= n.
Interval WilsonInterval(int64_t k, int64_t n);

// splitmix64, as defined above.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next();

 private:
  uint64_t state_;
};
// An index in [0, m), unbiased (rejection). Throws std::invalid_argument if m = 0.
uint64_t UniformIndex(SplitMix64& rng, uint64_t m);
// The splitmix64 output mix of x and the 64-bit FNV-1a hash of the bytes of s.
uint64_t Mix64(uint64_t x);
uint64_t Fnv1a64(std::string_view s);
// Mix64(kBootstrapSeed ^ Fnv1a64(label)).
uint64_t BootstrapSeed(std::string_view label);

// The type 7 quantile of `sorted` (ascending, not empty) at p in [0, 1].
double Quantile(const std::vector<double>& sorted, double p);
// Mean, median and sample standard deviation (n - 1); NaN when too few values.
double Mean(const std::vector<double>& values);
double Median(std::vector<double> values);
double SampleSd(const std::vector<double>& values);

struct BootstrapResult {
  int64_t n = 0;  // values (all strata)
  double mean = NAN, median = NAN;
  Interval mean_ci, median_ci;
  bool exact = false;     // all resamples enumerated
  int64_t resamples = 0;  // n^n (product over strata) when exact, else kBootstrapResamples
};

// The percentile bootstrap 95% intervals of the mean and the median of `values`; `label` seeds
// the PRNG (unused when exact).
BootstrapResult Bootstrap(const std::vector<double>& values, std::string_view label);
// The stratified variant: strata resampled separately, pooled statistics.
BootstrapResult StratifiedBootstrap(const std::vector<std::vector<double>>& strata,
                                    std::string_view label);

struct WilcoxonResult {
  int64_t n = 0;                   // nonzero differences
  double t_plus = 0, t_minus = 0;  // rank sums (mid-ranks)
  double p = 1;
  bool exact = true;  // false: normal approximation
};

// The two-sided Wilcoxon signed-rank test of d, exact for n <= kWilcoxonExactMaxN.
WilcoxonResult WilcoxonSignedRank(const std::vector<double>& d);
// The exact and the normal-approximation p-values alone, for any n (the exact one is exact up
// to n = 53 and accurate to rounding above).
double WilcoxonExactP(const std::vector<double>& d);
double WilcoxonNormalP(const std::vector<double>& d);

// McNemar's exact two-sided p-value; a_only / b_only: the pairs where only A / only B
// succeeded. Throws std::invalid_argument if either is negative.
double McNemarExactP(int64_t a_only, int64_t b_only);

enum class Direction { kHigherBetter, kLowerBetter, kNone };

// P(A better than B) over the differences d = A - B.
double ProbabilityOfImprovement(const std::vector<double>& d, Direction direction);
// The seeds needed for 80% power, as defined above (NaN when undefined).
double SeedsNeeded(const std::vector<double>& d);

// The metrics of SummaryStatistics, in table order. The value of a run is
// run[group][field] when it is a finite number (a boolean counts 0 / 1); null, absent or NaN
// values are skipped (e.g. blind's map_quality is null; outcome.recoveries is absent from old
// run.json files). goal_only: the value counts only when the run reached the goal (time_s: a
// stuck run's time means nothing), and a pair only when both runs reached it.
struct Metric {
  const char* name;  // key in the statistics JSON
  const char* group;
  const char* field;
  Direction direction;
  bool goal_only;
};
// reached_goal (higher better, 0/1; in `paired` only: per method it is the goal rate),
// time_s (lower, goal only), distance_m (no direction: reported, never a verdict),
// collisions, wheel_strikes, hazard_cells_entered, vibration_rms, recoveries (lower),
// score (BARN, higher), map_quality.auc, map_quality.spearman (higher).
std::span<const Metric> Metrics();
std::string_view DirectionName(Direction direction);  // "higher", "lower", "none"

// The statistics of a summary's `runs` (see summary.h; the runs are not validated here beyond
// what is read), NaN and infinities written as null:
// {"confidence": 0.95, "bootstrap_resamples": kBootstrapResamples,
//  "definitions": "rover/bench/score/statistics.h",
//  "per_method": [{"scenario", "method", "n" (runs),
//                  "goal": {"k", "n", "rate", "wilson": [lo, hi]},
//                  "metrics": {<name>: {"n", "mean", "mean_ci": [lo, hi], "median",
//                                       "median_ci": [lo, hi], "exact"}, ...}}, ...],
//  "paired": [{"scenario", "a", "b", "n_pairs",
//              "metrics": {<name>: {"n", "direction", "mean_diff", "mean_diff_ci", "median_diff",
//                                   "median_diff_ci", "wilcoxon_p", "wilcoxon_exact",
//                                   "p_improvement", "seeds_needed", "verdict" (directed metrics
//                                   only), and for reached_goal "mcnemar_p", "a_only",
//                                   "b_only"}, ...}}, ...]}
// per_method: each (scenario, method) in order of first appearance, then, when the runs span 2
// or more scenarios, one entry per method with scenario "all" (pooled over the scenarios,
// bootstrap stratified by scenario). paired: per scenario in order of first appearance, then
// "all" (pairs matched by scenario and seed, stratified bootstrap; Wilcoxon and McNemar on the
// pooled pairs), each unordered pair of methods with a run in common, A before B in the order
// of first appearance of the methods. Differences are A - B, paired by seed. A metric with no
// value (per method) or no pair (paired) is left out. Values enter every computation sorted by
// seed, strata sorted by scenario name, so the result does not depend on the order of the runs
// (apart from the order of the entries).
nlohmann::json SummaryStatistics(const nlohmann::json& summary);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_STATISTICS_H_
