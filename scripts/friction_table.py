#!/usr/bin/env python3
"""Tangential-force oscillation of the PA10 polishing run, per material and μ.

    cargo build --release -p forcectl-cli
    .venv/bin/python scripts/friction_table.py        # needs the `mcap` package

Runs experiments/llama-pa10/pa10_polish.toml (50 N on the slab; the tool
stands still until 1.2 s, then slides 10 cm) on every material preset with
friction coefficient μ in {0.2, 0.5, 1.0, 1.5}, and prints, for standing
(0.9-1.2 s) and sliding (1.5-3.0 s), the largest change of the true
tangential force from one control period to the next (N): a smooth contact
changes by millinewtons, a friction law the integrator cannot hold flips sign
every period with growing amplitude. A run the supervisor stopped before a
window shows "stopped t = ...". Each cell is the default (regularised)
friction model, then `environment.friction.model = "bristle"`.
"""

import json
import os
import subprocess
import sys
import tempfile

from mcap.reader import make_reader

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FORCECTL = os.environ.get("FORCECTL", os.path.join(ROOT, "target", "release", "forcectl"))
EXPERIMENT = os.path.join(ROOT, "experiments", "llama-pa10", "pa10_polish.toml")
MATERIALS = ["sponge", "polystyrene", "rubber", "wood", "glass", "steel", "aluminium"]
MUS = [0.2, 0.5, 1.0, 1.5]
WINDOWS = {"standing": (0.9, 1.2), "sliding": (1.5, 3.0)}


MODELS = ["regularised", "bristle"]


def run(material, mu, model, tmp):
    log = os.path.join(tmp, f"{material}_{mu}_{model}.mcap")
    cmd = [FORCECTL, "run", EXPERIMENT, "-q", "--json", "-o", log,
           "--set", f'environment.material="{material}"',
           "--set", f"environment.friction.mu={mu}",
           "--set", f'environment.friction.model="{model}"']
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode not in (0, 3):
        sys.exit(f"{' '.join(cmd)}: exit {out.returncode}: {out.stderr.strip()}")
    metrics = json.loads(out.stdout)
    ft = []
    with open(log, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/sim/contact"]):
            m = json.loads(message.data)
            ft.append((m["t"], m["tangential_force"]))
    return metrics, ft


def oscillation(ft, window, stopped_at):
    lo, hi = window
    if stopped_at is not None and stopped_at < hi:
        return f"stopped t = {stopped_at:.2f} s"
    d = [abs(b[1] - a[1]) for a, b in zip(ft, ft[1:]) if lo <= b[0] < hi]
    return f"{max(d):.3g}" if d else "-"


def main():
    print("| material | μ | standing: max Δf_t per period [N], regularised / bristle | sliding [N] | stopped |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for material in MATERIALS:
            for mu in MUS:
                cells, stops = [[], []], []
                for model in MODELS:
                    metrics, ft = run(material, mu, model, tmp)
                    stopped = metrics.get("stopped")
                    at = None
                    if stopped and " at t = " in stopped:
                        at = float(stopped.split(" at t = ")[1].split()[0])
                    for i, w in enumerate(WINDOWS.values()):
                        cells[i].append(oscillation(ft, w, at))
                    stops.append(stopped or "-")
                stop = stops[0] if stops[0] == stops[1] else " / ".join(stops)
                print(f"| {material} | {mu} | {' / '.join(cells[0])} | {' / '.join(cells[1])} | {stop} |")


if __name__ == "__main__":
    main()
