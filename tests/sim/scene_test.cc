#include "rover/sim/scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <random>
#include <string>
#include <vector>

#include "rover/sim/mujoco_model.h"
#include "rover/sim/ray_caster.h"
#include "rover/sim/rover.h"
#include "rover/sim/terrain.h"

namespace rover::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A small non-symmetric terrain: a hill off-centre to the north-east (so a flipped row or
// column order shows), bumps, a step, a box rock and an ellipsoid rock.
TerrainSpec SmallSpec() {
  TerrainSpec s;
  s.size_x = 12;
  s.size_y = 8;
  s.resolution = 0.1;
  s.hills = true;
  s.hills_amplitude = 0.3;
  s.hills_wavelength = 9;
  Feature hill;
  hill.type = FeatureType::kHill;
  hill.name = "hill";
  hill.center_x = 3.5;
  hill.center_y = 2.0;
  hill.radius = 2;
  hill.height = 1.2;
  Feature step;
  step.type = FeatureType::kStep;
  step.name = "step";
  step.center_x = -3;
  step.center_y = -2;
  step.size_x = 2;
  step.size_y = 1.5;
  step.height = 0.3;
  step.yaw_deg = 20;
  Feature box;
  box.type = FeatureType::kRock;
  box.name = "box";
  box.center_x = 3.0;
  box.center_y = 2.3;  // on the hill's flank: a slope under it
  box.size_x = 0.6;
  box.size_y = 0.4;
  box.height = 0.45;
  box.yaw_deg = 30;
  Feature dome = box;
  dome.name = "dome";
  dome.center_x = -1.0;
  dome.center_y = 2.5;
  dome.height = 0.3;
  dome.yaw_deg = -50;
  dome.shape = RockShape::kEllipsoid;
  s.features = {hill, step, box, dome};
  return s;
}

SceneParams SmallParams() {
  SceneParams p;
  p.start_x = -4;
  p.start_y = 0.5;
  p.start_yaw = 0.4;
  return p;
}

// Height of the compiled world's first hit straight down at (x, y) from above, only geom
// group `group` (MuJoCo 2.2.2 ignores geomgroup for heightfields: excluding everything but
// group 0 then still sees the ground, and rocks in group 1 only with group 1 on).
double RayDown(const mjModel* m, const mjData* d, double x, double y, int group, int* geom) {
  const mjtNum start[3] = {x, y, 100.0};
  const mjtNum dir[3] = {0, 0, -1};
  mjtByte groups[mjNGROUP] = {0};
  groups[group] = 1;
  int id = -1;
  const mjtNum dist = mj_ray(m, d, start, dir, groups, 1, -1, &id);
  if (geom) *geom = id;
  return id < 0 ? -1e9 : 100.0 - dist;
}

// The ground between vertices as MuJoCo's two triangles per cell, from the terrain's heights
// at the cell's corners: (r,c)-(r+1,c+1)-(r,c+1) and (r,c)-(r+1,c+1)-(r+1,c).
double TriangleHeight(const Terrain& t, double res, double x, double y) {
  const double hx = 0.5 * t.spec().size_x, hy = 0.5 * t.spec().size_y;
  const double fc = (x + hx) / res, fr = (y + hy) / res;
  const double c = std::floor(fc), r = std::floor(fr);
  const double u = fc - c, v = fr - r;  // u along x (columns), v along y (rows)
  auto h = [&](double rr, double cc) { return t.GroundHeight(-hx + cc * res, -hy + rr * res); };
  const double h00 = h(r, c), h11 = h(r + 1, c + 1), h01 = h(r, c + 1), h10 = h(r + 1, c);
  if (u >= v) return h00 + u * (h01 - h00) + v * (h11 - h01);  // triangle with (r, c+1)
  return h00 + v * (h10 - h00) + u * (h11 - h10);               // triangle with (r+1, c)
}

class SceneTest : public ::testing::Test {
 protected:
  SceneTest() : terrain_(SmallSpec()), scene_(LoadScene(terrain_, SmallParams())) {
    data_ = MakeData(scene_.model.get());
    mj_forward(scene_.model.get(), data_.get());
  }
  void TearDown() override { EXPECT_EQ(TakeWarnings(data_.get()), ""); }

  Terrain terrain_;
  Scene scene_;
  DataPtr data_;
};

TEST_F(SceneTest, HeightfieldFileIsMujocosCustomFormat) {
  // The loaded scene gave its heightfield bytes to MuJoCo; BuildScene's are the file.
  EXPECT_TRUE(scene_.files.hfield_bytes.empty());
  const SceneFiles f = BuildScene(terrain_, SmallParams());
  EXPECT_EQ(f.ncol, 121);
  EXPECT_EQ(f.nrow, 81);
  EXPECT_EQ(scene_.files.ncol, 121);
  EXPECT_EQ(scene_.files.nrow, 81);
  ASSERT_EQ(f.hfield_bytes.size(), 8u + 4u * 121 * 81);
  int32_t header[2];
  std::memcpy(header, f.hfield_bytes.data(), sizeof(header));
  EXPECT_EQ(header[0], 81);
  EXPECT_EQ(header[1], 121);
  const mjModel* m = scene_.model.get();
  ASSERT_EQ(m->nhfield, 1);
  EXPECT_EQ(m->hfield_nrow[0], 81);
  EXPECT_EQ(m->hfield_ncol[0], 121);
  EXPECT_DOUBLE_EQ(m->hfield_size[0], 6.0);
  EXPECT_DOUBLE_EQ(m->hfield_size[1], 4.0);
  // MuJoCo rescaled the data to [0, 1].
  float lo = 1e9f, hi = -1e9f;
  for (int k = 0; k < 81 * 121; ++k) {
    lo = std::min(lo, m->hfield_data[k]);
    hi = std::max(hi, m->hfield_data[k]);
  }
  EXPECT_EQ(lo, 0.0f);
  EXPECT_EQ(hi, 1.0f);
}

// Row 0 of a custom file is the -y edge, column 0 the -x edge: the off-centre hill's summit
// (3.5, 2.0) is at row (2 + 4) / 0.1 = 60, column (3.5 + 6) / 0.1 = 95 of the compiled data.
TEST_F(SceneTest, RowZeroIsMinusY) {
  const mjModel* m = scene_.model.get();
  const int ncol = m->hfield_ncol[0];
  const double at_summit = m->hfield_data[60 * ncol + 95];
  const double mirrored_y = m->hfield_data[(80 - 60) * ncol + 95];
  const double mirrored_x = m->hfield_data[60 * ncol + (120 - 95)];
  EXPECT_GT(at_summit, mirrored_y + 0.3);
  EXPECT_GT(at_summit, mirrored_x + 0.3);
  const double z = scene_.files.z_min + m->hfield_size[2] * at_summit;
  EXPECT_NEAR(z, terrain_.GroundHeight(3.5, 2.0), 1e-5);
}

TEST_F(SceneTest, GroundHeightAtEveryVertexIsTheTerrains) {
  const mjModel* m = scene_.model.get();
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  ASSERT_GE(ground, 0);
  EXPECT_EQ(m->geom_group[ground], 0);
  const double res = scene_.files.hfield_resolution;
  double worst = 0;
  // Every vertex of the compiled data (away from rocks is not needed: group 0 only).
  for (int r = 0; r < m->hfield_nrow[0]; ++r) {
    for (int c = 0; c < m->hfield_ncol[0]; ++c) {
      const double x = -6 + c * res, y = -4 + r * res;
      const double z = m->geom_pos[3 * ground + 2] +
                       m->hfield_size[2] * m->hfield_data[r * m->hfield_ncol[0] + c];
      worst = std::max(worst, std::abs(z - terrain_.GroundHeight(x, y)));
    }
  }
  EXPECT_LT(worst, 1e-5);
}

// mj_ray straight down: at random vertices the terrain's height, at random points MuJoCo's
// triangles through the terrain's vertex heights.
TEST_F(SceneTest, RayDownHitsTheTerrainHeight) {
  const mjModel* m = scene_.model.get();
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> col(1, 119), row(1, 79);
  const double res = scene_.files.hfield_resolution;
  for (int k = 0; k < 300; ++k) {
    // Vertices nudged by 1e-9 m into a cell: exactly on an edge the ray may miss both triangles.
    const double x = -6 + col(rng) * res + 1e-9, y = -4 + row(rng) * res + 2e-9;
    int geom = -1;
    const double z = RayDown(m, data_.get(), x, y, 0, &geom);
    if (geom != ground) continue;  // a rock (MuJoCo ignores the group only for the ground)
    EXPECT_NEAR(z, terrain_.GroundHeight(x, y), 1e-5) << "vertex x " << x << " y " << y;
  }
  std::uniform_real_distribution<double> ux(-5.9, 5.9), uy(-3.9, 3.9);
  double worst_vs_continuous = 0;
  for (int k = 0; k < 1000; ++k) {
    const double x = ux(rng), y = uy(rng);
    int geom = -1;
    const double z = RayDown(m, data_.get(), x, y, 0, &geom);
    if (geom != ground) continue;
    EXPECT_NEAR(z, TriangleHeight(terrain_, res, x, y), 1e-5) << "x " << x << " y " << y;
    worst_vs_continuous = std::max(worst_vs_continuous, std::abs(z - terrain_.GroundHeight(x, y)));
  }
  // Between vertices the triangles differ from the continuous terrain by its curvature only,
  // except at the step's ledges.
  RecordProperty("worst_vs_continuous_m", std::to_string(worst_vs_continuous));
}

TEST_F(SceneTest, FlatTerrainIsAtZero) {
  TerrainSpec s;
  s.size_x = 6;
  s.size_y = 4;
  s.resolution = 0.5;
  const Terrain flat(s);
  const Scene scene = LoadScene(flat, {});
  DataPtr d = MakeData(scene.model.get());
  mj_forward(scene.model.get(), d.get());
  for (double x : {-2.9, 0.1, 2.7}) {
    for (double y : {-1.9, 0.3, 1.8}) {
      EXPECT_NEAR(RayDown(scene.model.get(), d.get(), x, y, 0, nullptr), 0.0, 1e-9);
    }
  }
}

TEST_F(SceneTest, EveryRockIsAGeomWithItsSizeAndPose) {
  const mjModel* m = scene_.model.get();
  ASSERT_EQ(terrain_.rocks().size(), 2u);
  EXPECT_EQ(scene_.files.num_rocks, 2);
  for (const Rock& rock : terrain_.rocks()) {
    SCOPED_TRACE(rock.name);
    const int g = mj_name2id(m, mjOBJ_GEOM, ("rock:" + rock.name).c_str());
    ASSERT_GE(g, 0);
    EXPECT_EQ(m->geom_group[g], 1);
    EXPECT_EQ(m->geom_bodyid[g], 0);
    EXPECT_TRUE(scene_.rover->IsRock(g));
    EXPECT_NEAR(m->geom_size[3 * g + 0], 0.5 * rock.length, 1e-12);
    EXPECT_NEAR(m->geom_size[3 * g + 1], 0.5 * rock.width, 1e-12);
    EXPECT_NEAR(m->geom_pos[3 * g + 0], rock.x, 1e-12);
    EXPECT_NEAR(m->geom_pos[3 * g + 1], rock.y, 1e-12);
    // Yaw about z only: the geom's x axis is (cos yaw, sin yaw, 0).
    const mjtNum* R = data_->geom_xmat + 9 * g;
    EXPECT_NEAR(R[0], std::cos(rock.yaw), 1e-9);
    EXPECT_NEAR(R[3], std::sin(rock.yaw), 1e-9);
    EXPECT_NEAR(R[8], 1.0, 1e-12);
    // Its top (group 1: rocks only) is at ground + height at its centre...
    int hit = -1;
    const double top = RayDown(m, data_.get(), rock.x, rock.y, 1, &hit);
    EXPECT_EQ(hit, g);
    EXPECT_NEAR(top, rock.base_z + rock.height, 1e-9);
    EXPECT_NEAR(rock.base_z, terrain_.GroundHeight(rock.x, rock.y), 1e-12);
    // ... and everywhere on it the surface is Terrain::SurfaceHeight.
    for (double fu : {-0.8, -0.3, 0.0, 0.4, 0.7}) {
      for (double fv : {-0.7, 0.0, 0.5}) {
        if (rock.shape == RockShape::kEllipsoid && fu * fu + fv * fv > 0.9) continue;
        const double u = fu * 0.5 * rock.length, v = fv * 0.5 * rock.width;
        const double x = rock.x + std::cos(rock.yaw) * u - std::sin(rock.yaw) * v;
        const double y = rock.y + std::sin(rock.yaw) * u + std::cos(rock.yaw) * v;
        const double z = RayDown(m, data_.get(), x, y, 1, &hit);
        ASSERT_EQ(hit, g);
        EXPECT_NEAR(z, terrain_.SurfaceHeight(x, y), 1e-9) << "u " << u << " v " << v;
      }
    }
    if (rock.shape == RockShape::kEllipsoid) {
      EXPECT_EQ(m->geom_type[g], mjGEOM_ELLIPSOID);
      EXPECT_NEAR(m->geom_size[3 * g + 2], rock.height, 1e-12);
    } else {
      EXPECT_EQ(m->geom_type[g], mjGEOM_BOX);
      // Buried: its bottom is below the ground everywhere under its footprint.
      const double bottom = m->geom_pos[3 * g + 2] - m->geom_size[3 * g + 2];
      EXPECT_LT(bottom, rock.base_z - 0.05);
    }
  }
}

TEST_F(SceneTest, RoverSettlesOnTheGroundAtTheStartPose) {
  const mjModel* m = scene_.model.get();
  Rover& rover = *scene_.rover;
  // Only rover geoms in groups 2 and 3, world geoms in 0 and 1.
  for (int g = 0; g < m->ngeom; ++g) {
    if (rover.IsRoverGeom(g)) {
      EXPECT_THAT(m->geom_group[g], ::testing::AnyOf(2, 3));
    } else {
      EXPECT_THAT(m->geom_group[g], ::testing::AnyOf(0, 1));
    }
  }
  EXPECT_EQ(m->opt.timestep, 0.002);
  EXPECT_GE(m->nconmax, 300);
  const ChassisPose start = rover.Pose(data_.get());
  EXPECT_DOUBLE_EQ(start.x, -4);
  EXPECT_DOUBLE_EQ(start.y, 0.5);
  EXPECT_NEAR(start.yaw, 0.4, 1e-12);
  EXPECT_NEAR(start.z, scene_.files.start_z, 1e-12);
  for (int k = 0; k < 1500; ++k) {  // 3 s
    const StepEvents e = rover.Step(data_.get());
    ASSERT_FALSE(e.diverged);
    ASSERT_EQ(e.collisions, 0);
  }
  EXPECT_EQ(rover.outcome().health, SimHealth::kOk) << rover.outcome().warnings;
  const ChassisPose p = rover.Pose(data_.get());
  EXPECT_NEAR(p.x, -4, 0.05);
  EXPECT_NEAR(p.y, 0.5, 0.05);
  EXPECT_NEAR(p.yaw, 0.4, 0.02);
  // Resting: still, and every wheel touches the ground.
  double speed = 0;
  for (int k = 0; k < 6; ++k) speed = std::max(speed, std::abs(data_->qvel[k]));
  EXPECT_LT(speed, 0.02);
  std::array<bool, kNumWheels> touching{};
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    for (int w = 0; w < kNumWheels; ++w) {
      const std::string name = std::string("wheel_") + kWheelSuffixes[w];
      const int wheel = mj_name2id(m, mjOBJ_GEOM, name.c_str());
      if ((con.geom1 == wheel && con.geom2 == ground) ||
          (con.geom2 == wheel && con.geom1 == ground)) {
        touching[w] = true;
      }
    }
  }
  for (int w = 0; w < kNumWheels; ++w) EXPECT_TRUE(touching[w]) << kWheelSuffixes[w];
  // The chassis origin a wheel radius (less the spring's sag) above the ground under it.
  const double ground_z = terrain_.GroundHeight(p.x, p.y);
  EXPECT_NEAR(p.z - ground_z, rover.wheel_radius(), 0.12);
}

TEST(SceneBuildTest, SameInputGivesIdenticalFiles) {
  const Terrain a(SmallSpec()), b(SmallSpec());
  const SceneFiles fa = BuildScene(a, SmallParams()), fb = BuildScene(b, SmallParams());
  EXPECT_EQ(fa.xml, fb.xml);
  EXPECT_EQ(fa.hfield_bytes, fb.hfield_bytes);
  TerrainSpec other = SmallSpec();
  other.seed = 8;  // the hills' phases change
  EXPECT_NE(BuildScene(Terrain(other), SmallParams()).hfield_bytes, fa.hfield_bytes);
}

TEST(SceneBuildTest, BuiltInRoverModelIsModelsRoverXml) {
  std::ifstream in(std::string(ROVER_SOURCE_DIR) + "/models/rover.xml", std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_EQ(BuiltInRoverModel(), text.str());
  // The same scene from the file as from the built-in text.
  SceneParams from_file = SmallParams();
  from_file.rover_model = std::string(ROVER_SOURCE_DIR) + "/models/rover.xml";
  const Terrain t(SmallSpec());
  EXPECT_EQ(BuildScene(t, from_file).xml, BuildScene(t, SmallParams()).xml);
  from_file.rover_model = "/nonexistent/rover.xml";
  EXPECT_THROW(BuildScene(t, from_file), std::runtime_error);
}

TEST(SceneBuildTest, CoarserPhysicsHeightfield) {
  const Terrain t(SmallSpec());
  SceneParams p = SmallParams();
  p.hfield_resolution = 0.4;
  const Scene s = LoadScene(t, p);
  EXPECT_EQ(s.model->hfield_ncol[0], 31);
  EXPECT_EQ(s.model->hfield_nrow[0], 21);
  DataPtr d = MakeData(s.model.get());
  mj_forward(s.model.get(), d.get());
  const int ground = mj_name2id(s.model.get(), mjOBJ_GEOM, "ground");
  for (int r = 1; r < 20; r += 3) {
    for (int c = 1; c < 30; c += 4) {
      const double x = -6 + 0.4 * c + 1e-9, y = -4 + 0.4 * r + 1e-9;
      int geom = -1;
      const double z = RayDown(s.model.get(), d.get(), x, y, 0, &geom);
      if (geom != ground) continue;
      EXPECT_NEAR(z, t.GroundHeight(x, y), 1e-5);
    }
  }
  p.hfield_resolution = 0.35;  // 12 / 0.35 is not whole
  EXPECT_THROW(BuildScene(t, p), std::invalid_argument);
  p.hfield_resolution = -1;
  EXPECT_THROW(BuildScene(t, p), std::invalid_argument);
}

TEST(SceneBuildTest, SeparateContactHeightfieldIsTheSameTerrainCoarser) {
  const Terrain t(SmallSpec());
  SceneParams p = SmallParams();
  const SceneFiles one = BuildScene(t, p);
  p.physics_resolution = 0.35;  // 12 / 0.35 = 34.3 and 8 / 0.35 = 22.9 cells: 34 x 23
  const Scene s = LoadScene(t, p);
  const SceneFiles& f = s.files;
  EXPECT_EQ(f.physics_ncol, 35);
  EXPECT_EQ(f.physics_nrow, 24);
  EXPECT_DOUBLE_EQ(f.physics_resolution_x, 12.0 / 34);
  EXPECT_DOUBLE_EQ(f.physics_resolution_y, 8.0 / 23);
  EXPECT_EQ(f.physics_hfield_name, "terrain_physics.bin");
  // The LiDAR's field is the one-field scene's, byte for byte.
  EXPECT_EQ(BuildScene(t, p).hfield_bytes, one.hfield_bytes);
  EXPECT_EQ(f.ncol, 121);
  const mjModel* m = s.model.get();
  ASSERT_EQ(m->nhfield, 2);
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  const int physics = mj_name2id(m, mjOBJ_GEOM, "ground_physics");
  ASSERT_GE(ground, 0);
  ASSERT_GE(physics, 0);
  EXPECT_EQ(m->geom_contype[ground], 0);
  EXPECT_EQ(m->geom_conaffinity[ground], 0);
  EXPECT_EQ(m->geom_contype[physics], 1);
  EXPECT_EQ(m->geom_conaffinity[physics], 1);
  EXPECT_EQ(m->geom_group[ground], 0);
  EXPECT_EQ(m->geom_group[physics], 4);
  EXPECT_EQ(m->geom_rgba[4 * physics + 3], 0.0f);
  EXPECT_EQ(m->geom_matid[physics], -1);
  // Every vertex of the contact field is the terrain's ground there.
  const int hp = m->geom_dataid[physics];
  ASSERT_EQ(m->hfield_ncol[hp], 35);
  double worst = 0;
  for (int r = 0; r < 24; ++r) {
    for (int c = 0; c < 35; ++c) {
      const double x = -6 + c * 12.0 / 34, y = -4 + r * 8.0 / 23;
      const double z = m->geom_pos[3 * physics + 2] +
                       m->hfield_size[4 * hp + 2] * m->hfield_data[m->hfield_adr[hp] + r * 35 + c];
      worst = std::max(worst, std::abs(z - t.GroundHeight(x, y)));
    }
  }
  EXPECT_LT(worst, 1e-5);
  // mj_ray with every group on sees the exact field (or a rock), never the contact field.
  DataPtr d = MakeData(m);
  mj_forward(m, d.get());
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(-5.9, 5.9), uy(-3.9, 3.9);
  int on_ground = 0;
  for (int k = 0; k < 500; ++k) {
    const double x = ux(rng), y = uy(rng);
    const mjtNum start[3] = {x, y, 100.0};
    const mjtNum dir[3] = {0, 0, -1};
    int id = -1;
    const double dist = mj_ray(m, d.get(), start, dir, nullptr, 1, -1, &id);
    ASSERT_NE(id, physics);
    if (id != ground) continue;
    ++on_ground;
    EXPECT_NEAR(100.0 - dist, TriangleHeight(t, 0.1, x, y), 1e-5);
  }
  EXPECT_GT(on_ground, 400);
  // The LiDAR's caster sees the exact field only: the same ranges, bit for bit, as on the
  // one-field scene, for rays from a sensor 2 m up in every direction (the rover unseen).
  const ModelPtr m_one = LoadModelFromString(one.xml, HeightfieldFiles(one));
  SceneCasterParams cp;
  cp.geomgroup = {1, 1, 0, 0, 0, 1};
  const SceneCaster two_fields(m, nullptr, cp), one_field(m_one.get(), nullptr, cp);
  ASSERT_EQ(two_fields.heightfields().size(), 1u);
  EXPECT_EQ(two_fields.heightfields()[0].geom_id(), ground);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  int hits = 0;
  for (int k = 0; k < 5000; ++k) {
    const double x = ux(rng), y = uy(rng);
    const mjtNum o[3] = {x, y, t.GroundHeight(x, y) + 2.0};
    const double az = angle(rng), el = 0.5 * angle(rng);
    const mjtNum dir[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                           std::sin(el)};
    int id_two = -1, id_one = -1;
    const double r2 = two_fields.Cast(o, dir, 70, &id_two);
    ASSERT_EQ(r2, one_field.Cast(o, dir, 70, &id_one)) << k;
    ASSERT_NE(id_two, physics);
    hits += r2 >= 0;
  }
  EXPECT_GT(hits, 1000);  // about half the rays point down
  // Not coarser than the ground's 0.1 m: one field.
  for (double res : {0.1, 0.05, 0.1 + 1e-9}) {
    p.physics_resolution = res;
    const SceneFiles single = BuildScene(t, p);
    EXPECT_EQ(single.physics_nrow, 0) << res;
    EXPECT_EQ(single.xml, one.xml) << res;
  }
  p.physics_resolution = 0.4;
  p.physics_hfield_file = p.hfield_file;
  EXPECT_THROW(BuildScene(t, p), std::invalid_argument);
}

// The rover on scenes with a contact field of 0.1, 0.15 or 0.2 m under a 0.05 m LiDAR field, as
// the scenarios run (terrain.physics_resolution): it touches the contact field only and still
// does what rover_test.cc asks on hand-made fields.
class ContactFieldTest : public ::testing::TestWithParam<double> {
 protected:
  void Load(TerrainSpec spec, double x, double y) {
    terrain_ = std::make_unique<Terrain>(spec);
    SceneParams p;
    p.start_x = x;
    p.start_y = y;
    p.physics_resolution = GetParam();
    scene_ = LoadScene(*terrain_, p);
    ASSERT_GT(scene_.files.physics_nrow, 0);
    d_ = MakeData(scene_.model.get());
    ground_ = mj_name2id(scene_.model.get(), mjOBJ_GEOM, "ground");
    physics_ = mj_name2id(scene_.model.get(), mjOBJ_GEOM, "ground_physics");
  }
  // Steps for `seconds` at `speed_mps` straight ahead (0.5 s at rest first), failing on any
  // MuJoCo warning or a contact with the LiDAR's field.
  void Drive(double seconds, double speed_mps) {
    Rover& rover = *scene_.rover;
    const long steps = std::lround(seconds / scene_.model->opt.timestep);
    for (long k = 0; k < steps + 250; ++k) {
      rover.SetCommand(d_.get(), k < 250 ? 0.0 : speed_mps, 0.0);
      rover.Step(d_.get());
      ASSERT_EQ(rover.outcome().health, SimHealth::kOk) << rover.outcome().warnings;
      for (const ContactOnset& o : rover.last_onsets()) onsets_.push_back(o);
      for (int c = 0; c < d_->ncon; ++c) {
        ASSERT_NE(d_->contact[c].geom1, ground_);
        ASSERT_NE(d_->contact[c].geom2, ground_);
        wheel_on_physics_ |= d_->contact[c].geom1 == physics_ || d_->contact[c].geom2 == physics_;
      }
    }
  }

  std::unique_ptr<Terrain> terrain_;
  Scene scene_;
  DataPtr d_;
  int ground_ = -1, physics_ = -1;
  bool wheel_on_physics_ = false;
  std::vector<ContactOnset> onsets_;
};

TerrainSpec FlatSpec(double size_x, double size_y) {
  TerrainSpec s;
  s.size_x = size_x;
  s.size_y = size_y;
  s.resolution = 0.05;
  return s;
}

TEST_P(ContactFieldTest, RollsOverBumpsWithoutTipping) {
  TerrainSpec s = FlatSpec(14, 8);
  Feature bumps;
  bumps.type = FeatureType::kBumps;
  bumps.name = "uneven";
  bumps.size_x = bumps.size_y = 6;
  bumps.height = 0.15;
  bumps.wavelength = 0.6;
  s.features = {bumps};
  Load(s, -5.5, 0.1);
  Drive(12.0, 0.5);
  const RoverOutcome& o = scene_.rover->outcome();
  const ChassisPose p = scene_.rover->Pose(d_.get());
  EXPECT_TRUE(wheel_on_physics_);
  EXPECT_GT(p.x, -5.5 + 5.0);
  EXPECT_NEAR(p.y, 0.1, 0.3);
  EXPECT_GT(o.max_abs_pitch, 1 * kPi / 180);  // it did feel the bumps
  EXPECT_LT(o.max_abs_roll, 10 * kPi / 180);
  EXPECT_LT(o.max_abs_pitch, 10 * kPi / 180);
  EXPECT_EQ(o.collisions, 0);
}

TEST_P(ContactFieldTest, ClimbsATwentyDegreeHillside) {
  // A 22 deg (steepest) rough_slope without roughness along +x: 20 deg or more over 2.5 m, up
  // tan(22 deg) 8 / 1.5 = 2.15 m to a terrace.
  TerrainSpec s = FlatSpec(24, 10);
  Feature slope;
  slope.type = FeatureType::kRoughSlope;
  slope.name = "hillside";
  slope.size_x = 8;
  slope.size_y = 8;
  slope.slope_deg = 22;
  slope.roughness = 0;
  s.features = {slope};
  Load(s, -8, 0);
  Drive(16.0, 1.0);
  const ChassisPose p = scene_.rover->Pose(d_.get());
  EXPECT_GT(p.x, 6.0) << "stuck";
  EXPECT_NEAR(p.z - terrain_->GroundHeight(p.x, p.y), scene_.rover->wheel_radius(), 0.05);
  EXPECT_GT(scene_.rover->outcome().max_abs_pitch, 19 * kPi / 180);
  EXPECT_EQ(scene_.rover->outcome().collisions, 0);
}

TEST_P(ContactFieldTest, ChassisHitsA45CentimetreRock) {
  TerrainSpec s = FlatSpec(12, 6);
  Feature rock;
  rock.type = FeatureType::kRock;
  rock.name = "rock_a";
  rock.center_x = 3;
  rock.size_x = rock.size_y = 0.6;
  rock.height = 0.45;
  rock.yaw_deg = 30;
  s.features = {rock};
  Load(s, 0, 0);
  Drive(5.0, 1.0);
  const RoverOutcome& o = scene_.rover->outcome();
  EXPECT_EQ(o.collisions, 1);
  ASSERT_EQ(onsets_.size(), 1u);
  EXPECT_EQ(onsets_[0].kind, ContactKind::kCollision);
  EXPECT_STREQ(mj_id2name(scene_.model.get(), mjOBJ_GEOM, onsets_[0].world_geom), "rock:rock_a");
  EXPECT_STREQ(mj_id2name(scene_.model.get(), mjOBJ_GEOM, onsets_[0].rover_geom), "chassis");
  EXPECT_LT(scene_.rover->Pose(d_.get()).x, 2.0);
}

INSTANTIATE_TEST_SUITE_P(PhysicsResolution, ContactFieldTest, ::testing::Values(0.1, 0.15, 0.2),
                         [](const ::testing::TestParamInfo<double>& param) {
                           return std::to_string(static_cast<int>(std::lround(1000 * param.param))) +
                                  "mm";
                         });

}  // namespace
}  // namespace rover::sim
