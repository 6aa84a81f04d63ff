#!/usr/bin/env bash
# An xgdrl training cluster as one heterogeneous Slurm job. Component 0 (one
# node) runs the replay, learner and explainer through
# orchestration/run_local_cluster.sh, here in the batch shell; component 1
# (one node or more) runs the actors through srun: one
# orchestration/run_actors.sh per node, each with its share of the actors.
#
# Usage, from the xgdrl checkout (built: orchestration/build.sh), on a path
# every node of the job shares:
#   sbatch orchestration/slurm/xgdrl.sbatch [--actors N]
#       [--episodes M | --duration SECONDS] [--config FILE] [--run-dir DIR]
#       [--set field=value ...] [--progress-period S] [--calibration FILE]
#
#   --actors N       actors in component 1 (default 2), spread over its nodes
#   --run-dir DIR    logs, checkpoints, keys (default runs/<config name> under
#                    the checkout); must be shared by the job's nodes and the
#                    submit host. A run there is resumed.
#   --bind-host A    the servers' address (default: component 0's NodeAddr
#                    from scontrol, resolved to IPv4)
#   Every other flag goes to run_local_cluster.sh as it is (see its --help).
#
# More actor nodes: options after ':' are component 1's, e.g.
#   sbatch : --nodes=4 orchestration/slurm/xgdrl.sbatch --actors 32
# Where heterogeneous jobs are not available, submit
# orchestration/slurm/xgdrl-plain.sbatch with the same flags instead: a plain
# job whose first node runs the servers and the others the actors.
#
# The servers bind the node's address beyond loopback, so the run is always
# --secure: fresh CURVE keys in RUN_DIR/keys on every start. From the submit
# host, orchestration/slurm/explain.sh RUN_DIR why --actor 0 asks the
# explainer (its endpoint from RUN_DIR/status/explainer.status).
#
# Stopping: `scancel JOBID` sends SIGTERM to the job's processes (then
# SIGKILL after the cluster's KillWait): each xgdrl process stops on it, the
# learner and the replay writing their checkpoints. The replay stops at
# the same moment as the actors, so it drains first (serves on until 300 ms
# pass without a message, at most 5 s): the actors' last chunks are stored,
# nothing is lost. `scancel --batch --signal=TERM JOBID`, the ordered stop,
# signals this shell alone, which stops the actors' step, then the servers:
# nothing is lost either. The time limit does the same 120 s ahead
# (--signal=B:TERM@120). The cluster's own budget
# (--duration, --episodes) also stops the actors first: it asks them to
# (RUN_DIR/actors.stop), this script stops their step, and the servers stop
# once it has ended. Submitting again with the same
# --run-dir resumes the run from its checkpoints (learner.ckpt, replay.ckpt).
#
# Needs on every node: the packages of orchestration/install_deps.sh, and
# XGDRL_BUILD_DIR (default build/) with the built binaries; sbatch passes the
# submit host's environment on.
#
#SBATCH --job-name=xgdrl
#SBATCH --output=xgdrl-%j.out
#SBATCH --signal=B:TERM@120
#SBATCH --nodes=1 --ntasks=1 --exclusive
#SBATCH hetjob
#SBATCH --nodes=1 --ntasks-per-node=1 --exclusive
set -euo pipefail
die() { echo "xgdrl.sbatch: $*" >&2; exit 2; }
for a in "$@"; do
  case "$a" in -h | --help) sed -n '2,49p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
done

# Slurm runs a copy of this file from its spool directory: the checkout is
# where sbatch was run (or XGDRL_ROOT).
ROOT="${XGDRL_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}"
[ -f "$ROOT/orchestration/run_local_cluster.sh" ] ||
  die "$ROOT is not an xgdrl checkout: submit from its root, or set XGDRL_ROOT"
[ -n "${SLURM_JOB_ID:-}" ] || die "not in a Slurm job: submit this with sbatch"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
for b in xgdrl-replay xgdrl-learner xgdrl-actor xgdrl-explainer xgdrl-keygen xgdrl-accounting; do
  [ -x "$BIN/$b" ] || die "no $BIN/$b: build first (orchestration/build.sh)"
done

ACTORS=2
RUN_DIR=""
CONFIG="$ROOT/orchestration/configs/paper.textproto"
BIND_HOST=""
PASS=()  # for run_local_cluster.sh as given (a --set list stays in one piece)
while [ $# -gt 0 ]; do
  case "$1" in
    --actors) ACTORS="${2:-}"; shift 2 ;;
    --run-dir) RUN_DIR="${2:-}"; shift 2 ;;
    --config) CONFIG="${2:-}"; shift 2 ;;
    --bind-host) BIND_HOST="${2:-}"; shift 2 ;;
    --remote-actors) die "--remote-actors is the job's own: give --actors N" ;;
    *) PASS+=("$1"); shift ;;
  esac
done
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || die "--actors needs a positive integer"
[ -f "$CONFIG" ] || die "no config file $CONFIG"
CONFIG="$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")"
[ -n "$RUN_DIR" ] || RUN_DIR="$ROOT/runs/$(basename "$CONFIG" .textproto)"
mkdir -p "$RUN_DIR" || die "cannot create $RUN_DIR"
RUN_DIR="$(cd "$RUN_DIR" && pwd)"

# --- where each part runs: the job's node lists ------------------------------
if [ "${SLURM_HET_SIZE:-1}" -ge 2 ]; then
  MODE="heterogeneous job"
  SERVER_NODE="$(scontrol show hostnames "$SLURM_JOB_NODELIST_HET_GROUP_0" | head -1)"
  mapfile -t ACTOR_NODES < <(scontrol show hostnames "$SLURM_JOB_NODELIST_HET_GROUP_1")
  STEP=(srun --het-group=1)
else
  # The fallback: a plain job, the first node for the servers, the rest for
  # the actors (all on the one node of a one-node job).
  MODE="plain job"
  mapfile -t NODES < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
  SERVER_NODE="${NODES[0]}"
  ACTOR_NODES=("${NODES[@]:1}")
  [ ${#ACTOR_NODES[@]} -gt 0 ] || ACTOR_NODES=("$SERVER_NODE")
  STEP=(srun --nodelist="$(IFS=,; echo "${ACTOR_NODES[*]}")")
fi
K=${#ACTOR_NODES[@]}
# One task per actor node; a failing node must not take the others down.
STEP+=(--nodes="$K" --ntasks="$K" --ntasks-per-node=1 --kill-on-bad-exit=0 --label)

# The servers bind the address Slurm itself reaches component 0 at.
node_address() {  # node_address NODE: its NodeAddr, as an IPv4 address
  local addr
  addr="$(scontrol show node "$1" -o | tr ' ' '\n' | sed -n 's/^NodeAddr=//p')"
  getent ahostsv4 "${addr:-$1}" | awk 'NR == 1 { print $1 }'
}
if [ -z "$BIND_HOST" ]; then
  BIND_HOST="$(node_address "$SERVER_NODE")"
  [ -n "$BIND_HOST" ] || die "cannot resolve $SERVER_NODE's address: give --bind-host"
  # (Debian maps a host's own name to 127.0.1.1: actors elsewhere would not
  # reach that.)
  if [[ "$BIND_HOST" == 127.* ]]; then
    for n in "${ACTOR_NODES[@]}"; do
      a="$(node_address "$n")"
      [[ "$a" == 127.* ]] || die "$SERVER_NODE resolves to $BIND_HOST, which $n ($a) cannot reach: give --bind-host"
    done
  fi
fi

cat <<EOF
xgdrl.sbatch: job $SLURM_JOB_ID ($MODE)
  servers    $SERVER_NODE, binding $BIND_HOST (this shell: ${SLURMD_NODENAME:-?})
  actors     $ACTORS on ${ACTOR_NODES[*]}
  run dir    $RUN_DIR (shared with every node and the submit host)
  explain    orchestration/slurm/explain.sh $RUN_DIR why --actor 0
EOF

# A previous job's actors.args names its endpoints and keys: the actors
# must wait for this job's, which run_local_cluster.sh writes once its
# servers are up.
rm -f "$RUN_DIR/actors.args"

# --- the servers, then the actors -------------------------------------------
CLUSTER="" ACTORS_STEP=""
STOP=0
trap 'STOP=1' TERM INT
pause() { sleep 1 & wait $! 2> /dev/null || true; }  # the trap interrupts it
# --no-build: nodes building one shared tree at once would race (the
# binaries were checked above).
"$ROOT/orchestration/run_local_cluster.sh" --no-build --actors 0 --remote-actors "$ACTORS" \
  --bind-host "$BIND_HOST" --secure --config "$CONFIG" --run-dir "$RUN_DIR" "${PASS[@]}" &
CLUSTER=$!
# The actors' step starts once the servers are up: a replay restoring a
# large checkpoint can take longer than run_actors.sh waits for actors.args.
while [ "$STOP" = 0 ] && [ ! -f "$RUN_DIR/actors.args" ] && kill -0 "$CLUSTER" 2> /dev/null; do
  pause
done
if [ "$STOP" = 0 ] && kill -0 "$CLUSTER" 2> /dev/null; then
  "${STEP[@]}" "$ROOT/orchestration/slurm/actors_step.sh" --run-dir "$RUN_DIR" --actors "$ACTORS" &
  ACTORS_STEP=$!
fi

# --- wait: for a signal, for either part to end, or for the servers' stop ------
# The cluster's own end (its budget) begins with RUN_DIR/actors.stop: it
# asks the actors to stop and waits for them before it stops its servers.
while [ "$STOP" = 0 ] && [ -n "$ACTORS_STEP" ] && kill -0 "$CLUSTER" 2> /dev/null &&
      kill -0 "$ACTORS_STEP" 2> /dev/null && [ ! -f "$RUN_DIR/actors.stop" ]; do
  pause
done
# Actors first, so they drain their chunks to a live replay; then the
# servers, which checkpoint. (A plain scancel signals every process of the
# job at once as well; a process told twice stops once.) Not kill: srun
# answers SIGTERM by killing its tasks outright. scancel --signal reaches
# every step's tasks but not this batch shell.
trap '' TERM INT
SELF_STOP=0  # the cluster is ending by itself
[ "$STOP" = 0 ] && [ -f "$RUN_DIR/actors.stop" ] && SELF_STOP=1
ACTORS_RC=0
if [ -n "$ACTORS_STEP" ]; then
  if kill -0 "$ACTORS_STEP" 2> /dev/null; then
    echo "xgdrl.sbatch: stopping the actors"
    scancel --quiet --signal=TERM "$SLURM_JOB_ID" || true
  fi
  wait "$ACTORS_STEP" || ACTORS_RC=$?
  # Every run_actors.sh of the step has exited: the answer to actors.stop
  # for all of them, written on the servers' node (where a shared file
  # system shows it to the cluster at once).
  touch "$RUN_DIR/actors.stopped" || true
fi
if kill -0 "$CLUSTER" 2> /dev/null; then
  if [ "$SELF_STOP" = 1 ]; then
    echo "xgdrl.sbatch: the actors stopped; the servers are stopping"
  else
    echo "xgdrl.sbatch: stopping the servers"
    kill -TERM "$CLUSTER" 2> /dev/null || true
  fi
fi
CLUSTER_RC=0; wait "$CLUSTER" || CLUSTER_RC=$?
echo "xgdrl.sbatch: servers exited $CLUSTER_RC, actors' step $ACTORS_RC"
[ "$CLUSTER_RC" = 0 ] && [ "$ACTORS_RC" = 0 ]
