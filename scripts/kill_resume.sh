#!/usr/bin/env bash
# Crash recovery, tried many times: runs fig4 (512 elements, 20 s, a checkpoint every 700
# steps), kills it with SIGKILL at a random moment, resumes it (or, killed before its first
# checkpoint, runs it again), and compares every dataset with an uninterrupted run's to the
# bit (h5diff, the root's attributes aside: wall_seconds differs).
#
#   scripts/kill_resume.sh [TRIALS] [SLEWLAB_BINARY]     (defaults: 50, target/release/slewlab)
#
# Needs h5diff (Debian's hdf5-tools). Prints one line per trial and a summary; exits 1 on
# the first difference.
set -euo pipefail
trials=${1:-50}
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${2:-$here/target/release/slewlab}")
command -v h5diff >/dev/null || { echo "kill_resume.sh: h5diff not found (apt-get install hdf5-tools)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
args=(run "$here/data/scenarios/fig4_pd.toml" --elements 512 --t-end 20 --checkpoint-every 700 -q)
start=$(date +%s%N)
"$bin" "${args[@]}" --out ref.h5
ms=$(( ($(date +%s%N) - start) / 1000000 ))
echo "uninterrupted run: ${ms} ms"
killed=0 resumed=0 rerun=0
for i in $(seq 1 "$trials"); do
  rm -f t.h5 t.h5.partial t.h5.checkpoint
  delay=$(( RANDOM % (ms + 1) ))
  "$bin" "${args[@]}" --out t.h5 & pid=$!
  sleep "$(printf '%d.%03d' $((delay / 1000)) $((delay % 1000)))"
  how="finished first"
  if kill -9 "$pid" 2>/dev/null; then killed=$((killed + 1)); how="killed at ${delay} ms"; fi
  wait "$pid" 2>/dev/null || true
  if [ ! -e t.h5 ]; then
    if "$bin" resume t.h5 -q 2>resume.err; then
      resumed=$((resumed + 1)); how="$how, resumed"
    elif grep -q "no checkpoint" resume.err; then
      rm -f t.h5.partial; "$bin" "${args[@]}" --out t.h5; rerun=$((rerun + 1)); how="$how before the first checkpoint, run again"
    else
      echo "trial $i: resume failed:"; cat resume.err; exit 1
    fi
  fi
  h5diff --exclude-attribute / ref.h5 t.h5 >diff.txt 2>&1 || { echo "trial $i ($how): DIFFERENT"; head -20 diff.txt; exit 1; }
  echo "trial $i: $how: bitwise equal"
done
echo "kill_resume.sh: $trials trials, $killed killed ($resumed resumed from a checkpoint, $rerun before the first), all bitwise equal to the uninterrupted run"
