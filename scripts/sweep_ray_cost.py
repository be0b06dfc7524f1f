"""What a Ray task costs beside a run (README, "Sweeps from Python"):
an empty task's round trip, a batch of B runs as one task, the same runs
locally in-process. Needs ray and the forcectl wheel in the environment.
    python scripts/sweep_ray_cost.py [RUNS] [BATCH]
"""
import pathlib
import sys
import time

import ray

import forcectl

ROOT = pathlib.Path(__file__).resolve().parents[1]
ICFT = str(ROOT / "experiments" / "baptista-predictive" / "icft.toml")
n = int(sys.argv[1]) if len(sys.argv) > 1 else 40
batch = int(sys.argv[2]) if len(sys.argv) > 2 else 10
grid = {"controller.impedance.stiffness[0]": f"100:1000:{n // 4}", "environment.offset": "-0.002:0.002:4"}

t = time.perf_counter()
ray.init(include_dashboard=False, log_to_driver=False)
print(f"ray.init (local): {time.perf_counter() - t:.2f} s")


@ray.remote
def noop(x):
    return x


ray.get(noop.remote(0))  # a worker up
t = time.perf_counter()
ray.get([noop.remote(i) for i in range(200)])
print(f"empty task round trip: {(time.perf_counter() - t) / 200 * 1e3:.2f} ms per task (200 tasks)")

t = time.perf_counter()
forcectl.sweep(ICFT, grid=grid, jobs=1)
local1 = time.perf_counter() - t
t = time.perf_counter()
forcectl.sweep(ICFT, grid=grid)
local = time.perf_counter() - t
forcectl.sweep(ICFT, grid=grid, backend="ray", batch=batch)  # workers import forcectl once
t = time.perf_counter()
forcectl.sweep(ICFT, grid=grid, backend="ray", batch=batch)
remote = time.perf_counter() - t
print(f"{n} runs: local 1 job {local1:.2f} s ({local1 / n * 1e3:.1f} ms/run), local all cores {local:.2f} s, "
      f"ray (batches of {batch}) {remote:.2f} s ({remote / n * 1e3:.1f} ms/run)")
ray.shutdown()
