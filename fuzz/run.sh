#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ (clang, libFuzzer, ASan + UBSan) and runs each one for a
# while on a copy of its seed corpus (fuzz/corpus/TARGET). Exits 1 if any target found
# something: the input is kept under BUILD/findings/TARGET/ and the target's log under
# BUILD/logs/TARGET.log.
#
#   fuzz/run.sh                           every target for 20 s, two at a time, in ./build-fuzz
#   fuzz/run.sh --seconds 3600 fuzz_pcd   one target for an hour
#   fuzz/run.sh --runs 1000000 --corpus DIR fuzz_ply
#                                         a campaign of 10^6 executions, growing DIR/fuzz_ply
#                                         (created from the seeds if missing) instead of a copy
#
# Options: --seconds N (each target's time, default 20), --runs N (each target's executions;
# with --seconds too, whichever comes first), --jobs J (targets at once, default 2), --build DIR (default build-fuzz),
# --corpus DIR (keep the corpora there), --no-build (use the targets already built).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=""
runs=""
jobs=2
build=build-fuzz
corpus_root=""
do_build=1
targets=()
while (($#)); do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --corpus) corpus_root="$2"; shift 2 ;;
    --no-build) do_build=0; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    -*) echo "fuzz/run.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
if ((${#targets[@]} == 0)); then
  targets=(fuzz_pcd fuzz_ply fuzz_xyz fuzz_dem_png fuzz_dem_tiff fuzz_scenario fuzz_suite
           fuzz_summary)
fi

if ((do_build)); then
  start=$SECONDS
  # -O1 without NDEBUG: assertions stay on; ASan, UBSan and libFuzzer's coverage come from
  # ROVER_FUZZ (CMakeLists.txt).
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -DROVER_FUZZ=ON -DROVER_BUILD_TESTS=OFF \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DROVER_WERROR=ON >"$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
  if ! cmake --build "$build" --target "${targets[@]}" -j2 >"$build/build.log" 2>&1; then
    cat "$build/build.log"
    echo "fuzz/run.sh: build failed" >&2
    exit 1
  fi
  echo "fuzz: built ${#targets[@]} targets in $((SECONDS - start)) s"
fi

mkdir -p "$build/logs" "$build/findings"
# libFuzzer's own limits: 2 GB of memory (a single allocation above it is a finding too) and
# 10 s per input (a hang).
flags=(-rss_limit_mb=2048 -timeout=10 -print_final_stats=1)
# --runs alone: until that many executions; --seconds (default 20 without --runs) caps the time.
[[ -n "$runs" ]] && flags+=(-runs="$runs")
[[ -z "$runs" && -z "$seconds" ]] && seconds=20
[[ -n "$seconds" ]] && flags+=(-max_total_time="$seconds")

run_one() {
  local target=$1 corpus
  if [[ -n "$corpus_root" ]]; then
    corpus="$corpus_root/$target"
    [[ -d "$corpus" ]] || { mkdir -p "$corpus"; cp fuzz/corpus/"$target"/* "$corpus"/; }
  else
    corpus="$build/corpus/$target"
    rm -rf "$corpus"
    mkdir -p "$corpus"
    cp fuzz/corpus/"$target"/* "$corpus"/
  fi
  mkdir -p "$build/findings/$target"
  local status=0
  TMPDIR="$build" "$build/bin/$target" "${flags[@]}" \
    -artifact_prefix="$build/findings/$target/" "$corpus" >"$build/logs/$target.log" 2>&1 ||
    status=$?
  # The last coverage line and the final statistics.
  local cov execs rate
  cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "$build/logs/$target.log" | tail -1 || true)
  execs=$(grep -Eo 'stat::number_of_executed_units: [0-9]+' "$build/logs/$target.log" |
          grep -Eo '[0-9]+$' || echo "?")
  rate=$(grep -Eo 'exec/s: [0-9]+' "$build/logs/$target.log" | tail -1 | grep -Eo '[0-9]+$' ||
         echo "?")
  if ((status == 0)); then
    echo "fuzz: $target: OK, $execs executions ($rate/s), $cov"
  else
    echo "fuzz: $target: FINDING (exit $status), $execs executions, $cov;" \
         "input in $build/findings/$target/, log $build/logs/$target.log"
    grep -E 'ERROR|SUMMARY|finding|runtime error' "$build/logs/$target.log" | head -5 || true
  fi
  return $status
}

failed=0
pids=()
names=()
for target in "${targets[@]}"; do
  run_one "$target" &
  pids+=($!)
  names+=("$target")
  if ((${#pids[@]} >= jobs)); then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
exit $failed
