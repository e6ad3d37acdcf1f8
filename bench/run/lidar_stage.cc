#include "rover/bench/run/lidar_stage.h"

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

void LidarStage::Cast() {
  const auto t0 = Clock::now();
  points_.clear();
  sweeps_.clear();
  for (const LidarStep& s : steps_) sweeps_.push_back({s.t0, s.t1, s.pose0, s.pose1});
  lidar_->FireSweeps(*caster_, sweeps_, &points_, &ends_);
  size_t begin = 0;
  for (size_t k = 0; k < steps_.size(); ++k) {
    steps_[k].begin = begin;
    steps_[k].end = begin = ends_[k];
  }
  busy_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void LidarStage::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [this] { return has_job_ || stop_; });
    if (stop_) return;
    lock.unlock();
    try {
      Cast();
    } catch (...) {
      lock.lock();
      error_ = std::current_exception();
      lock.unlock();
    }
    lock.lock();
    has_job_ = false;
    cv_.notify_all();
  }
}

void LidarStage::Submit(std::vector<LidarStep> steps) {
  if (submitted_) {
    throw std::logic_error("LidarStage::Submit: the previous batch was not collected");
  }
  submitted_ = true;
  if (!threaded_) {
    steps_ = std::move(steps);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    steps_ = std::move(steps);
    has_job_ = true;
  }
  cv_.notify_all();
}

bool LidarStage::Collect(std::vector<LidarStep>* steps, std::vector<sim::LidarPoint>* points) {
  if (!submitted_) return false;
  submitted_ = false;
  if (threaded_) {
    const auto t0 = Clock::now();
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return !has_job_; });
    wait_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  } else {
    Cast();
  }
  steps->swap(steps_);
  points->swap(points_);
  return true;
}

}  // namespace rover::bench
