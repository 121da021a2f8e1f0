#!/usr/bin/env bash
# Merges the N shard files of SHARD_DIR (from study.sbatch) into OUT.h5 (and its PNG):
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch SHARD_DIR N OUT.h5
#
# `slewlab merge` refuses shards of different studies, a missing shard and a duplicate,
# and leaves no OUT.h5 then. SLEWLAB names the binary [slewlab].
#SBATCH --job-name=slewlab-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slewlab-merge-%j.out
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "merge.sbatch: usage: merge.sbatch SHARD_DIR N OUT.h5" >&2
  exit 2
fi
dir=$1 n=$2 out=$3
shards=()
for ((i = 0; i < n; i++)); do shards+=("$dir/shard-$i-of-$n.h5"); done
exec "${SLEWLAB:-slewlab}" merge "$out" "${shards[@]}"
