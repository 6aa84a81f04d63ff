#!/usr/bin/python3
"""Which checkpoint each selection rule would keep, from a run's validation.

Usage: checkpoint_selection.py [--xgdrl-eval PATH] [--xgdrl-average PATH]
           [--xgdrl-ensemble PATH] [--cadence S] [--window K]
           [--ensemble K[,K...]] [--judge-top T]
           [--validation-episodes V] [--validation-seed-base A]
           [--confirm-episodes N] [--judge-episodes J] [--judge-seed-base B]
           [--workers W] [--cache FILE] RUN_DIR KEPT_DIR

RUN_DIR/validation.csv has one row per scored checkpoint, in time order (its
learner step, mean return and lap-finish rate on V validation seeds from A,
defaults 100 and 2000000), and KEPT_DIR holds each one as step-N.ckpt
(validate_checkpoint.sh with XGDRL_VALIDATION_KEEP_DIR). Three rules, all on
validation seeds:
  every    the best row (most laps, then the higher mean): best.ckpt of a
           run without validation.confirm_episodes;
  cadence  the best of the rows a validation every S seconds would have
           scored (default 300: the first row at or after each multiple of
           S since the first row; rows are timed when written, so a run
           that confirmed online has later times than it scored at);
  confirm  rows in time order; one that beats the best so far is scored
           again on N more validation seeds (default 200, from A + V)
           and its pooled score (V + N seeds) is what later rows must beat.
  window K  (with --window K) the best row of the K consecutive rows whose
           mean validation score (laps, then return) is highest: a pick
           that a single lucky validation cannot make;
  average K  the same K rows' online weights averaged
           (xgdrl-average-checkpoints; written once to
           RUN_DIR/selection/average-FIRST-LAST.ckpt).
  ensemble K  (with --ensemble K) the Q ensemble of the K best rows, each
           scored as the confirm rule scores it (pooled if it confirmed
           it): best.ckpt of validation.ensemble_size K with
           confirm_episodes N (xgdrl-ensemble-checkpoints, best first;
           written once to RUN_DIR/selection/ensemble-S1+S2+...ckpt; its
           validation score shown is the members' mean).
Each rule's pick is then judged on J seeds from B (default 200 from 3000000:
neither validation nor test seeds), so rules are compared without the test
tracks. --judge-top T also judges the T best rows by validation score, and
prints how far their validation lap rate lies above the judged one (the
selection's optimism). --cache keeps every score (checkpoint, episodes, seed base) in a
JSON file, so a second pass over a grown csv scores only the new rows.
Prints a markdown table and writes RUN_DIR/selection.csv (one row
per pick, then one per confirmed row, then one per top row). Exit status 2 on bad input.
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


def read_rows(path):
    try:
        with open(path, newline="") as f:
            rows = [{"time": int(r["unix_time_s"]), "step": int(r["learner_step"]),
                     "score": (float(r["lap_finish_rate"]), float(r["return_mean"]))}
                    for r in csv.DictReader(f)]
    except (OSError, KeyError, ValueError, TypeError) as e:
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


class Scorer:
    """xgdrl-eval on a checkpoint: (lap-finish rate, mean return)."""

    def __init__(self, xgdrl_eval, workers, cache_path):
        self.xgdrl_eval, self.workers = xgdrl_eval, workers
        self.cache_path, self.cache = cache_path, {}
        if cache_path and os.path.exists(cache_path):
            try:
                with open(cache_path) as f:
                    self.cache = json.load(f)
            except (OSError, ValueError) as e:
                fail(f"{cache_path}: {e}")

    def __call__(self, checkpoint, episodes, seed_base):
        key = f"{os.path.abspath(checkpoint)} {episodes} {seed_base}"
        if key not in self.cache:
            self.cache[key] = self.run(checkpoint, episodes, seed_base)
            if self.cache_path:
                with open(self.cache_path + ".tmp", "w") as f:
                    json.dump(self.cache, f, indent=1)
                os.replace(self.cache_path + ".tmp", self.cache_path)
        return tuple(self.cache[key])

    def run(self, checkpoint, episodes, seed_base):
        if not os.path.exists(checkpoint):
            fail(f"{checkpoint} is missing")
        with tempfile.TemporaryDirectory() as out:
            try:
                subprocess.run([self.xgdrl_eval, "--checkpoint", checkpoint,
                                "--episodes", str(episodes), "--seed-base",
                                str(seed_base), "--workers",
                                str(self.workers), "--out", out],
                               check=True, stdout=subprocess.DEVNULL)
                with open(os.path.join(out, "eval_summary.json")) as f:
                    summary = json.load(f)
                return summary["lap_finish_rate"], summary["return_mean"]
            except (OSError, subprocess.CalledProcessError, ValueError,
                    KeyError) as e:
                fail(f"scoring {checkpoint}: {e}")


def pooled(a, n, b, m):
    return tuple((x * n + y * m) / (n + m) for x, y in zip(a, b))


def confirm_rule(rows, score, args):
    """The confirm rule's pick and the rows it confirmed."""
    best, confirmed = None, []
    for row in rows:
        if best is not None and row["score"] <= best["pooled"]:
            continue
        again = score(row["path"], args.confirm_episodes,
                      args.validation_seed_base + args.validation_episodes)
        row = dict(row, pooled=pooled(row["score"], args.validation_episodes,
                                      again, args.confirm_episodes))
        confirmed.append(row)
        if best is None or row["pooled"] > best["pooled"]:
            best = row
    return best, confirmed


def mean_score(rows):
    return tuple(sum(r["score"][i] for r in rows) / len(rows) for i in range(2))


def best_window(rows, k):
    """The k consecutive rows with the highest mean score."""
    start = max(range(len(rows) - k + 1),
                key=lambda j: mean_score(rows[j:j + k]))
    return rows[start:start + k]


def average_row(window, tool, run_dir):
    """A row for the window's averaged weights (written once)."""
    first, last = window[0]["step"], window[-1]["step"]
    path = os.path.join(run_dir, "selection", f"average-{first}-{last}.ckpt")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        try:
            subprocess.run([tool, "--out", path] + [r["path"] for r in window],
                           check=True, stdout=subprocess.DEVNULL)
        except (OSError, subprocess.CalledProcessError) as e:
            fail(f"averaging steps {first}-{last}: {e}")
    return {"step": f"{first}-{last}", "score": mean_score(window),
            "path": path}


def ensemble_row(rows, confirmed, k, tool, run_dir):
    """A row for the Q ensemble of the k best rows (written once)."""
    pooled_by_step = {r["step"]: r["pooled"] for r in confirmed}
    key = lambda r: pooled_by_step.get(r["step"], r["score"])
    members = sorted(rows, key=key, reverse=True)[:k]  # stable: ties by time
    steps = "+".join(str(r["step"]) for r in members)
    # Named by every member: the name (and the score cache's key) changes
    # with the members.
    path = os.path.join(run_dir, "selection", f"ensemble-{steps}.ckpt")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        try:
            subprocess.run([tool, "--out", path] + [r["path"] for r in members],
                           check=True, stdout=subprocess.DEVNULL)
        except (OSError, subprocess.CalledProcessError) as e:
            fail(f"the ensemble of {k}: {e}")
    return {"step": steps,
            "score": mean_score([{"score": key(r)} for r in members]),
            "path": path}


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--xgdrl-eval",
                        default=os.path.join(root, "build/bin/xgdrl-eval"))
    parser.add_argument("--xgdrl-average", default=os.path.join(
        root, "build/bin/xgdrl-average-checkpoints"))
    parser.add_argument("--xgdrl-ensemble", default=os.path.join(
        root, "build/bin/xgdrl-ensemble-checkpoints"))
    parser.add_argument("--ensemble", default="")
    parser.add_argument("--cadence", type=int, default=300)
    parser.add_argument("--window", type=int, default=0)
    parser.add_argument("--judge-top", type=int, default=0)
    parser.add_argument("--validation-episodes", type=int, default=100)
    parser.add_argument("--validation-seed-base", type=int, default=2000000)
    parser.add_argument("--confirm-episodes", type=int, default=200)
    parser.add_argument("--judge-episodes", type=int, default=200)
    parser.add_argument("--judge-seed-base", type=int, default=3000000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cache", default="")
    parser.add_argument("run_dir")
    parser.add_argument("kept_dir")
    args = parser.parse_args()
    if min(args.cadence, args.validation_episodes, args.confirm_episodes,
           args.judge_episodes, args.workers) <= 0:
        fail("--cadence and the episode counts must be > 0")
    if args.window < 0 or args.judge_top < 0:
        fail("--window and --judge-top must be >= 0")
    try:
        ensembles = [int(k) for k in args.ensemble.split(",") if k]
    except ValueError:
        fail(f"--ensemble {args.ensemble}: not a list of sizes")
    if any(k < 1 for k in ensembles):
        fail("--ensemble sizes must be >= 1")
    rows = read_rows(os.path.join(args.run_dir, "validation.csv"))
    if args.window > len(rows):
        fail(f"--window {args.window} is longer than the {len(rows)} rows")
    for row in rows:
        row["path"] = os.path.join(args.kept_dir, f"step-{row['step']}.ckpt")
    score = Scorer(args.xgdrl_eval, args.workers, args.cache)
    best_key = lambda row: row["score"]
    confirmed_pick, confirmed = confirm_rule(rows, score, args)
    picks = [("every", max(rows, key=best_key)),
             (f"cadence {args.cadence}s",
              max(cadence_rows(rows, args.cadence), key=best_key)),
             ("confirm", confirmed_pick)]
    if args.window:
        window = best_window(rows, args.window)
        picks += [(f"window {args.window}", max(window, key=best_key)),
                  (f"average {args.window}",
                   average_row(window, args.xgdrl_average, args.run_dir))]
    for k in ensembles:
        picks.append((f"ensemble {k}", ensemble_row(
            rows, confirmed, k, args.xgdrl_ensemble, args.run_dir)))
    top = sorted(rows, key=best_key, reverse=True)[:args.judge_top]
    judged = {}
    for _, row in picks + [("top", r) for r in top]:
        if row["path"] not in judged:
            judged[row["path"]] = score(row["path"], args.judge_episodes,
                                        args.judge_seed_base)
    out_path = os.path.join(args.run_dir, "selection.csv")
    with open(out_path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["rule", "learner_step", "validation_laps",
                    "validation_mean", "pooled_laps", "pooled_mean",
                    "judge_laps", "judge_mean", "checkpoint"])
        print("| rule | step | validation laps, mean | pooled laps, mean | "
              f"judged on {args.judge_episodes} seeds from "
              f"{args.judge_seed_base}: laps, mean |\n|---|---|---|---|---|")
        for name, row in (picks + [("confirmed", r) for r in confirmed] +
                          [("top", r) for r in top]):
            pool = row.get("pooled")
            judge = judged.get(row["path"]) if name != "confirmed" else None
            cells = [name, row["step"], f"{row['score'][0]:.2f}",
                     f"{row['score'][1]:.1f}",
                     f"{pool[0]:.3f}" if pool else "",
                     f"{pool[1]:.1f}" if pool else "",
                     f"{judge[0]:.3f}" if judge else "",
                     f"{judge[1]:.1f}" if judge else ""]
            w.writerow(cells + [row["path"]])
            if name not in ("confirmed", "top"):
                pair = lambda a, b: f"{a}, {b}" if a else "-"
                print(f"| {name} | {row['step']} | {pair(cells[2], cells[3])} | "
                      f"{pair(cells[4], cells[5])} | {pair(cells[6], cells[7])} |")
    if top:
        gaps = [r["score"][0] - judged[r["path"]][0] for r in top]
        print(f"the {len(top)} best rows by validation: laps "
              f"{sum(r['score'][0] for r in top) / len(top):.3f} on validation, "
              f"{sum(judged[r['path']][0] for r in top) / len(top):.3f} judged "
              f"(validation above the judge by {sum(gaps) / len(gaps):.3f} "
              "on average)")
    print(f"({len(confirmed)} rows confirmed; wrote {out_path})")


if __name__ == "__main__":
    main()
