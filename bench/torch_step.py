#!/usr/bin/python3
"""Side-by-side reference for `xgdrl-bench nn`: the same Q/P networks and the
same learner step in PyTorch (CPU), median latency at 1 and 2 threads.

Benchmark-only tool (Debian python3-torch); not a project dependency.
Step per network, as in xgdrl-bench: target forward on next states (no grad),
targets r + 0.95 * max_a' (0 if done), online forward, MSE on the taken
action, backward, Adam (lr 1e-3, eps 1e-7).

    /usr/bin/python3 bench/torch_step.py [--runs 60] [--batch 64] [--threads 1 2]
        [--net paper|nips|nature] [--channels 3]
"""
import argparse
import statistics
import time

import torch
from torch import nn


def make_net(sigmoid, net="paper", channels=3):
    if net == "paper":
        layers = [
            nn.Conv2d(channels, 6, 7, stride=3), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(6, 12, 4), nn.ReLU(), nn.MaxPool2d(2),
            nn.Flatten(), nn.Linear(432, 216), nn.ReLU(), nn.Linear(216, 12),
        ]
    elif net == "nips":  # 96 -> 23 -> 10
        layers = [
            nn.Conv2d(channels, 16, 8, stride=4), nn.ReLU(),
            nn.Conv2d(16, 32, 4, stride=2), nn.ReLU(),
            nn.Flatten(), nn.Linear(3200, 256), nn.ReLU(), nn.Linear(256, 12),
        ]
    else:  # nature: 96 -> 23 -> 10 -> 8
        layers = [
            nn.Conv2d(channels, 32, 8, stride=4), nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
            nn.Conv2d(64, 64, 3), nn.ReLU(),
            nn.Flatten(), nn.Linear(4096, 512), nn.ReLU(), nn.Linear(512, 12),
        ]
    if sigmoid:
        layers.append(nn.Sigmoid())
    return nn.Sequential(*layers)


class Learner:
    def __init__(self, sigmoid, net="paper", channels=3):
        self.online = make_net(sigmoid, net, channels)
        self.target = make_net(sigmoid, net, channels)
        self.target.load_state_dict(self.online.state_dict())
        self.opt = torch.optim.Adam(self.online.parameters(), lr=1e-3, eps=1e-7)

    def step(self, s, a, r, s2, done):
        with torch.no_grad():
            t = r + 0.95 * self.target(s2).max(dim=1).values * (1 - done)
        q = self.online(s).gather(1, a.unsqueeze(1)).squeeze(1)
        loss = torch.mean((q - t) ** 2)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        return (t - q).detach()


def median_ms(runs, fn):
    """Median wall and calling-thread CPU time (ms); see xgdrl-bench."""
    fn()
    wall, cpu = [], []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn()
        cpu.append((time.thread_time() - c0) * 1e3)
        wall.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(wall), statistics.median(cpu)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=60)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--net", choices=["paper", "nips", "nature"],
                    default="paper")
    ap.add_argument("--channels", type=int, default=3)
    args = ap.parse_args()
    torch.manual_seed(1)
    n = args.batch
    s = torch.rand(n, args.channels, 96, 96)
    s2 = torch.rand(n, args.channels, 96, 96)
    a = torch.randint(0, 12, (n,))
    r = torch.rand(n) * 4 - 1
    done = (torch.rand(n) < 0.05).float()
    print(f"torch {torch.__version__}, {args.net} net, {args.channels} "
          f"channels, batch {n}, median of {args.runs} runs")
    for threads in args.threads:
        torch.set_num_threads(threads)
        q = Learner(False, args.net, args.channels)
        p = Learner(True, args.net, args.channels)
        with torch.no_grad():
            f1 = median_ms(args.runs * 20, lambda: q.online(s[:1]))
            fn = median_ms(args.runs, lambda: q.online(s))
        qs = median_ms(args.runs, lambda: q.step(s, a, r, s2, done))
        ps = median_ms(args.runs, lambda: p.step(s, a, r, s2, done))
        qp = median_ms(args.runs, lambda: (q.step(s, a, r, s2, done),
                                           p.step(s, a, r, s2, done)))
        for kind, k in (("wall", 0), ("cpu ", 1)):
            if k == 1 and threads != 1:
                continue
            print(f"threads={threads} {kind}  forward b1 {f1[k]:.3f} ms  "
                  f"forward b{n} {fn[k]:.2f} ms  Q step {qs[k]:.2f} ms  "
                  f"P step {ps[k]:.2f} ms  Q+P step {qp[k]:.2f} ms")


if __name__ == "__main__":
    main()
