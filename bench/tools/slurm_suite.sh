#!/usr/bin/env bash
# One shard of a rover-bench suite as a Slurm job-array task: array task I of N runs
# `rover-bench suite SUITE --shard I/N --resume` into OUT/shard<I>. Submit the array, then a
# merge that starts once every task has succeeded:
#
#   JOBID=$(sbatch --parsable --array=1-8 bench/tools/slurm_suite.sh SUITE.yaml OUT)
#   sbatch --dependency=afterok:$JOBID --wrap "build/bin/rover-bench merge OUT/shard* --out OUT/all"
#
# The array must be 1-N (task IDs are the shard numbers). --resume makes a preempted or
# requeued task keep the worlds it had finished and rerun only the rest.
#
#   slurm_suite.sh SUITE.yaml OUT [ROVER_BENCH]   (default: $ROVER_BENCH, else build/bin/rover-bench)
#SBATCH --job-name=rover-suite
#SBATCH --array=1-4
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --output=rover-suite-%A_%a.log
set -euo pipefail

suite=${1:?usage: sbatch --array=1-N slurm_suite.sh SUITE.yaml OUT [ROVER_BENCH]}
out=${2:?usage: sbatch --array=1-N slurm_suite.sh SUITE.yaml OUT [ROVER_BENCH]}
bench=${3:-${ROVER_BENCH:-build/bin/rover-bench}}
shard=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array=1-N)}
count=${SLURM_ARRAY_TASK_COUNT:?not a Slurm array task (submit with sbatch --array=1-N)}

exec "$bench" suite "$suite" --quiet --resume --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$shard/$count" --out "$out/shard$shard"
