#!/usr/bin/env bash
# Submits a slewlab study as an N-task job array and a merge job that waits for it:
#
#   scripts/slurm/submit.sh N SHARD_DIR OUT.h5 study montecarlo fig.toml --samples 10000 --seed 1
#
# Prints the two job ids (array, merge). sbatch's own environment variables choose the
# partition, time limit and account (SBATCH_PARTITION, SBATCH_TIMELIMIT, SBATCH_ACCOUNT);
# SBATCH_CPUS (default 2) is each task's CPUs.
set -euo pipefail
if [ $# -lt 5 ]; then
  echo "submit.sh: usage: submit.sh N SHARD_DIR OUT.h5 study KIND ARGS..." >&2
  exit 2
fi
n=$1 dir=$2 out=$3
shift 3
case $n in '' | *[!0-9]* | 0) echo "submit.sh: N = $n: a number of shards >= 1" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir"
array=$(sbatch --parsable --array="0-$((n - 1))" --cpus-per-task="${SBATCH_CPUS:-2}" \
  --output="$dir/slewlab-shard-%A_%a.out" "$here/study.sbatch" "$dir" "$@")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$dir/slewlab-merge-%j.out" "$here/merge.sbatch" "$dir" "$n" "$out")
merge=${merge%%;*}
echo "$array $merge"
