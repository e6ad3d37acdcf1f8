#include "rover/sim/ray_caster.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rover/sim/mujoco_model.h"

namespace rover::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kTol = 1e-6;  // m: the agreement asked of the casters

// A ray and the range it is cast to.
struct Ray {
  double o[3];
  double d[3];
  double range;
  const char* kind;
};

void Normalize(double v[3]) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (int k = 0; k < 3; ++k) v[k] /= n;
}

Ray MakeRay(double ox, double oy, double oz, double dx, double dy, double dz, double range,
            const char* kind) {
  Ray r{{ox, oy, oz}, {dx, dy, dz}, range, kind};
  Normalize(r.d);
  return r;
}

// A heightfield geom (nrow x ncol samples over 2 sx x 2 sy m, `elevation` m of relief on a
// `base` m base) with smooth random relief, flat plateaus at 0 and 1 and a few spikes, a dozen
// rocks of every primitive type, a rover whose geoms are in group 3, and a "marker" body for
// bodyexclude.
struct Scene {
  ModelPtr m;
  DataPtr d;
  int hfield_geom = -1;
  int marker_body = -1;
  double sx = 0, sy = 0, elevation = 0, z0 = 0;  // the field's geom sits at z = z0
  int nrow = 0, ncol = 0;
};

struct SceneSpec {
  int nrow = 64, ncol = 64;
  double sx = 8, sy = 8, elevation = 3, base = 1;
  std::string hfield_pose = "pos='0 0 -0.5'";  // the field's geom pose attributes
  double z0 = -0.5;
  bool rocks = true;
  uint64_t seed = 1;
};

Scene MakeScene(const SceneSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Scene s;
  s.sx = spec.sx, s.sy = spec.sy, s.elevation = spec.elevation, s.z0 = spec.z0;
  s.nrow = spec.nrow, s.ncol = spec.ncol;
  // Relief first: rocks stand on it.
  std::vector<float> data(static_cast<size_t>(spec.nrow) * spec.ncol);
  const double p[4] = {uni(rng) * 6, uni(rng) * 6, uni(rng) * 6, uni(rng) * 6};
  for (int r = 0; r < spec.nrow; ++r) {
    for (int c = 0; c < spec.ncol; ++c) {
      const double u = static_cast<double>(c) / (spec.ncol - 1);
      const double v = static_cast<double>(r) / (spec.nrow - 1);
      double h = 0.5 + 0.25 * std::sin(7 * u + p[0]) * std::cos(5 * v + p[1]) +
                 0.15 * std::sin(19 * u + 13 * v + p[2]) + 0.05 * std::cos(40 * v + p[3]) +
                 0.04 * (uni(rng) - 0.5);
      if (u > 0.1 && u < 0.25 && v > 0.6 && v < 0.8) h = 1.0;  // plateau at the top
      if (u > 0.7 && u < 0.85 && v > 0.1 && v < 0.3) h = 0.0;  // floor at the bottom
      if (uni(rng) < 0.002) h = 1.0;                           // spikes
      data[static_cast<size_t>(r) * spec.ncol + c] = static_cast<float>(std::clamp(h, 0.0, 1.0));
    }
  }
  auto ground = [&](double x, double y) {  // the nearest sample, good enough to place rocks
    const int c =
        std::clamp(static_cast<int>(std::lround((x + spec.sx) / (2 * spec.sx) * (spec.ncol - 1))),
                   0, spec.ncol - 1);
    const int r =
        std::clamp(static_cast<int>(std::lround((y + spec.sy) / (2 * spec.sy) * (spec.nrow - 1))),
                   0, spec.nrow - 1);
    return spec.z0 + data[static_cast<size_t>(r) * spec.ncol + c] * spec.elevation;
  };
  std::ostringstream xml;
  xml.precision(17);
  xml << "<mujoco><asset><hfield name='terrain' nrow='" << spec.nrow << "' ncol='" << spec.ncol
      << "' size='" << spec.sx << " " << spec.sy << " " << spec.elevation << " " << spec.base
      << "'/></asset><worldbody>"
      << "<geom name='ground' type='hfield' hfield='terrain' " << spec.hfield_pose << "/>";
  if (spec.rocks) {
    const char* types[12] = {"box",     "box",       "box",       "sphere",
                             "sphere",  "ellipsoid", "ellipsoid", "ellipsoid",
                             "capsule", "capsule",   "cylinder",  "cylinder"};
    for (int k = 0; k < 12; ++k) {
      const double x = (uni(rng) * 1.6 - 0.8) * spec.sx, y = (uni(rng) * 1.6 - 0.8) * spec.sy;
      const double a = 0.2 + 0.6 * uni(rng), b = 0.2 + 0.6 * uni(rng), c = 0.2 + 0.6 * uni(rng);
      xml << "<geom name='rock" << k << "' type='" << types[k] << "' size='" << a << " " << b << " "
          << c << "' pos='" << x << " " << y << " " << ground(x, y) + 0.3 * c << "' euler='"
          << uni(rng) * 90 << " " << uni(rng) * 90 << " " << uni(rng) * 180 << "'/>";
    }
  }
  // The rover: group 3 (hidden from its own LiDAR), on a free joint, as it will be.
  xml << "<body name='rover' pos='1 1 " << ground(1, 1) + 0.6 << "'><freejoint/>"
      << "<geom type='box' size='0.5 0.3 0.2' group='3'/>"
      << "<body name='mast' pos='0 0 0.5'><geom type='cylinder' size='0.05 0.3' group='3'/>"
      << "</body></body>"
      << "<body name='marker' pos='-2 -2 " << ground(-2, -2) + 1.0 << "'>"
      << "<geom type='sphere' size='0.4'/></body>"
      << "</worldbody></mujoco>";
  s.m = LoadModelFromString(xml.str());
  std::copy(data.begin(), data.end(), s.m->hfield_data);
  s.d = MakeData(s.m.get());
  mj_forward(s.m.get(), s.d.get());
  s.hfield_geom = mj_name2id(s.m.get(), mjOBJ_GEOM, "ground");
  s.marker_body = mj_name2id(s.m.get(), mjOBJ_BODY, "marker");
  return s;
}

// Position of the sample (r, c) in the world, exactly as MuJoCo computes it (identity pose).
double VertexX(const Scene& s, int c) { return (2.0 * s.sx) / (s.ncol - 1) * c - s.sx; }
double VertexY(const Scene& s, int r) { return (2.0 * s.sy) / (s.nrow - 1) * r - s.sy; }
double SampleZ(const Scene& s, int r, int c) {
  return s.z0 + s.m->hfield_data[static_cast<size_t>(r) * s.ncol + c] * s.elevation;
}

// Random rays of every kind the LiDAR and the tests care about; `n` of the general kinds, and
// the structured ones (edges, diagonals, vertices, walls) on top.
std::vector<Ray> MakeRays(const Scene& s, int n, uint64_t seed, bool walls = true) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto in = [&](double a, double b) { return a + (b - a) * uni(rng); };
  auto random_dir = [&](double d[3]) {
    std::normal_distribution<double> g;
    for (int k = 0; k < 3; ++k) d[k] = g(rng);
  };
  const double top = s.z0 + s.elevation;
  std::vector<Ray> rays;
  // The surface height under (x, y), approximately (for origins just above it).
  auto surface = [&](double x, double y) {
    const int c =
        std::clamp(static_cast<int>((x + s.sx) / (2 * s.sx) * (s.ncol - 1)), 0, s.ncol - 2);
    const int r =
        std::clamp(static_cast<int>((y + s.sy) / (2 * s.sy) * (s.nrow - 1)), 0, s.nrow - 2);
    return std::max(
        {SampleZ(s, r, c), SampleZ(s, r + 1, c), SampleZ(s, r, c + 1), SampleZ(s, r + 1, c + 1)});
  };
  for (int i = 0; i < n; ++i) {
    Ray r{};
    const int kind = i % 10;
    if (kind < 3) {  // anywhere, any direction, over and around the field
      r = MakeRay(in(-1.5, 1.5) * s.sx, in(-1.5, 1.5) * s.sy, in(s.z0 - 1.5, top + 3), 0, 0, 0, 100,
                  "random");
      random_dir(r.d);
    } else if (kind < 6) {  // LiDAR-like: above the ground, -60..+20 deg
      const double x = in(-1, 1) * s.sx, y = in(-1, 1) * s.sy;
      const double el = in(-60, 20) * kDeg, az = in(0, 2 * kPi);
      r = MakeRay(x, y, surface(x, y) + in(0.1, 3), std::cos(el) * std::cos(az),
                  std::cos(el) * std::sin(az), std::sin(el), in(1, 40), "lidar");
    } else if (kind == 6) {  // grazing: just above the surface, nearly horizontal
      const double x = in(-1, 1) * s.sx, y = in(-1, 1) * s.sy;
      const double el = in(-0.02, 0.01), az = in(0, 2 * kPi);
      r = MakeRay(x, y, surface(x, y) + std::pow(10.0, in(-5, -1)), std::cos(el) * std::cos(az),
                  std::cos(el) * std::sin(az), std::sin(el), 100, "grazing");
    } else if (kind == 7) {  // from far outside the footprint, aimed at the field
      const double az = in(0, 2 * kPi), dist = in(50, 1000);
      const double tx = in(-1, 1) * s.sx, ty = in(-1, 1) * s.sy, tz = in(s.z0, top);
      const double ox = tx + dist * std::cos(az), oy = ty + dist * std::sin(az);
      const double oz = tz + in(-0.05, 0.3) * dist;
      r = MakeRay(ox, oy, oz, tx - ox, ty - oy, tz - oz, 2000, "far");
    } else if (kind == 8) {  // starting inside the ground or the base, or below the field
      r = MakeRay(in(-1.2, 1.2) * s.sx, in(-1.2, 1.2) * s.sy, in(s.z0 - 1.2, top), 0, 0, 0, 100,
                  "below");
      random_dir(r.d);
      Normalize(r.d);
    } else {  // axis-parallel directions
      static const double kAxes[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                         {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
      const double* a = kAxes[static_cast<int>(in(0, 6)) % 6];
      r = MakeRay(in(-1.3, 1.3) * s.sx, in(-1.3, 1.3) * s.sy, in(s.z0 - 0.5, top + 1), a[0], a[1],
                  a[2], 100, "axis");
    }
    Normalize(r.d);
    rays.push_back(r);
  }
  // Structured rays. Along grid lines x = x_c (and y = y_r): the projection stays on the line
  // exactly, over the edges the triangles of both neighbouring cells share.
  const int structured = std::max(1, n / 20);
  for (int i = 0; i < structured; ++i) {
    const int c = static_cast<int>(in(0, s.ncol - 1e-9)),
              rr = static_cast<int>(in(0, s.nrow - 1e-9));
    const double sign = uni(rng) < 0.5 ? -1 : 1, drop = std::pow(10.0, in(-4, -0.5));
    rays.push_back(MakeRay(VertexX(s, c), in(-1.2, 1.2) * s.sy, top + in(-0.5, 0.3), 0, sign, -drop,
                           100, "edge-x"));
    rays.push_back(MakeRay(in(-1.2, 1.2) * s.sx, VertexY(s, rr), top + in(-0.5, 0.3), sign, 0,
                           -drop, 100, "edge-y"));
    // Along the cells' diagonals (the shared edge of the two triangles) and across them
    // (through vertices), from a vertex.
    const double sx = (2.0 * s.sx) / (s.ncol - 1), sy = (2.0 * s.sy) / (s.nrow - 1);
    rays.push_back(MakeRay(VertexX(s, c), VertexY(s, rr), SampleZ(s, rr, c) + in(1e-4, 0.5),
                           sign * sx, sign * sy, -drop, 100, "diagonal"));
    rays.push_back(MakeRay(VertexX(s, c), VertexY(s, rr), SampleZ(s, rr, c) + in(1e-4, 0.5),
                           sign * sx, -sign * sy, -drop, 100, "anti-diagonal"));
    // Straight down (and up from below) on a vertex, and on an edge's midpoint.
    rays.push_back(
        MakeRay(VertexX(s, c), VertexY(s, rr), top + in(0, 2), 0, 0, -1, 100, "down-on-vertex"));
    rays.push_back(
        MakeRay(VertexX(s, c), VertexY(s, rr), s.z0 - in(0.01, 0.9), 0, 0, 1, 100, "up-on-vertex"));
    if (c + 1 < s.ncol) {
      rays.push_back(MakeRay(0.5 * (VertexX(s, c) + VertexX(s, c + 1)), VertexY(s, rr), top + 1, 0,
                             0, -1, 100, "down-on-edge"));
    }
    if (walls) {  // into the side walls from outside, nearly horizontal, below the top
      const int side = static_cast<int>(in(0, 4)) % 4;
      const double along = in(-1, 1), z = in(s.z0 - 0.5, top + 0.2), tilt = in(-0.05, 0.05);
      const double skew = in(-0.3, 0.3);
      if (side < 2) {
        const double sg = side == 0 ? -1 : 1;
        rays.push_back(
            MakeRay(sg * (s.sx + in(0.1, 5)), along * s.sy, z, -sg, skew, tilt, 100, "wall-x"));
      } else {
        const double sg = side == 2 ? -1 : 1;
        rays.push_back(
            MakeRay(along * s.sx, sg * (s.sy + in(0.1, 5)), z, skew, -sg, tilt, 100, "wall-y"));
      }
    }
  }
  return rays;
}

// mj_ray's exclusions for the params.
struct Oracle {
  const mjModel* m;
  const mjData* d;
  SceneCasterParams params;
  double Ray(const double o[3], const double dir[3], double range, int* id) const {
    const double r =
        mj_ray(m, d, o, dir, params.geomgroup.data(), params.see_static, params.body_exclude, id);
    if (r < 0 || r > range) {
      *id = -1;
      return -1;
    }
    return r;
  }
};

// What the oracle saw: hits, and hits on geoms other than the heightfield.
struct Seen {
  int hits = 0, primitive_hits = 0;
};

// Casts `rays` with the caster and with mj_ray (on 2 threads: it is slow), and compares hit or
// miss, distance (within kTol) and geom id; with `hfield_only`, HeightfieldCaster against
// mj_rayHfield instead.
::testing::AssertionResult SameAsMujoco(const Scene& s, const SceneCaster& caster,
                                        const std::vector<Ray>& rays, bool hfield_only = false,
                                        Seen* seen = nullptr) {
  const Oracle oracle{s.m.get(), s.d.get(), caster.params()};
  std::vector<double> want(rays.size()), got(rays.size());
  std::vector<int> want_id(rays.size()), got_id(rays.size());
  const HeightfieldCaster& hf = caster.heightfields().at(0);
  auto work = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Ray& r = rays[i];
      if (hfield_only) {
        const double x = mj_rayHfield(s.m.get(), s.d.get(), s.hfield_geom, r.o, r.d);
        want[i] = x >= 0 && x <= r.range ? x : -1;
        want_id[i] = got_id[i] = 0;
        got[i] = hf.Cast(r.o, r.d, r.range);
      } else {
        want[i] = oracle.Ray(r.o, r.d, r.range, &want_id[i]);
        got[i] = caster.Cast(r.o, r.d, r.range, &got_id[i]);
      }
    }
  };
  std::thread other(work, rays.size() / 2, rays.size());
  work(0, rays.size() / 2);
  other.join();
  int bad = 0;
  Seen counts;
  std::ostringstream msg;
  msg.precision(17);
  for (size_t i = 0; i < rays.size(); ++i) {
    counts.hits += want[i] >= 0;
    counts.primitive_hits += want[i] >= 0 && !hfield_only && want_id[i] != s.hfield_geom;
    const bool same = (want[i] < 0) == (got[i] < 0) &&
                      (want[i] < 0 || std::abs(want[i] - got[i]) <= kTol) &&
                      want_id[i] == got_id[i];
    if (same) continue;
    if (++bad <= 8) {
      const Ray& r = rays[i];
      msg << "\n  ray " << i << " (" << r.kind << ") from " << r.o[0] << " " << r.o[1] << " "
          << r.o[2] << " along " << r.d[0] << " " << r.d[1] << " " << r.d[2] << " range " << r.range
          << ": MuJoCo " << want[i] << " (geom " << want_id[i] << "), caster " << got[i]
          << " (geom " << got_id[i] << ")";
    }
  }
  if (seen) *seen = counts;
  if (bad == 0) {
    return ::testing::AssertionSuccess()
           << rays.size() << " rays agree, " << counts.hits << " hits";
  }
  return ::testing::AssertionFailure()
         << bad << " of " << rays.size() << " rays differ" << msg.str();
}

TEST(RayCasterTest, FlatFieldGivesTheAnalyticRange) {
  // A flat field at h = z0 + 0.25 * 4 = 0.5 m; from 2 m above, a ray at elevation -e reaches
  // it at (2 - 0.5) / sin(e).
  SceneSpec spec;
  spec.nrow = spec.ncol = 201;
  spec.sx = spec.sy = 100;
  spec.elevation = 4;
  spec.z0 = -0.5;
  spec.rocks = false;
  Scene s = MakeScene(spec);
  std::fill(s.m->hfield_data, s.m->hfield_data + 201 * 201, 0.25f);
  const HeightfieldCaster hf(s.m.get(), s.d.get(), s.hfield_geom);
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  params.body_exclude = s.marker_body;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  const double h = 0.5, sensor[3] = {0.3, -0.2, 2.0};
  int rays = 0;
  for (int l = 0; l < 32; ++l) {
    const double el = (-30.67 + l * 4.0 / 3.0) * kDeg;
    for (int a = 0; a < 360; a += 7) {
      const double az = a * kDeg;
      const double dir[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                             std::sin(el)};
      const double want =
          el < 0 && (sensor[2] - h) / std::sin(-el) <= 70 ? (sensor[2] - h) / std::sin(-el) : -1;
      int id = -2;
      EXPECT_NEAR(hf.Cast(sensor, dir, 70), want, 1e-9) << "elevation " << el / kDeg;
      EXPECT_NEAR(caster.Cast(sensor, dir, 70, &id), want, 1e-9) << "elevation " << el / kDeg;
      EXPECT_EQ(id, want < 0 ? -1 : s.hfield_geom);
      ++rays;
    }
  }
  EXPECT_EQ(rays, 32 * 52);
}

TEST(RayCasterTest, RowsRunAlongYAndColumnsAlongX) {
  // data[r * ncol + c] is the sample at x = -sx + c dx, y = -sy + r dy, height data * size[2].
  SceneSpec spec;
  spec.nrow = 3, spec.ncol = 5, spec.sx = 2, spec.sy = 1, spec.elevation = 1.4, spec.z0 = 0;
  spec.hfield_pose = "pos='0 0 0'";
  spec.rocks = false;
  Scene s = MakeScene(spec);
  for (int k = 0; k < 15; ++k) s.m->hfield_data[k] = static_cast<float>(k) / 14.0f;
  const HeightfieldCaster hf(s.m.get(), s.d.get(), s.hfield_geom);
  const double down[3] = {0, 0, -1};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c) {
      const double o[3] = {-2.0 + c, -1.0 + r, 3};
      const double want = 3 - (r * 5 + c) / 14.0f * 1.4;
      EXPECT_NEAR(hf.Cast(o, down, 10), want, 1e-12) << "row " << r << " col " << c;
      EXPECT_NEAR(mj_rayHfield(s.m.get(), s.d.get(), s.hfield_geom, o, down), want, 1e-12);
    }
  }
  EXPECT_EQ(hf.rows(), 3);
  EXPECT_EQ(hf.cols(), 5);
}

TEST(RayCasterTest, RandomAndGrazingRaysMatchMjRay) {
  // The oracle test: mj_ray with the same exclusions (the rover's group 3 off, the marker body
  // excluded), on 100,000 random rays and the structured grazing ones.
  Scene s = MakeScene({});
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  params.body_exclude = s.marker_body;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  EXPECT_EQ(caster.num_primitive_geoms(), 12);  // the rocks: rover hidden, marker excluded
  const std::vector<Ray> rays = MakeRays(s, 100000, 11);
  EXPECT_GE(rays.size(), 130000u);
  Seen seen;
  EXPECT_TRUE(SameAsMujoco(s, caster, rays, /*hfield_only=*/false, &seen));
  EXPECT_GT(seen.hits, 70000);           // about 82,000
  EXPECT_GT(seen.primitive_hits, 7000);  // about 8,000 on the rocks
}

TEST(RayCasterTest, HeightfieldAloneMatchesMjRayHfield) {
  Scene s = MakeScene({});
  const SceneCaster caster(s.m.get(), s.d.get());
  EXPECT_TRUE(SameAsMujoco(s, caster, MakeRays(s, 30000, 12), /*hfield_only=*/true));
}

TEST(RayCasterTest, SeesWhatMjRaySeesWithEveryGroupOn) {
  // With all groups on the rover is seen too, and nothing is excluded.
  Scene s = MakeScene({});
  const SceneCaster caster(s.m.get(), s.d.get());
  EXPECT_EQ(caster.num_primitive_geoms(), 15);
  EXPECT_TRUE(SameAsMujoco(s, caster, MakeRays(s, 10000, 13)));
  // Planes and heightfields ignore geomgroup, as in 2.2.2's mj_ray.
  SceneCasterParams none;
  none.geomgroup.fill(0);
  const SceneCaster blind(s.m.get(), s.d.get(), none);
  EXPECT_EQ(blind.num_primitive_geoms(), 0);
  EXPECT_EQ(blind.heightfields().size(), 1u);
  EXPECT_TRUE(SameAsMujoco(s, blind, MakeRays(s, 5000, 14)));
}

TEST(RayCasterTest, RotatedAndShiftedFieldMatchesMjRay) {
  SceneSpec spec;
  spec.nrow = 48, spec.ncol = 48;
  spec.sx = 6, spec.sy = 6;
  spec.hfield_pose = "pos='0.37 -0.21 -0.5' euler='4 -3 30'";
  spec.seed = 5;
  Scene s = MakeScene(spec);
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  // The structured rays are laid out in the unrotated frame: here they are just more rays.
  EXPECT_TRUE(SameAsMujoco(s, caster, MakeRays(s, 20000, 15)));
}

TEST(RayCasterTest, LargerFieldMatchesMjRayHfield) {
  // 200 x 200 samples: many pyramid blocks (8 and 64 cells) and long walks; steep and LiDAR
  // rays keep mj_rayHfield's rectangles small enough to run.
  SceneSpec spec;
  spec.nrow = spec.ncol = 200;
  spec.sx = spec.sy = 20;
  spec.rocks = false;
  spec.seed = 9;
  Scene s = MakeScene(spec);
  const SceneCaster caster(s.m.get(), s.d.get());
  EXPECT_TRUE(SameAsMujoco(s, caster, MakeRays(s, 4000, 16), /*hfield_only=*/true));
}

TEST(RayCasterTest, AFewGeomsTestedOneByOneMatchMjRay) {
  // Up to SceneCaster's kFewGeoms primitive geoms skip the grid: here the rover's box and mast
  // and the marker sphere, seen with every group on, and the marker alone.
  SceneSpec spec;
  spec.rocks = false;
  spec.seed = 23;
  Scene s = MakeScene(spec);
  const SceneCaster all(s.m.get(), s.d.get());
  ASSERT_EQ(all.num_primitive_geoms(), 3);
  Seen seen;
  EXPECT_TRUE(SameAsMujoco(s, all, MakeRays(s, 20000, 24), /*hfield_only=*/false, &seen));
  EXPECT_GT(seen.primitive_hits, 100);
  SceneCasterParams no_rover;
  no_rover.geomgroup[3] = 0;
  const SceneCaster marker(s.m.get(), s.d.get(), no_rover);
  ASSERT_EQ(marker.num_primitive_geoms(), 1);
  EXPECT_TRUE(SameAsMujoco(s, marker, MakeRays(s, 20000, 25), /*hfield_only=*/false, &seen));
  EXPECT_GT(seen.primitive_hits, 20);
}

TEST(RayCasterTest, RaysFromInsideTheTopBoxNearItsWallsAndCornersMatchMjRayHfield) {
  // The caster skips MuJoCo's box test for a ray from inside the top box that leaves through
  // its cap before it could reach a side face (or its range). Rays here sit on either side of
  // that rule: from just inside the walls and the cap, towards the walls and the corners, at
  // every tilt from grazing to steep, with ranges that end just before, at and after a wall.
  Scene s = MakeScene({});
  const SceneCaster caster(s.m.get(), s.d.get());
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto in = [&](double a, double b) { return a + (b - a) * uni(rng); };
  const double top = s.z0 + s.elevation;
  std::vector<Ray> rays;
  for (int i = 0; i < 6000; ++i) {
    // 1e-9 .. 1 m inside a wall (or two, at a corner), and 1e-9 .. 0.5 m below the cap.
    const double gap = std::pow(10.0, in(-9, 0));
    const double sgx = uni(rng) < 0.5 ? -1 : 1, sgy = uni(rng) < 0.5 ? -1 : 1;
    const bool corner = i % 3 == 0;
    const double x = corner || i % 3 == 1 ? sgx * (s.sx - gap) : in(-1, 1) * s.sx;
    const double y = corner || i % 3 == 2 ? sgy * (s.sy - gap * in(0.5, 2)) : in(-1, 1) * s.sy;
    const double z = i % 4 == 0 ? top - std::pow(10.0, in(-9, -0.3)) : in(s.z0 + 0.05, top);
    // Outwards through the nearby wall(s), or along them, tilted up or down.
    const double az = std::atan2(sgy * (corner || i % 3 == 2 ? 1 : in(-1, 1)),
                                 sgx * (corner || i % 3 == 1 ? 1 : in(-1, 1))) +
                      in(-0.3, 0.3);
    const double el = in(-1.2, 0.6) * (uni(rng) < 0.3 ? 1e-3 : 1);
    const double range = std::pow(10.0, in(-6, 1.5));
    rays.push_back(MakeRay(x, y, z, std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                           std::sin(el), range, "inside-near-wall"));
  }
  Seen seen;
  EXPECT_TRUE(SameAsMujoco(s, caster, rays, /*hfield_only=*/true, &seen));
  EXPECT_GT(seen.hits, 1500);  // walls and ground both hit
  EXPECT_TRUE(SameAsMujoco(s, caster, rays, /*hfield_only=*/false));
}

TEST(RayCasterTest, RangeLimitsAreExact) {
  Scene s = MakeScene({});
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  const Oracle oracle{s.m.get(), s.d.get(), params};
  std::vector<Ray> rays = MakeRays(s, 4000, 17, /*walls=*/false);
  int checked = 0;
  for (const Ray& r : rays) {
    int id;
    const double x = oracle.Ray(r.o, r.d, 1e9, &id);
    if (x < 1e-3) continue;
    EXPECT_NEAR(caster.Cast(r.o, r.d, x + 1e-7, &id), x, kTol);
    EXPECT_EQ(caster.Cast(r.o, r.d, x - 1e-7, &id), -1);
    EXPECT_EQ(id, -1);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  const double o[3] = {0, 0, 10}, down[3] = {0, 0, -1};
  EXPECT_EQ(caster.Cast(o, down, -1, nullptr), -1);
  EXPECT_EQ(caster.Cast(o, down, 0, nullptr), -1);
}

TEST(RayCasterTest, WallsOfNonSquareFields) {
  // MuJoCo 2.2.2 reads the profile of the two walls normal to x (at x = -sx and x = +sx)
  // with row stride nrow; the caster uses the true one (stride ncol). Horizontal rays into
  // those walls show both: the caster's wall is the edge column's profile, mj_rayHfield's the
  // stride-nrow one. Every ray that does not enter through those walls agrees.
  SceneSpec spec;
  spec.nrow = 9, spec.ncol = 17;  // nrow < ncol: 2.2.2 stays inside the data
  spec.sx = 4, spec.sy = 2, spec.elevation = 2, spec.z0 = 0;
  spec.hfield_pose = "pos='0 0 0'";
  spec.rocks = false;
  spec.seed = 3;
  Scene s = MakeScene(spec);
  const HeightfieldCaster hf(s.m.get(), s.d.get(), s.hfield_geom);
  const float* data = s.m->hfield_data;
  auto profile = [&](double y, int col, int stride) {  // normalised wall height at y
    const double v = (y + s.sy) / ((2.0 * s.sy) / (s.nrow - 1));
    const double v0 = std::clamp(std::floor(v), 0.0, s.nrow - 2.0);
    return data[static_cast<int>(v0) * stride + col] * (v0 + 1 - v) +
           data[(static_cast<int>(v0) + 1) * stride + col] * (v - v0);
  };
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int walls_differ = 0;
  for (int i = 0; i < 2000; ++i) {
    const int side = i % 2;  // 0: wall at -sx (column 0), 1: wall at +sx (column ncol - 1)
    const double y = (uni(rng) * 1.98 - 0.99) * s.sy, z = uni(rng) * s.elevation;
    const double sg = side == 0 ? -1 : 1;
    const double o[3] = {sg * (s.sx + 1), y, z}, dir[3] = {-sg, 0, 0};
    const int col = side == 0 ? 0 : s.ncol - 1;
    const bool true_wall = z / s.elevation < profile(y, col, s.ncol);
    const bool mujoco_wall = z / s.elevation < profile(y, col, s.nrow);
    const double ours = hf.Cast(o, dir, 100);
    const double theirs = mj_rayHfield(s.m.get(), s.d.get(), s.hfield_geom, o, dir);
    EXPECT_EQ(std::abs(ours - 1.0) < 1e-9, true_wall) << "y " << y << " z " << z;
    EXPECT_EQ(std::abs(theirs - 1.0) < 1e-9, mujoco_wall) << "y " << y << " z " << z;
    walls_differ += true_wall != mujoco_wall;
  }
  EXPECT_GT(walls_differ, 100);  // the 2.2.2 defect is real, and shows on this field
  // Rays from above the field (down through the top face, never through an x wall) agree.
  const SceneCaster caster(s.m.get(), s.d.get());
  std::vector<Ray> rays;
  for (int i = 0; i < 5000; ++i) {
    const double x = (uni(rng) * 1.8 - 0.9) * s.sx, y = (uni(rng) * 2 - 1) * s.sy;
    const double el = -(5 + 80 * uni(rng)) * kDeg, az = 2 * kPi * uni(rng);
    Ray r = MakeRay(x, y, s.elevation + 0.01, std::cos(el) * std::cos(az),
                    std::cos(el) * std::sin(az), std::sin(el), 100, "from-above");
    // Keep rays whose path to the ground stays over the field.
    const double t = (s.elevation + 0.01) / -r.d[2];
    if (std::abs(x + t * r.d[0]) < s.sx && std::abs(y + t * r.d[1]) < s.sy) rays.push_back(r);
  }
  EXPECT_GT(rays.size(), 2000u);
  // So do rays into the two walls normal to y, which 2.2.2 reads right (kept away from the x
  // walls: a ray leaving through one of those can meet 2.2.2's wrong profile there).
  for (int i = 0; i < 2000; ++i) {
    const double sg = i % 2 == 0 ? -1 : 1;
    const double x = (uni(rng) * 1.6 - 0.8) * s.sx, z = uni(rng) * s.elevation;
    rays.push_back(MakeRay(x, sg * (s.sy + 1), z, 0.2 * (uni(rng) - 0.5), -sg,
                           0.1 * (uni(rng) - 0.5), 100, "wall-y"));
  }
  EXPECT_TRUE(SameAsMujoco(s, caster, rays, /*hfield_only=*/true));
}

TEST(RayCasterTest, BatchOverThreadsEqualsOneByOne) {
  Scene s = MakeScene({});
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  const std::vector<Ray> rays = MakeRays(s, 20000, 18);
  std::vector<double> origins, dirs;
  for (const Ray& r : rays) {
    origins.insert(origins.end(), r.o, r.o + 3);
    dirs.insert(dirs.end(), r.d, r.d + 3);
  }
  std::vector<double> one(rays.size()), two(rays.size());
  std::vector<int> id_one(rays.size()), id_two(rays.size());
  caster.CastBatch(origins, dirs, 50, one, id_one, 1);
  caster.CastBatch(origins, dirs, 50, two, id_two, 2);
  for (size_t i = 0; i < rays.size(); ++i) {
    int id;
    const double x = caster.Cast(rays[i].o, rays[i].d, 50, &id);
    ASSERT_EQ(one[i], x) << i;
    ASSERT_EQ(two[i], x) << i;
    ASSERT_EQ(id_one[i], id);
    ASSERT_EQ(id_two[i], id);
  }
  // One origin shared by all rays; no ids wanted.
  const double sensor[3] = {0.5, 0.5, 4};
  std::vector<double> shared(rays.size());
  caster.CastBatch(std::span<const double>(sensor, 3), dirs, 50, shared, {}, 2);
  EXPECT_EQ(shared[7], caster.Cast(sensor, rays[7].d, 50, nullptr));
  EXPECT_THROW(caster.CastBatch(origins, dirs, 50, std::span<double>(one.data(), 5), {}, 1),
               std::invalid_argument);
}

TEST(RayCasterTest, PoolGivesTheSameRaysForAnyThreadCountOverManySmallBatches) {
  // The closed loop's pattern: many small batches (one physics step's firings, ~1,400 rays)
  // through the same persistent threads. Sizes around the chunk size and the thread count.
  Scene s = MakeScene({});
  SceneCasterParams params;
  params.geomgroup[3] = 0;
  const SceneCaster caster(s.m.get(), s.d.get(), params);
  const std::vector<Ray> rays = MakeRays(s, 12000, 21);
  std::vector<double> origins, dirs;
  for (const Ray& r : rays) {
    origins.insert(origins.end(), r.o, r.o + 3);
    dirs.insert(dirs.end(), r.d, r.d + 3);
  }
  std::vector<double> want(rays.size());
  std::vector<int> want_id(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    want[i] = caster.Cast(rays[i].o, rays[i].d, 50, &want_id[i]);
  }
  CastPool one(1), two(2), three(3);
  EXPECT_EQ(two.num_threads(), 2);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<size_t> batch_size(0, 1500);
  size_t begin = 0;
  int batches = 0;
  for (int pass = 0; pass < 3; ++pass, begin = 0) {
    while (begin < rays.size()) {
      const size_t n = std::min(rays.size() - begin, batches % 7 == 0 ? size_t{1} + batches % 3
                                                                       : batch_size(rng));
      for (CastPool* pool : {&one, &two, &three}) {
        std::vector<double> got(n, -2);
        std::vector<int> id(n, -2);
        caster.CastBatch(std::span<const double>(origins).subspan(3 * begin, 3 * n),
                         std::span<const double>(dirs).subspan(3 * begin, 3 * n), 50, got, id,
                         *pool);
        for (size_t k = 0; k < n; ++k) {
          // Bit for bit: the same double, not just within a tolerance.
          ASSERT_EQ(std::memcmp(&got[k], &want[begin + k], sizeof(double)), 0)
              << "ray " << begin + k << " on " << pool->num_threads() << " threads";
          ASSERT_EQ(id[k], want_id[begin + k]);
        }
      }
      begin += n;
      ++batches;
    }
  }
  EXPECT_GT(batches, 40);
  EXPECT_THROW(caster.CastBatch(origins, dirs, 50, std::span<double>(want.data(), 5), {}, two),
               std::invalid_argument);
}

TEST(RayCasterTest, PoolRunsEveryItemOnceAndPassesExceptionsOn) {
  CastPool pool(2);
  std::vector<std::atomic<int>> count(10007);
  std::atomic<int> seen_other_thread{0};
  const std::thread::id caller = std::this_thread::get_id();
  for (int round = 0; round < 50; ++round) {
    pool.Run(count.size(), 13, [&](size_t b, size_t e) {
      ASSERT_LE(e - b, 13u);
      for (size_t i = b; i < e; ++i) ++count[i];
      if (std::this_thread::get_id() != caller) seen_other_thread = 1;
      // The first chunks slow enough that the worker is awake before they are all taken.
      if (b < 5 * 13) std::this_thread::sleep_for(std::chrono::microseconds(100));
    });
  }
  for (size_t i = 0; i < count.size(); ++i) ASSERT_EQ(count[i].load(), 50) << i;
  EXPECT_EQ(seen_other_thread.load(), 1);
  // An exception thrown on either thread reaches the caller; the pool keeps working.
  for (int round = 0; round < 20; ++round) {
    const size_t bad = static_cast<size_t>(round * 37 % 500);
    EXPECT_THROW(pool.Run(500, 4,
                          [&](size_t b, size_t e) {
                            if (bad >= b && bad < e) throw std::runtime_error("bad ray");
                          }),
                 std::runtime_error);
  }
  std::atomic<size_t> total{0};
  pool.Run(1000, 10, [&](size_t b, size_t e) { total += e - b; });
  EXPECT_EQ(total.load(), 1000u);
  EXPECT_THROW(CastPool(0), std::invalid_argument);
}

TEST(RayCasterTest, BadInputIsRejectedWithTheValue) {
  Scene s = MakeScene({});
  try {
    HeightfieldCaster(s.m.get(), s.d.get(), 1);  // a rock
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("not a heightfield"));
  }
  s.m->hfield_data[70] = 1.5f;
  try {
    HeightfieldCaster(s.m.get(), s.d.get(), s.hfield_geom);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("1.5"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("row 1, column 6"));
  }
  s.m->hfield_data[70] = 0.5f;
  SceneCasterParams bad;
  bad.grid_cell_m = -2;
  EXPECT_THROW(SceneCaster(s.m.get(), s.d.get(), bad), std::invalid_argument);
  bad.grid_cell_m = 0;
  bad.body_exclude = 1000;
  EXPECT_THROW(SceneCaster(s.m.get(), s.d.get(), bad), std::invalid_argument);
  const ModelPtr mesh = LoadModelFromString(R"(
    <mujoco>
      <asset><mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/></asset>
      <worldbody><geom type="mesh" mesh="tet"/></worldbody>
    </mujoco>)");
  try {
    SceneCaster(mesh.get(), nullptr);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("geom 0"));
  }
}

TEST(RayCasterTest, PosesFollowTheData) {
  // Built without mjData: poses at qpos0. UpdatePoses then follows a moved body.
  Scene s = MakeScene({});
  const SceneCaster caster(s.m.get(), nullptr);
  EXPECT_TRUE(SameAsMujoco(s, caster, MakeRays(s, 2000, 19)));
  SceneCaster moving(s.m.get(), s.d.get());
  s.d->qpos[0] += 2.0;  // the rover's free joint: 2 m along x
  s.d->qpos[2] += 1.0;
  mj_forward(s.m.get(), s.d.get());
  moving.UpdatePoses(s.d.get());
  EXPECT_TRUE(SameAsMujoco(s, moving, MakeRays(s, 2000, 20)));
}

}  // namespace
}  // namespace rover::sim
