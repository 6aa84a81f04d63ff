#!/usr/bin/env bash
# Cluster throughput benchmark: runs run_local_cluster.sh for a fixed time
# with 1, 2 and 4 actors (or the counts given) and prints env frames/s,
# learner updates and each process's peak memory per run.
#
# Usage: orchestration/bench_cluster.sh [--duration S] [--config FILE]
#          [--actors "1 2 4"] [--set field=value ...]
# Environment: XGDRL_BUILD_DIR (default build/); builds nothing itself.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DURATION=60
CONFIG="$ROOT/orchestration/configs/paper.textproto"
COUNTS="1 2 4"
SETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="$2"; shift 2 ;;
    --config) CONFIG="$2"; shift 2 ;;
    --actors) COUNTS="$2"; shift 2 ;;
    --set) shift; while [ $# -gt 0 ] && [[ "$1" != --* ]]; do SETS+=("$1"); shift; done ;;
    -h|--help) sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench_cluster.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
SET_ARGS=()
if [ ${#SETS[@]} -gt 0 ]; then SET_ARGS=(--set "${SETS[@]}"); fi
TMP="$(mktemp -d)"
echo "config $(basename "$CONFIG") ${SETS[*]:-}, ${DURATION}s per run"
for n in $COUNTS; do
  out="$TMP/actors-$n.txt"
  "$ROOT/orchestration/run_local_cluster.sh" --no-build --actors "$n" --duration "$DURATION" \
    --config "$CONFIG" --run-dir "$TMP/run-$n" --progress-period 1000 "${SET_ARGS[@]}" > "$out" 2>&1
  fps="$(sed -nE 's/.* ([0-9.]+) frames\/s over.*/\1/p' "$out")"
  updates="$(sed -nE 's/^  learner updates +([0-9]+).*/\1/p' "$out")"
  mem="$(awk '/peak memory/ { on = 1; next } on && NF == 3 { printf "%s %s MB, ", $1, $2 }' "$out")"
  printf 'actors %d: %8s env frames/s, %6s learner updates in %ss; peak %s\n' \
    "$n" "${fps:-?}" "${updates:-?}" "$DURATION" "${mem%, }"
done
rm -rf "$TMP"
