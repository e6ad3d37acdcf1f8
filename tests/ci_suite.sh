#!/usr/bin/env bash
# CI regression of traversal outcomes: runs the CI suite and checks its summary against the
# committed baseline (results/ci/summary.json). Fails on any regression `check` reports.
# Usage: ci_suite.sh ROVER_BENCH SOURCE_DIR WORK_DIR
# To accept a new baseline (say in the commit message which outcomes changed and why):
#   build/bin/rover-bench suite scenarios/suites/ci.yaml --jobs 2 --out results/ci
set -euo pipefail
exe=$1 src=$2 work=$3
rm -rf "$work"
"$exe" suite "$src/scenarios/suites/ci.yaml" --jobs 2 --quiet --out "$work"
"$exe" check "$src/results/ci/summary.json" "$work/summary.json"
