#!/usr/bin/python3
"""Clang's thread-safety analysis over the code that holds mutexes.

Usage: check_thread_safety.py BUILD_DIR [--clang CLANG] [--jobs N]

Reads BUILD_DIR/compile_commands.json (the g++ build's), picks every
translation unit of the tree that locks (it or its own header names Mutex,
MutexLock, CondVar or XG_GUARDED_BY, from common/mutex.h, reached directly
or through the tree's headers), and compiles each with CLANG (default clang++-14) -fsyntax-only
-Wthread-safety -Werror=thread-safety. Then it compiles
tests/thread_safety/unguarded_access.cc, which reads a guarded field without
its lock, and requires the analysis to refuse it (so a silent pass cannot
mean the analysis was off). Prints one line per unit and a summary.
Exit status: 0 clean, 1 a finding (or the bad sample passed), 2 bad usage.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shlex
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
LOCKS = re.compile(r"\b(Mutex|MutexLock|CondVar|XG_GUARDED_BY)\b")
FLAGS = ["-fsyntax-only", "-Wthread-safety", "-Werror=thread-safety",
         "-Wno-unknown-warning-option"]


def includes(path):
    try:
        with open(path, errors="replace") as f:
            return INCLUDE.findall(f.read())
    except OSError:
        return []


def uses_mutex(path, memo):
    """Whether `path` includes common/mutex.h through the tree's headers."""
    if path in memo:
        return memo[path]
    memo[path] = False  # cycles
    found = False
    for inc in includes(path):
        if inc == "common/mutex.h":
            found = True
            break
        header = os.path.join(ROOT, inc)
        if os.path.isfile(header) and uses_mutex(header, memo):
            found = True
            break
    memo[path] = found
    return found


def locks(path):
    """Whether the unit or its own header declares or takes a lock."""
    for p in (path, os.path.splitext(path)[0] + ".h"):
        try:
            with open(p, errors="replace") as f:
                if LOCKS.search(f.read()):
                    return True
        except OSError:
            pass
    return False


def clang_args(entry, clang, source):
    args = entry.get("arguments") or shlex.split(entry["command"])
    out = [clang]
    skip = False
    for a in args[1:]:
        if skip:
            skip = False
            continue
        if a == "-o":
            skip = True
            continue
        if a in ("-c", entry["file"]):
            continue
        out.append(a)
    return out + FLAGS + [source]


def run(args, cwd):
    p = subprocess.run(args, cwd=cwd, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("build_dir")
    parser.add_argument("--clang", default="clang++-14")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = parser.parse_args()
    db_path = os.path.join(a.build_dir, "compile_commands.json")
    try:
        db = json.load(open(db_path))
    except (OSError, ValueError) as e:
        print(f"check_thread_safety: cannot read {db_path}: {e}",
              file=sys.stderr)
        return 2
    memo = {}
    units = []
    seen = set()
    for entry in db:
        f = os.path.realpath(os.path.join(entry["directory"], entry["file"]))
        if not f.startswith(ROOT + os.sep) or f in seen:
            continue
        if os.path.realpath(a.build_dir) in f or not uses_mutex(f, memo):
            continue
        if not locks(f):
            continue
        seen.add(f)
        units.append((f, entry))
    if not units:
        print("check_thread_safety: no translation unit uses common/mutex.h",
              file=sys.stderr)
        return 1

    failures = 0
    with concurrent.futures.ThreadPoolExecutor(max(1, a.jobs)) as pool:
        jobs = {pool.submit(run, clang_args(e, a.clang, f), e["directory"]): f
                for f, e in units}
        for job in concurrent.futures.as_completed(jobs):
            code, text = job.result()
            name = os.path.relpath(jobs[job], ROOT)
            print(f"{'ok  ' if code == 0 else 'FAIL'} {name}")
            if code != 0:
                failures += 1
                print(text)

    # The analysis must refuse the known-bad sample.
    bad = os.path.join(ROOT, "tests/thread_safety/unguarded_access.cc")
    f, e = units[0]
    code, text = run(clang_args(e, a.clang, bad), e["directory"])
    caught = code != 0 and "requires holding mutex" in text
    print(f"{'ok  ' if caught else 'FAIL'} "
          f"{os.path.relpath(bad, ROOT)} refused by the analysis")
    if not caught:
        failures += 1
        print(text)
    print(f"thread-safety analysis: {len(units)} units, {failures} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
