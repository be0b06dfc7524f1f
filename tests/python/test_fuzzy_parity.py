"""Parity of forcectl's fuzzy engine with scikit-fuzzy and pyfuzzylite.

For every membership function, both kinds (Mamdani, zero-order Sugeno), every
operator (and = min|product, or = max|probsum, implication min|product,
aggregation max|sum) and every defuzzifier (centroid, bisector, mom, som, lom,
weighted_average), plus [PositionInterface]'s 7x7 Mamdani fuzzy PI and [MarquesFuzzyAdaptive]'s
Gaussian direct controller and inverse model: forcectl agrees with the
references to 1e-9 on thousands of random inputs (10 % beyond each range end,
so clamping is exercised too).

Conventions (see fuzzy_refs.py and src/fuzzy/mod.rs):
  * grid: x_i = lo + i (hi - lo)/(n - 1), both ends (numpy.linspace, MATLAB);
    fuzzylite's midpoint grid is made the same by widening its output range by
    half a step at each end (exact with n - 1 a power of two, hence
    resolution 129 in the generated systems);
  * centroid and bisector: MATLAB's discrete rules (Σxμ/Σμ; first x_k whose
    running sum reaches half of Σμ). scikit-fuzzy integrates the piecewise-
    linear μ and fuzzylite picks the bisector differently, so those two are
    computed from scikit-fuzzy's memberships with the discrete rules, and
    bisector systems are not compared with fuzzylite;
  * Sugeno: rule by rule Σ w z / Σ w; fuzzylite 8 groups rules that share an
    output term with the output's aggregation, set to none (= unbounded sum,
    identical for constant terms).

Needs the Python binding (maturin develop in crates/py); the check that the
committed vectors in tests/fuzzy/parity.json are what the libraries compute
runs without it.
"""

import json
import math
import os
import sys
import time

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.normpath(os.path.join(HERE, "..", "fuzzy"))
sys.path.insert(0, HERE)
import fuzzy_refs as R  # noqa: E402

pytest.importorskip("skfuzzy")
pytest.importorskip("fuzzylite")

N = int(os.environ.get("FORCECTL_PARITY_N", "3000"))
SYSTEMS = R.parity_systems(FIXTURES)


def binding():
    forcectl = pytest.importorskip("forcectl")
    fuzzy = getattr(forcectl, "fuzzy", None)
    if fuzzy is None or not hasattr(fuzzy, "System"):
        pytest.skip("forcectl.fuzzy.System is not in this build of the binding")
    return fuzzy.System


@pytest.mark.parametrize("name,spec,refs", SYSTEMS, ids=[s[0] for s in SYSTEMS])
def test_parity(name, spec, refs):
    System = binding()
    fis = System.from_dict(spec)
    x = R.inputs_for(spec, N, 7)
    got = np.asarray(fis.eval_many(x), dtype=float)
    assert got.shape == (N,)
    for ref, want in R.reference(spec, x, refs).items():
        err = np.max(np.abs(got - want))
        assert err <= 1e-9, f"{name}: max |forcectl - {ref}| = {err:.3g}"
    # eval(list) agrees with eval_many, and fired() describes the last call
    for row, g in zip(x[:50], got[:50]):
        assert abs(fis.eval(list(row)) - g) <= 1e-12
    fired = fis.fired()
    assert all(w > 0 for _, w in fired)


@pytest.mark.parametrize("ext", ["toml", "fis"])
def test_files_load_by_extension(ext):
    System = binding()
    name = "marques_direct"
    a = System.from_file(os.path.join(FIXTURES, f"{name}.{ext}"))
    b = System.from_toml(open(os.path.join(FIXTURES, f"{name}.toml")).read())
    x = R.inputs_for(R.parity_systems(FIXTURES)[-2][1], 200, 3)
    if ext == "fis":  # a .fis has no gains: g_e = 4 in, 0.012 out
        ya = 0.012 * np.array([a.eval([4.0 * e, d]) for e, d in x])
    else:
        ya = np.array([a.eval(list(r)) for r in x])
    yb = np.asarray(b.eval_many(x))
    assert np.max(np.abs(ya - yb)) < 1e-12


def test_fll_exported_by_pyfuzzylite():
    """pyfuzzylite exports an engine to FLL; forcectl loads it and agrees with fuzzylite."""
    System = binding()
    import tempfile
    import tomllib

    import fuzzylite as fl

    with open(os.path.join(FIXTURES, "position_interface_fuzzy_pi.toml"), "rb") as f:
        spec = tomllib.load(f)
    spec["resolution"] = 129
    fl.settings.decimals = 17
    eng = R.fuzzylite_engine(spec)
    with tempfile.NamedTemporaryFile("w", suffix=".fll", delete=False) as f:
        f.write(fl.FllExporter().to_string(eng))
        path = f.name
    fis = System.from_file(path)
    os.unlink(path)
    plain = dict(spec)
    plain["inputs"] = [dict(v, gain=1.0) for v in spec["inputs"]]
    plain["outputs"] = [dict(v, gain=1.0) for v in spec["outputs"]]
    x = R.inputs_for(plain, N, 11)
    want = R.fuzzylite_eval(plain, x)
    got = np.asarray(fis.eval_many(x))
    assert np.max(np.abs(got - want)) <= 1e-9


def test_bad_input_raises_value_error():
    System = binding()
    spec = json.loads(json.dumps(SYSTEMS[-1][1]))
    spec["inputs"][0]["sets"][0]["params"][1] = 0.0
    with pytest.raises(ValueError, match="sigma"):
        System.from_dict(spec)
    with pytest.raises(ValueError, match="line|:"):
        System.from_toml('kind = "mamdani"\nbogus = 1\n')


def test_committed_vectors_are_what_the_libraries_compute():
    """tests/fuzzy/parity.json (read by the Rust test tests/fuzzy.rs) is current."""
    with open(os.path.join(FIXTURES, "parity.json")) as f:
        data = json.load(f)
    by_name = {c["name"]: c for c in data["cases"]}
    assert set(by_name) == {s[0] for s in SYSTEMS}
    for name, spec, refs in SYSTEMS:
        case = by_name[name]
        assert case["spec"] == spec
        x = np.asarray(case["inputs"], dtype=float)
        for want in R.reference(spec, x, refs).values():
            assert np.max(np.abs(np.asarray(case["expected"], dtype=float) - want)) <= 1e-12


def test_eval_many_speed_beside_scikit_fuzzy(capsys):
    """Times eval_many on 10^5 points of [PositionInterface]'s PI beside the scikit-fuzzy evaluation."""
    System = binding()
    import tomllib

    with open(os.path.join(FIXTURES, "position_interface_fuzzy_pi.toml"), "rb") as f:
        spec = tomllib.load(f)
    fis = System.from_dict(spec)
    x = R.inputs_for(spec, 100_000, 5)
    t0 = time.perf_counter()
    y = fis.eval_many(x)
    t1 = time.perf_counter()
    xs = x[:5000]
    R.skfuzzy_eval(spec, xs)
    t2 = time.perf_counter()
    sk = (t2 - t1) * (len(x) / len(xs))
    with capsys.disabled():
        print(f"\neval_many 1e5 points: forcectl {t1 - t0:.3f} s, scikit-fuzzy (vectorised numpy, "
              f"extrapolated from 5000) {sk:.3f} s")
    assert len(y) == len(x) and all(math.isfinite(v) for v in y[:10])
