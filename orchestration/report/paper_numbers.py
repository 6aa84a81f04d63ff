"""The Portugal et al. 2022 numbers the report puts next to ours.

Recomputed by the fact sheet (shared/spec/explainability.md section 5) from
the authors' published per-step CSVs (5 agents x 500 episodes; resources:
3 agents x 200 episodes per method).
"""

# Learning-based P: 5-agent mean of the episode-mean P (all 12 actions).
P_LEARNING = {
    "episodes 1-10": 0.48,
    "episodes 240-260": 0.68,
    "last 10 episodes": 0.72,
    "last 50, mean of per-run means": 0.76,
}
P_LEARNING_TEXT = "~0.75 at the end (paper text)"

# Introspection P after the per-run min-max normalisation of episode means.
P_INTROSPECTION = {
    "episodes 1-10": 0.19,
    "episodes 240-260": 0.58,
    "last 10 episodes": 0.62,
    "last 50, mean of per-run means": None,  # per-run 0.48-0.72
}
P_INTROSPECTION_TEXT = "~0.62 at the end (paper text); per-run last-50 0.48-0.72"

# Mean Q over steps and actions per episode.
MEAN_Q = {"episodes 1-10": 1.0, "last 50 episodes": 81.4}

# 5-agent mean return (x1.5 shaped, early ends) per 50-episode block.
REWARD_BLOCKS = [27, 125, 257, 334, 349, 387, 437, 420, 443, 502]
REWARD_SMOOTHED_PEAK = 540

# Resources: the paper's "GB" is the SUM of 5 end-of-invocation VMS
# snapshots (virtual size, not resident memory) / 1024, per agent, then the
# mean over 3 agents; CPU is psutil's average since process start / CPUs.
MEMORY_GB = {"learning": (51.66, 2.48), "introspection": (48.48, 1.47)}
CPU_PERCENT = {"learning": (23.78, 0.12), "introspection": (23.72, 0.05)}
