#include "rover/scenarios/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "rover/sim/terrain.h"

namespace rover::scenarios {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

const fs::path kScenarios = fs::path(ROVER_SOURCE_DIR) / "scenarios";

std::vector<fs::path> ShippedScenarios() {
  std::vector<fs::path> files;
  for (const fs::path& dir : {kScenarios, kScenarios / "ci"}) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".yaml") files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The smallest valid scenario: everything else takes its default.
constexpr const char* kMinimal = "version: 1\nmission: {waypoints: [[10, 0]]}\n";

// The message of the ScenarioError that parsing `yaml` (named t.yaml) throws.
std::string ErrorOf(const std::string& yaml, const std::vector<Setting>& sets = {}) {
  try {
    ParseScenario(yaml, "t.yaml", sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "<no error>";
}

// ---- Shipped files -------------------------------------------------------------------------

TEST(ScenarioFilesTest, EveryShippedScenarioLoadsAndBuildsItsTerrain) {
  const std::vector<fs::path> files = ShippedScenarios();
  std::set<std::string> names;
  for (const fs::path& f : files) names.insert(f.stem().string());
  for (const char* required : {"marscape", "rockyard", "crater", "flat", "ci_flat_straight",
                               "ci_rock_in_path", "ci_bumps", "ci_gap_in_rock_wall", "ci_ledge"}) {
    EXPECT_TRUE(names.count(required)) << required << ".yaml is not shipped";
  }
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    Scenario s;
    try {
      s = LoadScenario(f);
    } catch (const ScenarioError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    EXPECT_EQ(s.name, f.stem().string()) << "a file's name: is its stem";
    EXPECT_FALSE(s.description.empty());
    EXPECT_FALSE(s.mission.waypoints.empty());
    EXPECT_NO_THROW(sim::Terrain terrain(s.terrain));
    if (f.parent_path().filename() == "ci") {
      EXPECT_LE(s.mission.timeout, 60.0) << "a CI scenario must end within 60 s simulated";
    }
  }
}

TEST(ScenarioFilesTest, MarscapeHasTheTableOneFeaturesNearTheStraightPath) {
  const Scenario s = LoadScenario(kScenarios / "marscape.yaml");
  EXPECT_EQ(s.terrain.size_x, 80);
  EXPECT_EQ(s.terrain.size_y, 80);
  EXPECT_EQ(s.terrain.resolution, 0.05);
  EXPECT_EQ(s.rover.start_x, -35);
  EXPECT_EQ(s.rover.start_y, 0);
  EXPECT_EQ(s.rover.start_yaw, 0);
  ASSERT_EQ(s.mission.waypoints.size(), 1u);
  EXPECT_EQ(s.mission.waypoints[0].x, 35);
  EXPECT_EQ(s.mission.waypoints[0].y, 0);
  using T = sim::FeatureType;
  std::map<T, int> count;
  for (const sim::Feature& f : s.terrain.features) ++count[f.type];
  EXPECT_EQ(count[T::kRoughSlope], 1);  // 1 rough hillside
  EXPECT_EQ(count[T::kBumps], 1);       // 2 uneven terrain on level ground
  EXPECT_EQ(count[T::kHill], 1);        // 3 summit of a hill
  EXPECT_EQ(count[T::kCrater], 1);      // 4 crater wall
  ASSERT_EQ(count[T::kRock], 2);        // 5 two large rocks
  const sim::Terrain terrain(s.terrain);
  ASSERT_EQ(terrain.rocks().size(), 2u);
  for (const sim::Rock& r : terrain.rocks()) {
    EXPECT_DOUBLE_EQ(r.height, 0.4572);
    EXPECT_NEAR(r.width, 0.6, 0.06);
    EXPECT_LT(std::abs(r.y), 1.5) << r.name << " is not near the path y = 0";
    EXPECT_GT(r.x, -35);
    EXPECT_LT(r.x, 35);
    EXPECT_NEAR(r.base_z, 0.0, 1e-9) << "level ground under the rocks";
  }
  // Uneven terrain on level ground: the bumps sit where the base is flat.
  EXPECT_FALSE(s.terrain.hills);
}

TEST(ScenarioFilesTest, RockyardAndCraterAreTheirSites) {
  const Scenario yard = LoadScenario(kScenarios / "rockyard.yaml");
  const sim::Terrain yard_terrain(yard.terrain);
  int large = 0;
  for (const sim::Rock& r : yard_terrain.rocks()) large += r.height > yard.rover.obstacle_height;
  EXPECT_GE(large, 5) << "a rock field with several large rocks";
  const Scenario crater = LoadScenario(kScenarios / "crater.yaml");
  const sim::Feature* bowl = nullptr;
  for (const sim::Feature& f : crater.terrain.features) {
    if (f.type == sim::FeatureType::kCrater) bowl = &f;
  }
  ASSERT_NE(bowl, nullptr);
  // The straight line from start to goal crosses the crater.
  EXPECT_LT(std::abs(bowl->center_y - crater.rover.start_y), bowl->radius);
  EXPECT_LT(crater.rover.start_x, bowl->center_x - bowl->radius);
  EXPECT_GT(crater.mission.waypoints.back().x, bowl->center_x + bowl->radius);
}

TEST(ScenarioFilesTest, FormatDocumentationExamplesLoad) {
  std::ifstream in(kScenarios / "FORMAT.md");
  ASSERT_TRUE(in);
  std::string line, block;
  bool inside = false;
  int examples = 0;
  while (std::getline(in, line)) {
    if (!inside && line == "```yaml") {
      inside = true;
      block.clear();
    } else if (inside && line == "```") {
      inside = false;
      ++examples;
      SCOPED_TRACE(block);
      try {
        const Scenario s = ParseScenario(block, "FORMAT.md");
        EXPECT_NO_THROW(sim::Terrain terrain(s.terrain));
      } catch (const ScenarioError& e) {
        ADD_FAILURE() << e.what();
      }
    } else if (inside) {
      block += line + "\n";
    }
  }
  EXPECT_GE(examples, 2);
}

// ---- Errors: exact place, key and message --------------------------------------------------

TEST(ScenarioErrorTest, UnknownKeysAtEveryDepth) {
  EXPECT_EQ(ErrorOf("version: 1\nnmae: x\nmission: {waypoints: [[1, 0]]}\n"),
            "t.yaml:2:1: nmae: expected one of version, name, description, seed, terrain, "
            "rover, mission, lidar, localization, map, pta, controller, gestalt, found unknown "
            "key 'nmae' (did you mean 'name'?)");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover:\n  start: [0, 0, 0]\n  limts: {}\n"),
            "t.yaml:5:3: rover.limts: expected one of start, max_speed, limits, found unknown "
            "key 'limts' (did you mean 'limits'?)");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover:\n  limits:\n    roll: 20\n    yaw: 5\n"),
            "t.yaml:6:5: rover.limits.yaw: expected one of roll, pitch, obstacle_height, found "
            "unknown key 'yaw'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n    - {type: rock, center: [0, 1], size: [1, 1, 1]}\n"
                    "    - {type: hill, center: [0, 0], radius: 2, height: 1, depth: 3}\n"),
            "t.yaml:6:58: terrain.features.1.depth: expected one of type, name, center, radius, "
            "height (the keys of a hill), found unknown key 'depth'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "map: {cell_size: 0.2, kappa: 1}\n"),
            "t.yaml:3:23: map.kappa: expected one of cell_size, K, omega, roll_limit, "
            "pitch_limit, eta, delta, alpha, psi, residual_scale, singular_tolerance, "
            "forget_time_constant (the parameters of map), found unknown key 'kappa'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain: {base: {type: flat, amplitude: 1}}\n"),
            "t.yaml:3:30: terrain.base.amplitude: expected one of type (the keys of a flat "
            "base), found unknown key 'amplitude'");
}

// terrain.wheel_contact: unset unless given (and then absent from the expansion, so default
// runs keep their run.json), `analytic` or `mujoco` kept through the expansion, anything else
// an error naming the choices.
// An alias inside its own anchor is a cycle, and aliases of aliases multiply ("billion
// laughs": 9 levels of 9 make 387 million values from 500 bytes). Both are bad input named by
// place, in the file and in a --set, not a stack overflow or an out-of-memory kill; an alias used
// as YAML means it still works.
TEST(ScenarioErrorTest, AliasCyclesAndAliasBombsAreErrorsNamingThePlace) {
  const std::string cycle = "version: 1\nmission: &m {waypoints: [[10, 0]], goal_radius: *m}\n";
  EXPECT_THAT(ErrorOf(cycle), AllOf(HasSubstr("t.yaml:2:"), HasSubstr("nested at most 64 deep")));
  EXPECT_THAT(ErrorOf(kMinimal, {{"mission", "&m {goal_radius: *m}"}}),
              AllOf(HasSubstr("--set mission="), HasSubstr("nested at most 64 deep")));
  std::string bomb = std::string(kMinimal) + "lol: &a [x, x, x, x, x, x, x, x, x]\n";
  for (char level = 'b'; level <= 'i'; ++level) {
    const char prev = static_cast<char>(level - 1);
    bomb += std::string(1, level) + ": &" + level + " [";
    for (int k = 0; k < 9; ++k) bomb += std::string(k ? ", *" : "*") + prev;
    bomb += "]\n";
  }
  EXPECT_THAT(ErrorOf(bomb), AllOf(HasSubstr("t.yaml:"), HasSubstr("values with aliases expanded")));
  EXPECT_THAT(ErrorOf(kMinimal, {{"terrain.features", bomb.substr(std::string(kMinimal).size())}}),
              HasSubstr("values with aliases expanded"));
  const Scenario s = ParseScenario(
      "version: 1\nmission: {waypoints: &w [[10, 0]]}\nrover: {start: [0, 0, 0]}\n", "t.yaml");
  EXPECT_EQ(s.mission.waypoints.size(), 1u);
}

// Sizes known from the file alone, checked against the memory limit before anything is built:
// an in-range rock field of millions of rocks (placed for minutes, then more memory than the
// machine), and an 8,000 m terrain at 1 m (64e6 samples, but 1.6e9 map cells of 0.2 m).
TEST(ScenarioErrorTest, WorldsBeyondTheMemoryLimitAreErrorsSayingWhatAndTheLimit) {
  EXPECT_THAT(
      ErrorOf(kMinimal,
              {{"terrain.size", "[400, 400]"},
               {"terrain.resolution", "0.1"},
               {"terrain.features", "[{type: rock_field, center: [0, 0], radius: 199, k: 0.5, "
                                    "min_diameter: 0.02, max_diameter: 0.05}]"}}),
      AllOf(HasSubstr("--set terrain.features="), HasSubstr("rocks, about"),
            HasSubstr("of memory one input may take")));
  EXPECT_THAT(ErrorOf(std::string(kMinimal) + "terrain: {size: [8000, 8000], resolution: 1}\n"),
              AllOf(HasSubstr("t.yaml:3:"), HasSubstr("terrain.size: expected what fits in the "),
                    HasSubstr("64000000 heightfield samples and 1600000000 map cells of 0.2 m")));
  // The shipped scenarios are far below it.
  const Scenario yard = LoadScenario(fs::path(ROVER_SOURCE_DIR) / "scenarios" / "rockyard.yaml");
  EXPECT_LT(sim::MostRocksOfField(yard.terrain.features[0]), 2000);
}

// yaml-cpp 0.7's LoadAll reads a tag or an anchor before a stray ',' as one empty document
// after another without end (a hang, found by fuzz_scenario): two documents at most are read.
TEST(ScenarioErrorTest, TagBeforeAStrayCommaIsASecondDocumentNotAHang) {
  EXPECT_THAT(ErrorOf("!versio ngoal}\n,"), HasSubstr("expected one YAML document, found a second"));
  EXPECT_THAT(ErrorOf("&a ,\n"), HasSubstr("t.yaml:1:"));
  EXPECT_THAT(ErrorOf(kMinimal, {{"mission.goal_radius", "!a ,"}}),
              HasSubstr("mission.goal_radius: expected one YAML value, found several"));
}

// A byte that is not UTF-8 in a string (found by fuzz_scenario) was kept, and the run ended in
// exit 3 when run.json's expanded scenario was written: it is bad input at its place.
TEST(ScenarioErrorTest, TextThatIsNotUtf8IsAnErrorAtItsPlace) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "description: \"caf\xe9\"\n"),
            "t.yaml:3:18: expected text in UTF-8, found a byte that is not");
  EXPECT_THAT(ErrorOf(kMinimal, {{"description", "\xc0\xaf"}}),
              HasSubstr("--set description=\xc0\xaf: expected text in UTF-8"));
  EXPECT_THAT(ErrorOf(std::string(kMinimal) + "description: \"\xed\xa0\x80\"\n"),  // surrogate
              HasSubstr("t.yaml:3:15: expected text in UTF-8"));
  const Scenario s = ParseScenario(
      std::string(kMinimal) + "description: \"caf\xc3\xa9 \xf0\x9f\xaa\xa8\"\n", "t.yaml");
  EXPECT_EQ(s.description, "caf\xc3\xa9 \xf0\x9f\xaa\xa8");
  EXPECT_NO_THROW(ExpandedJson(s).dump());
}

TEST(ScenarioTest, WheelContactIsOptionalAndRoundTrips) {
  EXPECT_FALSE(ParseScenario(kMinimal, "t.yaml").wheel_contact.has_value());
  EXPECT_FALSE(
      ExpandedJson(ParseScenario(kMinimal, "t.yaml"))["terrain"].contains("wheel_contact"));
  for (const char* value : {"analytic", "mujoco"}) {
    const Scenario s = ParseScenario(kMinimal, "t.yaml", {{"terrain.wheel_contact", value}});
    ASSERT_TRUE(s.wheel_contact.has_value());
    EXPECT_EQ(*s.wheel_contact, std::string(value) == "analytic");
    EXPECT_EQ(ExpandedJson(s)["terrain"]["wheel_contact"], value);
    const Scenario again = ParseScenario(ExpandedYaml(s), "t.yaml");
    EXPECT_EQ(again.wheel_contact, s.wheel_contact);
  }
  EXPECT_THAT(ErrorOf(kMinimal, {{"terrain.wheel_contact", "fast"}}),
              HasSubstr("terrain.wheel_contact: expected one of mujoco, analytic, found 'fast'"));
}

TEST(ScenarioErrorTest, WrongTypes) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  resolution: [0.05]\n"),
            "t.yaml:4:15: terrain.resolution: expected a number in [0.001, 1] (m), found a list "
            "of 1 item");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover: {start: [0, zero, 0]}\n"),
            "t.yaml:3:20: rover.start.1: expected a finite number (m), found 'zero'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover: {start: [0, 0]}\n"),
            "t.yaml:3:16: rover.start: expected a list [x, y, yaw] of numbers, found a list of "
            "2 items");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "lidar: {rate_hz: \"10\"}\n"),
            "t.yaml:3:18: lidar.rate_hz: expected a number in [5, 20] (Hz), found the string "
            "\"10\"");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "name: 12\n"),
            "t.yaml:3:7: name: expected a name of 1 to 64 letters, digits, '_', '-' or '.', "
            "found 12");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "seed: -3\n"),
            "t.yaml:3:7: seed: expected an integer in [0, 18446744073709551615], found -3");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain: {features: {type: hill}}\n"),
            "t.yaml:3:21: terrain.features: expected a list of features, found a mapping");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "map: {K: 1.5}\n"),
            "t.yaml:3:10: map.K: expected an integer in [1, 16] (cells), found 1.5");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "controller: 3\n"),
            "t.yaml:3:13: controller: expected a mapping with keys kappa, v_min, v_max, "
            "r_stop, a_brake, a_accel, margin, footprint_quantile, replan_period, "
            "lookahead_min, lookahead_gain, clearance, unknown_speed, block_horizon, "
            "max_lateral_accel, min_blocked_neighbours, recovery_wait, recovery_attempts, "
            "recovery_distance, recovery_speed, recovery_turn_rate, recovery_progress (the "
            "parameters of controller), found "
            "3");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "mission:\n"),
            "t.yaml:3:1: mission: expected each key once, found a second 'mission' (the first "
            "is on line 2)");
}

TEST(ScenarioErrorTest, OutOfRange) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  resolution: -0.05\n"),
            "t.yaml:4:15: terrain.resolution: expected a number in [0.001, 1] (m), found -0.05");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover: {limits: {roll: 95}}\n"),
            "t.yaml:3:24: rover.limits.roll: expected a number in (0, 90] (deg), found 95");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "lidar: {range_noise: .inf}\n"),
            "t.yaml:3:22: lidar.range_noise: expected a number in [0, 1] (m), found .inf");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "map: {K: 0}\n"),
            "t.yaml:3:10: map.K: expected an integer in [1, 16] (cells), found 0");
  EXPECT_EQ(ErrorOf("version: 1\nmission: {waypoints: [[10, 0], [41, 0]]}\n"),
            "t.yaml:2:32: mission.waypoints.1: expected a point inside the terrain (|x| <= 40, "
            "|y| <= 40 m), found [41, 0]");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain: {size: [80, 80.01]}\n"),
            "t.yaml:3:17: terrain.size: expected a multiple of terrain.resolution = 0.05 m on "
            "each axis, at least 2 samples, found [80, 80.01]");
  // Limits between keys: the rover's top speed bounds the controller's.
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "rover: {max_speed: 2}\ncontroller: {v_max: 2.5}\n"),
            "t.yaml:4:21: controller.v_max: expected a number in (0, 2] (m/s, at most "
            "rover.max_speed), found 2.5");
  // ...and a struct's own Validate(), at the key, or at the section when it is a default.
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "map: {K: 2, alpha: 0.03}\n"),
            "t.yaml:3:20: map.alpha: expected 0.04 <= alpha <= 1, found 0.03");
  EXPECT_THAT(ErrorOf(std::string(kMinimal) + "map: {cell_size: 0.05}\n"),
              HasSubstr("t.yaml:3:6: map.omega: expected 0 <= omega < cell_size^2 / 12 = "));
  EXPECT_THAT(ErrorOf(std::string(kMinimal) + "map: {cell_size: 0.05}\n"),
              HasSubstr(", found 0.0008 (the default)"));
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "controller: {v_min: 3}\n"),
            "t.yaml:3:21: controller.v_min: expected v_min < v_max = 3 m/s, found 3");
}

TEST(ScenarioErrorTest, BadFeatures) {
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n    - type: mountain\n      center: [0, 0]\n"),
            "t.yaml:5:13: terrain.features.0.type: expected one of hill, crater, bumps, "
            "rough_slope, step, rock, rock_field, found 'mountain'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  features:\n    - center: [0, 0]\n"),
            "t.yaml:5:7: terrain.features.0.type: expected one of hill, crater, bumps, "
            "rough_slope, step, rock, rock_field (required), found no such key");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  features:\n    - [hill]\n"),
            "t.yaml:5:7: terrain.features.0: expected a feature mapping {type: ..., center: "
            "[x, y], ...}, found a list of 1 item");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n"
                    "    - {type: rock, name: a, center: [0, 0], size: [1, 1, 1]}\n"
                    "    - {type: rock, name: a, center: [2, 0], size: [1, 1, 1]}\n"),
            "t.yaml:6:26: terrain.features.1.name: expected a name no other feature has "
            "(names label regions in results), found 'a', the name of terrain.features.0");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n"
                    "    - {type: bumps, center: [0, 0], size: [2, 3], height: 0.1,\n"
                    "       wavelength: 2.5}\n"),
            "t.yaml:6:20: terrain.features.0.wavelength: expected a number in (0, 2] (m, at "
            "most the shorter side of size), found 2.5");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n"
                    "    - {type: rock, name: bad/name, center: [0, 0], size: [1, 1, 1]}\n"),
            "t.yaml:5:26: terrain.features.0.name: expected a name of 1 to 64 letters, digits, "
            "'_', '-' or '.', found 'bad/name'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                    "terrain:\n  features:\n"
                    "    - {type: rock, center: [0, 0], size: [1, 1, 1], shape: egg}\n"),
            "t.yaml:5:60: terrain.features.0.shape: expected one of box, ellipsoid, found 'egg'");
}

TEST(ScenarioErrorTest, MissingRequiredKeys) {
  EXPECT_EQ(ErrorOf("name: x\nmission: {waypoints: [[1, 0]]}\n"),
            "t.yaml:1:1: version: expected version: 1, the format version (required), found no "
            "such key");
  EXPECT_EQ(ErrorOf("version: 1\nname: x\n"),
            "t.yaml:1:1: mission: expected a mapping with waypoints (required), found no such "
            "key");
  EXPECT_EQ(ErrorOf("version: 1\nmission:\n  goal_radius: 2\n"),
            "t.yaml:3:3: mission.waypoints: expected a non-empty list of [x, y] points (m) "
            "(required), found no such key");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  features:\n"
                                            "    - {type: hill, center: [0, 0], height: 1}\n"),
            "t.yaml:5:7: terrain.features.0.radius: expected a number in (0, 10000] (m) "
            "(required), found no such key");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain:\n  features:\n"
                                            "    - type: hill\n      radius: 1\n      height: 1\n"),
            "t.yaml:5:7: terrain.features.0.center: expected a list [x, y] of finite numbers "
            "(m) (required), found no such key");
}

TEST(ScenarioErrorTest, BadVersion) {
  EXPECT_EQ(ErrorOf("version: 2\nmission: {waypoints: [[1, 0]]}\nsomething_new: 1\n"),
            "t.yaml:1:10: version: expected 1 (the only format version this build reads), "
            "found 2");
  EXPECT_EQ(ErrorOf("version: \"1\"\nmission: {waypoints: [[1, 0]]}\n"),
            "t.yaml:1:10: version: expected 1 (the only format version this build reads), "
            "found the string \"1\"");
  EXPECT_EQ(ErrorOf("version:\nmission: {waypoints: [[1, 0]]}\n"),
            "t.yaml:1:1: version: expected 1 (the only format version this build reads), "
            "found nothing");
}

TEST(ScenarioErrorTest, MalformedYaml) {
  EXPECT_EQ(ErrorOf("version: 1\nmission: {waypoints: [[1, 0]]\nrover: {}\n"),
            "t.yaml:3:1: expected valid YAML, found a syntax error (end of map flow not found)");
  EXPECT_EQ(ErrorOf("version: 1\n\tname: x\n"),
            "t.yaml:2:1: expected valid YAML, found a syntax error (illegal tab when looking "
            "for indentation)");
  EXPECT_EQ(ErrorOf(""),
            "t.yaml:1:1: expected a scenario (a mapping starting with version: 1), found an "
            "empty document");
  EXPECT_EQ(ErrorOf("- version: 1\n"),
            "t.yaml:1:1: expected a scenario (a mapping starting with version: 1), found a "
            "list of 1 item");
  EXPECT_EQ(ErrorOf("version: 1\n---\nversion: 1\n"),
            "t.yaml:3:1: expected one YAML document, found a second one");
}

TEST(ScenarioErrorTest, BadSetKeysAndValues) {
  EXPECT_EQ(ErrorOf(kMinimal, {{"lidar.rnage_noise", "0"}}),
            "--set lidar.rnage_noise=0: lidar.rnage_noise: expected one of model, rate_hz, "
            "max_range, range_noise, found unknown key 'rnage_noise' (did you mean "
            "'range_noise'?)");
  EXPECT_EQ(ErrorOf(kMinimal, {{"bogus", "1"}}),
            "--set bogus=1: bogus: expected one of version, name, description, seed, terrain, "
            "rover, mission, lidar, localization, map, pta, controller, gestalt, found unknown "
            "key 'bogus'");
  EXPECT_EQ(ErrorOf(kMinimal, {{"lidar.range_noise", "abc"}}),
            "--set lidar.range_noise=abc: lidar.range_noise: expected a number in [0, 1] (m), "
            "found 'abc'");
  EXPECT_EQ(ErrorOf(kMinimal, {{"rover.start", "[0, 0, x]"}}),
            "--set rover.start=[0, 0, x]: rover.start.2: expected a number in [-360, 360] "
            "(deg), found 'x'");
  EXPECT_EQ(ErrorOf(kMinimal, {{"rover.start", "[0, 0"}}),
            "--set rover.start=[0, 0: rover.start: expected a YAML value (a number, text, "
            "[list] or {mapping}), found invalid YAML (end of sequence flow not found)");
  EXPECT_EQ(ErrorOf(kMinimal, {{"terrain.features.0.height", "1"}}),
            "--set terrain.features.0.height=1: terrain.features.0: expected an index into a "
            "list, found no list at 'terrain.features'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain: {features: []}\n",
                    {{"terrain.features.0.height", "1"}}),
            "--set terrain.features.0.height=1: terrain.features.0: expected an item of a "
            "list, which is empty, found '0'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) +
                        "terrain:\n  features:\n    - {type: hill, center: [0, 0], radius: 2, "
                        "height: 1}\n",
                    {{"terrain.features.3.height", "1"}}),
            "--set terrain.features.3.height=1: terrain.features.3: expected an index 0..0 or "
            "the name of an item of 'terrain.features', found '3'");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "seed: 3\n", {{"seed.x", "1"}}),
            "--set seed.x=1: seed.x: expected a key inside a mapping or a list, found 'seed' "
            "holds a single value");
  // Where the file leaves the key out, the new mapping is not what the key takes.
  EXPECT_EQ(ErrorOf(kMinimal, {{"seed.x", "1"}}),
            "--set seed.x=1: seed: expected an integer in [0, 18446744073709551615], found a "
            "mapping");
  EXPECT_EQ(ErrorOf(kMinimal, {{"", "1"}}),
            "--set =1: expected KEY=VALUE with a dotted key such as lidar.range_noise, found "
            "the key ''");
  EXPECT_EQ(ErrorOf(kMinimal, {{"terrain.base.amplitude", "2"}}),
            "--set terrain.base.amplitude=2: terrain.base.type: expected one of flat, hills, "
            "dem (required), found no such key");
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "terrain: {base: {type: flat}}\n",
                    {{"terrain.base.amplitude", "2"}}),
            "--set terrain.base.amplitude=2: terrain.base.amplitude: expected one of type (the "
            "keys of a flat base), found unknown key 'amplitude'");
  EXPECT_EQ(ErrorOf(kMinimal, {{"version", "2"}}),
            "--set version=2: version: expected 1 (the only format version this build reads), "
            "found 2");
}

TEST(ScenarioErrorTest, CarriesItsPlaceAndKey) {
  try {
    ParseScenario(std::string(kMinimal) + "rover: {limits: {roll: 95}}\n", "dir/x.yaml");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.source(), "dir/x.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 24);
    EXPECT_EQ(e.key(), "rover.limits.roll");
    const InputError& as_input_error = e;  // exit code 2 wherever InputError is caught
    EXPECT_THAT(as_input_error.what(), HasSubstr("dir/x.yaml:3:24"));
  }
}

TEST(ScenarioErrorTest, FileThatCannotBeReadNamesIt) {
  const fs::path missing = fs::temp_directory_path() / "rover_no_such_scenario.yaml";
  try {
    LoadScenario(missing);
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              missing.string() + ": expected a readable scenario file (YAML), found no such file");
  }
  try {
    LoadScenario(kScenarios);
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("found a directory"));
  }
}

// ---- Defaults --------------------------------------------------------------------------------

TEST(ScenarioDefaultsTest, OmittedKeysTakeTheDocumentedDefaults) {
  const Scenario s = ParseScenario(kMinimal, "some/dir/my_test.yaml");
  EXPECT_EQ(s.version, 1);
  EXPECT_EQ(s.name, "my_test");  // the file's stem
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.terrain.seed, 7u);
  EXPECT_EQ(s.terrain.size_x, 80);
  EXPECT_EQ(s.terrain.size_y, 80);
  EXPECT_EQ(s.terrain.resolution, 0.05);
  EXPECT_FALSE(s.terrain.hills);
  EXPECT_TRUE(s.terrain.features.empty());
  EXPECT_EQ(s.rover.start_x, 0);
  EXPECT_EQ(s.rover.start_y, 0);
  EXPECT_EQ(s.rover.start_yaw, 0);
  EXPECT_EQ(s.rover.max_speed, 3.0);
  EXPECT_DOUBLE_EQ(s.rover.roll_limit, 30 * kDeg);
  EXPECT_DOUBLE_EQ(s.rover.pitch_limit, 30 * kDeg);
  EXPECT_EQ(s.rover.obstacle_height, 0.3);
  EXPECT_EQ(s.mission.goal_radius, 1.5);
  EXPECT_EQ(s.mission.timeout, 120);
  EXPECT_EQ(s.lidar.model, LidarModel::kHdl32e);
  EXPECT_EQ(s.lidar.rate_hz, 10);
  EXPECT_EQ(s.lidar.max_range, 70);
  EXPECT_EQ(s.lidar.range_noise, 0.02);
  // The true pose unless told otherwise.
  EXPECT_FALSE(s.localization.active());
  EXPECT_EQ(s.localization.position_drift, 0);
  EXPECT_EQ(s.localization.heading_drift, 0);
  EXPECT_EQ(s.localization.position_noise, 0);
  EXPECT_EQ(s.localization.attitude_noise, 0);
  // map and pta: core's defaults (the paper's), with the limits taken from the rover.
  const RoughnessParams map;
  EXPECT_EQ(s.map.cell_size, map.cell_size);
  EXPECT_EQ(s.map.K, map.K);
  EXPECT_EQ(s.map.omega, map.omega);
  EXPECT_DOUBLE_EQ(s.map.roll_limit, map.roll_limit);
  EXPECT_DOUBLE_EQ(s.map.pitch_limit, map.pitch_limit);
  EXPECT_EQ(s.map.delta, map.delta);
  EXPECT_EQ(s.map.alpha, map.alpha);
  EXPECT_EQ(s.map.psi, map.psi);
  EXPECT_EQ(s.map.eta, map.eta);
  const PtaParams pta;
  EXPECT_EQ(s.pta.cell_size, pta.cell_size);
  EXPECT_EQ(s.pta.delta, pta.delta);
  EXPECT_EQ(s.pta.alpha, pta.alpha);
  EXPECT_EQ(s.pta.sigma0, pta.sigma0);
  EXPECT_EQ(s.pta.b, pta.b);
  EXPECT_EQ(s.pta.M, pta.M);
  EXPECT_DOUBLE_EQ(s.pta.scan_period, 0.1);
  // docs/algorithms.md §9.
  EXPECT_EQ(s.controller.kappa, 1.0);
  EXPECT_EQ(s.controller.v_min, 0.2);
  EXPECT_EQ(s.controller.v_max, 3.0);
  EXPECT_EQ(s.controller.r_stop, 0.9);
  EXPECT_GT(s.controller.a_brake, 0);
  EXPECT_GT(s.controller.a_accel, 0);
  EXPECT_GE(s.controller.margin, 0);
}

TEST(ScenarioLocalizationTest, ReadsDegreesAndChecksRanges) {
  const Scenario s = ParseScenario(
      std::string(kMinimal) + "localization: {position_drift: 0.01, heading_drift: 0.5,\n"
                              "               position_noise: 0.05, attitude_noise: 2}\n",
      "t.yaml");
  EXPECT_TRUE(s.localization.active());
  EXPECT_EQ(s.localization.position_drift, 0.01);
  EXPECT_DOUBLE_EQ(s.localization.heading_drift, 0.5 * kDeg);
  EXPECT_EQ(s.localization.position_noise, 0.05);
  EXPECT_DOUBLE_EQ(s.localization.attitude_noise, 2 * kDeg);
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "localization: {attitude_noise: 11}\n"),
            "t.yaml:3:32: localization.attitude_noise: expected a number in [0, 10] (deg), "
            "found 11");
  EXPECT_EQ(ErrorOf(kMinimal, {{"localization.position_drift", "-0.1"}}),
            "--set localization.position_drift=-0.1: localization.position_drift: expected a "
            "number in [0, 0.5] (m per m), found -0.1");
  EXPECT_THAT(ErrorOf(std::string(kMinimal) + "localization: {drift: 1}\n"),
              HasSubstr("localization.drift"));
}

TEST(ScenarioDefaultsTest, DerivedDefaultsFollowTheKeysTheyDependOn) {
  const Scenario s = ParseScenario(
      std::string(kMinimal) +
          "rover: {max_speed: 2, limits: {roll: 20, pitch: 25, obstacle_height: 0.25}}\n"
          "lidar: {rate_hz: 20}\nmap: {cell_size: 0.25}\n",
      "t.yaml");
  EXPECT_DOUBLE_EQ(s.map.roll_limit, 20 * kDeg);
  EXPECT_DOUBLE_EQ(s.map.pitch_limit, 25 * kDeg);
  EXPECT_EQ(s.map.delta, 0.25);
  EXPECT_EQ(s.pta.delta, 0.25);
  EXPECT_EQ(s.pta.cell_size, 0.25);
  EXPECT_EQ(s.pta.scan_period, 1.0 / 20);
  EXPECT_EQ(s.controller.v_max, 2.0);
  // Given explicitly, they stand.
  const Scenario t =
      ParseScenario(std::string(kMinimal) +
                        "rover: {limits: {obstacle_height: 0.25}}\n"
                        "map: {delta: 0.4, cell_size: 0.3}\npta: {delta: 0.2, cell_size: 0.3}\n"
                        "controller: {v_max: 1.5}\n",
                    "t.yaml");
  EXPECT_EQ(t.map.delta, 0.4);
  EXPECT_EQ(t.pta.delta, 0.2);
  EXPECT_EQ(t.pta.cell_size, 0.3);
  EXPECT_EQ(t.controller.v_max, 1.5);
  // Every map's speed cells, the truth and the pictures share one grid: a PTA of another cell
  // size is refused at its key.
  try {
    ParseScenario(std::string(kMinimal) + "pta: {cell_size: 0.3}\n", "u.yaml");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("u.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("pta.cell_size: expected 0.2 (map.cell_size"));
  }
}

TEST(ScenarioDefaultsTest, FeatureDefaults) {
  const Scenario s = ParseScenario(std::string(kMinimal) + R"(terrain:
  base: {type: hills}
  features:
    - {type: crater, center: [1, 2], radius: 3, depth: 1}
    - {type: rock, center: [0, 0], size: [0.5, 0.4, 0.3]}
    - {type: rock_field, center: [5, 5], radius: 4, k: 0.05}
    - {type: step, center: [-5, 5], size: [2, 1], height: 0.2}
)",
                                   "t.yaml");
  EXPECT_TRUE(s.terrain.hills);
  EXPECT_EQ(s.terrain.hills_amplitude, 1.0);
  EXPECT_EQ(s.terrain.hills_wavelength, 25.0);
  ASSERT_EQ(s.terrain.features.size(), 4u);
  EXPECT_EQ(s.terrain.features[0].name, "crater_0");
  EXPECT_EQ(s.terrain.features[0].rim_height, 0.0);
  EXPECT_EQ(s.terrain.features[1].name, "rock_1");
  EXPECT_EQ(s.terrain.features[1].yaw_deg, 0.0);
  EXPECT_EQ(s.terrain.features[1].shape, sim::RockShape::kBox);
  EXPECT_EQ(s.terrain.features[1].height, 0.3);
  EXPECT_EQ(s.terrain.features[2].min_diameter, 0.1);
  EXPECT_EQ(s.terrain.features[2].max_diameter, 1.0);
  EXPECT_EQ(s.terrain.features[3].yaw_deg, 0.0);
}

TEST(ScenarioDefaultsTest, NullSectionsAreEmpty) {
  const Scenario s =
      ParseScenario(std::string(kMinimal) + "controller:\nmap:\nlidar: {}\n", "t.yaml");
  EXPECT_EQ(s.controller.kappa, 1.0);
  EXPECT_EQ(s.lidar.rate_hz, 10);
}

// ---- --set and --seed ------------------------------------------------------------------------

TEST(ScenarioSetTest, OverridesAnyKeyByItsDottedPath) {
  const fs::path file = kScenarios / "marscape.yaml";
  const Scenario base = LoadScenario(file);
  const Scenario s = LoadScenario(file, {{"lidar.range_noise", "0"},
                                         {"rover.start", "[0,0,90]"},
                                         {"terrain.features.2.height", "0.3"},
                                         {"terrain.features.rock_b.yaw", "45"},
                                         {"controller.kappa", "2"},
                                         {"map.K", "2"},
                                         {"mission.waypoints", "[[10, 5], [30, -5]]"},
                                         {"name", "marscape_variant"}});
  EXPECT_EQ(s.lidar.range_noise, 0.0);
  EXPECT_EQ(s.rover.start_x, 0.0);
  EXPECT_EQ(s.rover.start_y, 0.0);
  EXPECT_DOUBLE_EQ(s.rover.start_yaw, std::numbers::pi / 2);
  EXPECT_EQ(s.terrain.features[2].height, 0.3);
  EXPECT_EQ(s.terrain.features[5].name, "rock_b");
  EXPECT_EQ(s.terrain.features[5].yaw_deg, 45.0);
  EXPECT_EQ(s.controller.kappa, 2.0);
  EXPECT_EQ(s.map.K, 2);
  ASSERT_EQ(s.mission.waypoints.size(), 2u);
  EXPECT_EQ(s.mission.waypoints[1].x, 30);
  EXPECT_EQ(s.name, "marscape_variant");
  // Nothing else moved.
  Scenario expected = base;
  expected.lidar.range_noise = 0;
  expected.rover.start_x = 0;
  expected.rover.start_yaw = s.rover.start_yaw;
  expected.terrain.features[2].height = 0.3;
  expected.terrain.features[5].yaw_deg = 45;
  expected.controller.kappa = 2;
  expected.map.K = 2;
  expected.mission.waypoints = s.mission.waypoints;
  expected.name = s.name;
  EXPECT_TRUE(s == expected);
}

TEST(ScenarioSetTest, LaterSetsWinAndSeedOverrideWinsOverAll) {
  const Scenario s =
      ParseScenario(std::string(kMinimal) + "seed: 3\n", "t.yaml",
                    {{"seed", "5"}, {"lidar.rate_hz", "5"}, {"lidar.rate_hz", "20"}}, uint64_t{11});
  EXPECT_EQ(s.seed, 11u);
  EXPECT_EQ(s.terrain.seed, 11u);
  EXPECT_EQ(s.lidar.rate_hz, 20);
  EXPECT_EQ(ParseScenario(std::string(kMinimal) + "seed: 3\n", "t.yaml", {{"seed", "5"}}).seed, 5u);
}

TEST(ScenarioSetTest, CanAddKeysAndSectionsTheFileLeavesOut) {
  const Scenario s = ParseScenario(
      kMinimal, "t.yaml",
      {{"terrain.features", "[{type: rock, name: r, center: [1, 1], size: [1, 1, 1]}]"},
       {"terrain.base", "{type: hills, amplitude: 0.5}"},
       {"pta.M", "4"}});
  ASSERT_EQ(s.terrain.features.size(), 1u);
  EXPECT_EQ(s.terrain.features[0].name, "r");
  EXPECT_TRUE(s.terrain.hills);
  EXPECT_EQ(s.terrain.hills_amplitude, 0.5);
  EXPECT_EQ(s.pta.M, 4);
}

// ---- Expansion -------------------------------------------------------------------------------

// Every feature type and non-default values everywhere.
constexpr const char* kEverything = R"(version: 1
name: everything
description: "all \"keys\": set"
seed: 18446744073709551615
terrain:
  size: [30.5, 20]
  resolution: 0.025
  base: {type: hills, amplitude: 0.3, wavelength: 12.5}
  features:
    - {type: hill, name: h, center: [1.1, 2.2], radius: 3.3, height: 0.7}
    - {type: crater, name: c, center: [-5, 4], radius: 2, depth: 0.3, rim_height: 0.1}
    - {type: bumps, name: b, center: [3, -4], size: [2, 3], height: 0.15, wavelength: 0.6}
    - {type: rough_slope, name: s, center: [-8, -5], size: [4, 3], slope: 17.3, roughness: 0.04, yaw: 33.3}
    - {type: step, name: l, center: [8, 6], size: [2, 1.5], height: -0.35, yaw: 17}
    - {type: rock, name: r, center: [0.1, 0.7], size: [0.6, 0.5, 0.4572], yaw: -12.7, shape: ellipsoid}
    - {type: rock_field, name: f, center: [10, -6], radius: 3, k: 0.07, min_diameter: 0.15, max_diameter: 0.7}
rover:
  start: [-12.3, 1.7, 37.1]
  max_speed: 2.2
  limits: {roll: 27.3, pitch: 21.9, obstacle_height: 0.27}
mission:
  waypoints: [[12, 0], [13.1, -7.7]]
  goal_radius: 0.8
  timeout: 33.3
lidar: {model: hdl32e, rate_hz: 7.3, max_range: 55.5, range_noise: 0.013}
localization: {position_drift: 0.013, heading_drift: 0.37, position_noise: 0.021,
               attitude_noise: 0.7}
map: {cell_size: 0.15, K: 2, omega: 0.0007, eta: 3.3, alpha: 0.7, psi: 2.5,
      residual_scale: 2.5, singular_tolerance: 1e-8, forget_time_constant: 3.3}
pta: {delta: 0.21, alpha: 0.07, sigma0: 0.011, b: 0.003, M: 7}
controller: {kappa: 1.7, v_min: 0.3, v_max: 2.1, r_stop: 0.85, a_brake: 1.3, a_accel: 0.7,
             margin: 0.4, footprint_quantile: 0.1, replan_period: 0.25, lookahead_min: 1.3,
             lookahead_gain: 0.35, clearance: 0.15, unknown_speed: 0.4, block_horizon: 3.5,
             max_lateral_accel: 1.1, min_blocked_neighbours: 2}
)";

void ExpectRoundTrip(const Scenario& s) {
  const nlohmann::json expanded = ExpandedJson(s);
  // As JSON (JSON is YAML) ...
  const Scenario from_json = ParseScenario(expanded.dump(2), s.name + ".json");
  EXPECT_TRUE(from_json == s) << expanded.dump(2);
  EXPECT_EQ(ExpandedJson(from_json), expanded);
  // ... and as YAML.
  const std::string yaml = ExpandedYaml(s);
  const Scenario from_yaml = ParseScenario(yaml, s.name + ".yaml");
  EXPECT_TRUE(from_yaml == s) << yaml;
  EXPECT_EQ(ExpandedJson(from_yaml), expanded);
}

TEST(ScenarioExpandTest, ExpandedScenarioLoadsBackIdentical) {
  for (const fs::path& f : ShippedScenarios()) {
    SCOPED_TRACE(f.string());
    ExpectRoundTrip(LoadScenario(f));
  }
  ExpectRoundTrip(ParseScenario(kEverything, "everything.yaml"));
  ExpectRoundTrip(ParseScenario(kMinimal, "minimal.yaml", {{"rover.start", "[1, 2, -179.9]"}}));
}

TEST(ScenarioExpandTest, ExpandedScenarioHasEveryKey) {
  const nlohmann::json j = ExpandedJson(ParseScenario(kEverything, "everything.yaml"));
  for (const char* key : {"version", "name", "description", "seed", "terrain", "rover", "mission",
                          "lidar", "map", "pta", "controller"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["seed"].get<uint64_t>(), 18446744073709551615u);
  EXPECT_EQ(j["description"], "all \"keys\": set");
  EXPECT_EQ(j["terrain"]["base"],
            nlohmann::json({{"type", "hills"}, {"amplitude", 0.3}, {"wavelength", 12.5}}));
  EXPECT_EQ(j["terrain"]["features"].size(), 7u);
  EXPECT_EQ(j["terrain"]["features"][5], nlohmann::json({{"type", "rock"},
                                                         {"name", "r"},
                                                         {"center", {0.1, 0.7}},
                                                         {"size", {0.6, 0.5, 0.4572}},
                                                         {"yaw", -12.7},
                                                         {"shape", "ellipsoid"}}));
  EXPECT_EQ(j["rover"]["start"], nlohmann::json({-12.3, 1.7, 37.1}));  // degrees in files
  EXPECT_EQ(j["rover"]["limits"]["roll"], 27.3);
  EXPECT_EQ(j["map"].size(), ParamInfos("map").size());
  EXPECT_EQ(j["map"]["roll_limit"], 27.3);  // from rover.limits
  EXPECT_EQ(j["map"]["K"], 2);
  EXPECT_TRUE(j["map"]["K"].is_number_integer());
  EXPECT_EQ(j["pta"].size(), ParamInfos("pta").size());
  EXPECT_EQ(j["pta"]["cell_size"], 0.15);       // from map.cell_size
  EXPECT_EQ(j["pta"]["scan_period"], 1 / 7.3);  // from lidar.rate_hz
  EXPECT_EQ(j["controller"].size(), ParamInfos("controller").size());
  EXPECT_EQ(j["lidar"]["model"], "hdl32e");
}

TEST(ScenarioExpandTest, DegreesSurviveTheTripThroughRadians) {
  for (double deg = -360; deg <= 360; deg += 0.1) {
    const double d = std::round(deg * 10) / 10;
    const double rad = RadiansFromDegrees(d);
    EXPECT_EQ(RadiansFromDegrees(DegreesFromRadians(rad)), rad) << d;
    EXPECT_EQ(DegreesFromRadians(rad), d) << "the shortest form";
  }
}

// ---- Determinism -----------------------------------------------------------------------------

TEST(ScenarioDeterminismTest, SameSeedSameTerrain) {
  const fs::path file = kScenarios / "rockyard.yaml";
  const Scenario a = LoadScenario(file);
  const Scenario b = LoadScenario(file);
  EXPECT_TRUE(a == b);
  const sim::Terrain ta(a.terrain), tb(b.terrain);
  ASSERT_EQ(ta.rocks().size(), tb.rocks().size());
  ASSERT_GT(ta.rocks().size(), 10u);
  for (size_t k = 0; k < ta.rocks().size(); ++k) {
    EXPECT_EQ(ta.rocks()[k].x, tb.rocks()[k].x);
    EXPECT_EQ(ta.rocks()[k].y, tb.rocks()[k].y);
    EXPECT_EQ(ta.rocks()[k].length, tb.rocks()[k].length);
  }
  // A coarse sample of the whole field, rocks included, is identical.
  Scenario coarse = a;
  coarse.terrain.resolution = 0.25;
  Scenario coarse_b = b;
  coarse_b.terrain.resolution = 0.25;
  EXPECT_EQ(sim::Terrain(coarse.terrain).Sample(true), sim::Terrain(coarse_b.terrain).Sample(true));

  // Another seed moves the rock field's rocks (and only through the seed).
  const Scenario c = LoadScenario(file, {}, uint64_t{8});
  EXPECT_EQ(c.seed, 8u);
  EXPECT_FALSE(c == a);
  const sim::Terrain tc(c.terrain);
  bool moved = tc.rocks().size() != ta.rocks().size();
  for (size_t k = 0; !moved && k < ta.rocks().size(); ++k)
    moved = tc.rocks()[k].x != ta.rocks()[k].x;
  EXPECT_TRUE(moved);
}

// ---- The parameter table ---------------------------------------------------------------------

// The table's ranges (what files are told) agree with the structs' Validate() (what the maps
// accept): a value at each closed bound passes, just past each bound fails.
template <typename P>
void ExpectRangesAgree(std::string_view section) {
  for (const ParamInfo& i : ParamInfos(section)) {
    SCOPED_TRACE(std::string(section) + "." + std::string(i.name));
    auto accepts = [&](double v) {
      P p;
      if constexpr (std::is_same_v<P, RoughnessParams>) {
        p.alpha = 1.0;  // the cross-field limits at their loosest
        if (i.name == "omega") p.cell_size = 100;
        if (i.name == "cell_size") p.omega = 0;
      }
      if constexpr (std::is_same_v<P, ControllerParams>) {
        if (i.name == "v_min") p.v_max = 10;
        if (i.name == "v_max") p.v_min = 1e-9;
      }
      EXPECT_TRUE(SetParamValue(p, i.name, v));
      try {
        p.Validate();
        return true;
      } catch (const std::invalid_argument&) {
        return false;
      }
    };
    const double step = i.integer ? 1.0 : 1e-9 * std::max(1.0, std::abs(i.hi));
    if (std::isfinite(i.hi)) {
      if (!i.hi_open) {
        EXPECT_TRUE(accepts(i.hi));
      }
      EXPECT_FALSE(accepts(i.hi_open ? i.hi : i.hi + step));
    }
    if (!i.lo_open) {
      EXPECT_TRUE(accepts(i.lo));
    }
    EXPECT_FALSE(accepts(i.lo_open ? i.lo : i.lo - (i.integer ? 1.0 : 1e-9)));
  }
}

TEST(ParamsTableTest, RangesAgreeWithValidate) {
  ExpectRangesAgree<RoughnessParams>("map");
  ExpectRangesAgree<PtaParams>("pta");
  ExpectRangesAgree<ControllerParams>("controller");
}

TEST(ParamsTableTest, ControllerDefaultsAreSectionNine) {
  const ControllerParams p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_EQ(ParamsToJson(p)["kappa"], 1.0);
  EXPECT_EQ(ParamsToJson(p)["v_min"], 0.2);
  EXPECT_EQ(ParamsToJson(p)["v_max"], 3.0);
  EXPECT_EQ(ParamsToJson(p)["r_stop"], 0.9);
}

// The fields the navigation core added: set from a file and by --set, in the expanded scenario,
// and read back identical; and checked.
TEST(ParamsTableTest, NavigationFieldsRoundTrip) {
  const Scenario s = ParseScenario(std::string(kMinimal) + "controller: {lookahead_min: 2.5}\n",
                                   "t.yaml", {{"controller.clearance", "0.35"}});
  EXPECT_EQ(s.controller.lookahead_min, 2.5);
  EXPECT_EQ(s.controller.clearance, 0.35);
  EXPECT_EQ(s.controller.replan_period, ControllerParams().replan_period);
  const nlohmann::json j = ExpandedJson(s);
  EXPECT_EQ(j["controller"]["lookahead_min"], 2.5);
  EXPECT_EQ(j["controller"]["clearance"], 0.35);
  ExpectRoundTrip(s);
  EXPECT_EQ(ErrorOf(std::string(kMinimal) + "controller: {replan_period: 0.6}\n"),
            "t.yaml:3:29: controller.replan_period: expected a number in (0, 0.5] (s), found "
            "0.6");
}

TEST(ParamsTableTest, LegacyMapSetStillWorks) {
  AlgorithmParams p;
  SetParam(p, "map.roll_limit", "20");
  SetParam(p, "pta.M", "3");
  EXPECT_DOUBLE_EQ(p.map.roll_limit, 20 * kDeg);
  EXPECT_EQ(p.pta.M, 3);
  EXPECT_EQ(ParamsToJson(p)["map"]["roll_limit"], 20.0);
  EXPECT_THROW(SetParam(p, "controller.kappa", "1"), InputError);
  EXPECT_THROW(SetParam(p, "map.K", "1.5"), InputError);
}

}  // namespace
}  // namespace rover::scenarios
