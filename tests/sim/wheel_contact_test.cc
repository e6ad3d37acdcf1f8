#include "rover/sim/wheel_contact.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "rover/sim/mujoco_model.h"

namespace rover::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kR = 0.35, kHalf = 0.125;  // the rover's wheel

// A square heightfield of n x n vertices over [-half, half]^2 with heights height(x, y), and a
// free cylinder of the rover wheel's size (axis along the body's y), the collider switched by
// the model's numeric field (`flag` = -1: no field).
struct World {
  ModelPtr m;
  DataPtr d;
  int ground = -1, wheel = -1;
  double zmin = 0;  // the field's lowest height, where its geom stands
};
World MakeWorld(int n, double half, const std::function<double(double, double)>& height,
                int flag = 1, double wheel_half = kHalf) {
  std::vector<float> z(static_cast<size_t>(n) * n);
  double lo = 1e300, hi = -1e300;
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double h = height(-half + 2 * half * c / (n - 1), -half + 2 * half * r / (n - 1));
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  }
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double h = height(-half + 2 * half * c / (n - 1), -half + 2 * half * r / (n - 1));
      z[static_cast<size_t>(r) * n + c] = static_cast<float>(h - lo);
    }
  }
  std::string bytes(8 + z.size() * sizeof(float), '\0');
  const int32_t header[2] = {n, n};
  std::memcpy(bytes.data(), header, 8);
  std::memcpy(bytes.data() + 8, z.data(), z.size() * sizeof(float));
  std::ostringstream x;
  x.precision(17);
  x << "<mujoco><compiler angle='radian'/><size nconmax='200' njmax='1000'/>"
    << "<asset><hfield name='h' file='h.bin' size='" << half << " " << half << " "
    << (hi > lo ? hi - lo : 1.0) << " 0.5'/></asset><worldbody>"
    << "<geom name='ground' type='hfield' hfield='h' pos='0 0 " << lo << "'/>"
    << "<body name='w' pos='0 0 2'><freejoint/><geom name='wheel' type='cylinder' size='" << kR
    << " " << wheel_half << "' zaxis='0 1 0' mass='20'/></body></worldbody>";
  if (flag >= 0)
    x << "<custom><numeric name='rover_wheel_contact' data='" << flag << "'/></custom>";
  x << "</mujoco>";
  World w;
  w.m = LoadModelFromString(x.str(), std::vector<VirtualFile>{{"h.bin", bytes}});
  w.d = MakeData(w.m.get());
  w.ground = mj_name2id(w.m.get(), mjOBJ_GEOM, "ground");
  w.wheel = mj_name2id(w.m.get(), mjOBJ_GEOM, "wheel");
  w.zmin = lo;
  return w;
}

// Puts the wheel's centre at (x, y, z), its axis rotated from the world's y by `yaw` about z,
// then `roll` about the wheel's heading (x after the yaw); runs the kinematics.
void Pose(World& w, double x, double y, double z, double yaw = 0, double roll = 0) {
  mjtNum* q = w.d->qpos;
  q[0] = x, q[1] = y, q[2] = z;
  const mjtNum qz[4] = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
  const mjtNum qx[4] = {std::cos(roll / 2), std::sin(roll / 2), 0, 0};
  mju_mulQuat(q + 3, qz, qx);
  mj_kinematics(w.m.get(), w.d.get());
}

std::vector<mjContact> Ours(World& w, double margin = 0) {
  std::vector<mjContact> con(mjMAXCONPAIR);
  const int n =
      WheelHeightfieldContacts(w.m.get(), w.d.get(), con.data(), w.ground, w.wheel, margin);
  EXPECT_GE(n, 0);
  con.resize(std::max(n, 0));
  return con;
}

std::vector<mjContact> Mujocos(World& w) {
  std::vector<mjContact> con(mjMAXCONPAIR);
  const int n = MujocoHeightfieldCylinder()(w.m.get(), w.d.get(), con.data(), w.ground, w.wheel, 0);
  con.resize(n);
  return con;
}

double Angle(const mjtNum* a, const double b[3]) {
  const double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) /
                   std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) /
                   std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

const mjContact& Deepest(const std::vector<mjContact>& con) {
  return *std::min_element(con.begin(), con.end(),
                           [](const mjContact& a, const mjContact& b) { return a.dist < b.dist; });
}

TEST(WheelContactTest, InstalledBeforeMainAndKeepsMujocosFunction) {
  EXPECT_TRUE(WheelContactInstalled());
  ASSERT_NE(MujocoHeightfieldCylinder(), nullptr);
  EXPECT_NE(MujocoHeightfieldCylinder(), mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_CYLINDER]);
}

// Flat ground at z = 0.2, the wheel's axis along y, 1 cm into it: one contact per disc (the
// two rims and the middle), each 1 cm deep, normal +z, midway between the wheel's lowest line
// and the ground.
TEST(WheelContactTest, FlatGroundOneContactPerDiscAtTheExactDepth) {
  World w = MakeWorld(41, 2.0, [](double, double) { return 0.2; });
  const double depth = 0.01;
  Pose(w, 0.123, -0.271, 0.2 + kR - depth);
  const std::vector<mjContact> con = Ours(w);
  ASSERT_EQ(con.size(), 3u);
  std::vector<double> ys;
  for (const mjContact& c : con) {
    EXPECT_NEAR(c.dist, -depth, 1e-9);
    EXPECT_NEAR(c.frame[0], 0, 1e-12);
    EXPECT_NEAR(c.frame[1], 0, 1e-12);
    EXPECT_NEAR(c.frame[2], 1, 1e-12);
    for (int k = 3; k < 9; ++k) EXPECT_EQ(c.frame[k], 0);
    EXPECT_NEAR(c.pos[0], 0.123, 1e-9);
    EXPECT_NEAR(c.pos[2], 0.2 - depth / 2, 1e-9);
    ys.push_back(c.pos[1]);
  }
  std::sort(ys.begin(), ys.end());
  EXPECT_NEAR(ys[0], -0.271 - kHalf, 1e-9);
  EXPECT_NEAR(ys[1], -0.271, 1e-9);
  EXPECT_NEAR(ys[2], -0.271 + kHalf, 1e-9);
  // Above the ground by 1 mm: nothing, unless the margin reaches it (dist is then +1 mm).
  Pose(w, 0.123, -0.271, 0.2 + kR + 0.001);
  EXPECT_TRUE(Ours(w).empty());
  const std::vector<mjContact> near = Ours(w, 0.002);
  ASSERT_EQ(near.size(), 3u);
  for (const mjContact& c : near) EXPECT_NEAR(c.dist, 0.001, 1e-9);
}

// The same on a grid line and a vertex exactly (the rim's plane through a row of vertices, the
// wheel's bottom over a column): still one contact per disc.
TEST(WheelContactTest, DiscPlanesThroughVerticesLoseNoContact) {
  World w = MakeWorld(41, 2.0, [](double, double) { return 0.0; });
  Pose(w, 0.5, 0.4 - kHalf, kR - 0.004);  // rims at y = 0.275 and 0.4 (a row: 0.1 m spacing)
  const std::vector<mjContact> con = Ours(w);
  ASSERT_EQ(con.size(), 3u);
  for (const mjContact& c : con) EXPECT_NEAR(c.dist, -0.004, 1e-9);
}

// A plane tilted 15 deg along the wheel's heading (pitch) and turned 30 deg in yaw, and one
// tilted 10 deg across the wheel (roll): the deepest contact is the plane's distance, normal
// the plane's; across the wheel, only the low rim touches.
TEST(WheelContactTest, TiltedPlaneExactDepthNormalAndPosition) {
  const double slope = 15 * kDeg, yaw = 30 * kDeg;
  // The plane z = 0.3 + tan(slope) (x cos yaw + y sin yaw): normal n.
  const double n[3] = {-std::sin(slope) * std::cos(yaw), -std::sin(slope) * std::sin(yaw),
                       std::cos(slope)};
  World w = MakeWorld(81, 2.0, [&](double x, double y) {
    return 0.3 + std::tan(slope) * (x * std::cos(yaw) + y * std::sin(yaw));
  });
  // The wheel heading along the slope (its axis along the plane's level direction).
  const double depth = 0.008,
               p0[3] = {0.2, 0.1,
                        0.3 + std::tan(slope) * (0.2 * std::cos(yaw) + 0.1 * std::sin(yaw))};
  const double d = kR - depth;
  Pose(w, p0[0] + d * n[0], p0[1] + d * n[1], p0[2] + d * n[2], yaw);
  const std::vector<mjContact> con = Ours(w);
  ASSERT_EQ(con.size(), 3u);
  for (const mjContact& c : con) {
    EXPECT_NEAR(c.dist, -depth, 1e-6);
    // The normal from the float32 heights of the field (relative error 6e-8 over 5 cm cells).
    EXPECT_LT(Angle(c.frame, n), 1e-5);
    // pos: from the wheel centre, (R - depth / 2) against the normal, up to the disc offset
    // along the axis.
    const double axis[3] = {-std::sin(yaw), std::cos(yaw), 0};
    double rel[3];
    for (int k = 0; k < 3; ++k) rel[k] = c.pos[k] - (w.d->geom_xpos[3 * w.wheel + k]);
    const double along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(rel[k] - along * axis[k], -(kR - depth / 2) * n[k], 1e-6);
    }
  }

  // Across: z = 0.3 + tan(10 deg) y, the wheel level (axis along y), its low rim 5 mm in.
  const double roll = 10 * kDeg;
  World s = MakeWorld(81, 2.0, [&](double, double y) { return 0.3 + std::tan(roll) * y; });
  const double m[3] = {0, -std::sin(roll), std::cos(roll)};
  // A level cylinder's deepest point on that plane: on the uphill rim (y + kHalf), straight
  // below the axis (m's part normal to the axis is vertical). Distance of a point p to the
  // plane: (p - (0, 0, 0.3)).m.
  const double cx = 0.1, cy = -0.2, high_y = cy + kHalf;
  const double rim_depth = 0.005;
  // (cz - R - 0.3) cos(roll) - high_y sin(roll) = -rim_depth; the middle disc is then
  // kHalf sin(roll) = 2.2 cm shallower, out of the ground, and the downhill rim too.
  const double cz = 0.3 + kR + (high_y * std::sin(roll) - rim_depth) / std::cos(roll);
  Pose(s, cx, cy, cz);
  const std::vector<mjContact> side = Ours(s);
  ASSERT_EQ(side.size(), 1u);
  EXPECT_NEAR(side[0].dist, -rim_depth, 1e-6);
  EXPECT_LT(Angle(side[0].frame, m), 1e-5);
  // Midway: the rim's bottom (cx, high_y, cz - R) moved half the depth out along m.
  EXPECT_NEAR(side[0].pos[0], cx, 1e-6);
  EXPECT_NEAR(side[0].pos[1], high_y + 0.5 * rim_depth * m[1], 1e-6);
  EXPECT_NEAR(side[0].pos[2], cz - kR + 0.5 * rim_depth * m[2], 1e-6);
}

// A 0.1 m step up at x = 0 (a ramp over one 2 cm cell below it): the wheel stands on the low
// ground 1 cm deep and presses on the step's edge 5 mm deep. Each disc has the two contacts: the
// ground's (normal +z) and the edge's (normal from the edge to the axis).
TEST(WheelContactTest, StepEdgeGivesTheGroundAndTheEdgeContact) {
  World w = MakeWorld(201, 2.0, [](double x, double) { return x >= -1e-9 ? 0.1 : 0.0; });
  const double d1 = 0.01, d2 = 0.005, cz = kR - d1;
  const double cx = -std::sqrt((kR - d2) * (kR - d2) - (cz - 0.1) * (cz - 0.1));
  Pose(w, cx, 0.0, cz);
  const std::vector<mjContact> con = Ours(w);
  ASSERT_EQ(con.size(), 6u);
  const double up[3] = {0, 0, 1};
  const double edge[3] = {cx, 0, cz - 0.1};  // from the edge (0, y, 0.1) to the axis
  int ground = 0, step = 0;
  for (const mjContact& c : con) {
    if (Angle(c.frame, up) < 1e-9) {
      ++ground;
      EXPECT_NEAR(c.dist, -d1, 1e-7);
      EXPECT_NEAR(c.pos[0], cx, 1e-7);
      EXPECT_NEAR(c.pos[2], -d1 / 2, 1e-7);
    } else {
      ++step;
      EXPECT_NEAR(c.dist, -d2, 1e-7);
      EXPECT_LT(Angle(c.frame, edge), 1e-7);
      // Midway between the edge and the wheel's point R from the axis towards it.
      const double len = std::sqrt(cx * cx + (cz - 0.1) * (cz - 0.1));
      EXPECT_NEAR(c.pos[0], -0.5 * d2 * cx / len, 1e-7);
      EXPECT_NEAR(c.pos[2], 0.1 - 0.5 * d2 * (cz - 0.1) / len, 1e-7);
    }
  }
  EXPECT_EQ(ground, 3);
  EXPECT_EQ(step, 3);
}

// MuJoCo's own collider (libccd's MPR per prism, then mjc_fixNormal) against this one on a flat
// field and on fields tilted along and across the wheel: ours are exact (1e-6 m, 1e-5 rad);
// MuJoCo's deepest depth agrees to 2e-4 m, its normals as stated below.
TEST(WheelContactTest, AgreesWithMujocoOnFlatAndTiltedFields) {
  struct Case {
    double pitch, roll, depth;
  };
  for (const Case& k : {Case{0, 0, 0.01}, Case{12 * kDeg, 0, 0.01}, Case{0, 8 * kDeg, 0.01},
                        Case{10 * kDeg, 5 * kDeg, 0.006}}) {
    SCOPED_TRACE(::testing::Message() << "pitch " << k.pitch / kDeg << " roll " << k.roll / kDeg);
    const double tp = std::tan(k.pitch), tr = std::tan(k.roll);
    World w = MakeWorld(41, 2.0, [&](double x, double y) { return 0.5 + tp * x + tr * y; });
    double n[3] = {-tp, -tr, 1};
    const double len = std::sqrt(tp * tp + tr * tr + 1);
    for (double& v : n) v /= len;
    // A level wheel (axis along y) whose deepest point is `depth` into the plane.
    const double cx = 0.13, cy = 0.07;
    const double a_dot_n = n[1];  // the axis is y
    const double perp = std::sqrt(1 - a_dot_n * a_dot_n);
    const double ground = 0.5 + tp * cx + tr * cy;
    // Distance from the centre to the plane = (cz - ground) n_z; deepest = that - R perp - h|a.n|.
    const double cz = ground + (kR * perp + kHalf * std::abs(a_dot_n) - k.depth) / n[2];
    Pose(w, cx, cy, cz);
    const std::vector<mjContact> ours = Ours(w), theirs = Mujocos(w);
    ASSERT_FALSE(ours.empty());
    ASSERT_FALSE(theirs.empty());
    const mjContact &a = Deepest(ours), &b = Deepest(theirs);
    EXPECT_NEAR(a.dist, -k.depth, 1e-6);
    EXPECT_LT(Angle(a.frame, n), 1e-5);
    // MuJoCo's deepest contact: libccd's MPR on the prisms overestimates by up to 1.3e-4 m here.
    EXPECT_NEAR(b.dist, a.dist, 2e-4);
    // Its normals fan out (mjc_fixNormal makes each one radial through its point): the closest
    // one within 1e-3 rad of ours, the depth-weighted mean within 0.02 rad (it is 0.008-0.015).
    double closest = kPi, mean[3] = {0, 0, 0};
    for (const mjContact& c : theirs) {
      const double cn[3] = {c.frame[0], c.frame[1], c.frame[2]};
      closest = std::min(closest, Angle(a.frame, cn));
      for (int i = 0; i < 3; ++i) mean[i] -= c.dist * c.frame[i];
    }
    EXPECT_LT(closest, 1e-3);
    EXPECT_LT(Angle(a.frame, mean), 0.02);
    EXPECT_LT(ours.size(), theirs.size());
  }
}

// Through MuJoCo's pipeline: the model's field picks the collider; MuJoCo completes the frame
// and orders the geoms (the heightfield first).
TEST(WheelContactTest, ModelFieldSwitchesTheColliderInMujocosPipeline) {
  for (int flag : {1, 0}) {
    World w = MakeWorld(
        41, 2.0, [](double, double) { return 0.0; }, flag);
    EXPECT_EQ(UsesWheelContact(w.m.get()), flag == 1);
    Pose(w, 0.0, 0.0, kR - 0.01);
    mj_forward(w.m.get(), w.d.get());
    const std::vector<mjContact> direct = flag ? Ours(w) : Mujocos(w);
    ASSERT_EQ(w.d->ncon, static_cast<int>(direct.size()));
    for (int i = 0; i < w.d->ncon; ++i) {
      const mjContact& c = w.d->contact[i];
      EXPECT_EQ(c.geom1, w.ground);
      EXPECT_EQ(c.geom2, w.wheel);
      EXPECT_EQ(c.dist, direct[i].dist);
      // An orthonormal frame, its first row the normal.
      for (int r = 0; r < 3; ++r) {
        for (int s = 0; s < 3; ++s) {
          double dot = 0;
          for (int k = 0; k < 3; ++k) dot += c.frame[3 * r + k] * c.frame[3 * s + k];
          EXPECT_NEAR(dot, r == s ? 1.0 : 0.0, 1e-9);
        }
      }
    }
  }
  World w = MakeWorld(
      41, 2.0, [](double, double) { return 0.0; }, 0);
  SetWheelContact(w.m.get(), true);
  EXPECT_TRUE(UsesWheelContact(w.m.get()));
  World none = MakeWorld(
      41, 2.0, [](double, double) { return 0.0; }, -1);
  EXPECT_EQ(UsesWheelContact(none.m.get()), WheelContactBuildDefault());
  EXPECT_THROW(SetWheelContact(none.m.get(), true), std::invalid_argument);
}

// A long cylinder (half length above the radius) and a wheel lying on its side are MuJoCo's.
TEST(WheelContactTest, LeavesLongCylindersAndFlatLyingWheelsToMujoco) {
  World w = MakeWorld(
      41, 2.0, [](double, double) { return 0.0; }, 1, 0.6);
  Pose(w, 0, 0, kR - 0.01);
  mjContact con[mjMAXCONPAIR];
  EXPECT_EQ(WheelHeightfieldContacts(w.m.get(), w.d.get(), con, w.ground, w.wheel, 0), -1);
  World flat = MakeWorld(41, 2.0, [](double, double) { return 0.0; });
  Pose(flat, 0, 0, kHalf - 0.01, 0, 90 * kDeg);
  EXPECT_EQ(WheelHeightfieldContacts(flat.m.get(), flat.d.get(), con, flat.ground, flat.wheel, 0),
            -1);
  mj_forward(flat.m.get(), flat.d.get());
  EXPECT_GT(flat.d->ncon, 0);  // MuJoCo's contacts
}

// The same state gives the same contacts, bit for bit.
TEST(WheelContactTest, Deterministic) {
  World w = MakeWorld(81, 2.0, [](double x, double y) {
    return 0.1 * std::sin(3 * x) * std::cos(2 * y) + 0.05 * std::sin(7 * x + 1);
  });
  Pose(w, 0.3, -0.2, 0.36, 0.4, 0.1);
  const std::vector<mjContact> a = Ours(w), b = Ours(w);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].dist, b[i].dist);
    EXPECT_EQ(std::memcmp(a[i].pos, b[i].pos, sizeof(a[i].pos)), 0);
    EXPECT_EQ(std::memcmp(a[i].frame, b[i].frame, sizeof(a[i].frame)), 0);
  }
}

// A lone wheel dropped on a flat field comes to rest on it as with MuJoCo's collider: its centre
// within 2 mm of R above the ground and of MuJoCo's resting height (0.349858 and 0.349938 m).
TEST(WheelContactTest, WheelSettlesAtTheHeightMujocoGives) {
  double rest[2];
  for (int flag : {1, 0}) {
    World w = MakeWorld(
        41, 2.0, [](double, double) { return 0.1; }, flag);
    Pose(w, 0.03, 0.02, 0.1 + kR + 0.005);
    for (int k = 0; k < 1000; ++k) mj_step(w.m.get(), w.d.get());
    rest[flag] = w.d->qpos[2] - 0.1;
    // At rest (MuJoCo's many contacts still rock it at a few mm/s after 2 s).
    const double still = flag ? 1e-3 : 1e-2;
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(w.d->qvel[i], 0, still) << "flag " << flag;
  }
  EXPECT_NEAR(rest[1], kR, 2e-3);
  EXPECT_NEAR(rest[1], rest[0], 2e-3);
}

}  // namespace
}  // namespace rover::sim
