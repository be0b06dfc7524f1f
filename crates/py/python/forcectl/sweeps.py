"""Parameter sweeps from Python: the engine of `forcectl sweep`, locally or on Ray.

    >>> import forcectl
    >>> t = forcectl.sweep("experiments/baptista-predictive/icft.toml",
    ...                    grid={"controller.impedance.stiffness[0]": "100:400:4",
    ...                          "environment.stiffness": "1e3:1e7:5:log"})
    >>> t[["environment.stiffness", "force_error_norm", "status"]]

`sweep(experiment, grid=None, sample=None, samples=None, seed=0, overrides=None,
jobs=None, logs=None, backend="local", batch=None, address=None)` returns a
table: a pandas DataFrame when pandas is importable, else a dict of columns
(lists). One row per run, in the plan's order: `run` (its index), the swept keys,
`status` (done / stopped / invalid / failed), `exit_code` (what `forcectl run`
would exit with), `reason`, `wall_s`, every metric, and `log` with `logs=DIR`.

- `grid`: {key: [values] or "START:STOP:N" / "START:STOP:N:log" / "a,b,c"};
  several keys: their product, the first key slowest. A key is a `--set` key;
  `key[i]` sets element i of an array.
- `sample`: {key: "uniform:A:B" | "loguniform:A:B" | "normal:MEAN:STD" |
  "randint:A:B" | "choice:a,b,c"}, with `samples=N` runs drawn with `seed`
  (the same seed gives the same runs, on any backend and any number of jobs).
- `overrides`: {key: value} applied to every run (as `--set`).
- `backend="local"`: the runs on `jobs` threads (default: one per core) inside
  this process (Rust, rayon, the GIL released).
- `backend="ray"`: batches of `batch` runs (default: about four batches per
  CPU of the cluster) as Ray tasks, each calling the same Rust engine on one
  core. With Ray not yet initialised, `ray.init(address=address)`: no address
  starts a local Ray; `address="auto"` or `"ray://head:10001"` joins a
  cluster. Every worker needs forcectl installed (the same wheel), and the
  files the experiment names (URDF, fuzzy files) at the same paths; the
  experiment's own text is sent with each task.

`sweep_map(experiment, x, y, grid=..., metric="status", lost_after=0.5, ...)`
runs a grid over `x` × `y` and returns the map `forcectl sweep --map` draws:
{"x_key", "y_key", "x", "y", "values" (ny × nx: a metric's value, or for
`metric="status"` one of "stable", "contact lost", "stopped", "failed"),
"run" (ny × nx plan indices), "table"}.
"""

from __future__ import annotations

import os
import pathlib

from . import _forcectl

__all__ = ["sweep", "sweep_map", "verdict"]


def _read(experiment):
    path = pathlib.Path(experiment)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"{path}: cannot read experiment: {e}") from None
    return text, str(path)


def _run_batch(text, file, plan, overrides, indices, logs):
    """One Ray task: some of the plan's runs, one after another, on one core."""
    from . import _forcectl as engine

    return engine._sweep_run(text, file, plan, overrides, indices, 1, logs, False)


def _merge(parts):
    """Batches' rows into one table (columns: the union, in order of appearance)."""
    columns = []
    for p in parts:
        for c in p["columns"]:
            if c not in columns:
                columns.append(c)
    data = {c: [] for c in columns}
    for p in parts:
        at = {c: i for i, c in enumerate(p["columns"])}
        for row in p["rows"]:
            for c in columns:
                data[c].append(row[at[c]] if c in at else None)
    return data


def _frame(data):
    try:
        import pandas as pd
    except ImportError:
        return data
    return pd.DataFrame(data)


def _ray_runs(text, file, plan, overrides, logs, batch, address):
    import ray

    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    n = len(plan["points"])
    if batch is None:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        batch = max(1, -(-n // (4 * cpus)))
    task = ray.remote(num_cpus=1)(_run_batch)
    plan_ref = ray.put(plan)
    refs = [
        task.remote(text, file, plan_ref, overrides, list(range(i, min(i + batch, n))), logs)
        for i in range(0, n, batch)
    ]
    return ray.get(refs)


def sweep(
    experiment,
    grid=None,
    sample=None,
    samples=None,
    seed=0,
    overrides=None,
    jobs=None,
    logs=None,
    backend="local",
    batch=None,
    address=None,
):
    """The experiment over a grid or a seeded sample of overrides: a table, one row per run."""
    text, file = _read(experiment)
    plan = _forcectl._sweep_plan(grid, sample, samples, seed)
    logs = None if logs is None else os.fspath(logs)
    if backend == "local":
        part = _forcectl._sweep_run(text, file, plan, overrides, None, int(jobs or 0), logs, True)
        parts = [part]
    elif backend == "ray":
        # bad input raises here, before any task is sent
        _forcectl._sweep_run(text, file, plan, overrides, [], 1, None, True)
        parts = _ray_runs(text, file, plan, overrides, logs, batch, address)
    else:
        raise ValueError(f"backend={backend!r}: expected 'local' or 'ray'")
    return _frame(_merge(parts))


def verdict(status, contact_lost_s, lost_after=0.5):
    """A run's outcome on a status map (as `forcectl sweep --map ... --metric status`)."""
    if status == "stopped":
        return "stopped"
    if status == "done":
        return "contact lost" if contact_lost_s is not None and contact_lost_s > lost_after else "stable"
    return "failed"


def sweep_map(experiment, x, y, grid, metric="status", lost_after=0.5, **kwargs):
    """The grid of `forcectl sweep --map X Y --metric M` as data (see the module's doc)."""
    if set(grid) != {x, y}:
        raise ValueError(f"sweep_map: grid= must sweep exactly {x!r} and {y!r}; fix the others with overrides=")
    table = sweep(experiment, grid=grid, **kwargs)
    data = table if isinstance(table, dict) else {c: list(table[c]) for c in table.columns}
    plan = _forcectl._sweep_plan(grid)
    cells = _forcectl._map_cells(plan, x, y)
    at = {r: i for i, r in enumerate(data["run"])}
    axes = {a[0]: a[1] for a in plan["grid"]}

    def value(run):
        i = at.get(run)
        if i is None:
            return "failed" if metric == "status" else float("nan")
        if metric == "status":
            return verdict(data["status"][i], data.get("contact_lost_s", [None] * len(at))[i], lost_after)
        if metric not in data:
            raise ValueError(f"metric={metric!r}: no run has this metric; the table's columns name them")
        v = data[metric][i]
        return float("nan") if v is None else v

    values = [[value(r) for r in row] for row in cells]
    try:
        import numpy as np

        if metric != "status":
            values = np.array(values, dtype=float)
    except ImportError:
        pass
    return {
        "x_key": x,
        "y_key": y,
        "x": [_forcectl_value(v) for v in axes[x]],
        "y": [_forcectl_value(v) for v in axes[y]],
        "values": values,
        "run": cells,
        "table": table,
    }


def _forcectl_value(text):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text.strip('"')
