"""forcectl.fuzzy.System from Python: loaders, eval / eval_many conversions,
fired(), names and errors (no reference libraries needed; the parity with
scikit-fuzzy and pyfuzzylite is in tests/python/test_fuzzy_parity.py)."""

import pathlib
import threading
import time

import numpy as np
import pytest

import forcectl
from forcectl.fuzzy import System

ROOT = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "tests" / "fuzzy"
PI = FIXTURES / "position_interface_fuzzy_pi.toml"

SUGENO = {
    "kind": "sugeno",
    "inputs": [
        {
            "name": "e",
            "range": [-1, 1],  # ints are accepted where floats are expected
            "sets": [
                {"name": "N", "mf": "triangle", "params": [-1.0, -1.0, 1.0]},
                {"name": "P", "mf": "triangle", "params": [-1.0, 1.0, 1.0]},
            ],
        }
    ],
    "outputs": [
        {
            "name": "u",
            "range": [-1.0, 1.0],
            "sets": [
                {"name": "NB", "mf": "constant", "params": [-1.0]},
                {"name": "PB", "mf": "constant", "params": [0.1]},
            ],
        }
    ],
    "rules": ["if e is N then u is NB", "if e is P then u is PB"],
}


def test_namespace():
    assert forcectl.fuzzy.System is System
    assert System.__module__ == "forcectl.fuzzy"


def test_from_dict_takes_floats_exactly():
    fis = System.from_dict(SUGENO)
    # w_N = (1 - x)/2, w_P = (1 + x)/2: u = -w_N + 0.1 w_P, in exact float arithmetic
    for x in [0.3, -0.7, 0.123456789]:
        wn, wp = (1.0 - x) / 2.0, (x + 1.0) / 2.0
        want = (wn * -1.0 + wp * 0.1) / (wn + wp)
        assert abs(fis.eval([x]) - want) <= 1e-15
    assert fis.inputs == ["e"] and fis.outputs == ["u"]
    assert fis.n_rules == 2 and fis.kind == "sugeno"
    assert fis.rule_text(1) == "if e is P then u is PB"
    assert "sugeno" in repr(fis)


def test_loaders_agree():
    text = PI.read_text()
    a = System.from_file(str(PI))
    b = System.from_toml(text)
    import tomllib

    c = System.from_dict(tomllib.loads(text))
    x = np.random.default_rng(1).uniform(-80, 80, (300, 2)) * [1.0, 0.05]
    ya, yb, yc = a.eval_many(x), b.eval_many(x), c.eval_many(x)
    assert np.array_equal(ya, yb) and np.array_equal(ya, yc)


def test_eval_many_conversions_and_fired():
    fis = System.from_file(str(PI))
    x = np.random.default_rng(2).uniform(-3, 3, (500, 2))
    y = fis.eval_many(x)
    assert isinstance(y, np.ndarray) and y.dtype == np.float64 and y.shape == (500,)
    assert np.array_equal(fis.eval_many(np.asfortranarray(x)), y)
    assert np.array_equal(fis.eval_many(x[:, ::-1][:, ::-1]), y)  # non-contiguous view
    assert np.array_equal(fis.eval_many(x.tolist()), y)
    fired = fis.fired()  # the last row
    assert fired and all(isinstance(r, int) and w > 0 for r, w in fired)
    assert fis.eval(list(x[-1])) == y[-1]
    assert fis.fired() == fired
    assert fis.eval_outputs(list(x[-1])) == [y[-1]]
    assert fis.eval_many(np.zeros((0, 2))).shape == (0,)


def test_eval_many_on_every_core_equals_the_rows_one_by_one():
    # 4096 rows and more are spread over rayon's threads, in blocks of 1024
    fis = System.from_file(str(PI))
    x = np.random.default_rng(4).uniform(-3, 3, (10_001, 2))
    y = fis.eval_many(x)
    assert np.array_equal(y, [fis.eval(list(r)) for r in x])
    fis.eval_many(x)
    fired = fis.fired()  # the last row, as in the serial loop
    fis.eval(list(x[-1]))
    assert fis.fired() == fired


def test_eval_many_releases_the_gil():
    fis = System.from_file(str(PI))
    x = np.random.default_rng(3).uniform(-3, 3, (100_000, 2))
    ticks = 0
    done = False

    def tick():
        nonlocal ticks
        while not done:
            ticks += 1
            time.sleep(0.0005)

    t = threading.Thread(target=tick)
    t.start()
    t0 = time.perf_counter()
    fis.eval_many(x)
    dt = time.perf_counter() - t0
    done = True
    t.join()
    if dt > 0.05:  # long enough for the other thread to have run
        assert ticks > 5, (ticks, dt)


def test_shift_output_set_moves_the_result():
    fis = System.from_dict(SUGENO)
    before = fis.eval([1.0])
    fis.shift_output_set("u", "PB", 0.5)
    assert abs(fis.eval([1.0]) - (before + 0.5)) <= 1e-15


def test_errors_are_value_errors_with_the_message():
    fis = System.from_file(str(PI))
    with pytest.raises(ValueError, match=r"expected 2 input value\(s\) \(e, de\), got 1"):
        fis.eval([1.0])
    with pytest.raises(ValueError, match="shape"):
        fis.eval_many(np.zeros(4))
    with pytest.raises(ValueError, match=r"expected 2 input value\(s\)"):
        fis.eval_many(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="no rule number 99"):
        fis.rule_text(99)
    bad = dict(SUGENO, rules=["if e is Q then u is NB"])
    with pytest.raises(ValueError, match=r"`rules\[0\]`.*no set `Q`"):
        System.from_dict(bad)
    with pytest.raises(ValueError, match="missing field `inputs`"):
        System.from_dict({"kind": "mamdani"})
    with pytest.raises(ValueError, match="not a finite number"):
        System.from_dict(dict(SUGENO, inputs=[dict(SUGENO["inputs"][0], gain=float("nan"))]))
    with pytest.raises(ValueError, match=r"^<string>:2:1: unknown field `bogus`"):
        System.from_toml('kind = "mamdani"\nbogus = 1\n')
    with pytest.raises(ValueError, match="cannot read"):
        System.from_file(str(FIXTURES / "missing.toml"))
    with pytest.raises(ValueError, match=r"\.toml, \.fll or \.fis"):
        System.from_file(str(FIXTURES / "parity.json"))


def test_lite_reads_fll_and_fis_texts_and_names_string_in_errors():
    from forcectl.fuzzy import Lite

    fll = (FIXTURES / "sugeno_linear_5x5.fll").read_text()
    lite = Lite.from_fll(fll)
    assert lite.inputs == ["e", "de"] and lite.outputs == ["u"]
    (u,) = lite.eval([0.1, -0.2])
    again = Lite.from_fll(lite.to_fll())
    assert again.eval([0.1, -0.2]) == [u]
    fis = Lite.from_file(str(FIXTURES / "anfis_linear.fis"))
    assert Lite.from_fis(fis.to_fis()).eval([0.5, 0.5]) == fis.eval([0.5, 0.5])
    with pytest.raises(ValueError, match=r"^<string>:3:9: .*unknown term type `Foo`"):
        Lite.from_fll("Engine: e\nInputVariable: a\n  term: t Foo 1 2\n")
