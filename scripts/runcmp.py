#!/usr/bin/env python3
"""Whole-run wall times of several `forcectl` binaries, in interleaved rounds.

    scripts/runcmp.py EXPERIMENT RUNS BIN [BIN ...] [--new-file] [-- EXTRA ARGS]

Runs `BIN run EXPERIMENT -q -o LOG` RUNS times for every BIN, one run of each
in turn, and prints each binary's median and fastest wall time (ms). By
default every run writes over the same log (as a user's re-runs do; on ext4
the truncation of the previous run's log then costs about a millisecond);
`--new-file` writes a new file each run instead. Arguments after `--` go to
every run (e.g. `-- --compression lz4`). Not part of the test run: how the
README's whole-run figures were taken.
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time


def main(argv):
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    new_file = "--new-file" in argv
    argv = [a for a in argv if a != "--new-file"]
    if len(argv) < 3:
        sys.exit(__doc__)
    experiment, runs, bins = argv[0], int(argv[1]), argv[2:]
    times = {b: [] for b in bins}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            for k, b in enumerate(bins):
                log = os.path.join(tmp, f"run-{i}-{k}.mcap" if new_file else "run.mcap")
                start = time.perf_counter()
                subprocess.run([b, "run", experiment, "-q", "-o", log, *extra],
                               stdout=subprocess.DEVNULL, check=True)
                times[b].append((time.perf_counter() - start) * 1e3)
                if new_file:
                    os.unlink(log)
    with open("/proc/loadavg") as f:
        print("# load", " ".join(f.read().split()[:3]))
    for b in bins:
        t = times[b]
        print(f"{b}: median {statistics.median(t):.1f} ms, fastest {min(t):.1f} ms ({len(t)} runs)")


if __name__ == "__main__":
    main(sys.argv[1:])
