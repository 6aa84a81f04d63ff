#!/usr/bin/env bash
# A throwaway Slurm on this one machine, from Debian's slurm-wlm and munge:
# its own munged (a fresh key), a slurmctld and two slurmd with distinct
# node names (n1, n2) and ports, everything under DIR. Two node names,
# because a heterogeneous job needs a node per component: with one it never
# schedules. For trying orchestration/slurm/xgdrl.sbatch without a cluster,
# and for tests/integration/slurm_cluster_test.sh.
#
# Usage: orchestration/slurm/local_slurm.sh up DIR [KILL_WAIT_S]
#        orchestration/slurm/local_slurm.sh down DIR
#   up     DIR must be new or empty; prints the SLURM_CONF to export for
#          sbatch, squeue, scancel... Exit 3 when a daemon does not come up
#          (logs in DIR/log/). KILL_WAIT_S: Slurm's KillWait, the time from
#          SIGTERM to SIGKILL at a cancel (default 60).
#   down   cancels every job of this Slurm, stops its daemons (by the pids
#          recorded at `up`) and any job step they left; DIR stays.
# Needs root (the daemons and jobs run as root).
set -euo pipefail
die() { echo "local_slurm.sh: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: local_slurm.sh up|down DIR [KILL_WAIT_S]"
ACTION="$1" DIR="$2" KILL_WAIT="${3:-60}"
[ "$(id -u)" = 0 ] || die "needs root"

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
# record_pid PIDFILE slurm|munge: a daemon forks into the background and
# writes its pid file a moment after; `down` stops it by that pid.
record_pid() {
  local k
  for ((k = 0; k < 100; k++)); do [ -s "$1" ] && break; sleep 0.1; done
  [ -s "$1" ] || { echo "local_slurm.sh: no $1: see $DIR/log/" >&2; exit 3; }
  cat "$1" >> "$DIR/$2.pids"
}
pids_of() {  # pids_of slurm|munge: the daemons' pids recorded at `up`
  cat "$DIR/$1.pids" 2> /dev/null || true
}

up() {
  for b in munged mungekey slurmctld slurmd sbatch; do
    command -v "$b" > /dev/null || die "no $b: apt-get install slurm-wlm munge"
  done
  mkdir -p "$DIR"
  [ -z "$(ls -A "$DIR")" ] || die "$DIR is not empty"
  DIR="$(cd "$DIR" && pwd)"
  mkdir -p "$DIR"/{munge,state,spool,log}
  # munged refuses a key or socket directory others may write to.
  chmod 700 "$DIR/munge"
  mungekey --create --keyfile="$DIR/munge/munge.key"
  # --force: munged as root (it would rather run as the munge user).
  munged --force --socket="$DIR/munge/munge.socket" --key-file="$DIR/munge/munge.key" \
    --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/log/munged.log" \
    --seed-file="$DIR/munge/munged.seed"
  record_pid "$DIR/munge/munged.pid" munge

  local host ctld_port n1_port n2_port cpus
  # slurmctld starts only on the host SlurmctldHost names.
  host="$(hostname -s)"
  ctld_port="$(free_port)" n1_port="$(free_port)" n2_port="$(free_port)"
  cpus="$(nproc)"
  cat > "$DIR/slurm.conf" <<EOF
# Written by orchestration/slurm/local_slurm.sh: a one-machine test Slurm.
ClusterName=xgdrl-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$n1_port
SlurmUser=root
SlurmdUser=root
# Our own munged, not the system's.
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$DIR/state
# %n: each slurmd has its own spool, pid and log file.
SlurmdSpoolDir=$DIR/spool/%n
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.%n.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.%n.log
# No cgroups: processes are tracked by parentage, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# Heterogeneous jobs are scheduled by the backfill scheduler only, every
# bf_interval seconds (default 30).
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1
# The two nodes are one machine: trust the counts given here.
SlurmdParameters=config_overrides
ReturnToService=2
# The time from SIGTERM to SIGKILL when a job is cancelled.
KillWait=$KILL_WAIT
NodeName=n1 NodeHostname=$host NodeAddr=127.0.0.1 Port=$n1_port CPUs=$cpus State=UNKNOWN
NodeName=n2 NodeHostname=$host NodeAddr=127.0.0.1 Port=$n2_port CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=n1,n2 Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$DIR/slurm.conf"
  slurmctld -f "$SLURM_CONF"
  record_pid "$DIR/slurmctld.pid" slurm
  for n in n1 n2; do
    slurmd -f "$SLURM_CONF" -N "$n"
    record_pid "$DIR/slurmd.$n.pid" slurm
  done
  # Up when both nodes are idle.
  local k states=""
  for ((k = 0; k < 300; k++)); do
    states="$(sinfo -h -N -o '%N=%T' 2> /dev/null | sort -u | tr '\n' ' ')"
    [ "$states" = "n1=idle n2=idle " ] && { echo "export SLURM_CONF=$SLURM_CONF"; return 0; }
    sleep 0.1
  done
  echo "local_slurm.sh: the nodes are not idle after 30 s (${states:-no answer}); see $DIR/log/" >&2
  tail -n 5 "$DIR"/log/*.log >&2
  exit 3
}

down() {
  [ -d "$DIR" ] || return 0
  DIR="$(cd "$DIR" && pwd)"
  export SLURM_CONF="$DIR/slurm.conf"
  local pid k running=0
  for pid in $(pids_of slurm); do kill -0 "$pid" 2> /dev/null && running=1; done
  # (With no slurmctld to answer, scancel would retry for a long while.)
  if [ "$running" = 1 ] && [ -f "$SLURM_CONF" ]; then
    # Cancelled jobs get SIGTERM, and SIGKILL after KillWait.
    scancel --quiet --user=root 2> /dev/null || true
    for ((k = 0; k < (KILL_WAIT + 15) * 2; k++)); do
      [ -z "$(squeue -h -o %i 2> /dev/null)" ] && break
      sleep 0.5
    done
    scontrol shutdown > /dev/null 2>&1 || true  # slurmctld and every slurmd
  fi
  # Then munged (scontrol shutdown leaves it), then SIGKILL what is left.
  wait_gone 100 $(pids_of slurm)
  for pid in $(pids_of slurm) $(pids_of munge); do kill -TERM "$pid" 2> /dev/null || true; done
  wait_gone 50 $(pids_of slurm) $(pids_of munge)
  for pid in $(pids_of slurm) $(pids_of munge); do kill -KILL "$pid" 2> /dev/null || true; done
  # A slurmstepd (a job step's daemon) outliving its slurmd has its
  # sockets in this Slurm's spool.
  for pid in $(pgrep -x slurmstepd || true); do
    if ls -l "/proc/$pid/fd" 2> /dev/null | grep -q " $DIR/"; then
      echo "local_slurm.sh: killing job step daemon $pid left behind" >&2
      kill -KILL "$pid" 2> /dev/null || true
    fi
  done
  rm -f "$DIR/slurm.pids" "$DIR/munge.pids"
}
wait_gone() {  # wait_gone TENTHS PID...: until none of them lives
  local tenths="$1" k pid alive; shift
  for ((k = 0; k < tenths; k++)); do
    alive=0
    for pid in "$@"; do kill -0 "$pid" 2> /dev/null && alive=1; done
    [ "$alive" = 0 ] && return 0
    sleep 0.1
  done
  return 1
}

case "$ACTION" in
  up) up ;;
  down) down ;;
  *) die "usage: local_slurm.sh up|down DIR [KILL_WAIT_S]" ;;
esac
