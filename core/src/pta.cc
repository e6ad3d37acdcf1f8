#include "rover/core/pta.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "rover/core/param_check.h"

namespace rover {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kMaxScans = 64;

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// P(dz > delta) for dz ~ N(d, sigma), d = |observed difference| [resolved: one-sided, so that
// score > 1 - alpha is exactly the threshold test d > delta + z_(1-alpha) sigma; the two-sided
// P(|dz| > delta) adds the opposite tail, which for a drifted pose (sigma(25 s) = 0.32 m)
// labels pairs as obstacles that the test of the same section clears].
double PairScore(double d, double sigma, double delta) {
  return NormalCdf((d - delta) / sigma);
}

struct Record {
  double z;
  double t;
};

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
  grid_ = Grid(std::move(prototype));
}

inline void PtaMap::AddPointToCell(const Point& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
      !std::isfinite(p.t)) {
    ++points_dropped_;
    return;
  }
  if (!have_t0_) {
    t0_ = p.t;
    have_t0_ = true;
  }
  const double cs = params_.cell_size;
  const int64_t i = AxisIndex(p.x, cs);
  const int64_t j = AxisIndex(p.y, cs);
  Grid::Chunk& chunk = grid_.FindOrCreate(ChunkOf(i), ChunkOf(j));
  ChunkData& d = chunk.data;
  const int o = LocalOffset(LocalOf(i), LocalOf(j));
  const auto scan = static_cast<int64_t>(std::floor(p.t / params_.scan_period));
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
    d.newest[o] = static_cast<uint8_t>((d.newest[o] + 1) % M);
    d.used[o] = static_cast<uint8_t>(std::min(d.used[o] + 1, M));
    slots[d.newest[o]] = Extremes{scan, z, z, t, t};
  } else {
    // The newest scan, or (out-of-order input) an older one: its own slot if still kept,
    // else the newest slot. Each extreme keeps its own time, so the test stays exact.
    for (int k = 0; k < d.used[o]; ++k) {
      Extremes& c = slots[(d.newest[o] + M - k) % M];
      if (c.scan == scan) {
        e = &c;
        break;
      }
    }
    if (z < e->z_min) e->z_min = z, e->t_min = t;
    if (z > e->z_max) e->z_max = z, e->t_max = t;
  }
  d.count[o] += 1.0f;
  d.dirty.Set(o);
  if (!d.queued_dirty) {
    d.queued_dirty = true;
    dirty_chunks_.push_back(&chunk);
  }
  ++points_added_;
}

void PtaMap::AddPoint(const Point& p) { AddPointToCell(p); }

void PtaMap::AddPoints(std::span<const Point> points) {
  for (const Point& p : points) AddPointToCell(p);
}

float PtaMap::EvaluateCell(const Grid::Neighborhood& nb, int o) const {
  const ChunkData& centre = nb.at(0, 0)->data;
  if (!centre.has_points.Test(o)) return kNaN;
  const int M = params_.M;
  const int li = o & static_cast<int>(kChunkSide - 1);
  const int lj = o >> kChunkShift;
  std::array<Record, 9 * 2 * kMaxScans> recs;
  int n = 0;
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      auto [chunk, no] = nb.Resolve(li + di, lj + dj);
      if (chunk == nullptr || !chunk->data.has_points.Test(no)) continue;
      const ChunkData& d = chunk->data;
      const Extremes* slots = &d.slots[static_cast<size_t>(no) * M];
      for (int k = 0; k < d.used[no]; ++k) {
        const Extremes& e = slots[(d.newest[no] + M - k) % M];
        recs[n++] = {d.z0[no] + e.z_min, t0_ + e.t_min};
        recs[n++] = {d.z0[no] + e.z_max, t0_ + e.t_max};
        t_lo = std::min({t_lo, recs[n - 2].t, recs[n - 1].t});
        t_hi = std::max({t_hi, recs[n - 2].t, recs[n - 1].t});
      }
    }
  }
  std::sort(recs.begin(), recs.begin() + n,
            [](const Record& a, const Record& b) { return a.z < b.z || (a.z == b.z && a.t < b.t); });
  // Branch and bound over pairs by height difference: P(dz > delta) grows with |d|, and
  // over the pair's possible sigma in [sigma(0), sigma(t_hi - t_lo)] it is largest at the
  // smallest sigma when d > delta and at the largest when d < delta.
  const double delta = params_.delta;
  const double sigma_min = PtaSigma(params_, 0.0);
  const double sigma_max = PtaSigma(params_, t_hi - t_lo);
  auto upper = [&](double d) {
    return PairScore(d, d < delta ? sigma_max : sigma_min, delta);
  };
  double best = PairScore(0.0, sigma_min, delta);  // any single point with itself
  for (int a = 0; a < n; ++a) {
    if (upper(recs[n - 1].z - recs[a].z) <= best) break;
    for (int b = n - 1; b > a; --b) {
      const double d = recs[b].z - recs[a].z;
      if (upper(d) <= best) break;
      best = std::max(best, PairScore(d, PtaSigma(params_, recs[b].t - recs[a].t), delta));
    }
  }
  return static_cast<float>(best);
}

PtaUpdateStats PtaMap::Update() {
  PtaUpdateStats stats;
  std::vector<Grid::Chunk*> queue;
  for (Grid::Chunk* c : dirty_chunks_) {
    grid_.Spread(*c, c->data.dirty, 1, &ChunkData::eval_mark, &ChunkData::queued_eval, queue);
    c->data.dirty.Clear();
    c->data.queued_dirty = false;
  }
  dirty_chunks_.clear();
  for (Grid::Chunk* c : queue) {
    const Grid::Neighborhood nb = grid_.NeighborhoodOf(*c);
    c->data.eval_mark.ForEach([&](int o) { c->data.score[o] = EvaluateCell(nb, o); });
    stats.cells_evaluated += c->data.eval_mark.Count();
    c->data.eval_mark.Clear();
    c->data.queued_eval = false;
  }
  return stats;
}

PtaUpdateStats PtaMap::RecomputeAll() {
  for (Grid::Chunk* c : grid_.chunks()) {
    c->data.dirty = c->data.has_points;
    if (!c->data.queued_dirty) {
      c->data.queued_dirty = true;
      dirty_chunks_.push_back(c);
    }
  }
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
      if (std::isnan(d.score[o])) return kNaN;
      return d.score[o] > 1.0 - params_.alpha ? 1.0 : 0.0;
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
