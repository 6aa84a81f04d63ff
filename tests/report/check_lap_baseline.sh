#!/usr/bin/env bash
# orchestration/report/lap_baseline.py on synthetic pairs whose lap is
# decided by time left against lap left: the logistic baseline must score
# far below the base rate's Brier, and a file without lap_left is refused
# with exit status 2.
set -euo pipefail
ROOT="$1" OUT="$2"
rm -rf "$OUT" && mkdir -p "$OUT/fit" "$OUT/score" "$OUT/old"
/usr/bin/python3 - "$OUT" <<'PY'
import random, sys
out = sys.argv[1]
head = "episode,step,p_monte_carlo,p_success,tiles_left_behind,lap_left\n"
for name, seed in (("fit", 1), ("score", 2)):
    rng = random.Random(seed)
    with open(f"{out}/{name}/calibration_samples.csv", "w") as f:
        f.write(head)
        for i in range(600):
            step = rng.randrange(0, 250)
            lap = rng.random()
            finished = 1 - step * 4 / 1000 > 0.8 * lap + 0.1
            f.write(f"{i},{step},{int(finished)},0.5,0,{lap:.4f}\n")
with open(f"{out}/old/calibration_samples.csv", "w") as f:
    f.write("episode,step,p_monte_carlo,p_success\n0,20,1,0.5\n")
PY
table="$("$ROOT/orchestration/report/lap_baseline.py" "$OUT/fit" "$OUT/score")"
echo "$table"
base="$(echo "$table" | awk -F'|' '/base rate/ {print $3}')"
logistic="$(echo "$table" | awk -F'|' '/logistic/ {print $3}')"
awk -v b="$base" -v l="$logistic" 'BEGIN { exit !(l < b / 3) }' ||
  { echo "logistic Brier $logistic not well below the base rate's $base"; exit 1; }
rc=0
"$ROOT/orchestration/report/lap_baseline.py" "$OUT/old" "$OUT/score" 2>/dev/null || rc=$?
[ "$rc" -eq 2 ] || { echo "a file without lap_left gave exit $rc, not 2"; exit 1; }
echo "lap baseline ok"
