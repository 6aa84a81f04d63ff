#!/usr/bin/env bash
# orchestration/report/checkpoint_selection.py on a made-up validation.csv,
# with a stand-in xgdrl-eval that scores each checkpoint from a table: the
# best row, the best of the rows a 300 s cadence scores and the confirm
# rule's pick are three different checkpoints, each judged once on the
# judge seeds, and a cache of the scores makes a second pass score nothing;
# the best window of consecutive rows, its average and the top rows; the
# Q ensemble of the best rows as the preset ranks them;
# a missing checkpoint, an empty csv or one without the score
# columns is refused with exit status 2.
set -euo pipefail
ROOT="$1" OUT="$2"
rm -rf "$OUT" && mkdir -p "$OUT/run" "$OUT/kept" "$OUT/empty" "$OUT/old"
header="unix_time_s,learner_step,return_mean,lap_finish_rate,best"
{
  echo "$header"
  echo "1000,1,800,0.50,1"
  echo "1060,2,900,0.90,1"
  echo "1120,3,890,0.80,0"
  echo "1300,4,905,0.85,0"
  echo "1360,5,910,0.89,0"
  echo "1600,6,880,0.70,0"
  echo "1660,7,920,0.90,0"
} > "$OUT/run/validation.csv"
for step in 1 2 3 4 5 6 7; do touch "$OUT/kept/step-$step.ckpt"; done
# Confirmation (seeds from 2000100) lap rates by checkpoint; 0.6 on the
# judge's seeds (3000000). Pooled: step 2 0.833, step 4 0.883, step 5 0.930.
cat > "$OUT/eval" <<'STUB'
#!/usr/bin/env bash
while [ $# -gt 0 ]; do
  case "$1" in
    --checkpoint) ckpt="$2" ;; --out) out="$2" ;; --seed-base) base="$2" ;;
  esac; shift 2
done
name="$(basename "$ckpt")"
echo "$name $base" >> "$(dirname "$0")/calls"
case "$base:$name" in
  3000000:average-4-5.ckpt) laps=0.70 ;;
  3000000:*) laps=0.60 ;;
  2000100:step-1.ckpt) laps=0.50 ;; 2000100:step-2.ckpt) laps=0.80 ;;
  2000100:step-4.ckpt) laps=0.90 ;; 2000100:step-5.ckpt) laps=0.95 ;;
  *) echo "unexpected $base:$name" >&2; exit 1 ;;
esac
mkdir -p "$out"
echo "{\"lap_finish_rate\": $laps, \"return_mean\": 900}" > "$out/eval_summary.json"
STUB
chmod +x "$OUT/eval"
tool="$ROOT/orchestration/report/checkpoint_selection.py"
"$tool" --xgdrl-eval "$OUT/eval" "$OUT/run" "$OUT/kept"
csv="$OUT/run/selection.csv"
pick() { awk -F, -v r="$1" '$1 == r { print $2 }' "$csv"; }
# Step 7 ties step 2's laps with a higher mean.
[ "$(pick every)" = 7 ] || { echo "every picked $(pick every), not 7"; exit 1; }
[ "$(pick 'cadence 300s')" = 4 ] || { echo "cadence picked $(pick 'cadence 300s'), not 4"; exit 1; }
[ "$(pick confirm)" = 5 ] || { echo "confirm picked $(pick confirm), not 5"; exit 1; }
grep -q "^confirm,5,0.89,910.0,0.930,903.3,0.600,900.0," "$csv" ||
  { echo "step 5's pooled or judged score is wrong"; exit 1; }
[ "$(awk -F, '$1 == "confirmed" { printf "%s ", $2 }' "$csv")" = "1 2 4 5 " ] ||
  { echo "confirmed rows are not steps 1 2 4 5"; exit 1; }
[ "$(grep -c ' 3000000$' "$OUT/calls")" = 3 ] || { echo "picks not judged once each"; exit 1; }
# With --cache a second pass scores nothing again.
"$tool" --xgdrl-eval "$OUT/eval" --cache "$OUT/cache.json" "$OUT/run" "$OUT/kept" >/dev/null
calls="$(wc -l < "$OUT/calls")"
"$tool" --xgdrl-eval "$OUT/eval" --cache "$OUT/cache.json" "$OUT/run" "$OUT/kept" >/dev/null
[ "$(wc -l < "$OUT/calls")" = "$calls" ] || { echo "the cache was not used"; exit 1; }
[ "$(pick confirm)" = 5 ] || { echo "confirm picked $(pick confirm) from the cache"; exit 1; }
# --window 2: steps 4 and 5 have the best mean (0.87 laps); the window
# pick is step 5 and their average is judged at 0.70. --judge-top 2 judges
# steps 7 and 2 (0.90 on validation, 0.60 judged). A second pass does not
# average again.
cat > "$OUT/average" <<'STUB'
#!/usr/bin/env bash
[ "$1" = --out ] || exit 1
echo "$(basename "$3") $(basename "$4") $#" >> "$(dirname "$0")/average_calls"
touch "$2"
STUB
chmod +x "$OUT/average"
for pass in 1 2; do
  "$tool" --xgdrl-eval "$OUT/eval" --xgdrl-average "$OUT/average" --window 2 \
    --judge-top 2 "$OUT/run" "$OUT/kept" > "$OUT/window.txt"
done
[ "$(pick 'window 2')" = 5 ] || { echo "window picked $(pick 'window 2'), not 5"; exit 1; }
grep -q "^average 2,4-5,0.87,907.5,,,0.700,900.0,$OUT/run/selection/average-4-5.ckpt$" "$csv" ||
  { echo "the averaged window's row is wrong"; exit 1; }
[ "$(cat "$OUT/average_calls")" = "step-4.ckpt step-5.ckpt 4" ] ||
  { echo "averaged: $(cat "$OUT/average_calls")"; exit 1; }
[ "$(awk -F, '$1 == "top" { printf "%s ", $2 }' "$csv")" = "7 2 " ] ||
  { echo "the top rows are not steps 7 2"; exit 1; }
grep -q "validation above the judge by 0.300" "$OUT/window.txt" ||
  { echo "the optimism is not 0.300"; cat "$OUT/window.txt"; exit 1; }
# --ensemble 3 ranks rows as the preset does (pooled for confirmed rows):
# step 5 (0.930), step 7 (0.90, 920), step 4 (0.883), best first.
cat > "$OUT/ensemble" <<'STUB'
#!/usr/bin/env bash
[ "$1" = --out ] || exit 1
out="$2"; shift 2
echo "$@" | xargs -n1 basename | tr '\n' ' ' >> "$(dirname "$0")/ensemble_calls"
touch "$out"
STUB
chmod +x "$OUT/ensemble"
"$tool" --xgdrl-eval "$OUT/eval" --xgdrl-ensemble "$OUT/ensemble" --ensemble 3 \
  "$OUT/run" "$OUT/kept" > "$OUT/ensemble.txt"
grep -q "^ensemble 3,5+7+4,0.90,908.3,,,0.600,900.0,$OUT/run/selection/ensemble-5+7+4.ckpt$" "$csv" ||
  { echo "the ensemble's row is wrong"; grep ensemble "$csv"; exit 1; }
[ "$(cat "$OUT/ensemble_calls")" = "step-5.ckpt step-7.ckpt step-4.ckpt " ] ||
  { echo "ensembled: $(cat "$OUT/ensemble_calls")"; exit 1; }
for bad in 0 x; do
  rc=0
  "$tool" --xgdrl-eval "$OUT/eval" --ensemble "$bad" "$OUT/run" "$OUT/kept" >/dev/null 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { echo "--ensemble $bad gave exit $rc, not 2"; exit 1; }
done
rc=0
"$tool" --xgdrl-eval "$OUT/eval" --window 8 "$OUT/run" "$OUT/kept" >/dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "--window 8 of 7 rows gave exit $rc, not 2"; exit 1; }
echo "$header" > "$OUT/empty/validation.csv"
echo "unix_time_s,learner_step,return_mean" > "$OUT/old/validation.csv"
echo "1000,1,800" >> "$OUT/old/validation.csv"
rm "$OUT/kept/step-5.ckpt"
for bad in run empty old; do
  rc=0
  "$tool" --xgdrl-eval "$OUT/eval" "$OUT/$bad" "$OUT/kept" >/dev/null 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { echo "$bad gave exit $rc, not 2"; exit 1; }
done
echo "checkpoint selection ok"
