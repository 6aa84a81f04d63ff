#!/usr/bin/env bash
# Fits post-hoc calibration maps of every success-probability method on
# calibration seeds, then scores every method raw and calibrated on the
# unseen test seeds, for one learner checkpoint (issue "Calibrated success
# probability").
#
# Usage: orchestration/calibrate.sh [--workers N] [--rollouts K]
#          [--epsilon E] [--interval S] [--fit-episodes N] [--score-episodes N]
#          [--refit-episodes N] CHECKPOINT OUT_DIR
#
#   refit  with --refit-episodes N > 0, first xgdrl-fit-success: the success
#          network is refitted on N episodes of the explained policy
#          (epsilon-greedy at --epsilon, seeds 3000000..), labelled with
#          their outcomes; OUT_DIR/refit.ckpt (refit.txt: the epochs) is
#          then the checkpoint calibrated below and the one to serve (by a
#          cluster whose learner never samples: the README's explain
#          recipe), and the network it replaced is scored beside it
#          (success_reference, which also gets a map)
#   fit    xgdrl-eval on seeds 1000100.. (--fit-episodes, default 50): at
#          every --interval agent steps (default 20) of each greedy episode
#          the state is restored and K (--rollouts, default 16) rollouts of
#          the agent's own action run under epsilon-greedy at --epsilon
#          (default 0.02, the actors' final exploration); the maps go to
#          OUT_DIR/calibration.json (isotonic, Platt below 50 pairs)
#   score  xgdrl-eval on the test seeds 1000000..1000099 (100 episodes,
#          unshaped, 1000 frames; states of the first --score-episodes,
#          default 50) with the maps applied: OUT_DIR/score/ holds the
#          table (calibration_scores.csv), the reliability bins and the
#          per-pair samples; OUT_DIR/score.txt the printed summary;
#          OUT_DIR/calibration_table.md and reliability_*.png the table
#          and the reliability diagrams (report/calibration_report.py)
# Then serve the maps: orchestration/run_local_cluster.sh --calibration
# OUT_DIR/calibration.json ... (or xgdrl-explainer --calibration FILE).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
WORKERS=2 ROLLOUTS=16 EPSILON=0.02 INTERVAL=20 FIT_EPISODES=50 SCORE_EPISODES=50
REFIT_EPISODES=0 REFERENCE=()
usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --workers) WORKERS="$2"; shift 2 ;;
    --rollouts) ROLLOUTS="$2"; shift 2 ;;
    --epsilon) EPSILON="$2"; shift 2 ;;
    --interval) INTERVAL="$2"; shift 2 ;;
    --fit-episodes) FIT_EPISODES="$2"; shift 2 ;;
    --score-episodes) SCORE_EPISODES="$2"; shift 2 ;;
    --refit-episodes) REFIT_EPISODES="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --*) echo "calibrate.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
[ ${#ARGS[@]} -eq 2 ] || { usage >&2; exit 2; }
for n in "$WORKERS" "$ROLLOUTS" "$INTERVAL" "$FIT_EPISODES" "$SCORE_EPISODES" "$REFIT_EPISODES"; do
  [[ "$n" =~ ^[0-9]+$ ]] || { echo "calibrate.sh: '$n' is not a count (see --help)" >&2; exit 2; }
done
CHECKPOINT="${ARGS[0]}" OUT="${ARGS[1]}"
[ -f "$CHECKPOINT" ] || { echo "calibrate.sh: no checkpoint $CHECKPOINT" >&2; exit 2; }
for b in xgdrl-eval xgdrl-fit-success; do
  [ -x "$BIN/$b" ] || { echo "calibrate.sh: build first (orchestration/build.sh)" >&2; exit 2; }
done
mkdir -p "$OUT"
if [ "$REFIT_EPISODES" -gt 0 ]; then
  echo "== refit the success network on seeds 3000000..$((3000000 + REFIT_EPISODES - 1))"
  start=$SECONDS
  "$BIN/xgdrl-fit-success" --checkpoint "$CHECKPOINT" --out "$OUT/refit.ckpt" \
    --episodes "$REFIT_EPISODES" --epsilon "$EPSILON" --workers "$WORKERS" |
    tee "$OUT/refit.txt"
  echo "refit wall time $((SECONDS - start)) s" | tee -a "$OUT/refit.txt"
  REFERENCE=(--reference-checkpoint "$CHECKPOINT")
  CHECKPOINT="$OUT/refit.ckpt"
fi
COMMON=(--checkpoint "$CHECKPOINT" --workers "$WORKERS" --rollouts "$ROLLOUTS"
        --calibration-epsilon "$EPSILON" --calibration-interval "$INTERVAL"
        --calibration-greedy-only ${REFERENCE[@]+"${REFERENCE[@]}"})

echo "== fit on seeds 1000100..$((1000100 + FIT_EPISODES - 1))"
start=$SECONDS
"$BIN/xgdrl-eval" "${COMMON[@]}" --seed-base 1000100 --episodes "$FIT_EPISODES" \
  --calibration-episodes "$FIT_EPISODES" --fit-calibration "$OUT/calibration.json" \
  --out "$OUT/fit" | tee "$OUT/fit.txt"
echo "fit wall time $((SECONDS - start)) s" | tee -a "$OUT/fit.txt"

echo "== score on seeds 1000000..1000099 (states of the first $SCORE_EPISODES)"
start=$SECONDS
"$BIN/xgdrl-eval" "${COMMON[@]}" --seed-base 1000000 --episodes 100 \
  --calibration-episodes "$SCORE_EPISODES" --calibration "$OUT/calibration.json" \
  --out "$OUT/score" | tee "$OUT/score.txt"
echo "score wall time $((SECONDS - start)) s" | tee -a "$OUT/score.txt"
/usr/bin/python3 "$ROOT/orchestration/report/calibration_report.py" --out "$OUT" "$OUT/score"
