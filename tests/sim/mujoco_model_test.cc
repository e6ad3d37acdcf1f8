#include "rover/sim/mujoco_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace rover::sim {
namespace {

using ::testing::HasSubstr;

TEST(MujocoModelTest, LoadsMjcfTextAndSteps) {
  const ModelPtr m = LoadModelFromString(R"(
    <mujoco>
      <worldbody>
        <geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 1"><freejoint/><geom type="sphere" size="0.1" mass="1"/></body>
      </worldbody>
    </mujoco>)");
  const DataPtr d = MakeData(m.get());
  for (int k = 0; k < 1000; ++k) mj_step(m.get(), d.get());
  EXPECT_NEAR(d->qpos[2], 0.1, 2e-3);  // resting on the plane
  EXPECT_EQ(TakeWarnings(d.get()), "");
}

TEST(MujocoModelTest, BadMjcfNamesMujocosError) {
  try {
    LoadModelFromString("<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("nonsense"));
  }
}

TEST(MujocoModelTest, DivergenceShowsUpAsAWarning) {
  const ModelPtr m = LoadModelFromString(R"(
    <mujoco><worldbody>
      <body><joint type="slide" axis="1 0 0"/><geom type="sphere" size="0.1" mass="1"/></body>
    </worldbody></mujoco>)");
  const DataPtr d = MakeData(m.get());
  d->qvel[0] = std::numeric_limits<double>::quiet_NaN();
  mj_step(m.get(), d.get());
  EXPECT_THAT(TakeWarnings(d.get()), HasSubstr("mjWARN_BADQVEL"));
  EXPECT_EQ(TakeWarnings(d.get()), "");  // counters reset
}

TEST(MujocoModelTest, VirtualFilesAreVisibleToTheCompiler) {
  // A 2 x 2 heightfield given as a PGM-free custom binary file: nrow, ncol (int32), then data.
  std::string bytes;
  const int32_t header[2] = {2, 2};
  const float data[4] = {0.0f, 0.5f, 1.0f, 0.25f};
  bytes.append(reinterpret_cast<const char*>(header), sizeof(header));
  bytes.append(reinterpret_cast<const char*>(data), sizeof(data));
  const ModelPtr m = LoadModelFromString(R"(
    <mujoco>
      <asset><hfield name="h" file="terrain.bin" size="1 1 2 0.1"/></asset>
      <worldbody><geom type="hfield" hfield="h"/></worldbody>
    </mujoco>)", {{"terrain.bin", bytes}});
  ASSERT_EQ(m->nhfield, 1);
  EXPECT_EQ(m->hfield_nrow[0], 2);
  EXPECT_FLOAT_EQ(m->hfield_data[1], 0.5f);
}


// A box on a plane makes 4 contacts; a buffer of 2 overflows every step.
constexpr char kFullContactBuffer[] = R"(
    <mujoco>
      <size nconmax="2"/>
      <worldbody>
        <geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 0.1"><freejoint/><geom type="box" size="0.2 0.2 0.1" mass="1"/></body>
      </worldbody>
    </mujoco>)";

TEST(MujocoModelTest, WarningsAreCountedPerKindNeverPrintedOrLogged) {
  // In a directory of its own: MuJoCo's default handler would append to MUJOCO_LOG.TXT here.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("rover_mujoco_warn_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  ::testing::internal::CaptureStdout();
  const ModelPtr m = LoadModelFromString(kFullContactBuffer);
  const DataPtr d = MakeData(m.get());
  WarningCounts counts{};
  for (int k = 0; k < 50; ++k) {
    mj_step(m.get(), d.get());
    TakeWarnings(d.get(), &counts);  // as the rover takes them, every step
  }
  const std::string printed = ::testing::internal::GetCapturedStdout();
  std::filesystem::current_path(before);
  EXPECT_EQ(printed, "");
  EXPECT_FALSE(std::filesystem::exists(dir / "MUJOCO_LOG.TXT"));
  std::filesystem::remove_all(dir);
  // Once for each step whose contacts overflowed: the box rests on 4 contacts, on 2 for a
  // step now and then as it settles.
  EXPECT_GE(counts[mjWARN_CONTACTFULL], 45);
  EXPECT_LE(counts[mjWARN_CONTACTFULL], 50);
  EXPECT_EQ(counts[mjWARN_BADQACC], 0);
  EXPECT_STREQ(WarningKey(mjWARN_CONTACTFULL), "contact_full");
}

TEST(MujocoModelTest, AnErrorIsAnExceptionNotAnExit) {
  ContainMujoco();
  try {
    mju_error("a test error 7");
    ADD_FAILURE() << "mju_error returned";
  } catch (const MujocoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("MuJoCo error: a test error 7"));
  }
  // A real one, from inside mj_step: a stack large enough for the box in the air (the
  // compiler's forward pass) but not for its contacts with the ground once it lands.
  const ModelPtr m = LoadModelFromString(R"(
    <mujoco>
      <size nstack="150"/>
      <worldbody>
        <geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.2 0.2 0.1" mass="1"/></body>
      </worldbody>
    </mujoco>)");
  const DataPtr d = MakeData(m.get());
  int steps = 0;
  try {
    for (; steps < 1000; ++steps) mj_step(m.get(), d.get());
    ADD_FAILURE() << "no error in 1000 steps";
  } catch (const MujocoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("Stack overflow"));
  }
  EXPECT_GT(steps, 10) << "it fell first";
}

}  // namespace
}  // namespace rover::sim
