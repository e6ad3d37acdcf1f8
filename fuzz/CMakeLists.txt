# fuzz/: libFuzzer targets of the readers of user files (issue 11), built with clang, ASan and
# UBSan when the project is configured with -DROVER_FUZZ=ON (fuzz/run.sh does it, in
# build-fuzz/). Only the readers are compiled here: the point clouds and DEMs of bench/io, the
# summary and suite readers, and scenarios/ with what it links; not MuJoCo's scene or the loop.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "ROVER_FUZZ needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (fuzz/run.sh does)")
endif()

# clang 14 does not take lambdas that capture structured bindings yet (C++20; clang 16 does).
# The core sources that have some are compiled by g++ in this build instead, without
# instrumentation (the planner reads no user file), and linked into rover_core as objects.
set(ROVER_FUZZ_GXX_SOURCES core/src/nav/path_planner.cc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(core_includes "$<TARGET_PROPERTY:rover_core,INCLUDE_DIRECTORIES>"
                  "$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>")
foreach(source ${ROVER_FUZZ_GXX_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  set(object ${CMAKE_CURRENT_BINARY_DIR}/${name}_gxx.o)
  set_source_files_properties(${CMAKE_SOURCE_DIR}/${source} DIRECTORY ${CMAKE_SOURCE_DIR}/core
                              PROPERTIES HEADER_FILE_ONLY ON)
  add_custom_command(
    OUTPUT ${object}
    COMMAND g++ -std=c++20 -O2 -g -fPIC "-I$<JOIN:${core_includes},;-I>"
            -MD -MF ${object}.d -c ${CMAKE_SOURCE_DIR}/${source} -o ${object}
    DEPENDS ${CMAKE_SOURCE_DIR}/${source}
    DEPFILE ${object}.d
    COMMAND_EXPAND_LISTS
    COMMENT "Compiling ${source} with g++ (clang 14 cannot)")
  add_custom_target(rover_core_gxx_${name} DEPENDS ${object})
  set_source_files_properties(${object} DIRECTORY ${CMAKE_SOURCE_DIR}/core
                              PROPERTIES EXTERNAL_OBJECT ON GENERATED ON)
  target_sources(rover_core PRIVATE ${object})
  add_dependencies(rover_core rover_core_gxx_${name})
endforeach()

find_package(nlohmann_json 3.10 REQUIRED)
find_package(GDAL 3.6 REQUIRED)
find_package(yaml-cpp 0.6 REQUIRED)

set(bench_dir ${CMAKE_SOURCE_DIR}/bench)
add_library(rover_fuzz_readers STATIC
  ${bench_dir}/cli/check_command.cc
  ${bench_dir}/common/atomic_file.cc
  ${bench_dir}/common/json_input.cc
  ${bench_dir}/common/suite_file.cc
  ${bench_dir}/io/point_cloud.cc
  ${bench_dir}/io/raster_io.cc
  ${bench_dir}/score/outcome.cc
  ${bench_dir}/score/statistics.cc
  ${bench_dir}/score/summary.cc
  ${bench_dir}/score/summary_tables.cc
)
target_include_directories(rover_fuzz_readers PUBLIC
  ${bench_dir}/include ${CMAKE_BINARY_DIR}/bench/generated)
target_link_libraries(rover_fuzz_readers
  PUBLIC rover_scenarios rover::core nlohmann_json::nlohmann_json opencv::core
  PRIVATE opencv::imgcodecs opencv::imgproc yaml-cpp)
rover_warnings(rover_fuzz_readers)

set(ROVER_FUZZ_TARGETS fuzz_pcd fuzz_ply fuzz_xyz fuzz_dem_png fuzz_dem_tiff fuzz_scenario
    fuzz_suite fuzz_summary)
foreach(target ${ROVER_FUZZ_TARGETS})
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE rover_fuzz_readers GDAL::GDAL)  # /vsimem/ inputs
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  rover_warnings(${target})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${ROVER_FUZZ_TARGETS})
