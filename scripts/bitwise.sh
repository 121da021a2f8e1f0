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

scenarios=("$here"/data/scenarios/*.toml)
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
echo "bitwise.sh: $runs runs, $files HDF5 files, all identical (work files in $work)"
