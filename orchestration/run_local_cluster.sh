#!/usr/bin/env bash
# Local demo until the distributed cluster lands (the cluster engineer will
# replace this script): builds xgdrl, then drives one short CarRacing-v3
# episode with xgdrl-env and records it into a run directory.
#
# Usage: orchestration/run_local_cluster.sh [--seed S] [--steps K] [--run-dir DIR]
# Environment: XGDRL_BUILD_DIR (default build/), as for build.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
SEED=0
STEPS=300
RUN_DIR=""

while [ $# -gt 0 ]; do
  case "$1" in
    --seed) SEED="$2"; shift 2 ;;
    --steps) STEPS="$2"; shift 2 ;;
    --run-dir) RUN_DIR="$2"; shift 2 ;;
    -h|--help) sed -n '2,8p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "run_local_cluster.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [ -z "$RUN_DIR" ]; then
  RUN_DIR="$ROOT/runs/local-$(date +%Y%m%d-%H%M%S)"
fi

XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh"
mkdir -p "$RUN_DIR"

"$BUILD_DIR/bin/xgdrl-env" rollout --seed "$SEED" --episodes 1 \
  --max-steps "$STEPS" --action 0,0.5,0 \
  --save-track "$RUN_DIR/track.json" --csv "$RUN_DIR/steps.csv" \
  --video "$RUN_DIR/episode.mp4" | tee "$RUN_DIR/returns.txt"

echo
echo "run directory: $RUN_DIR"
echo "  track.json   the episode's track (replay: xgdrl-env rollout --track ...)"
echo "  steps.csv    one row per step (position, reward, tiles, flags)"
echo "  episode.mp4  600x400 human view at 50 fps"
echo "  returns.txt  the episode return"
