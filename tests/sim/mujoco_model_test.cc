#include "rover/sim/mujoco_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace rover::sim
