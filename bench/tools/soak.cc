// The soak: one long closed-loop run, measured as it goes. Every `window` seconds of simulated
// time it prints the real-time factor (over the window and since the start), the process's
// resident and peak memory and the terrain method's own memory against the area its data
// covers, as one row of a markdown table; the run's outcome at the end.
//
//   build/bin/rover_soak scenarios/soak/soak_strip.yaml roughness [window_s]
//
// The scenario for the 30-minute traverse is scenarios/soak/soak_strip.yaml (made by
// bench/tools/soak_scenario.py). A measurement, not a test: nothing is asserted.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "rover/bench/run/closed_loop.h"
#include "rover/bench/score/outcome.h"
#include "rover/scenarios/scenario.h"

namespace {

// kB of the named line of /proc/self/status ("VmRSS", "VmHWM"), as MB.
double StatusMb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::atof(line.c_str() + key.size() + 1) / 1024.0;
  }
  return 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: rover_soak SCENARIO METHOD [WINDOW_S]\n";
    return 2;
  }
  using Clock = std::chrono::steady_clock;
  const double window = argc > 3 ? std::atof(argv[3]) : 300.0;
  try {
    const rover::scenarios::Scenario s = rover::scenarios::LoadScenario(argv[1]);
    const auto t_build = Clock::now();
    const rover::bench::World world(s);
    const double build_s = std::chrono::duration<double>(Clock::now() - t_build).count();
    std::printf("soak: %s, %s, seed %llu; world built in %.1f s, %.0f MB resident\n\n",
                s.name.c_str(), argv[2], static_cast<unsigned long long>(s.seed), build_s,
                StatusMb("VmRSS"));
    std::printf("| sim min | wall s | RT window | RT total | RSS MB | peak RSS MB | map MB | "
                "map area km^2 | map MB per km^2 | x m |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    const auto wall0 = Clock::now();
    double next = window, last_t = 0, last_wall = 0;
    double x_now = 0;
    rover::bench::LoopOptions o;
    o.progress = [&](double, double x, double, double) { x_now = x; };
    o.observe_method = [&](double t, const rover::TerrainMethod& m) {
      if (t < next) return;
      next += window;
      const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
      const rover::CellBox b = m.DataBounds();
      const double cs = s.map.cell_size;
      const double area_km2 = b.empty() ? 0.0
                                        : static_cast<double>(b.cols()) *
                                              static_cast<double>(b.rows()) * cs * cs / 1e6;
      const double map_mb = static_cast<double>(m.counters().memory_bytes) / (1024.0 * 1024.0);
      std::printf("| %.0f | %.0f | %.2f | %.2f | %.0f | %.0f | %.1f | %.4f | %.0f | %.0f |\n",
                  t / 60.0, wall, (t - last_t) / (wall - last_wall), t / wall,
                  StatusMb("VmRSS"), StatusMb("VmHWM"), map_mb, area_km2,
                  area_km2 > 0 ? map_mb / area_km2 : 0.0, x_now);
      std::fflush(stdout);
      last_t = t;
      last_wall = wall;
    };
    const rover::bench::RunRecord r = rover::bench::RunClosedLoop(world, argv[2], o);
    std::printf("\nend: %s after %.0f s simulated, %.0f m driven (%s); wall %.0f s, RT %.2f, "
                "peak RSS %.0f MB\n",
                std::string(rover::bench::RunStatusName(r.status)).c_str(), r.time_s,
                r.distance_m, r.end_reason.c_str(), r.perf.wall_time_s,
                r.perf.wall_time_s > 0 ? r.perf.sim_time_s / r.perf.wall_time_s : 0.0,
                StatusMb("VmHWM"));
  } catch (const std::exception& e) {
    std::cerr << "rover_soak: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
