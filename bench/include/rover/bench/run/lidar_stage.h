// The LiDAR as a stage of the loop that runs beside the physics: the lasers of a batch of
// physics steps are cast on threads of their own while the main thread integrates the next
// steps, so the LiDAR and the physics use both cores. Each step of a batch is fired exactly as
// sim::Lidar::Fire fires one step (its own interval and pose interpolation), all of the batch's
// rays in one hand-over to the casting threads (Lidar::FireSweeps), so the points do not
// depend on the batching; the loop collects a batch before it touches the map with it,
// in the same order whether the stage is threaded or not, so runs are the same bit for bit.
#ifndef ROVER_BENCH_RUN_LIDAR_STAGE_H_
#define ROVER_BENCH_RUN_LIDAR_STAGE_H_

#include <Eigen/Geometry>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "rover/sim/lidar.h"
#include "rover/sim/ray_caster.h"

namespace rover::bench {

// One physics step's share of the LiDAR: the lasers due in [t0, t1) from the sensor pose
// interpolated between pose0 and pose1, and where its points are in the batch's output.
struct LidarStep {
  double t0 = 0, t1 = 0;
  Eigen::Isometry3d pose0 = Eigen::Isometry3d::Identity(), pose1 = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d pose_error = Eigen::Isometry3d::Identity();  // carried for the caller
  size_t begin = 0, end = 0;  // filled by the stage: the step's points in the batch's output
};

class LidarStage {
 public:
  // `lidar` and `caster` must outlive the stage; with `threaded` false, Collect casts.
  LidarStage(sim::Lidar* lidar, const sim::SceneCaster* caster, bool threaded);
  ~LidarStage();
  LidarStage(const LidarStage&) = delete;
  LidarStage& operator=(const LidarStage&) = delete;

  // Starts casting `steps` in order. The previous batch must have been collected.
  void Submit(std::vector<LidarStep> steps);
  // Waits for the submitted batch; swaps its steps (with their point ranges) into `*steps` and
  // its points into `*points`, whose old contents the stage reuses. False, with both
  // untouched, when nothing was submitted. Rethrows what the cast threw.
  bool Collect(std::vector<LidarStep>* steps, std::vector<sim::LidarPoint>* points);

  double busy_s() const { return busy_s_; }  // wall time spent casting
  double wait_s() const { return wait_s_; }  // wall time Collect waited for the caster

 private:
  void Cast();
  void Loop();

  sim::Lidar* lidar_;
  const sim::SceneCaster* caster_;
  bool threaded_;
  bool submitted_ = false;  // a batch is out and not yet collected
  std::vector<LidarStep> steps_;
  std::vector<sim::LidarPoint> points_;
  std::vector<sim::Lidar::Sweep> sweeps_;  // Cast's scratch: the steps as the Lidar takes them
  std::vector<size_t> ends_;
  double busy_s_ = 0, wait_s_ = 0;

  std::mutex mu_;
  std::condition_variable cv_;
  bool has_job_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_RUN_LIDAR_STAGE_H_
