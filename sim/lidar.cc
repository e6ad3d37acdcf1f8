#include "rover/sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rover/core/param_check.h"

namespace rover::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// A standard normal draw that depends only on (seed, firing, ring): the same scan whatever the
// step size or thread count. SplitMix64 then Box-Muller.
double Gaussian(uint64_t seed, int64_t firing, int ring) {
  auto mix = [](uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  const uint64_t a = mix(seed ^ mix(static_cast<uint64_t>(firing) * 64 + ring));
  const uint64_t b = mix(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// Eigen's Quaterniond::slerp(t, q1) from q0, with what does not depend on t (the dot product,
// the angle and its sine) computed once for all the rays of a step: the same expressions in the
// same order, so the same quaternions bit for bit (tests/sim/lidar_test.cc compares them).
class Slerp {
 public:
  Slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1) : q0_(q0), q1_(q1) {
    const double one = 1.0 - Eigen::NumTraits<double>::epsilon();
    const double d = q0.dot(q1);
    const double abs_d = std::abs(d);
    linear_ = abs_d >= one;
    negate_ = d < 0.0;
    if (!linear_) {
      theta_ = std::acos(abs_d);
      sin_theta_ = std::sin(theta_);
    }
  }
  Eigen::Quaterniond At(double t) const {
    double scale0, scale1;
    if (linear_) {
      scale0 = 1.0 - t;
      scale1 = t;
    } else {
      scale0 = std::sin((1.0 - t) * theta_) / sin_theta_;
      scale1 = std::sin(t * theta_) / sin_theta_;
    }
    if (negate_) scale1 = -scale1;
    return Eigen::Quaterniond(scale0 * q0_.coeffs() + scale1 * q1_.coeffs());
  }

 private:
  Eigen::Quaterniond q0_, q1_;
  bool linear_ = true, negate_ = false;
  double theta_ = 0.0, sin_theta_ = 0.0;
};

}  // namespace

// The nominal -30.67 to +10.67 degrees "in equal steps of 4/3 degree" do not meet (31 x 4/3 =
// 41.33, the span is 41.34): the end points are kept, in 31 equal steps of 1.33355 degrees (the
// datasheet's "1.33"; docs/algorithms.md §11).
// The product is formed as (degrees x pi) / 180, not degrees x kRadiansPerDegree: the two differ
// in the last bit for 13 of the 32 rings, and this order is the one every recorded run used.
double Hdl32eElevation(int ring) {
  return (-30.67 + ring * (41.34 / 31.0)) * kPi / 180.0;
}

void LidarParams::Validate() const {
  const char* s = "LidarParams";
  CheckRangeOpen(s, "rate_hz", rate_hz, 0.0, 100.0, "Hz");
  CheckRange(s, "firings_per_revolution", firings_per_revolution, 1, 100000, "");
  CheckRangeOpen(s, "max_range", max_range, 0.0, 1e4, "m");
  CheckRange(s, "range_noise", range_noise, 0.0, 10.0, "m");
  CheckRange(s, "threads", threads, 1, 256, "");
}

Lidar::Lidar(const LidarParams& params) : params_(params) {
  params_.Validate();
  firing_period_ = 1.0 / (params_.rate_hz * params_.firings_per_revolution);
  pool_ = std::make_unique<CastPool>(params_.threads);
  for (int ring = 0; ring < kHdl32eLasers; ++ring) {
    cos_elevation_[static_cast<size_t>(ring)] = std::cos(Hdl32eElevation(ring));
    sin_elevation_[static_cast<size_t>(ring)] = std::sin(Hdl32eElevation(ring));
  }
}

void Lidar::Fire(const SceneCaster& caster, double t0, double t1,
                 const Eigen::Isometry3d& pose0, const Eigen::Isometry3d& pose1,
                 std::vector<LidarPoint>* out) {
  const Sweep sweep{t0, t1, pose0, pose1};
  std::vector<size_t> ends;
  FireSweeps(caster, std::span<const Sweep>(&sweep, 1), out, &ends);
}

void Lidar::FireSweeps(const SceneCaster& caster, std::span<const Sweep> sweeps,
                       std::vector<LidarPoint>* out, std::vector<size_t>* ends) {
  // Per sweep: its first firing, its slerp, and the batch index of its first ray.
  struct Plan {
    int64_t first = 0;
    size_t ray0 = 0;
    Slerp slerp;
  };
  std::vector<Plan> plans;
  plans.reserve(sweeps.size());
  size_t n = 0;
  for (const Sweep& w : sweeps) {
    int64_t first = 0, last = 0;
    if (w.t1 > w.t0) {
      first = static_cast<int64_t>(std::ceil(w.t0 / firing_period_));
      last = std::max(first, static_cast<int64_t>(std::ceil(w.t1 / firing_period_)));  // exclusive
    }
    plans.push_back({first, n,
                     Slerp(Eigen::Quaterniond(w.pose0.rotation()),
                           Eigen::Quaterniond(w.pose1.rotation()))});
    n += static_cast<size_t>(last - first) * kHdl32eLasers;
  }
  points_.resize(n);
  hit_.resize(n);
  // Each ray on its own, from its own time and pose to its point (noise included), so the
  // whole of it runs on the casting threads; the points are then gathered in firing order.
  if (n > 0) {
    pool_->Run(n, SceneCaster::kPoolChunk, [&](size_t begin, size_t end) {
      // The sweep of ray `begin`; later rays of the chunk move on from it.
      size_t w = static_cast<size_t>(
          std::upper_bound(plans.begin(), plans.end(), begin,
                           [](size_t k, const Plan& p) { return k < p.ray0; }) -
          plans.begin() - 1);
      for (size_t k = begin; k < end; ++k) {
        while (w + 1 < plans.size() && k >= plans[w + 1].ray0) ++w;
        const Sweep& sw = sweeps[w];
        const Plan& plan = plans[w];
        const double t0 = sw.t0, t1 = sw.t1;
        const size_t j = k - plan.ray0;
        const int64_t firing = plan.first + static_cast<int64_t>(j / kHdl32eLasers);
        const int ring = static_cast<int>(j % kHdl32eLasers);
        const double t = static_cast<double>(firing) * firing_period_ + ring * laser_period();
        const double s = (t - t0) / (t1 - t0);
        const Eigen::Vector3d origin =
            (1.0 - s) * sw.pose0.translation() + s * sw.pose1.translation();
        const Eigen::Quaterniond q = plan.slerp.At(s);
        const double az = 2.0 * kPi * params_.rate_hz * t;
        const double cos_el = cos_elevation_[static_cast<size_t>(ring)];
        const Eigen::Vector3d dir =
            q * Eigen::Vector3d(cos_el * std::cos(az), cos_el * std::sin(az),
                                sin_elevation_[static_cast<size_t>(ring)]);
        double r = caster.Cast(origin.data(), dir.data(), params_.max_range, nullptr);
        hit_[k] = r >= 0;
        if (r < 0) continue;
        if (params_.range_noise > 0) r += params_.range_noise * Gaussian(params_.seed, firing, ring);
        LidarPoint& p = points_[k];
        p.x = origin[0] + r * dir[0];
        p.y = origin[1] + r * dir[1];
        p.z = origin[2] + r * dir[2];
        p.t = t;
        p.range = static_cast<float>(r);
        p.ring = static_cast<uint16_t>(ring);
      }
    });
  }
  rays_cast_ += static_cast<int64_t>(n);
  ends->clear();
  for (size_t w = 0; w < plans.size(); ++w) {
    const size_t stop = w + 1 < plans.size() ? plans[w + 1].ray0 : n;
    for (size_t k = plans[w].ray0; k < stop; ++k) {
      if (!hit_[k]) continue;
      out->push_back(points_[k]);
      ++hits_;
    }
    ends->push_back(out->size());
  }
}

}  // namespace rover::sim
