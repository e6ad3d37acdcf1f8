// A simulated Velodyne HDL-32E (docs/algorithms.md §11): 32 lasers from -30.67 to +10.67
// degrees in steps of 4/3 degree, 10 revolutions per second, 2170 firings per revolution. Each
// physics step fires the lasers due in it, each at its own time and from the sensor pose at that
// instant, so points carry their own time and motion distortion is real.
#ifndef ROVER_SIM_LIDAR_H_
#define ROVER_SIM_LIDAR_H_

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "rover/sim/ray_caster.h"

namespace rover::sim {

inline constexpr int kHdl32eLasers = 32;

// Elevation of laser `ring` (0 = lowest), rad.
double Hdl32eElevation(int ring);

struct LidarParams {
  double rate_hz = 10.0;              // revolutions per second
  int firings_per_revolution = 2170;  // azimuth steps (694,400 points/s at 10 Hz)
  double max_range = 70.0;            // m
  double range_noise = 0.02;          // m, standard deviation of the Gaussian range error
  uint64_t seed = 7;                  // noise draws derive from it and the firing index
  int threads = 2;                    // casting threads (a CastPool kept by the Lidar)

  // Throws std::invalid_argument naming the value.
  void Validate() const;
};

// A return in the world frame.
struct LidarPoint {
  double x = 0, y = 0, z = 0;  // m
  double t = 0;                // s, the laser's own firing time
  float range = 0;             // m, measured (noise included)
  uint16_t ring = 0;           // laser index by elevation, 0 = lowest
};

class Lidar {
 public:
  explicit Lidar(const LidarParams& params);

  const LidarParams& params() const { return params_; }
  // Seconds between two firings, and between two lasers of one firing.
  double firing_period() const { return firing_period_; }
  double laser_period() const { return firing_period_ / kHdl32eLasers; }

  // Fires every laser due in [t0, t1): firing k at k * firing_period, laser r at
  // + r * laser_period, azimuth 2 pi rate t from the sensor's x axis towards its y axis. The
  // sensor pose (T_world_sensor, x forward, z up) is interpolated between `pose0` at t0 and
  // `pose1` at t1 (position linearly, rotation by slerp). Hits are appended to `out`, in
  // firing order. Rays, casting and noise run on the Lidar's CastPool (params.threads).
  void Fire(const SceneCaster& caster, double t0, double t1, const Eigen::Isometry3d& pose0,
            const Eigen::Isometry3d& pose1, std::vector<LidarPoint>* out);

  // One interval of Fire: the lasers due in [t0, t1) from the pose interpolated between pose0
  // and pose1.
  struct Sweep {
    double t0 = 0, t1 = 0;
    Eigen::Isometry3d pose0 = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d pose1 = Eigen::Isometry3d::Identity();
  };
  // Fire for each sweep in turn, the rays of all of them cast in one hand-over to the casting
  // threads (a batch of physics steps: one wake-up of the pool instead of one per step). Each
  // sweep's points are exactly Fire's for it, appended in sweep order; (*ends)[i] is the size
  // of *out after sweep i's points.
  void FireSweeps(const SceneCaster& caster, std::span<const Sweep> sweeps,
                  std::vector<LidarPoint>* out, std::vector<size_t>* ends);

  int64_t rays_cast() const { return rays_cast_; }
  // CPU seconds the casting threads have spent in Fire (rays, casting and noise), summed.
  double cast_cpu_s() const { return pool_->cpu_s(); }
  int64_t hits() const { return hits_; }

 private:
  LidarParams params_;
  double firing_period_ = 0;
  std::array<double, kHdl32eLasers> cos_elevation_{}, sin_elevation_{};  // of Hdl32eElevation(ring)
  std::vector<LidarPoint> points_;  // scratch of one Fire: every ray's point
  std::vector<char> hit_;           // and whether it has one
  std::unique_ptr<CastPool> pool_;  // params_.threads persistent casting threads
  int64_t rays_cast_ = 0, hits_ = 0;
};

}  // namespace rover::sim

#endif  // ROVER_SIM_LIDAR_H_
