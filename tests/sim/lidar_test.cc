#include "sim/lidar.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "sim/mujoco_model.h"

namespace rover::sim {
namespace {

ModelPtr FlatWorldWithBox() {
  return LoadModelFromString(R"(
    <mujoco>
      <worldbody>
        <geom type="plane" size="200 200 0.1"/>
        <geom name="box" type="box" pos="20 0 1" size="0.5 5 1"/>
      </worldbody>
    </mujoco>)");
}

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(LidarTest, Hdl32eElevationsAreEvenlySpaced) {
  EXPECT_NEAR(Hdl32eElevation(0) * 180 / M_PI, -30.67, 1e-12);
  EXPECT_NEAR(Hdl32eElevation(31) * 180 / M_PI, 10.67, 1e-12);
  EXPECT_NEAR((Hdl32eElevation(7) - Hdl32eElevation(6)) * 180 / M_PI, 4.0 / 3.0, 1e-3);
}

TEST(LidarTest, FlatGroundRingsLieAtTheAnalyticRange) {
  const ModelPtr m = LoadModelFromString(
      "<mujoco><worldbody><geom type='plane' size='500 500 0.1'/></worldbody></mujoco>");
  const SceneCaster caster(m.get(), nullptr);
  LidarParams p;
  p.range_noise = 0;
  p.max_range = 1000;
  Lidar lidar(p);
  std::vector<LidarPoint> points;
  // One revolution in 2 ms steps, the sensor 2 m up and still.
  for (int s = 0; s < 50; ++s) {
    lidar.Fire(caster, s * 0.002, (s + 1) * 0.002, At(0, 0, 2), At(0, 0, 2), &points);
  }
  EXPECT_EQ(lidar.rays_cast(), 2170 * 32);
  std::array<int, kHdl32eLasers> per_ring{};
  for (const LidarPoint& q : points) {
    ++per_ring[q.ring];
    const double el = Hdl32eElevation(q.ring);
    ASSERT_NEAR(q.range, 2.0 / std::sin(-el), 1e-4 * q.range) << q.ring;
    ASSERT_NEAR(q.z, 0.0, 1e-9);
    ASSERT_GE(q.t, 0.0);
    ASSERT_LT(q.t, 0.1);
  }
  for (int r = 0; r < kHdl32eLasers; ++r) {
    // Downward lasers whose ground range is within max_range hit every firing; others never.
    const double el = Hdl32eElevation(r);
    EXPECT_EQ(per_ring[r], el < 0 && 2.0 / std::sin(-el) <= 1000 ? 2170 : 0) << r;
  }
}

TEST(LidarTest, BoxIsSeenAtItsDistanceAndTimesFollowTheRotation) {
  const ModelPtr m = FlatWorldWithBox();
  const SceneCaster caster(m.get(), nullptr);
  LidarParams p;
  p.range_noise = 0;
  Lidar lidar(p);
  std::vector<LidarPoint> points;
  lidar.Fire(caster, 0.0, 0.1, At(0, 0, 1), At(0, 0, 1), &points);
  int on_box = 0;
  for (const LidarPoint& q : points) {
    if (q.z < 0.05) continue;  // ground
    // The box face at x = 19.5 m; azimuth = 2 pi * 10 * t: near 0 at the start of the scan.
    ASSERT_NEAR(q.x, 19.5, 1e-6);
    const double az = std::atan2(q.y, q.x);
    const double expected_az = std::remainder(2 * M_PI * 10 * q.t, 2 * M_PI);
    ASSERT_NEAR(az, expected_az, 1e-9);
    ++on_box;
  }
  EXPECT_GT(on_box, 100);
}

TEST(LidarTest, NoiseIsDeterministicAndHasItsSigma) {
  const ModelPtr m = LoadModelFromString(
      "<mujoco><worldbody><geom type='plane' size='500 500 0.1'/></worldbody></mujoco>");
  const SceneCaster caster(m.get(), nullptr);
  LidarParams p;
  p.range_noise = 0.02;
  auto scan = [&](int threads, double step) {
    LidarParams q = p;
    q.threads = threads;
    Lidar lidar(q);
    std::vector<LidarPoint> pts;
    for (double t = 0; t < 0.1 - 1e-12; t += step) lidar.Fire(caster, t, t + step, At(0, 0, 2), At(0, 0, 2), &pts);
    return pts;
  };
  const auto a = scan(1, 0.002), b = scan(2, 0.002);
  ASSERT_EQ(a.size(), b.size());
  double sum2 = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].range, b[k].range);
    const double e = a[k].range - 2.0 / std::sin(-Hdl32eElevation(a[k].ring));
    sum2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum2 / a.size()), 0.02, 0.001);
}

}  // namespace
}  // namespace rover::sim
