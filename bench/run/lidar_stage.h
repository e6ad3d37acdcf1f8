// The LiDAR as a stage of the loop that can run beside the physics: step k's lasers are cast
// on a thread of their own while the main thread integrates step k + 1, so the LiDAR and the
// physics use both cores. The loop collects step k's points before it touches the map at
// step k + 1 whether the stage is threaded or not, so the run is the same bit for bit.
#ifndef ROVER_BENCH_RUN_LIDAR_STAGE_H_
#define ROVER_BENCH_RUN_LIDAR_STAGE_H_

#include <Eigen/Geometry>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "sim/lidar.h"
#include "sim/ray_caster.h"

namespace rover::bench {

class LidarStage {
 public:
  // `lidar` and `caster` must outlive the stage; with `threaded` false, Collect casts.
  LidarStage(sim::Lidar* lidar, const sim::SceneCaster* caster, bool threaded);
  ~LidarStage();
  LidarStage(const LidarStage&) = delete;
  LidarStage& operator=(const LidarStage&) = delete;

  // Starts casting the lasers due in [t0, t1) (sim::Lidar::Fire). The previous job must have
  // been collected.
  void Submit(double t0, double t1, const Eigen::Isometry3d& pose0,
              const Eigen::Isometry3d& pose1);
  // Waits for the submitted job and swaps its points into `*points` (whose old contents the
  // stage reuses); false, and `*points` untouched, when nothing was submitted. Rethrows what
  // the cast threw.
  bool Collect(std::vector<sim::LidarPoint>* points);

  double busy_s() const { return busy_s_; }  // wall time spent casting
  double wait_s() const { return wait_s_; }  // wall time Collect waited for the caster

 private:
  struct Job {
    double t0 = 0, t1 = 0;
    Eigen::Isometry3d pose0, pose1;
  };
  void Cast(const Job& job);
  void Loop();

  sim::Lidar* lidar_;
  const sim::SceneCaster* caster_;
  bool threaded_;
  bool submitted_ = false;  // a job is out and not yet collected
  Job job_;
  std::vector<sim::LidarPoint> points_;
  double busy_s_ = 0, wait_s_ = 0;

  std::mutex mu_;
  std::condition_variable cv_;
  bool has_job_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_RUN_LIDAR_STAGE_H_
