"""forcectl.mpa.ForceMpa: branch-and-bound against exhaustive search from Python."""

import random

import pytest

from forcectl.mpa import ForceMpa


def test_defaults_are_the_papers():
    p = ForceMpa().params
    assert p["horizon"] == 2 and p["control_horizon"] == 2
    assert p["alternatives"] == [-0.05, 0.0, 0.05]
    assert (p["m_d"], p["k_d"], p["k_e"], p["rho_e"], p["x_e"]) == (2.5, 250.0, 1000.0, 45.0, 0.5)


def test_bnb_equals_exhaustive_on_random_problems():
    rng = random.Random(7)
    for _ in range(300):
        h_p = rng.randint(1, 5)
        h_c = rng.randint(1, h_p)
        m = rng.randint(3, 9)
        alts = [rng.uniform(-0.05, 0.05) for _ in range(m)]
        kw = dict(horizon=h_p, control_horizon=h_c, alternatives=alts, period=rng.uniform(1e-3, 1e-2),
                  k_e=rng.uniform(200, 4000), xv_bounds=[0.3, 0.8])
        if rng.random() < 0.5:
            kw["rate_max"] = rng.uniform(0.01, 0.06)
        mpa = ForceMpa(**kw)
        state = {"x": rng.uniform(0.49, 0.52), "xdot": rng.uniform(-0.2, 0.2),
                 "xv_prev": rng.uniform(0.45, 0.6), "f_ref": [rng.uniform(0, 30) for _ in range(h_p)]}
        a = mpa.solve(state, method="bnb")
        b = mpa.solve(state, method="exhaustive")
        assert a["status"] == b["status"]
        if b["status"] == "optimal":
            assert a["cost"] == b["cost"]
            assert mpa.cost(state, a["sequence"]) == a["cost"]
            assert len(a["sequence"]) == h_c


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="unknown field `horizn`"):
        ForceMpa(horizn=3)
    with pytest.raises(ValueError, match="`control_horizon` must be between 1 and `horizon`"):
        ForceMpa(horizon=2, control_horizon=3)
    mpa = ForceMpa()
    with pytest.raises(ValueError, match="missing field `xdot`"):
        mpa.solve({"x": 0.5, "xv_prev": 0.5, "f_ref": [1.0, 1.0]})
    with pytest.raises(ValueError, match="`f_ref` needs `horizon` = 2"):
        mpa.solve({"x": 0.5, "xdot": 0.0, "xv_prev": 0.5, "f_ref": [1.0]})
    with pytest.raises(ValueError, match="method must be"):
        mpa.solve({"x": 0.5, "xdot": 0.0, "xv_prev": 0.5, "f_ref": [1.0, 1.0]}, method="simplex")
