#include "rover/bench/score/statistics.h"

#include <algorithm>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>
#include <utility>

namespace rover::bench {
namespace {

using nlohmann::json;

// The median of buf (reordered in place); buf not empty.
double MedianInPlace(std::vector<double>& buf) {
  const size_t n = buf.size(), mid = n / 2;
  std::nth_element(buf.begin(), buf.begin() + mid, buf.end());
  const double upper = buf[mid];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(buf.begin(), buf.begin() + mid);
  return (lower + upper) / 2;
}

double SequentialMean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

Interval PercentileInterval(std::vector<double>& stats) {
  std::sort(stats.begin(), stats.end());
  return {Quantile(stats, 0.025), Quantile(stats, 0.975)};
}

// The nonzero differences of d ranked by |d|: doubled mid-ranks (integers), their signs and
// the sizes of the tie groups.
struct SignedRanks {
  std::vector<int64_t> rank2;
  std::vector<bool> positive;
  std::vector<int64_t> ties;
  int64_t t2_plus = 0, t2_total = 0;
};

SignedRanks RankNonzero(const std::vector<double>& d) {
  std::vector<double> nz;
  for (double v : d) {
    if (std::isnan(v)) throw std::invalid_argument("Wilcoxon signed-rank test: NaN difference");
    if (v != 0) nz.push_back(v);
  }
  const size_t n = nz.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return std::abs(nz[a]) < std::abs(nz[b]); });
  SignedRanks r;
  r.rank2.assign(n, 0);
  r.positive.assign(n, false);
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j + 1 < n && std::abs(nz[order[j + 1]]) == std::abs(nz[order[i]])) ++j;
    // 1-based ranks i + 1 .. j + 1, mean (i + j + 2) / 2: doubled, i + j + 2.
    for (size_t t = i; t <= j; ++t) r.rank2[order[t]] = static_cast<int64_t>(i + j + 2);
    r.ties.push_back(static_cast<int64_t>(j - i + 1));
    i = j + 1;
  }
  for (size_t k = 0; k < n; ++k) {
    r.positive[k] = nz[k] > 0;
    r.t2_total += r.rank2[k];
    if (r.positive[k]) r.t2_plus += r.rank2[k];
  }
  return r;
}

double ExactP(const SignedRanks& r) {
  if (r.rank2.empty()) return 1;
  const int64_t total = r.t2_total;
  // prob[s] = P(2 T+ = s), each sign + or - with probability 1/2: a 0/1 knapsack over the
  // doubled ranks, halving at every step (dyadic, so exact while n <= 53).
  std::vector<double> prob(static_cast<size_t>(total) + 1, 0.0);
  prob[0] = 1;
  int64_t reach = 0;
  for (int64_t rank : r.rank2) {
    reach += rank;
    for (int64_t s = reach; s >= 0; --s) {
      const double with = s >= rank ? prob[static_cast<size_t>(s - rank)] : 0.0;
      prob[static_cast<size_t>(s)] = 0.5 * (prob[static_cast<size_t>(s)] + with);
    }
  }
  const int64_t t2 = std::min(r.t2_plus, total - r.t2_plus);
  double tail = 0;
  for (int64_t s = 0; s <= t2; ++s) tail += prob[static_cast<size_t>(s)];
  return std::min(1.0, 2 * tail);
}

double NormalP(const SignedRanks& r) {
  const double n = static_cast<double>(r.rank2.size());
  if (n == 0) return 1;
  double tie_term = 0;
  for (int64_t t : r.ties) {
    const double tt = static_cast<double>(t);
    tie_term += tt * tt * tt - tt;
  }
  const double mean = n * (n + 1) / 4;
  const double var = n * (n + 1) * (2 * n + 1) / 24 - tie_term / 48;
  if (!(var > 0)) return 1;
  const double t_plus = static_cast<double>(r.t2_plus) / 2;
  const double z = std::max(0.0, std::abs(t_plus - mean) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(z / std::sqrt(2.0)));
}

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json IntervalJson(const Interval& i) { return json::array({Num(i.lo), Num(i.hi)}); }

}  // namespace

Interval WilsonInterval(int64_t k, int64_t n) {
  if (k < 0 || n < 0 || k > n) {
    throw std::invalid_argument("WilsonInterval: need 0 <= k <= n, got k = " + std::to_string(k) +
                                ", n = " + std::to_string(n));
  }
  if (n == 0) return {};
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = kZ95 * kZ95;
  const double denom = 1 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denom;
  const double half = kZ95 * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / denom;
  return {std::clamp(centre - half, 0.0, 1.0), std::clamp(centre + half, 0.0, 1.0)};
}

uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

uint64_t SplitMix64::Next() {
  state_ += 0x9E3779B97F4A7C15ULL;
  return Mix64(state_);
}

uint64_t UniformIndex(SplitMix64& rng, uint64_t m) {
  if (m == 0) throw std::invalid_argument("UniformIndex: empty range");
  const uint64_t reject_below = (0 - m) % m;  // 2^64 mod m
  for (;;) {
    const uint64_t x = rng.Next();
    if (x >= reject_below) return x % m;
  }
}

uint64_t Fnv1a64(std::string_view s) {
  uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001B3ULL;
  }
  return h;
}

uint64_t BootstrapSeed(std::string_view label) { return Mix64(kBootstrapSeed ^ Fnv1a64(label)); }

double Quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("Quantile: no values");
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const double f = std::floor(h);
  const size_t i = static_cast<size_t>(f);
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (h - f) * (sorted[i + 1] - sorted[i]);
}

double Mean(const std::vector<double>& values) {
  return values.empty() ? NAN : SequentialMean(values);
}

double Median(std::vector<double> values) { return values.empty() ? NAN : MedianInPlace(values); }

double SampleSd(const std::vector<double>& values) {
  if (values.size() < 2) return NAN;
  const double mean = SequentialMean(values);
  double ss = 0;
  for (double v : values) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(values.size() - 1));
}

BootstrapResult Bootstrap(const std::vector<double>& values, std::string_view label) {
  return StratifiedBootstrap({values}, label);
}

BootstrapResult StratifiedBootstrap(const std::vector<std::vector<double>>& strata,
                                    std::string_view label) {
  BootstrapResult r;
  std::vector<const std::vector<double>*> stratum_of;  // per position of a resample
  std::vector<double> pooled;
  for (const std::vector<double>& s : strata) {
    for (double v : s) {
      stratum_of.push_back(&s);
      pooled.push_back(v);
    }
  }
  const size_t n = pooled.size();
  r.n = static_cast<int64_t>(n);
  if (n == 0) return r;
  r.mean = SequentialMean(pooled);
  r.median = Median(pooled);

  // Exact when prod n_i^n_i <= kBootstrapResamples.
  int64_t count = 1;
  r.exact = true;
  for (const std::vector<double>* s : stratum_of) {
    const auto size = static_cast<int64_t>(s->size());
    if (count > kBootstrapResamples / size) {
      r.exact = false;
      break;
    }
    count *= size;
  }
  r.resamples = r.exact ? count : kBootstrapResamples;

  std::vector<double> means, medians, buf(n);
  means.reserve(static_cast<size_t>(r.resamples));
  medians.reserve(static_cast<size_t>(r.resamples));
  std::vector<size_t> index(n, 0);  // the exact enumeration's odometer, last position fastest
  SplitMix64 rng(BootstrapSeed(label));
  for (int64_t b = 0; b < r.resamples; ++b) {
    for (size_t j = 0; j < n; ++j) {
      const std::vector<double>& s = *stratum_of[j];
      buf[j] = s[r.exact ? index[j] : static_cast<size_t>(UniformIndex(rng, s.size()))];
    }
    means.push_back(SequentialMean(buf));
    medians.push_back(MedianInPlace(buf));
    if (r.exact) {
      for (size_t j = n; j-- > 0;) {
        if (++index[j] < stratum_of[j]->size()) break;
        index[j] = 0;
      }
    }
  }
  r.mean_ci = PercentileInterval(means);
  r.median_ci = PercentileInterval(medians);
  return r;
}

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& d) {
  const SignedRanks ranks = RankNonzero(d);
  WilcoxonResult w;
  w.n = static_cast<int64_t>(ranks.rank2.size());
  w.t_plus = static_cast<double>(ranks.t2_plus) / 2;
  w.t_minus = static_cast<double>(ranks.t2_total - ranks.t2_plus) / 2;
  w.exact = w.n <= kWilcoxonExactMaxN;
  w.p = w.exact ? ExactP(ranks) : NormalP(ranks);
  return w;
}

double WilcoxonExactP(const std::vector<double>& d) { return ExactP(RankNonzero(d)); }

double WilcoxonNormalP(const std::vector<double>& d) { return NormalP(RankNonzero(d)); }

double McNemarExactP(int64_t a_only, int64_t b_only) {
  if (a_only < 0 || b_only < 0) throw std::invalid_argument("McNemarExactP: negative count");
  const int64_t m = a_only + b_only, low = std::min(a_only, b_only);
  if (m == 0) return 1;
  double tail = 0;
  if (m <= 2000) {
    // Pascal's triangle of Binomial(i, 1/2) probabilities, halving each row (dyadic).
    std::vector<double> prob(static_cast<size_t>(m) + 1, 0.0);
    prob[0] = 1;
    for (int64_t i = 1; i <= m; ++i) {
      for (int64_t k = i; k >= 1; --k) {
        prob[static_cast<size_t>(k)] =
            0.5 * (prob[static_cast<size_t>(k)] + prob[static_cast<size_t>(k - 1)]);
      }
      prob[0] *= 0.5;
    }
    for (int64_t k = 0; k <= low; ++k) tail += prob[static_cast<size_t>(k)];
  } else {
    const double mm = static_cast<double>(m);
    for (int64_t k = 0; k <= low; ++k) {
      const double kk = static_cast<double>(k);
      tail += std::exp(std::lgamma(mm + 1) - std::lgamma(kk + 1) - std::lgamma(mm - kk + 1) -
                       mm * std::log(2.0));
    }
  }
  return std::min(1.0, 2 * tail);
}

double ProbabilityOfImprovement(const std::vector<double>& d, Direction direction) {
  if (direction == Direction::kNone || d.empty()) return NAN;
  double better = 0;
  for (double v : d) {
    if (v == 0) {
      better += 0.5;
    } else if ((v > 0) == (direction == Direction::kHigherBetter)) {
      better += 1;
    }
  }
  return better / static_cast<double>(d.size());
}

double SeedsNeeded(const std::vector<double>& d) {
  if (d.size() < 2) return NAN;
  const double mean = Mean(d);
  if (mean == 0 || !std::isfinite(mean)) return NAN;
  const double ratio = (kZ95 + kZ80) * SampleSd(d) / std::abs(mean);
  return std::max(2.0, std::ceil(ratio * ratio));
}

std::span<const Metric> Metrics() {
  using enum Direction;
  static constexpr Metric kMetrics[] = {
      {"reached_goal", "outcome", "reached_goal", kHigherBetter, false},
      {"time_s", "outcome", "time_s", kLowerBetter, true},
      {"distance_m", "outcome", "distance_m", kNone, false},
      {"collisions", "outcome", "collisions", kLowerBetter, false},
      {"wheel_strikes", "outcome", "wheel_strikes", kLowerBetter, false},
      {"hazard_cells_entered", "outcome", "hazard_cells_entered", kLowerBetter, false},
      {"vibration_rms", "outcome", "vibration_rms", kLowerBetter, false},
      {"recoveries", "outcome", "recoveries", kLowerBetter, false},
      {"score", "outcome", "score", kHigherBetter, false},
      {"map_quality.auc", "map_quality", "auc", kHigherBetter, false},
      {"map_quality.spearman", "map_quality", "spearman", kHigherBetter, false},
  };
  return kMetrics;
}

std::string_view DirectionName(Direction direction) {
  switch (direction) {
    case Direction::kHigherBetter:
      return "higher";
    case Direction::kLowerBetter:
      return "lower";
    case Direction::kNone:
      break;
  }
  return "none";
}

namespace {

bool ReachedGoal(const json& run) {
  const auto o = run.find("outcome");
  if (o == run.end() || !o->is_object()) return false;
  const auto r = o->find("reached_goal");
  return r != o->end() && r->is_boolean() && r->get<bool>();
}

std::optional<double> MetricValue(const json& run, const Metric& m) {
  if (m.goal_only && !ReachedGoal(run)) return std::nullopt;
  const auto g = run.find(m.group);
  if (g == run.end() || !g->is_object()) return std::nullopt;
  const auto f = g->find(m.field);
  if (f == g->end()) return std::nullopt;
  double v = NAN;
  if (f->is_boolean()) {
    v = f->get<bool>() ? 1.0 : 0.0;
  } else if (f->is_number()) {
    v = f->get<double>();
  }
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

json BootstrapJson(const BootstrapResult& b, const char* mean, const char* median) {
  return {{"n", b.n},
          {mean, Num(b.mean)},
          {std::string(mean) + "_ci", IntervalJson(b.mean_ci)},
          {median, Num(b.median)},
          {std::string(median) + "_ci", IntervalJson(b.median_ci)},
          {"exact", b.exact}};
}

std::string Verdict(const Interval& ci, double test_p, Direction direction, int64_t n,
                    const std::string& a, const std::string& b) {
  if (n >= 2 && direction != Direction::kNone && test_p < kVerdictAlpha) {
    const bool positive = ci.lo > 0, negative = ci.hi < 0;  // false for NaN
    const bool higher = direction == Direction::kHigherBetter;
    if (positive) return (higher ? a : b) + " better";
    if (negative) return (higher ? b : a) + " better";
  }
  return "no difference shown";
}

// The runs by scenario, method and seed (sorted maps: canonical order), plus the orders of
// first appearance.
struct Runs {
  std::vector<std::string> scenarios, methods;
  std::map<std::string, std::vector<std::string>> methods_of;  // per scenario, first appearance
  std::map<std::string, std::map<std::string, std::map<uint64_t, const json*>>> by;
};

Runs IndexRuns(const json& summary) {
  Runs r;
  std::set<std::string> methods;
  for (const json& run : summary.at("runs")) {
    const std::string s = run.at("scenario").get<std::string>();
    const std::string m = run.at("method").get<std::string>();
    if (!r.by.count(s)) r.scenarios.push_back(s);
    auto& of_s = r.by[s];
    if (!of_s.count(m)) r.methods_of[s].push_back(m);
    if (methods.insert(m).second) r.methods.push_back(m);
    of_s[m][run.at("seed").get<uint64_t>()] = &run;
  }
  return r;
}

json PerMethod(const Runs& runs, const std::string& scenario, const std::string& method,
               const std::vector<std::string>& strata_scenarios) {
  int64_t n = 0, k = 0;
  for (const std::string& s : strata_scenarios) {
    const auto& of_s = runs.by.at(s);
    const auto it = of_s.find(method);
    if (it == of_s.end()) continue;
    for (const auto& [seed, run] : it->second) {
      ++n;
      if (ReachedGoal(*run)) ++k;
    }
  }
  json e = {{"scenario", scenario}, {"method", method}, {"n", n}};
  e["goal"] = {{"k", k},
               {"n", n},
               {"rate", Num(n > 0 ? static_cast<double>(k) / static_cast<double>(n) : NAN)},
               {"wilson", IntervalJson(WilsonInterval(k, n))}};
  json metrics = json::object();
  for (const Metric& m : Metrics()) {
    if (std::string_view(m.name) == "reached_goal") continue;  // the goal rate above
    std::vector<std::vector<double>> strata;
    size_t count = 0;
    for (const std::string& s : strata_scenarios) {
      const auto& of_s = runs.by.at(s);
      const auto it = of_s.find(method);
      if (it == of_s.end()) continue;
      std::vector<double> values;
      for (const auto& [seed, run] : it->second) {
        if (const auto v = MetricValue(*run, m)) values.push_back(*v);
      }
      count += values.size();
      strata.push_back(std::move(values));
    }
    if (count == 0) continue;
    const std::string label = "method|" + scenario + "|" + method + "|" + m.name;
    metrics[m.name] = BootstrapJson(StratifiedBootstrap(strata, label), "mean", "median");
  }
  e["metrics"] = std::move(metrics);
  return e;
}

// The pair entry of A and B over strata_scenarios, or null when they have no run in common.
json Paired(const Runs& runs, const std::string& scenario, const std::string& a,
            const std::string& b, const std::vector<std::string>& strata_scenarios) {
  // The paired runs per stratum, sorted by seed.
  std::vector<std::vector<std::pair<const json*, const json*>>> pairs;
  int64_t n_pairs = 0;
  for (const std::string& s : strata_scenarios) {
    const auto& of_s = runs.by.at(s);
    const auto ia = of_s.find(a), ib = of_s.find(b);
    if (ia == of_s.end() || ib == of_s.end()) continue;
    std::vector<std::pair<const json*, const json*>> stratum;
    for (const auto& [seed, run_a] : ia->second) {
      const auto jb = ib->second.find(seed);
      if (jb != ib->second.end()) stratum.emplace_back(run_a, jb->second);
    }
    n_pairs += static_cast<int64_t>(stratum.size());
    pairs.push_back(std::move(stratum));
  }
  if (n_pairs == 0) return nullptr;
  json e = {{"scenario", scenario}, {"a", a}, {"b", b}, {"n_pairs", n_pairs}};
  json metrics = json::object();
  const std::string& m1 = std::min(a, b);
  const std::string& m2 = std::max(a, b);
  for (const Metric& m : Metrics()) {
    std::vector<std::vector<double>> strata;
    std::vector<double> all;
    int64_t a_only = 0, b_only = 0;
    for (const auto& stratum : pairs) {
      std::vector<double> d;
      for (const auto& [run_a, run_b] : stratum) {
        const auto va = MetricValue(*run_a, m), vb = MetricValue(*run_b, m);
        if (!va || !vb) continue;
        d.push_back(*va - *vb);
        if (*va > *vb) ++a_only;
        if (*vb > *va) ++b_only;
      }
      all.insert(all.end(), d.begin(), d.end());
      strata.push_back(std::move(d));
    }
    if (all.empty()) continue;
    const std::string label = "paired|" + scenario + "|" + m1 + "|" + m2 + "|" + m.name;
    const BootstrapResult boot = StratifiedBootstrap(strata, label);
    json j = BootstrapJson(boot, "mean_diff", "median_diff");
    j["direction"] = std::string(DirectionName(m.direction));
    const WilcoxonResult w = WilcoxonSignedRank(all);
    j["wilcoxon_p"] = Num(w.p);
    j["wilcoxon_exact"] = w.exact;
    j["p_improvement"] = Num(ProbabilityOfImprovement(all, m.direction));
    const double needed = SeedsNeeded(all);
    j["seeds_needed"] =
        std::isfinite(needed) && needed < 9e15 ? json(static_cast<int64_t>(needed)) : json(nullptr);
    const bool binary = std::string_view(m.name) == "reached_goal";
    const double mcnemar = binary ? McNemarExactP(a_only, b_only) : std::numeric_limits<double>::quiet_NaN();
    if (m.direction != Direction::kNone) {
      j["verdict"] = Verdict(boot.mean_ci, binary ? mcnemar : w.p, m.direction, boot.n, a, b);
    }
    if (binary) {
      j["a_only"] = a_only;
      j["b_only"] = b_only;
      j["mcnemar_p"] = Num(mcnemar);
    }
    metrics[m.name] = std::move(j);
  }
  e["metrics"] = std::move(metrics);
  return e;
}

}  // namespace

json SummaryStatistics(const json& summary) {
  const Runs runs = IndexRuns(summary);
  std::vector<std::string> sorted_scenarios;  // the strata of "all", canonical order
  for (const auto& [s, of_s] : runs.by) sorted_scenarios.push_back(s);
  const bool pooled = runs.scenarios.size() >= 2;

  json per_method = json::array();
  for (const std::string& s : runs.scenarios) {
    for (const std::string& m : runs.methods_of.at(s)) {
      per_method.push_back(PerMethod(runs, s, m, {s}));
    }
  }
  if (pooled) {
    for (const std::string& m : runs.methods) {
      per_method.push_back(PerMethod(runs, "all", m, sorted_scenarios));
    }
  }

  json paired = json::array();
  auto add_pairs = [&](const std::string& scenario, const std::vector<std::string>& strata) {
    for (size_t i = 0; i < runs.methods.size(); ++i) {
      for (size_t j = i + 1; j < runs.methods.size(); ++j) {
        json p = Paired(runs, scenario, runs.methods[i], runs.methods[j], strata);
        if (!p.is_null()) paired.push_back(std::move(p));
      }
    }
  };
  for (const std::string& s : runs.scenarios) add_pairs(s, {s});
  if (pooled) add_pairs("all", sorted_scenarios);

  return {{"confidence", 0.95},
          {"bootstrap_resamples", kBootstrapResamples},
          {"definitions", "rover/bench/score/statistics.h"},
          {"per_method", std::move(per_method)},
          {"paired", std::move(paired)}};
}

}  // namespace rover::bench
