#include "sim/scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <random>
#include <string>
#include <vector>

#include "sim/mujoco_model.h"
#include "sim/rover.h"
#include "sim/terrain.h"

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
  const SceneFiles& f = scene_.files;
  EXPECT_EQ(f.ncol, 121);
  EXPECT_EQ(f.nrow, 81);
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

}  // namespace
}  // namespace rover::sim
