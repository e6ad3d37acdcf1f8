#include "rover/sim/terrain.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

#include "rover/core/units.h"

namespace rover::sim {
namespace {

constexpr double kDeg = rover::kRadiansPerDegree;

Feature Make(FeatureType type, const char* name, double cx, double cy) {
  Feature f;
  f.type = type;
  f.name = name;
  f.center_x = cx;
  f.center_y = cy;
  return f;
}

TEST(TerrainTest, FeaturesHaveTheirClosedFormHeights) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 60;
  Feature hill = Make(FeatureType::kHill, "hill", 10, 10);
  hill.radius = 5, hill.height = 2;
  Feature crater = Make(FeatureType::kCrater, "crater", -10, 10);
  crater.radius = 6, crater.depth = 1.5, crater.rim_height = 0.5;
  Feature step = Make(FeatureType::kStep, "step", -10, -10);
  step.size_x = 4, step.size_y = 2, step.height = 0.35, step.yaw_deg = 90;
  spec.features = {hill, crater, step};
  const Terrain t(spec);
  EXPECT_NEAR(t.GroundHeight(10, 10), 2.0, 1e-12);
  EXPECT_NEAR(t.GroundHeight(12.5, 10), 1.0, 1e-12);  // half way: raised cosine at 1/2
  EXPECT_NEAR(t.GroundHeight(16, 10), 0.0, 1e-12);
  EXPECT_NEAR(t.GroundHeight(-10, 10), -1.5, 1e-6);   // bowl floor (rim tail ~ e^-16)
  EXPECT_NEAR(t.GroundHeight(-4, 10), 0.5, 1e-12);    // rim crest at the radius
  // yaw 90: the 4 m side runs along y.
  EXPECT_NEAR(t.GroundHeight(-10, -8.1), 0.35, 1e-12);
  EXPECT_NEAR(t.GroundHeight(-8.9, -10), 0.0, 1e-12);
  EXPECT_NEAR(t.GroundHeight(-9.1, -10), 0.35, 1e-12);
}

// A base of posts (a DEM's crop): exactly a post's height minus the datum at the post, wherever
// the coordinate comes from; bilinear between posts; the nearest edge point's beyond them.
TEST(TerrainTest, PostsAreExactAtPostsBilinearBetweenAndClampedBeyond) {
  auto posts = std::make_shared<HeightPosts>();
  posts->west = -3.3;
  posts->north = 2.1;
  posts->dx = 0.3;
  posts->dy = 0.7;
  posts->datum = 1.25;
  posts->heights.resize(4, 23);
  for (Eigen::Index r = 0; r < 4; ++r) {
    for (Eigen::Index c = 0; c < 23; ++c) {
      posts->heights(r, c) = static_cast<float>(std::sin(0.9 * c) * 2 + std::cos(1.7 * r) + 7);
    }
  }
  TerrainSpec spec;
  spec.size_x = 6.6, spec.size_y = 2.1, spec.resolution = 0.1;
  spec.posts = posts;
  const Terrain t(spec);
  const auto& h = posts->heights;
  for (Eigen::Index r = 0; r < 4; ++r) {
    for (Eigen::Index c = 0; c < 23; ++c) {
      // -3.3 + 0.3 c is not exactly representable: the post is found all the same.
      const double x = -3.3 + 0.3 * static_cast<double>(c), y = 2.1 - 0.7 * static_cast<double>(r);
      ASSERT_EQ(t.GroundHeight(x, y), static_cast<double>(h(r, c)) - 1.25) << r << ", " << c;
    }
  }
  // Between: the four posts around, weighted by the distances.
  const double tx = 0.4, ty = 0.8;  // of a spacing, from post (row 1, column 5)
  const double x = -3.3 + 0.3 * (5 + tx), y = 2.1 - 0.7 * (1 + ty);
  const double expected = (1 - tx) * (1 - ty) * h(1, 5) + tx * (1 - ty) * h(1, 6) +
                          (1 - tx) * ty * h(2, 5) + tx * ty * h(2, 6) - 1.25;
  EXPECT_NEAR(t.GroundHeight(x, y), expected, 1e-12);
  // Beyond the outer posts: the height at the nearest point of their edge.
  EXPECT_EQ(t.GroundHeight(-50, 2.1), static_cast<double>(h(0, 0)) - 1.25);
  EXPECT_EQ(t.GroundHeight(50, -50), static_cast<double>(h(3, 22)) - 1.25);
  EXPECT_NEAR(t.GroundHeight(-3.3 + 0.3 * (5 + tx), 40), (1 - tx) * h(0, 5) + tx * h(0, 6) - 1.25,
              1e-12);
  // Posts and hills do not mix; too few posts or a hole are rejected.
  spec.hills = true;
  EXPECT_THROW(Terrain{spec}, std::invalid_argument);
  spec.hills = false;
  auto hole = std::make_shared<HeightPosts>(*posts);
  hole->heights(2, 2) = std::numeric_limits<float>::quiet_NaN();
  spec.posts = hole;
  EXPECT_THROW(Terrain{spec}, std::invalid_argument);
}

TEST(TerrainTest, RockTopStandsItsHeightAboveTheGround) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 20;
  spec.hills = true;
  Feature rock = Make(FeatureType::kRock, "rock", 2.0, -1.0);
  rock.size_x = 0.6, rock.size_y = 0.4, rock.height = 0.4572, rock.yaw_deg = 30;
  spec.features = {rock};
  const Terrain t(spec);
  ASSERT_EQ(t.rocks().size(), 1u);
  const double ground = t.GroundHeight(2.0, -1.0);
  EXPECT_DOUBLE_EQ(t.SurfaceHeight(2.0, -1.0), ground + 0.4572);
  // 0.25 m along the rock's 30 degree axis is inside its 0.6 m length; across it is outside
  // its 0.4 m width.
  EXPECT_DOUBLE_EQ(t.SurfaceHeight(2.0 + 0.25 * std::cos(30 * kDeg), -1.0 + 0.25 * std::sin(30 * kDeg)),
                   ground + 0.4572);
  const double ax = 2.0 - 0.25 * std::sin(30 * kDeg), ay = -1.0 + 0.25 * std::cos(30 * kDeg);
  EXPECT_DOUBLE_EQ(t.SurfaceHeight(ax, ay), t.GroundHeight(ax, ay));
}

TEST(TerrainTest, RockFieldFollowsGolombekRappWithoutOverlap) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 40;
  Feature field = Make(FeatureType::kRockField, "field", 0, 0);
  field.radius = 15, field.k = 0.08, field.min_diameter = 0.1, field.max_diameter = 1.0;
  spec.features = {field};
  const Terrain t(spec);
  const double q = 1.79 + 0.152 / 0.08;
  double area = 0;
  for (const Rock& r : t.rocks()) {
    EXPECT_LE(std::hypot(r.x, r.y) + 0.5 * r.length, 15.0 + 1e-9);
    EXPECT_DOUBLE_EQ(r.height, 0.5 * r.length);
    area += std::numbers::pi * 0.25 * r.length * r.length;  // by diameter, as the model counts
  }
  for (size_t a = 0; a < t.rocks().size(); ++a) {
    for (size_t b = a + 1; b < t.rocks().size(); ++b) {
      const Rock &ra = t.rocks()[a], &rb = t.rocks()[b];
      ASSERT_GT(std::hypot(ra.x - rb.x, ra.y - rb.y), 0.5 * (ra.length + rb.length));
    }
  }
  // Covered fraction over [0.1, 1.0] m: k (exp(-q 0.1) - exp(-q 1.0)), within sampling noise.
  const double expected = 0.08 * (std::exp(-q * 0.1) - std::exp(-q * 1.0));
  EXPECT_NEAR(area / (std::numbers::pi * 15 * 15), expected, 0.15 * expected);
  EXPECT_GT(t.rocks().size(), 100u);
}

// Each candidate rock was tested against every rock placed before it: O(n^2), a hang for a
// field of millions. Through the spatial grid a field of 75,000 rocks takes well under a second;
// no two rocks overlap (the 2 cm gap kept), checked by sorting along x, so every pair closer
// than the largest rock is compared.
TEST(TerrainTest, LargeRockFieldIsPlacedQuicklyWithoutOverlap) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 100;
  Feature field = Make(FeatureType::kRockField, "field", 3, -2);
  field.radius = 45, field.k = 0.3, field.min_diameter = 0.05, field.max_diameter = 0.6;
  spec.features = {field};
  const auto start = std::chrono::steady_clock::now();
  const Terrain t(spec);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_GT(t.rocks().size(), 50000u);
  EXPECT_LT(MostRocksOfField(field), 1.01 * static_cast<double>(t.rocks().size()) + 60);
  EXPECT_LT(seconds, 10.0) << t.rocks().size() << " rocks";
  std::vector<const Rock*> by_x;
  for (const Rock& r : t.rocks()) by_x.push_back(&r);
  std::sort(by_x.begin(), by_x.end(), [](const Rock* a, const Rock* b) { return a->x < b->x; });
  for (size_t a = 0; a < by_x.size(); ++a) {
    for (size_t b = a + 1; b < by_x.size() && by_x[b]->x - by_x[a]->x < 0.7; ++b) {
      const Rock &ra = *by_x[a], &rb = *by_x[b];
      ASSERT_GT(std::hypot(ra.x - rb.x, ra.y - rb.y), 0.5 * (ra.length + rb.length) + 0.02);
    }
  }
}

TEST(TerrainTest, SameSeedSameTerrainOtherSeedOther) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 20;
  spec.resolution = 0.1;
  spec.hills = true;
  Feature slope = Make(FeatureType::kRoughSlope, "hillside", 0, 0);
  slope.size_x = 8, slope.size_y = 6, slope.slope_deg = 15, slope.roughness = 0.08;
  Feature field = Make(FeatureType::kRockField, "field", 5, 5);
  field.radius = 3, field.k = 0.1;
  spec.features = {slope, field};
  const RasterValues a = Terrain(spec).Sample(true), b = Terrain(spec).Sample(true);
  EXPECT_TRUE((a.array() == b.array()).all());
  spec.seed = 8;
  const RasterValues c = Terrain(spec).Sample(true);
  EXPECT_FALSE((a.array() == c.array()).all());
}

TEST(TerrainTest, RoughSlopeHasItsSlopeAndRoughness) {
  TerrainSpec spec;
  spec.size_x = spec.size_y = 40;
  Feature smooth = Make(FeatureType::kRoughSlope, "hillside", 0, 0);
  smooth.size_x = 12, smooth.size_y = 10, smooth.slope_deg = 15, smooth.roughness = 0.0;
  spec.features = {smooth};
  const Terrain t(spec);
  // Steepest at the centre line: tan(15 deg).
  EXPECT_NEAR((t.GroundHeight(0.01, 0) - t.GroundHeight(-0.01, 0)) / 0.02, std::tan(15 * kDeg),
              1e-4);
  spec.features[0].roughness = 0.08;
  const Terrain rough(spec);
  double sum2 = 0;
  int n = 0;
  for (double x = -4; x <= 4; x += 0.05) {
    for (double y = -3.5; y <= 3.5; y += 0.05, ++n) {
      const double d = rough.GroundHeight(x, y) - t.GroundHeight(x, y);
      sum2 += d * d;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.08, 0.02);
}

TEST(TerrainTest, BadFeatureIsRejectedByName) {
  TerrainSpec spec;
  Feature hill = Make(FeatureType::kHill, "bad_hill", 0, 0);
  hill.radius = -1;
  spec.features = {hill};
  try {
    Terrain t(spec);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bad_hill"), std::string::npos);
  }
}

}  // namespace
}  // namespace rover::sim
