#!/usr/bin/env python3
"""Criterion medians of two builds of the benches, in interleaved rounds.

    scripts/benchcmp.py BEFORE_CHECKOUT AFTER_CHECKOUT BENCH [REGEX] [--rounds N]

Each checkout must have its bench binaries built in its own target directory
(`cargo bench -p forcectl --no-run` there): two checkouts sharing one target
directory give binaries of the same name, and cargo may take one for the
other. BENCH is the bench target (`mpa`, `fuzzy`, `dynamics`, `control`),
REGEX criterion's filter (default: all). Every round runs the before binary,
then the after one, each benchmark 1 s warm-up and 3 s measurement, and reads
the median of each from `target/criterion/**/new/estimates.json`. Prints, per
benchmark, every round's median (ns) and the ratio after / before of their
sums. Not part of the test run.
"""
import argparse
import glob
import json
import os
import subprocess
import sys


def newest_binary(root, bench):
    found = [
        p
        for p in glob.glob(os.path.join(root, "target", "release", "deps", f"{bench}-*"))
        if os.access(p, os.X_OK) and not p.endswith(".d")
    ]
    if not found:
        sys.exit(f"no bench binary {bench}-* in {root}/target/release/deps: build it there first")
    return max(found, key=os.path.getmtime)


def run_round(root, binary, regex):
    """Runs one round; returns {benchmark id: median ns} of the estimates it wrote."""
    crit = os.path.join(root, "target", "criterion")
    started = {f: os.path.getmtime(f) for f in glob.glob(f"{crit}/**/new/estimates.json", recursive=True)}
    cmd = [binary, "--bench", regex, "--warm-up-time", "1", "--measurement-time", "3", "--noplot"]
    done = subprocess.run(cmd, cwd=root, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
    out = {}
    for f in glob.glob(f"{crit}/**/new/estimates.json", recursive=True):
        if f in started and os.path.getmtime(f) <= started[f]:
            continue
        bid = os.path.relpath(os.path.dirname(os.path.dirname(f)), crit)
        with open(f) as fh:
            out[bid] = json.load(fh)["median"]["point_estimate"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("bench")
    ap.add_argument("regex", nargs="?", default=".")
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    roots = {"before": os.path.abspath(a.before), "after": os.path.abspath(a.after)}
    binaries = {k: newest_binary(r, a.bench) for k, r in roots.items()}
    res = {}
    for _ in range(a.rounds):
        for k in ("before", "after"):
            for bid, med in run_round(roots[k], binaries[k], a.regex).items():
                res.setdefault(bid, {}).setdefault(k, []).append(med)
    with open("/proc/loadavg") as f:
        print("# load", " ".join(f.read().split()[:3]))
    for bid in sorted(res):
        b, f = res[bid].get("before", []), res[bid].get("after", [])
        if b and f:
            fmt = lambda xs: " / ".join(f"{x:.0f}" for x in xs)
            print(f"{bid}: before {fmt(b)}  after {fmt(f)}  ratio {sum(f) / len(f) / (sum(b) / len(b)):.2f}")


if __name__ == "__main__":
    main()
