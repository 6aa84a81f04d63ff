#!/usr/bin/env bash
# Runs actors for a cluster whose servers run elsewhere
# (run_local_cluster.sh --remote-actors M): on another host, or in another
# network namespace, that shares the run directory with it.
#
# Usage: orchestration/run_actors.sh --run-dir DIR --count N [--first-id K]
#          [--no-build]
#
#   --run-dir DIR   the cluster's run directory; its actors.args (written by
#                   the cluster once its servers are up: config, overrides,
#                   CURVE keys, endpoints) is waited for, at most 120 s
#   --count N       actors to run, ids K..K+N-1 (default K 0)
#
# Logs go to DIR/logs/actor-ID.log and counters to DIR/accounting/, as the
# cluster's own actors do, so its summary accounts for these too. A crashed
# actor is restarted with a new incarnation after a backoff (1, 2, 4 ... 32 s).
# SIGINT or SIGTERM stops them (each drains its unacknowledged chunks) and
# exits 0, and so does the cluster's stop request: when the cluster stops
# (its budget, a signal) it first writes DIR/actors.stop, polled here once a
# second. Either way this script then answers with DIR/actors-K.stopped
# ("K N": the ids it ran), which the cluster waits for (at most 30 s) before
# it stops its servers, so nothing is left unacknowledged. Started after the
# cluster has stopped (actors.args and actors.stop both from that run), it
# exits at once.
# Environment: XGDRL_BUILD_DIR (default build/), as for build.sh.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD_DIR/bin"
usage() { sed -n '2,25p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "run_actors.sh: $*" >&2; exit 2; }

RUN_DIR="" COUNT="" FIRST=0 BUILD=1
while [ $# -gt 0 ]; do
  case "$1" in
    --run-dir) RUN_DIR="${2:-}"; shift 2 ;;
    --count) COUNT="${2:-}"; shift 2 ;;
    --first-id) FIRST="${2:-}"; shift 2 ;;
    --no-build) BUILD=0; shift ;;
    -h | --help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[ -n "$RUN_DIR" ] && [ -d "$RUN_DIR" ] || die "--run-dir DIR (an existing run directory) is required"
[[ "$COUNT" =~ ^[1-9][0-9]*$ ]] || die "--count needs a positive integer"
[[ "$FIRST" =~ ^[0-9]+$ ]] || die "--first-id needs a whole number"
RUN_DIR="$(cd "$RUN_DIR" && pwd)"
if [ "$BUILD" = 1 ] || [ ! -x "$BIN/xgdrl-actor" ]; then
  XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh" || die "build failed"
fi
[ -x "$BIN/xgdrl-actor" ] || die "missing $BIN/xgdrl-actor (build failed?)"

ARGS_FILE="$RUN_DIR/actors.args"
for _ in $(seq 1200); do [ -f "$ARGS_FILE" ] && break; sleep 0.1; done
[ -f "$ARGS_FILE" ] || die "no $ARGS_FILE after 120 s: start the cluster with --remote-actors"
mapfile -t ACTOR_ARGS < "$ARGS_FILE"
mkdir -p "$RUN_DIR/logs" "$RUN_DIR/accounting"
STOP_FILE="$RUN_DIR/actors.stop"  # the cluster's stop request
LAST=$((FIRST + COUNT - 1))
answer_stop() {  # the answer to actors.stop, written whole for the cluster
  echo "$FIRST $COUNT" > "$RUN_DIR/.actors-$FIRST.stopped.$$"
  mv -f "$RUN_DIR/.actors-$FIRST.stopped.$$" "$RUN_DIR/actors-$FIRST.stopped"
}
if [ -f "$STOP_FILE" ]; then
  echo "run_actors.sh: the cluster of $RUN_DIR is stopping or has stopped ($STOP_FILE); no actors started"
  answer_stop
  exit 0
fi

declare -A PID FAILURES NEXT_START STARTED_AT
start_actor() {  # start_actor ID: its next incarnation
  local id="$1" file="$RUN_DIR/actor-$1.incarnation" inc=0
  [ -f "$file" ] && { read -r inc < "$file"; inc=$((inc + 1)); }
  echo "$inc" > "$file"
  local log="$RUN_DIR/logs/actor-$id.log"
  echo "=== $(date '+%F %T') starting on $(hostname): actor $id incarnation $inc" >> "$log"
  setsid "$BIN/xgdrl-actor" "${ACTOR_ARGS[@]}" --actor-id "$id" --incarnation "$inc" \
    --max-episodes 0 --counters-file "$RUN_DIR/accounting/actor-$id.$inc.counters" \
    >> "$log" 2>&1 < /dev/null &
  PID[$id]=$!
  STARTED_AT[$id]=$SECONDS
}
STOP=0
trap 'STOP=1' INT TERM
for id in $(seq "$FIRST" "$LAST"); do start_actor "$id"; FAILURES[$id]=0; done
echo "run_actors.sh: actors $FIRST..$LAST for $RUN_DIR (logs in $RUN_DIR/logs/)"

while [ "$STOP" = 0 ]; do
  if [ -f "$STOP_FILE" ]; then
    echo "run_actors.sh: the cluster asks its actors to stop ($STOP_FILE)"
    break
  fi
  for id in "${!PID[@]}"; do
    pid="${PID[$id]}"
    if [ -n "$pid" ] && ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid"; rc=$?
      [ "$STOP" = 1 ] && break
      # A run of 60 s or more resets the backoff.
      [ $((SECONDS - STARTED_AT[$id])) -ge 60 ] && FAILURES[$id]=0
      FAILURES[$id]=$((FAILURES[$id] + 1))
      delay=$((1 << (FAILURES[$id] - 1))); [ "$delay" -gt 32 ] && delay=32
      echo "run_actors.sh: actor $id exited ($rc); restarting in ${delay}s"
      PID[$id]=""
      NEXT_START[$id]=$((SECONDS + delay))
    fi
    if [ -z "${PID[$id]}" ] && [ "$SECONDS" -ge "${NEXT_START[$id]:-0}" ]; then
      start_actor "$id"
    fi
  done
  sleep 1 & wait $! 2>/dev/null
done

echo "run_actors.sh: stopping"
for id in "${!PID[@]}"; do [ -n "${PID[$id]}" ] && kill -TERM "${PID[$id]}" 2>/dev/null; done
for id in "${!PID[@]}"; do
  pid="${PID[$id]}"
  [ -n "$pid" ] || continue
  for _ in $(seq 150); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$pid" 2>/dev/null && { echo "run_actors.sh: actor $id did not stop in 15 s; killing it" >&2; kill -KILL "$pid"; }
  wait "$pid" 2>/dev/null
done
answer_stop
echo "run_actors.sh: actors $FIRST..$LAST stopped"
exit 0
