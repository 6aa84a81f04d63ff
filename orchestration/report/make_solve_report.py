#!/usr/bin/env python3
"""Solve-run figures and a markdown summary from xgdrl run directories.

Usage: make_solve_report.py [--frame-skip N] --out DIR RUN_DIR [RUN_DIR ...]

Reads per run (learner/metrics.h columns): episodes.csv (required; env
frames per episode from its `frames` column when there is one, else
length x --frame-skip, default 3), validation.csv (optional: the learner's
periodic greedy evaluation on the validation seeds), losses.csv (optional)
and eval/eval_summary.json (optional, xgdrl-eval's summary). Writes into
DIR:
  solve_return_vs_frames.png  training return and lap-finish rate (30-episode
                              moving average) against cumulative env frames
  solve_return_vs_wall.png    the same against training wall time, beside
                              the paper preset's training curve and final
                              evaluations, with the validation points
  solve_validation.png        validation mean return and lap-finish rate
                              against learner step and wall time
  solve_losses.png            q_loss and s_loss, 500-step moving average,
                              when a run has losses.csv
  solve_summary.md            per-run numbers, then the paper preset's
Episode curves are smoothed like make_report.py's (numpy.convolve, 'valid'
mode, 30 episodes). Rows are taken in file order (cumulative frames are a
running sum in that order); incomplete rows (a live run's half-written last
line) are dropped. Exit status 2 on bad input.
"""

import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_report import (fmt, no_data, num, read_csv, save_figure,  # noqa: E402
                         smooth)

WINDOW = 30          # episodes, as make_report.py
LOSS_WINDOW = 500    # learner steps (losses.csv has a row per step)
LAST = 100           # episodes in the "last 100" statistics
# The solve target (orchestration/configs/solve.textproto, header): a greedy
# mean raw return >= 900 and laps on >= 90% of unseen tracks.
SOLVED_RETURN = 900.0
SOLVED_LAP_RATE = 0.9

# The paper preset's training curve for the wall-time figure: the logged
# return per 50-episode block, mean over our three paper-preset runs, from
# docs/results/paper-preset/summary.md, table "Return per 50-episode block",
# column "ours" (episodes 1-50 ... 451-500). SHAPED returns (x1.5 on full
# gas, early ends), as the paper logged them, so not on the same scale as
# an unshaped solve run. docs/ keeps no per-episode wall time for them: the
# 500 episodes are spread linearly over run-2's training wall time
# (1667 s = 0.46 h, docs/evaluation.md) and each block mean is drawn at its
# middle episode.
PAPER_PRESET_BLOCK_RETURNS = [28, 151, 344, 407, 422, 409, 446, 463, 528, 480]
PAPER_PRESET_BLOCK_EPISODES = 50
PAPER_PRESET_WALL_S = 1667.0
PAPER_PRESET_LABEL = ("paper preset (shaped return, block means, "
                      "wall time interpolated)")
# The paper preset's three runs: final greedy evaluation of each checkpoint
# (raw return, epsilon 0, 100 unseen seeds 1000000..1000099,
# docs/results/paper-preset/eval-run-{1,2,3}.txt) and training (episodes and
# wall time from docs/results/paper-preset/summary.md; run-2's checkpoint is
# the one after 540 episodes, it reached 500 at 0.46 h; 0 laps in training).
PAPER_PRESET_RUNS = [
    dict(name="run-1", episodes=500, wall_h=1.01, learner_step=79412,
         eval_mean=265.6, eval_std=259.7, eval_laps=0, train_laps=0),
    dict(name="run-2", episodes=540, wall_h=0.49, learner_step=97749,
         eval_mean=640.4, eval_std=255.5, eval_laps=4, train_laps=0),
    dict(name="run-3", episodes=500, wall_h=0.39, learner_step=83843,
         eval_mean=483.1, eval_std=265.6, eval_laps=1, train_laps=0),
]
PAPER_PRESET_EVAL_EPISODES = 100
PAPER_PRESET_EVAL_SEEDS = "1000000..1000099"


def die(msg):
    print("make_solve_report.py: " + msg, file=sys.stderr)
    sys.exit(2)


def complete_rows(path):
    """read_csv's rows without the incomplete ones (a field missing, as in a
    live file's half-written last line)."""
    return [r for r in read_csv(path)
            if None not in r.values() and None not in r]


def column(rows, name):
    return np.array([num(r.get(name)) for r in rows])


def ends_at(x_axis, values, window):
    """Moving average of values, each point at x_axis of its window's last
    row: (x, y)."""
    idx, y = smooth(values, window)
    if len(idx) == 0:
        return np.array([]), np.array([])
    return np.asarray(x_axis, dtype=float)[idx - 1], y


class Run:
    def __init__(self, path, frame_skip):
        self.path = path
        self.name = os.path.basename(os.path.normpath(path))
        rows = complete_rows(os.path.join(path, "episodes.csv"))
        if not rows:
            die("no episodes in %s/episodes.csv" % path)
        if "return" not in rows[0] or "wall_time_s" not in rows[0]:
            die("%s/episodes.csv has no return or wall_time_s column" % path)
        self.returns = column(rows, "return")
        self.lap = column(rows, "lap_finished")
        self.epsilon = column(rows, "epsilon")
        self.wall_s = column(rows, "wall_time_s")
        self.learner_step = column(rows, "learner_step")
        frames = column(rows, "length") * frame_skip
        self.frames_source = "length x %d" % frame_skip
        if "frames" in rows[0]:
            logged = column(rows, "frames")
            frames = np.where(np.isnan(logged), frames, logged)
            self.frames_source = "frames column"
        self.cum_frames = np.nancumsum(frames)
        self.validation = complete_rows(os.path.join(path, "validation.csv"))
        self.start_unix = self.run_start_unix()
        self.losses = complete_rows(os.path.join(path, "losses.csv"))
        self.eval_summary = None
        summary = os.path.join(path, "eval", "eval_summary.json")
        if os.path.exists(summary):
            try:
                with open(summary) as f:
                    self.eval_summary = json.load(f)
            except ValueError as e:
                die("%s: %s" % (summary, e))

    def __len__(self):
        return len(self.returns)

    def run_start_unix(self):
        """Unix time of the learner's wall time 0, or None.

        validation.csv has wall-clock times, episodes.csv the learner's wall
        time: the first validation row's unix time minus the wall time of
        the first episode whose learner_step reaches that row's step. An
        approximation: the row is written when the validation of a
        checkpoint ends, some seconds to minutes after the learner passed
        that step, so validation points sit that much late (and the error
        changes from row to row)."""
        if not self.validation:
            return None
        first = self.validation[0]
        reached = np.nonzero(self.learner_step >= num(first["learner_step"]))[0]
        if len(reached) == 0:
            return None
        return num(first["unix_time_s"]) - self.wall_s[reached[0]]

    def val(self, name):
        return column(self.validation, name)

    def val_hours(self):
        if self.start_unix is None:
            return None
        return (self.val("unix_time_s") - self.start_unix) / 3600.0

    def best_validation(self):
        """The row that became best.ckpt: the last one marked best (the
        rule is validate_checkpoint.sh's: laps first since run 6, mean
        return before), or the highest mean return when none is marked;
        None without rows."""
        if not self.validation:
            return None
        marked = [row for row in self.validation if row.get("best") == "1"]
        if marked:
            return marked[-1]
        means = self.val("return_mean")
        if np.all(np.isnan(means)):
            return None
        return self.validation[int(np.nanargmax(means))]


def color(i):
    return "C%d" % (i % 10)


def plot_training(runs, x_of, xlabel, path, paper_preset=False):
    """Return (top) and lap-finish rate (bottom), 30-episode moving average,
    against x_of(run) per episode."""
    fig, (ax, ax_lap) = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True,
                                     gridspec_kw=dict(height_ratios=[2, 1]))
    for i, r in enumerate(runs):
        x = x_of(r)
        ax.plot(x, r.returns, ".", ms=1.5, alpha=0.25, color=color(i))
        xs, ys = ends_at(x, r.returns, WINDOW)
        ax.plot(xs, ys, lw=1.5, color=color(i),
                label="%s, training (%d-episode mean)" % (r.name, WINDOW))
        xs, ys = ends_at(x, r.lap, WINDOW)
        ax_lap.plot(xs, ys, lw=1.5, color=color(i), label=r.name)
    if paper_preset:
        draw_paper_preset(ax)
        for i, r in enumerate(runs):
            hours = r.val_hours()
            if hours is None:
                continue
            ax.plot(hours, r.val("return_mean"), "s", ms=6, mfc="white",
                    mew=1.5, color=color(i), zorder=5,
                    label="%s, validation (greedy, raw)" % r.name)
            ax_lap.plot(hours, r.val("lap_finish_rate"), "s", ms=6,
                        mfc="white", mew=1.5, color=color(i), zorder=5)
    ax.axhline(SOLVED_RETURN, color="k", ls="--", lw=1,
               label="solved (%d)" % SOLVED_RETURN)
    ax.set_ylim(top=max(ax.get_ylim()[1], 1.08 * SOLVED_RETURN))
    ax.set_ylabel("episode return (as logged)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax_lap.set_ylabel("lap-finish rate")
    ax_lap.set_ylim(-0.05, 1.05)
    ax_lap.set_xlabel(xlabel)
    ax_lap.grid(alpha=0.3)
    ax.set_title("training return (dots: episodes; lines: %d-episode moving "
                 "average)" % WINDOW, fontsize=10)
    save_figure(fig, path)


def draw_paper_preset(ax):
    n = len(PAPER_PRESET_BLOCK_RETURNS) * PAPER_PRESET_BLOCK_EPISODES
    middle = (np.arange(len(PAPER_PRESET_BLOCK_RETURNS)) + 0.5) \
        * PAPER_PRESET_BLOCK_EPISODES
    hours = middle / n * PAPER_PRESET_WALL_S / 3600.0
    ax.plot(hours, PAPER_PRESET_BLOCK_RETURNS, "o-", ms=3, lw=1.2,
            color="0.45", label=PAPER_PRESET_LABEL)
    for p in PAPER_PRESET_RUNS:
        ax.axhline(p["eval_mean"], color="0.45", ls=":", lw=1.2)
        ax.annotate("paper preset %s eval %.0f" % (p["name"], p["eval_mean"]),
                    xy=(1.0, p["eval_mean"]), xycoords=("axes fraction", "data"),
                    xytext=(-4, 2), textcoords="offset points", ha="right",
                    va="bottom", fontsize=7, color="0.3",
                    bbox=dict(fc="white", ec="none", alpha=0.8, pad=1))
    ax.plot([], [], ":", color="0.45", lw=1.2,
            label="paper preset final eval (raw, %d seeds)"
            % PAPER_PRESET_EVAL_EPISODES)


def plot_validation(runs, path):
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.4))
    with_val = [(i, r) for i, r in enumerate(runs) if r.validation]
    if not with_val:
        for ax in axes.flat:
            no_data(ax, "no validation.csv")
        save_figure(fig, path)
        return
    for col, (xlabel, x_of) in enumerate((
            ("learner step", lambda r: r.val("learner_step")),
            ("training wall time (h, approximate: see solve_summary.md)",
             lambda r: r.val_hours()))):
        ax, ax_lap = axes[0][col], axes[1][col]
        drawn = False
        for i, r in with_val:
            x = x_of(r)
            if x is None:
                ax.plot([], [], " ", label="%s: no wall time (no episode "
                        "reached step %d)" % (
                            r.name, num(r.validation[0]["learner_step"])))
                continue
            drawn = True
            ax.plot(x, r.val("return_mean"), "o-", ms=4, color=color(i),
                    label=r.name)
            ax_lap.plot(x, r.val("lap_finish_rate"), "o-", ms=4,
                        color=color(i), label=r.name)
            best = r.best_validation()
            k = r.validation.index(best)
            ax.plot(x[k], num(best["return_mean"]), "*", ms=14,
                    color=color(i), mec="k",
                    label="%s best: %.0f at step %d" % (
                        r.name, num(best["return_mean"]),
                        num(best["learner_step"])))
            ax_lap.plot(x[k], num(best["lap_finish_rate"]), "*", ms=14,
                        color=color(i), mec="k")
        if not drawn:
            no_data(ax, "no episode reached the first validation step")
            no_data(ax_lap, "")
            continue
        ax.axhline(SOLVED_RETURN, color="k", ls="--", lw=1,
                   label="solved (%d)" % SOLVED_RETURN)
        ax.set_ylabel("validation mean return (greedy, raw)")
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
        ax_lap.axhline(SOLVED_LAP_RATE, color="k", ls="--", lw=1)
        ax_lap.set_ylabel("validation lap-finish rate")
        ax_lap.set_ylim(-0.05, 1.05)
        ax_lap.set_xlabel(xlabel)
        ax_lap.grid(alpha=0.3)
    fig.suptitle("validation (validation.csv; star: the checkpoint kept as best.ckpt)",
                 fontsize=10)
    save_figure(fig, path)


def plot_losses(runs, path):
    fig, (ax_q, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2))
    has_s = False
    for i, r in enumerate(runs):
        if not r.losses:
            continue
        step = column(r.losses, "step")
        xs, ys = ends_at(step, column(r.losses, "q_loss"), LOSS_WINDOW)
        ax_q.plot(xs, ys, lw=1.2, color=color(i), label=r.name)
        if "s_loss" in r.losses[0]:
            has_s = True
            xs, ys = ends_at(step, column(r.losses, "s_loss"), LOSS_WINDOW)
            ax_s.plot(xs, ys, lw=1.2, color=color(i), label=r.name)
    for ax, name in ((ax_q, "q_loss"), (ax_s, "s_loss")):
        if ax is ax_s and not has_s:
            no_data(ax, "no s_loss column in losses.csv")
            continue
        ax.set_yscale("log")
        ax.set_xlabel("learner step")
        ax.set_ylabel("%s (%d-step moving average)" % (name, LOSS_WINDOW))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
    ax_q.set_title("Q loss", fontsize=10)
    ax_s.set_title("success-network loss", fontsize=10)
    save_figure(fig, path)


def laps(lap):
    return "%d/%d" % (int(np.nansum(lap)), len(lap))


def count(v):
    return "n/a" if v is None or math.isnan(v) else "%d" % v


def validation_cell(row):
    if row is None:
        return "n/a"
    return "%s (%s) at %s" % (fmt(num(row["return_mean"]), 1),
                              fmt(num(row["lap_finish_rate"]), 2),
                              count(num(row["learner_step"])))


def eval_cells(s):
    """Evaluation rows' values; "n/a" without eval/eval_summary.json."""
    if s is None:
        return ["n/a (no eval/ yet)"] + ["n/a"] * 3
    n = int(s.get("episodes", 0))
    base = int(s.get("seed_base", 0))
    mean, rate = num(s.get("return_mean")), num(s.get("lap_finish_rate"))
    return ["%s +- %s" % (fmt(mean, 1), fmt(num(s.get("return_std")), 1)),
            "%s (%d episodes, seeds %d..%d)" % (fmt(rate), n, base,
                                                base + n - 1),
            "`%s` (step %s)" % (s.get("checkpoint", "?"),
                                s.get("learner_step", "?")),
            "yes" if mean >= SOLVED_RETURN and rate >= SOLVED_LAP_RATE
            else "no"]


RUN_ROWS = [
    "episodes",
    "env frames (M)",
    "training wall time (h)",
    "learner steps (last learner_step)",
    "epsilon at the last episode",
    "laps finished in training",
    "laps finished, last %d episodes" % LAST,
    "mean return, last %d episodes (as logged)" % LAST,
    "peak %d-episode mean return (as logged)" % WINDOW,
    "validations",
    "best validation: mean return (lap-finish rate) at learner step",
    "latest validation: mean return (lap-finish rate) at learner step",
    "evaluation mean return +- std",
    "evaluation lap-finish rate",
    "evaluated checkpoint",
    "solved (eval mean >= %d and lap rate >= %.1f)" % (SOLVED_RETURN,
                                                       SOLVED_LAP_RATE),
]


def run_cells(r):
    """The values of RUN_ROWS for one run (the last 100 episodes are all of
    them in a shorter run)."""
    peak = smooth(r.returns)[1]
    return [
        "%d" % len(r),
        "%s (%s)" % (fmt(r.cum_frames[-1] / 1e6, 3), r.frames_source),
        fmt(r.wall_s[-1] / 3600.0),
        count(r.learner_step[-1]),
        fmt(r.epsilon[-1], 3),
        laps(r.lap),
        laps(r.lap[-LAST:]),
        fmt(float(np.nanmean(r.returns[-LAST:])), 1),
        fmt(float(np.nanmax(peak)) if len(peak) else math.nan, 1),
        "%d" % len(r.validation) if r.validation else "none",
        validation_cell(r.best_validation()),
        validation_cell(r.validation[-1] if r.validation else None),
    ] + eval_cells(r.eval_summary)


def next_to_paper_row(r):
    """A run's row of the "next to the paper preset" table; without an
    evaluation its best validation mean stands in, marked as such (other
    seeds, fewer episodes)."""
    s = r.eval_summary
    if s is not None:
        ev = "%s +- %s" % (fmt(num(s.get("return_mean")), 0),
                           fmt(num(s.get("return_std")), 0))
        rate = fmt(num(s.get("lap_finish_rate")))
    else:
        best = r.best_validation()
        ev = "no eval (best validation %s)" % (
            fmt(num(best["return_mean"]), 0) if best else "n/a")
        rate = "no eval (best validation %s)" % (
            fmt(num(best["lap_finish_rate"])) if best else "n/a")
    return "| `%s` | %d | %s | %s | %s | %s | %s |" % (
        r.name, len(r), fmt(r.wall_s[-1] / 3600.0), count(r.learner_step[-1]),
        laps(r.lap), ev, rate)


def summary_md(runs, figures):
    lines = ["# xgdrl solve-run report", ""]
    lines += ["## Figures", ""]
    for f, caption in figures:
        lines.append("- [%s](%s): %s" % (f, f, caption))
    lines.append("")
    lines += ["## Runs", ""]
    cells = [run_cells(r) for r in runs]
    lines.append("| | " + " | ".join("`%s`" % r.name for r in runs) + " |")
    lines.append("|---" * (len(runs) + 1) + "|")
    for k, label in enumerate(RUN_ROWS):
        lines.append("| %s | %s |" % (label, " | ".join(c[k] for c in cells)))
    lines.append("")
    lines.append(
        "Training returns are as logged by the actors (the run's own reward "
        "shaping and early-end rules); validation and evaluation returns are "
        "greedy, raw CarRacing reward, 1000 frames. Validation runs on the "
        "config's validation seeds (validation.seed_base), evaluation on the "
        "seeds listed above. The validation points' wall time is approximate: the run "
        "start is the first validation row's unix time minus the training "
        "wall time of the first episode that reached its learner step, and "
        "a row is written when its validation ends, after the checkpoint "
        "was taken.")
    lines.append("")
    lines += ["## Next to the paper preset", "",
              "Three runs of the paper preset on this machine "
              "(`docs/results/paper-preset/`): training return shaped (x1.5 "
              "on full gas), final checkpoints evaluated greedily with the "
              "raw reward on %d seeds %s." % (PAPER_PRESET_EVAL_EPISODES,
                                             PAPER_PRESET_EVAL_SEEDS), "",
              "| run | episodes | training wall time (h) | learner steps | "
              "laps in training | eval mean return +- std | "
              "eval lap-finish rate |", "|---|---|---|---|---|---|---|"]
    for p in PAPER_PRESET_RUNS:
        lines.append("| paper preset %s | %d | %s | %d | %d/%d | %.0f +- %.0f "
                     "| %s |" % (p["name"], p["episodes"], fmt(p["wall_h"]),
                                 p["learner_step"], p["train_laps"],
                                 p["episodes"], p["eval_mean"], p["eval_std"],
                                 fmt(p["eval_laps"] /
                                     float(PAPER_PRESET_EVAL_EPISODES))))
    lines += [next_to_paper_row(r) for r in runs]
    lines.append("")
    lines.append("Paper-preset run-2's checkpoint is the one after 540 "
                 "episodes (it reached 500 at 0.46 h); the wall-time figure "
                 "draws the three runs' mean block returns over 1667 s.")
    lines.append("")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--frame-skip", type=int, default=3,
                    help="env frames per agent step, for episodes.csv "
                         "without a frames column (default 3)")
    ap.add_argument("run_dirs", nargs="+", help="run directories")
    args = ap.parse_args()
    if args.frame_skip < 1:
        die("--frame-skip must be >= 1")
    for d in args.run_dirs:
        if not os.path.isdir(d):
            die("not a directory: " + d)
    runs = [Run(d, args.frame_skip) for d in args.run_dirs]
    os.makedirs(args.out, exist_ok=True)
    out = args.out
    plot_training(runs, lambda r: r.cum_frames / 1e6,
                  "cumulative env frames (millions)",
                  os.path.join(out, "solve_return_vs_frames.png"))
    plot_training(runs, lambda r: r.wall_s / 3600.0,
                  "training wall time (h)",
                  os.path.join(out, "solve_return_vs_wall.png"),
                  paper_preset=True)
    plot_validation(runs, os.path.join(out, "solve_validation.png"))
    figures = [
        ("solve_return_vs_frames.png",
         "training return and lap-finish rate against env frames"),
        ("solve_return_vs_wall.png",
         "the same against training wall time, with the paper preset's "
         "training curve and final evaluations and the validation points"),
        ("solve_validation.png",
         "validation mean return and lap-finish rate"),
    ]
    if any(r.losses for r in runs):
        plot_losses(runs, os.path.join(out, "solve_losses.png"))
        figures.append(("solve_losses.png",
                        "Q and success-network losses (log scale)"))
    with open(os.path.join(out, "solve_summary.md"), "w") as f:
        f.write(summary_md(runs, figures))
    print("solve report: %d figures and solve_summary.md in %s"
          % (len(figures), out))


if __name__ == "__main__":
    main()
