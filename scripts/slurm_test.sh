#!/usr/bin/env bash
# A real cluster run on one machine: starts a private Slurm (munged, slurmctld, slurmd on
# loopback, state and spool in a temporary directory), lets `strider plan --for slurm`
# write the submit script, submits it (a job array of shards and a join job that depends
# on it), waits for the join, and compares the clip byte for byte with a one-process
# render. Stops the daemons it started and removes its directory on exit.
#
# usage: scripts/slurm_test.sh [STRIDER_BINARY]   (default target/release/strider)
#
# Needs root and the Debian packages slurmctld slurmd slurm-client munge (.ci/run
# installs them). Without them it prints "SKIPPED: …" and exits 0; any failure once the
# daemons run is an error (exit 1). Every wait is bounded; the whole run takes ~20 s.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
BIN=$(realpath "${1:-target/release/strider}")
SCENE="$ROOT/scenes/default.xml"

skip() {
  echo "=================================================================="
  echo "SKIPPED: slurm test: $*"
  echo "=================================================================="
  exit 0
}
for p in munged slurmctld slurmd sbatch squeue scontrol sinfo runuser; do
  command -v "$p" >/dev/null 2>&1 || skip "$p not found (apt-get install slurmctld slurmd slurm-client munge)"
done
[ "$(id -u)" = 0 ] || skip "slurmd needs root"
[ -x "$BIN" ] || { echo "error: no strider binary at $BIN (cargo build --release)" >&2; exit 1; }
id munge >/dev/null 2>&1 || skip "no munge user (the munge package creates it)"

WORK=$(mktemp -d /tmp/strider-slurm.XXXXXX)
chmod 755 "$WORK"
PIDS=()
cleanup() {
  local rc=$?
  # Only the daemons this script started, by their process ids: slurmd, slurmctld, then
  # munged itself (its pid file: runuser, its parent, then exits and reaps it).
  for ((k = ${#PIDS[@]} - 1; k >= 1; k--)); do
    kill "${PIDS[k]}" 2>/dev/null || true
  done
  if [ -s "$WORK/munge/munged.pid" ]; then
    kill "$(cat "$WORK/munge/munged.pid" 2>/dev/null)" 2>/dev/null || true
  fi
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$rc" != 0 ]; then
    echo "--- slurm test failed (exit $rc); logs:" >&2
    tail -n 30 "$WORK"/log/* "$WORK"/run/*.out 2>/dev/null >&2 || true
  fi
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' INT TERM

fail() { echo "error: slurm test: $*" >&2; exit 1; }
# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.2 s.
wait_for() {
  local secs=$1 what=$2
  shift 2
  local end=$((SECONDS + secs))
  until "$@"; do
    [ "$SECONDS" -lt "$end" ] || fail "timed out after ${secs}s waiting for $what"
    sleep 0.2
  done
}

mkdir -p "$WORK"/{munge,state,spool,log,run}
chown munge:munge "$WORK/log"
# munge: a private key and socket, run as the munge user.
head -c 1024 /dev/urandom >"$WORK/munge/munge.key"
chmod 700 "$WORK/munge"
chmod 400 "$WORK/munge/munge.key"
chown -R munge:munge "$WORK/munge"
MUNGE_SOCKET="$WORK/munge/munge.socket"
runuser -u munge -- munged --force --foreground --socket="$MUNGE_SOCKET" \
  --key-file="$WORK/munge/munge.key" --pid-file="$WORK/munge/munged.pid" \
  --log-file="$WORK/munge/munged.log" --seed-file="$WORK/munge/munged.seed" \
  >"$WORK/log/munged.out" 2>&1 &
PIDS+=($!)
wait_for 10 "munged's socket" test -S "$MUNGE_SOCKET"

# Ports of our own (beside any other Slurm on the machine), loopback addresses only.
PORT=$((20000 + ($$ % 10000) * 2))
export SLURM_CONF="$WORK/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=strider-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=10 State=UP
EOF
slurmctld -D -c -f "$SLURM_CONF" >"$WORK/log/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" >"$WORK/log/slurmd.out" 2>&1 &
PIDS+=($!)
node_idle() { [ "$(sinfo -h -n localhost -o %t 2>/dev/null)" = idle ]; }
wait_for 30 "the node to be idle (sinfo)" node_idle
echo "slurm: controller and node up (ports $PORT, $((PORT + 1)))"

# The cluster run: 11 frames (not divisible by 3) of the default walk, as 3 shards.
cd "$WORK/run"
"$BIN" plan "$SCENE" --shards 3 --for slurm --bin "$BIN" --name strider-test \
  --frames 5..16 --size 160x120 --clip clip.gif -o submit.sh
started=$SECONDS
out=$(sh submit.sh)
echo "$out"
join_id=$(printf '%s\n' "$out" | sed -n 's/^join: //p')
array_id=$(printf '%s\n' "$out" | sed -n 's/^render array: //p')
[ -n "$join_id" ] && [ -n "$array_id" ] || fail "submit.sh printed no job ids"
state() { scontrol show job "$1" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }
join_done() {
  case "$(state "$join_id")" in
    COMPLETED) return 0 ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | PREEMPTED | DEADLINE)
      fail "the join job $join_id ended $(state "$join_id")" ;;
  esac
  # A failed array task leaves the join waiting on a dependency that can never be met.
  if scontrol show job "$join_id" -o 2>/dev/null | grep -q 'Reason=DependencyNeverSatisfied'; then
    fail "a render task of array $array_id failed (the join's dependency can never be met)"
  fi
  return 1
}
wait_for 120 "the join job $join_id" join_done
echo "slurm: array $array_id and join $join_id done in $((SECONDS - started)) s"
for i in 0 1 2; do
  [ "$(state "${array_id}_$i")" = COMPLETED ] || fail "array task ${array_id}_$i is $(state "${array_id}_$i")"
done
n=$(ls frames | grep -c '^frame_[0-9]*\.png$')
[ "$n" = 11 ] || fail "the shards wrote $n frames, not 11"

"$BIN" render "$SCENE" --frames 5..16 --size 160x120 -o whole.gif 2>/dev/null
cmp clip.gif whole.gif || fail "the joined clip differs from the one-process render"
echo "slurm test: OK: the Slurm array's joined GIF is byte-identical to a one-process render ($(wc -c <clip.gif) bytes)"
