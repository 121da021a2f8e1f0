#!/usr/bin/env bash
# Shows that two slewlab binaries write bitwise-identical results: every scenario in
# data/scenarios (and the embedded default) under every integrator, and the Radau IIA and
# Gauss-Legendre runs once more with the real stage solve, each with checkpoints. Every
# dataset and every attribute must be equal, apart from the root's `wall_seconds`; the
# summaries printed on stdout must be equal apart from their wall-clock line.
#
#   scripts/bitwise.sh OLD_BINARY NEW_BINARY [WORKDIR]
#
# A reference binary comes from any revision, e.g.
#   git worktree add /tmp/base <rev> && (cd /tmp/base && cargo build --release)
# Needs h5diff and h5dump (Debian's hdf5-tools). Exits 1 on the first difference.
set -euo pipefail
old=$(realpath "$1")
new=$(realpath "$2")
work=${3:-$(mktemp -d)}
here=$(cd "$(dirname "$0")/.." && pwd)
command -v h5diff >/dev/null || { echo "bitwise.sh: h5diff not found (apt-get install hdf5-tools)" >&2; exit 2; }
mkdir -p "$work/old" "$work/new"

# Every scenario, the nonlinear, prescribed, sampled and uncertainty ones included (a
# scheme a scenario refuses is compared by its error message), but those that use keys the
# old binary does not know (`[[beam]]`, `tip_offset`: issue 28), which it refuses as such
# ("is not a key here", or `[plant]` "missing field" without its beam), a model it does not
# carry several beams with, or a tip body it does not carry under the geometrically exact
# model ("must be 0 with plant.model"); they are listed as new.
scenarios=()
for f in "$here"/data/scenarios/*.toml; do
  if "$old" run "$f" --t-end 0.001 --out "$work/probe.h5" --force >/dev/null 2>"$work/probe.err" ||
    ! grep -q 'is not a key here\|unknown field\|missing field\|several beams run with the linear model only\|must be 0 with plant.model = "nonlinear"' "$work/probe.err"; then
    scenarios+=("$f")
  else
    echo "new: $(basename "$f" .toml) (the old binary does not know its keys or refuses them)"
  fi
done
rm -f "$work/probe.h5" "$work/probe.err"
cases=()
for sc in default "${scenarios[@]}"; do
  for integ in newmark hht gauss radau; do
    cases+=("$sc|$integ|")
  done
  for integ in gauss radau; do
    cases+=("$sc|$integ|real")
  done
done

runs=0 files=0
for c in "${cases[@]}"; do
  IFS='|' read -r sc integ stage <<<"$c"
  name=$(basename "$sc" .toml)-$integ${stage:+-$stage}
  input=()
  if [ "$sc" != default ]; then
    if [ -n "$stage" ]; then
      # The stage solve is a scenario key: a copy with `[numerics] stage_solve = "real"`.
      if grep -q '^\[numerics\]' "$sc"; then
        sed 's/^\[numerics\]/[numerics]\nstage_solve = "real"/' "$sc" >"$work/$name.toml"
      else
        { cat "$sc"; printf '\n[numerics]\nstage_solve = "real"\n'; } >"$work/$name.toml"
      fi
      input=(run "$work/$name.toml")
    else
      input=(run "$sc")
    fi
  elif [ -n "$stage" ]; then
    continue
  fi
  for side in old new; do
    bin=$old; [ $side = new ] && bin=$new
    set +e
    "$bin" "${input[@]}" --integrator "$integ" --checkpoint-every 997 --save-every 3 \
      --out "$work/$side/$name.h5" --force >"$work/$side/$name.out" 2>"$work/$side/$name.err"
    echo "exit $?" >>"$work/$side/$name.err"
    set -e
    # The wall-clock figures differ from run to run, and each side names its own folder.
    sed -i -E -e 's/in [0-9.]+ s wall \([0-9]+ steps\/s\)/in (wall)/' -e "s#$work/$side/#$work/SIDE/#g" \
      "$work/$side/$name.out" "$work/$side/$name.err"
  done
  runs=$((runs + 1))
  for f in out err; do
    if ! cmp -s "$work/old/$name.$f" "$work/new/$name.$f"; then
      echo "DIFFERENT: $name.$f"; diff "$work/old/$name.$f" "$work/new/$name.$f" | head -20; exit 1
    fi
  done
  if [ -f "$work/old/$name.h5" ] || [ -f "$work/new/$name.h5" ]; then
    h5diff --exclude-attribute / "$work/old/$name.h5" "$work/new/$name.h5" >"$work/$name.h5diff" 2>&1 || {
      echo "DIFFERENT: $name.h5 (datasets or their attributes)"; head -20 "$work/$name.h5diff"; exit 1; }
    for side in old new; do
      h5dump -A -g / "$work/$side/$name.h5" | tail -n +2 | awk '/ATTRIBUTE "wall_seconds"/{skip=1} skip&&/^   }/{skip=0; next} !skip' >"$work/$side/$name.attrs"
    done
    cmp -s "$work/old/$name.attrs" "$work/new/$name.attrs" || {
      echo "DIFFERENT: $name.h5 (root attributes)"; diff "$work/old/$name.attrs" "$work/new/$name.attrs" | head; exit 1; }
    files=$((files + 1))
  fi
  echo "same: $name ($(tail -1 "$work/new/$name.err"))"
done
# The analyses: their tables on stdout and their HDF5 files (no timings in either, but
# the study's costs, which are left out).
fig4=$here/data/scenarios/fig4_pd.toml
analyses=(
  "modes|modes $fig4 --exact --count 6"
  "modes-json|modes $fig4 --json --count 4"
  "compare|compare-modal $fig4 --modes 1,2,4 --elements 32 --t-end 3"
  "gains|study gains $fig4 --key k --values 0.3,0.55,1 --t-end 3"
  "decay|study decay $fig4 $here/data/scenarios/fig5_filter.toml --elements 16 --t-end 4"
  "mesh|study mesh $fig4 --elements 8,16,32 --t-end 2 --quiet"
  "dt|study dt $fig4 --dt 0.004,0.002,0.001 --elements 8 --t-end 1 --quiet"
  "sampling|study sampling $here/data/scenarios/fig4_sampled.toml --periods 0.01,0.02 --elements 8 --t-end 2"
  "montecarlo|study montecarlo $here/data/scenarios/fig4_montecarlo.toml --samples 20 --seed 3 --elements 8 --t-end 2 --quiet"
)
for a in "${analyses[@]}"; do
  IFS='|' read -r name cmd <<<"$a"
  for side in old new; do
    bin=$old; [ $side = new ] && bin=$new
    out=()
    case $name in modes*) ;; *) out=(--out "$work/$side/$name.h5" --force) ;; esac
    # shellcheck disable=SC2086
    "$bin" $cmd "${out[@]}" >"$work/$side/$name.out" 2>&1 || echo "exit $?" >>"$work/$side/$name.out"
    sed -i -E -e "s#$work/$side/#$work/SIDE/#g" -e '/^ *(elements|dt) .*steps\/s/d' "$work/$side/$name.out"
  done
  if [ "$name" = mesh ] || [ "$name" = dt ]; then
    # The cost columns are wall-clock: compare the errors and orders only.
    for side in old new; do awk '{print $1, $2, $3, $4, $5}' "$work/$side/$name.out" >"$work/$side/$name.cols"; done
    cmp -s "$work/old/$name.cols" "$work/new/$name.cols" || { echo "DIFFERENT: $name"; diff "$work/old/$name.out" "$work/new/$name.out" | head; exit 1; }
  else
    cmp -s "$work/old/$name.out" "$work/new/$name.out" || { echo "DIFFERENT: $name"; diff "$work/old/$name.out" "$work/new/$name.out" | head; exit 1; }
  fi
  if [ -f "$work/old/$name.h5" ]; then
    # A convergence study's costs are wall-clock times.
    skip=()
    case $name in mesh | dt) skip=(--exclude-path /cost) ;; esac
    h5diff "${skip[@]}" "$work/old/$name.h5" "$work/new/$name.h5" >/dev/null || { echo "DIFFERENT: $name.h5"; exit 1; }
  fi
  echo "same: $name"
done
echo "bitwise.sh: $runs runs, $files HDF5 files and ${#analyses[@]} analyses, all identical (work files in $work)"
