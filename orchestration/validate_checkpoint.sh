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
# in RUN_DIR/validation/top/ (top.csv: row,learner_step,
# score_lap_finish_rate,score_return_mean, best first, ties in the order
# scored; row N of validation.csv is top/row-N.ckpt), and best.ckpt is their
# Q ensemble (xgdrl-ensemble-checkpoints: the best one with the others'
# Q-networks; its policy acts on the mean of their Q-values), rewritten
# whenever the top changes.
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
[ $# -ge 3 ] && [ $# -le 5 ] || { sed -n '2,37p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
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
# update_top: the index validation/top/top.csv (row,learner_step,
# score_lap_finish_rate,score_return_mean; row: the candidate's row number
# in validation.csv, which names its copy top/row-N.ckpt) with the candidate
# inserted after every entry its score does not beat, cut to ENSEMBLE lines;
# a candidate scored exactly as an entry of its step (the same weights
# scored again) is not inserted. If that changes the index, best.ckpt is
# written first as the ensemble of the new index, best first, then the
# index, then the copies left out are removed. A run that validated
# without an ensemble so far starts its top with its best row and best.ckpt.
update_top() {
  local dir="$RUN_DIR/validation/top"
  local index="$dir/top.csv" row entries f keep
  row="$(wc -l < "$csv")"  # the header and the rows before this one
  mkdir -p "$dir"
  if [ ! -f "$index" ]; then
    local best_row
    # The best row as an index line (scored as best_of scores it).
    best_row="$(awk -F, 'NR > 1 && $5 == "1" {
      r = (NR - 1) "," $2 "," (NF >= 8 ? $8 "," $7 : $4 "," $3) } END { print r }' "$csv")"
    if [ -n "$best_row" ] && [ -f "$RUN_DIR/best.ckpt" ]; then
      { ln -f "$RUN_DIR/best.ckpt" "$dir/row-${best_row%%,*}.ckpt" 2>/dev/null ||
        cp -p "$RUN_DIR/best.ckpt" "$dir/row-${best_row%%,*}.ckpt"; }
      echo "$best_row" > "$index.tmp" && mv "$index.tmp" "$index"
    else
      : > "$index"
    fi
  fi
  entries="$(awk -F, -v r="$row" -v s="$step" -v l="$score_laps" -v m="$score_mean" -v k="$ENSEMBLE" '
    function beats(l1, m1, l2, m2) { return l1 > l2 || (l1 == l2 && m1 > m2) }
    $2 == s && $3 + 0 == l + 0 && $4 + 0 == m + 0 { done = 1 }
    { if (!done && beats(l, m, $3 + 0, $4 + 0)) { out[++n] = r "," s "," l "," m; done = 1 }
      out[++n] = $0 }
    END { if (!done) out[++n] = r "," s "," l "," m
          for (i = 1; i <= n && i <= k; ++i) print out[i] }' "$index")"
  [ "$entries" != "$(cat "$index")" ] || return 0
  if grep -q "^$row," <<< "$entries"; then
    { ln -f "$candidate" "$dir/row-$row.ckpt" 2>/dev/null ||
      cp -p "$candidate" "$dir/row-$row.ckpt"; }
  fi
  local paths=()
  while IFS=, read -r keep _; do paths+=("$dir/row-$keep.ckpt"); done <<< "$entries"
  if ! "$BIN/xgdrl-ensemble-checkpoints" --out "$RUN_DIR/best.ckpt" "${paths[@]}" > /dev/null; then
    grep -q "^$row," "$index" || rm -f "$dir/row-$row.ckpt"
    echo "validate_checkpoint.sh: xgdrl-ensemble-checkpoints failed" >&2
    exit 1
  fi
  echo "$entries" > "$index.tmp" && mv "$index.tmp" "$index"
  for f in "$dir"/row-*.ckpt; do
    keep="$(basename "$f" .ckpt)"
    grep -q "^${keep#row-}," "$index" || rm -f "$f"
  done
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
is_best=0
beats "$score_laps" "$score_mean" "$best" && is_best=1
scored="$candidate"  # the scored copy, by its mtime
if [ "$ENSEMBLE" -gt 1 ]; then
  update_top
elif [ "$is_best" = 1 ]; then
  mv "$candidate" "$RUN_DIR/best.ckpt"
  scored="$RUN_DIR/best.ckpt"
fi
echo "$(date +%s),$step,$mean,$laps,$is_best,$confirmed,$score_mean,$score_laps" >> "$csv"
# The supervisor validates the final checkpoint unless this one is it.
touch -r "$scored" "$stamp"
