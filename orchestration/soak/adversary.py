#!/usr/bin/python3
"""A steady adversarial client for orchestration/soak.sh.

Sends malformed frames to the cluster's servers at a bounded rate for a
bounded time: random bytes, and the committed fuzz seeds (valid envelopes)
with bytes flipped, cut short or extended. Replies are read and discarded
so none pile up. Only loopback endpoints are accepted. Prints one summary
line at the end: frames sent and replies received per endpoint.

Usage: adversary.py --seconds S --rate R --corpus DIR... ENDPOINT...
"""
import argparse
import os
import random
import sys
import time

import zmq


def load_corpus(dirs):
    seeds = []
    for d in dirs:
        for name in sorted(os.listdir(d)):
            path = os.path.join(d, name)
            if os.path.isfile(path) and os.path.getsize(path) <= 1 << 20:
                with open(path, "rb") as f:
                    seeds.append(f.read())
    return seeds


def mutate(rng, seeds):
    kind = rng.randrange(4)
    if kind == 0 or not seeds:
        return bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 512)))
    data = bytearray(rng.choice(seeds))
    if kind == 1 and data:  # flip a few bytes
        for _ in range(rng.randrange(1, 9)):
            data[rng.randrange(len(data))] = rng.getrandbits(8)
    elif kind == 2 and data:  # cut short
        del data[rng.randrange(len(data)):]
    else:  # extend with garbage
        data += bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 256)))
    return bytes(data)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--rate", type=float, default=20.0,
                        help="frames per second, all endpoints together")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--corpus", action="append", default=[])
    parser.add_argument("endpoints", nargs="+")
    args = parser.parse_args()
    for ep in args.endpoints:
        if not ep.startswith("tcp://127.0.0.1:"):
            sys.exit("adversary.py: only tcp://127.0.0.1 endpoints: " + ep)
    if args.rate <= 0 or args.rate > 1000 or args.seconds <= 0:
        sys.exit("adversary.py: --rate in (0, 1000], --seconds > 0")
    rng = random.Random(args.seed)
    seeds = load_corpus(args.corpus)
    context = zmq.Context()
    sockets = []
    for ep in args.endpoints:
        s = context.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.SNDHWM, 100)
        s.setsockopt(zmq.RCVHWM, 100)
        s.connect(ep)
        sockets.append(s)
    sent = [0] * len(sockets)
    replies = [0] * len(sockets)
    poller = zmq.Poller()
    for s in sockets:
        poller.register(s, zmq.POLLIN)
    end = time.monotonic() + args.seconds
    period = 1.0 / args.rate
    next_send = time.monotonic()
    while time.monotonic() < end:
        now = time.monotonic()
        if now >= next_send:
            i = rng.randrange(len(sockets))
            try:
                sockets[i].send(mutate(rng, seeds), zmq.NOBLOCK)
                sent[i] += 1
            except zmq.Again:
                pass  # the server is away: its queue is full
            next_send += period
        timeout_ms = max(0, int((next_send - time.monotonic()) * 1000))
        for s, _ in poller.poll(timeout_ms):
            while True:
                try:
                    s.recv_multipart(zmq.NOBLOCK)
                    replies[sockets.index(s)] += 1
                except zmq.Again:
                    break
    context.destroy(linger=0)
    print("adversary: " + ", ".join(
        "%s sent %d replies %d" % (ep, n, r)
        for ep, n, r in zip(args.endpoints, sent, replies)))


if __name__ == "__main__":
    main()
