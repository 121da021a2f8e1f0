#!/usr/bin/env bash
# Instructions per step, counted by cachegrind (repeatable on a shared machine, unlike
# seconds): for each binary given, `slewlab bench` on the embedded fig4 at N = 64 and
# N = 4096 under Newmark and Radau IIA. A step's count is the difference between a run of
# S2 and one of S1 steps, divided by S2 - S1, so the set-up (assembly, factorizations) cancels.
#
#   scripts/instructions.sh BINARY [BINARY...]
set -euo pipefail
command -v valgrind >/dev/null || { echo "instructions.sh: valgrind not found" >&2; exit 2; }
s1=${S1:-200}
s2=${S2:-1200}
count() { # binary integrator elements steps
  valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
    "$1" bench --integrator "$2" --elements "$3" --steps "$4" --blocks 1 2>&1 >/dev/null |
    awk '/I *refs:/ {gsub(",", "", $NF); print $NF}'
}
printf '%-40s %-8s %6s %14s\n' binary scheme N instr/step
for bin in "$@"; do
  for integ in newmark radau; do
    for n in 64 4096; do
      a=$(count "$bin" "$integ" "$n" "$s1")
      b=$(count "$bin" "$integ" "$n" "$s2")
      printf '%-40s %-8s %6s %14.1f\n' "$bin" "$integ" "$n" "$(echo "($b - $a) / ($s2 - $s1)" | bc -l)"
    done
  done
done
