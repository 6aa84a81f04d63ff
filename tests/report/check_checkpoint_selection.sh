#!/usr/bin/env bash
# orchestration/report/checkpoint_selection.py on a made-up validation.csv,
# with a stand-in xgdrl-eval that scores each checkpoint from a table: the
# best row, the best of the rows a 300 s cadence scores, and the best of the
# top 3 after their confirmation are three different checkpoints; a missing
# checkpoint or an empty csv is refused with exit status 2.
set -euo pipefail
ROOT="$1" OUT="$2"
rm -rf "$OUT" && mkdir -p "$OUT/run" "$OUT/kept" "$OUT/empty"
{
  echo "unix_time_s,learner_step,return_mean,lap_finish_rate,best"
  echo "1000,1,800,0.50,1"
  echo "1060,2,900,0.90,1"
  echo "1120,3,890,0.80,0"
  echo "1300,4,905,0.85,0"
  echo "1360,5,910,0.88,0"
  echo "1600,6,880,0.70,0"
} > "$OUT/run/validation.csv"
for step in 1 2 3 4 5 6; do touch "$OUT/kept/step-$step.ckpt"; done
# The confirmation's lap rates: step 5 confirms best once pooled.
cat > "$OUT/eval" <<'STUB'
#!/usr/bin/env bash
while [ $# -gt 0 ]; do
  case "$1" in --checkpoint) ckpt="$2" ;; --out) out="$2" ;; esac; shift 2
done
case "$(basename "$ckpt")" in
  step-2.ckpt) laps=0.80 ;; step-4.ckpt) laps=0.90 ;; step-5.ckpt) laps=0.95 ;;
  *) laps=0 ;;
esac
mkdir -p "$out"
echo "{\"lap_finish_rate\": $laps, \"return_mean\": 900}" > "$out/eval_summary.json"
STUB
chmod +x "$OUT/eval"
tool="$ROOT/orchestration/report/checkpoint_selection.py"
table="$("$tool" --xgdrl-eval "$OUT/eval" --confirm-top 3 "$OUT/run" "$OUT/kept")"
echo "$table"
pick() { awk -F, -v r="$1" '$1 == r { print $2 }' "$OUT/run/selection.csv"; }
[ "$(pick every)" = 2 ] || { echo "every picked $(pick every), not 2"; exit 1; }
[ "$(pick 'cadence 300s')" = 4 ] || { echo "cadence picked $(pick 'cadence 300s'), not 4"; exit 1; }
[ "$(pick 'confirm top 3')" = 5 ] || { echo "confirm picked $(pick 'confirm top 3'), not 5"; exit 1; }
grep -q "^confirm top 3,5,0.88,910.0,0.927,903.3," "$OUT/run/selection.csv" ||
  { echo "pooled score of step 5 wrong"; exit 1; }
[ "$(grep -c '^confirmed,' "$OUT/run/selection.csv")" = 3 ] || { echo "not 3 confirmed rows"; exit 1; }
echo "unix_time_s,learner_step,return_mean,lap_finish_rate,best" > "$OUT/empty/validation.csv"
rm "$OUT/kept/step-5.ckpt"
for bad in "$OUT/run" "$OUT/empty"; do
  rc=0
  "$tool" --xgdrl-eval "$OUT/eval" --confirm-top 3 "$bad" "$OUT/kept" >/dev/null 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { echo "$bad gave exit $rc, not 2"; exit 1; }
done
echo "checkpoint selection ok"
