#!/usr/bin/env bash
# core's and scenarios' GoogleTest suites built with -fsanitize=address,undefined
# (ROVER_SANITIZE) in a build directory of their own, then run: a sanitizer report, a leak or a
# failed test fails. ctest runs it as SanitizedCoreAndScenariosTests.
#
#   tests/sanitized_tests.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1
build=$2
# -O1 as the sanitizers advise, line tables for their reports, and assertions on (Eigen's
# index checks among them).
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DROVER_SANITIZE=ON \
      -DROVER_BUILD_BENCH=OFF -DROVER_WERROR=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j2 --target rover_core_tests rover_scenarios_tests \
      >"$build.build.log" 2>&1 || { tail -50 "$build.build.log"; exit 1; }
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Left out: four navigator drives of many seconds each (half the core suite's time), whose
# code the other navigation tests run too.
skip="SpeedControlTest.MonotonicInLocalRoughness:SpeedControlTest.MonotonicInUniformRoughness"
skip+=":SpeedControlTest.RobustFootprint:RecoveryTest.GetsOutOfADeadEndPocket"
status=0
echo "== rover_core_tests (ASan + UBSan)"
"$build/bin/rover_core_tests" --gtest_brief=1 --gtest_filter="-$skip" || status=1
echo "== rover_scenarios_tests (ASan + UBSan)"
"$build/bin/rover_scenarios_tests" --gtest_brief=1 || status=1
exit $status
