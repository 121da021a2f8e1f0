#!/usr/bin/env bash
# CI's real Slurm (issue 20): a one-node cluster on this machine (munge, slurmctld, slurmd:
# proctrack/linuxproc, task/none, no accounting, all state in a temporary folder), a
# 1000-sample Monte Carlo of fig4 (EI and eta +-10%, I_r +-5%) as a 4-task job array plus
# the dependent merge job (scripts/slurm/submit.sh), and the merged file checked against
# the same study run whole: byte for byte (the Monte Carlo's file holds no wall times).
# Then a task cancelled part-way and submitted again resumes from its journal, and the merge
# is checked again. The daemons it started are stopped by their pid files, whatever happens.
#
#   scripts/ci_slurm.sh [SLEWLAB_BINARY] [SAMPLES]
#
# Needs root (it installs Debian's slurmctld, slurmd, munge and slurm-client if missing,
# and runs the daemons as root).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$here/target/release/slewlab}")
samples=${2:-1000}
[ -x "$bin" ] || { echo "ci_slurm.sh: no slewlab binary at $bin (cargo build --release)" >&2; exit 2; }
if ! dpkg -s slurmctld slurmd slurm-client munge >/dev/null 2>&1; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

t=$(mktemp -d /tmp/slewlab-slurm.XXXXXX)
chmod 700 "$t"
mkdir -p "$t/munge" "$t/state" "$t/spool" "$t/work"
stop() {
  for d in slurmd slurmctld munged; do
    if [ -f "$t/$d.pid" ]; then kill "$(cat "$t/$d.pid")" 2>/dev/null || true; fi
  done
  sleep 1
  for d in slurmd slurmctld munged; do
    if [ -f "$t/$d.pid" ] && kill -0 "$(cat "$t/$d.pid")" 2>/dev/null; then kill -9 "$(cat "$t/$d.pid")" || true; fi
  done
}
fail() {
  echo "ci_slurm.sh: $*" >&2
  for log in slurmctld.log slurmd.log munged.log; do
    [ -f "$t/$log" ] && { echo "--- $log (last lines)"; tail -20 "$t/$log"; } >&2
  done
  echo "ci_slurm.sh: the cluster's files are kept in $t" >&2
  exit 1
}
trap stop EXIT

# munge, on a key and a socket of its own.
dd if=/dev/urandom of="$t/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$t/munge/munge.key"
munged --force --socket="$t/munge/socket" --key-file="$t/munge/munge.key" \
  --pid-file="$t/munged.pid" --log-file="$t/munged.log" --seed-file="$t/munge/seed"

host=$(uname -n | cut -d. -f1)
node=$(slurmd -C | head -1 | sed -E 's/^NodeName=[^ ]+ //')
cat >"$t/slurm.conf" <<EOF
ClusterName=slewlab-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$t/munge/socket
CredType=cred/munge
StateSaveLocation=$t/state
SlurmdSpoolDir=$t/spool
SlurmctldPidFile=$t/slurmctld.pid
SlurmdPidFile=$t/slurmd.pid
SlurmctldLogFile=$t/slurmctld.log
SlurmdLogFile=$t/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 $node State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$t/slurm.conf
slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start"
for _ in $(seq 60); do
  state=$(sinfo -h -o %T 2>/dev/null | head -1 || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail "the node is '$state', not idle, after 60 s"
echo "ci_slurm.sh: a one-node Slurm $(sinfo -V | cut -d' ' -f2) is up ($node)"

cd "$t/work"
sc=$here/data/scenarios/fig4_montecarlo.toml
study=(study montecarlo "$sc" --samples "$samples" --seed 20)
start=$(date +%s)
read -r array merge < <(SLEWLAB=$bin SBATCH_CPUS=1 bash "$here/scripts/slurm/submit.sh" 4 shards merged.h5 "${study[@]}")
echo "ci_slurm.sh: submitted array job $array (4 tasks) and merge job $merge"
# The unsharded study, on this machine meanwhile.
"$bin" "${study[@]}" --out whole.h5 --quiet >whole.out
for _ in $(seq 1200); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && echo "ci_slurm.sh: the jobs left the queue after $(($(date +%s) - start)) s"
for j in "$array" "$merge"; do
  st=$(scontrol show job "$j" 2>/dev/null | grep -oE 'JobState=[A-Z_]+' | sort -u | tr '\n' ' ')
  echo "ci_slurm.sh: job $j: $st"
  case $st in *COMPLETED*) ;; *) cat shards/*.out >&2 || true; fail "job $j did not complete: $st" ;; esac
  case $st in *FAILED* | *CANCELLED* | *TIMEOUT*) cat shards/*.out >&2 || true; fail "a task of job $j failed: $st" ;; esac
done
[ -f merged.h5 ] || { cat shards/*.out >&2 || true; fail "no merged.h5"; }
ls shards/shard-*-of-4.h5 | wc -l | grep -qx 4 || fail "not 4 shard files"
cmp merged.h5 whole.h5 || fail "the merged file differs from the unsharded run"
cmp merged.png whole.png || fail "the merged PNG differs from the unsharded run's"
grep -h "^ran\|most sensitive" whole.out
echo "ci_slurm.sh: $samples samples as 4 Slurm array tasks and a merge job: merged.h5 equals the unsharded run byte for byte"

# A task cancelled part-way (scancel sends SIGTERM, as a time limit does) and submitted again
# alone, as scripts/slurm/README.md says, resumes from its journal.
wait_jobs() {
  for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "job $1 still queued after 300 s"
}
small=(study montecarlo "$sc" --samples 200 --seed 21)
"$bin" "${small[@]}" --out whole2.h5 --quiet >/dev/null
mkdir -p cut
jid=$(SLEWLAB=$bin sbatch --parsable --array=0-1 --cpus-per-task=1 --output=cut/slurm-%A_%a.out \
  "$here/scripts/slurm/study.sbatch" cut "${small[@]}")
jid=${jid%%;*}
journal=cut/shard-1-of-2.h5.journal
for _ in $(seq 600); do
  [ -f "$journal" ] && [ "$(wc -l <"$journal")" -ge 6 ] && break
  sleep 0.1
done
scancel "${jid}_1"
wait_jobs "$jid"
[ -f cut/shard-1-of-2.h5 ] && fail "task 1 finished before it was cancelled"
held=$(($(wc -l <"$journal") - 1))
again=$(SLEWLAB=$bin sbatch --parsable --array=1 --cpus-per-task=1 --export=ALL,SHARDS=2 \
  --output=cut/slurm-%A_%a.out "$here/scripts/slurm/study.sbatch" cut "${small[@]}")
again=${again%%;*}
wait_jobs "$again"
grep -q "resuming: $held of the 100 variants of shard 1/2" "cut/slurm-${again}_1.out" ||
  { cat "cut/slurm-${again}_1.out" >&2; fail "the re-submitted task did not resume from its $held samples"; }
m=$(SLEWLAB=$bin sbatch --parsable --output=cut/merge-%j.out "$here/scripts/slurm/merge.sbatch" cut 2 merged2.h5)
wait_jobs "${m%%;*}"
cmp merged2.h5 whole2.h5 || { cat cut/*.out >&2; fail "the resumed shard's merge differs from the unsharded run"; }
echo "ci_slurm.sh: a task cancelled after $held of its 100 samples and submitted again resumed; the merge equals the unsharded run byte for byte"
trap - EXIT
stop
rm -rf "$t"
