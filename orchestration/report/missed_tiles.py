#!/usr/bin/python3
"""Where unfinished laps lost their tiles: on the turns, or anywhere?

Usage: missed_tiles.py [--xgdrl-env PATH] [--max-gap N] EVAL_DIR

EVAL_DIR is an xgdrl-eval --out directory whose eval_episodes.csv has the
missed_tiles column. Each episode's track is regenerated from its seed
(xgdrl-env rollout --save-track) and every tile gets a turn: the absolute
heading change over the 8 tiles before it and the 2 after (radians). For
each unfinished lap that missed at most N tiles (default 12: one cut or
slide, not a car that lost the track), the turn at the first tile of its
longest run of missed tiles is ranked among the turns of every tile of the evaluated tracks. A markdown
table and a summary line go to stdout: if the misses were anywhere, their
percentiles would spread evenly over 0-100.
Exit status 2 on bad input.
"""
import argparse
import bisect
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

BACK, AHEAD = 8, 2  # tiles of the turn before and after a tile


def fail(message):
    print(f"missed_tiles.py: {message}", file=sys.stderr)
    sys.exit(2)


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def turns(betas):
    n = len(betas)
    step = [wrap(betas[(i + 1) % n] - betas[i]) for i in range(n)]
    return [abs(sum(step[(k % n)] for k in range(i - BACK, i + AHEAD)))
            for i in range(n)]


def longest_run_start(missed):
    """The first tile of the longest run of consecutive missed tiles."""
    best, best_len, start = missed[0], 0, 0
    for i in range(1, len(missed) + 1):
        if i == len(missed) or missed[i] != missed[i - 1] + 1:
            if i - start > best_len:
                best, best_len = missed[start], i - start
            start = i
    return best


def track_betas(xgdrl_env, seed, workdir):
    path = os.path.join(workdir, f"{seed}.json")
    cmd = [xgdrl_env, "rollout", "--seed", str(seed), "--max-steps", "1",
           "--no-render", "--action", "0,0,0", "--save-track", path]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        fail(f"{' '.join(cmd)}: {done.stderr.strip()}")
    with open(path) as f:
        return [p[1] for p in json.load(f)["track"]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--xgdrl-env", default=os.path.join(
        os.environ.get("XGDRL_BUILD_DIR", "build"), "bin", "xgdrl-env"))
    ap.add_argument("--max-gap", type=int, default=12)
    ap.add_argument("eval_dir")
    a = ap.parse_args()
    path = os.path.join(a.eval_dir, "eval_episodes.csv")
    try:
        rows = list(csv.DictReader(open(path)))
    except OSError as e:
        fail(f"{path}: {e}")
    if not rows or "missed_tiles" not in rows[0]:
        fail(f"{path}: no missed_tiles column (an xgdrl-eval before it?)")
    all_turns, misses = [], []
    with tempfile.TemporaryDirectory() as workdir:
        for r in rows:
            try:
                seed = int(r["seed"])
                missed = [int(t) for t in r["missed_tiles"].split()]
                finished = r["lap_finished"] == "1"
            except ValueError as e:
                fail(f"{path}: episode {r.get('episode')}: {e}")
            t = turns(track_betas(a.xgdrl_env, seed, workdir))
            if len(t) != int(r["tiles_total"]):
                fail(f"seed {seed}: {len(t)} tiles, the csv says "
                     f"{r['tiles_total']}")
            all_turns += t
            if not finished and 0 < len(missed) <= a.max_gap:
                start = longest_run_start(missed)
                misses.append((seed, len(t), missed, start, t[start]))
    all_turns.sort()
    print("| seed | tiles | missed | longest run from | turn (rad) | "
          "percentile |")
    print("|---|---|---|---|---|---|")
    percentiles = []
    for seed, n, missed, start, turn in misses:
        p = 100.0 * bisect.bisect_left(all_turns, turn) / len(all_turns)
        percentiles.append(p)
        print(f"| {seed} | {n} | {' '.join(map(str, missed))} | {start} "
              f"| {turn:.2f} | {p:.1f} |")
    if percentiles:
        s = sorted(percentiles)
        median = s[len(s) // 2] if len(s) % 2 else (s[len(s) // 2 - 1] +
                                                   s[len(s) // 2]) / 2
        top = sum(1 for p in s if p >= 80)
        print(f"\n{len(s)} unfinished laps missed 1-{a.max_gap} tiles; "
              f"turn percentile median {median:.1f}; {top} of {len(s)} at "
              f"the sharpest 20% of {len(all_turns)} tiles")
    else:
        print(f"\nno unfinished lap missed 1-{a.max_gap} tiles")


if __name__ == "__main__":
    main()
