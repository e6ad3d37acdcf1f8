#include "rover/core/pta.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

#include "rover/core/param_check.h"
#include "rover/core/point_ingest.h"

namespace rover {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kMaxScans = 64;
constexpr int kMaxRecords = 9 * 2 * kMaxScans;  // of a 3 x 3 neighbourhood

// Which record of a 3 x 3 neighbourhood: the position of its cell in the window,
// (dj + 1) * 3 + (di + 1), times 64, plus the slot that holds it (< kMaxScans). A record's slot
// keeps it until the slot is written again (PtaMap's `changed`), so the id stays valid from
// one evaluation of the cell to the next. kNoRecord: the pair of a record with itself, which
// every cell with points has.
using RecordId = uint16_t;
constexpr RecordId kNoRecord = 0xFFFF;
RecordId MakeRecordId(int window_pos, int slot) {
  return static_cast<RecordId>(window_pos * kMaxScans + slot);
}
uint32_t PackWitness(RecordId a, RecordId b) { return (uint32_t{a} << 16) | b; }

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// P(dz > delta) for dz ~ N(d, sigma), d = |observed difference| [resolved: one-sided, so that
// score > 1 - alpha is exactly the threshold test d > delta + z_(1-alpha) sigma; the two-sided
// P(|dz| > delta) adds the opposite tail, which for a drifted pose (sigma(25 s) = 0.32 m)
// labels pairs as obstacles that the test of the same section clears].
double PairScore(double d, double sigma, double delta) {
  return NormalCdf((d - delta) / sigma);
}

// The pair test of the 3 x 3 neighbourhood, on the standardized argument of PairScore.
//
// Phi is monotone, so the largest score is Phi of the largest argument
//   s(a, b) = (|z_a - z_b| - delta) / sigma(|t_a - t_b|)
// over all pairs of records, and s(a, a) = -delta / sigma(0) for a record with itself. Each
// s is computed exactly as PairScore computes its argument, so the result is the same
// maximum over the same pairs; the search only skips pairs whose upper bound cannot beat
// the best s found so far. For pairs with |dz| <= d and |dt| in [dt_lo, dt_hi],
//   s <= (d - delta) / sigma(dt_hi)  if d < delta  (a larger sigma only raises s < 0),
//   s <= (d - delta) / sigma(dt_lo)  if d >= delta,
// and the bounds hold for the rounded values too, since every operation in s is monotone in
// |dz| and |dt|. MayBeat compares them with best on squares, with a relative slack of 1e-12
// against rounding (~1e-16): it may keep a pair it could drop, never the other way.
//  1. best starts from the pairs of the records that hold the extremes of z and t (kept per
//     cell by Summarize, so most obstacles, where Phi(best) rounds to 1, end here).
//  2. Records are filtered against the box of all records: a record a can only be in a pair
//     that beats best if MayBeat(Z_a, 0, T_a), Z_a = max(z_max - z_a, z_a - z_min),
//     T_a = max(t_max - t_a, t_a - t_min). Both members of such a pair are kept, so the filter
//     repeats on the kept records while it removes any (their box shrinks, and their
//     extremes raise best). A cell whose box of records fails the test is skipped whole.
//  3. The few records left: every pair. When more are left, they are grouped by time (one
//     bucket per scan period) and only the pairs of groups whose bound beats best are tried,
//     those records first checked by MayBeat; when all lie within about two scan periods
//     (sigma hardly varies), the branch and bound over pairs sorted by z instead.
class PairSearch {
 public:
  explicit PairSearch(const PtaParams& params)
      : delta_(params.delta),
        b_(params.b),
        var0_(2.0 * params.sigma0 * params.sigma0),
        sigma_min_(PtaSigma(params, 0.0)),
        period_(params.scan_period),
        best_((0.0 - delta_) / sigma_min_) {  // any record with itself
    SetThresholds();
  }
  // A search that starts from a known pair: s = best of the records of `witness`.
  PairSearch(const PtaParams& params, double best, uint32_t witness) : PairSearch(params) {
    best_ = best;
    witness_ = witness;
    SetThresholds();
  }

  // The largest s so far, and the pair that gave it (PackWitness of its records).
  double best() const { return best_; }
  uint32_t witness() const { return witness_; }
  // Phi(best) rounds to 1, the largest score: no pair can give more (the test of s > 8
  // first only spares the erfc).
  bool Saturated() const { return best_ > 8.0 && NormalCdf(best_) == 1.0; }

  // best = max(best, s(a, b)), s as PairScore(|dz|, PtaSigma(dt), delta) computes it; ia and
  // ib name the two records.
  void Try(double za, double ta, RecordId ia, double zb, double tb, RecordId ib) {
    const double s =
        (std::abs(za - zb) - delta_) / std::sqrt(var0_ + b_ * std::abs(ta - tb));
    if (s > best_) {
      best_ = s;
      witness_ = PackWitness(ia, ib);
      SetThresholds();
    }
  }
  // Try, unless MayBeat rules the pair out (spares the sqrt and the division).
  void TryIfMay(double za, double ta, RecordId ia, double zb, double tb, RecordId ib) {
    const double dt = std::abs(ta - tb);
    if (MayBeat(std::abs(za - zb), dt, dt)) Try(za, ta, ia, zb, tb, ib);
  }
  // Whether a record (z, t) can be in a pair that beats best with a record in the box
  // [zl, zh] x [tl, th] (a cell's records): MayBeat over the box's range of |dz| and |dt|.
  bool MayBeatBox(double z, double t, double zl, double zh, double tl, double th) const {
    const double dt_lo = std::max({0.0, tl - t, t - th});
    return MayBeat(std::max(zh - z, z - zl), dt_lo, std::max(std::abs(t - tl), std::abs(th - t)));
  }

  // The box [zl, zh] x [tl, th] of the records still in the search, for Keep.
  void SetBox(double zl, double zh, double tl, double th) {
    zl_ = zl, zh_ = zh, tl_ = tl, th_ = th;
  }
  // Whether a record in [z_lo, z_hi] x [t_lo, t_hi] (one record, or a cell of them) can be
  // in a pair that beats best with another record of the box.
  bool Keep(double z_lo, double z_hi, double t_lo, double t_hi) const {
    return MayBeat(std::max(zh_ - z_lo, z_hi - zl_), 0.0, std::max(th_ - t_lo, t_hi - tl_));
  }

  // Raises best to the largest s over the pairs of the records (z[k], t[k]) named id[k],
  // k < n, every other pair being known not to beat best. Reorders and overwrites the arrays.
  void Search(double* z, double* t, RecordId* id, int n);

 private:
  static constexpr int kBruteForceMax = 8;  // records tried pair by pair
  static constexpr int kMaxGroups = 64;
  static constexpr double kSlack = 1e-12;
  static constexpr double kTiny = 1e-250;   // thresholds below this keep all (underflow)

  struct Record {
    double z, t;
    RecordId id;
  };

  // Whether a pair with |dz| <= d and dt_lo <= |dt| <= dt_hi can beat best (false only if it
  // cannot): (d - delta) / sigma(dt) > best on squares, with the sigma of the bound above.
  bool MayBeat(double d, double dt_lo, double dt_hi) const {
    const double w = d - delta_;
    return below_ ? (w >= 0.0) | (w * w <= r0_ + r1_ * dt_hi)
                  : (w >= 0.0) & (w * w >= r0_ + r1_ * dt_lo);
  }
  // best^2 (var0 + b dt) = r0 + r1 dt, raised (best < 0) or lowered (best >= 0) by the slack.
  void SetThresholds();
  void TimeGroups(const double* z, const double* t, const RecordId* id, int n, double tl,
                  double th);
  void BranchAndBound(const double* z, const double* t, const RecordId* id, int n, double tl,
                      double th);

  double delta_, b_, var0_, sigma_min_, period_;
  double best_;
  uint32_t witness_ = PackWitness(kNoRecord, kNoRecord);
  double zl_ = 0, zh_ = 0, tl_ = 0, th_ = 0;
  bool below_ = true;
  double r0_ = 0, r1_ = 0;
};

void PairSearch::SetThresholds() {
  below_ = best_ < 0.0;
  const double f = below_ ? 1.0 + kSlack : 1.0 - kSlack;
  r0_ = best_ * best_ * var0_ * f;
  r1_ = best_ * best_ * b_ * f;
  // Rounded to zero or subnormal, the bound could drop a pair that beats best (best < 0;
  // for best >= 0 a smaller threshold only keeps more).
  if (below_ && !(r0_ >= kTiny)) r0_ = std::numeric_limits<double>::infinity();
}

void PairSearch::Search(double* z, double* t, RecordId* id, int n) {
  double tl = 0, th = 0;
  while (n > kBruteForceMax) {
    // The extremes (a new one is rare after the first few records: predictable branches).
    int ext[4] = {0, 0, 0, 0};  // records of the lowest and highest z, the earliest and latest t
    double zl = z[0], zh = z[0];
    tl = th = t[0];
    for (int k = 1; k < n; ++k) {
      if (z[k] < zl) zl = z[k], ext[0] = k;
      if (z[k] > zh) zh = z[k], ext[1] = k;
      if (t[k] < tl) tl = t[k], ext[2] = k;
      if (t[k] > th) th = t[k], ext[3] = k;
    }
    for (int p = 0; p < 4; ++p) {
      for (int q = p + 1; q < 4; ++q) {
        Try(z[ext[p]], t[ext[p]], id[ext[p]], z[ext[q]], t[ext[q]], id[ext[q]]);
      }
    }
    if (Saturated()) return;
    SetBox(zl, zh, tl, th);
    int m = 0;
    for (int k = 0; k < n; ++k) {
      const bool keep = Keep(z[k], z[k], t[k], t[k]);
      z[m] = z[k];
      t[m] = t[k];
      id[m] = id[k];
      m += keep;
    }
    if (m == n) break;
    n = m;
  }
  if (n <= kBruteForceMax) {
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) Try(z[a], t[a], id[a], z[b], t[b], id[b]);
    }
  } else if (th - tl > 2.0 * period_) {
    TimeGroups(z, t, id, n, tl, th);
  } else {
    BranchAndBound(z, t, id, n, tl, th);
  }
}

// The records in [tl, th] grouped by time: bucket floor((t - tl) / period), fewer and wider
// buckets over a long time span. Any grouping is exact; buckets of one scan period keep a
// group's times close, so the bound of a pair of groups is close to its best pair.
void PairSearch::TimeGroups(const double* z, const double* t, const RecordId* id, int n,
                            double tl, double th) {
  double per_bucket = 1.0 / period_;
  int buckets = kMaxGroups;
  if ((th - tl) * per_bucket < kMaxGroups - 1) {
    buckets = static_cast<int>((th - tl) * per_bucket) + 1;
  } else {
    per_bucket = (kMaxGroups - 1) / (th - tl);
  }
  // A counting sort by bucket.
  std::array<int, kMaxRecords> bucket;
  std::array<int, kMaxGroups + 1> start{};
  for (int k = 0; k < n; ++k) {
    bucket[k] = std::min(buckets - 1, static_cast<int>((t[k] - tl) * per_bucket));
    ++start[bucket[k] + 1];
  }
  for (int q = 0; q < buckets; ++q) start[q + 1] += start[q];
  std::array<int, kMaxGroups> next;
  std::copy(start.begin(), start.begin() + buckets, next.begin());
  std::array<Record, kMaxRecords> recs;
  for (int k = 0; k < n; ++k) recs[next[bucket[k]]++] = {z[k], t[k], id[k]};
  // The groups (non-empty buckets) and their boxes.
  struct Group {
    int begin, end;
    double zl, zh, tl, th;
  };
  std::array<Group, kMaxGroups> groups;
  int ng = 0;
  for (int q = 0; q < buckets; ++q) {
    if (start[q] == start[q + 1]) continue;
    Group& g = groups[ng++];
    g = {start[q], start[q + 1], recs[start[q]].z, recs[start[q]].z, recs[start[q]].t,
         recs[start[q]].t};
    for (int k = g.begin + 1; k < g.end; ++k) {
      g.zl = std::min(g.zl, recs[k].z);
      g.zh = std::max(g.zh, recs[k].z);
      g.tl = std::min(g.tl, recs[k].t);
      g.th = std::max(g.th, recs[k].t);
    }
  }
  for (int i = 0; i < ng; ++i) {
    const Group& g = groups[i];
    for (int j = i; j < ng; ++j) {
      const Group& h = groups[j];  // h.tl >= g.th unless j == i
      const double d = std::max(h.zh - g.zl, g.zh - h.zl);
      const double dt_lo = std::max(0.0, h.tl - g.th);
      const double dt_hi = std::max(h.th - g.tl, g.th - h.tl);
      if (!MayBeat(d, dt_lo, dt_hi)) continue;
      for (int a = g.begin; a < g.end; ++a) {
        for (int b = i == j ? a + 1 : h.begin; b < h.end; ++b) {
          TryIfMay(recs[a].z, recs[a].t, recs[a].id, recs[b].z, recs[b].t, recs[b].id);
        }
      }
    }
  }
}

// Pairs by height difference over the records sorted by z: s grows with |dz|, and over the
// pair's possible sigma in [sigma(0), sigma(th - tl)] it is largest at the smallest sigma
// when |dz| >= delta and at the largest when |dz| < delta.
void PairSearch::BranchAndBound(const double* z, const double* t, const RecordId* id, int n,
                                double tl, double th) {
  std::array<Record, kMaxRecords> recs;
  for (int k = 0; k < n; ++k) recs[k] = {z[k], t[k], id[k]};
  std::sort(recs.begin(), recs.begin() + n,
            [](const Record& a, const Record& b) { return a.z < b.z; });
  const double sigma_max = std::sqrt(var0_ + b_ * (th - tl));
  auto upper = [&](double d) { return (d - delta_) / (d < delta_ ? sigma_max : sigma_min_); };
  for (int a = 0; a < n; ++a) {
    if (upper(recs[n - 1].z - recs[a].z) <= best_) break;
    for (int b = n - 1; b > a; --b) {
      if (upper(recs[b].z - recs[a].z) <= best_) break;
      Try(recs[a].z, recs[a].t, recs[a].id, recs[b].z, recs[b].t, recs[b].id);
    }
  }
}

}  // namespace

void PtaParams::Validate() const {
  const char* s = "PtaParams";
  CheckRange(s, "cell_size", cell_size, 1e-3, 100.0, "m");
  CheckRangeOpen(s, "delta", delta, 0.0, 1e3, "m");
  CheckRangeOpen(s, "alpha", alpha, 0.0, 0.5, "");
  CheckRangeOpen(s, "sigma0", sigma0, 0.0, 1e3, "m");
  CheckRange(s, "b", b, 0.0, 1e3, "m^2/s");
  CheckRange(s, "M", M, 1, kMaxScans, "scans");
  CheckRangeOpen(s, "scan_period", scan_period, 0.0, 1e6, "s");
}

double NormalQuantile(double p) {
  // Bisection on the CDF: exact to the last bits, and only called when parameters are set.
  double lo = -40.0, hi = 40.0;
  for (int k = 0; k < 200 && hi - lo > 1e-15; ++k) {
    const double mid = 0.5 * (lo + hi);
    (NormalCdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double PtaSigma(const PtaParams& params, double dt) {
  return std::sqrt(2.0 * params.sigma0 * params.sigma0 + params.b * std::abs(dt));
}

double PtaPairScore(const PtaParams& params, double observed_dz, double dt) {
  return PairScore(std::abs(observed_dz), PtaSigma(params, dt), params.delta);
}

PtaMap::PtaMap(const PtaParams& params) : params_(params) {
  params_.Validate();
  z_ = NormalQuantile(1.0 - params_.alpha);
  ChunkData prototype;
  prototype.slots.resize(static_cast<size_t>(kChunkCells) * params_.M);
  prototype.score.fill(kNaN);
  prototype.z_range.fill({std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity()});
  grid_ = Grid(std::move(prototype));
}

inline bool PtaMap::Locate(const Point& p, Target* target) {
  if (!TakePoint(p, &dropped_)) return false;
  if (!have_t0_) {
    t0_ = p.t;
    have_t0_ = true;
  }
  const double cs = params_.cell_size;
  const int64_t i = AxisIndex(p.x, cs);
  const int64_t j = AxisIndex(p.y, cs);
  target->chunk = &grid_.FindOrCreate(ChunkOf(i), ChunkOf(j));
  target->offset = LocalOffset(LocalOf(i), LocalOf(j));
  target->scan = static_cast<int64_t>(std::floor(p.t / params_.scan_period));
  return true;
}

inline void PtaMap::Accumulate(const Target& target, const Point& p) {
  Grid::Chunk& chunk = *target.chunk;
  ChunkData& d = chunk.data;
  const int o = target.offset;
  const int64_t scan = target.scan;
  const int M = params_.M;
  Extremes* slots = &d.slots[static_cast<size_t>(o) * M];
  if (!d.has_points.Test(o)) {
    d.has_points.Set(o);
    d.z0[o] = p.z;
    d.used[o] = 0;
    d.newest[o] = static_cast<uint8_t>(M - 1);
  }
  const auto z = static_cast<float>(p.z - d.z0[o]);
  const auto t = static_cast<float>(p.t - t0_);
  Extremes* e = d.used[o] > 0 ? &slots[d.newest[o]] : nullptr;
  if (e == nullptr || scan > e->scan) {
    // A newer scan: it takes the oldest slot.
    d.newest[o] = static_cast<uint8_t>(d.newest[o] + 1 == M ? 0 : d.newest[o] + 1);
    d.used[o] = static_cast<uint8_t>(std::min(d.used[o] + 1, M));
    slots[d.newest[o]] = Extremes{scan, z, z, t, t};
    d.changed[o] |= uint64_t{1} << d.newest[o];
  } else {
    // The newest scan, or (out-of-order input) an older one: its own slot if still kept,
    // else the newest slot. Each extreme keeps its own time, so the test stays exact.
    // Slots from the newest back: newest - k, modulo M.
    for (int k = 0; k < d.used[o]; ++k) {
      const int slot = d.newest[o] - k;
      Extremes& c = slots[slot < 0 ? slot + M : slot];
      if (c.scan == scan) {
        e = &c;
        break;
      }
    }
    if (z < e->z_min || z > e->z_max) d.changed[o] |= uint64_t{1} << (e - slots);
    if (z < e->z_min) e->z_min = z, e->t_min = t;
    if (z > e->z_max) e->z_max = z, e->t_max = t;
  }
  d.count[o] += 1.0f;
  Grid::MarkCell(chunk, o, &ChunkData::dirty, &ChunkData::queued_dirty, dirty_chunks_);
  ++points_added_;
}

void PtaMap::AddPoint(const Point& p) {
  Target target;
  if (Locate(p, &target)) Accumulate(target, p);
}

void PtaMap::AddPoints(std::span<const Point> points) {
  // A block at a time, as RoughnessMap::AddPoints (point_ingest.h): every point's cell first,
  // with a prefetch of what the point will read of it, then the points in input order.
  const size_t slot_bytes = static_cast<size_t>(params_.M) * sizeof(Extremes);
  IngestInBlocks<Target>(
      points,
      [&](const Point& p, Target* t) {
        if (!Locate(p, t)) return false;
        const ChunkData& d = t->chunk->data;
        const int o = t->offset;
        PrefetchForWrite(&d.z0[o], sizeof d.z0[o]);
        PrefetchForWrite(&d.used[o], sizeof d.used[o]);
        PrefetchForWrite(&d.newest[o], sizeof d.newest[o]);
        PrefetchForWrite(&d.count[o], sizeof d.count[o]);
        PrefetchForWrite(&d.slots[static_cast<size_t>(o) * params_.M], slot_bytes);
        return true;
      },
      [&](const Target& t, const Point& p) { Accumulate(t, p); });
}

void PtaMap::Summarize(ChunkData& d, int o) const {
  const Extremes* slots = &d.slots[static_cast<size_t>(o) * params_.M];
  Corners& c = d.corners[o];
  // Each corner is the first slot (lowest index) with the extreme value, as a scan over the
  // kept slots 0..used-1 in order finds it. While no corner's slot was written since the last
  // update, the corners of the other slots stand, and only the written slots are merged in
  // (with the same tie rule); otherwise (a corner's scan was dropped or moved) all are rescanned.
  const uint64_t changed = d.changed[o];
  uint64_t corner_slots = 0;
  for (const CellRecord& r : c) corner_slots |= uint64_t{1} << r.slot;
  const bool merge = (changed & corner_slots) == 0;
  if (!merge && d.used[o] > 0) {
    // The rescan, which most calls are (the newest slot, which took the new points, holds the
    // latest record): slots 0..used-1 in increasing order, so a later slot takes a corner
    // only with a strictly more extreme value (ties stay with the lower slot, as `before`
    // below has it), the corners kept in locals until the end.
    const int used = d.used[o];
    const Extremes& e0 = slots[0];
    const bool lo_first0 = e0.t_min <= e0.t_max;
    CellRecord low{e0.z_min, e0.t_min, 0}, high{e0.z_max, e0.t_max, 0};
    CellRecord early = lo_first0 ? low : high, late = lo_first0 ? high : low;
    for (int k = 1; k < used; ++k) {
      const Extremes& e = slots[k];
      if (e.z_min < low.z) low = {e.z_min, e.t_min, k};
      if (e.z_max > high.z) high = {e.z_max, e.t_max, k};
      const bool lo_first = e.t_min <= e.t_max;
      const float t_early = lo_first ? e.t_min : e.t_max;
      const float t_late = lo_first ? e.t_max : e.t_min;
      if (t_early < early.t) early = {lo_first ? e.z_min : e.z_max, t_early, k};
      if (t_late > late.t) late = {lo_first ? e.z_max : e.z_min, t_late, k};
    }
    c = {low, high, early, late};
    d.z_range[o] = {d.z0[o] + c[kLowest].z, d.z0[o] + c[kHighest].z};
    return;
  }
  uint64_t todo = merge ? changed : 0;  // not merge: no kept slot
  bool first = !merge;
  for (; todo != 0; todo &= todo - 1) {
    const int k = std::countr_zero(todo);
    const CellRecord lo{slots[k].z_min, slots[k].t_min, k}, hi{slots[k].z_max, slots[k].t_max, k};
    const CellRecord& early = lo.t <= hi.t ? lo : hi;
    const CellRecord& late = lo.t <= hi.t ? hi : lo;
    if (first) {
      c = {lo, hi, early, late};
      first = false;
      continue;
    }
    // (value, slot) in lexicographic order: ties go to the lower slot.
    auto before = [](float a, int ka, float b, int kb) { return a < b || (a == b && ka < kb); };
    if (before(lo.z, k, c[kLowest].z, c[kLowest].slot)) c[kLowest] = lo;
    if (before(-hi.z, k, -c[kHighest].z, c[kHighest].slot)) c[kHighest] = hi;
    if (before(early.t, k, c[kEarliest].t, c[kEarliest].slot)) c[kEarliest] = early;
    if (before(-late.t, k, -c[kLatest].t, c[kLatest].slot)) c[kLatest] = late;
  }
  d.z_range[o] = {d.z0[o] + c[kLowest].z, d.z0[o] + c[kHighest].z};
}

bool PtaMap::EvaluateCell(const Grid::Neighborhood& nb, int o, Goal goal) {
  ChunkData& centre = nb.at(0, 0)->data;
  if (!centre.has_points.Test(o)) {
    centre.score[o] = kNaN;
    return false;
  }
  centre.evaluated.Set(o);
  const int li = o & static_cast<int>(kChunkSide - 1);
  const int lj = o >> kChunkShift;
  auto leave_pending = [&] {
    centre.obstacle.Reset(o);
    centre.score[o] = kNaN;
    centre.best_valid.Reset(o);
    if (!centre.pending.Test(o)) {
      centre.pending.Set(o);
      if (!centre.queued_pending) {
        centre.queued_pending = true;
        pending_chunks_.push_back(nb.at(0, 0));
      }
    }
  };
  if (goal == Goal::kObstacle) {
    // Heights spanning at most delta: every pair has s <= 0, a score <= 0.5 < 1 - alpha.
    // (Cells without points span [+inf, -inf], which changes neither bound.)
    double zl = centre.z_range[o][0], zh = centre.z_range[o][1];
    const int side = static_cast<int>(kChunkSide);
    if (li >= 1 && li < side - 1 && lj >= 1 && lj < side - 1) {
      for (int dj = -side; dj <= side; dj += side) {
        for (int di = -1; di <= 1; ++di) {
          zl = std::min(zl, centre.z_range[o + dj + di][0]);
          zh = std::max(zh, centre.z_range[o + dj + di][1]);
        }
      }
    } else {
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          auto [chunk, no] = nb.Resolve(li + di, lj + dj);
          if (chunk == nullptr) continue;
          zl = std::min(zl, chunk->data.z_range[no][0]);
          zh = std::max(zh, chunk->data.z_range[no][1]);
        }
      }
    }
    if ((zh - zl) - params_.delta <= 0.0) {
      leave_pending();
      return false;
    }
  }
  // The cells with points.
  struct Cell {
    const ChunkData* d;
    int o;
    int pos;  // in the window, as in RecordId
  };
  std::array<Cell, 9> cells;
  int nc = 0;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      auto [chunk, no] = nb.Resolve(li + di, lj + dj);
      if (chunk == nullptr || !chunk->data.has_points.Test(no)) continue;
      cells[nc++] = {&chunk->data, no, (dj + 1) * 3 + (di + 1)};
    }
  }
  auto corner_z = [&](const Cell& c, int q) { return c.d->z0[c.o] + c.d->corners[c.o][q].z; };
  auto corner_t = [&](const Cell& c, int q) { return t0_ + c.d->corners[c.o][q].t; };
  auto finish = [&](const PairSearch& search) {
    centre.best[o] = search.best();
    centre.witness[o] = search.witness();
    centre.best_valid.Set(o);
    centre.pending.Reset(o);
    centre.score[o] = static_cast<float>(NormalCdf(search.best()));
    if (centre.score[o] > 1.0 - params_.alpha) {
      centre.obstacle.Set(o);
    } else {
      centre.obstacle.Reset(o);
    }
  };

  // Whether a record (of the last evaluation) is still held: its slot was not written since.
  auto kept = [&](RecordId id) {
    if (id == kNoRecord) return true;
    for (int c = 0; c < nc; ++c) {
      if (cells[c].pos == id / kMaxScans) {
        return !((cells[c].d->changed[cells[c].o] >> (id % kMaxScans)) & 1u);
      }
    }
    return false;
  };
  const uint32_t witness = centre.witness[o];
  if (goal == Goal::kScore && centre.best_valid.Test(o) &&
      kept(static_cast<RecordId>(witness >> 16)) &&
      kept(static_cast<RecordId>(witness & 0xFFFFu))) {
    // The pair of the last evaluation is still here, and every other pair of records that
    // are still here was in that search and did not beat it: only pairs with a changed
    // record (each changed slot's min and max) can beat it. Each is tried against every cell
    // whose box of records may hold a partner (MayBeatBox), then record by record.
    PairSearch search(params_, centre.best[o], witness);
    const int M = params_.M;
    for (int a = 0; a < nc && !search.Saturated(); ++a) {
      const Cell& ca = cells[a];
      const Extremes* slots_a = &ca.d->slots[static_cast<size_t>(ca.o) * M];
      const double z0a = ca.d->z0[ca.o];
      for (uint64_t bits = ca.d->changed[ca.o]; bits != 0; bits &= bits - 1) {
        const int ka = std::countr_zero(bits);
        const Extremes& ea = slots_a[ka];
        const RecordId ida = MakeRecordId(ca.pos, ka);
        const bool one = ea.z_min == ea.z_max && ea.t_min == ea.t_max;
        for (int r = 0; r < (one ? 1 : 2); ++r) {
          const double za = z0a + (r == 0 ? ea.z_min : ea.z_max);
          const double ta = t0_ + (r == 0 ? ea.t_min : ea.t_max);
          for (int b = 0; b < nc; ++b) {
            const Cell& cb = cells[b];
            if (!search.MayBeatBox(za, ta, corner_z(cb, kLowest), corner_z(cb, kHighest),
                                   corner_t(cb, kEarliest), corner_t(cb, kLatest))) {
              continue;
            }
            const Extremes* slots_b = &cb.d->slots[static_cast<size_t>(cb.o) * M];
            const double z0b = cb.d->z0[cb.o];
            for (int kb = 0; kb < cb.d->used[cb.o]; ++kb) {
              const Extremes& eb = slots_b[kb];
              const RecordId idb = MakeRecordId(cb.pos, kb);
              search.TryIfMay(za, ta, ida, z0b + eb.z_min, t0_ + eb.t_min, idb);
              search.TryIfMay(za, ta, ida, z0b + eb.z_max, t0_ + eb.t_max, idb);
            }
          }
        }
      }
    }
    finish(search);
    return false;
  }

  // A full search: from a record with itself for the score; for the obstacle, only pairs with
  // s > 0 matter (a score above 0.5), and a cell without one stays drivable and pending.
  PairSearch search = goal == Goal::kScore
                          ? PairSearch(params_)
                          : PairSearch(params_, 0.0, PackWitness(kNoRecord, kNoRecord));
  // The neighbourhood's corner records: corner q of cell ext[q].
  std::array<double, 4> cz, ct;
  std::array<RecordId, 4> cid;
  for (int q = 0; q < 4; ++q) {
    int best_c = 0;
    for (int c = 1; c < nc; ++c) {
      const bool better = q == kLowest    ? corner_z(cells[c], q) < corner_z(cells[best_c], q)
                          : q == kHighest ? corner_z(cells[c], q) > corner_z(cells[best_c], q)
                          : q == kEarliest
                              ? corner_t(cells[c], q) < corner_t(cells[best_c], q)
                              : corner_t(cells[c], q) > corner_t(cells[best_c], q);
      if (better) best_c = c;
    }
    const Cell& c = cells[best_c];
    cz[q] = corner_z(c, q);
    ct[q] = corner_t(c, q);
    cid[q] = MakeRecordId(c.pos, c.d->corners[c.o][q].slot);
  }
  // A first best: the pairs of the neighbourhood's corner records.
  for (int p = 0; p < 4; ++p) {
    for (int q = p + 1; q < 4; ++q) search.Try(cz[p], ct[p], cid[p], cz[q], ct[q], cid[q]);
  }
  if (!search.Saturated()) {
    // The records that can still beat it: each kept scan's min and max (one record when they
    // are the same point; a duplicate adds no pair).
    search.SetBox(cz[kLowest], cz[kHighest], ct[kEarliest], ct[kLatest]);
    std::array<double, kMaxRecords> z, t;
    std::array<RecordId, kMaxRecords> id;
    int n = 0;
    for (int c = 0; c < nc; ++c) {
      const Cell& cell = cells[c];
      if (!search.Keep(corner_z(cell, kLowest), corner_z(cell, kHighest),
                       corner_t(cell, kEarliest), corner_t(cell, kLatest))) {
        continue;  // no record of the cell can beat best
      }
      const ChunkData& d = *cell.d;
      const Extremes* slots = &d.slots[static_cast<size_t>(cell.o) * params_.M];
      const double z0 = d.z0[cell.o];
      for (int k = 0; k < d.used[cell.o]; ++k) {
        const Extremes& e = slots[k];
        z[n] = z0 + e.z_min;
        t[n] = t0_ + e.t_min;
        id[n] = MakeRecordId(cell.pos, k);
        n += search.Keep(z[n], z[n], t[n], t[n]);
        if (e.z_min == e.z_max && e.t_min == e.t_max) continue;
        z[n] = z0 + e.z_max;
        t[n] = t0_ + e.t_max;
        id[n] = MakeRecordId(cell.pos, k);
        n += search.Keep(z[n], z[n], t[n], t[n]);
      }
    }
    search.Search(z.data(), t.data(), id.data(), n);
  }
  if (goal == Goal::kObstacle && search.witness() == PackWitness(kNoRecord, kNoRecord)) {
    leave_pending();  // no pair above s = 0 after all
    return true;
  }
  finish(search);
  return true;
}

PtaUpdateStats PtaMap::UpdateCells(Goal goal) {
  PtaUpdateStats stats;
  std::vector<Grid::Chunk*> queue;
  for (Grid::Chunk* c : dirty_chunks_) {
    c->data.dirty.ForEach([&](int o) { Summarize(c->data, o); });
    grid_.Spread(*c, c->data.dirty, 1, &ChunkData::eval_mark, &ChunkData::queued_eval, queue);
    Grid::Release(*c, &ChunkData::dirty, &ChunkData::queued_dirty);
  }
  dirty_chunks_.clear();
  if (goal == Goal::kScore) {
    // The scores UpdateObstacles left pending.
    for (Grid::Chunk* c : pending_chunks_) {
      for (int r = 0; r < kChunkSide; ++r) c->data.eval_mark.rows[r] |= c->data.pending.rows[r];
      if (!c->data.queued_eval) {
        c->data.queued_eval = true;
        queue.push_back(c);
      }
    }
  }
  stats.cells_evaluated =
      grid_.VisitMarked(queue, &ChunkData::eval_mark, [&](const Grid::Neighborhood& nb, int o) {
        stats.cells_searched_fully += EvaluateCell(nb, o, goal);
      });
  if (goal == Goal::kScore) {
    // Every pending cell was evaluated for its score: none is left.
    for (Grid::Chunk* c : pending_chunks_) c->data.queued_pending = false;
    pending_chunks_.clear();
  }
  // Every slot written since the last update was in a dirty cell, and every dirty cell's
  // chunk is in the queue (a cell is in its own neighbourhood): no changed bit is left.
  last_updated_.clear();
  for (Grid::Chunk* c : queue) {
    last_updated_.push_back({c->ci, c->cj, c->data.eval_mark});
    c->data.changed.fill(0);
    Grid::Release(*c, &ChunkData::eval_mark, &ChunkData::queued_eval);
  }
  return stats;
}

PtaUpdateStats PtaMap::Update() { return UpdateCells(Goal::kScore); }

PtaUpdateStats PtaMap::UpdateObstacles() { return UpdateCells(Goal::kObstacle); }

PtaUpdateStats PtaMap::RecomputeAll() {
  for (Grid::Chunk* c : grid_.chunks()) c->data.best_valid.Clear();
  grid_.MarkAll(&ChunkData::has_points, &ChunkData::dirty, &ChunkData::queued_dirty,
                dirty_chunks_);
  return Update();
}

double PtaMap::Value(PtaLayer layer, CellIndex cell) const {
  const Grid::Chunk* chunk = grid_.Find(ChunkOf(cell.i), ChunkOf(cell.j));
  if (chunk == nullptr) return layer == PtaLayer::kPointCount ? 0.0 : kNaN;
  return ValueAt(layer, chunk->data, LocalOffset(LocalOf(cell.i), LocalOf(cell.j)));
}

double PtaMap::ValueAt(PtaLayer layer, const ChunkData& d, int o) const {
  if (layer == PtaLayer::kPointCount) return d.count[o];
  if (!d.has_points.Test(o)) return kNaN;
  switch (layer) {
    case PtaLayer::kScore: return d.score[o];
    case PtaLayer::kObstacle:
      if (!d.evaluated.Test(o)) return kNaN;  // points, but no update since
      return d.obstacle.Test(o) ? 1.0 : 0.0;
    case PtaLayer::kMinZ:
    case PtaLayer::kMaxZ: {
      const int M = params_.M;
      const Extremes* slots = &d.slots[static_cast<size_t>(o) * M];
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int k = 0; k < d.used[o]; ++k) {
        const Extremes& e = slots[(d.newest[o] + M - k) % M];
        lo = std::min(lo, static_cast<double>(e.z_min));
        hi = std::max(hi, static_cast<double>(e.z_max));
      }
      return d.z0[o] + (layer == PtaLayer::kMinZ ? lo : hi);
    }
    default: return kNaN;
  }
}

Raster PtaMap::Rasterize(PtaLayer layer, const CellBox& box) const {
  Raster r = Raster::Unknown(box, params_.cell_size);
  if (layer == PtaLayer::kPointCount) r.values.setZero();
  grid_.FillRaster(&r, [&](const Grid::Chunk& c, int o) {
    return static_cast<float>(ValueAt(layer, c.data, o));
  });
  return r;
}

CellBox PtaMap::DataBounds() const { return grid_.MaskBounds(&ChunkData::has_points); }

size_t PtaMap::MemoryBytes() const {
  return grid_.size() * (sizeof(Grid::Chunk) +
                         static_cast<size_t>(kChunkCells) * params_.M * sizeof(Extremes));
}

}  // namespace rover
