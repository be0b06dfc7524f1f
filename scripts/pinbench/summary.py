#!/usr/bin/env python3
"""Summary of scripts/pinbench/run.sh's rounds (standard library only).

    summary.py --collect target/criterion/dynamics   print RESULT lines of forcectl's last criterion run
    summary.py results.txt                           the table: median over rounds, fastest batch/sample
"""
import json
import pathlib
import re
import statistics
import sys

# forcectl's benchmark beside Pinocchio's: the full mass matrix against
# crba plus the copy of its upper triangle, forward dynamics against ABA
PAIRS = [("rnea", "rnea"), ("crba", "crba_full"), ("fd", "aba")]
ROBOTS = ["panda", "ur5"]


def collect(folder):
    for robot in ROBOTS:
        for algo, _ in PAIRS:
            d = pathlib.Path(folder) / f"{algo}_{robot}" / "new"
            try:
                est = json.loads((d / "estimates.json").read_text())
                sample = json.loads((d / "sample.json").read_text())
            except OSError:
                continue
            median = est["median"]["point_estimate"]
            fastest = min(t / n for t, n in zip(sample["times"], sample["iters"]))
            print(f"RESULT robot={robot} algo=forcectl_{algo} median_ns={median:.1f} min_ns={fastest:.1f}")


def table(path):
    med, low = {}, {}
    for line in open(path):
        m = re.match(r"RESULT robot=(\S+) algo=(\S+) median_ns=([\d.]+) min_ns=([\d.]+)", line)
        if m:
            key = (m[1], m[2])
            med.setdefault(key, []).append(float(m[3]))
            low[key] = min(low.get(key, float("inf")), float(m[4]))
    print("ns per call: median over rounds of each round's median (fastest batch or sample); ratio forcectl/Pinocchio")
    print(f"{'robot':<7}{'algorithm':<16}{'forcectl':>20}{'Pinocchio':>20}{'ratio':>14}")
    for robot in ROBOTS:
        for ours, theirs in PAIRS:
            f, p = (robot, f"forcectl_{ours}"), (robot, theirs)
            if p not in med:
                continue
            pm = statistics.median(med[p])
            pcol = f"{pm:.0f} ({low[p]:.0f})"
            if f in med:
                fm = statistics.median(med[f])
                fcol = f"{fm:.0f} ({low[f]:.0f})"
                ratio = f"{fm / pm:.2f} ({low[f] / low[p]:.2f})"
            else:
                fcol, ratio = "-", "-"
            print(f"{robot:<7}{ours + '/' + theirs:<16}{fcol:>20}{pcol:>20}{ratio:>14}")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--collect":
        collect(sys.argv[2])
    elif len(sys.argv) == 2:
        table(sys.argv[1])
    else:
        sys.exit(__doc__)
