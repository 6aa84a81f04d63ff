#!/usr/bin/python3
"""Which checkpoint each selection rule would keep, from a run's validation.

Usage: checkpoint_selection.py [--xgdrl-eval PATH] [--cadence S]
           [--confirm-top K] [--confirm-episodes N] [--confirm-seed-base B]
           [--validation-episodes V] RUN_DIR KEPT_DIR

RUN_DIR/validation.csv has one row per scored checkpoint (its learner step,
mean return and lap-finish rate on the validation seeds) and KEPT_DIR holds
each one as step-N.ckpt (validate_checkpoint.sh with
XGDRL_VALIDATION_KEEP_DIR). Three rules, all on validation seeds only:
  every    the best row (most laps, then the higher mean): best.ckpt;
  cadence  the best of the rows a validation every S seconds would have
           scored (default 300: the first row at or after each multiple of
           S since the first row);
  confirm  the top K rows (default 5) scored again on N more validation
           seeds (default 200, from B, default 2000100: after the run's
           V, default 100), the best of the pooled scores.
Prints a markdown table (rule, step, laps and mean on the validation, the
confirmation's pooled laps and mean) and writes RUN_DIR/selection.csv; the
test evaluation of the picks is left to xgdrl-eval. Exit status 2 on bad
input.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile


def fail(message):
    print(f"checkpoint_selection.py: {message}", file=sys.stderr)
    sys.exit(2)


def rank(row):
    return (row["laps"], row["mean"])


def read_rows(path):
    try:
        with open(path, newline="") as f:
            rows = [{"time": int(r["unix_time_s"]), "step": int(r["learner_step"]),
                     "mean": float(r["return_mean"]),
                     "laps": float(r["lap_finish_rate"])}
                    for r in csv.DictReader(f)]
    except (OSError, KeyError, ValueError) as e:
        fail(f"{path}: {e}")
    if not rows:
        fail(f"{path}: no rows")
    return rows


def cadence_rows(rows, period):
    start, taken, due = rows[0]["time"], [], 0
    for row in rows:
        if row["time"] - start >= due:
            taken.append(row)
            due = (row["time"] - start) // period * period + period
    return taken


def score(xgdrl_eval, checkpoint, episodes, seed_base):
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([xgdrl_eval, "--checkpoint", checkpoint, "--episodes",
                        str(episodes), "--seed-base", str(seed_base),
                        "--workers", "2", "--out", out],
                       check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, "eval_summary.json")) as f:
            summary = json.load(f)
    return summary["lap_finish_rate"], summary["return_mean"]


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--xgdrl-eval",
                        default=os.path.join(root, "build/bin/xgdrl-eval"))
    parser.add_argument("--cadence", type=int, default=300)
    parser.add_argument("--confirm-top", type=int, default=5)
    parser.add_argument("--confirm-episodes", type=int, default=200)
    parser.add_argument("--confirm-seed-base", type=int, default=2000100)
    parser.add_argument("--validation-episodes", type=int, default=100)
    parser.add_argument("run_dir")
    parser.add_argument("kept_dir")
    args = parser.parse_args()
    if min(args.cadence, args.confirm_top, args.confirm_episodes,
           args.validation_episodes) <= 0:
        fail("--cadence, --confirm-top, --confirm-episodes and "
             "--validation-episodes must be > 0")
    rows = read_rows(os.path.join(args.run_dir, "validation.csv"))
    episodes = args.validation_episodes  # the rows' weight in the pooling
    for row in rows:
        row["path"] = os.path.join(args.kept_dir, f"step-{row['step']}.ckpt")
    picks = [("every", max(rows, key=rank), None),
             (f"cadence {args.cadence}s", max(cadence_rows(rows, args.cadence),
                                              key=rank), None)]
    top = sorted(rows, key=rank, reverse=True)[:args.confirm_top]
    pooled = []
    for row in top:
        if not os.path.exists(row["path"]):
            fail(f"{row['path']} is missing")
        laps, mean = score(args.xgdrl_eval, row["path"], args.confirm_episodes,
                           args.confirm_seed_base)
        n = episodes + args.confirm_episodes
        pooled.append((((row["laps"] * episodes + laps * args.confirm_episodes) / n,
                        (row["mean"] * episodes + mean * args.confirm_episodes) / n),
                       row))
    best_pooled = max(pooled, key=lambda p: p[0])
    picks.append((f"confirm top {args.confirm_top}", best_pooled[1],
                  best_pooled[0]))
    out_path = os.path.join(args.run_dir, "selection.csv")
    with open(out_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["rule", "learner_step", "validation_laps", "validation_mean",
                    "pooled_laps", "pooled_mean", "checkpoint"])
        print("| rule | step | validation laps | validation mean | "
              "pooled laps | pooled mean |\n|---|---|---|---|---|---|")
        for name, row, pool in picks:
            cells = [name, row["step"], f"{row['laps']:.2f}", f"{row['mean']:.1f}",
                     f"{pool[0]:.3f}" if pool else "", f"{pool[1]:.1f}" if pool else ""]
            print("| " + " | ".join(str(c) for c in cells) + " |")
            w.writerow(cells + [row["path"]])
        for pool, row in pooled:
            w.writerow(["confirmed", row["step"], f"{row['laps']:.2f}",
                        f"{row['mean']:.1f}", f"{pool[0]:.3f}", f"{pool[1]:.1f}",
                        row["path"]])
    print(f"(wrote {out_path})")


if __name__ == "__main__":
    main()
