"""forcectl.sweep: the table of the Rust engine, the same from Ray as locally,
and maps whose cells are single runs."""

import math
import pathlib

import pytest

import forcectl

ROOT = pathlib.Path(__file__).resolve().parents[3]
ICFT = ROOT / "experiments" / "baptista-predictive" / "icft.toml"
SHORT = {"run.duration": 0.2}
GRID = {"controller.impedance.stiffness[0]": "150:450:2", "environment.offset": [-0.001, 0.0005]}


def columns(t):
    """A table as a dict of lists, whether pandas made it a DataFrame or not."""
    if isinstance(t, dict):
        return t
    return {c: [None if (isinstance(v, float) and math.isnan(v) and c in ("reason", "stopped", "log")) else v
                for v in t[c].tolist()] for c in t.columns}


def same_runs(a, b):
    """Equal tables but for the wall time, to the bit (floats compared by their bits)."""
    a, b = columns(a), columns(b)
    assert list(a) == list(b)
    for c in a:
        if c == "wall_s":
            continue
        for x, y in zip(a[c], b[c]):
            if isinstance(x, float) and isinstance(y, float):
                assert x.hex() == y.hex() or (math.isnan(x) and math.isnan(y)), (c, x, y)
            else:
                assert x == y, (c, x, y)


def test_a_grid_table_row_per_run_equal_to_single_runs():
    t = columns(forcectl.sweep(str(ICFT), grid=GRID, overrides=SHORT, jobs=2))
    assert t["run"] == [0, 1, 2, 3]
    assert t["controller.impedance.stiffness[0]"] == [150, 150, 450, 450]
    assert t["environment.offset"] == [-0.001, 0.0005, -0.001, 0.0005]
    assert t["status"] == ["done"] * 4 and t["exit_code"] == [0] * 4
    for i in range(4):
        r = forcectl.run(str(ICFT), overrides={
            **SHORT,
            "controller.impedance.stiffness[0]": t["controller.impedance.stiffness[0]"][i],
            "environment.offset": t["environment.offset"][i],
        })
        for k in ("force_error_norm", "force_error_max", "position_error_norm", "contact_lost_s"):
            assert t[k][i].hex() == float(r.metrics[k]).hex(), (i, k)
        assert t["steps"][i] == r.metrics["steps"]


def test_samples_are_seeded():
    kw = dict(sample={"controller.pd.kd": "uniform:300:700"}, samples=3, overrides=SHORT)
    a = forcectl.sweep(str(ICFT), seed=5, **kw)
    same_runs(a, forcectl.sweep(str(ICFT), seed=5, jobs=1, **kw))
    assert columns(a)["controller.pd.kd"] != columns(forcectl.sweep(str(ICFT), seed=6, **kw))["controller.pd.kd"]


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match=r"--grid k=1:2:0: N `0` is not a count"):
        forcectl.sweep(str(ICFT), grid={"k": "1:2:0"})
    with pytest.raises(ValueError, match=r"unknown field `kdd`.*the sweep's first run|unknown field `kdd`"):
        forcectl.sweep(str(ICFT), grid={"controller.pd.kdd": [1, 2]}, overrides=SHORT)
    with pytest.raises(ValueError, match="samples=N"):
        forcectl.sweep(str(ICFT), sample={"controller.pd.kd": "uniform:1:2"})
    with pytest.raises(ValueError, match="backend='spark'"):
        forcectl.sweep(str(ICFT), grid={"controller.pd.kd": [1]}, backend="spark")


def test_a_map_is_the_single_runs_at_its_cells():
    grid = {"environment.stiffness": "1e3:1e6:2:log", "controller.impedance.stiffness[0]": [100, 2000]}
    m = forcectl.sweep_map(str(ICFT), "environment.stiffness", "controller.impedance.stiffness[0]", grid,
                           metric="force_error_max", overrides=SHORT)
    assert m["x"] == [1000.0, 1000000.0] and m["y"] == [100, 2000]
    for iy, ky in enumerate(m["y"]):
        for ix, kx in enumerate(m["x"]):
            r = forcectl.run(str(ICFT), overrides={**SHORT, "environment.stiffness": kx,
                                                    "controller.impedance.stiffness[0]": ky})
            assert float(m["values"][iy][ix]).hex() == float(r.metrics["force_error_max"]).hex()
    s = forcectl.sweep_map(str(ICFT), "environment.stiffness", "controller.impedance.stiffness[0]", grid,
                           overrides=SHORT)
    assert all(v in ("stable", "contact lost", "stopped", "failed") for row in s["values"] for v in row)


def test_ray_gives_the_local_table():
    try:
        import ray
    except ImportError:
        pytest.skip("ray is not installed, so the Ray backend is not tested: "
                    "scripts/test.sh installs it (pip install 'ray>=2.40' pandas)")
    kw = dict(grid=GRID, overrides=SHORT)
    local = forcectl.sweep(str(ICFT), **kw)
    try:
        remote = forcectl.sweep(str(ICFT), backend="ray", batch=3, **kw)
        same_runs(local, remote)
        kw = dict(sample={"controller.pd.kd": "uniform:300:700", "environment.stiffness": "loguniform:1e3:1e5"},
                  samples=5, seed=11, overrides=SHORT)
        same_runs(forcectl.sweep(str(ICFT), **kw), forcectl.sweep(str(ICFT), backend="ray", batch=2, **kw))
    finally:
        ray.shutdown()
