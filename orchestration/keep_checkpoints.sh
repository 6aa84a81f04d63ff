#!/usr/bin/env bash
# Keeps a copy of every learner.ckpt a running cluster writes, as
# RUN_DIR/kept/ckpt-MTIME.ckpt (the learner overwrites learner.ckpt every
# learner.checkpoint_period_s; about 16 MB each for the solve preset). For
# experiments on a run's checkpoints, e.g. score_averaged_checkpoints.sh.
# Stops when process PID (e.g. the run_local_cluster.sh started beside it)
# has exited, after one last copy.
#
# Usage: orchestration/keep_checkpoints.sh RUN_DIR PID
set -euo pipefail
[ $# -eq 2 ] || { sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
RUN_DIR="$1" WATCH="$2"
mkdir -p "$RUN_DIR/kept"
last=""
keep() {
  [ -f "$RUN_DIR/learner.ckpt" ] || return 0
  local m; m="$(stat -c %Y "$RUN_DIR/learner.ckpt")"
  # learner.ckpt is replaced by a rename, so a copy is never half-written.
  [ "$m" = "$last" ] || { cp -p "$RUN_DIR/learner.ckpt" "$RUN_DIR/kept/ckpt-$m.ckpt" && last="$m"; }
}
while kill -0 "$WATCH" 2>/dev/null; do keep; sleep 10; done
keep
