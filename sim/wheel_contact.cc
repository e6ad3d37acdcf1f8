#include "rover/sim/wheel_contact.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef ROVER_WHEEL_CONTACT_DEFAULT
#define ROVER_WHEEL_CONTACT_DEFAULT 0
#endif

namespace rover::sim {
namespace {

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
double Dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 Cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// mat (row-major 3x3) times v, and its transpose times v.
V3 Mul(const mjtNum* mat, V3 v) {
  return {mat[0] * v.x + mat[1] * v.y + mat[2] * v.z, mat[3] * v.x + mat[4] * v.y + mat[5] * v.z,
          mat[6] * v.x + mat[7] * v.y + mat[8] * v.z};
}
V3 MulT(const mjtNum* mat, V3 v) {
  return {mat[0] * v.x + mat[3] * v.y + mat[6] * v.z, mat[1] * v.x + mat[4] * v.y + mat[7] * v.z,
          mat[2] * v.x + mat[5] * v.y + mat[8] * v.z};
}

constexpr int kMaxPerDisc = 4;
// Contacts of one disc closer than this (rad, about the axis) to a deeper one are dropped.
const double kMinSeparationCos = std::cos(0.1);
// The disc's extent is widened by this much (m) when choosing the cells under it.
constexpr double kPad = 1e-6;
// Two segment ends this close (m) are the same point of the polyline.
constexpr double kSamePoint2 = 1e-18;

// One candidate contact of a disc, in the heightfield's frame.
struct Candidate {
  double dist;
  V3 normal;  // from the ground to the wheel
  V3 pos;     // midway between the wheel's point and the ground's
  V3 radial;  // from the disc centre to the wheel's point, unit
  V3 end;     // the polyline point (edge contacts)
  bool edge;
  int order;  // insertion order: ties are broken by it (determinism)
};

// The heightfield's vertices in its own frame.
struct Field {
  const float* data;
  int nrow, ncol;
  double size0, size1, size2, dx, dy;
  V3 Vertex(int r, int c) const {
    return {dx * c - size0, dy * r - size1, static_cast<double>(data[r * ncol + c]) * size2};
  }
};

// The contacts of the disc of radius `radius` centred at `centre` with unit normal (the axis)
// `axis`, against the cells [r0, r1) x [c0, c1), appended to *out (at most kMaxPerDisc).
void DiscContacts(const Field& f, V3 centre, V3 axis, double radius, double margin, int r0, int r1,
                  int c0, int c1, double disc_zmin, std::vector<Candidate>* scratch,
                  std::vector<Candidate>* out) {
  std::vector<Candidate>& cand = *scratch;
  cand.clear();
  int order = 0;
  for (int r = r0; r < r1; ++r) {
    for (int c = c0; c < c1; ++c) {
      const int id00 = r * f.ncol + c, id01 = id00 + 1, id10 = id00 + f.ncol, id11 = id10 + 1;
      const V3 p00 = f.Vertex(r, c), p01 = f.Vertex(r, c + 1), p10 = f.Vertex(r + 1, c),
               p11 = f.Vertex(r + 1, c + 1);
      // MuJoCo's two triangles of the cell: (r, c), (r + 1, c + 1), (r + 1, c) and
      // (r, c), (r, c + 1), (r + 1, c + 1).
      for (int t = 0; t < 2; ++t) {
        const int id[3] = {id00, t == 0 ? id11 : id01, t == 0 ? id10 : id11};
        const V3 p[3] = {p00, t == 0 ? p11 : p01, t == 0 ? p10 : p11};
        if (std::max({p[0].z, p[1].z, p[2].z}) < disc_zmin) continue;
        double sd[3];
        for (int k = 0; k < 3; ++k) sd[k] = Dot(p[k] - centre, axis);
        const bool neg[3] = {sd[0] < 0, sd[1] < 0, sd[2] < 0};
        if (neg[0] == neg[1] && neg[1] == neg[2]) continue;
        // The two edges that cross the disc's plane, each crossing point computed from its
        // lower-numbered vertex so that both triangles of an edge find the same point.
        V3 x[2];
        int n = 0;
        for (int k = 0; k < 3; ++k) {
          const int a = k, b = (k + 1) % 3;
          if (neg[a] == neg[b]) continue;
          const int lo = id[a] < id[b] ? a : b, hi = lo == a ? b : a;
          const double s = sd[lo] / (sd[lo] - sd[hi]);
          x[n++] = p[lo] + s * (p[hi] - p[lo]);
        }
        const V3 u = x[1] - x[0];
        const double uu = Dot(u, u);
        if (uu < 1e-24) continue;  // the plane through one vertex: its neighbours have it
        const double s = Dot(centre - x[0], u) / uu;
        Candidate k{};
        k.order = order++;
        if (s > 0 && s < 1) {
          // Inside the segment: the triangle's plane against the disc.
          V3 nrm = Cross(p[1] - p[0], p[2] - p[0]);
          if (nrm.z < 0) nrm = -1.0 * nrm;
          nrm = (1.0 / std::sqrt(Dot(nrm, nrm))) * nrm;
          const V3 perp = nrm - Dot(nrm, axis) * axis;
          const double np = std::sqrt(Dot(perp, perp));
          if (np < 1e-9) continue;  // a face parallel to the disc: its edges hold the contact
          const double dist = Dot(centre - p[0], nrm) - radius * np;
          if (!(dist < margin)) continue;
          k.radial = (-1.0 / np) * perp;
          const V3 wheel = centre + radius * k.radial;
          k.dist = dist;
          k.normal = nrm;
          k.pos = wheel - (0.5 * dist) * nrm;
          k.edge = false;
        } else {
          // A segment end: a contact only if the neighbouring segment has it as its closest
          // point too (checked below).
          k.end = s <= 0 ? x[0] : x[1];
          const V3 diff = centre - k.end;
          const double len = std::sqrt(Dot(diff, diff));
          if (len < 1e-12) continue;
          const double dist = len - radius;
          if (!(dist < margin)) continue;
          k.normal = (1.0 / len) * diff;
          k.radial = -1.0 * k.normal;
          const V3 wheel = centre + radius * k.radial;
          k.dist = dist;
          k.pos = 0.5 * (wheel + k.end);
          k.edge = true;
        }
        cand.push_back(k);
      }
    }
  }
  if (cand.empty()) return;

  // Segment ends: keep one of each point reported by two segments (a local minimum of the
  // distance along the polyline).
  size_t kept = 0;
  for (size_t i = 0; i < cand.size(); ++i) {
    if (cand[i].edge) {
      int same = 0;
      bool first = true;
      for (size_t j = 0; j < cand.size(); ++j) {
        if (!cand[j].edge) continue;
        const V3 e = cand[j].end - cand[i].end;
        if (Dot(e, e) < kSamePoint2) {
          ++same;
          if (j < i) first = false;
        }
      }
      if (same < 2 || !first) continue;
    }
    cand[kept++] = cand[i];
  }
  cand.resize(kept);

  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.dist != b.dist ? a.dist < b.dist : a.order < b.order;
  });
  const size_t start = out->size();
  for (const Candidate& k : cand) {
    bool separate = true;
    for (size_t j = start; j < out->size(); ++j) {
      if (Dot(k.radial, (*out)[j].radial) > kMinSeparationCos) {
        separate = false;
        break;
      }
    }
    if (!separate) continue;
    out->push_back(k);
    if (out->size() - start >= static_cast<size_t>(kMaxPerDisc)) break;
  }
}

mjfCollision g_mujoco = nullptr;

int Dispatch(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2, mjtNum margin) {
  if (UsesWheelContact(m)) {
    const int n = WheelHeightfieldContacts(m, d, con, g1, g2, margin);
    if (n >= 0) return n;
  }
  return g_mujoco(m, d, con, g1, g2, margin);
}

// Before main, so no simulation runs while the table changes.
const bool g_installed = [] {
  g_mujoco = mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_CYLINDER];
  mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_CYLINDER] = Dispatch;
  return true;
}();

int FindField(const mjModel* m) {
  for (int i = 0; i < m->nnumeric; ++i) {
    if (std::strcmp(m->names + m->name_numericadr[i], kWheelContactField) == 0) return i;
  }
  return -1;
}

}  // namespace

bool WheelContactBuildDefault() { return ROVER_WHEEL_CONTACT_DEFAULT != 0; }

bool UsesWheelContact(const mjModel* m) {
  const int i = FindField(m);
  if (i < 0 || m->numeric_size[i] < 1) return WheelContactBuildDefault();
  return m->numeric_data[m->numeric_adr[i]] != 0;
}

void SetWheelContact(mjModel* m, bool on) {
  const int i = FindField(m);
  if (i < 0 || m->numeric_size[i] < 1) {
    throw std::invalid_argument(std::string("SetWheelContact: the model has no numeric field '") +
                                kWheelContactField + "'");
  }
  m->numeric_data[m->numeric_adr[i]] = on ? 1 : 0;
}

bool WheelContactInstalled() {
  return g_installed && mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_CYLINDER] == Dispatch;
}

mjfCollision MujocoHeightfieldCylinder() { return g_mujoco; }

int WheelHeightfieldContacts(const mjModel* m, const mjData* d, mjContact* con, int hfield,
                             int cylinder, mjtNum margin) {
  if (m->geom_type[hfield] != mjGEOM_HFIELD || m->geom_type[cylinder] != mjGEOM_CYLINDER) {
    return -1;
  }
  const double radius = m->geom_size[3 * cylinder], half = m->geom_size[3 * cylinder + 1];
  const mjtNum* p1 = d->geom_xpos + 3 * hfield;
  const mjtNum* mat1 = d->geom_xmat + 9 * hfield;
  const mjtNum* p2 = d->geom_xpos + 3 * cylinder;
  const mjtNum* mat2 = d->geom_xmat + 9 * cylinder;
  // The cylinder in the heightfield's frame.
  const V3 centre = MulT(mat1, V3{p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]});
  const V3 axis = MulT(mat1, V3{mat2[2], mat2[5], mat2[8]});
  if (half > radius || std::abs(axis.z) > std::sqrt(0.5)) return -1;
  if (!std::isfinite(centre.x) || !std::isfinite(centre.y) || !std::isfinite(centre.z)) return 0;

  const int hid = m->geom_dataid[hfield];
  Field f;
  f.data = m->hfield_data + m->hfield_adr[hid];
  f.nrow = m->hfield_nrow[hid];
  f.ncol = m->hfield_ncol[hid];
  f.size0 = m->hfield_size[4 * hid];
  f.size1 = m->hfield_size[4 * hid + 1];
  f.size2 = m->hfield_size[4 * hid + 2];
  f.dx = 2 * f.size0 / (f.ncol - 1);
  f.dy = 2 * f.size1 / (f.nrow - 1);

  // Each disc's extent about its centre, on each axis (a circle of normal `axis`).
  const V3 ext{radius * std::sqrt(std::max(0.0, 1 - axis.x * axis.x)) + margin,
               radius * std::sqrt(std::max(0.0, 1 - axis.y * axis.y)) + margin,
               radius * std::sqrt(std::max(0.0, 1 - axis.z * axis.z)) + margin};
  thread_local std::vector<Candidate> scratch, found;
  found.clear();
  for (const double along : {-half, 0.0, half}) {
    const V3 c = centre + along * axis;
    const double zmin = c.z - ext.z;
    if (zmin > f.size2) continue;
    // The cells under the disc, widened by kPad so that a point of the disc on a grid line has
    // the cells on both sides (both triangles of every edge the disc can touch are seen); clamped
    // as doubles first (a diverged state may be anywhere).
    const auto cell = [](double v, int hi) {
      return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(hi)));
    };
    const int c0 = cell(std::floor((c.x - ext.x - kPad + f.size0) / f.dx), f.ncol - 1);
    const int c1 = cell(std::ceil((c.x + ext.x + kPad + f.size0) / f.dx), f.ncol - 1);
    const int r0 = cell(std::floor((c.y - ext.y - kPad + f.size1) / f.dy), f.nrow - 1);
    const int r1 = cell(std::ceil((c.y + ext.y + kPad + f.size1) / f.dy), f.nrow - 1);
    if (c0 >= c1 || r0 >= r1) continue;
    DiscContacts(f, c, axis, radius, margin, r0, r1, c0, c1, zmin, &scratch, &found);
  }

  const int n = std::min(static_cast<int>(found.size()), mjMAXCONPAIR);
  for (int i = 0; i < n; ++i) {
    const Candidate& k = found[i];
    const V3 nw = Mul(mat1, k.normal);
    const V3 pw = Mul(mat1, k.pos);
    mjContact& out = con[i];
    out.dist = k.dist;
    out.pos[0] = pw.x + p1[0];
    out.pos[1] = pw.y + p1[1];
    out.pos[2] = pw.z + p1[2];
    std::fill(out.frame, out.frame + 9, 0.0);
    out.frame[0] = nw.x;
    out.frame[1] = nw.y;
    out.frame[2] = nw.z;
  }
  return n;
}

}  // namespace rover::sim
