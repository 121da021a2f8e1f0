#!/usr/bin/env bash
# Issue 20's side-by-side bench: the same samples of fig4_montecarlo.toml (N = 64, 30 s, Radau
# IIA) as one `slewlab study montecarlo`, and as as many separate `slewlab run` processes of
# the scenario split over the machine's cores (xargs -P), each writing its HDF5 file. The two
# alternate, PAIRS times (so that a busy stretch of a shared machine falls on both), and the
# medians and their ratio are printed. A bench, not a test: nothing is asserted.
#
#   benches/montecarlo_vs_runs.sh [SAMPLES=1000] [PAIRS=3] [SLEWLAB=target/release/slewlab]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
samples=${1:-1000}
pairs=${2:-3}
bin=$(realpath "${3:-$here/target/release/slewlab}")
sc=$here/data/scenarios/fig4_montecarlo.toml
cores=$(nproc)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
mc=() runs=()
for p in $(seq "$pairs"); do
  t0=$(now)
  "$bin" study montecarlo "$sc" --samples "$samples" --seed "$p" --out "$work/mc.h5" --force --quiet >/dev/null
  t1=$(now)
  rm -rf "$work/runs" && mkdir "$work/runs"
  seq 0 $((samples - 1)) | xargs -P "$cores" -I{} "$bin" run "$sc" --out "$work/runs/{}.h5" --quiet
  t2=$(now)
  mc+=("$(awk "BEGIN {printf \"%.2f\", $t1 - $t0}")") runs+=("$(awk "BEGIN {printf \"%.2f\", $t2 - $t1}")")
  echo "pair $p: study montecarlo ${mc[-1]} s, $samples runs over $cores cores ${runs[-1]} s"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m=$(median "${mc[@]}") r=$(median "${runs[@]}")
echo "median of $pairs: study montecarlo $m s, separate runs $r s: the study is $(awk "BEGIN {printf \"%.2f\", $r / $m}")x faster"
