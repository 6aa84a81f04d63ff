#!/usr/bin/env bash
# orchestration/report/missed_tiles.py on three real tracks: a lap that lost
# tiles 184-187 of seed 1000035 (a hairpin) ranks among the sharpest turns,
# one that lost 114-116 of seed 1000075 (a straight) does not, a finished
# lap is not listed; a csv without missed_tiles, or whose tile count is not
# the track's, is refused with exit status 2.
set -euo pipefail
ROOT="$1" ENV_BIN="$2" OUT="$3"
rm -rf "$OUT" && mkdir -p "$OUT/ok" "$OUT/old" "$OUT/wrong"
head="episode,seed,return,length,env_frames,lap_finished,off_playfield,tiles_visited,tiles_total,tile_fraction,missed_tiles,action_counts"
{
  echo "$head"
  echo "0,1000000,924,190,760,1,0,301,301,1,,"
  echo "1,1000035,880,250,1000,0,0,293,297,0.98,184 185 186 187,"
  echo "2,1000075,890,250,1000,0,0,292,295,0.99,114 115 116,"
} > "$OUT/ok/eval_episodes.csv"
echo "episode,seed,lap_finished,tiles_total" > "$OUT/old/eval_episodes.csv"
{
  echo "$head"
  echo "0,1000035,880,250,1000,0,0,293,300,0.98,184 185,"
} > "$OUT/wrong/eval_episodes.csv"
tool="$ROOT/orchestration/report/missed_tiles.py"
table="$("$tool" --xgdrl-env "$ENV_BIN" "$OUT/ok")"
echo "$table"
pct() { echo "$table" | awk -F'|' -v s="$1" '$2 ~ s {gsub(/ /, "", $7); print $7}'; }
hairpin="$(pct 1000035)" straight="$(pct 1000075)"
[ -n "$hairpin" ] && [ -n "$straight" ] || { echo "rows missing"; exit 1; }
awk -v h="$hairpin" -v s="$straight" 'BEGIN { exit !(h >= 90 && s < 50) }' ||
  { echo "hairpin at $hairpin, straight at $straight percentile"; exit 1; }
if echo "$table" | grep -q "| 1000000 |"; then
  echo "a finished lap was listed"; exit 1
fi
echo "$table" | grep -q "^2 unfinished laps missed 1-12 tiles" ||
  { echo "no summary line"; exit 1; }
for bad in old wrong; do
  rc=0
  "$tool" --xgdrl-env "$ENV_BIN" "$OUT/$bad" 2>/dev/null >/dev/null || rc=$?
  [ "$rc" -eq 2 ] || { echo "$bad input gave exit $rc, not 2"; exit 1; }
done
echo "missed tiles ok"
