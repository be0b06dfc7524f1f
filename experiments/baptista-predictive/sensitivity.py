#!/usr/bin/env python3
"""The sensitivity tables of this folder's README, measured.

    cargo build --release -p forcectl-cli
    python3 experiments/baptista-predictive/sensitivity.py   # prints Markdown

Runs `forcectl run ... --json` (the binary in $FORCECTL, default
target/release/forcectl) on icft.toml and mpa.toml with `--set` overrides:
the sensor's reading (the normal force, as the paper's simulation, or the
whole contact force, as a real sensor), the IMC filter's cut-off, the
friction coefficient and the fuzzy scaling machine. Each cell is the force
error scored on the simulator's true normal force, ‖e_f‖ / max |e_f| in N.
Nothing but the Python standard library.
"""

import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FORCECTL = os.environ.get("FORCECTL", os.path.join(ROOT, "target", "release", "forcectl"))
READINGS = [("normal", "reads f_n (paper)"), ("wrench", "reads the whole force (real sensor)")]


def run(path, sets):
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [FORCECTL, "run", path, "-q", "--json", "-o", os.path.join(tmp, "run.mcap")]
        for s in sets:
            cmd += ["--set", s]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"{' '.join(cmd)}: exit {out.returncode}: {out.stderr.strip()}")
        return json.loads(out.stdout)


def without_scaling(path):
    """mpa.toml without its [controller.mpa.scaling] table (γ = 1)."""
    text = open(path).read()
    head = text[: text.index("[controller.mpa.scaling]")]
    f = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False, dir=HERE)
    f.write(head)
    f.close()
    return f.name


def cell(m):
    return f"{m['force_error_norm']:.3f} / {m['force_error_max']:.4f}"


def table(title, rows):
    print(f"\n{title}\n")
    print("| variant | " + " | ".join(label for _, label in READINGS) + " |")
    print("|---|" + "---|" * len(READINGS))
    for label, path, sets in rows:
        cells = [cell(run(path, sets + [f"sensor.reports={r}"])) for r, _ in READINGS]
        print(f"| {label} | " + " | ".join(cells) + " |")


def main():
    icft = os.path.join(HERE, "icft.toml")
    mpa = os.path.join(HERE, "mpa.toml")
    noscale = without_scaling(mpa)
    try:
        table(
            "Table 1 and the two readings (‖e_f‖ / max |e_f|, N; Table 1: ICFT 60.426 / 4.420, MPA 0.8021 / 0.064)",
            [("ICFT (`icft.toml`)", icft, []), ("MPA (`mpa.toml`: no IMC filter)", mpa, [])],
        )
        table(
            "MPA, IMC filter cut-off (first order on e_m, eq. 19)",
            [("none (`mpa.toml`)", mpa, [])]
            + [(f"{fc} Hz", mpa, [f"controller.mpa.imc_cutoff={fc}"]) for fc in (499, 200, 100, 50, 20)],
        )
        table(
            "MPA, friction coefficient μ of eq. (4) (the paper: 0.2)",
            [(f"μ = {mu}", mpa, [f"environment.friction.mu={mu}"]) for mu in (0.0, 0.2, 0.5, 1.0)],
        )
        table(
            "MPA, fuzzy scaling machine",
            [
                ("on (`mpa.toml`)", mpa, []),
                ("off (γ = 1)", noscale, []),
                ("on, IMC 20 Hz", mpa, ["controller.mpa.imc_cutoff=20"]),
                ("off, IMC 20 Hz", noscale, ["controller.mpa.imc_cutoff=20"]),
            ],
        )
    finally:
        os.unlink(noscale)


if __name__ == "__main__":
    main()
