#!/usr/bin/env bash
# Scores the checkpoints kept by keep_checkpoints.sh on the validation seeds
# (xgdrl-eval, greedy, unshaped, 1000 frames, EPISODES from SEED_BASE): for
# each kept checkpoint from index FROM on (in time order), the checkpoint
# alone (k = 1) and the averages (xgdrl-average-checkpoints) of the k = 3 and
# k = 5 kept checkpoints ending at it. Rows go to RUN_DIR/averaged/scores.csv
# (k,index,last_file,learner_step,return_mean,lap_finish_rate); rows already
# there are skipped, so it can be rerun. Produced
# docs/results/solve/run-10/averaged_checkpoints.csv (FROM 6).
#
# Usage: orchestration/score_averaged_checkpoints.sh RUN_DIR [FROM [EPISODES [SEED_BASE]]]
# Environment: XGDRL_BUILD_DIR (default build/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
[ $# -ge 1 ] && [ $# -le 4 ] || { sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
RUN_DIR="$1" FROM="${2:-0}" EPISODES="${3:-100}" SEED_BASE="${4:-2000000}"
OUT="$RUN_DIR/averaged"
mkdir -p "$OUT"
csv="$OUT/scores.csv"
[ -f "$csv" ] || echo "k,index,last_file,learner_step,return_mean,lap_finish_rate" > "$csv"
field() { grep -oE "\"$1\": [-0-9.e+]+" "$OUT/latest/eval_summary.json" | awk '{print $2}'; }
mapfile -t files < <(ls "$RUN_DIR"/kept/ckpt-*.ckpt | sort)
for ((i = FROM; i < ${#files[@]}; i++)); do
  for k in 1 3 5; do
    (( i + 1 >= k )) || continue
    grep -q "^$k,$i," "$csv" && continue
    candidate="${files[$i]}"
    if [ "$k" -gt 1 ]; then
      candidate="$OUT/candidate.ckpt"
      "$BIN/xgdrl-average-checkpoints" --out "$candidate" "${files[@]:i+1-k:k}" > /dev/null
    fi
    "$BIN/xgdrl-eval" --checkpoint "$candidate" --episodes "$EPISODES" \
      --seed-base "$SEED_BASE" --workers 2 --out "$OUT/latest" > "$OUT/eval.log" 2>&1
    echo "$k,$i,$(basename "${files[$i]}"),$(field learner_step),$(field return_mean),$(field lap_finish_rate)" >> "$csv"
  done
done
rm -f "$OUT/candidate.ckpt"
