#include "rover/bench/score/outcome.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rover::bench {
namespace {

constexpr std::array<std::string_view, 6> kStatusNames = {"goal",    "timeout",  "stuck",
                                                          "tipover", "diverged", "error"};

}  // namespace

std::string_view RunStatusName(RunStatus status) {
  return kStatusNames[static_cast<size_t>(status)];
}

std::optional<RunStatus> ParseRunStatus(std::string_view name) {
  for (size_t k = 0; k < kStatusNames.size(); ++k) {
    if (kStatusNames[k] == name) return static_cast<RunStatus>(k);
  }
  return std::nullopt;
}

int RunStatusRank(RunStatus status) { return static_cast<int>(status); }

double OptimalTime(double length_m, double max_speed) {
  if (!(length_m >= 0.0) || !std::isfinite(length_m)) {
    std::ostringstream m;
    m << "OptimalTime: length_m = " << length_m << ", expected a finite value >= 0";
    throw std::invalid_argument(m.str());
  }
  if (!(max_speed > 0.0) || !std::isfinite(max_speed)) {
    std::ostringstream m;
    m << "OptimalTime: max_speed = " << max_speed << ", expected a finite value > 0 m/s";
    throw std::invalid_argument(m.str());
  }
  return length_m / max_speed;
}

double BarnScore(bool reached_goal, int collisions, double time_s, double t_opt) {
  if (!(t_opt > 0.0) || !std::isfinite(t_opt)) {
    std::ostringstream m;
    m << "BarnScore: t_opt = " << t_opt << " s, expected a finite value > 0";
    throw std::invalid_argument(m.str());
  }
  if (collisions < 0) {
    throw std::invalid_argument("BarnScore: collisions = " + std::to_string(collisions) +
                                ", expected >= 0");
  }
  if (!(time_s >= 0.0)) {
    std::ostringstream m;
    m << "BarnScore: time_s = " << time_s << " s, expected >= 0";
    throw std::invalid_argument(m.str());
  }
  if (!reached_goal || collisions > 0) return 0.0;
  return t_opt / std::clamp(time_s, 2.0 * t_opt, 8.0 * t_opt);
}

}  // namespace rover::bench
