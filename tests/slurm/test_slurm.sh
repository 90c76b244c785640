#!/bin/bash
# The Slurm path for real: a one-node cluster on this machine (munged, slurmctld, slurmd on loopback, 2 CPUs,
# every file in a temporary folder), a 4-task array of a 40-world campaign (scripts/slurm/campaign.sbatch)
# and the merge job after it (merge.sbatch, --dependency=afterok), then the merged folder against one
# unsharded run of the same campaign: eval.json, trials.csv and shard.json byte for byte (cmp).
#
#   test_slurm.sh GRASPFLOW SOURCE_DIR [WORLDS]       exit 0 pass, 1 fail, 77 skipped (with why)
#
# Every daemon runs in the foreground as a child of this script and is stopped by its PID on every way out
# (trap). Where a daemon cannot start here, the test prints why (its log) and exits 77, which ctest reports
# as skipped (SKIP_RETURN_CODE), never as passed.
set -uo pipefail
cli=$(realpath "${1:?usage: test_slurm.sh GRASPFLOW SOURCE_DIR [WORLDS]}")
src=$(realpath "${2:?usage: test_slurm.sh GRASPFLOW SOURCE_DIR [WORLDS]}")
worlds=${3:-40}
tasks=4
wait_s=${GF_SLURM_WAIT_S:-900}  # bound on the array and the merge together

skip() {
  echo "SKIPPED: $*"
  exit 77
}
for b in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$b" >/dev/null || skip "$b not installed (make deps installs slurm-wlm and munge)"
done

tmp=$(mktemp -d /tmp/gf_slurm.XXXXXX)
pids=()
jobs_submitted=()
status=1
cleanup() {
  trap - EXIT INT TERM
  if [ ${#jobs_submitted[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    scancel "${jobs_submitted[@]}" 2>/dev/null
  fi
  # Daemons in reverse order of start: slurmd, slurmctld, munged; each by its PID, SIGTERM then SIGKILL.
  for ((k = ${#pids[@]} - 1; k >= 0; --k)); do
    p=${pids[k]}
    kill -TERM "$p" 2>/dev/null || continue
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null && echo "killed $p (did not stop on SIGTERM)"
    wait "$p" 2>/dev/null
  done
  if [ "$status" = 0 ]; then rm -rf "$tmp"; else echo "files kept in $tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

show_log() { [ -f "$1" ] && { echo "--- $1 (last 15 lines)"; tail -n 15 "$1"; }; }

# Free loopback ports for slurmctld and slurmd.
read -r port_ctld port_d < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')

mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/jobs"
chmod 700 "$tmp/munge"
mungekey -c -k "$tmp/munge/munge.key" -b 1024 >/dev/null 2>&1 || skip "mungekey could not make a key"
munged -F -f -S "$tmp/munge/sock" --key-file="$tmp/munge/munge.key" --log-file="$tmp/log/munged.log" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/seed" &
pids+=($!)
for _ in $(seq 50); do [ -S "$tmp/munge/sock" ] && break; sleep 0.1; done
if ! [ -S "$tmp/munge/sock" ] || ! munge -S "$tmp/munge/sock" -n | unmunge -S "$tmp/munge/sock" >/dev/null 2>&1; then
  show_log "$tmp/log/munged.log"
  skip "munged did not start (log above)"
fi

export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=gftest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port_ctld
SlurmdPort=$port_d
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
if ! scontrol ping 2>/dev/null | grep -q UP; then
  show_log "$tmp/log/slurmctld.log"; show_log "$tmp/log/slurmctld.out"
  skip "slurmctld did not start (logs above)"
fi
slurmd -D -f "$SLURM_CONF" -N localhost >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 150); do sinfo -h -o %t 2>/dev/null | grep -q '^idle' && break; sleep 0.2; done
if ! sinfo -h -o %t 2>/dev/null | grep -q '^idle'; then
  show_log "$tmp/log/slurmd.log"; show_log "$tmp/log/slurmd.out"; sinfo 2>&1
  skip "slurmd did not register its node as idle (logs above)"
fi
echo "cluster up: munged, slurmctld (port $port_ctld), slurmd (port $port_d), PIDs ${pids[*]}"

cd "$src" || exit 1
export GRASPFLOW="$cli"
t0=$(date +%s)
jid=$(sbatch --parsable --array=0-$((tasks - 1)) -o "$tmp/jobs/%A_%a.out" \
  scripts/slurm/campaign.sbatch "$tmp/run" --trials "$worlds" --seed 1) || { echo "FAIL: sbatch of the array"; exit 1; }
jobs_submitted+=("$jid")
mid=$(sbatch --parsable --dependency=afterok:"$jid" -o "$tmp/jobs/merge_%j.out" \
  scripts/slurm/merge.sbatch "$tmp/run" "$tasks") || { echo "FAIL: sbatch of the merge"; exit 1; }
jobs_submitted+=("$mid")
echo "submitted array $jid ($tasks tasks, $worlds worlds) and merge $mid (afterok:$jid)"

# While Slurm runs the shards (2 CPUs: two tasks at a time), the unsharded run for comparison would compete
# for the same 2 cores; it runs after them instead.
deadline=$((t0 + wait_s))
while [ -n "$(squeue -h -j "$jid,$mid" 2>/dev/null)" ]; do
  if [ "$(date +%s)" -gt "$deadline" ]; then
    echo "FAIL: jobs still queued or running after ${wait_s} s:"; squeue
    exit 1
  fi
  sleep 2
done
t1=$(date +%s)
merge_state=$(scontrol show job "$mid" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1)
echo "array and merge done in $((t1 - t0)) s (merge job: ${merge_state:-gone from the controller})"
for f in "$tmp"/jobs/*.out; do echo "--- $f"; tail -n 3 "$f"; done

"$cli" eval --protocol mission --trials "$worlds" --seed 1 --jobs 2 --out "$tmp/whole" >/dev/null 2>"$tmp/whole.err" \
  || { cat "$tmp/whole.err"; echo "FAIL: the unsharded run"; exit 1; }
t2=$(date +%s)
echo "unsharded run (2 jobs) in $((t2 - t1)) s"

ok=1
for f in eval.json trials.csv shard.json; do
  if cmp "$tmp/whole/$f" "$tmp/run/merged/$f"; then echo "cmp $f: identical"; else ok=0; fi
done
for i in $(seq 0 $((tasks - 1))); do
  grep -q "\"shard\": \"$i/$tasks\"" "$tmp/run/shard_$i/eval.json" || { echo "shard_$i/eval.json does not say shard $i/$tasks"; ok=0; }
done
if [ "$ok" = 1 ]; then
  echo "PASS: merged = unsharded ($worlds worlds, $tasks Slurm array tasks)"
  status=0
fi
exit "$status"
