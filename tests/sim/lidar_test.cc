#include "rover/sim/lidar.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "rover/sim/mujoco_model.h"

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

// Each laser's ray from its own time's pose, as the sensor model defines it: the position
// interpolated linearly, the rotation by Eigen's slerp, the azimuth 2 pi rate t. Fire computes the
// parts shared by a step's rays once; its points must be these rays' bit for bit, and at mj_ray's
// distance.
TEST(LidarTest, MovingSensorRaysAreEachLasersOwnPoseBitForBit) {
  const ModelPtr m = LoadModelFromString(R"(
    <mujoco>
      <worldbody>
        <geom type="plane" size="200 200 0.1"/>
        <geom type="box" pos="6 2 0.5" size="1 1 0.5" euler="0 0 0.4"/>
        <geom type="sphere" pos="-4 -3 0.3" size="0.8"/>
      </worldbody>
    </mujoco>)");
  const DataPtr d = MakeData(m.get());
  mj_forward(m.get(), d.get());
  const SceneCaster caster(m.get(), d.get());
  LidarParams p;
  p.range_noise = 0;
  p.max_range = 60;
  Lidar lidar(p);
  // 20 ms (0.2 rad of yaw, 0.05 rad of roll, 6 cm) per call: far more motion than a 2 ms physics
  // step, so the interpolation matters.
  Eigen::Isometry3d pose0 = At(0.0, 0.0, 2.0);
  for (int call = 0; call < 5; ++call) {
    const double t0 = 0.02 * call, t1 = t0 + 0.02;
    Eigen::Isometry3d pose1 = At(0.05 * (call + 1), 0.03 * (call + 1), 2.0 + 0.01 * (call + 1));
    pose1.linear() = (Eigen::AngleAxisd(0.2 * (call + 1), Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(0.05 * (call + 1), Eigen::Vector3d::UnitX()))
                         .toRotationMatrix();
    std::vector<LidarPoint> points;
    lidar.Fire(caster, t0, t1, pose0, pose1, &points);
    const Eigen::Quaterniond q0(pose0.rotation()), q1(pose1.rotation());
    const double period = lidar.firing_period();
    size_t k = 0;
    int hits = 0;
    for (auto f = static_cast<int64_t>(std::ceil(t0 / period)); f < std::ceil(t1 / period); ++f) {
      for (int ring = 0; ring < kHdl32eLasers; ++ring) {
        const double t = static_cast<double>(f) * period + ring * lidar.laser_period();
        const double s = (t - t0) / (t1 - t0);
        const Eigen::Vector3d origin = (1.0 - s) * pose0.translation() + s * pose1.translation();
        const double az = 2.0 * M_PI * 10 * t, el = Hdl32eElevation(ring);
        const Eigen::Vector3d dir =
            q0.slerp(s, q1) *
            Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const double r = caster.Cast(origin.data(), dir.data(), p.max_range, nullptr);
        int geom = -1;
        const double oracle = mj_ray(m.get(), d.get(), origin.data(), dir.data(), nullptr, 1, -1,
                                     &geom);
        if (r < 0) {
          EXPECT_TRUE(oracle < 0 || oracle > p.max_range) << f << " " << ring;
          continue;
        }
        EXPECT_NEAR(r, oracle, 1e-9) << f << " " << ring;
        ASSERT_LT(k, points.size());
        const LidarPoint& q = points[k++];
        ASSERT_EQ(q.ring, ring);
        ASSERT_EQ(q.t, t);
        ASSERT_EQ(q.range, static_cast<float>(r));
        ASSERT_EQ(q.x, origin[0] + r * dir[0]);
        ASSERT_EQ(q.y, origin[1] + r * dir[1]);
        ASSERT_EQ(q.z, origin[2] + r * dir[2]);
        ++hits;
      }
    }
    EXPECT_EQ(k, points.size());
    EXPECT_GT(hits, 5000);
    pose0 = pose1;
  }
}

// A batch of sweeps cast in one hand-over is the sweeps fired one by one, bit for bit, with
// each sweep's points where `ends` says: moving poses, range noise, an empty sweep, one shorter
// than a firing period and one that starts between firings, on one and two threads.
TEST(LidarTest, FireSweepsIsFireSweepBySweepBitForBit) {
  const ModelPtr m = FlatWorldWithBox();
  const DataPtr d = MakeData(m.get());
  mj_forward(m.get(), d.get());
  const SceneCaster caster(m.get(), d.get());
  std::vector<Lidar::Sweep> sweeps;
  const double times[] = {0.0, 0.002, 0.004, 0.004, 0.00401, 0.0063, 0.0101, 0.03};
  for (size_t k = 0; k + 1 < std::size(times); ++k) {
    Lidar::Sweep w{times[k], times[k + 1], At(0.3 * k, 0.1 * k, 2.0),
                   At(0.3 * (k + 1), 0.1 * (k + 1), 2.0 + 0.01 * k)};
    w.pose1.linear() = Eigen::AngleAxisd(0.1 * (k + 1), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    sweeps.push_back(w);
  }
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    LidarParams p;
    p.threads = threads;
    Lidar one(p), batch(p);
    std::vector<LidarPoint> want, got;
    std::vector<size_t> want_ends, ends;
    for (const Lidar::Sweep& w : sweeps) {
      one.Fire(caster, w.t0, w.t1, w.pose0, w.pose1, &want);
      want_ends.push_back(want.size());
    }
    got.push_back(LidarPoint{});  // appended after what is there
    batch.FireSweeps(caster, sweeps, &got, &ends);
    ASSERT_EQ(got.size(), want.size() + 1);
    for (size_t k = 0; k < want.size(); ++k) {
      const LidarPoint &a = want[k], &b = got[k + 1];
      ASSERT_TRUE(a.x == b.x && a.y == b.y && a.z == b.z && a.t == b.t && a.range == b.range &&
                  a.ring == b.ring)
          << k;
    }
    ASSERT_EQ(ends.size(), sweeps.size());
    for (size_t k = 0; k < ends.size(); ++k) EXPECT_EQ(ends[k], want_ends[k] + 1) << k;
    EXPECT_EQ(ends[2], ends[1]) << "the empty sweep has no point";
    EXPECT_EQ(batch.rays_cast(), one.rays_cast());
    EXPECT_EQ(batch.hits(), one.hits());
    EXPECT_GT(one.hits(), 10000);
  }
}

}  // namespace
}  // namespace rover::sim
