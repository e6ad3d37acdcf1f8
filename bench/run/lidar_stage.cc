#include "bench/run/lidar_stage.h"

#include <chrono>
#include <stdexcept>
#include <utility>

namespace rover::bench {

using Clock = std::chrono::steady_clock;

LidarStage::LidarStage(sim::Lidar* lidar, const sim::SceneCaster* caster, bool threaded)
    : lidar_(lidar), caster_(caster), threaded_(threaded) {
  if (threaded_) thread_ = std::thread([this] { Loop(); });
}

LidarStage::~LidarStage() {
  if (!threaded_) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void LidarStage::Cast(const Job& job) {
  const auto t0 = Clock::now();
  points_.clear();
  lidar_->Fire(*caster_, job.t0, job.t1, job.pose0, job.pose1, &points_);
  busy_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void LidarStage::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [this] { return has_job_ || stop_; });
    if (stop_) return;
    lock.unlock();
    try {
      Cast(job_);
    } catch (...) {
      error_ = std::current_exception();
    }
    lock.lock();
    has_job_ = false;
    cv_.notify_all();
  }
}

void LidarStage::Submit(double t0, double t1, const Eigen::Isometry3d& pose0,
                        const Eigen::Isometry3d& pose1) {
  if (submitted_) throw std::logic_error("LidarStage::Submit: the previous job was not collected");
  submitted_ = true;
  if (!threaded_) {
    job_ = {t0, t1, pose0, pose1};
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = {t0, t1, pose0, pose1};
    has_job_ = true;
  }
  cv_.notify_all();
}

bool LidarStage::Collect(std::vector<sim::LidarPoint>* points) {
  if (!submitted_) return false;
  submitted_ = false;
  if (!threaded_) {
    Cast(job_);
    points->swap(points_);
    return true;
  }
  const auto t0 = Clock::now();
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return !has_job_; });
  wait_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  points->swap(points_);
  return true;
}

}  // namespace rover::bench
