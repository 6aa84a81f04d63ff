#!/usr/bin/env bash
# Soak (issue "Reliability"): a local cluster under a steady adversarial
# client for M minutes. The client (orchestration/soak/adversary.py) sends
# malformed frames (random bytes, mutated fuzz seeds) at --rate frames/s to
# the replay, the learner's stats endpoint and the explainer, on loopback
# only. Every 10 s the resident memory of every process is sampled. At the
# end the script reports each process's RSS slope (MB per hour, least
# squares after the first 20% of the run), the servers' rejection counts,
# the adversary's counts and the run's transition accounting, in
# RUN_DIR/soak.md (samples in RUN_DIR/soak_rss.csv).
#
# Usage: orchestration/soak.sh --minutes M [--run-dir DIR] [--config FILE]
#          [--rate R] [--base-port P] [--no-build] [--set field=value ...]
#   defaults: the smoke preset with learner.max_updates=0 (a small replay
#   that is full within seconds, so a slope is growth, not filling), rate 20,
#   ports 5750..5753, run dir runs/soak. The run dir must not exist yet.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
MINUTES="" RUN_DIR="$ROOT/runs/soak" CONFIG="$ROOT/orchestration/configs/smoke.textproto"
RATE=20 BASE_PORT=5750 BUILD=1 SETS=(learner.max_updates=0)
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) MINUTES="${2:-}"; shift 2 ;;
    --run-dir) RUN_DIR="${2:-}"; shift 2 ;;
    --config) CONFIG="${2:-}"; shift 2 ;;
    --rate) RATE="${2:-}"; shift 2 ;;
    --base-port) BASE_PORT="${2:-}"; shift 2 ;;
    --no-build) BUILD=0; shift ;;
    --set) shift; while [ $# -gt 0 ] && [[ "$1" != --* ]]; do SETS+=("$1"); shift; done ;;
    -h | --help) usage ;;
    *) echo "soak.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
[[ "$MINUTES" =~ ^[1-9][0-9]*$ ]] || { echo "soak.sh: --minutes M (a whole number >= 1) is required" >&2; usage; }
[[ "$RATE" =~ ^[0-9]+(\.[0-9]+)?$ ]] || { echo "soak.sh: --rate must be a number" >&2; exit 2; }
[[ "$BASE_PORT" =~ ^[0-9]+$ ]] || { echo "soak.sh: --base-port must be a port" >&2; exit 2; }
if [ -e "$RUN_DIR" ]; then echo "soak.sh: $RUN_DIR exists; give a new --run-dir" >&2; exit 2; fi

"$ROOT/orchestration/install_deps.sh" python3-zmq
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
[ "$BUILD" = 0 ] || XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh"
mkdir -p "$RUN_DIR"
RUN_DIR="$(cd "$RUN_DIR" && pwd)"
TOTAL=$((MINUTES * 60))
CLUSTER_LOG="$RUN_DIR/cluster.log"

XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/run_local_cluster.sh" --no-build \
  --actors 2 --config "$CONFIG" --duration "$TOTAL" --run-dir "$RUN_DIR" \
  --base-port "$BASE_PORT" --set "${SETS[@]}" > "$CLUSTER_LOG" 2>&1 < /dev/null &
CLUSTER=$!
ADVERSARY=""
cleanup() {
  [ -z "$ADVERSARY" ] || kill "$ADVERSARY" 2>/dev/null || true
  kill -TERM "$CLUSTER" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap 'cleanup; exit 130' INT TERM
# The banner's last line comes once every process is up.
for _ in $(seq 240); do
  grep -q '^  validation ' "$CLUSTER_LOG" 2>/dev/null && break
  kill -0 "$CLUSTER" 2>/dev/null || { echo "soak.sh: the cluster did not start:" >&2; tail -5 "$CLUSTER_LOG" >&2; exit 1; }
  sleep 0.5
done
grep -q '^  validation ' "$CLUSTER_LOG" || { echo "soak.sh: the cluster did not start within 120 s" >&2; cleanup; exit 1; }
START=$SECONDS
/usr/bin/python3 "$ROOT/orchestration/soak/adversary.py" --seconds "$((TOTAL > 20 ? TOTAL - 10 : TOTAL))" \
  --rate "$RATE" --corpus "$ROOT/fuzz/corpus/wire_envelope" --corpus "$ROOT/fuzz/corpus/explain_envelope" \
  "tcp://127.0.0.1:$BASE_PORT" "tcp://127.0.0.1:$((BASE_PORT + 2))" "tcp://127.0.0.1:$((BASE_PORT + 3))" \
  > "$RUN_DIR/adversary.log" 2>&1 &
ADVERSARY=$!
echo "soak.sh: ${MINUTES} min, adversary at ${RATE} frames/s; cluster log $CLUSTER_LOG"

RSS="$RUN_DIR/soak_rss.csv"
echo "elapsed_s,role,pid,rss_kb" > "$RSS"
while kill -0 "$CLUSTER" 2>/dev/null; do
  for f in "$RUN_DIR"/*.pid; do
    [ -f "$f" ] || continue
    role="$(basename "$f" .pid)"; pid="$(cat "$f" 2>/dev/null || true)"
    kb="$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)"
    [ -n "$kb" ] && echo "$((SECONDS - START)),$role,$pid,$kb" >> "$RSS"
  done
  sleep 10 & wait $! || true
done
wait "$CLUSTER" && CLUSTER_RC=0 || CLUSTER_RC=$?
wait "$ADVERSARY" 2>/dev/null || true
ADVERSARY=""
trap - INT TERM

# --- report ---------------------------------------------------------------
REPORT="$RUN_DIR/soak.md"
count() { grep -c -E "$2" "$RUN_DIR/logs/$1.log" 2>/dev/null || true; }
{
  echo "# Soak: ${MINUTES} min, adversary at ${RATE} frames/s"
  echo
  echo "Command: \`orchestration/soak.sh --minutes $MINUTES --rate $RATE\` (config $(basename "$CONFIG"), --set ${SETS[*]}); cluster exit status $CLUSTER_RC."
  echo
  echo "| process | samples | RSS first (MB) | RSS last (MB) | RSS max (MB) | slope after warm-up (MB/h) | slope, second half (MB/h) |"
  echo "|---|---|---|---|---|---|---|"
  # Least-squares slopes over each role's last process only (a restart starts
  # afresh): after the warm-up (the first 20%), and over the second half. A
  # leak grows in both; a one-time allocation (the explainer makes its
  # rollout envs at the first ground-truth request) is a step, which the
  # first slope counts and the second does not once it lies behind it.
  awk -F, -v warm="$((TOTAL / 5))" -v half="$((TOTAL / 2))" 'FNR == 1 { next }
    NR == FNR { lastpid[$2] = $3; next }
    function add(j, r, x, y) { m[j, r]++; sx[j, r] += x; sy[j, r] += y; sxx[j, r] += x * x; sxy[j, r] += x * y }
    function slope(j, r,   d) {
      d = m[j, r] * sxx[j, r] - sx[j, r] * sx[j, r]
      return (m[j, r] >= 3 && d > 0) ? sprintf("%+.1f", (m[j, r] * sxy[j, r] - sx[j, r] * sy[j, r]) / d) : "n/a"
    }
    { r = $2; if (!(r in n)) { order[++k] = r; first[r] = $4 }
      n[r]++; last[r] = $4; if ($4 > max[r]) max[r] = $4
      if ($3 == lastpid[r]) {
        x = $1 / 3600; y = $4 / 1024
        if ($1 >= warm) add(1, r, x, y)
        if ($1 >= half) add(2, r, x, y)
      } }
    END {
      for (i = 1; i <= k; i++) {
        r = order[i]
        printf "| %s | %d | %.1f | %.1f | %.1f | %s | %s |\n", r, n[r], first[r] / 1024, last[r] / 1024, max[r] / 1024, slope(1, r), slope(2, r)
      }
    }' "$RSS" "$RSS"
  echo
  echo "Rejected by the servers (log lines): replay $(count replay 'rejected'), learner stats $(count learner 'rejected stats message'), explainer $(count explainer 'rejected request')."
  echo
  echo "$(cat "$RUN_DIR/adversary.log" 2>/dev/null)"
  echo
  echo "A mutated frame that parses as a one-way message (an actor's state, a resource report) gets no reply, by design: the explainer logged $(count explainer 'state dropped') actor states and $(count explainer 'resource report dropped') resource reports dropped, and kept the others that passed its checks."
  echo
  echo '```'
  sed -n '/^summary /,$p' "$CLUSTER_LOG"
  echo '```'
} > "$REPORT"
cat "$REPORT"
exit "$CLUSTER_RC"
