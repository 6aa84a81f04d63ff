#!/usr/bin/env bash
# orchestration/validate_checkpoint.sh with ENSEMBLE_SIZE 3, a stand-in
# xgdrl-eval (each checkpoint file says its step and score) and a stand-in
# xgdrl-ensemble-checkpoints (best.ckpt = its inputs concatenated): the
# three best scored copies stay in validation/top/, best first and ties in
# the order scored; best.ckpt is rewritten, best first, exactly when a copy
# enters the top; validation.csv's best column marks the new bests, as
# without an ensemble.
set -euo pipefail
ROOT="$1" OUT="$2"
rm -rf "$OUT" && mkdir -p "$OUT/bin" "$OUT/run"
cat > "$OUT/bin/xgdrl-eval" <<'STUB'
#!/usr/bin/env bash
while [ $# -gt 0 ]; do
  case "$1" in --checkpoint) ckpt="$2" ;; --out) out="$2" ;; esac; shift 2
done
read -r step laps mean < "$ckpt"
mkdir -p "$out"
echo "{\"learner_step\": $step, \"lap_finish_rate\": $laps, \"return_mean\": $mean}" > "$out/eval_summary.json"
STUB
cat > "$OUT/bin/xgdrl-ensemble-checkpoints" <<'STUB'
#!/usr/bin/env bash
[ "$1" = --out ] || exit 1
out="$2"; shift 2
echo "$@" | xargs -n1 basename | tr '\n' ' ' >> "$(dirname "$0")/ensemble_calls"
echo >> "$(dirname "$0")/ensemble_calls"
cat "$@" > "$out.tmp" && mv "$out.tmp" "$out"
STUB
chmod +x "$OUT/bin/"*
run="$OUT/run"
i=0
while read -r step laps mean; do
  i=$((i + 1))
  echo "$step $laps $mean" > "$run/learner.ckpt"
  touch -d "@$((1000000 + i))" "$run/learner.ckpt"
  XGDRL_BUILD_DIR="$OUT" "$ROOT/orchestration/validate_checkpoint.sh" "$run" 1 2000000 0 3
done <<'STEPS'
1 0.5 800
2 0.9 900
3 0.8 950
4 0.9 900
5 0.7 990
6 0.95 910
STEPS
fail() { echo "check_validation_ensemble: $*" >&2; exit 1; }
# Step 4 ties step 2 and goes after it; step 5 never enters, so five writes.
expected="step-1.ckpt
step-2.ckpt step-1.ckpt
step-2.ckpt step-3.ckpt step-1.ckpt
step-2.ckpt step-4.ckpt step-3.ckpt
step-6.ckpt step-2.ckpt step-4.ckpt"
[ "$(sed 's/ $//' "$OUT/bin/ensemble_calls")" = "$expected" ] ||
  fail "ensembles written: $(cat "$OUT/bin/ensemble_calls")"
[ "$(cut -d, -f1 "$run/validation/top/top.csv" | tr '\n' ' ')" = "6 2 4 " ] ||
  fail "top.csv: $(cat "$run/validation/top/top.csv")"
[ "$(cd "$run/validation/top" && ls step-*.ckpt | tr '\n' ' ')" = "step-2.ckpt step-4.ckpt step-6.ckpt " ] ||
  fail "top/ holds $(ls "$run/validation/top")"
[ "$(cat "$run/best.ckpt" | tr '\n' ' ')" = "6 0.95 910 2 0.9 900 4 0.9 900 " ] ||
  fail "best.ckpt is $(cat "$run/best.ckpt")"
[ "$(tail -n +2 "$run/validation.csv" | cut -d, -f5 | tr '\n' ' ')" = "1 1 0 0 0 1 " ] ||
  fail "best column: $(cat "$run/validation.csv")"
[ "$("$ROOT/orchestration/validate_checkpoint.sh" --best "$run")" = "95% laps, 910.0" ] ||
  fail "--best says $("$ROOT/orchestration/validate_checkpoint.sh" --best "$run")"
# Nothing new to score: no row, no write.
XGDRL_BUILD_DIR="$OUT" "$ROOT/orchestration/validate_checkpoint.sh" "$run" 1 2000000 0 3
[ "$(wc -l < "$run/validation.csv")" = 7 ] || fail "a checkpoint was scored twice"
[ ! -e "$run/validation/candidate.ckpt" ] || fail "the candidate copy was left behind"
echo "check_validation_ensemble: ok"
