#include "rover/core/gestalt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>

#include "rover/core/param_check.h"

namespace rover {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

constexpr std::array<std::string_view, kNumGestaltLayers> kLayerNames = {
    "patch_points",       "plane_height", "tilt",      "step",     "residual", "step_goodness",
    "tilt_goodness",      "roughness_goodness",        "goodness", "certainty", "hazard"};

// The window half-width: the largest k with k cells <= patch_radius. The relative 1e-9 lets a
// radius of a whole number of cells (0.6 m at 0.2 m) reach that many despite rounding
// (0.6 / 0.2 = 2.9999999999999996).
int WindowHalfWidth(double patch_radius, double cell_size) {
  return static_cast<int>(std::floor(patch_radius / cell_size * (1.0 + 1e-9)));
}

// 1 at or below `safe`, 0 at or above `unsafe`, linear between.
double Goodness(double value, double safe, double unsafe) {
  if (value <= safe) return 1.0;
  if (value >= unsafe) return 0.0;
  return (unsafe - value) / (unsafe - safe);
}

// Throws unless lo < value <= hi, saying which parameter lo is.
void CheckAbove(std::string_view name, double value, std::string_view lo_name, double lo,
                double hi, std::string_view unit) {
  if (value > lo && value <= hi) return;
  std::ostringstream m;
  m << "GestaltParams." << name << " = " << value << " " << unit
    << " is out of range: expected " << lo_name << " = " << lo << " < " << name << " <= " << hi;
  throw std::invalid_argument(m.str());
}

}  // namespace

void GestaltParams::Validate() const {
  const char* s = "GestaltParams";
  CheckRange(s, "cell_size", cell_size, 1e-3, 100.0, "m");
  const int k = WindowHalfWidth(patch_radius, cell_size);
  if (!(patch_radius >= 0.5 * cell_size && k <= kChunkSide)) {
    std::ostringstream m;
    m << s << ".patch_radius = " << patch_radius << " m is out of range: expected cell_size / 2 = "
      << 0.5 * cell_size << " <= patch_radius < " << kChunkSide + 1 << " cells = "
      << (kChunkSide + 1) * cell_size << " m (the update's window spans at most one chunk)";
    throw std::invalid_argument(m.str());
  }
  CheckRange(s, "step_safe", step_safe, 0.0, 1e3, "m");
  CheckAbove("step_unsafe", step_unsafe, "step_safe", step_safe, 1e3, "m");
  CheckRange(s, "tilt_safe", tilt_safe, 0.0, kPi / 2, "rad");
  CheckAbove("tilt_unsafe", tilt_unsafe, "tilt_safe", tilt_safe, kPi / 2, "rad");
  CheckRange(s, "roughness_safe", roughness_safe, 0.0, 1e3, "m");
  CheckAbove("roughness_unsafe", roughness_unsafe, "roughness_safe", roughness_safe, 1e3, "m");
  CheckRange(s, "min_points", min_points, 3, 1000000000, "");
  if (!(min_spread >= 0.0 && min_spread < 0.5 * patch_radius)) {
    std::ostringstream m;
    m << s << ".min_spread = " << min_spread << " m is out of range: expected 0 <= min_spread < "
      << "patch_radius / 2 = " << 0.5 * patch_radius
      << " m (about the spread of a fully covered disc)";
    throw std::invalid_argument(m.str());
  }
  CheckRange(s, "full_certainty_points", full_certainty_points, 1.0, 1e9, "");
  CheckRange(s, "singular_tolerance", singular_tolerance, 0.0, 1.0, "");
}

std::string_view LayerName(GestaltLayer layer) { return kLayerNames[static_cast<size_t>(layer)]; }

std::optional<GestaltLayer> ParseGestaltLayer(std::string_view name) {
  for (int i = 0; i < kNumGestaltLayers; ++i) {
    if (kLayerNames[i] == name) return static_cast<GestaltLayer>(i);
  }
  return std::nullopt;
}

GestaltMap::GestaltMap(const GestaltParams& params) : params_(params) {
  params_.Validate();
  window_ = WindowHalfWidth(params_.patch_radius, params_.cell_size);
  // The disc in cells, with the same rounding allowance as the window.
  const double r = params_.patch_radius / params_.cell_size;
  const double r2 = r * r * (1.0 + 2e-9);
  const int w = static_cast<int>(kChunkSide) + 2 * window_;
  disc_.push_back({0, 0, 0});
  for (int dj = -window_; dj <= window_; ++dj) {
    for (int di = -window_; di <= window_; ++di) {
      if ((di != 0 || dj != 0) && di * di + dj * dj <= r2) disc_.push_back({di, dj, dj * w + di});
    }
  }
  patch_.resize(disc_.size());
  halo_.resize(static_cast<size_t>(w) * w);
  const double disc_var = 0.25 * params_.patch_radius * params_.patch_radius;
  min_det_ = params_.singular_tolerance * disc_var * disc_var;
  min_lambda_ = params_.min_spread * params_.min_spread;
  ChunkData prototype;
  prototype.height.fill(std::numeric_limits<double>::quiet_NaN());
  prototype.layers.fill(kNaN);
  std::fill_n(&Stored(prototype, GestaltLayer::kPatchPoints, 0), kChunkCells, 0.0f);
  grid_ = Grid(std::move(prototype));
}

inline bool GestaltMap::Locate(const Point& p, Target* target) {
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

inline void GestaltMap::Accumulate(const Target& target, const Point& p) {
  Grid::Chunk& chunk = *target.chunk;
  ChunkData& d = chunk.data;
  const int o = target.offset;
  CellSums& s = d.sums[o];
  if (s.n == 0.0) {
    s.z0 = p.z;
    d.has_points.Set(o);
    ++cells_with_points_;
  }
  const double x = target.x;
  const double y = target.y;
  const double z = p.z - s.z0;
  s.n += 1.0;
  s.sx += x, s.sy += y, s.sz += z;
  s.sxx += x * x, s.sxy += x * y, s.syy += y * y;
  s.sxz += x * z, s.syz += y * z, s.szz += z * z;
  s.z_min = std::min(s.z_min, z);  // z = 0 for the first point: both start at it
  s.z_max = std::max(s.z_max, z);
  Grid::MarkCell(chunk, o, &ChunkData::dirty, &ChunkData::queued_dirty, dirty_chunks_);
  ++points_added_;
}

void GestaltMap::AddPoint(const Point& p) {
  Target target;
  if (Locate(p, &target)) Accumulate(target, p);
}

void GestaltMap::AddPoints(std::span<const Point> points) {
  IngestInBlocks<Target>(
      points,
      [&](const Point& p, Target* t) {
        if (!Locate(p, t)) return false;
        PrefetchForWrite(&t->chunk->data.sums[t->offset], sizeof(CellSums));
        return true;
      },
      [&](const Target& t, const Point& p) { Accumulate(t, p); });
}

void GestaltMap::Summarize(ChunkData& d, int o) {
  const CellSums& s = d.sums[o];
  CellMoments& m = d.moments[o];
  const double inv_n = 1.0 / s.n;
  m.n = s.n;
  m.mx = s.sx * inv_n, m.my = s.sy * inv_n, m.mz = s.sz * inv_n;
  // Centred sums from cell-local ones: small numbers (|x|, |y| <= cs / 2), little cancellation;
  // rounding can leave a tiny negative on the diagonal.
  m.cxx = std::max(0.0, s.sxx - s.sx * m.mx);
  m.cxy = s.sxy - s.sx * m.my;
  m.cyy = std::max(0.0, s.syy - s.sy * m.my);
  m.cxz = s.sxz - s.sx * m.mz;
  m.cyz = s.syz - s.sy * m.mz;
  m.czz = std::max(0.0, s.szz - s.sz * m.mz);
  m.z0 = s.z0, m.z_min = s.z_min, m.z_max = s.z_max;
}

void GestaltMap::MarkWindow(const Grid::Chunk& chunk, std::vector<Grid::Chunk*>& queue) {
  // As ChunkedGrid::Spread, but a chunk the window reaches is created if missing: a cell with
  // no points of its own is assessed from its neighbours', so every chunk within the window of
  // a cell with points must exist by the end of the update that gave it its first point. Then
  // an incremental map holds the same cells as one recomputed from scratch.
  std::array<ChunkMask, 9> grown{};
  std::array<ChunkMask*, 9> targets{};
  for (int s = 0; s < 9; ++s) targets[s] = &grown[s];
  const uint32_t reached = DilateMask(chunk.data.dirty, window_, targets);
  for (int s = 0; s < 9; ++s) {
    if (!(reached >> s & 1u)) continue;
    Grid::Chunk& c = grid_.FindOrCreate(chunk.ci + s % 3 - 1, chunk.cj + s / 3 - 1);
    for (int r = 0; r < kChunkSide; ++r) c.data.assess_mark.rows[r] |= grown[s].rows[r];
    if (!c.data.queued_assess) {
      c.data.queued_assess = true;
      queue.push_back(&c);
    }
  }
}

void GestaltMap::BuildHalo(const Grid::Chunk& chunk) {
  const Grid::Neighborhood nb = grid_.NeighborhoodOf(chunk);
  const int k = window_, w = static_cast<int>(kChunkSide) + 2 * k;
  for (int hj = 0; hj < w; ++hj) {
    for (int hi = 0; hi < w; ++hi) {
      auto [c, o] = nb.Resolve(hi - k, hj - k);
      halo_[static_cast<size_t>(hj * w + hi)] = c == nullptr ? &no_points_ : &c->data.moments[o];
    }
  }
}

GestaltMap::PatchFit GestaltMap::GatherPatch(int o) {
  const int k = window_, w = static_cast<int>(kChunkSide) + 2 * k;
  const CellMoments* const* halo =
      halo_.data() + ((o >> kChunkShift) + k) * w + (o & (static_cast<int>(kChunkSide) - 1)) + k;
  const double cs = params_.cell_size;
  // Locals, not members, in the loop: stores to members could alias the halo for the compiler.
  PatchCell* out = patch_.data();
  size_t count = 0;
  double n = 0, sx = 0, sy = 0, sz = 0, z_ref = 0;
  for (const DiscOffset& q : disc_) {
    const CellMoments* m = halo[q.halo];
    if (m->n == 0.0) continue;
    // The reference height: the first cell's z0 (c's own when it has points).
    if (count == 0) z_ref = m->z0;
    const PatchCell p{m, q.di * cs, q.dj * cs, m->z0 - z_ref};
    out[count++] = p;
    n += m->n;
    sx += m->n * (m->mx + p.dx), sy += m->n * (m->my + p.dy), sz += m->n * (m->mz + p.dz);
  }
  patch_size_ = count;
  PatchFit fit;
  fit.n = n;
  fit.z_ref = z_ref;
  if (n > 0.0) fit.mx = sx / n, fit.my = sy / n, fit.mz = sz / n;
  return fit;
}

void GestaltMap::FitPatch(PatchFit* fit_ptr) const {
  PatchFit& fit = *fit_ptr;
  const double n = fit.n;
  if (n < params_.min_points) return;
  // The centred moments about the mean (parallel-axis rule), in the patch frame.
  const double mx = fit.mx, my = fit.my, mz = fit.mz;
  double cxx = 0, cxy = 0, cyy = 0, cxz = 0, cyz = 0, czz = 0;
  for (const PatchCell& p : std::span(patch_.data(), patch_size_)) {
    const CellMoments& m = *p.m;
    const double ex = m.mx + p.dx - mx, ey = m.my + p.dy - my, ez = m.mz + p.dz - mz;
    cxx += m.cxx + m.n * ex * ex, cxy += m.cxy + m.n * ex * ey, cyy += m.cyy + m.n * ey * ey;
    cxz += m.cxz + m.n * ex * ez, cyz += m.cyz + m.n * ey * ez, czz += m.czz + m.n * ez * ez;
  }
  cxx /= n, cxy /= n, cyy /= n, cxz /= n, cyz /= n, czz /= n;
  const double det = cxx * cyy - cxy * cxy;
  if (!(det > min_det_)) return;
  // The smaller eigenvalue as det / the larger: no cancellation when it is small.
  const double half_trace = 0.5 * (cxx + cyy);
  const double lambda_min =
      det / (half_trace + std::sqrt(std::max(0.0, half_trace * half_trace - det)));
  if (lambda_min < min_lambda_) return;
  fit.known = true;
  fit.a = (cyy * cxz - cxy * cyz) / det;
  fit.b = (cxx * cyz - cxy * cxz) / det;
  fit.h = mz - fit.a * mx - fit.b * my;
  fit.rms = std::sqrt(std::max(0.0, czz - fit.a * cxz - fit.b * cyz));
  // The step, conservatively (see the header): each cell's extremes against the plane at its
  // centre, widened by the plane's variation across the cell.
  const double spread = 0.5 * params_.cell_size * (std::abs(fit.a) + std::abs(fit.b));
  double hi = -std::numeric_limits<double>::infinity();
  double lo = std::numeric_limits<double>::infinity();
  for (const PatchCell& p : std::span(patch_.data(), patch_size_)) {
    const double offset = p.dz - (fit.a * p.dx + fit.b * p.dy + fit.h);
    hi = std::max(hi, p.m->z_max + offset + spread);
    lo = std::min(lo, p.m->z_min + offset - spread);
  }
  fit.step = hi - lo;
}

void GestaltMap::AssessCell(ChunkData& d, int o) {
  PatchFit fit = GatherPatch(o);
  FitPatch(&fit);
  auto set = [&](GestaltLayer l, double v) { Stored(d, l, o) = static_cast<float>(v); };
  set(GestaltLayer::kPatchPoints, fit.n);
  if (!fit.known) {
    d.height[o] = std::numeric_limits<double>::quiet_NaN();
    for (int l = static_cast<int>(GestaltLayer::kPlaneHeight); l < kNumGestaltLayers; ++l) {
      Stored(d, static_cast<GestaltLayer>(l), o) = kNaN;
    }
    return;
  }
  const GestaltParams& p = params_;
  const double tilt = std::atan(std::sqrt(fit.a * fit.a + fit.b * fit.b));
  const double g_step = Goodness(fit.step, p.step_safe, p.step_unsafe);
  const double g_tilt = Goodness(tilt, p.tilt_safe, p.tilt_unsafe);
  const double g_rough = Goodness(fit.rms, p.roughness_safe, p.roughness_unsafe);
  const double goodness = std::min({g_step, g_tilt, g_rough});
  d.height[o] = fit.h + fit.z_ref;  // its float slot stays NaN, unused
  set(GestaltLayer::kTilt, tilt);
  set(GestaltLayer::kStep, fit.step);
  set(GestaltLayer::kResidual, fit.rms);
  set(GestaltLayer::kStepGoodness, g_step);
  set(GestaltLayer::kTiltGoodness, g_tilt);
  set(GestaltLayer::kRoughnessGoodness, g_rough);
  set(GestaltLayer::kGoodness, goodness);
  set(GestaltLayer::kCertainty, std::min(1.0, fit.n / p.full_certainty_points));
  set(GestaltLayer::kHazard, 1.0 - goodness);
}

GestaltUpdateStats GestaltMap::Update() {
  GestaltUpdateStats stats;
  // 1. The moments of the cells that received points; their sums were written at ingest, long
  // enough ago to have left the cache, so each is asked for some cells ahead.
  stats.cells_summarized = Grid::ForEachMarkedPrefetched(
      dirty_chunks_, &ChunkData::dirty,
      [](const ChunkData& d, int o) {
        PrefetchForWrite(&d.sums[o], sizeof(CellSums));
        PrefetchForWrite(&d.moments[o], sizeof(CellMoments));
      },
      [](ChunkData& d, int o) { Summarize(d, o); }, &scratch_cells_);
  // 2. Every cell whose patch holds one of them.
  std::vector<Grid::Chunk*> assess_queue;
  for (Grid::Chunk* c : dirty_chunks_) {
    MarkWindow(*c, assess_queue);
    Grid::Release(*c, &ChunkData::dirty, &ChunkData::queued_dirty);
  }
  dirty_chunks_.clear();
  for (Grid::Chunk* c : assess_queue) {
    BuildHalo(*c);
    c->data.assess_mark.ForEach([&](int o) { AssessCell(c->data, o); });
    stats.cells_assessed += c->data.assess_mark.Count();
  }
  last_updated_.clear();
  Grid::HandOver(assess_queue, &ChunkData::assess_mark, &ChunkData::queued_assess,
                 &last_updated_);
  return stats;
}

GestaltUpdateStats GestaltMap::RecomputeAll() {
  grid_.MarkAll(&ChunkData::has_points, &ChunkData::dirty, &ChunkData::queued_dirty,
                dirty_chunks_);
  return Update();
}

double GestaltMap::Value(GestaltLayer layer, CellIndex cell) const {
  const Grid::Chunk* chunk = grid_.Find(ChunkOf(cell.i), ChunkOf(cell.j));
  if (chunk == nullptr) return layer == GestaltLayer::kPatchPoints ? 0.0 : kNaN;
  return ValueAt(layer, chunk->data, LocalOffset(LocalOf(cell.i), LocalOf(cell.j)));
}

double GestaltMap::ValueAt(GestaltLayer layer, const ChunkData& d, int o) const {
  if (layer == GestaltLayer::kPlaneHeight) return d.height[o];
  return Stored(d, layer, o);
}

Raster GestaltMap::Rasterize(GestaltLayer layer, const CellBox& box) const {
  Raster r = Raster::Unknown(box, params_.cell_size);
  if (layer == GestaltLayer::kPatchPoints) r.values.setZero();
  grid_.FillRaster(&r, [&](const Grid::Chunk& c, int o) {
    return static_cast<float>(ValueAt(layer, c.data, o));
  });
  return r;
}

CellBox GestaltMap::DataBounds() const { return grid_.MaskBounds(&ChunkData::has_points); }

CellBox GestaltMap::AssessedBounds() const {
  const CellBox b = DataBounds();
  if (b.empty()) return b;
  return {b.i_min - window_, b.j_min - window_, b.i_max + window_, b.j_max + window_};
}

size_t GestaltMap::MemoryBytes() const {
  return grid_.size() * sizeof(Grid::Chunk) + dirty_chunks_.capacity() * sizeof(void*) +
         patch_.capacity() * sizeof(PatchCell) + halo_.capacity() * sizeof(void*);
}

}  // namespace rover
