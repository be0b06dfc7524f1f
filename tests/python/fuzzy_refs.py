"""Independent evaluations of forcectl fuzzy systems (the schema of
INTERFACE.md, "Fuzzy systems"), for the parity tests.

Two references:

* ``fuzzylite_engine(spec)`` builds a pyfuzzylite ``Engine``. fuzzylite samples
  Mamdani outputs at midpoints ``min + (i + 1/2)·dx``; widening the output range
  by half a grid step at both ends makes those points forcectl's
  ``lo + i·(hi − lo)/(n − 1)``. Inputs use ``lock_range`` (forcectl clamps).
  Sugeno outputs use ``aggregation=None``: fuzzylite 8 then groups rules that
  share a term by unbounded sum, which for constant terms equals forcectl's
  rule-by-rule weighted average. fuzzylite's ``Bisector`` follows another rule
  (nearest normalised half area), so bisector systems are not compared to it.
* ``skfuzzy_eval(spec, x)`` evaluates with scikit-fuzzy's membership functions
  (``trimf``, ``trapmf``, ``gaussmf``, ``gauss2mf``, ``gbellmf``, ``sigmf``) and
  ``skfuzzy.defuzz`` for mom/som/lom. scikit-fuzzy's centroid and bisector
  integrate the piecewise-linear μ (and its ControlSystem interpolates inputs on
  the universe), so centroid and bisector are computed here with the discrete
  MATLAB rules of INTERFACE.md over the μ that scikit-fuzzy's functions give:
  centroid = Σxμ/Σμ, bisector = first x_k with cumsum(μ)_k ≥ Σμ/2.
"""

import math

import numpy as np


def grid(lo, hi, n):
    return np.linspace(lo, hi, n)


# ---------------------------------------------------------------- scikit-fuzzy


def sk_mf(mf, params, x):
    import skfuzzy as fuzz

    x = np.asarray(x, dtype=float)
    shape = x.shape
    x = x.ravel()
    p = params
    if mf == "triangle":
        y = fuzz.trimf(x, p)
    elif mf == "trapezoid":
        y = fuzz.trapmf(x, p)
    elif mf == "gaussian":
        y = fuzz.gaussmf(x, p[0], p[1])
    elif mf == "gaussian2":
        y = fuzz.gauss2mf(x, p[0], p[1], p[2], p[3])
    elif mf == "left_gaussian":
        y = fuzz.gauss2mf(x, -np.inf, 1.0, p[0], p[1])
    elif mf == "right_gaussian":
        y = fuzz.gauss2mf(x, p[0], p[1], np.inf, 1.0)
    elif mf == "sigmoid":
        y = fuzz.sigmf(x, p[1], p[0])  # skfuzzy: sigmf(x, center, slope)
    elif mf == "bell":
        y = fuzz.gbellmf(x, p[0], p[1], p[2])
    else:
        raise ValueError(mf)
    return np.asarray(y, dtype=float).reshape(shape)


def parse_rule(text):
    """'if a is X and b is not Y then u is Z with 0.5' -> (ante, conn, cons, w)."""
    t = text.split()
    assert t[0] == "if"
    i = 1
    ante, conn = [], "and"
    while True:
        var, _is = t[i], t[i + 1]
        neg = t[i + 2] == "not"
        s = t[i + 3] if neg else t[i + 2]
        ante.append((var, s, neg))
        i += 4 if neg else 3
        if t[i] == "then":
            i += 1
            break
        conn = t[i]
        i += 1
    cons, w = [], 1.0
    while i < len(t):
        cons.append((t[i], t[i + 2]))
        i += 3
        if i < len(t) and t[i] == "and":
            i += 1
        elif i < len(t) and t[i] == "with":
            w = float(t[i + 1])
            i += 2
    return ante, conn, cons, w


def expand_rules(spec):
    """Text rules of the spec, tables expanded row by row."""
    out = []
    sets = {v["name"]: [s["name"] for s in v["sets"]] for v in spec["inputs"]}
    every = list(spec.get("rules", []))
    for o in spec["outputs"]:  # rules written after [[outputs]] land there in TOML
        every += o.get("rules", [])
    for r in every:
        if isinstance(r, str):
            out.append(r)
            continue
        t = r["table"]
        rows = t.get("row_sets") or sets[t["rows"]]
        cols = t.get("col_sets") or sets[t["cols"]]
        w = t.get("weight", 1.0)
        for i, row in enumerate(t["cells"]):
            for j, cell in enumerate(row):
                if cell.strip() == "-":
                    continue
                s = f"if {t['rows']} is {rows[i]} and {t['cols']} is {cols[j]} then {t['output']} is {cell}"
                if w != 1.0:
                    s += f" with {w!r}"
                out.append(s)
    return out


def defaults(spec):
    sugeno = spec.get("kind", "mamdani") == "sugeno"
    return dict(
        kind="sugeno" if sugeno else "mamdani",
        conj=spec.get("and", "product" if sugeno else "min"),
        disj=spec.get("or", "probsum" if sugeno else "max"),
        imp=spec.get("implication", "min"),
        agg=spec.get("aggregation", "max"),
        defuzz=spec.get("defuzzifier", "weighted_average" if sugeno else "centroid"),
        n=spec.get("resolution", 101),
    )


def scaled_inputs(spec, x):
    """x (n, k) raw -> gain·x clamped, as forcectl does."""
    x = np.asarray(x, dtype=float)
    cols = []
    for j, v in enumerate(spec["inputs"]):
        lo, hi = v["range"]
        cols.append(np.clip(x[:, j] * v.get("gain", 1.0), lo, hi))
    return np.stack(cols, axis=1)


def strengths(spec, x):
    """Rule strengths (n, R) with scikit-fuzzy memberships."""
    d = defaults(spec)
    xs = scaled_inputs(spec, x)
    names = [v["name"] for v in spec["inputs"]]
    mu = {}
    for j, v in enumerate(spec["inputs"]):
        for s in v["sets"]:
            mu[(v["name"], s["name"])] = sk_mf(s["mf"], s["params"], xs[:, j])
    rules = [parse_rule(r) for r in expand_rules(spec)]
    W = []
    for ante, conn, cons, w in rules:
        acc = None
        for var, s, neg in ante:
            m = mu[(var, s)]
            if neg:
                m = 1.0 - m
            if acc is None:
                acc = m
            elif conn == "and":
                acc = np.fmin(acc, m) if d["conj"] == "min" else acc * m
            else:
                acc = np.fmax(acc, m) if d["disj"] == "max" else acc + m - acc * m
        W.append(acc * w)
    return np.stack(W, axis=1), rules, names


def skfuzzy_eval(spec, x, output=0):
    import skfuzzy as fuzz

    d = defaults(spec)
    W, rules, _ = strengths(spec, x)
    out = spec["outputs"][output]
    oname = out["name"]
    sets = {s["name"]: s for s in out["sets"]}
    n_pts = W.shape[0]
    y = np.full(n_pts, float(out.get("default", 0.0)))
    if d["kind"] == "sugeno":
        num = np.zeros(n_pts)
        den = np.zeros(n_pts)
        for r, (_, _, cons, _) in enumerate(rules):
            for var, s in cons:
                if var == oname:
                    num += W[:, r] * sets[s]["params"][0]
                    den += W[:, r]
        ok = den > 0
        y[ok] = num[ok] / den[ok] * out.get("gain", 1.0)
        return y
    lo, hi = out["range"]
    xg = grid(lo, hi, d["n"])
    mfg = {k: sk_mf(s["mf"], s["params"], xg) for k, s in sets.items()}
    agg = np.zeros((n_pts, d["n"]))
    for r, (_, _, cons, _) in enumerate(rules):
        for var, s in cons:
            if var != oname:
                continue
            w = W[:, r : r + 1]
            v = np.fmin(w, mfg[s][None, :]) if d["imp"] == "min" else w * mfg[s][None, :]
            agg = np.fmax(agg, v) if d["agg"] == "max" else agg + v
    if d["agg"] == "sum":
        agg = np.fmin(agg, 1.0)
    for i in range(n_pts):
        m = agg[i]
        if m.sum() <= 0:
            continue
        if d["defuzz"] == "centroid":
            v = float((xg * m).sum() / m.sum())
        elif d["defuzz"] == "bisector":
            c = np.cumsum(m)
            v = float(xg[np.nonzero(c >= c[-1] / 2.0)[0][0]])
        else:
            v = float(fuzz.defuzz(xg, m, d["defuzz"]))
        y[i] = v * out.get("gain", 1.0)
    return y


# ------------------------------------------------------------------ fuzzylite


def fl_term(s):
    import fuzzylite as fl

    n, mf, p = s["name"], s["mf"], s["params"]
    if mf == "triangle":
        return fl.Triangle(n, *p)
    if mf == "trapezoid":
        return fl.Trapezoid(n, *p)
    if mf == "gaussian":
        return fl.Gaussian(n, p[0], p[1])
    if mf == "gaussian2":
        return fl.GaussianProduct(n, p[0], p[1], p[2], p[3])
    if mf == "left_gaussian":
        return fl.GaussianProduct(n, -math.inf, 1.0, p[0], p[1])
    if mf == "right_gaussian":
        return fl.GaussianProduct(n, p[0], p[1], math.inf, 1.0)
    if mf == "sigmoid":
        return fl.Sigmoid(n, p[1], p[0])  # fuzzylite: Sigmoid(inflection, slope)
    if mf == "bell":
        return fl.Bell(n, p[2], p[0], p[1])  # fuzzylite: Bell(center, width, slope)
    if mf == "constant":
        return fl.Constant(n, p[0])
    raise ValueError(mf)


def fuzzylite_engine(spec):
    import fuzzylite as fl

    d = defaults(spec)
    sugeno = d["kind"] == "sugeno"
    inputs = [
        fl.InputVariable(
            name=v["name"],
            minimum=v["range"][0],
            maximum=v["range"][1],
            lock_range=True,
            terms=[fl_term(s) for s in v["sets"]],
        )
        for v in spec["inputs"]
    ]
    outputs = []
    for v in spec["outputs"]:
        lo, hi = v["range"]
        if sugeno:
            defz, agg, mn, mx = fl.WeightedAverage(), None, lo, hi
        else:
            n = d["n"]
            h = (hi - lo) / (n - 1)
            mn, mx = lo - h / 2.0, hi + h / 2.0
            defz = {
                "centroid": fl.Centroid,
                "bisector": fl.Bisector,
                "mom": fl.MeanOfMaximum,
                "som": fl.SmallestOfMaximum,
                "lom": fl.LargestOfMaximum,
            }[d["defuzz"]](n)
            agg = fl.Maximum() if d["agg"] == "max" else fl.BoundedSum()
        outputs.append(
            fl.OutputVariable(
                name=v["name"],
                minimum=mn,
                maximum=mx,
                default_value=math.nan,  # "nothing fired", resolved in fuzzylite_eval
                aggregation=agg,
                defuzzifier=defz,
                terms=[fl_term(s) for s in v["sets"]],
            )
        )
    block = fl.RuleBlock(
        name="rules",
        conjunction=fl.Minimum() if d["conj"] == "min" else fl.AlgebraicProduct(),
        disjunction=fl.Maximum() if d["disj"] == "max" else fl.AlgebraicSum(),
        implication=None if sugeno else (fl.Minimum() if d["imp"] == "min" else fl.AlgebraicProduct()),
        activation=fl.General(),
        rules=[fl.Rule.create(r) for r in expand_rules(spec)],
    )
    return fl.Engine(name="forcectl", input_variables=inputs, output_variables=outputs, rule_blocks=[block])


def fuzzylite_eval(spec, x, output=0, engine=None):
    eng = engine or fuzzylite_engine(spec)
    xs = np.asarray(x, dtype=float)
    for j, v in enumerate(spec["inputs"]):
        eng.input_variables[j].value = xs[:, j] * v.get("gain", 1.0)
    eng.process()
    y = np.atleast_1d(np.asarray(eng.output_variables[output].value, dtype=float)).copy()
    out = spec["outputs"][output]
    default = float(out.get("default", 0.0))
    # nothing fired -> NaN -> the default, unscaled (forcectl's convention)
    return np.where(np.isnan(y), default, y * out.get("gain", 1.0))


# ------------------------------------------------------------ random inputs


def inputs_for(spec, n, seed):
    """n rows of raw inputs, 10 % beyond each end of every range (clamping)."""
    rng = np.random.default_rng(seed)
    cols = []
    for v in spec["inputs"]:
        lo, hi = v["range"]
        w = hi - lo
        u = rng.uniform(-0.1, 1.1, n)
        cols.append((lo + u * w) / v.get("gain", 1.0))
    return np.stack(cols, axis=1)


# ------------------------------------------------------------ the systems


def _base(kind):
    x1 = [
        {"name": "NB", "mf": "triangle", "params": [-1.0, -1.0, 0.0]},  # a = b: left shoulder
        {"name": "NS", "mf": "trapezoid", "params": [-1.0, -0.5, 0.0, 0.5]},
        {"name": "Z", "mf": "gaussian", "params": [0.25, 0.3]},
        {"name": "PS", "mf": "gaussian2", "params": [0.5, 0.2, 0.75, 0.1]},
        {"name": "PB", "mf": "triangle", "params": [0.0, 1.0, 1.0]},
    ]
    x2 = [
        {"name": "L", "mf": "left_gaussian", "params": [-0.5, 0.3]},
        {"name": "B", "mf": "bell", "params": [0.4, 2.5, 0.0]},
        {"name": "S", "mf": "sigmoid", "params": [8.0, 0.5]},
        {"name": "R", "mf": "right_gaussian", "params": [0.5, 0.25]},
        {"name": "T", "mf": "trapezoid", "params": [-1.0, -1.0, -1.0, 0.0]},  # a = b = c: step
    ]
    if kind == "mamdani":
        out = [
            {"name": "NB", "mf": "triangle", "params": [-1.0, -1.0, -0.25]},
            {"name": "NS", "mf": "trapezoid", "params": [-0.75, -0.5, -0.25, 0.0]},
            {"name": "Z", "mf": "gaussian", "params": [0.0, 0.2]},
            {"name": "PS", "mf": "gaussian2", "params": [0.2, 0.1, 0.4, 0.15]},
            {"name": "PM", "mf": "bell", "params": [0.25, 2.0, 0.75]},
            {"name": "PB", "mf": "sigmoid", "params": [12.0, 0.8]},
            {"name": "LG", "mf": "left_gaussian", "params": [-0.9, 0.05]},
            {"name": "RG", "mf": "right_gaussian", "params": [0.9, 0.05]},
        ]
    else:
        out = [
            {"name": n, "mf": "constant", "params": [v]}
            for n, v in [("NB", -1.0), ("NS", -0.4), ("Z", 0.0), ("PS", 0.3), ("PM", 0.6), ("PB", 1.0), ("LG", -0.8), ("RG", 0.8)]
        ]
    rules = [
        "if x1 is NB and x2 is L then u is NB",
        "if x1 is NS and x2 is B then u is NS",
        "if x1 is Z or x2 is B then u is Z with 0.75",
        "if x1 is PS and x2 is not S then u is PS",
        "if x1 is PB and x2 is R then u is PB",
        "if x1 is not NB and x2 is S then u is PM with 0.5",
        "if x1 is NB or x2 is T then u is LG",
        "if x2 is R then u is RG with 0.25",
        "if x1 is PB or x2 is S then u is PB with 0.625",  # shares PB with rule 4
        "if x1 is NS and x2 is T then u is NB with 0.875",  # shares NB with rule 0
    ]
    return {
        "kind": kind,
        "inputs": [
            {"name": "x1", "range": [-1.0, 1.0], "gain": 2.0, "sets": x1},
            {"name": "x2", "range": [-1.0, 1.0], "sets": x2},
        ],
        "outputs": [{"name": "u", "range": [-1.0, 1.0], "gain": 1.5, "default": 0.25, "sets": out}],
        "rules": rules,
    }


def parity_systems(seed_dir):
    """(name, spec, refs): every MF, both kinds, every operator and defuzzifier."""
    import tomllib

    out = []
    ops = [("min", "max"), ("product", "probsum"), ("min", "probsum"), ("product", "max")]
    k = 0
    for defz in ["centroid", "bisector", "mom", "som", "lom"]:
        for imp in ["min", "product"]:
            for agg in ["max", "sum"]:
                s = _base("mamdani")
                s["and"], s["or"] = ops[k % 4]
                k += 1
                s.update(implication=imp, aggregation=agg, defuzzifier=defz, resolution=129)
                refs = ["skfuzzy"] + ([] if defz == "bisector" else ["fuzzylite"])
                out.append((f"mamdani_{defz}_{imp}_{agg}_{s['and']}_{s['or']}", s, refs))
    for a, o in ops:
        s = _base("sugeno")
        s["and"], s["or"] = a, o
        out.append((f"sugeno_{a}_{o}", s, ["skfuzzy", "fuzzylite"]))
    for f in ["position_interface_fuzzy_pi", "marques_direct", "marques_inverse"]:
        with open(f"{seed_dir}/{f}.toml", "rb") as fh:
            s = tomllib.load(fh)
        out.append((f, s, ["skfuzzy"] + (["fuzzylite"] if s.get("resolution", 101) != 101 or s.get("kind") == "sugeno" else [])))
        if f == "position_interface_fuzzy_pi":
            s2 = dict(s, resolution=129)
            out.append((f + "_r129", s2, ["skfuzzy", "fuzzylite"]))
    return out


def reference(spec, x, refs):
    """The reference outputs; where two references apply they must agree to 1e-12."""
    ys = {}
    if "skfuzzy" in refs:
        ys["skfuzzy"] = skfuzzy_eval(spec, x)
    if "fuzzylite" in refs:
        ys["fuzzylite"] = fuzzylite_eval(spec, x)
    vals = list(ys.values())
    for other in vals[1:]:
        assert np.max(np.abs(other - vals[0])) < 1e-12, "references disagree"
    return ys


def to_toml(spec):
    """The spec as TOML text (floats by repr, so they read back bit for bit)."""
    import json as _json

    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return _json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        raise TypeError(type(v))

    lines = []
    for k, v in spec.items():
        if k not in ("inputs", "outputs"):
            lines.append(f"{k} = {val(v)}")
    for sec in ("inputs", "outputs"):
        for var in spec[sec]:
            lines.append(f"[[{sec}]]")
            for k, v in var.items():
                lines.append(f"{k} = {val(v)}")
    return "\n".join(lines) + "\n"
