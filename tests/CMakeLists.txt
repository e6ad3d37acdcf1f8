# GoogleTest suites, mirroring the modules: tests/core tests core/, tests/sim sim/,
# tests/scenarios scenarios/, tests/bench bench/.
find_package(GTest REQUIRED)
# core's and scenarios' tests again, under AddressSanitizer and UndefinedBehaviorSanitizer
# (ROVER_SANITIZE, a build of their own in build/sanitized): any report fails the test.
if(NOT ROVER_SANITIZE)
  add_test(NAME SanitizedCoreAndScenariosTests
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sanitized_tests.sh ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR}/sanitized)
  set_tests_properties(SanitizedCoreAndScenariosTests PROPERTIES TIMEOUT 1500)
endif()

if(ROVER_BUILD_BENCH)
  find_package(TIFF REQUIRED)
endif()
include(GoogleTest)

add_library(rover_test_support STATIC support/analytic_terrain.cc)
target_include_directories(rover_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
target_link_libraries(rover_test_support PUBLIC rover::core GTest::gtest)
rover_warnings(rover_test_support)
# DEMs made through GDAL (and its gdal_translate) for the readers' tests.
find_package(GDAL 3.6 REQUIRED)
add_library(rover_test_gdal STATIC support/gdal_dem.cc)
target_include_directories(rover_test_gdal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/include)
target_link_libraries(rover_test_gdal PUBLIC GTest::gtest PRIVATE GDAL::GDAL)
rover_warnings(rover_test_gdal)

file(GLOB core_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*_test.cc)
add_executable(rover_core_tests ${core_test_sources})
target_link_libraries(rover_core_tests PRIVATE rover_test_support GTest::gmock GTest::gtest_main)
rover_warnings(rover_core_tests)
gtest_discover_tests(rover_core_tests DISCOVERY_TIMEOUT 60)

file(GLOB sim_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*_test.cc)
add_executable(rover_sim_tests ${sim_test_sources})
target_link_libraries(rover_sim_tests PRIVATE rover_sim GTest::gmock GTest::gtest_main)
target_compile_definitions(rover_sim_tests PRIVATE ROVER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
rover_warnings(rover_sim_tests)
gtest_discover_tests(rover_sim_tests DISCOVERY_TIMEOUT 60)

file(GLOB scenarios_test_sources CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*_test.cc)
add_executable(rover_scenarios_tests ${scenarios_test_sources})
target_link_libraries(rover_scenarios_tests PRIVATE rover_scenarios rover_test_gdal GTest::gmock
                      GTest::gtest_main)
target_compile_definitions(rover_scenarios_tests PRIVATE ROVER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
rover_warnings(rover_scenarios_tests)
gtest_discover_tests(rover_scenarios_tests DISCOVERY_TIMEOUT 60)

if(ROVER_BUILD_BENCH)
  file(GLOB bench_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_test.cc)
  add_executable(rover_bench_tests ${bench_test_sources})
  target_link_libraries(rover_bench_tests PRIVATE rover_bench_lib rover_test_support rover_test_gdal
                        opencv::imgcodecs opencv::videoio opencv::core TIFF::TIFF
                        GTest::gmock GTest::gtest_main)
  target_compile_definitions(rover_bench_tests PRIVATE
    ROVER_BENCH_EXE="$<TARGET_FILE:rover-bench>"
    ROVER_EXAMPLE_DEM_EXE="$<TARGET_FILE:example_dem>"
    ROVER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(rover_bench_tests rover-bench example_dem)
  gtest_discover_tests(rover_bench_tests DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  rover_warnings(rover_bench_tests)
endif()

# core/ as an installed CMake package, used by a project of its own.
add_test(NAME CorePackage.FindPackageFromAnotherProject
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/package
                 -DBUILD=${CMAKE_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package_check
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.cmake)

# The CI suite of short scenarios against its committed baseline (results/ci/summary.json).
if(ROVER_BUILD_BENCH)
  add_test(NAME CiSuite.NoRegressionAgainstBaseline
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci_suite.sh $<TARGET_FILE:rover-bench>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/ci_suite)
  set_tests_properties(CiSuite.NoRegressionAgainstBaseline PROPERTIES TIMEOUT 1500 PROCESSORS 2)
endif()

# The README's bad-input table is what the binary says now, and every bad input ends in exit
# 2 with one message and nothing written (bench/tools/bad_input_table.py).
if(ROVER_BUILD_BENCH)
  add_test(NAME BadInputTable
           COMMAND python3 ${CMAKE_SOURCE_DIR}/bench/tools/bad_input_table.py
                   $<TARGET_FILE:rover-bench> --check ${CMAKE_SOURCE_DIR}/README.md)
endif()

# The documentation against the repository (tests/docs_test.py): no pointer to the original
# specification, every link and anchor of README.md, docs/ and scenarios/*.md (and every docs/
# pointer in the code) resolves, every field of the output files is in docs/outputs.md (the
# committed results and fresh short outputs of this build), and docs/img/ is current.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(ROVER_BUILD_BENCH)
  add_test(NAME DocsTest COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.py
                                 ${CMAKE_SOURCE_DIR} $<TARGET_FILE:rover-bench>)
else()
  add_test(NAME DocsTest COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.py
                                 ${CMAKE_SOURCE_DIR})
endif()
set_tests_properties(DocsTest PROPERTIES TIMEOUT 120)

# The report (index.html) of a small suite opened from disk by headless Chromium: a row per
# run, every link on disk, nothing from the network, a screenshot that is not blank, the sort
# and filter scripts, the <video> element (tests/report_browser_test.py).
if(ROVER_BUILD_BENCH)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME Report.OpensInHeadlessChromium
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.py
                   $<TARGET_FILE:rover-bench> ${CMAKE_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/report_browser)
  set_tests_properties(Report.OpensInHeadlessChromium PROPERTIES TIMEOUT 900 PROCESSORS 2)
endif()

# The fuzz targets (fuzz/), each run for 20 s on its seed corpus, two at a time, from a clang
# build of their own (fuzz/run.sh builds it): a finding fails the test.
if(ROVER_BUILD_BENCH AND NOT ROVER_FUZZ)
  add_test(NAME Fuzz.ReadersRunCleanOnTheirSeeds
           COMMAND bash ${CMAKE_SOURCE_DIR}/fuzz/run.sh --seconds 20
                   --build ${CMAKE_BINARY_DIR}/fuzz-build)
  set_tests_properties(Fuzz.ReadersRunCleanOnTheirSeeds PROPERTIES TIMEOUT 1200 PROCESSORS 2)
endif()
