#include "rover/core/roughness.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "rover/core/param_check.h"
#include "rover/core/point_ingest.h"

namespace rover {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

constexpr std::array<std::string_view, kNumRoughnessLayers> kLayerNames = {
    "point_count",  "plane_height",     "plane_a",      "plane_b",
    "normal_x",     "normal_y",         "normal_z",     "height_range",
    "residual",     "residual_quality", "coverage",     "slope",
    "slope_smoothness", "beta",         "gamma",        "normal_agreement",
    "max_step",     "window_slope",     "s_center",     "smoothness",
    "roughness"};

// x^e for x >= 0; the paper's integer exponents (eta = 4, psi = 2) by multiplication, which
// is exact where std::pow is merely close, and several times faster.
double Power(double x, double e) {
  if (e == 2.0) return x * x;
  if (e == 4.0) {
    const double x2 = x * x;
    return x2 * x2;
  }
  return std::pow(x, e);
}

// Asks for the cache line of `p`, to be read or written soon.
inline void Prefetch(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p, 1);
#else
  (void)p;
#endif
}

// The same for a cell's sums: 104 bytes, two lines (three for some cells).
inline void PrefetchSums(const void* sums) {
  Prefetch(sums);
  Prefetch(static_cast<const char*>(sums) + 64);
  Prefetch(static_cast<const char*>(sums) + 103);
}

// nb.ForEachInWindow(offset, k, f), with the window of the paper's K = 1 (the default) known
// at compile time, so that its 8 neighbours are unrolled; the same visits in the same order.
template <typename Neighborhood, typename F>
inline void ForEachInWindow(const Neighborhood& nb, int offset, int k, F&& f) {
  if (k == 1) {
    nb.ForEachInWindow(offset, 1, f);
  } else {
    nb.ForEachInWindow(offset, k, f);
  }
}

}  // namespace

void RoughnessParams::Validate() const {
  const char* s = "RoughnessParams";
  CheckRange(s, "cell_size", cell_size, 1e-3, 100.0, "m");
  CheckRange(s, "K", K, 1, static_cast<int>(kChunkSide), "cells");
  const double omega_max = cell_size * cell_size / 12.0;
  if (!(omega >= 0.0 && omega < omega_max)) {
    std::ostringstream m;
    m << s << ".omega = " << omega << " m^2 is out of range: expected 0 <= omega < "
      << "cell_size^2 / 12 = " << omega_max
      << " m^2 (the (x, y) variance of a uniformly covered cell; the paper's 0.0008 m^2 "
         "needs cells of 0.098 m or more)";
    throw std::invalid_argument(m.str());
  }
  CheckRangeOpen(s, "roll_limit", roll_limit, 0.0, kPi / 2, "rad");
  CheckRangeOpen(s, "pitch_limit", pitch_limit, 0.0, kPi / 2, "rad");
  CheckRangeOpen(s, "eta", eta, 0.0, 1e6, "");
  CheckRangeOpen(s, "delta", delta, 0.0, 1e3, "m");
  const double alpha_min = 1.0 / ((2.0 * K + 1) * (2.0 * K + 1));
  CheckRange(s, "alpha", alpha, alpha_min, 1.0, "");
  if (!(psi > 1.0 && psi < 1e6)) {
    std::ostringstream m;
    m << s << ".psi = " << psi << " is out of range: expected psi > 1 (Eq. 22)";
    throw std::invalid_argument(m.str());
  }
  CheckRangeOpen(s, "residual_scale", residual_scale, 0.0, 1e6, "");
  CheckRange(s, "singular_tolerance", singular_tolerance, 0.0, 1.0, "");
  CheckRange(s, "forget_time_constant", forget_time_constant, 0.0, 1e12, "s");
}

std::string_view LayerName(RoughnessLayer layer) {
  return kLayerNames[static_cast<size_t>(layer)];
}

std::optional<RoughnessLayer> ParseRoughnessLayer(std::string_view name) {
  for (int i = 0; i < kNumRoughnessLayers; ++i) {
    if (kLayerNames[i] == name) return static_cast<RoughnessLayer>(i);
  }
  return std::nullopt;
}

RoughnessMap::RoughnessMap(const RoughnessParams& params, bool hazard_evidence)
    : params_(params), hazard_evidence_(hazard_evidence) {
  params_.Validate();
  tan_roll_limit_ = std::tan(params_.roll_limit);
  tan_pitch_limit_ = std::tan(params_.pitch_limit);
  inv_tan_slope_limit_ = 1.0 / std::min(tan_roll_limit_, tan_pitch_limit_);
  const double uniform_var = params_.cell_size * params_.cell_size / 12.0;
  min_det_ = params_.singular_tolerance * uniform_var * uniform_var;
  well_fit_residual_ = std::pow(10.0, -params_.residual_scale);
  inv_delta_ = 1.0 / params_.delta;
  ChunkData prototype;
  prototype.layers.fill(kNaN);
  grid_ = Grid(std::move(prototype));
}

inline bool RoughnessMap::Locate(const Point& p, Target* target) {
  if (!TakePoint(p, &dropped_)) return false;
  const double cs = params_.cell_size;
  const int64_t i = AxisIndex(p.x, cs);
  const int64_t j = AxisIndex(p.y, cs);
  target->chunk = &grid_.FindOrCreate(ChunkOf(i), ChunkOf(j));
  target->offset = LocalOffset(LocalOf(i), LocalOf(j));
  target->x = p.x - CellCenter(i, cs);
  target->y = p.y - CellCenter(j, cs);
  return true;
}

inline void RoughnessMap::Accumulate(const Target& target, const Point& p) {
  Grid::Chunk& chunk = *target.chunk;
  ChunkData& d = chunk.data;
  const int o = target.offset;
  CellSums& s = d.sums[o];
  if (s.n == 0.0) {
    s.z0 = p.z;
    s.t_last = p.t;
    d.has_points.Set(o);
    ++cells_with_points_;
  } else if (params_.forget_time_constant > 0.0 && p.t > s.t_last) {
    const double f = std::exp(-(p.t - s.t_last) / params_.forget_time_constant);
    s.n *= f, s.sx *= f, s.sy *= f, s.sz *= f, s.sxx *= f;
    s.sxy *= f, s.syy *= f, s.sxz *= f, s.syz *= f, s.szz *= f;
    s.t_last = p.t;
    // A range cannot decay: after a gap that leaves the older points less than half their
    // weight it starts again. Points that come often enough never leave such a gap, so with
    // forgetting on the range can outlive what the sums still weigh (roughness.h).
    if (f < 0.5) s.z_lo = s.z_hi = static_cast<float>(p.z - s.z0);
  }
  const double x = target.x;
  const double y = target.y;
  const double z = p.z - s.z0;
  s.z_lo = std::min(s.z_lo, static_cast<float>(z));
  s.z_hi = std::max(s.z_hi, static_cast<float>(z));
  s.n += 1.0;
  s.sx += x, s.sy += y, s.sz += z;
  s.sxx += x * x, s.sxy += x * y, s.syy += y * y;
  s.sxz += x * z, s.syz += y * z, s.szz += z * z;
  Grid::MarkCell(chunk, o, &ChunkData::dirty, &ChunkData::queued_dirty, dirty_chunks_);
  ++points_added_;
}

void RoughnessMap::AddPoint(const Point& p) {
  Target target;
  if (Locate(p, &target)) Accumulate(target, p);
}

void RoughnessMap::AddPoints(std::span<const Point> points) {
  // A block at a time (point_ingest.h): every point's cell first, with a prefetch of its sums,
  // then the sums in input order, so every sum is the same as one point at a time.
  IngestInBlocks<Target>(
      points,
      [&](const Point& p, Target* t) {
        if (!Locate(p, t)) return false;
        PrefetchSums(&t->chunk->data.sums[t->offset]);
        return true;
      },
      [&](const Target& t, const Point& p) { Accumulate(t, p); });
}

void RoughnessMap::FitCell(ChunkData& d, int o) const {
  const CellSums& s = d.sums[o];
  auto set = [&](RoughnessLayer l, double v) { Stored(d, l, o) = static_cast<float>(v); };
  // Centred moments: solving Eq. 2 through the covariance is the same least-squares plane,
  // without the cancellation of the raw 3 x 3 normal matrix. |det F| = n^3 det(cov), so
  // "F singular" is tested on det(cov), relative to a uniformly covered cell.
  const double n = s.n;
  bool plane = n >= 3.0;
  double cxx = 0, cxy = 0, cyy = 0, det = 0, a = 0, b = 0, c = 0, residual = 0;
  if (plane) {
    const double mx = s.sx / n, my = s.sy / n, mz = s.sz / n;
    cxx = s.sxx / n - mx * mx;
    cxy = s.sxy / n - mx * my;
    cyy = s.syy / n - my * my;
    const double cxz = s.sxz / n - mx * mz;
    const double cyz = s.syz / n - my * mz;
    const double czz = s.szz / n - mz * mz;
    det = cxx * cyy - cxy * cxy;
    plane = det > min_det_;
    if (plane) {
      a = (cyy * cxz - cxy * cyz) / det;
      b = (cxx * cyz - cxy * cxz) / det;
      c = mz - a * mx - b * my;
      // SSE / n at the least-squares solution [resolved: residual = mean squared error];
      // rounding can leave a tiny negative.
      residual = std::max(0.0, czz - a * cxz - b * cyz);
    }
  }
  if (!plane) {
    d.has_plane.Reset(o);
    d.terms[o] = NeighborTerms{};  // nz = 0 marks "no plane" to the neighbours' window visits
    for (int l = kFirstStored; l < kNumRoughnessLayers; ++l) {
      Stored(d, static_cast<RoughnessLayer>(l), o) = kNaN;
    }
    return;
  }
  d.has_plane.Set(o);
  d.a[o] = a;
  d.b[o] = b;
  NeighborTerms& terms = d.terms[o];
  terms.height = c + s.z0;
  const double inv_norm = 1.0 / std::sqrt(a * a + b * b + 1.0);  // Eq. 3
  terms.nx = static_cast<float>(-a * inv_norm);
  terms.ny = static_cast<float>(-b * inv_norm);
  terms.nz = static_cast<float>(inv_norm);

  // Eq. 6-7: log-scaled residual quality; q >= 1 (quality 1) for residual <= 10^-scale.
  const double residual_quality =
      residual <= well_fit_residual_
          ? 1.0
          : std::clamp(std::log10(1.0 / residual) / params_.residual_scale, 0.0, 1.0);
  // Eq. 8-9: both eigenvalues of the (x, y) covariance must exceed omega.
  const double half_trace = 0.5 * (cxx + cyy);
  const double lambda_min =
      half_trace - std::sqrt(std::max(0.0, half_trace * half_trace - det));
  const double coverage = lambda_min > params_.omega ? 1.0 : 0.0;
  // Eq. 10-11 [resolved: the limits are angles, compared as gradients].
  const double slope = std::max(std::abs(a) / tan_roll_limit_, std::abs(b) / tan_pitch_limit_);
  const double s_slope = slope >= 1.0 ? 0.0 : 1.0 - Power(slope, params_.eta);

  set(RoughnessLayer::kResidual, residual);
  set(RoughnessLayer::kResidualQuality, residual_quality);
  set(RoughnessLayer::kCoverage, coverage);
  set(RoughnessLayer::kSlope, slope);
  set(RoughnessLayer::kSlopeSmoothness, s_slope);
  const double beta = n * residual_quality * coverage;  // Eq. 19
  terms.beta = static_cast<float>(beta);
  terms.beta_slope = static_cast<float>(beta * s_slope);
  set(RoughnessLayer::kBeta, beta);
  set(RoughnessLayer::kGamma, residual_quality * coverage * s_slope);  // Eq. 17
}

void RoughnessMap::ScoreCell(const Grid::Neighborhood& nb, int o) const {
  ChunkData& d = nb.at(0, 0)->data;
  if (!d.has_plane.Test(o)) {
    Stored(d, RoughnessLayer::kSCenter, o) = kNaN;
    Stored(d, RoughnessLayer::kNormalAgreement, o) = kNaN;
    Stored(d, RoughnessLayer::kMaxStep, o) = kNaN;
    Stored(d, RoughnessLayer::kWindowSlope, o) = kNaN;
    return;
  }
  if (hazard_evidence_) ScoreHazardEvidence(nb, o);
  const double cs = params_.cell_size;
  const NeighborTerms& c = d.terms[o];
  const double a = d.a[o], b = d.b[o];
  const double inv_delta = inv_delta_;
  double weighted = 0.0, beta_star = 0.0, normal_sum = 0.0;
  int normal_count = 0;
  // A neighbour without a plane (zeroed terms: nz = 0) contributes nothing, nor one without
  // weight (beta = 0) to Eq. 16 and 18. Which neighbours those are is as random as the
  // terrain, so every neighbour's terms are combined and the nothing is an exact 0 added
  // (selected, not branched on): the sums are of terms >= 0 from +0, so adding +0 changes
  // none of them, and they are the same sums in the same order.
  auto visit = [&](const ChunkData& e, int no, int di, int dj) {
    const NeighborTerms& n = e.terms[no];
    const bool plane = n.nz > 0.0f;
    const bool weight = plane && !(n.beta <= 0.0f);
    const double s_n = std::abs(static_cast<double>(c.nx) * n.nx +
                                static_cast<double>(c.ny) * n.ny +
                                static_cast<double>(c.nz) * n.nz);  // Eq. 4
    normal_sum += plane ? s_n : 0.0;
    normal_count += plane ? 1 : 0;
    // Eq. 12-15: the centre plane evaluated at the neighbour's centre against the
    // neighbour's own height there.
    const double mu_proj = a * (di * cs) + b * (dj * cs) + c.height;
    const double s_mu = 1.0 - std::min(std::abs(mu_proj - n.height) * inv_delta, 1.0);
    weighted += weight ? s_n * s_mu * n.beta_slope : 0.0;
    beta_star += weight ? static_cast<double>(n.beta) : 0.0;  // Eq. 18
  };
  ForEachInWindow(nb, o, params_.K, visit);
  const double gamma = Stored(d, RoughnessLayer::kGamma, o);
  // Eq. 16 [resolved: no weighted neighbour (beta* = 0) leaves s_center unknown].
  Stored(d, RoughnessLayer::kSCenter, o) =
      beta_star > 0.0 ? static_cast<float>(gamma * weighted / beta_star) : kNaN;
  Stored(d, RoughnessLayer::kNormalAgreement, o) =
      normal_count > 0 ? static_cast<float>(normal_sum / normal_count) : kNaN;
}

void RoughnessMap::ScoreHazardEvidence(const Grid::Neighborhood& nb, int o) const {
  ChunkData& d = nb.at(0, 0)->data;
  const double cs = params_.cell_size;
  const NeighborTerms& c = d.terms[o];
  const double a = d.a[o], b = d.b[o];
  // The window's plane h = p x + q y + r through the cell heights at the cells' centres
  // (metres from the centre cell's centre; heights relative to its own), by least squares.
  double n = 1, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, sh = 0, sxh = 0, syh = 0;
  double max_step = 0.0;
  ForEachInWindow(nb, o, params_.K, [&](const ChunkData& e, int no, int di, int dj) {
    const NeighborTerms& t = e.terms[no];
    if (!(t.nz > 0.0f)) return;  // no plane
    const double x = di * cs, y = dj * cs, h = t.height - c.height;
    max_step = std::max(max_step, std::abs(a * x + b * y - h));  // Eq. 12-15's difference
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
    sh += h, sxh += x * h, syh += y * h;
  });
  // No neighbour with a plane (n still 1): no step is known.
  Stored(d, RoughnessLayer::kMaxStep, o) = n > 1 ? static_cast<float>(max_step) : kNaN;
  // Centred normal equations for p and q (r eliminated).
  const double cxx = sxx - sx * sx / n, cxy = sxy - sx * sy / n, cyy = syy - sy * sy / n;
  const double cxh = sxh - sx * sh / n, cyh = syh - sy * sh / n;
  const double det = cxx * cyy - cxy * cxy;
  // Heights on a line (or fewer than 3) do not fix a plane: a determinant that vanishes
  // against a full window's (36 cs^4 at K = 1).
  if (!(det > 1e-9 * cs * cs * cs * cs)) {
    Stored(d, RoughnessLayer::kWindowSlope, o) = kNaN;
    return;
  }
  const double p = (cyy * cxh - cxy * cyh) / det, q = (cxx * cyh - cxy * cxh) / det;
  Stored(d, RoughnessLayer::kWindowSlope, o) =
      static_cast<float>(std::hypot(p, q) * inv_tan_slope_limit_);
}

void RoughnessMap::SmoothCell(const Grid::Neighborhood& nb, int o) const {
  ChunkData& d = nb.at(0, 0)->data;
  const float s_center = Stored(d, RoughnessLayer::kSCenter, o);
  if (std::isnan(s_center)) {
    Stored(d, RoughnessLayer::kSmoothness, o) = kNaN;
    Stored(d, RoughnessLayer::kRoughness, o) = kNaN;
    return;
  }
  double sum = 0.0;
  int count = 0;
  // Unknown neighbours add an exact 0 (selected, as in ScoreCell: s_center >= 0).
  ForEachInWindow(nb, o, params_.K, [&](const ChunkData& e, int no, int, int) {
    const float v = Stored(e, RoughnessLayer::kSCenter, no);
    const bool known = !std::isnan(v);
    sum += known ? static_cast<double>(v) : 0.0;
    count += known ? 1 : 0;
  });
  // Eq. 20-21 over the neighbours whose s_center is known. alpha is bounded below by
  // 1 / (n + 1) for the n neighbours actually present, so the centre never weighs less than
  // an equal share [resolved: the paper's bound uses the full window].
  double s = s_center;
  if (count > 0) {
    const double alpha = std::max(params_.alpha, 1.0 / (count + 1));
    s = alpha * s_center + (1.0 - alpha) * (sum / count);
  }
  s = std::clamp(s, 0.0, 1.0);
  Stored(d, RoughnessLayer::kSmoothness, o) = static_cast<float>(s);
  Stored(d, RoughnessLayer::kRoughness, o) =
      static_cast<float>(1.0 - Power(s, params_.psi));  // Eq. 22-23
}

RoughnessUpdateStats RoughnessMap::Update() {
  RoughnessUpdateStats stats;
  // 1. Refit the cells that received points (docs/algorithms.md §2-3).
  // The sums were written at ingest, long enough ago to have left the cache: each is asked
  // for some cells ahead of its fit.
  stats.cells_fitted = Grid::ForEachMarkedPrefetched(
      dirty_chunks_, &ChunkData::dirty,
      [](const ChunkData& d, int o) { PrefetchSums(&d.sums[o]); },
      [&](ChunkData& d, int o) { FitCell(d, o); }, &scratch_cells_);
  // 2. s_center depends on the planes within K: rescore the dirty cells' K-neighbourhoods.
  std::vector<Grid::Chunk*> score_queue;
  for (Grid::Chunk* c : dirty_chunks_) {
    grid_.Spread(*c, c->data.dirty, params_.K, &ChunkData::score_mark,
                 &ChunkData::queued_score, score_queue);
    Grid::Release(*c, &ChunkData::dirty, &ChunkData::queued_dirty);
  }
  dirty_chunks_.clear();
  stats.cells_scored = grid_.VisitMarked(
      score_queue, &ChunkData::score_mark,
      [&](const Grid::Neighborhood& nb, int o) { ScoreCell(nb, o); });
  // 3. s and r depend on s_center within K: smooth the rescored cells' K-neighbourhoods.
  std::vector<Grid::Chunk*> smooth_queue;
  for (Grid::Chunk* c : score_queue) {
    grid_.Spread(*c, c->data.score_mark, params_.K, &ChunkData::smooth_mark,
                 &ChunkData::queued_smooth, smooth_queue);
    Grid::Release(*c, &ChunkData::score_mark, &ChunkData::queued_score);
  }
  stats.cells_smoothed = grid_.VisitMarked(
      smooth_queue, &ChunkData::smooth_mark,
      [&](const Grid::Neighborhood& nb, int o) { SmoothCell(nb, o); });
  last_updated_.clear();
  for (Grid::Chunk* c : smooth_queue) {
    last_updated_.push_back({c->ci, c->cj, c->data.smooth_mark});
    Grid::Release(*c, &ChunkData::smooth_mark, &ChunkData::queued_smooth);
  }
  return stats;
}

RoughnessUpdateStats RoughnessMap::RecomputeAll() {
  grid_.MarkAll(&ChunkData::has_points, &ChunkData::dirty, &ChunkData::queued_dirty,
                dirty_chunks_);
  return Update();
}

double RoughnessMap::Value(RoughnessLayer layer, CellIndex cell) const {
  const Grid::Chunk* chunk = grid_.Find(ChunkOf(cell.i), ChunkOf(cell.j));
  if (chunk == nullptr) return layer == RoughnessLayer::kPointCount ? 0.0 : kNaN;
  return ValueAt(layer, chunk->data, LocalOffset(LocalOf(cell.i), LocalOf(cell.j)));
}

void RoughnessMap::Values(std::span<const RoughnessLayer> layers, CellIndex cell,
                          std::span<double> out) const {
  const Grid::Chunk* chunk = grid_.Find(ChunkOf(cell.i), ChunkOf(cell.j));
  const int o = LocalOffset(LocalOf(cell.i), LocalOf(cell.j));
  for (size_t k = 0; k < layers.size() && k < out.size(); ++k) {
    out[k] = chunk == nullptr ? (layers[k] == RoughnessLayer::kPointCount ? 0.0 : kNaN)
                              : ValueAt(layers[k], chunk->data, o);
  }
}

double RoughnessMap::ValueAt(RoughnessLayer layer, const ChunkData& d, int o) const {
  if (layer == RoughnessLayer::kPointCount) return d.sums[o].n;
  if (layer == RoughnessLayer::kHeightRange) {
    return d.has_points.Test(o) ? static_cast<double>(d.sums[o].z_hi) - d.sums[o].z_lo : kNaN;
  }
  if (static_cast<int>(layer) >= kFirstStored) return Stored(d, layer, o);
  if (!d.has_plane.Test(o)) return kNaN;
  switch (layer) {
    case RoughnessLayer::kPlaneHeight: return d.terms[o].height;
    case RoughnessLayer::kPlaneA: return d.a[o];
    case RoughnessLayer::kPlaneB: return d.b[o];
    case RoughnessLayer::kNormalX: return d.terms[o].nx;
    case RoughnessLayer::kNormalY: return d.terms[o].ny;
    case RoughnessLayer::kNormalZ: return d.terms[o].nz;
    default: return kNaN;
  }
}

Raster RoughnessMap::Rasterize(RoughnessLayer layer, const CellBox& box) const {
  Raster r = Raster::Unknown(box, params_.cell_size);
  if (layer == RoughnessLayer::kPointCount) r.values.setZero();
  grid_.FillRaster(&r, [&](const Grid::Chunk& c, int o) {
    return static_cast<float>(ValueAt(layer, c.data, o));
  });
  return r;
}

CellBox RoughnessMap::DataBounds() const { return grid_.MaskBounds(&ChunkData::has_points); }

size_t RoughnessMap::MemoryBytes() const {
  return grid_.size() * sizeof(Grid::Chunk) + dirty_chunks_.capacity() * sizeof(void*);
}

}  // namespace rover
