#include "rover/sim/rover.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "rover/sim/mujoco_model.h"

namespace rover::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::filesystem::path ModelsDir() { return std::filesystem::path(ROVER_SOURCE_DIR) / "models"; }

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// models/rover.xml with `world` (MJCF sections: worldbody, asset, ...) added at its end.
std::string Scene(const std::string& world) {
  std::string xml = ReadFile(ModelsDir() / "rover.xml");
  const size_t end = xml.rfind("</mujoco>");
  if (end == std::string::npos) throw std::runtime_error("rover.xml has no </mujoco>");
  return xml.insert(end, world);
}

constexpr const char* kFloor =
    R"(<worldbody><geom name="floor" type="plane" size="100 100 0.1"/></worldbody>)";

// A heightfield as MuJoCo's custom binary file: nrow, ncol (int32), then row-major float32
// heights, row 0 at the field's -y edge. height(x, y) is sampled on an n x n grid spanning
// [-half, half]^2 around the field's centre; the heights must span [0, top] (MuJoCo rescales
// the data to [0, 1] and then to the hfield's z size).
struct Heightfield {
  std::string bytes;
  double top = 0;
};
Heightfield MakeHeightfield(int n, double half, const std::function<double(double, double)>& h) {
  Heightfield f;
  const int32_t header[2] = {n, n};
  f.bytes.append(reinterpret_cast<const char*>(header), sizeof(header));
  std::vector<float> z(static_cast<size_t>(n) * n);
  float lo = 1e30f, hi = -1e30f;
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double x = -half + 2 * half * c / (n - 1);
      const double y = -half + 2 * half * r / (n - 1);
      z[static_cast<size_t>(r) * n + c] = static_cast<float>(h(x, y));
      lo = std::min(lo, z[static_cast<size_t>(r) * n + c]);
      hi = std::max(hi, z[static_cast<size_t>(r) * n + c]);
    }
  }
  for (float& v : z) v -= lo;
  f.bytes.append(reinterpret_cast<const char*>(z.data()), z.size() * sizeof(float));
  f.top = hi - lo;
  return f;
}

// wheel_contact: the model's rover_wheel_contact field (rover/sim/wheel_contact.h), -1 = none.
std::string HeightfieldWorld(double half, double top, int wheel_contact = -1) {
  std::ostringstream s;
  s << "<asset><hfield name='terrain' file='terrain.bin' size='" << half << " " << half << " "
    << top << " 0.5'/></asset>"
    << "<worldbody><geom name='ground' type='hfield' hfield='terrain'/></worldbody>";
  if (wheel_contact >= 0) {
    s << "<custom><numeric name='rover_wheel_contact' data='" << wheel_contact << "'/></custom>";
  }
  return s.str();
}

std::string GeomName(const mjModel* m, int g) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  return name ? name : "#" + std::to_string(g);
}

// "collision chassis-box" and the like, one per onset, for readable expectations.
std::vector<std::string> Describe(const mjModel* m, const std::vector<ContactOnset>& onsets) {
  std::vector<std::string> out;
  for (const ContactOnset& o : onsets) {
    out.push_back(std::string(o.kind == ContactKind::kCollision ? "collision " : "strike ") +
                  GeomName(m, o.rover_geom) + "-" + GeomName(m, o.world_geom));
  }
  return out;
}

// A scene with the rover, failing the test on any MuJoCo warning (as MuJoCo's own test
// fixture does).
class RoverSimTest : public ::testing::Test {
 protected:
  void Load(const std::string& world, const std::vector<VirtualFile>& files = {}) {
    m_ = LoadModelFromString(Scene(world), files);
    d_ = MakeData(m_.get());
    rover_ = std::make_unique<Rover>(m_.get());
  }

  // Places the rover and lets it settle for 0.5 s with zero commands.
  void PlaceAndSettle(double x, double y, double yaw, double ground_z) {
    rover_->Place(d_.get(), x, y, yaw, ground_z);
    Run(0.5, [](double) {});
  }

  // Steps for `seconds`, calling `control(t)` before each step; stops early if it returns
  // false (RunWhile). Every step must be free of MuJoCo warnings.
  void RunWhile(double seconds, const std::function<bool(double)>& control) {
    const long steps = std::lround(seconds / m_->opt.timestep);
    for (long k = 0; k < steps; ++k) {
      if (!control(d_->time)) break;
      events_ = rover_->Step(d_.get());
      for (const ContactOnset& o : rover_->last_onsets()) onsets_.push_back(o);
      if (rover_->outcome().health != SimHealth::kOk) {
        FAIL() << "at t = " << d_->time << " s: " << ToString(rover_->outcome().health) << ": "
               << rover_->outcome().warnings;
      }
      max_ncon_ = std::max(max_ncon_, d_->ncon);
      max_nefc_ = std::max(max_nefc_, d_->nefc);
    }
  }
  void Run(double seconds, const std::function<void(double)>& control) {
    RunWhile(seconds, [&](double t) {
      control(t);
      return true;
    });
  }

  // At rest for 1 s more after PlaceAndSettle(x, y, yaw, 0): level, the chassis origin 0.35 m up.
  void ExpectRestsLevel(double x, double y, double yaw) {
    Run(1.0, [](double) {});
    const ChassisPose pose = rover_->Pose(d_.get());
    EXPECT_NEAR(pose.x, x, 0.01);
    EXPECT_NEAR(pose.y, y, 0.01);
    EXPECT_NEAR(pose.yaw, yaw, 1e-3);
    EXPECT_NEAR(pose.roll, 0, 1e-3);
    EXPECT_NEAR(pose.pitch, 0, 0.01);
    EXPECT_NEAR(pose.z, 0.35, 0.02);
  }

  // Drives at 2 m/s straight ahead (+x) for at most 15 s, until x_end; the largest |y| on the way.
  double DriveStraightTo(double x_end) {
    double max_offset = 0;
    RunWhile(15.0, [&](double) {
      rover_->SetCommand(d_.get(), 2.0, 0.0);
      const ChassisPose p = rover_->Pose(d_.get());
      max_offset = std::max(max_offset, std::abs(p.y));
      return p.x < x_end;
    });
    return max_offset;
  }

  // From rest at the origin, 7 s at 1 m/s past a 0.25 m rock (geom `rock`) in the left wheels'
  // track: each left wheel strikes it, climbs and rolls off.
  void ExpectLeftWheelsStrikeTheRockOnceEach() {
    Run(7.0, [&](double) { rover_->SetCommand(d_.get(), 1.0, 0.0); });
    EXPECT_GT(rover_->Pose(d_.get()).x, 5.0);
    EXPECT_THAT(Describe(m_.get(), onsets_),
                ::testing::ElementsAre("strike wheel_fl-rock", "strike wheel_rl-rock"));
    EXPECT_EQ(rover_->outcome().wheel_strikes, 2);
    EXPECT_EQ(rover_->outcome().collisions, 0);
    EXPECT_GT(rover_->outcome().max_abs_roll, 3 * kDeg);  // the left side rode over it
  }

  ModelPtr m_;
  DataPtr d_;
  std::unique_ptr<Rover> rover_;
  StepEvents events_;
  std::vector<ContactOnset> onsets_;  // every onset so far
  int max_ncon_ = 0, max_nefc_ = 0;
};

TEST(RoverModelTest, CompilesWithMujocoCompile) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() /
                                    ("rover_test_" + std::to_string(getpid()) + ".mjb");
  for (const char* file : {"rover.xml", "rover_on_floor.xml"}) {
    std::filesystem::remove(out);  // else mujoco-compile asks whether to overwrite it
    const std::string cmd = "/usr/bin/mujoco-compile '" + (ModelsDir() / file).string() +
                            "' '" + out.string() + "' > /dev/null < /dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_GT(std::filesystem::file_size(out), 1000u) << file;
    std::filesystem::remove(out);
  }
}

TEST(RoverModelTest, LoadsAndBinds) {
  const ModelPtr m = LoadModelFromFile(ModelsDir() / "rover.xml");
  const Rover rover(m.get());
  EXPECT_NEAR(rover.total_mass(), 431, 1e-9);
  EXPECT_DOUBLE_EQ(rover.wheel_radius(), 0.35);
  EXPECT_DOUBLE_EQ(rover.max_speed(), 3.0);
  EXPECT_NEAR(rover.max_steer(), 45 * kDeg, 1e-4);
  EXPECT_DOUBLE_EQ(rover.wheel_positions()[0].x(), 0.6);   // front left
  EXPECT_DOUBLE_EQ(rover.wheel_positions()[0].y(), 0.7);
  EXPECT_DOUBLE_EQ(rover.wheel_positions()[3].x(), -0.6);  // rear right
  EXPECT_DOUBLE_EQ(rover.wheel_positions()[3].y(), -0.7);
  EXPECT_EQ(static_cast<int>(rover.geom_ids().size()), m->ngeom);  // nothing but the rover
  EXPECT_GE(m->nconmax, 250);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
  // Wheels in group 3, everything else of the rover in group 2 (so a ray caster can hide it).
  for (int g = 0; g < m->ngeom; ++g) {
    EXPECT_EQ(m->geom_group[g], rover.IsWheelGeom(g) ? 3 : 2) << "geom " << g;
  }
}

TEST(RoverModelTest, IncludesFromAVirtualFile) {
  const ModelPtr m = LoadModelFromString(
      std::string("<mujoco><include file='rover.xml'/>") + kFloor + "</mujoco>",
      {{"rover.xml", ReadFile(ModelsDir() / "rover.xml")}});
  const Rover rover(m.get());
  EXPECT_EQ(static_cast<int>(rover.geom_ids().size()), m->ngeom - 1);
}

TEST(RoverModelTest, MissingPartsAreNamed) {
  const ModelPtr m = LoadModelFromString(std::string("<mujoco>") + kFloor + "</mujoco>");
  EXPECT_THROW(
      {
        try {
          Rover rover(m.get());
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), ::testing::HasSubstr("'rover'"));
          throw;
        }
      },
      std::invalid_argument);
}

TEST(RoverModelTest, AckermannSteersEveryWheelAboutOneCentre) {
  const ModelPtr m = LoadModelFromFile(ModelsDir() / "rover.xml");
  const Rover rover(m.get());
  const WheelCommands straight = rover.Ackermann(2.0, 0.0);
  for (int w = 0; w < kNumWheels; ++w) {
    EXPECT_DOUBLE_EQ(straight.steer_rad[w], 0.0);
    EXPECT_DOUBLE_EQ(straight.speed_mps[w], 2.0);
  }
  const double v = 1.0, k = 0.25;  // left turn of radius 4 m about (0, 4)
  const WheelCommands turn = rover.Ackermann(v, k);
  for (int w = 0; w < kNumWheels; ++w) {
    const Eigen::Vector2d r = rover.wheel_positions()[w] - Eigen::Vector2d(0, 1 / k);
    const Eigen::Vector2d heading(std::cos(turn.steer_rad[w]), std::sin(turn.steer_rad[w]));
    EXPECT_NEAR(heading.dot(r), 0.0, 1e-12) << "wheel " << w;   // tangent to its circle
    EXPECT_NEAR(turn.speed_mps[w], v * k * r.norm(), 1e-12);   // same yaw rate v k
  }
  EXPECT_GT(turn.steer_rad[0], 0);  // front wheels left, rear wheels right
  EXPECT_LT(turn.steer_rad[2], 0);
  EXPECT_DOUBLE_EQ(turn.steer_rad[0], -turn.steer_rad[2]);
  // Clamped: the inner wheels at the steering limit, the outer rims at the top speed.
  const WheelCommands tight = rover.Ackermann(10.0, 5.0);
  EXPECT_NEAR(tight.steer_rad[0], rover.max_steer(), 1e-12);
  EXPECT_NEAR(*std::max_element(tight.speed_mps.begin(), tight.speed_mps.end()), 3.0, 1e-12);
  EXPECT_NEAR(rover.max_curvature(), 1 / 1.3, 1e-8);
}

TEST(RoverModelTest, TurnInPlaceSteersEveryWheelTangentToItsCircleAboutTheCentre) {
  const ModelPtr m = LoadModelFromFile(ModelsDir() / "rover.xml");
  const Rover rover(m.get());
  // Wheelbase 1.2 m, track 1.4 m: every wheel at +-atan(1.2 / 1.4) = +-40.6 deg, inside the
  // 45 deg steering limit.
  ASSERT_TRUE(rover.can_turn_in_place());
  const double omega = 0.5;  // rad/s, turning left
  const WheelCommands c = rover.TurnInPlace(omega);
  const double expected_angle = std::atan(1.2 / 1.4);
  for (int w = 0; w < kNumWheels; ++w) {
    const Eigen::Vector2d p = rover.wheel_positions()[w];
    EXPECT_NEAR(std::abs(c.steer_rad[w]), expected_angle, 1e-12) << "wheel " << w;
    const Eigen::Vector2d heading(std::cos(c.steer_rad[w]), std::sin(c.steer_rad[w]));
    EXPECT_NEAR(heading.dot(p), 0.0, 1e-12) << "tangent, wheel " << w;
    // The rim's velocity heading * speed equals omega x p = omega (-y, x).
    const Eigen::Vector2d v = heading * c.speed_mps[w];
    EXPECT_NEAR(v.x(), -omega * p.y(), 1e-12);
    EXPECT_NEAR(v.y(), omega * p.x(), 1e-12);
  }
  // Front left and rear right steer one way, the other two the other way.
  EXPECT_NEAR(c.steer_rad[0], -expected_angle, 1e-12);
  EXPECT_NEAR(c.steer_rad[3], -expected_angle, 1e-12);
  EXPECT_NEAR(c.steer_rad[1], expected_angle, 1e-12);
  // Clamped to the top rim speed.
  const WheelCommands fast = rover.TurnInPlace(-100.0);
  for (double s : fast.speed_mps) EXPECT_NEAR(std::abs(s), 3.0, 1e-12);
}

TEST_F(RoverSimTest, RestsLevelWithTheLidarTwoMetresUp) {
  Load(kFloor);
  PlaceAndSettle(1, 2, 30 * kDeg, 0);
  ExpectRestsLevel(1, 2, 30 * kDeg);
  const Eigen::Isometry3d T_world_lidar = rover_->LidarPose(d_.get());
  EXPECT_NEAR(T_world_lidar.translation().z(), 2.0, 0.03);
  EXPECT_NEAR(T_world_lidar.linear().col(2).z(), 1.0, 1e-3);  // z up
  const Eigen::Vector3d forward = T_world_lidar.linear().col(0);
  EXPECT_NEAR(std::atan2(forward.y(), forward.x()), 30 * kDeg, 1e-3);  // x forward
  EXPECT_NEAR(rover_->Speed(d_.get()), 0, 1e-3);
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_F(RoverSimTest, TracksACommandedSpeedOnFlatGround) {
  Load(kFloor);
  PlaceAndSettle(0, 0, 0, 0);
  Run(3.0, [&](double) { rover_->SetCommand(d_.get(), 2.0, 0.0); });
  EXPECT_NEAR(rover_->Speed(d_.get()), 2.0, 0.05 * 2.0);
  // And it stays there.
  double worst = 0;
  Run(1.0, [&](double) {
    rover_->SetCommand(d_.get(), 2.0, 0.0);
    worst = std::max(worst, std::abs(rover_->Speed(d_.get()) - 2.0));
  });
  EXPECT_LT(worst, 0.05 * 2.0);
  EXPECT_NEAR(rover_->Pose(d_.get()).yaw, 0.0, 1e-3);
}

TEST_F(RoverSimTest, TurnsAtTheCommandedHeadingRateAndHoldsAHeading) {
  Load(kFloor);
  PlaceAndSettle(0, 0, 0, 0);
  // Open loop: 1 m/s at 0.3 rad/s.
  Run(3.0, [&](double) { rover_->SetHeadingRateCommand(d_.get(), 1.0, 0.3); });
  EXPECT_NEAR(rover_->YawRate(d_.get()), 0.3, 0.03);
  // Closed loop on the heading: turn to 90 deg and hold it.
  const double target = 90 * kDeg;
  Run(8.0, [&](double) {
    const double error = std::remainder(target - rover_->Pose(d_.get()).yaw, 2 * kPi);
    rover_->SetHeadingRateCommand(d_.get(), 1.5, std::clamp(1.5 * error, -0.5, 0.5));
  });
  EXPECT_NEAR(rover_->Pose(d_.get()).yaw, target, 1 * kDeg);
}

TEST_F(RoverSimTest, TurnsInPlaceAboutItsCentre) {
  Load(kFloor);
  PlaceAndSettle(1, -2, 0, 0);
  const ChassisPose start = rover_->Pose(d_.get());
  // The steering servos first turn the wheels (no rim speed), then the rover turns at
  // 0.4 rad/s until it faces +90 deg.
  Run(1.0, [&](double) {
    WheelCommands c = rover_->TurnInPlace(0.4);
    c.speed_mps = {};
    rover_->SetWheelCommands(d_.get(), c);
  });
  double worst_offset = 0;
  Run(6.0, [&](double) {
    const double error = std::remainder(90 * kDeg - rover_->Pose(d_.get()).yaw, 2 * kPi);
    rover_->SetTurnInPlaceCommand(d_.get(), std::clamp(2.0 * error, -0.4, 0.4));
    const ChassisPose p = rover_->Pose(d_.get());
    worst_offset = std::max(worst_offset, std::hypot(p.x - start.x, p.y - start.y));
  });
  const ChassisPose end = rover_->Pose(d_.get());
  EXPECT_NEAR(end.yaw, 90 * kDeg, 2 * kDeg);
  EXPECT_LT(worst_offset, 0.05) << "the centre stays put";
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_F(RoverSimTest, DrivesTwentyMetresStraight) {
  Load(kFloor);
  PlaceAndSettle(0, 0, 0, 0);
  const double max_offset = DriveStraightTo(20.0);
  EXPECT_GE(rover_->Pose(d_.get()).x, 20.0);
  EXPECT_LT(max_offset, 0.2);
}


// The rover on heightfields with either wheel collider: MuJoCo's (false) or rover/sim/wheel_contact.h's
// (true), the same expectations.
class RoverHeightfieldTest : public RoverSimTest, public ::testing::WithParamInterface<bool> {
 protected:
  int Collider() const { return GetParam() ? 1 : 0; }
};

TEST_P(RoverHeightfieldTest, ClimbsATwentyDegreeSlope) {
  // A heightfield at 20 cm: flat, then 20 deg up over 5 m (1.82 m), then a plateau.
  const double tan20 = std::tan(20 * kDeg);
  const Heightfield f = MakeHeightfield(121, 12, [&](double x, double) {
    return std::clamp(x + 4, 0.0, 5.0) * tan20;
  });
  Load(HeightfieldWorld(12, f.top, Collider()), {{"terrain.bin", f.bytes}});
  PlaceAndSettle(-6.5, 0, 0, 0);
  double min_speed_on_slope = 10;
  RunWhile(20.0, [&](double) {
    rover_->SetCommand(d_.get(), 1.0, 0.0);
    const ChassisPose p = rover_->Pose(d_.get());
    // All four wheels on the slope.
    if (p.x > -3.2 && p.x < 0.2) {
      min_speed_on_slope = std::min(min_speed_on_slope, rover_->Speed(d_.get()));
    }
    return p.x < 4.0;
  });
  const ChassisPose p = rover_->Pose(d_.get());
  EXPECT_GE(p.x, 4.0) << "stuck at t = " << d_->time;
  EXPECT_NEAR(p.z, f.top + 0.35, 0.02);  // on the plateau
  EXPECT_GT(min_speed_on_slope, 0.8);    // the drive servo's error: 1 - 0.87 m/s
  EXPECT_GT(rover_->outcome().max_abs_pitch, 19 * kDeg);
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_F(RoverSimTest, ClimbsATwentyDegreeBoxRamp) {
  // A box tilted 20 deg nose-up, its top face rising from the floor to 1.03 m at x = 4.8.
  Load(std::string(kFloor) +
       R"(<worldbody><geom name="ramp" type="box" size="3 2 0.5" pos="2 0 -0.5"
                           quat="0.98480775 0 -0.17364818 0"/></worldbody>)");
  PlaceAndSettle(-4, 0, 0, 0);
  RunWhile(10.0, [&](double) {
    rover_->SetCommand(d_.get(), 1.0, 0.0);
    return rover_->Pose(d_.get()).x < 3.0;
  });
  const ChassisPose p = rover_->Pose(d_.get());
  EXPECT_GE(p.x, 3.0) << "stuck at t = " << d_->time;
  EXPECT_NEAR(p.pitch, -21 * kDeg, 2 * kDeg);  // nose up, the rear springs squatting
  EXPECT_GT(rover_->Speed(d_.get()), 0.8);
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_P(RoverHeightfieldTest, RollsOverBumpsWithoutTipping) {
  // Egg-crate bumps as the scenario's `bumps` feature makes them: 0.15 m peak to trough,
  // 0.6 m wavelength, at 5 cm resolution.
  const double k = 2 * kPi / 0.6;
  const Heightfield f = MakeHeightfield(241, 6, [&](double x, double y) {
    return 0.075 * std::sin(k * x) * std::sin(k * y);
  });
  Load(HeightfieldWorld(6, f.top, Collider()), {{"terrain.bin", f.bytes}});
  PlaceAndSettle(-4.5, 0.1, 0, f.top);
  Run(12.0, [&](double) { rover_->SetCommand(d_.get(), 0.5, 0.0); });
  const ChassisPose p = rover_->Pose(d_.get());
  EXPECT_GT(p.x, -4.5 + 5.0);
  EXPECT_NEAR(p.y, 0.1, 0.3);
  EXPECT_LT(rover_->outcome().max_abs_roll, 10 * kDeg);
  EXPECT_LT(rover_->outcome().max_abs_pitch, 10 * kDeg);
  EXPECT_EQ(rover_->outcome().collisions, 0);  // the chassis clears the bumps
  EXPECT_LE(max_ncon_, m_->nconmax / 2);
}

// Flat heightfields (all heights 0; MuJoCo keeps them at 0 whatever the z size) at 0.1 m.
Heightfield FlatField(double half) {
  return MakeHeightfield(static_cast<int>(std::lround(20 * half)) + 1, half,
                         [](double, double) { return 0.0; });
}

TEST_P(RoverHeightfieldTest, RestsLevelOnAFlatHeightfield) {
  Load(HeightfieldWorld(5, 1.0, Collider()), {{"terrain.bin", FlatField(5).bytes}});
  PlaceAndSettle(1, 2, 30 * kDeg, 0);
  ExpectRestsLevel(1, 2, 30 * kDeg);
  EXPECT_NEAR(rover_->Speed(d_.get()), 0, 1e-3);
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_P(RoverHeightfieldTest, DrivesTwentyMetresStraightOnAFlatHeightfield) {
  Load(HeightfieldWorld(15, 1.0, Collider()), {{"terrain.bin", FlatField(15).bytes}});
  PlaceAndSettle(-10, 0, 0, 0);
  const double max_offset = DriveStraightTo(10.0);
  EXPECT_GE(rover_->Pose(d_.get()).x, 10.0);
  EXPECT_LT(max_offset, 0.2);
}

// Cornering at speed: the wheels' lateral grip holds the commanded curvature (a path follower
// at 2.5 m/s relies on it near rocks). 2.5 m/s on a 5 m radius is 1.25 m/s^2 of lateral
// acceleration, within ControllerParams' max_lateral_accel.
TEST_P(RoverHeightfieldTest, HoldsACommandedCurvatureAtSpeedOnAFlatHeightfield) {
  Load(HeightfieldWorld(15, 1.0, Collider()), {{"terrain.bin", FlatField(15).bytes}});
  PlaceAndSettle(0, -6, 0, 0);
  constexpr double kSpeed = 2.5, kCurvature = 0.2;
  Run(3.0, [&](double) { rover_->SetCommand(d_.get(), kSpeed, kCurvature); });
  double min_rate = 1e9, max_rate = -1e9;
  Run(1.0, [&](double) {
    rover_->SetCommand(d_.get(), kSpeed, kCurvature);
    const double curvature = rover_->YawRate(d_.get()) / rover_->Speed(d_.get());
    min_rate = std::min(min_rate, curvature);
    max_rate = std::max(max_rate, curvature);
  });
  EXPECT_NEAR(min_rate, kCurvature, 0.1 * kCurvature);
  EXPECT_NEAR(max_rate, kCurvature, 0.1 * kCurvature);
  EXPECT_NEAR(rover_->Speed(d_.get()), kSpeed, 0.1 * kSpeed);
}

TEST_P(RoverHeightfieldTest, ClimbsAFifteenCentimetreStep) {
  // Flat, then 0.15 m higher from x = 0 (a ramp over the one 0.1 m cell below it): the wheels
  // climb the edge, the chassis (0.40 m clearance) clears it.
  const Heightfield f = MakeHeightfield(161, 8, [](double x, double) {
    return x >= -1e-9 ? 0.15 : 0.0;
  });
  Load(HeightfieldWorld(8, f.top, Collider()), {{"terrain.bin", f.bytes}});
  PlaceAndSettle(-3, 0, 0, 0);
  RunWhile(10.0, [&](double) {
    rover_->SetCommand(d_.get(), 1.0, 0.0);
    return rover_->Pose(d_.get()).x < 3.0;
  });
  const ChassisPose p = rover_->Pose(d_.get());
  EXPECT_GE(p.x, 3.0) << "stuck at t = " << d_->time;
  EXPECT_NEAR(p.z, 0.15 + 0.35, 0.02);  // on the upper level
  EXPECT_GT(rover_->outcome().max_abs_pitch, 3 * kDeg);
  EXPECT_EQ(rover_->outcome().collisions, 0);
}

TEST_P(RoverHeightfieldTest, WheelsStrikeARockOnceEachOnAHeightfield) {
  // WheelsStrikeARockOnceEach on a flat heightfield instead of the plane: rocks are MuJoCo's
  // geoms whichever collider the wheels have with the ground.
  Load(HeightfieldWorld(8, 1.0, Collider()) + R"(<worldbody>
         <geom name="rock" type="box" size="0.2 0.2 0.125" pos="3 0.7 0.125"/></worldbody>)",
       {{"terrain.bin", FlatField(8).bytes}});
  PlaceAndSettle(0, 0, 0, 0);
  ExpectLeftWheelsStrikeTheRockOnceEach();
}

INSTANTIATE_TEST_SUITE_P(Colliders, RoverHeightfieldTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "analytic" : "mujoco");
                         });

TEST_F(RoverSimTest, ChassisHitsABoxInItsPath) {
  // A 0.6 m cube between the wheels' tracks: the chassis front (0.40 m clearance) hits it.
  Load(std::string(kFloor) +
       R"(<worldbody><geom name="box" type="box" size="0.3 0.3 0.3" pos="3 0 0.3"/></worldbody>)");
  PlaceAndSettle(0, 0, 0, 0);
  Run(5.0, [&](double) { rover_->SetCommand(d_.get(), 1.0, 0.0); });
  // One sustained push is one collision.
  EXPECT_THAT(Describe(m_.get(), onsets_), ::testing::ElementsAre("collision chassis-box"));
  EXPECT_NEAR(rover_->Pose(d_.get()).x, 3 - 0.3 - 1.0, 0.02);  // stopped at the box
  EXPECT_EQ(rover_->outcome().collisions, 1);
  EXPECT_EQ(rover_->outcome().wheel_strikes, 0);
}

TEST_F(RoverSimTest, ChassisHitsAWallBeforeTheWheels) {
  // The chassis (x to 1.0 m) leads the front wheels (0.95 m).
  Load(std::string(kFloor) +
       R"(<worldbody><geom name="wall" type="box" size="0.3 2 0.3" pos="3 0 0.3"/></worldbody>)");
  PlaceAndSettle(0, 0, 0, 0);
  Run(5.0, [&](double) { rover_->SetCommand(d_.get(), 1.0, 0.0); });
  EXPECT_THAT(Describe(m_.get(), onsets_), ::testing::ElementsAre("collision chassis-wall"));
}

TEST_F(RoverSimTest, ChassisHitsA45CentimetreRock) {
  // A 0.6 x 0.6 x 0.45 m rock yawed 30 deg (like the scenario's rock_a), in the rover's path.
  Load(std::string(kFloor) + R"(<worldbody><geom name="rock" type="box" size="0.3 0.3 0.225"
                                pos="3 0 0.225" quat="0.96592583 0 0 0.25881905"/></worldbody>)");
  PlaceAndSettle(0, 0, 0, 0);
  Run(5.0, [&](double) { rover_->SetCommand(d_.get(), 1.0, 0.0); });
  EXPECT_THAT(Describe(m_.get(), onsets_), ::testing::ElementsAre("collision chassis-rock"));
  EXPECT_LT(rover_->Pose(d_.get()).x, 2.0);
}

TEST_F(RoverSimTest, SmallRockPassesUnderTheChassis) {
  Load(std::string(kFloor) + R"(<worldbody>
         <geom name="rock" type="box" size="0.3 0.3 0.125" pos="3 0 0.125"/></worldbody>)");
  PlaceAndSettle(0, 0, 0, 0);
  Run(6.0, [&](double) { rover_->SetCommand(d_.get(), 1.0, 0.0); });
  EXPECT_GT(rover_->Pose(d_.get()).x, 5.0);
  EXPECT_THAT(onsets_, ::testing::IsEmpty());
}

TEST_F(RoverSimTest, WheelsStrikeARockOnceEach) {
  // A 0.25 m rock in the left wheels' track: each left wheel strikes it, climbs and rolls off.
  Load(std::string(kFloor) + R"(<worldbody>
         <geom name="rock" type="box" size="0.2 0.2 0.125" pos="3 0.7 0.125"/></worldbody>)");
  PlaceAndSettle(0, 0, 0, 0);
  ExpectLeftWheelsStrikeTheRockOnceEach();
}

TEST_F(RoverSimTest, ClassifiesWorldGeoms) {
  Load(std::string(kFloor) + HeightfieldWorld(2, 0.1) +
           R"(<worldbody><geom name="rock" type="ellipsoid" size="0.3 0.3 0.2" pos="5 0 0"/>
              </worldbody>)",
       {{"terrain.bin", MakeHeightfield(5, 2, [](double x, double) { return x; }).bytes}});
  const int floor = mj_name2id(m_.get(), mjOBJ_GEOM, "floor");
  const int ground = mj_name2id(m_.get(), mjOBJ_GEOM, "ground");
  const int rock = mj_name2id(m_.get(), mjOBJ_GEOM, "rock");
  const int chassis = mj_name2id(m_.get(), mjOBJ_GEOM, "chassis");
  const int wheel = mj_name2id(m_.get(), mjOBJ_GEOM, "wheel_rr");
  EXPECT_FALSE(rover_->IsRock(floor));
  EXPECT_FALSE(rover_->IsRock(ground));
  EXPECT_TRUE(rover_->IsRock(rock));
  EXPECT_FALSE(rover_->IsRock(chassis));
  EXPECT_TRUE(rover_->IsRoverGeom(chassis));
  EXPECT_FALSE(rover_->IsWheelGeom(chassis));
  EXPECT_TRUE(rover_->IsWheelGeom(wheel));
  EXPECT_FALSE(rover_->IsRoverGeom(rock));
  EXPECT_EQ(static_cast<int>(rover_->geom_ids().size()), m_->ngeom - 3);
  EXPECT_THAT(rover_->geom_ids(), ::testing::Not(::testing::Contains(floor)));
}

// Keeps MuJoCo from printing the warnings a test provokes on purpose.
class QuietWarnings {
 public:
  QuietWarnings() : saved_(mju_user_warning) {
    mju_user_warning = [](const char*) {};
  }
  ~QuietWarnings() { mju_user_warning = saved_; }

 private:
  void (*saved_)(const char*);
};

TEST_F(RoverSimTest, DivergenceIsAnOutcomeThatStays) {
  Load(kFloor);
  PlaceAndSettle(0, 0, 0, 0);
  const QuietWarnings quiet;
  d_->qvel[0] = std::numeric_limits<double>::quiet_NaN();
  const double t = d_->time;
  EXPECT_TRUE(rover_->Step(d_.get()).diverged);
  EXPECT_EQ(rover_->outcome().health, SimHealth::kDiverged);
  EXPECT_NEAR(rover_->outcome().diverged_at_s, t + m_->opt.timestep, 1e-9);
  EXPECT_THAT(rover_->outcome().warnings, ::testing::HasSubstr("mjWARN_BADQVEL"));
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(rover_->Step(d_.get()).diverged);  // never reset
  EXPECT_EQ(rover_->outcome().health, SimHealth::kDiverged);
}

TEST_F(RoverSimTest, ContactBufferOverflowIsAWarning) {
  // A raft of 80 boxes resting on the floor overflows nconmax 300 (4 contacts per box).
  const QuietWarnings quiet;
  std::string raft = "<worldbody><body pos='10 0 0.1'><freejoint/>";
  for (int k = 0; k < 80; ++k) {
    raft += "<geom type='box' size='0.1 0.1 0.1' pos='" + std::to_string(0.3 * (k % 10)) + " " +
            std::to_string(0.3 * (k / 10)) + " 0'/>";
  }
  Load(std::string(kFloor) + raft + "</body></worldbody>");
  rover_->Place(d_.get(), 0, 0, 0, 0);
  for (int k = 0; k < 3; ++k) rover_->Step(d_.get());
  EXPECT_EQ(rover_->outcome().health, SimHealth::kWarned);
  EXPECT_THAT(rover_->outcome().warnings, ::testing::HasSubstr("mjWARN_CONTACTFULL"));
}

}  // namespace
}  // namespace rover::sim
