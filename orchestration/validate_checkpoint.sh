#!/usr/bin/env bash
# Scores a copy of RUN_DIR/learner.ckpt with xgdrl-eval (greedy, unshaped
# reward, 1000 frames) on EPISODES seeds from SEED_BASE, appends a row to
# RUN_DIR/validation.csv and makes the copy RUN_DIR/best.ckpt when its score
# beats the best row's: a higher lap-finish rate, or the same rate and a
# higher mean return (laps first: the solve bar is laps on 90% of tracks,
# and a lap missed by a few tiles costs the return little). With
# CONFIRM_EPISODES > 0 a copy that beats the best on the EPISODES seeds is
# scored again on CONFIRM_EPISODES more (from SEED_BASE + EPISODES), and its
# score is the pooled one: of many checkpoints, the one with the highest
# score on 100 seeds is likely the luckiest as well as good. Nothing is
# written unless the evaluations finished, so a SIGTERM (run_local_cluster.sh
# sends one to the whole process group on Ctrl-C) leaves the run as it was.
# A checkpoint no newer than the last one scored is not scored again.
#
# With ENSEMBLE_SIZE > 1 the copies with the ENSEMBLE_SIZE best scores stay
# in RUN_DIR/validation/top/ (top.csv: step,score_lap_finish_rate,
# score_return_mean, best first, ties in the order scored), and best.ckpt is
# their Q ensemble (xgdrl-ensemble-checkpoints: the best one with the
# others' Q-networks; its policy acts on the mean of their Q-values),
# rewritten whenever a copy enters the top.
#
# validation.csv: unix_time_s,learner_step,return_mean,lap_finish_rate (on
# the EPISODES seeds),best (1: became best.ckpt, or with an ensemble its
# first network),confirm_episodes (0: not
# confirmed),score_return_mean,score_lap_finish_rate (the score compared).
#
# Usage: orchestration/validate_checkpoint.sh RUN_DIR EPISODES SEED_BASE
#            [CONFIRM_EPISODES [ENSEMBLE_SIZE]]
#        orchestration/validate_checkpoint.sh --best RUN_DIR
#          prints the best row's score ("95% laps, 921.4"; nothing when
#          there is no row yet)
# Environment: XGDRL_BUILD_DIR (default build/); XGDRL_VALIDATION_KEEP_DIR,
#   when set, keeps every scored copy there as step-N.ckpt (a hard link
#   where it can be; one directory per run: for choosing among a run's
#   checkpoints afterwards).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${XGDRL_BUILD_DIR:-$ROOT/build}/bin"
HEADER="unix_time_s,learner_step,return_mean,lap_finish_rate,best,confirm_episodes,score_return_mean,score_lap_finish_rate"
# The best row's score as "lap_finish_rate return_mean" (the one reading of
# validation.csv's scores), at full precision: awk's default %.6g once made
# a better score look worse. The best row is the last one marked best; a
# file from before the score columns is scored by its validation columns.
best_of() {
  awk -F, 'NR > 1 && $5 == "1" { l = (NF >= 8 ? $8 : $4) + 0
                                 m = (NF >= 8 ? $7 : $3) + 0; n = 1 }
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
[ $# -ge 3 ] && [ $# -le 5 ] || { sed -n '2,36p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
RUN_DIR="$1" EPISODES="$2" SEED_BASE="$3" CONFIRM="${4:-0}" ENSEMBLE="${5:-0}"
[ -f "$RUN_DIR/learner.ckpt" ] || exit 0
stamp="$RUN_DIR/validation/validated.stamp"  # the last scored one's mtime
[ ! -f "$stamp" ] || [ "$RUN_DIR/learner.ckpt" -nt "$stamp" ] || exit 0
mkdir -p "$RUN_DIR/validation"
candidate="$RUN_DIR/validation/candidate.ckpt"
trap 'rm -f "$candidate"' EXIT
cp -p "$RUN_DIR/learner.ckpt" "$candidate"  # -p: its mtime says which one
# score OUT EPISODES SEED_BASE: xgdrl-eval into RUN_DIR/validation/OUT;
# sets mean, laps and step.
score() {
  local out="$RUN_DIR/validation/$1"
  "$BIN/xgdrl-eval" --checkpoint "$candidate" --episodes "$2" \
    --seed-base "$3" --workers 1 --out "$out" > "$out.log" 2>&1 ||
    { echo "validate_checkpoint.sh: xgdrl-eval failed, see $out.log" >&2; exit 1; }
  field() { grep -oE "\"$1\": [-0-9.e+]+" "$out/eval_summary.json" | awk '{print $2}'; }
  mean="$(field return_mean)" laps="$(field lap_finish_rate)" step="$(field learner_step)"
  [ -n "$mean" ] || { echo "validate_checkpoint.sh: no return_mean in $out" >&2; exit 1; }
}
score latest "$EPISODES" "$SEED_BASE"
csv="$RUN_DIR/validation.csv"
best="$(best_of "$csv")"
score_mean="$mean" score_laps="$laps" confirmed=0
if [ "$CONFIRM" -gt 0 ] && beats "$laps" "$mean" "$best"; then
  first_mean="$mean" first_laps="$laps"
  score confirm "$CONFIRM" "$((SEED_BASE + EPISODES))"
  read -r score_mean score_laps < <(awk -v n="$EPISODES" -v k="$CONFIRM" \
    -v m1="$first_mean" -v l1="$first_laps" -v m2="$mean" -v l2="$laps" 'BEGIN {
      printf "%.17g %.12g\n", (m1 * n + m2 * k) / (n + k), (l1 * n + l2 * k) / (n + k) }')
  mean="$first_mean" laps="$first_laps" confirmed="$CONFIRM"
fi
# update_top: puts the candidate into validation/top/ if its score is among
# the ENSEMBLE best there (dropping the worst beyond ENSEMBLE) and, if it
# entered, rewrites best.ckpt as the ensemble of top/, best first.
update_top() {
  local dir="$RUN_DIR/validation/top" index entries
  index="$dir/top.csv"
  mkdir -p "$dir"
  [ -f "$index" ] || : > "$index"
  # The index with the candidate inserted after every entry its score does
  # not beat (so ties keep the order scored), cut to ENSEMBLE lines.
  entries="$(awk -F, -v s="$step" -v l="$score_laps" -v m="$score_mean" -v k="$ENSEMBLE" '
    function beats(l1, m1, l2, m2) { return l1 > l2 || (l1 == l2 && m1 > m2) }
    { if (!done && beats(l, m, $2 + 0, $3 + 0)) { out[++n] = s "," l "," m; done = 1 }
      out[++n] = $0 }
    END { if (!done) out[++n] = s "," l "," m
          for (i = 1; i <= n && i <= k; ++i) print out[i] }' "$index")"
  grep -q "^$step," <<< "$entries" || return 0  # not among the best
  { ln -f "$candidate" "$dir/step-$step.ckpt" 2>/dev/null ||
    cp -p "$candidate" "$dir/step-$step.ckpt"; }
  echo "$entries" > "$index.tmp" && mv "$index.tmp" "$index"
  local f keep
  for f in "$dir"/step-*.ckpt; do  # the one pushed out of the top
    keep="$(basename "$f" .ckpt)"; keep="${keep#step-}"
    grep -q "^$keep," "$index" || rm -f "$f"
  done
  local paths=()
  while IFS=, read -r keep _; do paths+=("$dir/step-$keep.ckpt"); done < "$index"
  "$BIN/xgdrl-ensemble-checkpoints" --out "$RUN_DIR/best.ckpt" "${paths[@]}" > /dev/null ||
    { echo "validate_checkpoint.sh: xgdrl-ensemble-checkpoints failed" >&2; exit 1; }
}
# The writes take at most a second; a signal now would leave best.ckpt without
# the row that names it, so they are not interrupted.
trap '' INT TERM
if [ ! -s "$csv" ]; then
  echo "$HEADER" > "$csv"
elif [ "$(head -1 "$csv")" != "$HEADER" ]; then  # a file from before the score columns
  awk -F, -v h="$HEADER" 'NR == 1 { print h; next } NF == 0 { next }
                          { print $0 ",0," $3 "," $4 }' "$csv" > "$csv.tmp" &&
    mv "$csv.tmp" "$csv"
fi
if [ -n "${XGDRL_VALIDATION_KEEP_DIR:-}" ]; then  # best effort: never blocks scoring
  kept="$XGDRL_VALIDATION_KEEP_DIR/step-$step.ckpt"
  { mkdir -p "$XGDRL_VALIDATION_KEEP_DIR" &&
    { ln -f "$candidate" "$kept" 2>/dev/null || cp -p "$candidate" "$kept"; }; } ||
    echo "validate_checkpoint.sh: could not keep $kept" >&2
fi
# The supervisor validates the final checkpoint unless this one is it.
touch -r "$candidate" "$stamp"
is_best=0
beats "$score_laps" "$score_mean" "$best" && is_best=1
if [ "$ENSEMBLE" -gt 1 ]; then
  update_top
elif [ "$is_best" = 1 ]; then
  mv "$candidate" "$RUN_DIR/best.ckpt"
fi
echo "$(date +%s),$step,$mean,$laps,$is_best,$confirmed,$score_mean,$score_laps" >> "$csv"
