#!/usr/bin/env bash
# The loop benchmark: where the wall time of a closed-loop run goes, stage by stage, measured
# the same way before and after any change (the README's speed section is this script's output).
#
#   bench/tools/loop_bench.sh [--repeat N] [--reference] [--big] [--out DIR]
#
# - marscape, roughness then PTA, one run at a time (nothing else should run: the stages are
#   wall times), N times (default 3): `rover-bench profile` of each repetition;
# - --big: the same features in a 240 m x 240 m world (a 230 m drive), roughness and PTA, once:
#   the cost must follow the drive, not the world's area;
# - --reference: the whole reference study (scenarios/suites/reference.yaml, 240 runs, two at a
#   time) and its wall time.
# Writes DIR/loop_bench.md (default /tmp/loop-bench) and prints it. Build first (./setup.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
exe=build/bin/rover-bench
repeat=3 reference=0 big=0 out=/tmp/loop-bench
while [[ $# -gt 0 ]]; do
  case $1 in
    --repeat) repeat=$2; shift 2 ;;
    --reference) reference=1; shift ;;
    --big) big=1; shift ;;
    --out) out=$2; shift 2 ;;
    *) echo "loop_bench.sh: unknown argument '$1' (expected --repeat N, --reference, --big, --out DIR)" >&2; exit 2 ;;
  esac
done
[[ $repeat =~ ^[1-9][0-9]*$ ]] || { echo "loop_bench.sh: --repeat '$repeat': a positive integer expected" >&2; exit 2; }
[[ -x $exe ]] || { echo "loop_bench.sh: $exe not found: run ./setup.sh first" >&2; exit 2; }
rm -rf "$out"
mkdir -p "$out"
report=$out/loop_bench.md
{
  echo "# Loop benchmark"
  echo
  echo "$(date -u +%Y-%m-%dT%H:%MZ), $(git describe --always --dirty 2>/dev/null || echo unknown)," \
    "$(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')," \
    "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
} > "$report"

profile_of() {  # title, run directory
  {
    echo
    echo "## $1"
    echo
    "$exe" profile "$2" | sed -n '/^| scenario/,/^$/p'
  } >> "$report"
}

for ((i = 1; i <= repeat; ++i)); do
  for method in roughness pta; do
    "$exe" run scenarios/marscape.yaml --method "$method" --quiet --out "$out/marscape-$i-$method"
    profile_of "marscape, $method, repetition $i of $repeat" "$out/marscape-$i-$method"
  done
done

if ((big)); then
  for method in roughness pta; do
    "$exe" run scenarios/marscape.yaml --method "$method" --quiet --out "$out/big-$method" \
      --set 'terrain.size=[240, 240]' --set 'rover.start=[-115, 0, 0]' \
      --set 'mission.waypoints=[[115, 0]]' --set mission.timeout=200
    profile_of "marscape's features in a 240 m world (230 m drive), $method" "$out/big-$method"
  done
fi

if ((reference)); then
  start=$(date +%s)
  "$exe" suite scenarios/suites/reference.yaml --jobs 2 --quiet --out "$out/reference"
  wall=$(($(date +%s) - start))
  profile_of "the reference study (240 runs, --jobs 2): $((wall / 60)) min $((wall % 60)) s wall" \
    "$out/reference"
fi
cat "$report"
