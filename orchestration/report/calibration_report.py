#!/usr/bin/python3
"""Reliability diagrams and a markdown table from an xgdrl-eval calibration.

Usage: calibration_report.py --out DIR SCORE_DIR

SCORE_DIR is an xgdrl-eval --out directory of a run with --calibration FILE
(calibration_scores.csv, reliability.csv; eval/eval_output.h). Writes:
  reliability_<method>.png   raw and calibrated reliability diagrams of each
                             method (10 equal bins, bin counts annotated, the
                             95% Wilson interval of each bin's frequency)
  calibration_table.md       per method, raw and calibrated: n, Brier, ECE
                             (10 bins), Spearman, next to the base-rate
                             predictor's Brier score
Only the "greedy" subset is drawn when the run scored greedy actions only.
Exit status 2 on bad input.
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

Z = 1.959963984540054


def die(msg):
    print("calibration_report.py: " + msg, file=sys.stderr)
    sys.exit(2)


def read(path):
    if not os.path.exists(path):
        die("missing " + path)
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def wilson(p, n):
    if n <= 0:
        return 0.0, 1.0
    denom = 1 + Z * Z / n
    center = (p + Z * Z / (2 * n)) / denom
    half = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / denom
    return max(0.0, center - half), min(1.0, center + half)


def fmt(v, digits=3):
    return "n/a" if v in ("", None) else f"{float(v):.{digits}f}"


def draw(method, subset, bins, out_dir):
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2), sharey=True)
    for ax, name in zip(axes, (method, method + "_calibrated")):
        rows = [b for b in bins if b["method"] == name and b["subset"] == subset]
        ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="perfect")
        xs, ys, lo, hi = [], [], [], []
        for b in rows:
            n = int(b["count"])
            if n == 0:
                continue
            x, y = float(b["mean_predicted"]), float(b["mean_observed"])
            low, high = wilson(y, n)
            xs.append(x)
            ys.append(y)
            lo.append(max(0.0, y - low))
            hi.append(max(0.0, high - y))
            ax.annotate(str(n), (x, y), textcoords="offset points",
                        xytext=(4, 4), fontsize=7)
        if xs:
            ax.errorbar(xs, ys, yerr=[lo, hi], fmt="o-", ms=4, capsize=2,
                        label="observed (95% Wilson)")
        ax.set_title(name if rows else name + " (no map)")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("predicted probability of finishing the lap")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Monte-Carlo lap-finish frequency")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, f"reliability_{method}.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("score_dir")
    args = ap.parse_args()
    scores = read(os.path.join(args.score_dir, "calibration_scores.csv"))
    bins = read(os.path.join(args.score_dir, "reliability.csv"))
    if not scores:
        die("no scores in " + args.score_dir)
    os.makedirs(args.out, exist_ok=True)
    subsets = {s["subset"] for s in scores}
    subset = "greedy" if "greedy" in subsets else "all"
    rows = [s for s in scores if s["subset"] == subset]
    by = {s["method"]: s for s in rows}
    base = by.get("base_rate")
    methods = [s["method"] for s in rows
               if s["method"] != "base_rate"
               and not s["method"].endswith("_calibrated")]
    lines = [f"Subset: {subset} actions. Base-rate predictor (a constant at "
             f"the observed frequency): Brier {fmt(base['brier'], 4) if base else 'n/a'}"
             f" over n = {base['n'] if base else 'n/a'} pairs.", "",
             "| method | n | Brier raw | Brier calibrated | ECE raw | "
             "ECE calibrated | Spearman raw | Spearman calibrated |",
             "|---|---|---|---|---|---|---|---|"]
    figures = []
    for m in methods:
        raw = by[m]
        cal = by.get(m + "_calibrated", {})
        lines.append(
            f"| {m} | {raw['n']} | {fmt(raw['brier'], 4)} | "
            f"{fmt(cal.get('brier'), 4)} | {fmt(raw['ece'], 4)} | "
            f"{fmt(cal.get('ece'), 4)} | {fmt(raw['spearman'])} | "
            f"{fmt(cal.get('spearman'))} |")
        figures.append(draw(m, subset, bins, args.out))
    lines += ["", "Reliability diagrams: " +
              ", ".join(f"[{f}]({f})" for f in figures)]
    with open(os.path.join(args.out, "calibration_table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
