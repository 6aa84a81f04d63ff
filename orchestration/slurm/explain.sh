#!/usr/bin/env bash
# Asks the explainer of a running xgdrl job (orchestration/slurm/xgdrl.sbatch)
# from any host that shares its run directory, e.g. the submit host:
#   orchestration/slurm/explain.sh RUN_DIR why --actor 0
#   orchestration/slurm/explain.sh RUN_DIR resources
# Everything after RUN_DIR goes to xgdrl-explain (see its --help), except
# --set: the job's CURVE keys take that. The endpoint comes from the
# explainer's status file (RUN_DIR/status/explainer.status), the keys from
# RUN_DIR/keys/curve.sets and the config from RUN_DIR/actors.args, all
# written anew by each job.
# Environment: XGDRL_BUILD_DIR (default build/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
die() { echo "explain.sh: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: explain.sh RUN_DIR why|why-not|ground-truth|resources|status [flags]"
RUN_DIR="$1"; shift
[ -x "$BIN/xgdrl-explain" ] || die "no $BIN/xgdrl-explain: build first (orchestration/build.sh)"
STATUS="$RUN_DIR/status/explainer.status"
[ -f "$RUN_DIR/explainer.pid" ] && [ -f "$STATUS" ] && [ -f "$RUN_DIR/actors.args" ] &&
  [ -f "$RUN_DIR/keys/curve.sets" ] ||
  die "no explainer running for $RUN_DIR (is the job running? squeue; its servers up?)"
ENDPOINT="$(awk '$1 == "endpoint" { print $2 }' "$STATUS")"
[ -n "$ENDPOINT" ] || die "$STATUS has no endpoint yet"
mapfile -t SETS < "$RUN_DIR/keys/curve.sets"
# actors.args has one argument a line; the config's path follows --config.
CONFIG="$(awk 'prev == "--config" { print; exit } { prev = $0 }' "$RUN_DIR/actors.args")"
[ -n "$CONFIG" ] || die "no --config in $RUN_DIR/actors.args"
exec "$BIN/xgdrl-explain" "$@" --endpoint "$ENDPOINT" --config "$CONFIG" --set "${SETS[@]}"
