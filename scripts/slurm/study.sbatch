#!/usr/bin/env bash
# One shard of a slewlab study, as a task of a Slurm job array: array task I of N runs
# `slewlab ARGS... --shard I/N` and writes SHARD_DIR/shard-I-of-N.h5.
#
#   sbatch --array=0-3 scripts/slurm/study.sbatch SHARD_DIR study montecarlo fig.toml --samples 10000 --seed 1
#
# N is the array's size (--array=0-(N-1)); to re-run single tasks of an array
# (--array=2,3), say the study's N with --export=ALL,SHARDS=N. A task killed or requeued
# part-way resumes from the journal beside its shard file. slewlab uses the task's
# CPUs (--cpus-per-task), not the whole node's. SLEWLAB names the binary [slewlab].
#SBATCH --job-name=slewlab-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=slewlab-shard-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "study.sbatch: submit as a job array: sbatch --array=0-(N-1) study.sbatch SHARD_DIR study KIND ARGS..." >&2
  exit 2
fi
dir=$1
shift
if [ -n "${SHARDS:-}" ]; then
  n=$SHARDS
elif [ "${SLURM_ARRAY_TASK_MIN:-0}" = 0 ] && [ "$((SLURM_ARRAY_TASK_MAX + 1))" = "${SLURM_ARRAY_TASK_COUNT:-0}" ]; then
  n=$((SLURM_ARRAY_TASK_MAX + 1))
else
  echo "study.sbatch: the array is not 0-(N-1) (min ${SLURM_ARRAY_TASK_MIN:-?}, max ${SLURM_ARRAY_TASK_MAX:-?}, count ${SLURM_ARRAY_TASK_COUNT:-?}); say N with --export=ALL,SHARDS=N" >&2
  exit 2
fi
mkdir -p "$dir"
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "${SLEWLAB:-slewlab}" "$@" --shard "$SLURM_ARRAY_TASK_ID/$n" --out "$dir/shard-$SLURM_ARRAY_TASK_ID-of-$n.h5" --quiet
