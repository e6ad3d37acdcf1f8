// End-to-end tests of `rover-bench scene` (docs/cli.md#scene): the real binary writes a scenario's
// world, which then loads from disk in MuJoCo and in the stock tools mujoco-compile and
// mujoco-testspeed (installed by the setup script).
#include <mujoco/mujoco.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "rover/scenarios/scenario.h"
#include "rover/sim/mujoco_model.h"
#include "rover/sim/terrain.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

using RunResult = ::rover::testing::CommandResult;
using ::rover::testing::ReadFileText;

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path Scenario(const std::string& name) {
  return fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / name;
}

// ci_rock_in_path at 10 cm: 301 x 121 vertices, fast to build and compile.
const std::vector<std::string> kSmall = {"--set", "terrain.resolution=0.1"};

class SceneCommandTest : public rover::testing::TempDirTest {
 protected:
  RunResult Run(const std::vector<std::string>& args) {
    return rover::testing::RunTool(ROVER_BENCH_EXE, args, dir_);
  }

  // `scene SCENARIO --out dir_/name extra...`, expecting success.
  fs::path Scene(const std::string& name, const fs::path& scenario,
                 std::vector<std::string> extra = kSmall) {
    const fs::path out = dir_ / name;
    std::vector<std::string> args = {"scene", scenario.string(), "--out", out.string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = Run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_EQ(r.out, "");
    return out;
  }

};

TEST_F(SceneCommandTest, WritesTheSceneItsHeightfieldAndSceneJson) {
  const fs::path out = Scene("rock", Scenario("ci_rock_in_path.yaml"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  EXPECT_THAT(names, ::testing::UnorderedElementsAre("scene.xml", "terrain.bin", "scene.json"));
  EXPECT_THAT(ReadFileText(out / "scene.xml"), HasSubstr("file=\"terrain.bin\""));

  const std::string bin = ReadFileText(out / "terrain.bin");
  ASSERT_GE(bin.size(), 8u);
  int32_t header[2];
  std::memcpy(header, bin.data(), sizeof(header));
  EXPECT_EQ(header[0], 121);  // rows: y, 12 m at 0.1 m
  EXPECT_EQ(header[1], 301);  // columns: x, 30 m
  EXPECT_EQ(bin.size(), 8u + 4u * 121 * 301);

  const nlohmann::json j = nlohmann::json::parse(ReadFileText(out / "scene.json"));
  EXPECT_EQ(j["scenario"], "ci_rock_in_path");
  EXPECT_EQ(j["seed"], 7);
  EXPECT_EQ(j["terrain"]["size"], nlohmann::json::array({30.0, 12.0}));
  EXPECT_EQ(j["terrain"]["resolution"], 0.1);
  EXPECT_EQ(j["terrain"]["rocks"], 1);
  // The expanded scenario reproduces the scenario, --set included.
  const scenarios::Scenario expanded = scenarios::ParseScenario(
      j["scenario_expanded"].dump(), "scenario_expanded");
  EXPECT_EQ(expanded, scenarios::LoadScenario(Scenario("ci_rock_in_path.yaml"),
                                              {{"terrain.resolution", "0.1"}}));
}

TEST_F(SceneCommandTest, LoadsFromDiskWithTheRockAndTheGround) {
  const fs::path out = Scene("rock", Scenario("ci_rock_in_path.yaml"));
  const sim::ModelPtr m = sim::LoadModelFromFile(out / "scene.xml");
  const sim::DataPtr d = sim::MakeData(m.get());
  mj_forward(m.get(), d.get());
  const scenarios::Scenario s =
      scenarios::LoadScenario(Scenario("ci_rock_in_path.yaml"), {{"terrain.resolution", "0.1"}});
  const sim::Terrain terrain(s.terrain);
  ASSERT_EQ(terrain.rocks().size(), 1u);
  const sim::Rock& rock = terrain.rocks()[0];
  const mjtNum down[3] = {0, 0, -1};
  mjtByte world[mjNGROUP] = {1, 1, 0, 0, 0, 0};
  int geom = -1;
  const mjtNum on_rock[3] = {rock.x + 0.1, rock.y - 0.05, 10};
  EXPECT_NEAR(10 - mj_ray(m.get(), d.get(), on_rock, down, world, 1, -1, &geom),
              rock.base_z + rock.height, 1e-9);
  EXPECT_EQ(geom, mj_name2id(m.get(), mjOBJ_GEOM, "rock:rock"));
  const mjtNum on_ground[3] = {5.03, -2.01, 10};
  EXPECT_NEAR(10 - mj_ray(m.get(), d.get(), on_ground, down, world, 1, -1, &geom),
              terrain.GroundHeight(5.03, -2.01), 1e-5);
  EXPECT_EQ(geom, mj_name2id(m.get(), mjOBJ_GEOM, "ground"));
  // The rover at its start pose.
  const int root = mj_name2id(m.get(), mjOBJ_BODY, "rover");
  ASSERT_GE(root, 0);
  EXPECT_DOUBLE_EQ(d->xpos[3 * root + 0], -12);
  EXPECT_DOUBLE_EQ(d->xpos[3 * root + 1], 0);
}

TEST_F(SceneCommandTest, StockMujocoToolsLoadIt) {
  // Start yawed on rolling hills, so the rover's placement on uneven ground is exercised too.
  const fs::path out = Scene("hills", Scenario("ci_rock_in_path.yaml"),
                             {"--set", "terrain.resolution=0.1", "--set",
                              "terrain.base={type: hills, amplitude: 0.3, wavelength: 8}",
                              "--set", "rover.start=[-10,1,35]"});
  const fs::path mjb = dir_ / "scene.mjb";
  const RunResult compile =
      rover::testing::RunTool("mujoco-compile", {(out / "scene.xml").string(), mjb.string()}, dir_);
  EXPECT_EQ(compile.exit_code, 0) << compile.out << compile.err;
  EXPECT_TRUE(fs::exists(mjb));
  EXPECT_GT(fs::file_size(mjb), 0u);
  const RunResult speed =
      rover::testing::RunTool("mujoco-testspeed", {(out / "scene.xml").string(), "200"}, dir_);
  EXPECT_EQ(speed.exit_code, 0) << speed.out << speed.err;
  EXPECT_THAT(speed.out + speed.err, HasSubstr("Steps per second"));
  EXPECT_THAT(speed.out + speed.err, ::testing::Not(HasSubstr("WARNING")));
}

TEST_F(SceneCommandTest, SameSeedGivesByteIdenticalFiles) {
  const std::vector<std::string> field = {
      "--set", "terrain.resolution=0.1", "--set",
      "terrain.features=[{type: rock_field, name: field, center: [0, 0], radius: 4, k: 0.1}]"};
  std::vector<std::string> seed5 = field, seed6 = field;
  seed5.insert(seed5.end(), {"--seed", "5"});
  seed6.insert(seed6.end(), {"--seed", "6"});
  const fs::path a = Scene("a", Scenario("ci_rock_in_path.yaml"), seed5);
  const fs::path b = Scene("b", Scenario("ci_rock_in_path.yaml"), seed5);
  const fs::path c = Scene("c", Scenario("ci_rock_in_path.yaml"), seed6);
  EXPECT_EQ(ReadFileText(a / "scene.xml"), ReadFileText(b / "scene.xml"));
  EXPECT_EQ(ReadFileText(a / "terrain.bin"), ReadFileText(b / "terrain.bin"));
  EXPECT_NE(ReadFileText(a / "scene.xml"), ReadFileText(c / "scene.xml"));  // other rocks
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(a / "scene.json"));
  EXPECT_EQ(j["seed"], 5);
  EXPECT_GT(j["terrain"]["rocks"].get<int>(), 5);
}

TEST_F(SceneCommandTest, BadScenarioIsExit2AndWritesNothing) {
  const fs::path yaml = dir_ / "bad.yaml";
  std::ofstream(yaml) << "version: 1\nterrain:\n  resolution: -0.05\n"
                         "mission: {waypoints: [[1, 0]]}\n";
  const fs::path out = dir_ / "out";
  RunResult r = Run({"scene", yaml.string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(yaml.string() + ":3:15: terrain.resolution"));
  EXPECT_FALSE(fs::exists(out));
  // An existing output directory stays empty.
  fs::create_directories(out);
  r = Run({"scene", Scenario("ci_rock_in_path.yaml").string(), "--out", out.string(), "--set",
           "rover.strat=[0,0,0]"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--set rover.strat=[0,0,0]: rover.strat"));
  EXPECT_TRUE(fs::is_empty(out));
  r = Run({"scene", (dir_ / "missing.yaml").string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(fs::is_empty(out));
  // A physics heightfield spacing that does not divide the terrain.
  r = Run({"scene", Scenario("ci_rock_in_path.yaml").string(), "--out", out.string(),
           "--hfield-resolution", "0.07"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("hfield_resolution"));
  EXPECT_TRUE(fs::is_empty(out));
}

TEST_F(SceneCommandTest, CoarserPhysicsHeightfield) {
  const fs::path out = Scene("coarse", Scenario("ci_rock_in_path.yaml"),
                             {"--hfield-resolution", "0.25"});
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(out / "scene.json"));
  EXPECT_EQ(j["terrain"]["hfield_cols"], 121);
  EXPECT_EQ(j["terrain"]["hfield_rows"], 49);
  EXPECT_EQ(j["terrain"]["resolution"], 0.05);
  const sim::ModelPtr m = sim::LoadModelFromFile(out / "scene.xml");
  EXPECT_EQ(m->hfield_ncol[0], 121);
}

// The terrain at its 0.05 m and the default terrain.physics_resolution 0.1 m: two heightfield
// files, both loading from disk and in the stock tools; rays see the exact one.
TEST_F(SceneCommandTest, SeparateContactHeightfieldLoadsEverywhere) {
  const fs::path out = Scene("two", Scenario("ci_rock_in_path.yaml"), {});
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  EXPECT_THAT(names, ::testing::UnorderedElementsAre("scene.xml", "terrain.bin",
                                                     "terrain_physics.bin", "scene.json"));
  const nlohmann::json j = nlohmann::json::parse(ReadFileText(out / "scene.json"));
  EXPECT_EQ(j["terrain"]["hfield_cols"], 601);  // 30 m at 0.05 m
  EXPECT_EQ(j["terrain"]["physics_cols"], 301);  // at 0.1 m
  EXPECT_EQ(j["terrain"]["physics_rows"], 121);
  EXPECT_EQ(j["scenario_expanded"]["terrain"]["physics_resolution"], 0.1);
  const std::string bin = ReadFileText(out / "terrain_physics.bin");
  EXPECT_EQ(bin.size(), 8u + 4u * 121 * 301);

  const sim::ModelPtr m = sim::LoadModelFromFile(out / "scene.xml");
  ASSERT_EQ(m->nhfield, 2);
  const sim::DataPtr d = sim::MakeData(m.get());
  mj_forward(m.get(), d.get());
  const scenarios::Scenario s = scenarios::LoadScenario(Scenario("ci_rock_in_path.yaml"));
  const sim::Terrain terrain(s.terrain);
  const mjtNum down[3] = {0, 0, -1};
  int geom = -1;
  const mjtNum on_ground[3] = {5.03, -2.01, 10};
  EXPECT_NEAR(10 - mj_ray(m.get(), d.get(), on_ground, down, nullptr, 1, -1, &geom),
              terrain.GroundHeight(5.03, -2.01), 1e-5);
  EXPECT_EQ(geom, mj_name2id(m.get(), mjOBJ_GEOM, "ground"));

  const RunResult compile = rover::testing::RunTool(
      "mujoco-compile", {(out / "scene.xml").string(), (dir_ / "scene.mjb").string()}, dir_);
  EXPECT_EQ(compile.exit_code, 0) << compile.out << compile.err;
  const RunResult speed =
      rover::testing::RunTool("mujoco-testspeed", {(out / "scene.xml").string(), "200"}, dir_);
  EXPECT_EQ(speed.exit_code, 0) << speed.out << speed.err;
  EXPECT_THAT(speed.out + speed.err, HasSubstr("Steps per second"));
  EXPECT_THAT(speed.out + speed.err, ::testing::Not(HasSubstr("WARNING")));

  // 0: one field for both, as before.
  const fs::path one = Scene("one", Scenario("ci_rock_in_path.yaml"),
                             {"--set", "terrain.physics_resolution=0"});
  EXPECT_FALSE(fs::exists(one / "terrain_physics.bin"));
  EXPECT_EQ(ReadFileText(one / "terrain.bin"), ReadFileText(out / "terrain.bin"));
  // Out of range: exit 2 naming the key.
  const RunResult r = Run({"scene", Scenario("ci_rock_in_path.yaml").string(), "--out",
                           (dir_ / "bad").string(), "--set", "terrain.physics_resolution=-0.1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("terrain.physics_resolution"));
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

}  // namespace
}  // namespace rover::bench
