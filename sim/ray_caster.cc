#include "rover/sim/ray_caster.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "rover/sim/mujoco_model.h"

// MuJoCo's box and triangle tests are repeated here operation for operation, so that rays
// through edges and vertices fall on the same side as in MuJoCo (a single different rounding
// in the triangle test already changes rays along the cells' diagonals). Fused multiply-adds
// round differently: keep the compiler from forming them even where the target has them
// (-march=native). Debian's x86-64 libmujoco has none.
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace rover::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Grid units: how far beyond its edges a cell (or block) still counts as crossed. MuJoCo may
// find a hit on an edge or vertex in either neighbour, so rays through edges and vertices visit
// both; the slack is far above rounding (~1e-13) and far below a cell.
constexpr double kCellEps = 1e-6;
// m: slack of the height tests (vertex heights are exact; this covers the rounding of a hit
// point that MuJoCo's triangle test lets lie a hair outside its triangle).
constexpr double kZEps = 1e-7;
// The max-height pyramid: blocks of 8 x 8 cells, 8 x 8 of those, ..., at most 6 levels
// (8^6 = 262,144 cells a side).
constexpr int kBlockCells = 8;
constexpr size_t kMaxLevels = 6;
// Rays are followed a little beyond the range asked for, so hits at the range are not lost.
double RangeBound(double range) { return range + 1e-9 * (1.0 + range); }

std::string GeomLabel(const mjModel* m, int g) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  return "geom " + std::to_string(g) + (name ? " '" + std::string(name) + "'" : std::string());
}

// The ray in the frame (pos, mat), as MuJoCo's ray_map computes it.
void ToFrame(const double pos[3], const double mat[9], const double pnt[3], const double vec[3],
             double lpnt[3], double lvec[3]) {
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  lpnt[0] = mat[0] * dif[0] + mat[3] * dif[1] + mat[6] * dif[2];
  lpnt[1] = mat[1] * dif[0] + mat[4] * dif[1] + mat[7] * dif[2];
  lpnt[2] = mat[2] * dif[0] + mat[5] * dif[1] + mat[8] * dif[2];
  lvec[0] = mat[0] * vec[0] + mat[3] * vec[1] + mat[6] * vec[2];
  lvec[1] = mat[1] * vec[0] + mat[4] * vec[1] + mat[7] * vec[2];
  lvec[2] = mat[2] * vec[0] + mat[5] * vec[1] + mat[8] * vec[2];
}

// MuJoCo 2.2.2's mju_dot3, mju_cross and mju_normalize3, operation for operation (read from its
// x86-64 build), inline: the basis of every ray that reaches a cell is made with them.
inline double Dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline void Cross(double res[3], const double a[3], const double b[3]) {
  res[0] = a[1] * b[2] - a[2] * b[1];
  res[1] = a[2] * b[0] - a[0] * b[2];
  res[2] = a[0] * b[1] - a[1] * b[0];
}
inline void Normalize3(double v[3]) {
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (norm < mjMINVAL) {
    v[0] = 1;
    v[1] = v[2] = 0;
    return;
  }
  const double inv = 1.0 / norm;
  v[0] *= inv;
  v[1] *= inv;
  v[2] *= inv;
}

// Ray against a sphere of squared radius r2 centred at pos: the nearest t >= 0 on it, or -1,
// with MuJoCo's arithmetic (its boxes are tested against their bounding spheres first).
double RaySphere(const double pos[3], double r2, const double pnt[3], const double vec[3]) {
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  const double a = vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2];
  const double b = vec[0] * dif[0] + vec[1] * dif[1] + vec[2] * dif[2];
  const double c = dif[0] * dif[0] + dif[1] * dif[1] + dif[2] * dif[2] - r2;
  double det = b * b - a * c;
  if (det < mjMINVAL) return -1;
  det = std::sqrt(det);
  const double x0 = (-b - det) / a, x1 = (-b + det) / a;
  return x0 >= 0 ? x0 : (x1 >= 0 ? x1 : -1);
}

// Ray against a box (centre pos, rotation mat, half sizes): the nearest t >= 0 on its surface
// or -1, and in all[2 i + s] the crossing of the face normal to local axis i on side s (0: -,
// 1: +), or -1. The same arithmetic as MuJoCo's ray_box, whose face crossings mj_rayHfield
// uses for its segment and side walls (mju_rayGeom does not return them).
double RayBoxFaces(const double pos[3], const double mat[9], const double size[3],
                   const double pnt[3], const double vec[3], double all[6]) {
  std::fill(all, all + 6, -1.0);
  const double r2 = size[0] * size[0] + size[1] * size[1] + size[2] * size[2];
  // From well inside the sphere (as a LiDAR inside the top box is) the sphere test passes for
  // sure: c < 0 makes det >= a |c|, far above mjMINVAL and the rounding of b^2, so x1 > 0. Only
  // other rays pay for its square root and divisions.
  const double dif[3] = {pnt[0] - pos[0], pnt[1] - pos[1], pnt[2] - pos[2]};
  const bool inside = Dot3(vec, vec) >= 0.25 && Dot3(dif, dif) - r2 < -1e-6 * r2;
  if (!inside && RaySphere(pos, r2, pnt, vec) < 0) return -1;
  constexpr int kFace[3][2] = {{1, 2}, {0, 2}, {0, 1}};
  double lpnt[3], lvec[3];
  ToFrame(pos, mat, pnt, vec, lpnt, lvec);
  double x = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(lvec[i]) <= mjMINVAL) continue;
    for (int side = -1; side <= 1; side += 2) {
      const double sol = (side * size[i] - lpnt[i]) / lvec[i];
      if (sol < 0) continue;
      const int j0 = kFace[i][0], j1 = kFace[i][1];
      const double p0 = lpnt[j0] + sol * lvec[j0];
      const double p1 = lpnt[j1] + sol * lvec[j1];
      if (std::abs(p0) <= size[j0] && std::abs(p1) <= size[j1]) {
        if (x < 0 || sol < x) x = sol;
        all[2 * i + (side + 1) / 2] = sol;
      }
    }
  }
  return x;
}

// The t-interval in which lo <= p0 + t d <= hi (all t when d = 0 and p0 is inside); false
// when there is none.
inline bool Slab(double p0, double d, double inv_d, double lo, double hi, double* t0, double* t1) {
  if (d == 0) {
    if (p0 < lo || p0 > hi) return false;
    *t0 = -kInf;
    *t1 = kInf;
    return true;
  }
  double a = (lo - p0) * inv_d, b = (hi - p0) * inv_d;
  if (a > b) std::swap(a, b);
  *t0 = a;
  *t1 = b;
  return true;
}

// A ray on a grid of unit cells, set up for WalkGrid: its xy-projection along the major axis
// a (the one it moves along faster) and the minor axis b, a(t) = a0 + t da, b(t) = b0 + t db,
// and its height z(t) = z0 + t dz.
struct GridRay {  // no initialisers: rays are made by the million
  bool u_major;
  int step, jstep;    // the ray's direction along a and b in cells
  double a0, da, ia;  // ia = 1 / da, 0 for a vertical ray
  double b0, db;
  double z0, dz, inv_dz;       // inv_dz = 1 / dz, 0 for a horizontal ray
  double eps;                  // how far beyond its edges a cell counts as crossed
  double near_edge, far_edge;  // a strip's edges the ray enters and leaves by
};

GridRay MakeGridRay(double u0, double v0, double du, double dv, double z0, double dz, double eps) {
  GridRay g;
  g.u_major = std::abs(du) >= std::abs(dv);
  g.a0 = g.u_major ? u0 : v0;
  g.da = g.u_major ? du : dv;
  g.b0 = g.u_major ? v0 : u0;
  g.db = g.u_major ? dv : du;
  g.ia = g.da != 0 ? 1.0 / g.da : 0.0;
  g.step = g.da >= 0 ? 1 : -1;
  g.jstep = g.db >= 0 ? 1 : -1;
  g.z0 = z0;
  g.dz = dz;
  g.inv_dz = dz != 0 ? 1.0 / dz : 0.0;
  g.eps = eps;
  g.near_edge = g.step > 0 ? -eps : 1 + eps;
  g.far_edge = g.step > 0 ? 1 + eps : -eps;
  return g;
}

// The same ray on a grid of cells `span` times larger.
GridRay Coarser(const GridRay& g, double span) {
  const double s = 1.0 / span;
  GridRay c = g;
  c.a0 *= s, c.da *= s, c.ia *= span, c.b0 *= s, c.db *= s, c.eps *= s;
  c.near_edge = c.step > 0 ? -c.eps : 1 + c.eps;
  c.far_edge = c.step > 0 ? 1 + c.eps : -c.eps;
  return c;
}

// The cells [first, last] within [lo_cell, hi_cell] that the coordinates [lo, hi] touch; false
// if none. (The truncations are floors: lo_cell >= 0. std::floor would be a library call on
// x86-64 without SSE 4.1, in the innermost loop.)
inline bool IndexRange(double lo, double hi, int lo_cell, int hi_cell, int* first, int* last) {
  if (!(hi >= lo_cell) || !(lo < hi_cell + 1)) return false;
  *first = lo <= lo_cell ? lo_cell : static_cast<int>(lo);
  *last = hi >= hi_cell ? hi_cell : static_cast<int>(hi);
  return *first <= *last;
}

// Cells [u_lo, u_hi] x [v_lo, v_hi] of a grid of unit cells.
struct CellRange {
  int u_lo, u_hi, v_lo, v_hi;
};

// Visits, in order along the ray, each cell (iu, iv) of `cells` whose square grown by g.eps on
// every side the ray crosses for t in [ta, tb]. A conservative rasterisation: strips one cell
// wide across the major axis, and in each strip every cell the ray's minor coordinate spans
// there. Each cell comes with its strip's t-interval [s0, s1] (which contains the cell's) and
// the ray's lowest and highest z in it. Stops at strips entered beyond *bound, which the
// visitor may lower.
template <typename Visit>
void WalkGrid(const GridRay& g, const CellRange& cells, double ta, double tb, const double* bound,
              Visit&& visit) {
  const int a_lo = g.u_major ? cells.u_lo : cells.v_lo, a_hi = g.u_major ? cells.u_hi : cells.v_hi;
  const int b_lo = g.u_major ? cells.v_lo : cells.u_lo, b_hi = g.u_major ? cells.v_hi : cells.u_hi;
  double pa = g.a0 + ta * g.da, pb = g.a0 + tb * g.da;
  if (pa > pb) std::swap(pa, pb);
  int i_first, i_last;
  if (!IndexRange(pa - g.eps, pb + g.eps, a_lo, a_hi, &i_first, &i_last)) return;
  const int i_end = g.step > 0 ? i_last + 1 : i_first - 1;
  for (int i = g.step > 0 ? i_first : i_last; i != i_end; i += g.step) {
    double s0 = ta, s1 = tb;
    if (g.da != 0) {
      s0 = std::max(ta, (i + g.near_edge - g.a0) * g.ia);
      s1 = std::min(tb, (i + g.far_edge - g.a0) * g.ia);
      if (s0 > s1) continue;
    }
    if (s0 > *bound) return;  // strips are entered in order of t
    double q0 = g.b0 + s0 * g.db, q1 = g.b0 + s1 * g.db;
    if (q0 > q1) std::swap(q0, q1);
    int j_first, j_last;
    if (!IndexRange(q0 - g.eps, q1 + g.eps, b_lo, b_hi, &j_first, &j_last)) continue;
    const double z0 = g.z0 + s0 * g.dz, z1 = g.z0 + s1 * g.dz;
    const double zlo = std::min(z0, z1), zhi = std::max(z0, z1);
    if (g.jstep > 0) {
      for (int j = j_first; j <= j_last; ++j) {
        g.u_major ? visit(i, j, s0, s1, zlo, zhi) : visit(j, i, s0, s1, zlo, zhi);
      }
    } else {
      for (int j = j_last; j >= j_first; --j) {
        g.u_major ? visit(i, j, s0, s1, zlo, zhi) : visit(j, i, s0, s1, zlo, zhi);
      }
    }
  }
}

// Narrows [*a, *b] to where the ray's height is within [zlo, zhi]; false if nothing is left.
inline bool ClipToHeights(const GridRay& g, double zlo, double zhi, double* a, double* b) {
  if (g.dz < 0) {
    *a = std::max(*a, (zhi - g.z0) * g.inv_dz);
    *b = std::min(*b, (zlo - g.z0) * g.inv_dz);
  } else if (g.dz > 0) {
    *a = std::max(*a, (zlo - g.z0) * g.inv_dz);
    *b = std::min(*b, (zhi - g.z0) * g.inv_dz);
  } else if (g.z0 < zlo || g.z0 > zhi) {
    return false;
  }
  return *a <= *b;
}

// Does the ray (t in [0, tmax]) meet the axis-aligned box [lo, hi]?
inline bool HitsBox(const double o[3], const double d[3], const double lo[3], const double hi[3],
                    double tmax) {
  double tmin = 0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (o[k] < lo[k] || o[k] > hi[k]) return false;
      continue;
    }
    const double inv = 1.0 / d[k];
    double t0 = (lo[k] - o[k]) * inv, t1 = (hi[k] - o[k]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    tmin = std::max(tmin, t0);
    tmax = std::min(tmax, t1);
    if (tmin > tmax) return false;
  }
  return true;
}

// mj_ray's exclusion rule in MuJoCo 2.2.2 (ray_eliminate): body, invisible geom or material,
// static geoms, then groups, which do not apply to planes and heightfields.
bool Excluded(const mjModel* m, int g, const SceneCasterParams& p) {
  const int body = m->geom_bodyid[g];
  if (body == p.body_exclude) return true;
  const int mat = m->geom_matid[g];
  if (mat < 0 && m->geom_rgba[4 * g + 3] == 0) return true;
  if (mat >= 0 && m->mat_rgba[4 * mat + 3] == 0) return true;
  if (!p.see_static && m->body_weldid[body] == 0) return true;
  if (m->geom_type[g] == mjGEOM_PLANE || m->geom_type[g] == mjGEOM_HFIELD) return false;
  const int group = std::clamp(m->geom_group[g], 0, mjNGROUP - 1);
  return p.geomgroup[group] == 0;
}

// Poses at qpos0 for casters built without an mjData.
DataPtr PosesAtQpos0(const mjModel* m) {
  DataPtr d = MakeData(m);
  mj_kinematics(m, d.get());
  return d;
}

}  // namespace

//---------------------------------- HeightfieldCaster --------------------------------------------

struct HeightfieldCaster::Ray {
  double p[3], v[3];          // MuJoCo's lpnt, lvec: the ray in the geom frame
  bool has_basis;             // b0, b1 computed (only rays that reach a cell need them)
  double b0[3], b1[3];        // MuJoCo's basis of the plane normal to the ray
  GridRay g[kMaxLevels + 1];  // the xy-projection in cells, then in each level's blocks
};

HeightfieldCaster::HeightfieldCaster(const mjModel* m, const mjData* d, int geom_id)
    : geom_id_(geom_id) {
  if (geom_id < 0 || geom_id >= m->ngeom) {
    throw std::invalid_argument("HeightfieldCaster: geom id " + std::to_string(geom_id) +
                                " is not in [0, " + std::to_string(m->ngeom) + ")");
  }
  if (m->geom_type[geom_id] != mjGEOM_HFIELD) {
    throw std::invalid_argument("HeightfieldCaster: " + GeomLabel(m, geom_id) + " has type " +
                                std::to_string(m->geom_type[geom_id]) +
                                ", not a heightfield (mjGEOM_HFIELD)");
  }
  const int hid = m->geom_dataid[geom_id];
  nrow_ = m->hfield_nrow[hid];
  ncol_ = m->hfield_ncol[hid];
  std::copy(m->hfield_size + 4 * hid, m->hfield_size + 4 * hid + 4, size_);
  if (nrow_ < 2 || ncol_ < 2) {
    throw std::invalid_argument("HeightfieldCaster: " + GeomLabel(m, geom_id) + " has " +
                                std::to_string(nrow_) + " x " + std::to_string(ncol_) +
                                " samples; at least 2 x 2 expected");
  }
  if (!(size_[0] > 0 && size_[1] > 0 && size_[2] > 0)) {
    throw std::invalid_argument("HeightfieldCaster: " + GeomLabel(m, geom_id) + " has size " +
                                std::to_string(size_[0]) + " " + std::to_string(size_[1]) + " " +
                                std::to_string(size_[2]) +
                                "; positive x, y and elevation sizes expected");
  }
  const float* src = m->hfield_data + m->hfield_adr[hid];
  data_.assign(src, src + static_cast<size_t>(nrow_) * ncol_);
  for (size_t k = 0; k < data_.size(); ++k) {
    // mj_rayHfield only looks for triangles inside [0, size[2]]; the compiler normalises file
    // data to [0, 1], data written into the model later must be too.
    if (!(data_[k] >= 0.0f && data_[k] <= 1.0f)) {
      throw std::invalid_argument("HeightfieldCaster: " + GeomLabel(m, geom_id) + " has sample " +
                                  std::to_string(data_[k]) + " at row " +
                                  std::to_string(k / ncol_) + ", column " +
                                  std::to_string(k % ncol_) + "; MuJoCo expects [0, 1]");
    }
  }
  dx_ = (2.0 * size_[0]) / (ncol_ - 1);
  dy_ = (2.0 * size_[1]) / (nrow_ - 1);
  inv_dx_ = 1.0 / dx_;
  inv_dy_ = 1.0 / dy_;

  // The pyramid: blocks of 8 x 8 cells, then 8 x 8 of those, ... while a level has more than
  // 4 blocks a side.
  const int ncu = ncol_ - 1, ncv = nrow_ - 1;
  for (int span = kBlockCells;; span *= kBlockCells) {
    Level level;
    level.span = span;
    level.nu = (ncu + span - 1) / span;
    level.nv = (ncv + span - 1) / span;
    level.zmax.assign(static_cast<size_t>(level.nu) * level.nv, -kInf);
    if (levels_.empty()) {
      for (int iv = 0; iv < level.nv; ++iv) {
        for (int iu = 0; iu < level.nu; ++iu) {
          float top = 0.0f;
          for (int r = iv * span; r <= std::min((iv + 1) * span, ncv); ++r) {
            const float* row = &data_[static_cast<size_t>(r) * ncol_];
            for (int c = iu * span; c <= std::min((iu + 1) * span, ncu); ++c) {
              top = std::max(top, row[c]);
            }
          }
          level.zmax[static_cast<size_t>(iv) * level.nu + iu] = top * size_[2];
        }
      }
    } else {
      const Level& fine = levels_.back();
      for (int jv = 0; jv < fine.nv; ++jv) {
        for (int ju = 0; ju < fine.nu; ++ju) {
          double& top =
              level.zmax[static_cast<size_t>(jv / kBlockCells) * level.nu + ju / kBlockCells];
          top = std::max(top, fine.zmax[static_cast<size_t>(jv) * fine.nu + ju]);
        }
      }
    }
    levels_.push_back(std::move(level));
    if ((levels_.back().nu <= 4 && levels_.back().nv <= 4) || levels_.size() == kMaxLevels) break;
  }

  if (d) {
    SetPose(d->geom_xpos + 3 * geom_id, d->geom_xmat + 9 * geom_id);
  } else {
    const DataPtr own = PosesAtQpos0(m);
    SetPose(own->geom_xpos + 3 * geom_id, own->geom_xmat + 9 * geom_id);
  }
}

void HeightfieldCaster::SetPose(const mjtNum xpos[3], const mjtNum xmat[9]) {
  std::copy(xpos, xpos + 3, xpos_);
  std::copy(xmat, xmat + 9, xmat_);
  // MuJoCo's base box (below z = 0) and top box (the elevation range), same expressions.
  base_size_[0] = top_size_[0] = size_[0];
  base_size_[1] = top_size_[1] = size_[1];
  base_size_[2] = size_[3] * 0.5;
  top_size_[2] = size_[2] * 0.5;
  for (int k = 0; k < 3; ++k) {
    base_pos_[k] = xpos_[k] - xmat_[3 * k + 2] * size_[3] * 0.5;
    top_pos_[k] = xpos_[k] + xmat_[3 * k + 2] * size_[2] * 0.5;
  }
}

double HeightfieldCaster::Cast(const mjtNum origin[3], const mjtNum unit_dir[3],
                               double max_range_m) const {
  if (!(max_range_m >= 0)) return -1;
  const double range = std::min(max_range_m, 1e15);
  Ray ray;
  ray.has_basis = false;
  ToFrame(xpos_, xmat_, origin, unit_dir, ray.p, ray.v);
  // The base box is solid below z = 0. From an origin above z = 0 a ray meets it only going
  // down, after every surface or wall hit it could have (those are at z >= 0), so there it is
  // needed only when there is none.
  const bool base_first = ray.p[2] < 1e-9 * (1.0 + size_[3]);
  double x =
      base_first ? mju_rayGeom(base_pos_, xmat_, base_size_, origin, unit_dir, mjGEOM_BOX) : -1;
  // A ray from inside the top box that leaves it through its cap needs none of the exact box
  // test (ExitsThroughCap); the others get MuJoCo's face crossings, walls and segment.
  double all[6];
  double top;
  const bool cap = ExitsThroughCap(ray, RangeBound(range), &top);
  if (!cap) top = RayBoxFaces(top_pos_, xmat_, top_size_, origin, unit_dir, all);
  if (top >= 0) {
    // Grid coordinates for the walk only (the triangle tests use MuJoCo's own): a reciprocal's
    // rounding is ~1e-13 cells, far inside the walk's kCellEps.
    ray.g[0] = MakeGridRay((ray.p[0] + size_[0]) * inv_dx_, (ray.p[1] + size_[1]) * inv_dy_,
                           ray.v[0] * inv_dx_, ray.v[1] * inv_dy_, ray.p[2], ray.v[2], kCellEps);
    for (size_t k = 0; k < levels_.size(); ++k) {
      ray.g[k + 1] = Coarser(ray.g[0], levels_[k].span);
    }

    // The stretch of ray inside the top box, as mj_rayHfield finds it.
    double seg[2] = {0, top};
    if (!cap) {
      const double wall = WallHit(ray, all);
      if (wall >= 0 && (x < 0 || wall < x)) x = wall;
      for (int i = 0; i < 6; ++i) {
        if (all[i] > seg[1]) {
          seg[0] = top;
          seg[1] = all[i];
        }
      }
    }
    const double slack = 1e-9 * (1.0 + seg[1]);
    double bound = RangeBound(range);
    if (x >= 0) bound = std::min(bound, x);
    const double ta = std::max(0.0, seg[0] - slack);
    const double tb = std::min(seg[1] + slack, bound);
    if (ta <= tb) WalkFromTop(ray, ta, tb, &x, &bound);
  }
  // The base box, below z = 0, only for a ray that gets down to z = 0 within its range (with
  // a margin far above rounding): a miss that ends higher cannot reach it.
  if (!base_first && x < 0 && ray.v[2] < 0 &&
      ray.p[2] <= -ray.v[2] * range * (1.0 + 1e-6) + 1e-6 * (1.0 + size_[2])) {
    x = mju_rayGeom(base_pos_, xmat_, base_size_, origin, unit_dir, mjGEOM_BOX);
  }
  return x >= 0 && x <= range ? x : -1;
}

bool HeightfieldCaster::ExitsThroughCap(const Ray& ray, double bound, double* exit) const {
  // Clearly inside the top box (a margin far above rounding, far below a cell)?
  const double* p = ray.p;
  const double* v = ray.v;
  const double mx = 1e-7 * (1.0 + size_[0]), my = 1e-7 * (1.0 + size_[1]);
  const double mz = 1e-7 * (1.0 + size_[2]);
  if (!(std::abs(p[0]) < size_[0] - mx && std::abs(p[1]) < size_[1] - my && p[2] > mz &&
        p[2] < size_[2] - mz)) {
    return false;
  }
  if (v[2] == 0) return false;
  const double tz = ((v[2] > 0 ? size_[2] : 0.0) - p[2]) / v[2];
  // The side faces are reached (if at all) clearly beyond the cap and beyond the bound.
  const double reach = std::min(tz, bound) * (1.0 + 1e-9) + 1e-9;
  if (v[0] != 0 && ((v[0] > 0 ? size_[0] : -size_[0]) - p[0]) / v[0] <= reach) return false;
  if (v[1] != 0 && ((v[1] > 0 ? size_[1] : -size_[1]) - p[1]) / v[1] <= reach) return false;
  *exit = tz;
  return true;
}

template <int kLevel>
void HeightfieldCaster::Walk(Ray& ray, double t0, double t1, int parent_u, int parent_v,
                             double* x, double* bound) const {
  // This level's blocks (cells at level -1) inside the parent block, or all at the top.
  const Level* lv = kLevel < 0 ? nullptr : &levels_[static_cast<size_t>(kLevel)];
  const int nu = lv ? lv->nu : ncol_ - 1, nv = lv ? lv->nv : nrow_ - 1;
  CellRange cells{0, nu - 1, 0, nv - 1};
  if (parent_u >= 0) {
    constexpr int k = kBlockCells;  // blocks of a level a side in one of the level above
    cells = {parent_u * k, std::min(nu - 1, parent_u * k + k - 1), parent_v * k,
             std::min(nv - 1, parent_v * k + k - 1)};
  }
  const GridRay& g = ray.g[kLevel + 1];
  if constexpr (kLevel < 0) {
    WalkGrid(g, cells, t0, t1, bound, [&](int c, int r, double, double, double zlo, double zhi) {
      TestCell(ray, r, c, zlo, zhi, x, bound);
    });
  } else {
    WalkGrid(g, cells, t0, t1, bound,
             [&](int iu, int iv, double a, double b, double zlo, double) {
               const double top = lv->zmax[static_cast<size_t>(iv) * lv->nu + iu] + kZEps;
               if (zlo > top) return;  // above everything in the block
               // Nothing in the block is hit where the ray is above its top: skip that part.
               if (ClipToHeights(g, -kInf, top, &a, &b)) {
                 Walk<kLevel - 1>(ray, a, b, iu, iv, x, bound);
               }
             });
  }
}

void HeightfieldCaster::WalkFromTop(Ray& ray, double t0, double t1, double* x,
                                    double* bound) const {
  switch (levels_.size()) {
    case 1: return Walk<0>(ray, t0, t1, -1, -1, x, bound);
    case 2: return Walk<1>(ray, t0, t1, -1, -1, x, bound);
    case 3: return Walk<2>(ray, t0, t1, -1, -1, x, bound);
    case 4: return Walk<3>(ray, t0, t1, -1, -1, x, bound);
    case 5: return Walk<4>(ray, t0, t1, -1, -1, x, bound);
    default: return Walk<5>(ray, t0, t1, -1, -1, x, bound);
  }
}

namespace {

// MuJoCo's ray_triangle for triangle (v0, v1, v2) whose vertices, seen from the ray origin
// along the basis normal to the ray, are at q0, q1, q2 (precomputed: cells share vertices).
// The same operations in the same order, so that the same rays pass.
inline double RayTriangle(const double v0[3], const double v1[3], const double v2[3],
                          const double q0[2], const double q1[2], const double q2[2],
                          const double lpnt[3], const double lvec[3]) {
  if ((q0[0] > 0 && q1[0] > 0 && q2[0] > 0) || (q0[0] < 0 && q1[0] < 0 && q2[0] < 0) ||
      (q0[1] > 0 && q1[1] > 0 && q2[1] > 0) || (q0[1] < 0 && q1[1] < 0 && q2[1] < 0)) {
    return -1;
  }
  const double a0 = q0[0] - q2[0], a1 = q1[0] - q2[0], a2 = q0[1] - q2[1], a3 = q1[1] - q2[1];
  const double c0 = -q2[0], c1 = -q2[1];
  const double det = a0 * a3 - a1 * a2;
  if (std::abs(det) < mjMINVAL) return -1;
  const double t0 = (a3 * c0 - a1 * c1) / det;
  const double t1 = (-a2 * c0 + a0 * c1) / det;
  if (t0 < 0 || t1 < 0 || t0 + t1 > 1) return -1;
  const double e0[3] = {v0[0] - v2[0], v0[1] - v2[1], v0[2] - v2[2]};
  const double e1[3] = {v1[0] - v2[0], v1[1] - v2[1], v1[2] - v2[2]};
  const double e2[3] = {lpnt[0] - v2[0], lpnt[1] - v2[1], lpnt[2] - v2[2]};
  const double nrm[3] = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2],
                         e0[0] * e1[1] - e0[1] * e1[0]};
  const double denom = lvec[0] * nrm[0] + lvec[1] * nrm[1] + lvec[2] * nrm[2];
  if (std::abs(denom) < mjMINVAL) return -1;
  return -(e2[0] * nrm[0] + e2[1] * nrm[1] + e2[2] * nrm[2]) / denom;
}

inline void Project(const double v[3], const double lpnt[3], const double b0[3], const double b1[3],
                    double q[2]) {
  const double dif[3] = {v[0] - lpnt[0], v[1] - lpnt[1], v[2] - lpnt[2]};
  q[0] = b0[0] * dif[0] + b0[1] * dif[1] + b0[2] * dif[2];
  q[1] = b1[0] * dif[0] + b1[1] * dif[1] + b1[2] * dif[2];
}

}  // namespace

// MuJoCo's basis normal to the ray, with its arithmetic: the triangle tests then put edges and
// vertices on the same side as mj_rayHfield does.
void HeightfieldCaster::MakeBasis(Ray& ray) {
  double* b0 = ray.b0;
  double* b1 = ray.b1;
  const double* v = ray.v;
  b0[0] = b0[1] = b0[2] = 1;
  if (std::abs(v[0]) >= std::abs(v[1]) && std::abs(v[0]) >= std::abs(v[2])) {
    b0[0] = 0;
  } else if (std::abs(v[1]) >= std::abs(v[2])) {
    b0[1] = 0;
  } else {
    b0[2] = 0;
  }
  const double scl = -Dot3(v, b0) / Dot3(v, v);
  for (int k = 0; k < 3; ++k) b1[k] = b0[k] + v[k] * scl;  // mju_addScl3
  Normalize3(b1);
  Cross(b0, b1, v);
  Normalize3(b0);
  ray.has_basis = true;
}

void HeightfieldCaster::TestCell(Ray& ray, int r, int c, double zlo, double zhi, double* x,
                                 double* bound) const {
  const float* lo = &data_[static_cast<size_t>(r) * ncol_ + c];
  const float* hi = lo + ncol_;
  const double h00 = lo[0] * size_[2], h01 = lo[1] * size_[2];
  const double h10 = hi[0] * size_[2], h11 = hi[1] * size_[2];
  if (zlo > std::max(std::max(h00, h01), std::max(h10, h11)) + kZEps) return;
  if (zhi < std::min(std::min(h00, h01), std::min(h10, h11)) - kZEps) return;
  if (!ray.has_basis) MakeBasis(ray);
  // The vertices as mj_rayHfield computes them.
  const double xc = dx_ * c - size_[0], xc1 = dx_ * (c + 1) - size_[0];
  const double yr = dy_ * r - size_[1], yr1 = dy_ * (r + 1) - size_[1];
  const double v00[3] = {xc, yr, h00}, v11[3] = {xc1, yr1, h11};
  const double v01[3] = {xc1, yr, h01}, v10[3] = {xc, yr1, h10};
  double q00[2], q11[2], q01[2], q10[2];
  Project(v00, ray.p, ray.b0, ray.b1, q00);
  Project(v11, ray.p, ray.b0, ray.b1, q11);
  Project(v01, ray.p, ray.b0, ray.b1, q01);
  Project(v10, ray.p, ray.b0, ray.b1, q10);
  for (int k = 0; k < 2; ++k) {
    const double sol = k == 0 ? RayTriangle(v00, v11, v01, q00, q11, q01, ray.p, ray.v)
                              : RayTriangle(v00, v11, v10, q00, q11, q10, ray.p, ray.v);
    if (sol >= 0 && (*x < 0 || sol < *x)) {
      *x = sol;
      *bound = std::min(*bound, sol);
    }
  }
}

double HeightfieldCaster::WallHit(const Ray& ray, const double all[6]) const {
  // mj_rayHfield's side walls: a crossing of a side face of the top box below the surface
  // profile along that edge. (2.2.2 indexes the rows of the two faces normal to x with stride
  // nrow; the profile here is the true one, stride ncol: they agree on square fields.)
  double x = -1;
  for (int i = 0; i < 4; ++i) {
    if (all[i] < 0 || (x >= 0 && all[i] >= x)) continue;
    const double z = (ray.p[2] + all[i] * ray.v[2]) / size_[2];
    double y, y0, z0, z1;
    if (i < 2) {
      y = (ray.p[1] + all[i] * ray.v[1] + size_[1]) / dy_;
      y0 = std::max(0.0, std::min(static_cast<double>(nrow_ - 2), std::floor(y)));
      const size_t col = i == 1 ? ncol_ - 1 : 0;
      const size_t row = static_cast<size_t>(y0);
      z0 = data_[row * ncol_ + col];
      z1 = data_[(row + 1) * ncol_ + col];
    } else {
      y = (ray.p[0] + all[i] * ray.v[0] + size_[0]) / dx_;
      y0 = std::max(0.0, std::min(static_cast<double>(ncol_ - 2), std::floor(y)));
      const size_t offset = i == 3 ? static_cast<size_t>(nrow_ - 1) * ncol_ : 0;
      const size_t col = static_cast<size_t>(y0);
      z0 = data_[col + offset];
      z1 = data_[col + 1 + offset];
    }
    if (z < z0 * (y0 + 1 - y) + z1 * (y - y0)) x = all[i];
  }
  return x;
}

//---------------------------------- SceneCaster --------------------------------------------------

SceneCaster::SceneCaster(const mjModel* m, const mjData* d, SceneCasterParams params)
    : params_(params) {
  if (!(params_.grid_cell_m >= 0) || !std::isfinite(params_.grid_cell_m)) {
    throw std::invalid_argument(
        "SceneCaster: grid_cell_m = " + std::to_string(params_.grid_cell_m) +
        "; a finite size >= 0 m expected (0 = automatic)");
  }
  if (params_.body_exclude < -1 || params_.body_exclude >= m->nbody) {
    throw std::invalid_argument(
        "SceneCaster: body_exclude = " + std::to_string(params_.body_exclude) +
        "; -1 or a body id in [0, " + std::to_string(m->nbody) + ") expected");
  }
  DataPtr own;
  if (!d) {
    own = PosesAtQpos0(m);
    d = own.get();
  }
  for (int g = 0; g < m->ngeom; ++g) {
    if (Excluded(m, g, params_)) continue;
    const int type = m->geom_type[g];
    if (type == mjGEOM_HFIELD) {
      heightfields_.emplace_back(m, d, g);
    } else if (type == mjGEOM_PLANE || type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE ||
               type == mjGEOM_ELLIPSOID || type == mjGEOM_CYLINDER || type == mjGEOM_BOX) {
      Geom geom;
      geom.id = g;
      geom.type = type;
      std::copy(m->geom_size + 3 * g, m->geom_size + 3 * g + 3, geom.size);
      geoms_.push_back(geom);
    } else {
      throw std::invalid_argument("SceneCaster: " + GeomLabel(m, g) + " has type " +
                                  std::to_string(type) +
                                  " (a mesh?), which it cannot cast against; put it in a geom "
                                  "group the rays do not see");
    }
  }
  TakePoses(d);
  BuildGrid();
}

void SceneCaster::UpdatePoses(const mjData* d) {
  for (HeightfieldCaster& h : heightfields_) {
    h.SetPose(d->geom_xpos + 3 * h.geom_id(), d->geom_xmat + 9 * h.geom_id());
  }
  TakePoses(d);
  BuildGrid();
}

void SceneCaster::TakePoses(const mjData* d) {
  unbounded_.clear();
  for (size_t k = 0; k < geoms_.size(); ++k) {
    Geom& g = geoms_[k];
    std::copy(d->geom_xpos + 3 * g.id, d->geom_xpos + 3 * g.id + 3, g.pos);
    std::copy(d->geom_xmat + 9 * g.id, d->geom_xmat + 9 * g.id + 9, g.mat);
    // Half sizes of a box around the geom in its own frame.
    double local[3];
    switch (g.type) {
      case mjGEOM_SPHERE:
        local[0] = local[1] = local[2] = g.size[0];
        break;
      case mjGEOM_CAPSULE:
        local[0] = local[1] = g.size[0];
        local[2] = g.size[1] + g.size[0];
        break;
      case mjGEOM_CYLINDER:
        local[0] = local[1] = g.size[0];
        local[2] = g.size[1];
        break;
      case mjGEOM_PLANE:
        if (!(g.size[0] > 0 && g.size[1] > 0)) {
          unbounded_.push_back(static_cast<int>(k));  // infinite along x or y
          continue;
        }
        local[0] = g.size[0];
        local[1] = g.size[1];
        local[2] = 0;
        break;
      default:  // box, ellipsoid
        local[0] = g.size[0];
        local[1] = g.size[1];
        local[2] = g.size[2];
        break;
    }
    for (int i = 0; i < 3; ++i) {
      const double half = std::abs(g.mat[3 * i]) * local[0] +
                          std::abs(g.mat[3 * i + 1]) * local[1] +
                          std::abs(g.mat[3 * i + 2]) * local[2];
      const double slack = 1e-6 + 1e-9 * std::abs(g.pos[i]);
      g.lo[i] = g.pos[i] - half - slack;
      g.hi[i] = g.pos[i] + half + slack;
    }
  }
}

void SceneCaster::BuildGrid() {
  nx_ = ny_ = 0;
  cell_begin_.clear();
  cell_geoms_.clear();
  cell_z_.clear();
  block_z_.clear();
  bounded_.clear();
  std::vector<int>& bounded = bounded_;
  double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf}, extent = 0;
  for (size_t k = 0; k < geoms_.size(); ++k) {
    const Geom& g = geoms_[k];
    if (std::find(unbounded_.begin(), unbounded_.end(), static_cast<int>(k)) != unbounded_.end()) {
      continue;
    }
    bounded.push_back(static_cast<int>(k));
    for (int i = 0; i < 2; ++i) {
      lo[i] = std::min(lo[i], g.lo[i]);
      hi[i] = std::max(hi[i], g.hi[i]);
    }
    extent += std::max(g.hi[0] - g.lo[0], g.hi[1] - g.lo[1]);
  }
  if (bounded.empty()) return;
  // Cells of about twice a geom's mean size, or fewer when the geoms are sparse, at most 4
  // million of them.
  const double width = hi[0] - lo[0], height = hi[1] - lo[1];
  double cell = params_.grid_cell_m;
  if (cell == 0) {
    cell = std::max(2.0 * extent / bounded.size(),
                    std::sqrt(width * height / static_cast<double>(bounded.size())));
  }
  cell = std::max({cell, 1e-3, std::sqrt(width * height / 4e6)});
  cell_ = cell;
  x0_ = lo[0];
  y0_ = lo[1];
  nx_ = std::max(1, static_cast<int>(std::ceil(width / cell)));
  ny_ = std::max(1, static_cast<int>(std::ceil(height / cell)));
  const size_t ncell = static_cast<size_t>(nx_) * ny_;
  std::vector<std::vector<int>> cells(ncell);
  cell_z_.assign(2 * ncell, 0.0);
  for (size_t k = 0; k < ncell; ++k) {
    cell_z_[2 * k] = kInf;
    cell_z_[2 * k + 1] = -kInf;
  }
  for (int k : bounded) {
    const Geom& g = geoms_[static_cast<size_t>(k)];
    const int ix0 = std::clamp(static_cast<int>((g.lo[0] - x0_) / cell), 0, nx_ - 1);
    const int ix1 = std::clamp(static_cast<int>((g.hi[0] - x0_) / cell), 0, nx_ - 1);
    const int iy0 = std::clamp(static_cast<int>((g.lo[1] - y0_) / cell), 0, ny_ - 1);
    const int iy1 = std::clamp(static_cast<int>((g.hi[1] - y0_) / cell), 0, ny_ - 1);
    for (int iy = iy0; iy <= iy1; ++iy) {
      for (int ix = ix0; ix <= ix1; ++ix) {
        const size_t c = static_cast<size_t>(iy) * nx_ + ix;
        cells[c].push_back(k);
        cell_z_[2 * c] = std::min(cell_z_[2 * c], g.lo[2]);
        cell_z_[2 * c + 1] = std::max(cell_z_[2 * c + 1], g.hi[2]);
      }
    }
  }
  const int bnx = (nx_ + kBlockCells - 1) / kBlockCells;
  const int bny = (ny_ + kBlockCells - 1) / kBlockCells;
  block_z_.assign(2 * static_cast<size_t>(bnx) * bny, 0.0);
  for (size_t k = 0; k < block_z_.size(); k += 2) {
    block_z_[k] = kInf;
    block_z_[k + 1] = -kInf;
  }
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const size_t c = static_cast<size_t>(iy) * nx_ + ix;
      const size_t k = static_cast<size_t>(iy / kBlockCells) * bnx + ix / kBlockCells;
      block_z_[2 * k] = std::min(block_z_[2 * k], cell_z_[2 * c]);
      block_z_[2 * k + 1] = std::max(block_z_[2 * k + 1], cell_z_[2 * c + 1]);
    }
  }
  z_lo_ = kInf;
  z_hi_ = -kInf;
  for (int k : bounded) {
    z_lo_ = std::min(z_lo_, geoms_[static_cast<size_t>(k)].lo[2]);
    z_hi_ = std::max(z_hi_, geoms_[static_cast<size_t>(k)].hi[2]);
  }
  cell_begin_.resize(ncell + 1);
  cell_begin_[0] = 0;
  for (size_t c = 0; c < ncell; ++c) {
    cell_begin_[c + 1] = cell_begin_[c] + static_cast<int>(cells[c].size());
    cell_geoms_.insert(cell_geoms_.end(), cells[c].begin(), cells[c].end());
  }
}

double SceneCaster::Cast(const mjtNum origin[3], const mjtNum unit_dir[3], double max_range_m,
                         int* geom_id) const {
  double best = -1;
  int best_id = -1;
  if (max_range_m >= 0) {
    const double range = std::min(max_range_m, 1e15);
    // mj_ray keeps the nearest hit, and of equal ones the lowest geom id.
    auto consider = [&](double t, int id) {
      if (t >= 0 && (best < 0 || t < best || (t == best && id < best_id))) {
        best = t;
        best_id = id;
      }
    };
    for (const HeightfieldCaster& h : heightfields_) {
      consider(h.Cast(origin, unit_dir, range), h.geom_id());
    }
    for (int k : unbounded_) {
      const Geom& g = geoms_[static_cast<size_t>(k)];
      consider(mju_rayGeom(g.pos, g.mat, g.size, origin, unit_dir, g.type), g.id);
    }
    if (!bounded_.empty() && bounded_.size() <= kFewGeoms) {
      // A few geoms: their boxes one by one cost less than setting up the grid walk.
      double bound = RangeBound(best >= 0 ? std::min(best, range) : range);
      for (int k : bounded_) {
        const Geom& g = geoms_[static_cast<size_t>(k)];
        if (!HitsBox(origin, unit_dir, g.lo, g.hi, bound)) continue;
        consider(mju_rayGeom(g.pos, g.mat, g.size, origin, unit_dir, g.type), g.id);
        if (best >= 0) bound = std::min(bound, RangeBound(best));
      }
    } else if (nx_ > 0) {
      double bound = RangeBound(best >= 0 ? std::min(best, range) : range);
      // Grid coordinates for the walk only (rounding far inside kCellEps).
      const double inv_cell = 1.0 / cell_;
      const double u0 = (origin[0] - x0_) * inv_cell, v0 = (origin[1] - y0_) * inv_cell;
      const double du = unit_dir[0] * inv_cell, dv = unit_dir[1] * inv_cell;
      const GridRay ray = MakeGridRay(u0, v0, du, dv, origin[2], unit_dir[2], kCellEps);
      // Only the stretch over the grid and within the geoms' heights.
      double ta = 0, tb = bound, s0, s1;
      for (int i = 0; i < 3 && ta <= tb; ++i) {
        const double p0 = i == 0 ? u0 : (i == 1 ? v0 : origin[2]);
        const double d = i == 0 ? du : (i == 1 ? dv : unit_dir[2]);
        const double inv = d != 0 ? 1.0 / d : 0.0;
        const double lo = i < 2 ? -kCellEps : z_lo_;
        const double hi = i == 0 ? nx_ + kCellEps : (i == 1 ? ny_ + kCellEps : z_hi_);
        if (!Slab(p0, d, inv, lo, hi, &s0, &s1)) {
          tb = -1;
          break;
        }
        ta = std::max(ta, s0);
        tb = std::min(tb, s1);
      }
      int recent[8] = {-1, -1, -1, -1, -1, -1, -1, -1};  // geoms tested lately
      int next = 0;
      auto test_cell = [&](int ix, int iy, double, double, double zlo, double zhi) {
        const size_t c = static_cast<size_t>(iy) * nx_ + ix;
        const int begin = cell_begin_[c], end = cell_begin_[c + 1];
        if (begin == end || zlo > cell_z_[2 * c + 1] || zhi < cell_z_[2 * c]) return;
        for (int e = begin; e < end; ++e) {
          const int k = cell_geoms_[static_cast<size_t>(e)];
          if (std::find(std::begin(recent), std::end(recent), k) != std::end(recent)) continue;
          recent[next] = k;
          next = (next + 1) % 8;
          const Geom& g = geoms_[static_cast<size_t>(k)];
          if (!HitsBox(origin, unit_dir, g.lo, g.hi, bound)) continue;
          consider(mju_rayGeom(g.pos, g.mat, g.size, origin, unit_dir, g.type), g.id);
          if (best >= 0) bound = std::min(bound, RangeBound(best));
        }
      };
      // Blocks of 8 x 8 cells first, skipping those the ray passes above or below.
      const GridRay coarse = Coarser(ray, kBlockCells);
      const int bnx = (nx_ + kBlockCells - 1) / kBlockCells;
      const int bny = (ny_ + kBlockCells - 1) / kBlockCells;
      if (ta <= tb) {
        WalkGrid(coarse, {0, bnx - 1, 0, bny - 1}, ta, tb, &bound,
                 [&](int bx, int by, double a, double b, double zlo, double zhi) {
                   const size_t k = static_cast<size_t>(by) * bnx + bx;
                   const double lo = block_z_[2 * k], hi = block_z_[2 * k + 1];
                   if (zlo > hi || zhi < lo || !ClipToHeights(ray, lo, hi, &a, &b)) return;
                   const CellRange cells{
                       bx * kBlockCells, std::min(nx_ - 1, bx * kBlockCells + kBlockCells - 1),
                       by * kBlockCells, std::min(ny_ - 1, by * kBlockCells + kBlockCells - 1)};
                   WalkGrid(ray, cells, a, b, &bound, test_cell);
                 });
      }
    }
    if (best > range) {
      best = -1;
      best_id = -1;
    }
  }
  if (geom_id) *geom_id = best_id;
  return best;
}

namespace {

void CheckBatch(std::span<const mjtNum> origins, std::span<const mjtNum> unit_dirs,
                std::span<double> range_m, std::span<int> geom_id, int num_threads) {
  const size_t n = unit_dirs.size() / 3;
  if (unit_dirs.size() % 3 != 0 || (origins.size() != 3 && origins.size() != 3 * n) ||
      range_m.size() != n || (!geom_id.empty() && geom_id.size() != n) || num_threads < 1) {
    throw std::invalid_argument(
        "SceneCaster::CastBatch: " + std::to_string(unit_dirs.size()) + " direction values, " +
        std::to_string(origins.size()) + " origin values, " + std::to_string(range_m.size()) +
        " ranges, " + std::to_string(geom_id.size()) + " geom ids, " + std::to_string(num_threads) +
        " threads; expected 3n directions, 3 or 3n origins, n " +
        "ranges, 0 or n ids and at least 1 thread");
  }
}

}  // namespace

void SceneCaster::CastBatch(std::span<const mjtNum> origins, std::span<const mjtNum> unit_dirs,
                            double max_range_m, std::span<double> range_m, std::span<int> geom_id,
                            int num_threads) const {
  CheckBatch(origins, unit_dirs, range_m, geom_id, num_threads);
  const size_t n = unit_dirs.size() / 3;
  const bool shared_origin = origins.size() == 3 && n != 1;
  // Threads take chunks of rays in turn, so that a slow stretch (rays grazing a hillside) does
  // not keep one thread busy while the others wait.
  constexpr size_t kChunk = 1024;
  std::atomic<size_t> next_chunk{0};
  auto work = [&] {
    for (size_t begin = next_chunk.fetch_add(kChunk); begin < n;
         begin = next_chunk.fetch_add(kChunk)) {
      const size_t end = std::min(n, begin + kChunk);
      for (size_t i = begin; i < end; ++i) {
        const mjtNum* o = shared_origin ? origins.data() : origins.data() + 3 * i;
        range_m[i] =
            Cast(o, unit_dirs.data() + 3 * i, max_range_m, geom_id.empty() ? nullptr : &geom_id[i]);
      }
    }
  };
  const size_t threads =
      std::min(static_cast<size_t>(num_threads), std::max<size_t>(1, (n + kChunk - 1) / kChunk));
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

void SceneCaster::CastBatch(std::span<const mjtNum> origins, std::span<const mjtNum> unit_dirs,
                            double max_range_m, std::span<double> range_m, std::span<int> geom_id,
                            CastPool& pool) const {
  CheckBatch(origins, unit_dirs, range_m, geom_id, 1);
  const size_t n = unit_dirs.size() / 3;
  const bool shared_origin = origins.size() == 3 && n != 1;
  pool.Run(n, kPoolChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const mjtNum* o = shared_origin ? origins.data() : origins.data() + 3 * i;
      range_m[i] =
          Cast(o, unit_dirs.data() + 3 * i, max_range_m, geom_id.empty() ? nullptr : &geom_id[i]);
    }
  });
}

//---------------------------------- CastPool -----------------------------------------------------

double ThreadCpuSeconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double CastPool::cpu_s() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return cpu_s_;
}

CastPool::CastPool(int num_threads) {
  if (num_threads < 1 || num_threads > 256) {
    throw std::invalid_argument("CastPool: num_threads = " + std::to_string(num_threads) +
                                "; expected 1 to 256 (the calling thread counts)");
  }
  workers_.reserve(static_cast<size_t>(num_threads - 1));
  for (int t = 1; t < num_threads; ++t) workers_.emplace_back([this] { WorkerLoop(); });
}

CastPool::~CastPool() {
  {
    const std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void CastPool::Run(size_t n, size_t chunk, const std::function<void(size_t, size_t)>& task) {
  if (n == 0) return;
  chunk = std::max<size_t>(1, chunk);
  if (workers_.empty() || n <= chunk) {  // no one to share with: no hand-over at all
    const double cpu0 = ThreadCpuSeconds();
    for (size_t begin = 0; begin < n; begin += chunk) task(begin, std::min(n, begin + chunk));
    const std::lock_guard<std::mutex> lock(mu_);
    cpu_s_ += ThreadCpuSeconds() - cpu0;
    return;
  }
  const std::lock_guard<std::mutex> turn(run_mu_);
  {
    const std::lock_guard<std::mutex> lock(mu_);
    task_ = &task;
    n_ = n;
    chunk_ = chunk;
    next_.store(0, std::memory_order_relaxed);
    error_ = nullptr;
    open_ = true;
    ++generation_;
  }
  start_cv_.notify_all();
  TakeChunks();
  // Close the batch: a worker the scheduler wakes only now (a busy machine) does not join it,
  // and the caller waits only for those that did.
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mu_);
    open_ = false;
    done_cv_.wait(lock, [this] { return active_ == 0; });
    task_ = nullptr;
    error = std::exchange(error_, nullptr);
  }
  if (error) std::rethrow_exception(error);
}

void CastPool::TakeChunks() {
  // task_, n_ and chunk_ were written under mu_ before this batch was opened.
  const double cpu0 = ThreadCpuSeconds();
  for (size_t begin = next_.fetch_add(chunk_); begin < n_; begin = next_.fetch_add(chunk_)) {
    try {
      (*task_)(begin, std::min(n_, begin + chunk_));
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mu_);
      if (!error_) error_ = std::current_exception();
      next_.store(n_);  // the others stop at their next chunk
    }
  }
  const std::lock_guard<std::mutex> lock(mu_);
  cpu_s_ += ThreadCpuSeconds() - cpu0;
}

void CastPool::WorkerLoop() {
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (!open_) continue;  // woken after the batch was done
      ++active_;
    }
    TakeChunks();
    const std::lock_guard<std::mutex> lock(mu_);
    if (--active_ == 0) done_cv_.notify_one();
  }
}

}  // namespace rover::sim
