// A terrain method registered from outside the bench (this test binary) gets everything the
// built-in ones get: its scenario section read and checked with file:line:column errors, the
// closed loop, run.json with map quality, its pictures and the suite's summary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "rover/bench/cli/run_command.h"
#include "rover/bench/run/closed_loop.h"
#include "rover/core/param_check.h"
#include "rover/core/terrain_method.h"
#include "rover/scenarios/scenario.h"
#include "rover/testing/command.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::rover::testing::FreshTempDir;
using ::rover::testing::ReadFileText;
using ::testing::HasSubstr;

// The method: a cell is as hazardous as the height span of its points against `height`
// (hazard = span / height, clamped to 1); blocked at hazard 1, v_max below it.
struct SpanParams {
  double height = 0.3;  // m, the span that blocks a cell
  void Validate() const { CheckRangeOpen("SpanParams", "height", height, 0.0, 10.0, "m"); }
};

const std::vector<Field<SpanParams>>& SpanFields() {
  static const std::vector<Field<SpanParams>> f = {
      Real(&SpanParams::height,
           {"height", false, "m", 0, 10, true, false, "height span that blocks a cell"})};
  return f;
}

class SpanMethod : public TerrainMethod {
 public:
  explicit SpanMethod(const MethodContext& c)
      : params_(*c.params.As<SpanParams>()), cs_(c.map.cell_size), v_max_(c.controller.v_max) {}

  void AddPoints(std::span<const Point> points) override {
    for (const Point& p : points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      const CellIndex c{AxisIndex(p.x, cs_), AxisIndex(p.y, cs_)};
      auto [it, fresh] = cells_.try_emplace({c.i, c.j}, Span{p.z, p.z});
      it->second.lo = std::min(it->second.lo, p.z);
      it->second.hi = std::max(it->second.hi, p.z);
      touched_.emplace_back(c);
      ++added_;
    }
  }
  void Update() override { std::swap(updated_, touched_), touched_.clear(); }
  void ChangedSpeeds(const CellBox& box, std::vector<SpeedCell>* out) const override {
    for (const CellIndex& c : updated_) {
      if (box.Contains(c)) out->push_back({c, Speed(HazardAt(c))});
    }
  }
  Raster SpeedMap(const CellBox& box) const override {
    Raster r = Hazard(box);
    for (float& v : r.values.reshaped()) v = Speed(v);
    return r;
  }
  Raster Hazard(const CellBox& box) const override {
    Raster r = Raster::Unknown(box, cs_);
    for (int64_t j = box.j_min; j < box.j_max; ++j) {
      for (int64_t i = box.i_min; i < box.i_max; ++i) r.at({i, j}) = HazardAt({i, j});
    }
    return r;
  }
  double hazard_threshold() const override { return 0.5; }
  std::vector<std::string> LayerNames() const override { return {"span"}; }
  Raster Layer(std::string_view name, const CellBox& box) const override {
    return name == "span" ? Hazard(box) : TerrainMethod::Layer(name, box);
  }
  CellBox DataBounds() const override {
    CellBox b{0, 0, 0, 0};
    for (const auto& [ij, s] : cells_) {
      b = b.empty() ? CellBox{ij.first, ij.second, ij.first + 1, ij.second + 1}
                    : CellBox{std::min(b.i_min, ij.first), std::min(b.j_min, ij.second),
                              std::max(b.i_max, ij.first + 1), std::max(b.j_max, ij.second + 1)};
    }
    return b;
  }
  MethodCounters counters() const override { return {added_, 0, 0, 0}; }

 private:
  struct Span {
    double lo, hi;
  };
  float HazardAt(CellIndex c) const {
    const auto it = cells_.find({c.i, c.j});
    if (it == cells_.end()) return std::nanf("");
    return static_cast<float>(std::min(1.0, (it->second.hi - it->second.lo) / params_.height));
  }
  float Speed(float hazard) const {
    return std::isnan(hazard) ? hazard : hazard >= 1.0f ? 0.0f : static_cast<float>(v_max_);
  }

  SpanParams params_;
  double cs_, v_max_;
  std::map<std::pair<int64_t, int64_t>, Span> cells_;
  std::vector<CellIndex> touched_, updated_;
  int64_t added_ = 0;
};

// Registers the method once for the whole test binary; returns its name.
const char* RegisterSpan() {
  static const bool done = [] {
    MethodInfo m;
    m.name = "span_test";
    m.title = "Height span (test)";
    m.what = "a test method: the height span of a cell's points";
    m.section = "span_test";
    m.default_params = [](const RoverLimits& rover) {
      SpanParams p;
      p.height = rover.obstacle_height;
      return ParamValues(std::make_unique<FieldParams<SpanParams>>(p, &SpanFields));
    };
    m.make = [](const MethodContext& c) { return std::make_unique<SpanMethod>(c); };
    RegisterMethod(std::move(m));
    return true;
  }();
  return done ? "span_test" : "";
}

std::string CiScenario(const std::string& name) {
  return (fs::path(ROVER_SOURCE_DIR) / "scenarios" / "ci" / (name + ".yaml")).string();
}

TEST(TerrainMethodRegistryTest, RefusesBadAndDuplicateRegistrations) {
  RegisterSpan();
  MethodInfo m;
  m.make = [](const MethodContext& c) { return std::make_unique<SpanMethod>(c); };
  m.name = "span_test";
  EXPECT_THROW(RegisterMethod(m), std::invalid_argument);  // registered already
  m.name = "Bad Name";
  EXPECT_THROW(RegisterMethod(m), std::invalid_argument);
  m.name = "all";
  EXPECT_THROW(RegisterMethod(m), std::invalid_argument);
  m.name = "another";
  m.section = "span_test";  // someone else's section
  m.default_params = [](const RoverLimits&) { return ParamValues(); };
  EXPECT_THROW(RegisterMethod(m), std::invalid_argument);
  m.make = nullptr;
  m.section.clear();
  EXPECT_THROW(RegisterMethod(m), std::invalid_argument);
  EXPECT_EQ(FindMethod("another"), nullptr);
  // Built-in first, in their order; the test's after them.
  const std::vector<const MethodInfo*> all = RegisteredMethods();
  ASSERT_GE(all.size(), 5u);
  EXPECT_EQ(all[0]->name, "roughness");
  EXPECT_EQ(all[1]->name, "pta");
  EXPECT_EQ(all.back()->name, "span_test");
  EXPECT_EQ(ParseMethods("span_test,pta"),
            (std::vector<const MethodInfo*>{FindMethod("span_test"), FindMethod("pta")}));
}

TEST(TerrainMethodRegistryTest, TheScenarioReadsTheMethodsOwnSection) {
  RegisterSpan();
  const std::string base = "version: 1\nmission: {waypoints: [[10, 0]]}\n";
  // The default follows the rover, as map.delta does.
  const scenarios::Scenario s = scenarios::ParseScenario(
      base + "rover: {limits: {obstacle_height: 0.25}}\n", "t.yaml");
  ASSERT_TRUE(s.method_params.count("span_test"));
  EXPECT_EQ(s.method_params.at("span_test")->Get("height"), 0.25);
  // Given, it stands; --set reaches it too.
  const scenarios::Scenario t =
      scenarios::ParseScenario(base + "span_test: {height: 0.4}\n", "t.yaml");
  EXPECT_EQ(t.method_params.at("span_test")->Get("height"), 0.4);
  const scenarios::Scenario u =
      scenarios::ParseScenario(base, "t.yaml", {{"span_test.height", "0.35"}});
  EXPECT_EQ(u.method_params.at("span_test")->Get("height"), 0.35);
  EXPECT_FALSE(t == u);
  // The expanded scenario carries the section, and reads back equal.
  const scenarios::Scenario back =
      scenarios::ParseScenario(scenarios::ExpandedYaml(t), "expanded.yaml");
  EXPECT_TRUE(back == t);
  // Bad values and keys are named by place.
  try {
    scenarios::ParseScenario(base + "span_test: {height: -1}\n", "t.yaml");
    FAIL() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.yaml:3:21: span_test.height: expected a number in (0, 10]"));
  }
  try {
    scenarios::ParseScenario(base + "span_test: {heigth: 1}\n", "t.yaml");
    FAIL() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.yaml:3:13: span_test.heigth: expected one of height"));
  }
}

// Every method that reads points builds from a context made by hand (no section values: its
// defaults) and maps a plane: drivable everywhere it knows, no hazard.
TEST(TerrainMethodRegistryTest, EveryMethodBuildsFromADefaultContextAndMapsAPlane) {
  for (const MethodInfo* info : RegisteredMethods()) {
    if (!info->uses_points) continue;
    SCOPED_TRACE(info->name);
    const std::unique_ptr<TerrainMethod> m = MakeMethod(*info, MethodContext{});
    std::vector<Point> plane;
    for (int i = 0; i < 160; ++i) {
      for (int j = 0; j < 160; ++j) {
        const double x = -2.0 + 0.025 * (i + 0.5), y = -2.0 + 0.025 * (j + 0.5);
        plane.push_back({x, y, 0.1 * x + 0.05 * y, 0.0});
      }
    }
    m->AddPoints(plane);
    m->Update();
    const CellBox inner{-5, -5, 5, 5};
    std::vector<SpeedCell> changed;
    m->ChangedSpeeds(inner, &changed);
    EXPECT_FALSE(changed.empty());
    m->Finish();
    const Raster speed = m->SpeedMap(inner), hazard = m->Hazard(inner);
    for (Eigen::Index k = 0; k < speed.values.size(); ++k) {
      EXPECT_GT(speed.values.data()[k], 0.0f) << k;
      EXPECT_LT(hazard.values.data()[k], m->hazard_threshold()) << k;
    }
    EXPECT_EQ(m->counters().points_added, static_cast<int64_t>(plane.size()));
  }
}

// The built-in gestalt's own section: defaults from the rover's limits, values checked with
// the grid the scenario gives.
TEST(TerrainMethodRegistryTest, GestaltsSectionFollowsTheRoverAndIsChecked) {
  const std::string base = "version: 1\nmission: {waypoints: [[10, 0]]}\n";
  const scenarios::Scenario s = scenarios::ParseScenario(
      base + "rover: {limits: {obstacle_height: 0.4, roll: 20, pitch: 25}}\n", "t.yaml");
  const ParamValues& g = s.method_params.at("gestalt");
  EXPECT_EQ(g->Get("step_unsafe"), 0.4);
  EXPECT_EQ(g->Get("step_safe"), 0.2);
  EXPECT_EQ(g->Get("tilt_unsafe"), 20.0);  // the smaller limit, in degrees as files give it
  EXPECT_EQ(g->Get("tilt_safe"), 10.0);
  try {  // a patch 17 cells wide at 0.05 m cells is too wide for the update window
    scenarios::ParseScenario(base + "map: {cell_size: 0.05, omega: 0.0001}\n"
                             "gestalt: {patch_radius: 0.9}\n", "t.yaml");
    FAIL() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.yaml:4:25: gestalt.patch_radius: expected cell_size / 2 = "
                                    "0.025 <= patch_radius < 17 cells = 0.85 m"));
  }
  try {
    scenarios::ParseScenario(base + "gestalt: {step_safe: 0.5}\n", "t.yaml");
    FAIL() << "no error";
  } catch (const scenarios::ScenarioError& e) {
    // The relation is reported at the default it breaks, named as such.
    EXPECT_THAT(e.what(), HasSubstr("t.yaml:3:10: gestalt.step_unsafe: expected step_safe = 0.5 < "
                                    "step_unsafe <= 1000, found 0.3 (the default)"));
  }
}

// The whole bench for the new method: a run of the rock scenario beside the paper's method,
// with run.json, map quality, its picture and the summary.
TEST(TerrainMethodRegistryTest, ARegisteredMethodGetsAFullRunAndSummary) {
  RegisterSpan();
  const fs::path dir = FreshTempDir("rover_terrain_method_run");
  RunOptions o;
  o.scenario = CiScenario("ci_rock_in_path");
  o.methods = "span_test,roughness";
  o.out = dir / "out";
  o.quiet = true;
  ASSERT_EQ(RunRun(o), 0);
  const fs::path m = o.out / "span_test";
  for (const char* f : {"run.json", "span_test.png", "trajectory.png", "trajectory.csv",
                        "events.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(m / f)) << f;
  }
  const nlohmann::json run = nlohmann::json::parse(ReadFileText(m / "run.json"));
  EXPECT_EQ(run["method"], "span_test");
  // The span of the 0.4572 m rock's points blocks it: the rover drives round, to the goal.
  EXPECT_EQ(run["outcome"]["status"], "goal") << run["outcome"]["end_reason"];
  EXPECT_EQ(run["outcome"]["collisions"], 0);
  EXPECT_EQ(run["scenario_expanded"]["span_test"]["height"], 0.3);
  ASSERT_TRUE(run["map_quality"].is_object());
  // A cell across the rock's edge spans its whole height (0.4572 m > 0.3 m): hazard 1. The
  // cells on its flat top span nothing, so the method finds the rock's edge only: better than
  // chance, not more.
  EXPECT_EQ(run["features"]["rock"]["max_score"].get<double>(), 1.0);
  EXPECT_GT(run["map_quality"]["auc"].get<double>(), 0.5);
  EXPECT_GT(run["map_quality"]["predicted_hazard_cells"].get<int>(), 0);
  EXPECT_GT(run["perf"]["map_points"].get<int64_t>(), 100000);
  const nlohmann::json summary = nlohmann::json::parse(ReadFileText(o.out / "summary.json"));
  int of_method = 0;
  for (const nlohmann::json& r : summary["runs"]) of_method += r["method"] == "span_test";
  EXPECT_EQ(of_method, 1) << summary.dump(1).substr(0, 2000);
  EXPECT_THAT(ReadFileText(o.out / "summary.md"), HasSubstr("span_test"));
}

}  // namespace
}  // namespace rover::bench
