#!/usr/bin/python3
"""What the time left and the lap left alone say about finishing the lap.

Usage: lap_baseline.py [--frame-skip K] [--max-frames N] FIT_DIR SCORE_DIR

FIT_DIR and SCORE_DIR are xgdrl-eval --out directories of a calibration run
(orchestration/calibrate.sh writes OUT/fit and OUT/score), whose
calibration_samples.csv has the lap_left column. A logistic regression on
(time left, lap left) is fitted on FIT_DIR's pairs against the Monte-Carlo
lap frequency and scored on SCORE_DIR's, beside the base rate and the
success network's raw values: Brier, ECE (10 equal bins) and Spearman, as a
markdown table on stdout. It is the evidence for the success network's
second side input (learner.success_p.lap_input): two numbers the frames do
not show, and how much of the outcome they decide.
Exit status 2 on bad input.
"""
import argparse
import csv
import sys

import numpy as np


def load(path, frame_skip, max_frames):
    try:
        rows = list(csv.DictReader(open(path)))
        if not rows or "lap_left" not in rows[0]:
            raise ValueError("no lap_left column (an xgdrl-eval before it?)")
        step = np.array([int(r["step"]) for r in rows], dtype=float)
        time_left = np.clip(1 - step * frame_skip / max_frames, 0, 1)
        lap_left = np.array([float(r["lap_left"]) for r in rows])
        freq = np.array([float(r["p_monte_carlo"]) for r in rows])
        s = np.array([float(r["p_success"]) if r["p_success"] else np.nan
                      for r in rows])
    except (OSError, ValueError, KeyError) as e:
        print(f"lap_baseline.py: {path}: {e}", file=sys.stderr)
        sys.exit(2)
    return time_left, lap_left, freq, s


def features(time_left, lap_left):
    return np.stack([np.ones_like(time_left), time_left, lap_left], 1)


def fit_logistic(x, y, iterations=100, ridge=1e-3):
    """Newton's method on the (fractional-target) log loss."""
    w = np.zeros(x.shape[1])
    for _ in range(iterations):
        p = 1 / (1 + np.exp(-x @ w))
        grad = x.T @ (p - y) + ridge * w
        hess = (x * (p * (1 - p))[:, None]).T @ x + ridge * np.eye(len(w))
        w -= np.linalg.solve(hess, grad)
    return w


def ece(p, y, bins=10):
    idx = np.minimum((p * bins).astype(int), bins - 1)
    return sum(abs(p[idx == k].mean() - y[idx == k].mean()) * (idx == k).mean()
               for k in range(bins) if (idx == k).any())


def ranks(a):
    _, inverse, counts = np.unique(a, return_inverse=True, return_counts=True)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return (first + (counts - 1) / 2)[inverse]  # ties share their mean rank


def spearman(p, y):
    rp, ry = ranks(p), ranks(y)
    if rp.std() == 0 or ry.std() == 0:
        return float("nan")
    return float(np.corrcoef(rp, ry)[0, 1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frame-skip", type=int, default=4)
    ap.add_argument("--max-frames", type=int, default=1000)
    ap.add_argument("fit_dir")
    ap.add_argument("score_dir")
    a = ap.parse_args()
    t_fit, l_fit, y_fit, _ = load(f"{a.fit_dir}/calibration_samples.csv",
                                  a.frame_skip, a.max_frames)
    t, l, y, s = load(f"{a.score_dir}/calibration_samples.csv", a.frame_skip,
                      a.max_frames)
    w = fit_logistic(features(t_fit, l_fit), y_fit)
    p = 1 / (1 + np.exp(-features(t, l) @ w))
    base = y_fit.mean()
    print(f"fitted on {len(y_fit)} pairs (frequency {y_fit.mean():.3f}), "
          f"scored on {len(y)} (frequency {y.mean():.3f}); "
          f"logit = {w[0]:.2f} + {w[1]:.2f} time_left + {w[2]:.2f} lap_left\n")
    print("| predictor | Brier | ECE | Spearman |")
    print("|---|---|---|---|")
    print(f"| base rate of the fitting pairs ({base:.3f}) | "
          f"{np.mean((base - y) ** 2):.4f} | {abs(base - y.mean()):.4f} | n/a |")
    if not np.isnan(s).any():
        print(f"| success network, raw | {np.mean((s - y) ** 2):.4f} | "
              f"{ece(s, y):.4f} | {spearman(s, y):.3f} |")
    print(f"| logistic on time left and lap left | {np.mean((p - y) ** 2):.4f} "
          f"| {ece(p, y):.4f} | {spearman(p, y):.3f} |")


if __name__ == "__main__":
    main()
