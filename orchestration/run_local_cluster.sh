#!/usr/bin/env bash
# Runs an xgdrl training cluster on this machine: one replay, one learner,
# N actors, and first the explainer when build/bin/xgdrl-explainer exists
# (its endpoint overrides endpoints.explainer of every other process).
#
# Usage: orchestration/run_local_cluster.sh [--actors N]
#          [--episodes M | --duration SECONDS] [--config FILE] [--run-dir DIR]
#          [--set field=value ...] [--base-port P] [--no-build]
#          [--progress-period SECONDS] [--calibration FILE] [--secure]
#          [--bind-host ADDR] [--remote-actors M]
#
#   --actors N         actor processes (default 2)
#   --episodes M       stop after M finished episodes in total, counted by the
#                      learner across resumes (default: 500, the paper's run,
#                      unless --duration is given or the preset has a budget,
#                      learner.max_env_frames or learner.max_wall_time_s)
#   --duration S       stop after S seconds of this invocation
#   --config FILE      RunConfig preset (default orchestration/configs/paper.textproto)
#   --run-dir DIR      logs, metrics, checkpoints (default runs/<config name>);
#                      an existing run there is resumed (learner --resume,
#                      replay --restore)
#   --set a.b=v        config overrides passed to every process
#   --base-port P      fixed ports P..P+3 (replay, weights, stats, explainer);
#                      default: free ports chosen by the servers, so several
#                      clusters can run side by side
#   --no-build         do not run orchestration/build.sh
#   --calibration F    the explainer serves calibrated success probabilities
#                      from F (xgdrl-eval --fit-calibration) beside the raw
#   --secure           CURVE on every socket with fresh per-run keys
#                      (xgdrl-keygen --cluster RUN_DIR/keys); a peer without
#                      the client key is refused by every server. Query the
#                      explainer with --set $(cat RUN_DIR/keys/curve.sets)
#   --bind-host ADDR   the servers bind ADDR instead of 127.0.0.1 (an address
#                      of this host the actors' hosts reach); beyond loopback
#                      this implies --secure
#   --remote-actors M  M more actors (ids N..N+M-1) run elsewhere: on a host
#                      sharing RUN_DIR, orchestration/run_actors.sh --run-dir
#                      RUN_DIR --first-id N --count M (--actors 0 is allowed).
#                      Any stop asks them to stop first (RUN_DIR/actors.stop)
#                      and waits, at most 30 s, for their run_actors.sh to
#                      answer (RUN_DIR/actors-FIRST.stopped), so that they
#                      drain to a live replay; then the servers stop
#
# With validation.every_s > 0 in the preset (or --set), the newest
# learner.ckpt is scored every every_s seconds by xgdrl-eval on
# validation.episodes seeds from validation.seed_base (greedy, unshaped);
# the best is kept as RUN_DIR/best.ckpt, scores in RUN_DIR/validation.csv,
# and the progress line shows the latest and best score; with
# validation.confirm_episodes > 0 a new best is first scored on that many
# more seeds, and with validation.ensemble_size > 1 best.ckpt is the Q
# ensemble of that many best (orchestration/validate_checkpoint.sh).
#
# Ctrl-C (or SIGTERM) stops actors first (they drain their unacknowledged
# chunks), then the learner (checkpoint), then the replay (checkpoint), and
# prints the summary; the run directory can be resumed. (A script started in
# the background by a non-interactive shell ignores SIGINT, as bash does for
# every such job: stop it with SIGTERM.) A crashed process is restarted
# after a backoff (1, 2, 4 ... 32 s): an actor with a new incarnation, the
# replay from replay.ckpt plus its chunk log replay.wal, the learner from learner.ckpt (--resume), the
# explainer afresh, each on its old endpoint so the others reconnect. After
# 5 failures in a row (each within 60 s of its start) the cluster stops
# (exit 1). The learner finishing learner.max_updates stops it (exit 0). Exit 0 when the episode or time budget is reached.
# The script learns endpoints and progress from each server's status file
# (RUN_DIR/status/NAME.status) and the env frames from the actors' counter
# files (RUN_DIR/accounting/), never from log text; the summary ends with
# the transition accounting (xgdrl-accounting, RUN_DIR/accounting.json).
# Environment: XGDRL_BUILD_DIR (default build/), as for build.sh.
set -uo pipefail
# Bash reads a script while it runs it, so an edit of this file under a live
# cluster would change the running supervisor mid-run: run from a private copy.
if [ -z "${XGDRL_CLUSTER_SCRIPT_COPY:-}" ]; then
  XGDRL_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  XGDRL_CLUSTER_SCRIPT_COPY="$(mktemp "${TMPDIR:-/tmp}/xgdrl-cluster.XXXXXX")" ||
    exit 2
  cp "${BASH_SOURCE[0]}" "$XGDRL_CLUSTER_SCRIPT_COPY" || exit 2
  export XGDRL_ROOT XGDRL_CLUSTER_SCRIPT_COPY
  exec bash "$XGDRL_CLUSTER_SCRIPT_COPY" "$@"
fi
rm -f "$XGDRL_CLUSTER_SCRIPT_COPY"  # bash keeps it open; nothing left behind
ROOT="$XGDRL_ROOT"
unset XGDRL_CLUSTER_SCRIPT_COPY XGDRL_ROOT  # children start afresh
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD_DIR/bin"

ACTORS=2
EPISODES=""
DURATION=""
CONFIG="$ROOT/orchestration/configs/paper.textproto"
RUN_DIR=""
BASE_PORT=""
BUILD=1
PROGRESS_PERIOD=10
CALIBRATION=""
SECURE=0
BIND_HOST=127.0.0.1
REMOTE_ACTORS=0
SETS=()

usage() { sed -n '2,64p' "$ROOT/orchestration/run_local_cluster.sh" | sed 's/^# \{0,1\}//'; }
die() { echo "run_local_cluster.sh: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --actors) ACTORS="${2:-}"; shift 2 ;;
    --episodes) EPISODES="${2:-}"; shift 2 ;;
    --duration) DURATION="${2:-}"; shift 2 ;;
    --config) CONFIG="${2:-}"; shift 2 ;;
    --run-dir) RUN_DIR="${2:-}"; shift 2 ;;
    --base-port) BASE_PORT="${2:-}"; shift 2 ;;
    --progress-period) PROGRESS_PERIOD="${2:-}"; shift 2 ;;
    --no-build) BUILD=0; shift ;;
    --calibration) CALIBRATION="${2:-}"; shift 2 ;;
    --secure) SECURE=1; shift ;;
    --bind-host) BIND_HOST="${2:-}"; shift 2 ;;
    --remote-actors) REMOTE_ACTORS="${2:-}"; shift 2 ;;
    --set)
      shift
      while [ $# -gt 0 ] && [[ "$1" != --* ]]; do SETS+=("$1"); shift; done ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ "$ACTORS" =~ ^[0-9]+$ ]] || die "--actors needs a whole number"
[[ "$REMOTE_ACTORS" =~ ^[0-9]+$ ]] || die "--remote-actors needs a whole number"
[ $((ACTORS + REMOTE_ACTORS)) -ge 1 ] || die "no actors: give --actors or --remote-actors"
[[ "$BIND_HOST" =~ ^[A-Za-z0-9.:_-]+$ ]] || die "--bind-host needs an address"
case "$BIND_HOST" in
  127.* | localhost) ;;
  *) [ "$SECURE" = 1 ] || echo "run_local_cluster.sh: --bind-host $BIND_HOST is beyond loopback: using --secure"
     SECURE=1 ;;
esac
[ -z "$EPISODES" ] || [[ "$EPISODES" =~ ^[1-9][0-9]*$ ]] || die "--episodes needs a positive integer"
[ -z "$DURATION" ] || [[ "$DURATION" =~ ^[1-9][0-9]*$ ]] || die "--duration needs a positive integer (seconds)"
[ -z "$EPISODES" ] || [ -z "$DURATION" ] || die "give --episodes or --duration, not both"
[ -z "$BASE_PORT" ] || [[ "$BASE_PORT" =~ ^[1-9][0-9]*$ ]] || die "--base-port needs a port number"
[ -f "$CONFIG" ] || die "no config file $CONFIG"
[ -z "$CALIBRATION" ] || [ -f "$CALIBRATION" ] || die "no calibration file $CALIBRATION"
CALIBRATION_ARGS=()
if [ -n "$CALIBRATION" ]; then CALIBRATION_ARGS=(--calibration "$(cd "$(dirname "$CALIBRATION")" && pwd)/$(basename "$CALIBRATION")"); fi
CONFIG="$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")"
# config_number FIELD PATH: the value of a numeric field, from the last
# --set PATH=V or else the preset's first 'FIELD: V' (the preset fields the
# script reads have names unique in the file).
config_number() {
  local field="$1" path="$2" v="" a
  for a in "${SETS[@]}"; do [[ "$a" == "$path="* ]] && v="${a#*=}"; done
  if [ -z "$v" ]; then
    v="$(grep -v '^[[:space:]]*#' "$CONFIG" | grep -oE "(^|[^a-z_])$field:[[:space:]]*[0-9]+" | head -1 | grep -oE '[0-9]+$')"
  fi
  echo "${v:-0}"
}
HAS_BUDGET=0
if [ "$(config_number max_env_frames learner.max_env_frames)" != 0 ] ||
   [ "$(config_number max_wall_time_s learner.max_wall_time_s)" != 0 ]; then HAS_BUDGET=1; fi
if [ -z "$EPISODES" ] && [ -z "$DURATION" ] && [ "$HAS_BUDGET" = 0 ]; then EPISODES=500; fi
VALIDATE_EVERY="$(config_number every_s validation.every_s)"
VALIDATE_EPISODES="$(config_number episodes validation.episodes)"
VALIDATE_SEED_BASE="$(config_number seed_base validation.seed_base)"
VALIDATE_CONFIRM="$(config_number confirm_episodes validation.confirm_episodes)"
VALIDATE_ENSEMBLE="$(config_number ensemble_size validation.ensemble_size)"
# The first checkpoint and at most 64 more (nn::kMaxQEnsembleMembers).
[ "$VALIDATE_ENSEMBLE" -le 65 ] || die "validation.ensemble_size must be at most 65"
[ "$VALIDATE_EPISODES" -ge 1 ] 2>/dev/null || VALIDATE_EPISODES=10
if [ -z "$RUN_DIR" ]; then RUN_DIR="$ROOT/runs/$(basename "$CONFIG" .textproto)"; fi
mkdir -p "$RUN_DIR/logs" "$RUN_DIR/accounting" || die "cannot create $RUN_DIR"
RUN_DIR="$(cd "$RUN_DIR" && pwd)"
# Transition accounting (xgdrl-accounting): each actor incarnation keeps its
# counts in accounting/actor-ID.INCARNATION.counters; the replay writes its
# final stats at a clean stop (a stale copy from an earlier stop is removed).
REPLAY_STATS="$RUN_DIR/accounting/replay_stats.json"
rm -f "$REPLAY_STATS"
# Each server's status file (common/status_file.h: "key value" lines): the
# script reads bound endpoints and the learner's progress from these, not
# from log text.
STATUS_DIR="$RUN_DIR/status"
mkdir -p "$STATUS_DIR" || die "cannot create $STATUS_DIR"
# A fresh control token per invocation (mode 0600): only its holders may send
# CHECKPOINT or SHUTDOWN to the replay and the learner (endpoints.
# control_token_file); any other peer gets PERMISSION_DENIED.
TOKEN_FILE="$RUN_DIR/control.token"
rm -f "$RUN_DIR/actors.args"  # an earlier invocation's endpoints
# The remote actors' stop handshake (stop_remote_actors): an earlier
# invocation's request and answers must not stop or satisfy this one.
rm -f "$RUN_DIR/actors.stop" "$RUN_DIR/actors.stopped" "$RUN_DIR"/actors-*.stopped
# Counter files of earlier invocations: their frames are not this one's.
declare -A OLD_COUNTERS
for f in "$RUN_DIR"/accounting/actor-*.counters; do [ -f "$f" ] && OLD_COUNTERS[$f]=1; done
(umask 077 && head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$TOKEN_FILE") ||
  die "cannot write $TOKEN_FILE"

if [ "$BUILD" = 1 ] || [ ! -x "$BIN/xgdrl-actor" ]; then
  XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh" || die "build failed"
fi
NEEDED="xgdrl-replay xgdrl-learner xgdrl-actor xgdrl-accounting"
[ "$VALIDATE_EVERY" -gt 0 ] && NEEDED="$NEEDED xgdrl-eval"
[ "$VALIDATE_EVERY" -gt 0 ] && [ "$VALIDATE_ENSEMBLE" -gt 1 ] && NEEDED="$NEEDED xgdrl-ensemble-checkpoints"
for b in $NEEDED; do
  [ -x "$BIN/$b" ] || die "missing $BIN/$b (build failed?)"
done
# --secure: fresh keys per invocation, like the token; every process (and a
# user's xgdrl-explain) gets them as --set overrides (RUN_DIR/keys/curve.sets).
CURVE_SETS=()
SECURITY_TEXT="plain sockets on loopback (--secure for CURVE)"
if [ "$SECURE" = 1 ]; then
  KEY_DIR="$RUN_DIR/keys"
  rm -rf "$KEY_DIR"
  "$BIN/xgdrl-keygen" --cluster "$KEY_DIR" > "$RUN_DIR/.curve.sets" ||
    die "xgdrl-keygen failed"
  mv "$RUN_DIR/.curve.sets" "$KEY_DIR/curve.sets"
  mapfile -t CURVE_SETS < "$KEY_DIR/curve.sets"
  SECURITY_TEXT="CURVE, per-run keys in $KEY_DIR (clients: --set \$(cat $KEY_DIR/curve.sets))"
fi

SET_ARGS=()
if [ ${#SETS[@]} -gt 0 ]; then SET_ARGS=(--set "${SETS[@]}"); fi
LOGS="$RUN_DIR/logs"
endpoint() {  # endpoint INDEX: a fixed port from --base-port, or a free one
  if [ -n "$BASE_PORT" ]; then echo "tcp://$BIND_HOST:$((BASE_PORT + $1))"; else echo "tcp://$BIND_HOST:*"; fi
}
# While INT/TERM are trapped the supervisor uses no $(...): bash 5.2 can
# lose its trap ("trap: unexpected EOF while looking for matching `)'") when
# a signal arrives while it parses a command substitution, and the cluster
# would then not stop. capture VAR CMD... is VAR=$(CMD...) through a file.
SCRATCH="$RUN_DIR/.supervisor.$$"
trap 'rm -f "$SCRATCH".*' EXIT
CAPTURE_DEPTH=0  # nested captures write their own files
capture() {
  local __var="$1" __out __rc __file="$SCRATCH.$CAPTURE_DEPTH"; shift
  CAPTURE_DEPTH=$((CAPTURE_DEPTH + 1))
  "$@" > "$__file"; __rc=$?
  CAPTURE_DEPTH=$((CAPTURE_DEPTH - 1))
  IFS= read -r -d '' __out < "$__file"
  printf -v "$__var" '%s' "${__out%$'\n'}"
  return "$__rc"
}
# wait_for_status NAME KEY: waits until the process started as NAME has
# written KEY to its status file (STATUS_DIR/NAME.status), at most 60 s, or
# died; sets VALUE.
wait_for_status() {
  local name="$1" key="$2" pid="${PID[$1]}" file="$STATUS_DIR/$1.status" k fk fv
  VALUE=""
  for ((k = 0; k < 600; k++)); do
    if [ -f "$file" ]; then
      while read -r fk fv; do
        [ "$fk" = "$key" ] && { VALUE="$fv"; return 0; }
      done < "$file"
    fi
    kill -0 "$pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
# status_value NAME KEY: prints KEY's value from NAME's status file (nothing
# if absent).
status_value() {
  local fk fv
  [ -f "$STATUS_DIR/$1.status" ] || return 0
  while read -r fk fv; do
    [ "$fk" = "$2" ] && { echo "$fv"; return 0; }
  done < "$STATUS_DIR/$1.status"
}
peak_kb() {  # peak_kb PID: sets KB (VmHWM in kB; empty if gone)
  local key value rest
  KB=""
  while read -r key value rest; do
    [ "$key" = "VmHWM:" ] && { KB=$value; break; }
  done 2>/dev/null < "/proc/$1/status"
}

declare -A PID PEAK_KB NAME_OF LOG_OF STARTED_AT
STOPPING=0
START_TIME=$SECONDS

# Remembers the largest VmHWM seen of each live process (read before exit).
sample_memory() {
  local name
  for name in "${!PID[@]}"; do
    peak_kb "${PID[$name]}"
    if [ -n "$KB" ] && [ "$KB" -gt "${PEAK_KB[$name]:-0}" ]; then PEAK_KB[$name]=$KB; fi
  done
}

# start NAME LOGFILE CMD...: background process in its own session, so a
# terminal Ctrl-C reaches only this script and the stop order is ours.
start() {
  local name="$1" log="$2"; shift 2
  STARTED_AT[$name]=$SECONDS
  echo "=== $(date '+%F %T') starting: $*" >> "$log"
  LOG_OF[$name]="$log"
  rm -f "$STATUS_DIR/$name.status"  # a predecessor's
  setsid "$@" >> "$log" 2>&1 < /dev/null &
  PID[$name]=$!
  NAME_OF[$!]=$name
  # For operators and tests; renamed into place, so a reader never sees the
  # file empty.
  echo "$!" > "$RUN_DIR/$name.pid.tmp"
  mv -f "$RUN_DIR/$name.pid.tmp" "$RUN_DIR/$name.pid"
}

stop_one() {  # stop_one NAME TIMEOUT_S: SIGTERM, wait, SIGKILL if needed
  local name="$1" timeout="$2" pid="${PID[$1]:-}"
  [ -n "$pid" ] || return 0
  sample_memory
  kill -TERM "$pid" 2>/dev/null
  local k
  for ((k = 0; k < timeout * 10; k++)); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "run_local_cluster.sh: $name (pid $pid) did not stop in ${timeout}s; killing it" >&2
    kill -KILL "$pid" 2>/dev/null
  fi
  wait "$pid" 2>/dev/null
  unset "PID[$name]"
  rm -f "$RUN_DIR/$name.pid"
}

# stop_remote_actors: with --remote-actors, a stop (the budget, a signal, a
# failure) first asks the actors elsewhere to stop, so that they drain their
# unacknowledged chunks to a live replay: it writes RUN_DIR/actors.stop,
# which every run_actors.sh polls (once a second); each stops its actors and
# answers with RUN_DIR/actors-FIRST.stopped ("FIRST COUNT", the ids it ran).
# (The Slurm batch script, which knows when its actors' step has ended,
# answers for all of them with RUN_DIR/actors.stopped.) Waits until every
# remote actor that ran in this invocation (a counter file of its own) is
# answered for, polling every 0.2 s, at most REMOTE_STOP_TIMEOUT seconds;
# past that the servers stop anyway, and what those actors had not seen
# acknowledged counts as lost. No $(...) here (see capture).
REMOTE_STOP_TIMEOUT=30
stop_remote_actors() {
  [ "$REMOTE_ACTORS" -gt 0 ] && [ -f "$RUN_DIR/actors.args" ] || return 0
  local k id f first count waiting="" start=$SECONDS
  local -A answered
  printf 'stop requested at %(%F %T)T: %s\n' -1 "$STOP_REASON" > "$RUN_DIR/.actors.stop"
  mv -f "$RUN_DIR/.actors.stop" "$RUN_DIR/actors.stop"
  echo "run_local_cluster.sh: asking the remote actors to stop ($RUN_DIR/actors.stop)"
  for ((k = 0; k <= REMOTE_STOP_TIMEOUT * 5; k++)); do
    [ -f "$RUN_DIR/actors.stopped" ] && waiting="" && break
    answered=()
    for f in "$RUN_DIR"/actors-*.stopped; do
      [ -f "$f" ] || continue
      first="" count=""
      read -r first count < "$f"
      [[ "$first" =~ ^[0-9]+$ && "$count" =~ ^[0-9]+$ ]] || continue
      for ((id = first; id < first + count; id++)); do answered[$id]=1; done
    done
    waiting=""
    for ((id = ACTORS; id < ACTORS + REMOTE_ACTORS; id++)); do
      [ -n "${answered[$id]:-}" ] && continue
      for f in "$RUN_DIR"/accounting/actor-"$id".*.counters; do
        [ -f "$f" ] && [ -z "${OLD_COUNTERS[$f]:-}" ] && { waiting+=" $id"; break; }
      done
    done
    [ -z "$waiting" ] && break
    [ "$k" -lt $((REMOTE_STOP_TIMEOUT * 5)) ] && sleep 0.2
  done
  if [ -z "$waiting" ]; then
    echo "run_local_cluster.sh: the remote actors stopped ($((SECONDS - start))s)"
    return 0
  fi
  echo "run_local_cluster.sh: remote actor ids$waiting did not answer $RUN_DIR/actors.stop within ${REMOTE_STOP_TIMEOUT}s (no actors-FIRST.stopped from their run_actors.sh); stopping the servers anyway: what they had not seen acknowledged counts as lost" >&2
}

stop_all() {
  STOPPING=1
  local name
  sample_memory
  # Actors first (they drain to the replay), then the learner, then replay.
  for name in "${!PID[@]}"; do
    [[ "$name" == actor-* ]] && { kill -TERM "${PID[$name]}" 2>/dev/null; }
  done
  for name in "${!PID[@]}"; do [[ "$name" == actor-* ]] && stop_one "$name" 15; done
  [ -n "${PID[explainer]:-}" ] && stop_one explainer 10
  [ -n "${PID[learner]:-}" ] && stop_one learner 60
  [ -n "${PID[replay]:-}" ] && stop_one replay 60
}

# A finished run is left as it is: starting the processes would add updates.
if [ -n "$EPISODES" ] && [ -f "$RUN_DIR/episodes.csv" ]; then
  done_before=$(( $(wc -l < "$RUN_DIR/episodes.csv") - 1 ))
  if [ "$done_before" -ge "$EPISODES" ]; then
    echo "run_local_cluster.sh: $RUN_DIR already has $done_before >= $EPISODES episodes; nothing to do (use another --run-dir or a larger --episodes)"
    exit 0
  fi
fi

free_port() {  # a TCP port free on BIND_HOST right now
  python3 -c 'import socket, sys; s = socket.socket(); s.bind((sys.argv[1], 0)); print(s.getsockname()[1])' "$BIND_HOST"
}
# Bind addresses (and the weights port the explainer needs) are chosen
# before signals are trapped: no $(...) after this point (see capture).
declare -a BIND
for k in 0 1 2 3; do BIND[$k]="$(endpoint "$k")"; done
WEIGHTS_BIND="${BIND[1]}"
if [ -x "$BIN/xgdrl-explainer" ] && [ -z "$BASE_PORT" ]; then
  port="$(free_port)" || die "cannot choose a weights port (python3 needed)"
  WEIGHTS_BIND="tcp://$BIND_HOST:$port"
fi

on_signal() { echo; echo "run_local_cluster.sh: stopping (signal)"; STOP_REASON="interrupted"; }
trap on_signal INT TERM
STOP_REASON=""

# --- explainer (optional, first) -----------------------------------------
# Every other process reports to the explainer (resources; actors also their
# latest state), so it starts first and its bound endpoint overrides
# endpoints.explainer for all of them. It subscribes to the learner's weights,
# which do not exist yet: the learner is given a weights port chosen here
# (ZeroMQ's SUB connects before the PUB binds).
EXPLAINER_EP="(not built)"
# The replay logs every stored chunk (replay.wal) and checkpoints every 10
# minutes, so a crashed replay restarts with every acknowledged transition.
CLUSTER_SETS=("actor.num_actors=$((ACTORS + REMOTE_ACTORS))" "endpoints.control_token_file=$TOKEN_FILE"
              "replay.chunk_log_path=$RUN_DIR/replay.wal" "replay.checkpoint_period_s=600"
              "${CURVE_SETS[@]}")
ROLE_SETS=("${CLUSTER_SETS[@]}" "${SETS[@]}" "endpoints.explainer=")  # no explainer: no reports
if [ -x "$BIN/xgdrl-explainer" ]; then
  mkdir -p "$RUN_DIR/explainer"
  EXPLAINER_SETS=("${CURVE_SETS[@]}" "${SETS[@]}")
  [ ${#EXPLAINER_SETS[@]} -gt 0 ] && EXPLAINER_SETS=(--set "${EXPLAINER_SETS[@]}")
  EXPLAINER_ARGS=(--config "$CONFIG" "${EXPLAINER_SETS[@]}" --weights "$WEIGHTS_BIND"
                  --run-dir "$RUN_DIR/explainer" "${CALIBRATION_ARGS[@]}"
                  --status-file "$STATUS_DIR/explainer.status")
  start explainer "$LOGS/explainer.log" "$BIN/xgdrl-explainer" \
    "${EXPLAINER_ARGS[@]}" --endpoint "${BIND[3]}"
  if wait_for_status explainer endpoint; then
    EXPLAINER_EP="$VALUE"
    ROLE_SETS=("${CLUSTER_SETS[@]}" "${SETS[@]}" "endpoints.explainer=$EXPLAINER_EP")
  else
    EXPLAINER_EP="(failed to start; see $LOGS/explainer.log)"
    wait "${PID[explainer]}" 2>/dev/null; unset "PID[explainer]"
  fi
fi
# Replay, learner and actors: the user's --set plus the explainer endpoint
# (one --set list: a second --set would replace the first).
ROLE_ARGS=(--set "${ROLE_SETS[@]}")

# --- replay ---------------------------------------------------------------
REPLAY_ARGS=(--config "$CONFIG" "${ROLE_ARGS[@]}" --endpoint "${BIND[0]}"
             --checkpoint "$RUN_DIR/replay.ckpt" --stats-file "$REPLAY_STATS"
             --status-file "$STATUS_DIR/replay.status")
RESUMED=0
if [ -f "$RUN_DIR/replay.ckpt" ]; then REPLAY_ARGS+=(--restore "$RUN_DIR/replay.ckpt"); RESUMED=1; fi
start replay "$LOGS/replay.log" "$BIN/xgdrl-replay" "${REPLAY_ARGS[@]}"
wait_for_status replay endpoint || {
  echo "run_local_cluster.sh: the replay did not start; see $LOGS/replay.log:" >&2
  tail -5 "$LOGS/replay.log" >&2; stop_all; exit 1; }
REPLAY_EP="$VALUE"

# --- learner --------------------------------------------------------------
LEARNER_ARGS=(--config "$CONFIG" "${ROLE_ARGS[@]}" --run-dir "$RUN_DIR"
              --replay "$REPLAY_EP" --weights "$WEIGHTS_BIND" --stats "${BIND[2]}"
              --progress-period "$PROGRESS_PERIOD" --status-file "$STATUS_DIR/learner.status")
if [ -f "$RUN_DIR/learner.ckpt" ]; then LEARNER_ARGS+=(--resume); RESUMED=1; fi
start learner "$LOGS/learner.log" "$BIN/xgdrl-learner" "${LEARNER_ARGS[@]}"
wait_for_status learner stats || {
  echo "run_local_cluster.sh: the learner did not start; see $LOGS/learner.log:" >&2
  tail -5 "$LOGS/learner.log" >&2; stop_all; exit 1; }
STATS_EP="$VALUE"
wait_for_status learner weights; WEIGHTS_EP="$VALUE"
# What actors elsewhere need (orchestration/run_actors.sh): one argument a
# line, written once the servers are up.
if [ "$REMOTE_ACTORS" -gt 0 ]; then
  printf '%s\n' --config "$CONFIG" "${ROLE_ARGS[@]}" --replay "$REPLAY_EP" \
    --weights "$WEIGHTS_EP" --learner-stats "$STATS_EP" > "$RUN_DIR/.actors.args"
  mv "$RUN_DIR/.actors.args" "$RUN_DIR/actors.args"
fi

# Restarts reuse the bound endpoints, so every peer reconnects by itself
# (ZeroMQ), and resume from the role's checkpoint.
restart_role() {  # restart_role NAME
  case "$1" in
    replay)
      local args=(--config "$CONFIG" "${ROLE_ARGS[@]}" --endpoint "$REPLAY_EP"
                  --checkpoint "$RUN_DIR/replay.ckpt" --stats-file "$REPLAY_STATS"
                  --status-file "$STATUS_DIR/replay.status")
      [ -f "$RUN_DIR/replay.ckpt" ] && args+=(--restore "$RUN_DIR/replay.ckpt")
      start replay "$LOGS/replay.log" "$BIN/xgdrl-replay" "${args[@]}" ;;
    learner)
      local args=(--config "$CONFIG" "${ROLE_ARGS[@]}" --run-dir "$RUN_DIR"
                  --replay "$REPLAY_EP" --weights "$WEIGHTS_EP" --stats "$STATS_EP"
                  --progress-period "$PROGRESS_PERIOD" --status-file "$STATUS_DIR/learner.status")
      [ -f "$RUN_DIR/learner.ckpt" ] && args+=(--resume)
      start learner "$LOGS/learner.log" "$BIN/xgdrl-learner" "${args[@]}" ;;
    explainer)
      start explainer "$LOGS/explainer.log" "$BIN/xgdrl-explainer" \
        "${EXPLAINER_ARGS[@]}" --endpoint "$EXPLAINER_EP" ;;
    actor-*) start_actor "${1#actor-}" ;;
  esac
}
MAX_FAILURES=5
declare -A FAILURES NEXT_START RESTART_COUNT
# schedule_restart: the backoff doubles with each failure in a row
# (a process that ran 60 s or more resets the count); false past the cap.
schedule_restart() {  # schedule_restart NAME RC PID
  local name="$1" rc="$2" pid="$3" delay
  [ $((SECONDS - ${STARTED_AT[$name]:-0})) -ge 60 ] && FAILURES[$name]=0
  FAILURES[$name]=$(( ${FAILURES[$name]:-0} + 1 ))
  RESTART_COUNT[$name]=$(( ${RESTART_COUNT[$name]:-0} + 1 ))
  if [ "${FAILURES[$name]}" -gt "$MAX_FAILURES" ]; then
    echo "run_local_cluster.sh: $name failed $MAX_FAILURES times in a row; stopping; see ${LOG_OF[$name]}" >&2
    tail -3 "${LOG_OF[$name]}" >&2
    return 1
  fi
  delay=$(( 1 << (FAILURES[$name] - 1) )); [ "$delay" -gt 32 ] && delay=32
  NEXT_START[$name]=$((SECONDS + delay))
  echo "run_local_cluster.sh: $name (pid $pid) exited with status $rc; restarting it in ${delay}s (failure ${FAILURES[$name]} in a row, at most $MAX_FAILURES); see ${LOG_OF[$name]}" >&2
}

# --- actors ---------------------------------------------------------------
start_actor() {  # start_actor ID: next incarnation of actor ID
  local id="$1" file="$RUN_DIR/actor-$1.incarnation" inc=0
  [ -f "$file" ] && { read -r inc < "$file"; inc=$((inc + 1)); }
  echo "$inc" > "$file"
  start "actor-$id" "$LOGS/actor-$id.log" "$BIN/xgdrl-actor" --config "$CONFIG" \
    "${ROLE_ARGS[@]}" --actor-id "$id" --incarnation "$inc" --max-episodes 0 \
    --replay "$REPLAY_EP" --weights "$WEIGHTS_EP" --learner-stats "$STATS_EP" \
    --counters-file "$RUN_DIR/accounting/actor-$id.$inc.counters"
}
ROLES=(replay learner)
[ -n "${PID[explainer]:-}" ] && ROLES+=(explainer)
for ((i = 0; i < ACTORS; i++)); do start_actor "$i"; ROLES+=("actor-$i"); done

episodes_done() {  # rows of the learner's episodes.csv (header excluded)
  local n=0
  [ -f "$RUN_DIR/episodes.csv" ] && capture n wc -l < "$RUN_DIR/episodes.csv"
  n=$((n - 1)); [ "$n" -lt 0 ] && n=0
  echo "$n"
}
# Env frames stepped by the actors since this invocation started: the sum
# of kEnvFrames (accounting/actor_counters.h: value 10, at byte 8 * (2 + 10))
# over the counter files of the incarnations started since, here or by
# run_actors.sh elsewhere.
frames_done() {
  local f v total=0
  for f in "$RUN_DIR"/accounting/actor-*.counters; do
    [ -f "$f" ] || continue
    [ -n "${OLD_COUNTERS[$f]:-}" ] && continue
    od -An -t u8 -j 96 -N 8 "$f" > "$SCRATCH.frames" 2>/dev/null || continue
    read -r v < "$SCRATCH.frames"
    total=$((total + ${v:-0}))
  done
  echo "$total"
}

# "learner step S (U updates/s), weights vV" from the learner's status file.
learner_progress() {
  local k v step="" rate="" version=""
  if [ -f "$STATUS_DIR/learner.status" ]; then
    while read -r k v; do
      case "$k" in
        step) step="$v" ;; updates_per_s) rate="$v" ;; weights_version) version="$v" ;;
      esac
    done < "$STATUS_DIR/learner.status"
  fi
  if [ -n "$step" ]; then echo "learner step $step ($rate updates/s), weights v$version"
  else echo "learner starting"; fi
}

capture EPISODES_AT_START episodes_done
RESUMED_TEXT=""; [ "$RESUMED" = 1 ] && RESUMED_TEXT=" (resumed: $EPISODES_AT_START episodes so far)"
if [ -n "$EPISODES" ]; then BUDGET_TEXT="$EPISODES episodes"
elif [ -n "$DURATION" ]; then BUDGET_TEXT="$DURATION s"
else BUDGET_TEXT="the preset's (learner.max_env_frames / max_wall_time_s)"; fi
ACTORS_TEXT="$ACTORS actors"
[ "$REMOTE_ACTORS" = 0 ] || ACTORS_TEXT="$ACTORS actors here, $REMOTE_ACTORS elsewhere (orchestration/run_actors.sh --run-dir $RUN_DIR --first-id $ACTORS --count $REMOTE_ACTORS)"
VALIDATION_TEXT=off
CONFIRM_TEXT=""  # (no $(...) here: the INT/TERM trap is set, see above)
[ "$VALIDATE_CONFIRM" -gt 0 ] && CONFIRM_TEXT=" (a new best confirmed on $VALIDATE_CONFIRM more)"
[ "$VALIDATE_ENSEMBLE" -gt 1 ] && CONFIRM_TEXT="$CONFIRM_TEXT, the best $VALIDATE_ENSEMBLE as a Q ensemble"
[ "$VALIDATE_EVERY" -gt 0 ] && VALIDATION_TEXT="every ${VALIDATE_EVERY}s, $VALIDATE_EPISODES seeds from $VALIDATE_SEED_BASE$CONFIRM_TEXT -> $RUN_DIR/best.ckpt"
cat <<EOF
xgdrl local cluster: $ACTORS_TEXT, config $CONFIG
  run dir    $RUN_DIR$RESUMED_TEXT
  replay     $REPLAY_EP
  weights    $WEIGHTS_EP
  stats      $STATS_EP
  explainer  $EXPLAINER_EP
  logs       $LOGS/{replay,learner,actor-N}.log
  budget     $BUDGET_TEXT   (Ctrl-C stops and keeps a resumable run)
  security   $SECURITY_TEXT
  validation $VALIDATION_TEXT
EOF

# --- validation -------------------------------------------------------------
# One xgdrl-eval at a time in the background on a copy of the newest
# learner.ckpt (written atomically by the learner); the copy becomes
# best.ckpt when it beats every earlier one (validation.csv): more laps, or
# as many and a higher mean return.
VALIDATION_PID=""
LAST_VALIDATION=$SECONDS
best_score() { "$ROOT/orchestration/validate_checkpoint.sh" --best "$RUN_DIR"; }
# start_validation: orchestration/validate_checkpoint.sh in its own session
# (process group = its pid), so a stop can end it and its xgdrl-eval.
start_validation() {
  [ -f "$RUN_DIR/learner.ckpt" ] || return 0
  XGDRL_BUILD_DIR="$BUILD_DIR" setsid "$ROOT/orchestration/validate_checkpoint.sh" \
    "$RUN_DIR" "$VALIDATE_EPISODES" "$VALIDATE_SEED_BASE" "$VALIDATE_CONFIRM" "$VALIDATE_ENSEMBLE" \
    >> "$LOGS/validation.log" 2>&1 < /dev/null &
  VALIDATION_PID=$!
}
stop_validation() {  # SIGTERM to the validation's process group, then reap
  [ -n "$VALIDATION_PID" ] || return 0
  kill -TERM -- "-$VALIDATION_PID" 2>/dev/null
  wait "$VALIDATION_PID" 2>/dev/null
  rm -f "$RUN_DIR/validation/candidate.ckpt"
  VALIDATION_PID=""
}
validation_text() {
  [ -f "$RUN_DIR/validation.csv" ] || return 0
  local best; capture best best_score
  tail -1 "$RUN_DIR/validation.csv" | awk -F, -v b="$best" '$2 != "learner_step" {
    printf ", validation %.1f (laps %.0f%%, step %s), best (%s)", $3, 100 * $4, $2, b }'
}

# --- supervision ----------------------------------------------------------
last_progress=$SECONDS
EXIT=0
while [ -z "$STOP_REASON" ]; do
  sleep 1 & wait $! 2>/dev/null  # interruptible by the trap
  [ -n "$STOP_REASON" ] && break
  sample_memory
  for name in "${ROLES[@]}"; do
    if [ -n "${NEXT_START[$name]:-}" ]; then
      if [ "$SECONDS" -ge "${NEXT_START[$name]}" ]; then
        unset "NEXT_START[$name]"; restart_role "$name"
      fi
    elif ! kill -0 "${PID[$name]}" 2>/dev/null; then
      pid="${PID[$name]}"; wait "$pid"; rc=$?
      unset "PID[$name]"; rm -f "$RUN_DIR/$name.pid"
      if [ "$name" = learner ] && [ "$rc" = 0 ]; then
        STOP_REASON="the learner reached its budget (learner.max_updates, max_env_frames or max_wall_time_s)"
        break
      fi
      schedule_restart "$name" "$rc" "$pid" || { STOP_REASON="$name kept failing"; EXIT=1; break; }
    fi
  done
  [ -n "$STOP_REASON" ] && break
  if [ "$VALIDATE_EVERY" -gt 0 ]; then
    if [ -n "$VALIDATION_PID" ] && ! kill -0 "$VALIDATION_PID" 2>/dev/null; then
      wait "$VALIDATION_PID" 2>/dev/null; VALIDATION_PID=""
    fi
    if [ -z "$VALIDATION_PID" ] && [ $((SECONDS - LAST_VALIDATION)) -ge "$VALIDATE_EVERY" ]; then
      LAST_VALIDATION=$SECONDS; start_validation
    fi
  fi
  capture done_episodes episodes_done
  if [ -n "$EPISODES" ] && [ "$done_episodes" -ge "$EPISODES" ]; then STOP_REASON="$done_episodes episodes"; fi
  if [ -n "$DURATION" ] && [ $((SECONDS - START_TIME)) -ge "$DURATION" ]; then STOP_REASON="${DURATION}s elapsed"; fi
  if [ $((SECONDS - last_progress)) -ge "$PROGRESS_PERIOD" ]; then
    last_progress=$SECONDS
    elapsed=$((SECONDS - START_TIME))
    capture frames frames_done
    capture progress learner_progress
    capture validation validation_text
    printf '[%5ds] episodes %s, frames %s (%s/s), %s%s\n' "$elapsed" \
      "$done_episodes${EPISODES:+/$EPISODES}" "$frames" \
      "$(( elapsed > 0 ? frames / elapsed : 0 ))" "$progress" "$validation"
  fi
done

echo "run_local_cluster.sh: stopping ($STOP_REASON)"
ELAPSED=$((SECONDS - START_TIME))
stop_remote_actors
stop_all
# On a signal a validation in flight is abandoned; otherwise it finishes
# (bounded by its episodes), and a run that reached its budget validates its
# final checkpoint too, unless that one was scored already.
if [ "$VALIDATE_EVERY" -gt 0 ]; then
  if [ "$STOP_REASON" = interrupted ]; then
    stop_validation
  else
    if [ -n "$VALIDATION_PID" ]; then
      echo "run_local_cluster.sh: waiting for the running validation (Ctrl-C abandons it)"
      wait "$VALIDATION_PID" 2>/dev/null || stop_validation
      VALIDATION_PID=""
    fi
    if [[ "$STOP_REASON" == "the learner reached"* ]] &&
       { [ ! -f "$RUN_DIR/validation/validated.stamp" ] ||
         [ "$RUN_DIR/learner.ckpt" -nt "$RUN_DIR/validation/validated.stamp" ]; }; then
      # (The stamp has the mtime of the checkpoint last validated, not of the
      # row: a validation of an older copy may end after the final write.)
      echo "run_local_cluster.sh: validating the final checkpoint"
      start_validation
      wait "$VALIDATION_PID" 2>/dev/null || stop_validation
      VALIDATION_PID=""
    fi
  fi
fi
trap - INT TERM

# --- summary --------------------------------------------------------------
FRAMES=$(frames_done)
UPDATES="$(status_value learner step)"
MEAN100="$(awk -F, 'NR > 1 { r[n++] = $4 } END { if (n == 0) { print "n/a"; exit }
  s = 0; k = n < 100 ? n : 100; for (i = n - k; i < n; i++) s += r[i]; printf "%.1f (over %d)", s / k, k }' \
  "$RUN_DIR/episodes.csv" 2>/dev/null || echo n/a)"
echo "summary ($RUN_DIR):"
echo "  episodes         $(episodes_done) total, $(( $(episodes_done) - EPISODES_AT_START )) in this run"
echo "  env frames       $FRAMES stepped in this run, $(awk -v f="$FRAMES" -v t="$ELAPSED" 'BEGIN { printf "%.1f", (t > 0 ? f / t : 0) }') frames/s over ${ELAPSED}s"
echo "  learner updates  ${UPDATES:-n/a} (step count, across resumes)"
echo "  mean return      $MEAN100, last 100 episodes"
[ -f "$RUN_DIR/validation.csv" ] && echo "  validation       best $(best_score) (lap-finish rate, mean return on $VALIDATE_EPISODES seeds from $VALIDATE_SEED_BASE$CONFIRM_TEXT): $RUN_DIR/best.ckpt"
echo "  actor restarts   $(for ((i = 0; i < ACTORS; i++)); do printf '%s ' "${RESTART_COUNT[actor-$i]:-0}"; done)"
echo "  other restarts   replay ${RESTART_COUNT[replay]:-0}, learner ${RESTART_COUNT[learner]:-0}, explainer ${RESTART_COUNT[explainer]:-0}"
# Every transition the actors produced: stored, or lost and where
# (RUN_DIR/accounting.json; only after the replay's clean stop).
if [ -f "$REPLAY_STATS" ]; then
  echo "  transitions      $("$BIN/xgdrl-accounting" --run-dir "$RUN_DIR" 2>&1 | sed '2,$s/^/                   /')"
else
  echo "  transitions      not accounted: the replay did not stop cleanly (no $REPLAY_STATS)"
fi
echo "  peak memory (VmHWM):"
for name in $(printf '%s\n' "${!PEAK_KB[@]}" | sort -V); do
  printf '    %-10s %8.1f MB\n' "$name" "$(awk -v k="${PEAK_KB[$name]}" 'BEGIN { print k / 1024 }')"
done
left="$(for p in "${!NAME_OF[@]}"; do kill -0 "$p" 2>/dev/null && echo "$p"; done)"
[ -z "$left" ] || { echo "run_local_cluster.sh: processes left behind: $left" >&2; EXIT=1; }
exit "$EXIT"
