// Per-feature scores (rover/bench/score/features.h) against a brute-force count over cell indices,
// the half-open centre convention at region edges, and the feature boxes of a real terrain.
#include "rover/bench/score/features.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace rover::bench {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kCell = 0.25;
const CellBox kBox{-8, -4, 12, 10};  // x in [-2, 3), y in [-1, 2.5)

struct Maps {
  Raster score;
  sim::GroundTruth truth;
};

// Random scores (a quarter unknown) and hazards (a tenth of the truth unknown), filled by
// cell index.
Maps RandomMaps(uint32_t seed) {
  Maps m;
  m.score = Raster::Unknown(kBox, kCell);
  m.truth.hazard = Raster::Unknown(kBox, kCell);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int64_t i = kBox.i_min; i < kBox.i_max; ++i) {
    for (int64_t j = kBox.j_min; j < kBox.j_max; ++j) {
      const float s = u(rng), h = u(rng), known = u(rng);
      m.score.at({i, j}) = known < 0.25f ? kNaN : s;
      m.truth.hazard.at({i, j}) = known > 0.9f ? kNaN : (h < 0.3f ? 1.0f : 0.0f);
    }
  }
  return m;
}

TEST(FeaturesTest, MatchesABruteForceCountOverCellCentres) {
  const Maps m = RandomMaps(3);
  const std::vector<Region> regions = {{"a", -1.0, -0.5, 1.3, 1.1},
                                       {"b", 0.4, 0.4, 2.9, 2.4},
                                       {"whole", -5, -5, 5, 5}};
  const nlohmann::json j = FeatureScores(regions, m.score, m.truth);
  ASSERT_EQ(j.size(), 3u);
  for (const Region& g : regions) {
    int64_t cells = 0, known = 0, truth_known = 0, hazard = 0;
    double sum = 0, max = -1;
    for (int64_t i = kBox.i_min; i < kBox.i_max; ++i) {
      for (int64_t j2 = kBox.j_min; j2 < kBox.j_max; ++j2) {
        const double x = (static_cast<double>(i) + 0.5) * kCell;
        const double y = (static_cast<double>(j2) + 0.5) * kCell;
        if (!(x >= g.x_min && x < g.x_max && y >= g.y_min && y < g.y_max)) continue;
        ++cells;
        const float s = m.score.at({i, j2}), h = m.truth.hazard.at({i, j2});
        if (!std::isnan(s)) ++known, sum += s, max = std::max(max, double{s});
        if (!std::isnan(h)) ++truth_known, hazard += h > 0.5f;
      }
    }
    const nlohmann::json& f = j.at(g.name);
    ASSERT_GT(known, 0) << g.name;
    EXPECT_EQ(f.at("cells").get<int64_t>(), cells) << g.name;
    EXPECT_NEAR(f.at("known_fraction").get<double>(), double(known) / double(cells), 1e-15);
    EXPECT_NEAR(f.at("mean_score").get<double>(), sum / double(known), 1e-6) << g.name;
    EXPECT_EQ(f.at("max_score").get<double>(), max) << g.name;
    EXPECT_NEAR(f.at("truth_hazard_fraction").get<double>(), double(hazard) / double(truth_known),
                1e-15);
    EXPECT_EQ(f.at("box"), nlohmann::json({g.x_min, g.y_min, g.x_max, g.y_max}));
  }
  EXPECT_EQ(j.at("whole").at("cells"), kBox.rows() * kBox.cols());
}

TEST(FeaturesTest, ACentreOnTheLowerEdgeIsInsideOnTheUpperEdgeOutside) {
  Maps m;
  m.score = Raster::Unknown(kBox, kCell);
  m.truth.hazard = Raster::Unknown(kBox, kCell);
  m.score.values.setZero();
  m.truth.hazard.values.setZero();
  // Cell (0, 0) has its centre at (0.125, 0.125), cell (1, 0) at (0.375, 0.125).
  m.score.at({0, 0}) = 0.4f;
  m.score.at({1, 0}) = 0.9f;
  m.truth.hazard.at({1, 0}) = 1.0f;
  const nlohmann::json j = FeatureScores({{"edge", 0.125, 0.125, 0.375, 0.375}}, m.score, m.truth);
  EXPECT_EQ(j.at("edge").at("cells"), 1);
  EXPECT_FLOAT_EQ(j.at("edge").at("max_score").get<float>(), 0.4f);
  EXPECT_EQ(j.at("edge").at("truth_hazard_fraction"), 0.0);
  // Moving x_max just past (1, 0)'s centre takes it in; y_max just past j = 1's centres
  // takes in the row above.
  const nlohmann::json k = FeatureScores({{"edge", 0.125, 0.125, 0.376, 0.375}}, m.score, m.truth);
  EXPECT_EQ(k.at("edge").at("cells"), 2);
  EXPECT_FLOAT_EQ(k.at("edge").at("max_score").get<float>(), 0.9f);
  EXPECT_EQ(k.at("edge").at("truth_hazard_fraction"), 0.5);
  const nlohmann::json l = FeatureScores({{"edge", 0.125, 0.125, 0.376, 0.376}}, m.score, m.truth);
  EXPECT_EQ(l.at("edge").at("cells"), 4);
  EXPECT_EQ(l.at("edge").at("truth_hazard_fraction"), 0.25);
}

TEST(FeaturesTest, UnknownAndEmptyRegionsGiveNulls) {
  Maps m = RandomMaps(5);
  m.score.values.setConstant(kNaN);
  const nlohmann::json j =
      FeatureScores({{"unseen", 0, 0, 1, 1}, {"outside", 50, 50, 60, 60}}, m.score, m.truth);
  EXPECT_EQ(j.at("unseen").at("known_fraction"), 0.0);
  EXPECT_TRUE(j.at("unseen").at("mean_score").is_null());
  EXPECT_TRUE(j.at("unseen").at("max_score").is_null());
  EXPECT_FALSE(j.at("unseen").at("truth_hazard_fraction").is_null());
  EXPECT_EQ(j.at("outside").at("cells"), 0);
  EXPECT_EQ(j.at("outside").at("known_fraction"), 0.0);
  EXPECT_TRUE(j.at("outside").at("truth_hazard_fraction").is_null());
}

TEST(FeaturesTest, RejectsAScoreOnAnotherGrid) {
  Maps m = RandomMaps(1);
  m.score.cell_size = 0.2;
  EXPECT_THROW(FeatureScores({}, m.score, m.truth), std::invalid_argument);
  Maps n = RandomMaps(1);
  n.score.box.j_min -= 1;
  n.score.box.j_max -= 1;
  EXPECT_THROW(FeatureScores({}, n.score, n.truth), std::invalid_argument);
}

TEST(FeaturesTest, FeatureRegionsAreTheTerrainsNamedExtents) {
  sim::TerrainSpec spec;
  spec.size_x = spec.size_y = 12;
  spec.resolution = 0.1;
  sim::Feature hill;
  hill.type = sim::FeatureType::kHill;
  hill.name = "summit";
  hill.center_x = 2, hill.center_y = 1, hill.radius = 1.5, hill.height = 0.5;
  sim::Feature step;
  step.type = sim::FeatureType::kStep;
  step.name = "ledge";
  step.center_x = -3, step.center_y = -2, step.size_x = 2, step.size_y = 1, step.height = 0.35;
  spec.features = {hill, step};
  const sim::Terrain terrain(spec);
  const std::vector<Region> regions = FeatureRegions(terrain);
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions[0].name, "summit");
  EXPECT_NEAR(regions[0].x_min, 0.5, 1e-12);
  EXPECT_NEAR(regions[0].x_max, 3.5, 1e-12);
  EXPECT_NEAR(regions[0].y_min, -0.5, 1e-12);
  EXPECT_NEAR(regions[0].y_max, 2.5, 1e-12);
  EXPECT_EQ(regions[1].name, "ledge");
  EXPECT_NEAR(regions[1].x_min, -4.0, 1e-12);
  EXPECT_NEAR(regions[1].x_max, -2.0, 1e-12);
  EXPECT_NEAR(regions[1].y_min, -2.5, 1e-12);
  EXPECT_NEAR(regions[1].y_max, -1.5, 1e-12);
}

}  // namespace
}  // namespace rover::bench
