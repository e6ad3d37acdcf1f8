# bench/: the rover-bench command, readers and writers of user files, pictures and reports
# (OpenCV lives here), and the Google Benchmark micro-benchmarks.

# Debian ships OpenCV's modules as separate -dev packages; only the full libopencv-dev carries
# OpenCVConfig.cmake, so the modules used here are found directly (videoio: `run --video`).
find_path(OPENCV_INCLUDE_DIR opencv2/imgcodecs.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs videoio)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv::${module} UNKNOWN IMPORTED GLOBAL)
  set_target_properties(opencv::${module} PROPERTIES
    IMPORTED_LOCATION ${OPENCV_${module}_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${OPENCV_INCLUDE_DIR})
endforeach()
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

configure_file(common/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/rover/bench/version.h)

add_library(rover_bench_lib
  cli/check_command.cc
  cli/run_command.cc
  cli/map_command.cc
  cli/merge_command.cc
  cli/profile_command.cc
  cli/report_command.cc
  cli/scan_command.cc
  cli/scene_command.cc
  cli/terrain_command.cc
  common/atomic_file.cc
  common/interrupt.cc
  common/json_input.cc
  common/output_dir.cc
  common/scenario_setup.cc
  common/suite_file.cc
  io/point_cloud.cc
  io/raster_io.cc
  report/draw_internal.cc
  report/html_report.cc
  report/map_image.cc
  report/plots.cc
  report/regions.cc
  report/trajectory_image.cc
  run/closed_loop.cc
  run/lidar_stage.cc
  run/pose_error.cc
  run/run_video.cc
  score/features.cc
  score/map_quality.cc
  score/outcome.cc
  score/statistics.cc
  score/summary.cc
  score/summary_tables.cc
)
target_include_directories(rover_bench_lib PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(rover_bench_lib
  PUBLIC rover::core rover_scenarios nlohmann_json::nlohmann_json
         opencv::core  # pictures are cv::Mat
  PRIVATE opencv::imgcodecs opencv::imgproc opencv::videoio)
target_link_libraries(rover_bench_lib PUBLIC rover_sim)  # scene (MuJoCo)

add_executable(rover-bench cli/main.cc)
target_link_libraries(rover-bench PRIVATE rover_bench_lib CLI11::CLI11)

add_executable(example_dem tools/example_dem.cc)
# The soak (issue 11): one long run, memory and real-time factor every 5 simulated minutes.
add_executable(rover_soak tools/soak.cc)
target_link_libraries(rover_soak PRIVATE rover_bench_lib)
rover_warnings(rover_soak)
target_link_libraries(example_dem PRIVATE rover_bench_lib rover_terrain opencv::imgcodecs)

find_package(benchmark REQUIRED)
add_executable(rover_micro_bench micro/core_bench.cc)
target_link_libraries(rover_micro_bench PRIVATE rover::core benchmark::benchmark)
add_executable(rover_ray_bench micro/ray_bench.cc)  # the LiDAR's ray caster vs mj_ray
target_link_libraries(rover_ray_bench PRIVATE rover_sim rover_scenarios benchmark::benchmark)
target_compile_definitions(rover_ray_bench PRIVATE ROVER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
rover_warnings(rover_ray_bench)

rover_warnings(example_dem)
rover_warnings(rover-bench)
rover_warnings(rover_bench_lib)
rover_warnings(rover_micro_bench)
