#!/usr/bin/env bash
# check_report.sh ROOT OUT: runs ROOT/orchestration/report.sh on the
# recorded run dirs of tests/report/data into OUT and checks its outputs.
set -uo pipefail
ROOT="$1"
OUT="$2"
DATA="$ROOT/tests/report/data"
fail() { echo "FAIL: $*" >&2; exit 1; }

rm -rf "$OUT"
"$ROOT/orchestration/report.sh" --out "$OUT" "$DATA/run-a" "$DATA/run-b" ||
  fail "report.sh exited with $?"
for f in fig4_mean_q fig5_total_reward fig6_p_learning fig7_p_introspection \
         fig8_resources eval_returns reliability; do
  [ -s "$OUT/$f.png" ] || fail "missing $f.png"
  [ "$(head -c 8 "$OUT/$f.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
    fail "$f.png is not a PNG"
done
S="$OUT/summary.md"
[ -s "$S" ] || fail "missing summary.md"
for needle in "Runs (2)" "| episodes 1-10 |" "0.48" "0.62" "81.4" \
              "| 1-45 |" "51.66" "48.48" "VMS (virtual size) snapshots" \
              "| actor-0 |" "| replay-0 |" "| explainer-0 |" "peak RSS" \
              "## Evaluation (xgdrl-eval)" "### Calibration, run-a" \
              "| learning | all |" "| introspection_normalized | all |" \
              "min-max normalised over each run" "fig8_resources.png" \
              "reliability.png"; do
  grep -qF -- "$needle" "$S" || fail "summary.md lacks '$needle'"
done
# Our numbers are in the tables (no n/a where the data has values).
grep -E '^\| episodes 1-10 \| [0-9]' "$S" > /dev/null || fail "no P learning value"

# Bad input is refused with status 2 and no traceback.
mkdir -p "$OUT/empty"
"$ROOT/orchestration/report.sh" --out "$OUT/bad" "$OUT/empty" 2> "$OUT/err.txt"
[ $? -eq 2 ] || fail "an empty run dir was not refused with status 2"
grep -q "no episodes" "$OUT/err.txt" || fail "unclear error: $(cat "$OUT/err.txt")"
echo "report generation OK"
