#!/usr/bin/env bash
# orchestration/validate_checkpoint.sh with ENSEMBLE_SIZE 3, a stand-in
# xgdrl-eval (each checkpoint file says its step and score) and a stand-in
# xgdrl-ensemble-checkpoints (best.ckpt = its inputs concatenated): the
# three best scored copies stay in validation/top/ as row-N.ckpt, best
# first and ties in the order scored; best.ckpt is rewritten, best first,
# exactly when the top changes; the same weights scored again do not enter
# twice, but another checkpoint of a repeated step does; validation.csv's
# best column marks the new bests, as without an ensemble. A run that
# validated without an ensemble starts its top with its best.ckpt; a
# smaller ENSEMBLE_SIZE cuts the top; a failed ensemble write leaves the
# top, best.ckpt and validation.csv as they were.
set -euo pipefail
ROOT="$1" OUT="$2"
rm -rf "$OUT" && mkdir -p "$OUT/bin" "$OUT/run" "$OUT/switch"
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
[ ! -e "$(dirname "$0")/fail" ] || exit 1
out="$2"; shift 2
echo "$@" | xargs -n1 basename | tr '\n' ' ' >> "$(dirname "$0")/ensemble_calls"
echo >> "$(dirname "$0")/ensemble_calls"
cat "$@" > "$out.tmp" && mv "$out.tmp" "$out"
STUB
chmod +x "$OUT/bin/"*
fail() { echo "check_validation_ensemble: $*" >&2; exit 1; }
i=0
# validate RUN_DIR ENSEMBLE_SIZE: scores "step laps mean" lines from stdin.
validate() {
  local step laps mean
  while read -r step laps mean; do
    i=$((i + 1))
    echo "$step $laps $mean" > "$1/learner.ckpt"
    touch -d "@$((1000000 + i))" "$1/learner.ckpt"
    XGDRL_BUILD_DIR="$OUT" "$ROOT/orchestration/validate_checkpoint.sh" "$1" 1 2000000 0 "$2"
  done
}
run="$OUT/run"
validate "$run" 3 <<'STEPS'
1 0.5 800
2 0.9 900
3 0.8 950
4 0.9 900
5 0.7 990
6 0.95 910
6 0.95 910
6 0.4 700
STEPS
# Step 4 ties step 2 and goes after it; step 5 never enters, nor step 6's
# second scoring (row 7), nor its other checkpoint (row 8), so five writes.
expected="row-1.ckpt
row-2.ckpt row-1.ckpt
row-2.ckpt row-3.ckpt row-1.ckpt
row-2.ckpt row-4.ckpt row-3.ckpt
row-6.ckpt row-2.ckpt row-4.ckpt"
[ "$(sed 's/ $//' "$OUT/bin/ensemble_calls")" = "$expected" ] ||
  fail "ensembles written: $(cat "$OUT/bin/ensemble_calls")"
[ "$(cut -d, -f1,2 "$run/validation/top/top.csv" | tr '\n' ' ')" = "6,6 2,2 4,4 " ] ||
  fail "top.csv: $(cat "$run/validation/top/top.csv")"
[ "$(cd "$run/validation/top" && ls row-*.ckpt | tr '\n' ' ')" = "row-2.ckpt row-4.ckpt row-6.ckpt " ] ||
  fail "top/ holds $(ls "$run/validation/top")"
[ "$(tr '\n' ' ' < "$run/best.ckpt")" = "6 0.95 910 2 0.9 900 4 0.9 900 " ] ||
  fail "best.ckpt is $(cat "$run/best.ckpt")"
[ "$(tail -n +2 "$run/validation.csv" | cut -d, -f5 | tr '\n' ' ')" = "1 1 0 0 0 1 0 0 " ] ||
  fail "best column: $(cat "$run/validation.csv")"
[ "$("$ROOT/orchestration/validate_checkpoint.sh" --best "$run")" = "95% laps, 910.0" ] ||
  fail "--best says $("$ROOT/orchestration/validate_checkpoint.sh" --best "$run")"
# Nothing new to score: no row, no write.
XGDRL_BUILD_DIR="$OUT" "$ROOT/orchestration/validate_checkpoint.sh" "$run" 1 2000000 0 3
[ "$(wc -l < "$run/validation.csv")" = 9 ] || fail "a checkpoint was scored twice"
[ ! -e "$run/validation/candidate.ckpt" ] || fail "the candidate copy was left behind"
# A failed write: exit status 1, the top and best.ckpt as they were, no
# row, and the checkpoint is scored again next time.
touch "$OUT/bin/fail"
rc=0
validate "$run" 3 <<< "7 1.0 950" 2>/dev/null || rc=$?
[ "$rc" = 1 ] || fail "a failed ensemble write gave exit $rc"
[ "$(tr '\n' ' ' < "$run/best.ckpt")" = "6 0.95 910 2 0.9 900 4 0.9 900 " ] ||
  fail "a failed write changed best.ckpt"
[ "$(cut -d, -f1 "$run/validation/top/top.csv" | tr '\n' ' ')" = "6 2 4 " ] ||
  fail "a failed write changed top.csv"
[ ! -e "$run/validation/top/row-9.ckpt" ] || fail "a failed write left its copy"
[ "$(wc -l < "$run/validation.csv")" = 9 ] || fail "a failed write added a row"
rm "$OUT/bin/fail"
XGDRL_BUILD_DIR="$OUT" "$ROOT/orchestration/validate_checkpoint.sh" "$run" 1 2000000 0 3
[ "$(head -c 1 "$run/best.ckpt")" = 7 ] || fail "the checkpoint was not scored again"
# ENSEMBLE_SIZE 2 from now on: the top is cut to two.
validate "$run" 2 <<< "8 0.1 100"
[ "$(cut -d, -f1 "$run/validation/top/top.csv" | tr '\n' ' ')" = "9 6 " ] ||
  fail "the top was not cut to two: $(cat "$run/validation/top/top.csv")"
[ "$(tr '\n' ' ' < "$run/best.ckpt")" = "7 1.0 950 6 0.95 910 " ] ||
  fail "best.ckpt after the cut is $(cat "$run/best.ckpt")"
# Without an ensemble first, then with: the best so far starts the top.
validate "$OUT/switch" 0 <<< "1 0.5 800
2 0.9 900"
validate "$OUT/switch" 3 <<< "3 0.4 700"
[ "$(tr '\n' ' ' < "$OUT/switch/best.ckpt")" = "2 0.9 900 3 0.4 700 " ] ||
  fail "after the switch best.ckpt is $(cat "$OUT/switch/best.ckpt")"
[ "$(cat "$OUT/switch/validation/top/top.csv" | tr '\n' ' ')" = "2,2,0.9,900 3,3,0.4,700 " ] ||
  fail "after the switch top.csv is $(cat "$OUT/switch/validation/top/top.csv")"
echo "check_validation_ensemble: ok"
