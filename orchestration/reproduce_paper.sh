#!/usr/bin/env bash
# Reproduces the Portugal et al. 2022 CarRacing experiment: RUNS training
# runs of EPISODES episodes with the paper preset (both P methods computed
# in the same run, as the paper's agents 1-5), one after another, each in
# its own run directory with its own seed; then xgdrl-eval on every run's
# final checkpoint (100 fixed seeds, unmodified reward, plus calibration of
# both P methods against Monte-Carlo rollouts) and the report over all runs.
#
# Usage: orchestration/reproduce_paper.sh [--root DIR] [--runs N]
#          [--episodes M] [--actors A] [--eval-episodes E]
#          [--calibration-episodes C] [--rollouts K] [--workers W]
#          [--base-port P] [--no-eval] [--no-build]
#   --root DIR   parent of run-1..run-N and report/ (default runs/paper-repro)
#   --runs N     training runs (default 5, seeds 1..N: --set seed=i)
#   --episodes M episodes per run (default 500)
#   --actors A   actor processes per run (default 1: the paper's single agent)
#   --eval-episodes E         xgdrl-eval episodes per run (default 100)
#   --calibration-episodes C  of those, episodes whose states are scored (3)
#   --rollouts K              Monte-Carlo rollouts per action (default 8)
#   --workers W               xgdrl-eval threads (default 2)
#   --base-port P  run i uses ports P+10i..P+10i+3 (default 5700)
#   --no-eval    skip xgdrl-eval
#   --no-build   do not run orchestration/build.sh first
# An interrupted invocation resumes: run_local_cluster.sh continues an
# existing run dir, a finished one is skipped.
#
# Wall time on the 2-core development machine (shared): the learner paces
# training at one update (2 x 64 samples) per agent step. Measured: run 1
# (learner on 1 thread, load 3-8) 500 episodes in 1.01 h; run 2 (the
# preset's 2 threads, quiet machine, ~55 updates/s) in 0.46 h; with 2
# actors on 2026-12-17, 88k updates at ~50/s, 0.49 h, and after the
# learner's byte inputs and decode thread, 86k updates at ~72/s in 19.9 min
# (docs/benchmarks.md, Cluster); each
# evaluation (100 episodes, 2 workers, 3 calibration episodes, K = 8)
# 1.5-2.5 min. So 5 runs with 2 actors take ~2 h. docs/evaluation.md has the figures.
# Environment: XGDRL_BUILD_DIR (default build/), as for build.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"

OUT_ROOT="$ROOT/runs/paper-repro"
RUNS=5
EPISODES=500
ACTORS=1
EVAL_EPISODES=100
CALIB_EPISODES=3
ROLLOUTS=8
WORKERS=2
BASE_PORT=5700
EVAL=1
BUILD=1
usage() { sed -n '2,33p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "reproduce_paper.sh: $*" >&2; exit 2; }
posint() { [[ "$2" =~ ^[1-9][0-9]*$ ]] || die "$1 needs a positive integer"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --root) OUT_ROOT="${2:-}"; shift 2 ;;
    --runs) RUNS="${2:-}"; posint "$1" "$RUNS"; shift 2 ;;
    --episodes) EPISODES="${2:-}"; posint "$1" "$EPISODES"; shift 2 ;;
    --actors) ACTORS="${2:-}"; posint "$1" "$ACTORS"; shift 2 ;;
    --eval-episodes) EVAL_EPISODES="${2:-}"; posint "$1" "$EVAL_EPISODES"; shift 2 ;;
    --calibration-episodes) CALIB_EPISODES="${2:-}"; shift 2 ;;
    --rollouts) ROLLOUTS="${2:-}"; posint "$1" "$ROLLOUTS"; shift 2 ;;
    --workers) WORKERS="${2:-}"; posint "$1" "$WORKERS"; shift 2 ;;
    --base-port) BASE_PORT="${2:-}"; posint "$1" "$BASE_PORT"; shift 2 ;;
    --no-eval) EVAL=0; shift ;;
    --no-build) BUILD=0; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ "$CALIB_EPISODES" =~ ^[0-9]+$ ]] || die "--calibration-episodes needs a count"
[ "$CALIB_EPISODES" -le "$EVAL_EPISODES" ] || die "--calibration-episodes exceeds --eval-episodes"
mkdir -p "$OUT_ROOT"
OUT_ROOT="$(cd "$OUT_ROOT" && pwd)"
CONFIG="$ROOT/orchestration/configs/paper.textproto"

if [ "$BUILD" = 1 ]; then
  XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh" || die "build failed"
fi
[ -x "$BUILD_DIR/bin/xgdrl-eval" ] || [ "$EVAL" = 0 ] || die "missing $BUILD_DIR/bin/xgdrl-eval"

start=$SECONDS
DIRS=()
for ((i = 1; i <= RUNS; i++)); do
  dir="$OUT_ROOT/run-$i"
  DIRS+=("$dir")
  echo "=== run $i/$RUNS: $dir (seed $i, $EPISODES episodes) ==="
  t=$SECONDS
  # Fixed ports, and the explainer's address handed to every process: the
  # actors and the replay send their resource reports (Fig. 8) to
  # endpoints.explainer, which must be the port the explainer binds.
  port=$((BASE_PORT + 10 * i))
  XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/run_local_cluster.sh" --no-build \
    --config "$CONFIG" --actors "$ACTORS" --episodes "$EPISODES" \
    --run-dir "$dir" --base-port "$port" \
    --set "seed=$i" "endpoints.explainer=tcp://127.0.0.1:$((port + 3))" ||
    die "run $i failed (see $dir/logs)"
  echo "=== run $i took $(( (SECONDS - t) / 60 )) min ==="
  if [ "$EVAL" = 1 ]; then
    t=$SECONDS
    (cd "$ROOT" && "$BUILD_DIR/bin/xgdrl-eval" --config "$CONFIG" --set "seed=$i" \
       --checkpoint "$dir/learner.ckpt" --out "$dir/eval" \
       --episodes "$EVAL_EPISODES" --workers "$WORKERS" \
       --calibration-episodes "$CALIB_EPISODES" --rollouts "$ROLLOUTS") \
      | tee "$dir/eval.txt" || die "xgdrl-eval failed on run $i"
    echo "=== evaluation of run $i took $(( (SECONDS - t) / 60 )) min ==="
  fi
done
"$ROOT/orchestration/report.sh" --out "$OUT_ROOT/report" "${DIRS[@]}"
echo "reproduce_paper.sh: done in $(( (SECONDS - start) / 60 )) min; report in $OUT_ROOT/report/summary.md"
