cmake_minimum_required(VERSION 3.22)
project(rover_bench VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Simulation-in-the-loop test bench for rover terrain assessment")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(ROVER_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(ROVER_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ROVER_BUILD_BENCH "Build the rover-bench command and micro-benchmarks" ON)
# AddressSanitizer and UndefinedBehaviorSanitizer on every target. The test suite builds
# core's and scenarios' tests so in build/sanitized and runs them (tests/sanitized_tests.sh).
option(ROVER_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(ROVER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
option(ROVER_FUZZ "Build the libFuzzer targets of fuzz/ (clang; every target with ASan + UBSan)"
       OFF)

# Warnings for the project's own targets (not for third-party headers).
# -Wno-restrict: GCC 12 reports std::string concatenation at -O3 as overlapping memcpy, a
# known false positive (GCC bug 105329).
function(rover_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                         $<$<BOOL:${ROVER_WERROR}>:-Werror>)
endfunction()

# The version string recorded in every result file.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE ROVER_GIT_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT ROVER_GIT_VERSION)
  set(ROVER_GIT_VERSION "${PROJECT_VERSION}-unknown")
endif()

# The fuzz build instruments all the project's code it compiles (libFuzzer's coverage, ASan,
# UBSan), so the flags are set before any target; fuzz/CMakeLists.txt checks for clang.
if(ROVER_FUZZ)
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(scenarios)
if(ROVER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ROVER_FUZZ)
  add_subdirectory(fuzz)
endif()
if(ROVER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
