#!/usr/bin/env bash
# Start (or stop) a throwaway single-node Slurm cluster for CI tests.
#   bash tests/slurm/start_slurm.sh DIR         -> prints "SLURM_CONF=DIR/slurm.conf", exit 0
#   bash tests/slurm/start_slurm.sh --stop DIR  -> stops slurmd/slurmctld (munged is left running)
# Everything (conf, state, spool, logs) lives under DIR. Runs as root, without systemd.
# On any failure: one line on stderr, exit 3.
set -euo pipefail

started=0
die() { echo "slurm: $*" >&2; (( started )) && { stop_daemons; kill_jobs; } >/dev/null 2>&1; exit 3; }
# any other failing command also ends as one "slurm: ..." line and exit 3
trap 'die "failed (line $LINENO): $BASH_COMMAND"' ERR
# last non-empty line of a log, for error messages
lastlog() { { grep -v '^[[:space:]]*$' "$1" 2>/dev/null || true; } | tail -n 1; }

stop_daemons() {
  # Any slurmctld/slurmd on this machine was started by us (CI owns the machine), whatever DIR
  # it used, so stop them all by exact process name and wait until they are gone.
  local d n
  for d in slurmd slurmctld; do pkill -x "$d" 2>/dev/null || true; done
  for n in $(seq 1 50); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || return 0
    sleep 0.2
  done
  for d in slurmd slurmctld; do pkill -9 -x "$d" 2>/dev/null || true; done
  sleep 0.5
}

kill_jobs() {
  # Running jobs outlive slurmd, and slurmstepd ignores SIGTERM: kill each step's whole
  # session (slurmstepd + the job's processes), never our own.
  local me sid
  me=$(ps -o sid= -p $$ | tr -d ' ')
  for sid in $(ps -o sid= -p "$(pgrep -d, -x slurmstepd || echo 0)" 2>/dev/null | sort -u); do
    [[ $sid != "$me" ]] && pkill -9 -s "$sid" 2>/dev/null || true
  done
}

stop=0
if [[ "${1:-}" == "--stop" ]]; then stop=1; shift; fi
[[ $# -eq 1 && -n "$1" ]] || die "usage: $0 [--stop] DIR"
[[ $(id -u) -eq 0 ]] || die "must run as root"

if (( stop )); then stop_daemons; kill_jobs; exit 0; fi

mkdir -p "$1"
DIR=$(cd "$1" && pwd)
CONF="$DIR/slurm.conf"

# --- install packages on a fresh machine -----------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y slurm-wlm munge; } \
    >"$DIR/apt.log" 2>&1 || die "could not install slurm-wlm munge: $(lastlog "$DIR/apt.log")"
fi

stop_daemons; kill_jobs

# --- munge -------------------------------------------------------------------
if [[ ! -s /etc/munge/munge.key ]]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge /etc/munge/munge.key && chmod 700 /etc/munge && chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 755 /run/munge   # clients (root here) must reach the socket
if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
  pkill -x munged 2>/dev/null || true; sleep 0.3
  rm -f /run/munge/munge.socket.2*    # stale socket/lock from a killed munged
  runuser -u munge -- munged --force >"$DIR/munged.out" 2>&1 \
    || die "munged did not start: $(lastlog "$DIR/munged.out")"
  for n in $(seq 1 50); do munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.2; done
  munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 \
    || die "munged did not start: $(lastlog /var/log/munge/munged.log)"
fi

# --- slurm.conf ------------------------------------------------------------------
HOST=$(hostname -s)
# Fresh state each call: no jobs/node state carried over from an earlier run.
rm -rf "$DIR/state" "$DIR/spool"
mkdir -p "$DIR/state" "$DIR/spool"
rm -f "$DIR/slurmctld.log" "$DIR/slurmd.log"
# RealMemory is left unset (defaults to 1 MB) and SelectTypeParameters=CR_Core does not
# track memory, so memory never limits jobs. ReturnToService=2 lets a node that was
# DOWN come back by itself once slurmd registers.
cat >"$CONF" <<CONF
ClusterName=ci
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
ReturnToService=2
MpiDefault=none
NodeName=$HOST CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$CONF"

# --- daemons -------------------------------------------------------------------
# -c: clear saved state (jobs, node state) instead of recovering it.
started=1
slurmctld -c >"$DIR/slurmctld.out" 2>&1 || die "slurmctld did not start: $(lastlog "$DIR/slurmctld.out")"
slurmd >"$DIR/slurmd.out" 2>&1 || die "slurmd did not start: $(lastlog "$DIR/slurmd.out")"

# Wait (bounded) for the node to show idle.
for n in $(seq 1 60); do
  [[ $(sinfo -h -n "$HOST" -o '%t' 2>/dev/null) == idle ]] && break
  pgrep -x slurmctld >/dev/null || die "slurmctld did not start: $(lastlog "$DIR/slurmctld.log")"
  pgrep -x slurmd >/dev/null || die "slurmd did not start: $(lastlog "$DIR/slurmd.log")"
  sleep 1
done
state=$(sinfo -h -n "$HOST" -o '%t' 2>/dev/null || true)
[[ $state == idle ]] || die "node not idle after 60 s (state '${state:-none}'): $(lastlog "$DIR/slurmd.log")"

# Smoke test: a trivial job must run and leave the queue.
jid=$(sbatch --parsable -o /dev/null -e "$DIR/smoke.err" --wrap true 2>"$DIR/sbatch.err") \
  || die "sbatch failed: $(lastlog "$DIR/sbatch.err")"
# squeue drops finished jobs; scontrol keeps them for MinJobAge (300 s) with their final state.
for n in $(seq 1 60); do
  [[ -z $(squeue -h -j "$jid" 2>/dev/null) ]] && break
  sleep 1
done
js=$(scontrol show job "$jid" 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true)
[[ $js == JobState=COMPLETED ]] || die "smoke job $jid did not complete in 60 s (${js:-no state}): $(lastlog "$DIR/slurmd.log")"

echo "SLURM_CONF=$CONF"
