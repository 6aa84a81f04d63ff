#!/usr/bin/env bash
# Scores a copy of RUN_DIR/learner.ckpt with xgdrl-eval (greedy, unshaped
# reward, 1000 frames) on EPISODES seeds from SEED_BASE, appends a row to
# RUN_DIR/validation.csv (unix_time_s,learner_step,return_mean,
# lap_finish_rate,best) and makes the copy RUN_DIR/best.ckpt when it beats
# every earlier row: a higher lap-finish rate, or the same rate and a higher
# mean return (laps first: the solve bar is laps on 90% of tracks, and a
# lap missed by a few tiles costs the return little). Nothing is written unless the evaluation
# finished, so a SIGTERM (run_local_cluster.sh sends one to the whole
# process group on Ctrl-C) leaves the run as it was.
#
# Usage: orchestration/validate_checkpoint.sh RUN_DIR EPISODES SEED_BASE
#        orchestration/validate_checkpoint.sh --best RUN_DIR
#          prints the best row's lap-finish rate and mean return of
#          RUN_DIR/validation.csv ("95% laps, 921.4"; nothing when there is
#          no row yet)
# Environment: XGDRL_BUILD_DIR (default build/); XGDRL_VALIDATION_KEEP_DIR,
#   when set, keeps every scored copy there as step-N.ckpt (a hard link:
#   for choosing among a run's checkpoints afterwards).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
# The best row so far as "lap_finish_rate return_mean" (the one reading of
# validation.csv's scores), at full precision: awk's default %.6g once made
# a better score look worse.
best_of() {
  awk -F, 'NR > 1 && (!n || $4 + 0 > l || ($4 + 0 == l && $3 + 0 > m)) {
             l = $4 + 0; m = $3 + 0; n = 1 }
           END { if (n) printf "%.17g %.17g\n", l, m }' "$1" 2>/dev/null || true
}
# Whether (laps, mean) beats the best row "L M" (or there is none).
beats() {
  [ -z "$3" ] || awk -v l="$1" -v m="$2" -v best="$3" 'BEGIN {
    split(best, b, " "); exit !(l > b[1] || (l == b[1] && m > b[2])) }'
}
if [ "${1:-}" = --best ] && [ $# -eq 2 ]; then
  best="$(best_of "$2/validation.csv")"
  [ -z "$best" ] || echo "$best" | awk '{ printf "%.0f%% laps, %.1f\n", 100 * $1, $2 }'
  exit 0
fi
[ $# -eq 3 ] || { sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
RUN_DIR="$1" EPISODES="$2" SEED_BASE="$3"
[ -f "$RUN_DIR/learner.ckpt" ] || exit 0
# Nothing new since the last score (the stamp has that checkpoint's mtime).
stamp="$RUN_DIR/validation/validated.stamp"
[ ! -f "$stamp" ] || [ "$RUN_DIR/learner.ckpt" -nt "$stamp" ] || exit 0
mkdir -p "$RUN_DIR/validation"
candidate="$RUN_DIR/validation/candidate.ckpt"
out="$RUN_DIR/validation/latest"
cp -p "$RUN_DIR/learner.ckpt" "$candidate"  # -p: its mtime says which one
"$BIN/xgdrl-eval" --checkpoint "$candidate" --episodes "$EPISODES" \
  --seed-base "$SEED_BASE" --workers 1 --out "$out" > "$RUN_DIR/validation/eval.log" 2>&1
field() { grep -oE "\"$1\": [-0-9.e+]+" "$out/eval_summary.json" | awk '{print $2}'; }
mean="$(field return_mean)" laps="$(field lap_finish_rate)" step="$(field learner_step)"
[ -n "$mean" ] || { echo "validate_checkpoint.sh: no return_mean in $out" >&2; exit 1; }
csv="$RUN_DIR/validation.csv"
best="$(best_of "$csv")"
[ -f "$csv" ] || echo "unix_time_s,learner_step,return_mean,lap_finish_rate,best" > "$csv"
if [ -n "${XGDRL_VALIDATION_KEEP_DIR:-}" ]; then
  mkdir -p "$XGDRL_VALIDATION_KEEP_DIR"
  ln -f "$candidate" "$XGDRL_VALIDATION_KEEP_DIR/step-$step.ckpt"
fi
is_best=0
if beats "$laps" "$mean" "$best"; then
  mv "$candidate" "$RUN_DIR/best.ckpt"
  is_best=1
fi
echo "$(date +%s),$step,$mean,$laps,$is_best" >> "$csv"
# The supervisor validates the final checkpoint unless this one is it.
touch -r "$([ "$is_best" = 1 ] && echo "$RUN_DIR/best.ckpt" || echo "$candidate")" "$stamp"
rm -f "$candidate"
