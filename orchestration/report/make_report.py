#!/usr/bin/env python3
"""Paper-style figures and a markdown summary from xgdrl run directories.

Usage: make_report.py --out DIR RUN_DIR [RUN_DIR ...]

Reads per run (learner/metrics.h columns): episodes.csv (required),
resources.csv and explainer/resources.csv (optional; first column
wall_time_s or unix_time_s) and eval/ (optional, xgdrl-eval's files:
eval/eval_output.h). Writes into DIR:
  fig4_mean_q.png            mean Q per episode (all actions), per run
  fig5_total_reward.png      return per episode (as logged), per run
  fig6_p_learning.png        mean learning-based P, mean +- std across runs
  fig7_p_introspection.png   mean introspection P, min-max normalised per
                             run, mean +- std across runs
  fig8_resources.png         peak RSS and CPU per process
  eval_returns.png, reliability.png   when a run has eval/ results
  summary.md                 our numbers next to the paper's
Every training curve is smoothed with a 30-episode moving average
(numpy.convolve, 'valid' mode: the paper's "linear convolution with a set of
30 data"); each run is smoothed first, then mean and std are taken across
runs. Exit status 2 on bad input.
"""

import argparse
import csv
import json
import math
import os
import sys
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import paper_numbers as paper  # noqa: E402

WINDOW = 30
# All-NaN windows (e.g. P before the first weights) are reported as n/a.
warnings.filterwarnings("ignore", category=RuntimeWarning)


def die(msg):
    print("make_report.py: " + msg, file=sys.stderr)
    sys.exit(2)


def read_csv(path):
    """Rows as dicts; [] if the file is missing or empty."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(value):
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return math.nan


def smooth(x, window=WINDOW):
    """NaN-aware 'valid' moving average; returns (episode numbers, values).

    Episode numbers are 1-based and name the window's last episode."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return np.array([]), np.array([])
    w = max(1, min(window, len(x)))
    ok = ~np.isnan(x)
    sums = np.convolve(np.where(ok, x, 0.0), np.ones(w), "valid")
    counts = np.convolve(ok.astype(float), np.ones(w), "valid")
    with np.errstate(invalid="ignore", divide="ignore"):
        y = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return np.arange(w, len(x) + 1), y


def minmax(x):
    x = np.asarray(x, dtype=float)
    if np.all(np.isnan(x)):
        return x
    lo, hi = np.nanmin(x), np.nanmax(x)
    if hi - lo <= 1e-12:
        return np.zeros_like(x)
    return (x - lo) / (hi - lo)


class Run:
    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(os.path.normpath(path))
        rows = read_csv(os.path.join(path, "episodes.csv"))
        if not rows:
            die("no episodes in %s/episodes.csv" % path)
        rows.sort(key=lambda r: int(r["episode"]))
        col = lambda c: np.array([num(r.get(c)) for r in rows])  # noqa: E731
        self.returns = col("return")
        self.mean_q = col("mean_q")
        self.p_learning = col("mean_p_learning")
        self.p_intro_raw = col("mean_p_introspection")
        self.p_intro = minmax(self.p_intro_raw)
        self.lap = col("lap_finished")
        self.wall_time_s = num(rows[-1].get("wall_time_s"))
        self.resources = read_resources(path)
        self.eval_dir = os.path.join(path, "eval")
        self.eval_summary = None
        summary = os.path.join(self.eval_dir, "eval_summary.json")
        if os.path.exists(summary):
            with open(summary) as f:
                self.eval_summary = json.load(f)

    def __len__(self):
        return len(self.returns)


def read_resources(path):
    """Rows of RUN_DIR/resources.csv (the learner's) and
    RUN_DIR/explainer/resources.csv (the explainer's ledger), a report
    found in both counted once. Each row gets "t": its file's time column
    (wall_time_s or unix_time_s; only differences within a process are
    used)."""
    rows, seen = [], set()
    for name in ("resources.csv", os.path.join("explainer", "resources.csv")):
        for r in read_csv(os.path.join(path, name)):
            key = tuple(r.get(c) for c in ("role", "role_index", "pid",
                                           "cpu_percent", "rss_bytes",
                                           "peak_rss_bytes", "vms_bytes"))
            if key in seen:
                continue
            seen.add(key)
            r["t"] = num(r.get("wall_time_s", r.get("unix_time_s")))
            rows.append(r)
    return rows


def window_mean(x, lo, hi):
    """Mean of episodes lo..hi (1-based, inclusive) present in x."""
    part = np.asarray(x, dtype=float)[max(0, lo - 1):min(len(x), hi)]
    if len(part) == 0 or np.all(np.isnan(part)):
        return math.nan
    return float(np.nanmean(part))


def across(runs, attr):
    """Smoothed series of each run cut to the shortest: (x, mean, std)."""
    n = min(len(r) for r in runs)
    curves = [smooth(getattr(r, attr)[:n]) for r in runs]
    x = curves[0][0]
    ys = np.array([c[1] for c in curves])
    return x, np.nanmean(ys, axis=0), np.nanstd(ys, axis=0)


def no_data(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)
    ax.set_xticks([])
    ax.set_yticks([])


def save_figure(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_per_run(runs, attr, ylabel, title, path):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    drawn = False
    for r in runs:
        x, y = smooth(getattr(r, attr))
        if len(x) and not np.all(np.isnan(y)):
            ax.plot(x, y, lw=1, label=r.name)
            drawn = True
    if drawn:
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    else:
        no_data(ax, "no %s in episodes.csv" % attr)
    ax.set_title(title, fontsize=10)
    save_figure(fig, path)


def plot_band(runs, attr, ylabel, title, path):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    x, m, s = across(runs, attr)
    if len(x) and not np.all(np.isnan(m)):
        ax.plot(x, m, lw=1.5, label="mean of %d runs" % len(runs))
        ax.fill_between(x, m - s, m + s, alpha=0.3, label="+- std across runs")
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    else:
        no_data(ax, "no %s in episodes.csv" % attr)
    ax.set_title(title, fontsize=10)
    save_figure(fig, path)


def process_stats(run):
    """{process: dict(peak_rss_mb, mean_rss_mb, mean_vms_mb, mean_cpu)}."""
    by = {}
    for row in run.resources:
        key = "%s-%s" % (row.get("role", "?"), row.get("role_index", "0"))
        by.setdefault(key, []).append(row)
    out = {}
    for key, rows in by.items():
        rss = [num(r.get("rss_bytes")) for r in rows]
        peak = [num(r.get("peak_rss_bytes")) for r in rows]
        vms = [num(r.get("vms_bytes")) for r in rows]
        cpu = [num(r.get("cpu_percent")) for r in rows]
        mb = 1.0 / (1024 * 1024)
        out[key] = dict(
            samples=len(rows),
            peak_rss_mb=np.nanmax(peak + rss) * mb,
            mean_rss_mb=np.nanmean(rss) * mb,
            mean_vms_mb=np.nanmean(vms) * mb,
            mean_cpu=np.nanmean(cpu),
        )
    return out


def resource_table(runs):
    """{process: {stat: (mean over runs, std over runs)}}."""
    per_run = [process_stats(r) for r in runs]
    keys = sorted({k for p in per_run for k in p})
    table = {}
    for k in keys:
        table[k] = {}
        for stat in ("peak_rss_mb", "mean_rss_mb", "mean_vms_mb", "mean_cpu"):
            v = [p[k][stat] for p in per_run if k in p]
            table[k][stat] = (float(np.mean(v)), float(np.std(v)), len(v))
    return table


def plot_resources(runs, table, path):
    fig, (ax, ax_t) = plt.subplots(1, 2, figsize=(11, 4.2))
    if table:
        keys = list(table)
        x = np.arange(len(keys))
        mem = [table[k]["peak_rss_mb"][0] for k in keys]
        mem_s = [table[k]["peak_rss_mb"][1] for k in keys]
        cpu = [table[k]["mean_cpu"][0] for k in keys]
        cpu_s = [table[k]["mean_cpu"][1] for k in keys]
        ax.bar(x - 0.2, mem, 0.4, yerr=mem_s, label="peak RSS (MB)", color="C0")
        ax.set_ylabel("peak RSS (MB)")
        ax.set_xticks(x)
        ax.set_xticklabels(keys, rotation=30, fontsize=8)
        ax2 = ax.twinx()
        ax2.bar(x + 0.2, cpu, 0.4, yerr=cpu_s, label="CPU (% of one core)",
                color="C1")
        ax2.set_ylabel("mean CPU (% of one core)")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
        ax.set_title("per process, mean +- std over %d run(s)" % len(runs),
                     fontsize=10)
        series = {}
        for r in runs[0].resources:
            key = "%s-%s" % (r.get("role", "?"), r.get("role_index", "0"))
            series.setdefault(key, []).append((r["t"], num(r.get("rss_bytes"))))
        for key in sorted(series):
            t, rss = zip(*sorted(series[key]))
            ax_t.plot((np.array(t) - t[0]) / 60.0, np.array(rss) / 2**20,
                      ".-", lw=1, label=key)
        ax_t.set_xlabel("minutes since the process's first report")
        ax_t.set_ylabel("RSS (MB)")
        ax_t.set_title("RSS over time, %s" % runs[0].name, fontsize=10)
        ax_t.legend(fontsize=7)
        ax_t.grid(alpha=0.3)
    else:
        no_data(ax, "no resources.csv")
        no_data(ax_t, "no resources.csv")
    save_figure(fig, path)


def plot_eval(runs, out):
    made = []
    evals = [r for r in runs if r.eval_summary is not None]
    if not evals:
        return made
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for r in evals:
        rows = read_csv(os.path.join(r.eval_dir, "eval_episodes.csv"))
        ax.hist([num(e["return"]) for e in rows], bins=20, alpha=0.5,
                label="%s (%d seeds)" % (r.name, len(rows)))
    ax.set_xlabel("evaluation return (unshaped, greedy)")
    ax.set_ylabel("episodes")
    ax.legend(fontsize=8)
    ax.set_title("evaluation returns", fontsize=10)
    save_figure(fig, os.path.join(out, "eval_returns.png"))
    made.append("eval_returns.png")

    bins = []
    for r in evals:
        bins += [(r.name, b) for b in read_csv(
            os.path.join(r.eval_dir, "reliability.csv"))]
    if bins:
        fig, ax = plt.subplots(figsize=(5.5, 5))
        ax.plot([0, 1], [0, 1], "k--", lw=0.8, label="perfect calibration")
        groups = {}
        for name, b in bins:
            if b["subset"] != "all" or int(b["count"]) == 0:
                continue
            label = b["method"] if len(evals) == 1 else "%s %s" % (name, b["method"])
            groups.setdefault(label, []).append(b)
        for label, bs in sorted(groups.items()):
            ax.plot([num(b["mean_predicted"]) for b in bs],
                    [num(b["mean_observed"]) for b in bs], "o-", ms=4,
                    label=label)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("predicted P (bin mean, 10 bins)")
        ax.set_ylabel("Monte-Carlo lap-finish frequency")
        ax.legend(fontsize=7)
        ax.set_title("reliability diagram (all state-action pairs)",
                     fontsize=10)
        save_figure(fig, os.path.join(out, "reliability.png"))
        made.append("reliability.png")
    return made


def fmt(v, digits=2):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    return "%.*f" % (digits, v)


def summary_md(runs, table, figures):
    n = min(len(r) for r in runs)
    lines = ["# xgdrl training report", ""]
    lines.append("Runs (%d): " % len(runs) + ", ".join(
        "`%s` (%d episodes, %s h training wall time)" %
        (r.name, len(r), fmt(r.wall_time_s / 3600.0, 2)) for r in runs))
    lines.append("")
    lines.append("Cross-run statistics use the first %d episodes (the "
                 "shortest run). Curves: 30-episode moving average "
                 "(`numpy.convolve`, valid mode), per run, then mean and std "
                 "across runs." % n)
    lines.append("")
    lines += ["## Figures", ""]
    for f, caption in figures:
        lines.append("- [%s](%s): %s" % (f, f, caption))
    lines.append("")

    def windows(attr):
        out = {}
        for label, lo, hi in (("episodes 1-10", 1, 10),
                              ("episodes 240-260", 240, 260),
                              ("last 10 episodes", n - 9, n)):
            out[label] = float(np.nanmean(
                [window_mean(getattr(r, attr)[:n], lo, hi) for r in runs]))
        per_run = [window_mean(getattr(r, attr)[:n], n - 49, n) for r in runs]
        out["last 50, mean of per-run means"] = float(np.nanmean(per_run))
        return out, per_run

    pl, pl_runs = windows("p_learning")
    pi, pi_runs = windows("p_intro")
    lines += ["## Probability of success (episode means over all 12 actions)",
              "",
              "| window | P learning (ours) | P learning (paper) | "
              "P introspection, min-max per run (ours) | "
              "P introspection (paper) |",
              "|---|---|---|---|---|"]
    for k in pl:
        if n < 260 and k == "episodes 240-260":
            continue
        lines.append("| %s | %s | %s | %s | %s |" % (
            k, fmt(pl[k]), fmt(paper.P_LEARNING[k]), fmt(pi[k]),
            fmt(paper.P_INTROSPECTION[k])))
    lines.append("")
    lines.append("Per-run last-50 means: learning %s; introspection %s. "
                 "Paper: learning %s; introspection %s." % (
                     ", ".join(fmt(v) for v in pl_runs),
                     ", ".join(fmt(v) for v in pi_runs),
                     paper.P_LEARNING_TEXT, paper.P_INTROSPECTION_TEXT))
    lines.append("")
    lines.append("Introspection P is the actor's episode mean of "
                 "1 + 0.5 log10(Q / R_T) over all actions (R_T the running "
                 "shaped return, 0 where Q <= 0 or R_T <= 0, no rectifier), "
                 "then **min-max normalised over each run's whole episode "
                 "series**, as the paper's Plot.py does. That uses future "
                 "episodes and makes the absolute level arbitrary; the "
                 "explainer's served values use a causal rolling window "
                 "instead. Learning-based P in the paper preset is trained on "
                 "the step reward (P_PAPER), not on a success flag, so it is "
                 "not a calibrated success probability either.")
    lines.append("")

    q_first = float(np.nanmean([window_mean(r.mean_q[:n], 1, 10) for r in runs]))
    q_last = float(np.nanmean([window_mean(r.mean_q[:n], n - 49, n)
                               for r in runs]))
    lines += ["## Mean Q (Fig. 4 data)", "",
              "| window | ours | paper |", "|---|---|---|",
              "| episodes 1-10 | %s | ~%s |" % (fmt(q_first),
                                              fmt(paper.MEAN_Q["episodes 1-10"], 0)),
              "| last 50 episodes | %s | %s |" % (fmt(q_last),
                                                 fmt(paper.MEAN_Q["last 50 episodes"], 1)),
              ""]

    lines += ["## Return per 50-episode block (Fig. 5 data)", "",
              "Mean over runs of the logged (shaped: x1.5 on full gas, "
              "early ends) return, as the paper logged it.", "",
              "| episodes | ours | paper |", "|---|---|---|"]
    for b in range(max(1, math.ceil(n / 50))):
        lo, hi = 50 * b + 1, min(n, 50 * b + 50)
        ours = float(np.nanmean([window_mean(r.returns[:n], lo, hi) for r in runs]))
        ref = paper.REWARD_BLOCKS[b] if b < len(paper.REWARD_BLOCKS) else None
        lines.append("| %d-%d | %s | %s |" % (lo, hi, fmt(ours, 0),
                                              fmt(ref, 0) if ref else "n/a"))
    peak = float(np.nanmax(across(runs, "returns")[1])) if n else math.nan
    lines.append("")
    lines.append("30-episode-smoothed peak of the cross-run mean: ours %s, "
                 "paper ~%d. Laps finished during training: %s." % (
                     fmt(peak, 0), paper.REWARD_SMOOTHED_PEAK,
                     ", ".join("%s %d/%d" % (r.name, int(np.nansum(r.lap)),
                                              len(r)) for r in runs)))
    lines.append("")

    lines += ["## Memory and CPU (Fig. 8 data)", ""]
    if table:
        lines += ["| process | peak RSS MB | mean RSS MB | mean VMS MB | "
                  "mean CPU % of one core | runs |", "|---|---|---|---|---|---|"]
        for k, st in table.items():
            lines.append("| %s | %s +- %s | %s | %s | %s +- %s | %d |" % (
                k, fmt(st["peak_rss_mb"][0], 1), fmt(st["peak_rss_mb"][1], 1),
                fmt(st["mean_rss_mb"][0], 1), fmt(st["mean_vms_mb"][0], 1),
                fmt(st["mean_cpu"][0], 1), fmt(st["mean_cpu"][1], 1),
                st["peak_rss_mb"][2]))
        total = sum(st["peak_rss_mb"][0] for st in table.values())
        lines.append("")
        lines.append("Only processes that sent resource reports appear (%s)."
                     % ", ".join(table))
        lines.append("Sum of the processes' peak RSS (an upper bound of the "
                     "cluster's resident memory): %s MB." % fmt(total, 1))
    else:
        lines.append("No resources.csv in the run directories.")
    lines.append("")
    lines.append(
        "**What is measured.** Ours: resident memory (RSS, and the peak RSS "
        "VmHWM) and CPU per process, sampled from /proc by each process "
        "(common/resource_usage.h), CPU as a percentage of one core. "
        "Paper: learning %.2f \"GB\" (std %.2f), introspection %.2f \"GB\" "
        "(std %.2f), which are the **sum of 5 end-of-invocation VMS "
        "(virtual size) snapshots** / 1024 per agent, averaged over 3 "
        "agents: not resident memory and not a peak (it can exceed the "
        "paper's 16 GB machine). Paper CPU: %.2f%% / %.2f%%, psutil's "
        "average since start divided by the number of CPUs. The paper ran "
        "each method alone; our runs train both P methods at once, so the "
        "two methods' memory is not separable here (the introspection "
        "method needs no network; the learning method adds one network, its "
        "target and its Adam moments: 4 x ~98k float32 parameters, about "
        "1.6 MB in this architecture)." % (
            paper.MEMORY_GB["learning"][0], paper.MEMORY_GB["learning"][1],
            paper.MEMORY_GB["introspection"][0],
            paper.MEMORY_GB["introspection"][1],
            paper.CPU_PERCENT["learning"][0],
            paper.CPU_PERCENT["introspection"][0]))
    lines.append("")

    evals = [r for r in runs if r.eval_summary is not None]
    if evals:
        lines += ["## Evaluation (xgdrl-eval)", "",
                  "| run | episodes | return mean | std | median | "
                  "lap-finish rate | mean tile fraction |",
                  "|---|---|---|---|---|---|---|"]
        for r in evals:
            s = r.eval_summary
            lines.append("| %s | %d | %s | %s | %s | %s | %s |" % (
                r.name, s["episodes"], fmt(s["return_mean"], 1),
                fmt(s["return_std"], 1), fmt(s["return_median"], 1),
                fmt(s["lap_finish_rate"], 3), fmt(s["tile_fraction_mean"], 3)))
        lines.append("")
        lines.append("Evaluation episodes: seeds seed_base + i, epsilon as "
                     "listed in eval_summary.json, the unmodified CarRacing "
                     "reward (no shaping, no early end), 1000-frame limit.")
        lines.append("")
        for r in evals:
            s = r.eval_summary
            if not s.get("scores"):
                continue
            lines += ["### Calibration, %s" % r.name, "",
                      "%d (state, action) pairs from %d episodes, a state "
                      "every %d agent steps, K = %d rollouts per action at "
                      "epsilon %s, target = Monte-Carlo lap-finish frequency."
                      % (s["calibration_pairs"], s["calibration_episodes"],
                         s["calibration_interval"], s["rollouts_per_action"],
                         fmt(s["calibration_epsilon"], 2)), "",
                      "| method | subset | n | Brier | ECE (10 bins) | "
                      "Pearson | Spearman |", "|---|---|---|---|---|---|---|"]
            for m in s["scores"]:
                lines.append("| %s | %s | %d | %s | %s | %s | %s |" % (
                    m["method"], m["subset"], m["n"], fmt(m["brier"], 4),
                    fmt(m["ece"], 4), fmt(m["pearson"], 3),
                    fmt(m["spearman"], 3)))
            lines.append("")
        lines.append("The paper reports no calibration; these scores have no "
                     "paper counterpart.")
        lines.append("")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("run_dirs", nargs="+", help="run directories")
    args = ap.parse_args()
    for d in args.run_dirs:
        if not os.path.isdir(d):
            die("not a directory: " + d)
    runs = [Run(d) for d in args.run_dirs]
    os.makedirs(args.out, exist_ok=True)
    out = args.out
    plot_per_run(runs, "mean_q", "mean Q (all actions)",
                 "Fig. 4: mean Q per episode (30-episode smoothing)",
                 os.path.join(out, "fig4_mean_q.png"))
    plot_per_run(runs, "returns", "episode return (as logged)",
                 "Fig. 5: total reward per episode (30-episode smoothing)",
                 os.path.join(out, "fig5_total_reward.png"))
    plot_band(runs, "p_learning", "mean P (learning-based)",
              "Fig. 6: learning-based P, mean +- std across runs",
              os.path.join(out, "fig6_p_learning.png"))
    plot_band(runs, "p_intro", "mean P (introspection, min-max per run)",
              "Fig. 7: introspection-based P (min-max normalised per run)",
              os.path.join(out, "fig7_p_introspection.png"))
    table = resource_table(runs)
    plot_resources(runs, table, os.path.join(out, "fig8_resources.png"))
    figures = [
        ("fig4_mean_q.png", "mean Q per episode (Fig. 4)"),
        ("fig5_total_reward.png", "return per episode (Fig. 5)"),
        ("fig6_p_learning.png", "learning-based P with std band (Fig. 6)"),
        ("fig7_p_introspection.png",
         "introspection-based P, min-max normalised per run (Fig. 7)"),
        ("fig8_resources.png", "peak RSS and CPU per process (Fig. 8)"),
    ]
    for f in plot_eval(runs, out):
        figures.append((f, {"eval_returns.png": "evaluation returns",
                            "reliability.png": "reliability diagram"}[f]))
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write(summary_md(runs, table, figures))
    print("report: %d figures and summary.md in %s" % (len(figures), out))


if __name__ == "__main__":
    main()
