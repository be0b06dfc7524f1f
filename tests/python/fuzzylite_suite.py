"""Reference outputs of fuzzylite's own example suite, for tests/fuzzylite_suite.rs.

Prints one JSON object: the examples folder of the installed pyfuzzylite and,
for every `examples/**/*.fll`, the outputs pyfuzzylite computes on the inputs
of its `.fld` dataset (rows in order, so `lock-previous` sees the previous
row). Numbers are strings (repr) so that they parse exactly. (pyfuzzylite 8
has no FisImporter/FisExporter, so there is no fuzzylite `.fis` to compare.)

    python tests/python/fuzzylite_suite.py > suite.json
"""

import glob
import json
import os
import sys

import numpy as np
import fuzzylite as fl


def outputs(engine, x):
    engine.restart()
    for v, col in zip(engine.input_variables, x.T):
        v.value = col
    engine.process()
    return np.column_stack(
        [np.broadcast_to(np.asarray(v.value, dtype=float), (len(x),)) for v in engine.output_variables]
    )


def outputs_by_row(engine, x):
    """Row by row (activations other than General take one row at a time)."""
    engine.restart()
    rows = []
    for row in x:
        for v, xi in zip(engine.input_variables, row):
            v.value = xi
        engine.process()
        rows.append([float(np.take(v.value, -1)) for v in engine.output_variables])
    return np.asarray(rows)


def table(y):
    return [[repr(float(v)) for v in row] for row in y]


def main():
    root = os.path.join(os.path.dirname(fl.__file__), "examples")
    cases = []
    for path in sorted(glob.glob(os.path.join(root, "**", "*.fll"), recursive=True)):
        rel = os.path.relpath(path, root).replace(os.sep, "/")
        case = {"file": rel}
        try:
            engine = fl.FllImporter().from_file(path)
            data = np.loadtxt(path[:-4] + ".fld", skiprows=1, ndmin=2)
            ni = len(engine.input_variables)
            case["expected"] = table(outputs(engine, data[:, :ni]))
        except Exception as ex:  # noqa: BLE001
            case["error"] = f"{type(ex).__name__}: {ex}"
        cases.append(case)
    json.dump(
        {"version": fl.__version__, "root": root, "cases": cases, "variants": variants(root)},
        sys.stdout,
    )


def variants(root):
    """The operators, activations, defuzzifiers and hedges the examples do not
    all use, each on a copy of an example, as FLL (pyfuzzylite's FllExporter)
    with pyfuzzylite's outputs on every 8th input row of its dataset."""
    out = []

    def add(name, base, change):
        path = os.path.join(root, base)
        engine = fl.FllImporter().from_file(path)
        change(engine)
        data = np.loadtxt(path[:-4] + ".fld", skiprows=1, ndmin=2)[::8]
        ni = len(engine.input_variables)
        x = data[:, :ni].copy()
        x[::17, 0] = np.nan  # NaN inputs too
        out.append(
            {
                "name": name,
                "fll": fl.FllExporter().to_string(engine),
                "inputs": table(x),
                "expected": table(outputs_by_row(engine, x)),
            }
        )

    mamdani = "mamdani/matlab/tipper.fll"
    tnorms = ["Minimum", "AlgebraicProduct", "BoundedDifference", "DrasticProduct",
              "EinsteinProduct", "HamacherProduct", "NilpotentMinimum"]
    snorms = ["Maximum", "AlgebraicSum", "BoundedSum", "DrasticSum", "EinsteinSum",
              "HamacherSum", "NilpotentMaximum", "NormalizedSum", "UnboundedSum"]
    f = fl.settings.factory_manager
    for t in tnorms:
        def c(e, t=t):
            e.rule_blocks[0].conjunction = f.tnorm.construct(t)
            # a drastic implication leaves nothing to defuzzify (all NaN)
            e.rule_blocks[0].implication = f.tnorm.construct(
                "Minimum" if t == "DrasticProduct" else t
            )
            for r in e.rule_blocks[0].rules:
                r.text = r.text.replace(" or ", " and ")
            e.rule_blocks[0].reload_rules(e)
        add(f"and+implication {t}", mamdani, c)
    for s_ in snorms:
        def c(e, s_=s_):
            e.rule_blocks[0].disjunction = f.snorm.construct(s_)
            e.output_variables[0].aggregation = f.snorm.construct(s_)
        add(f"or+aggregation {s_}", mamdani, c)
    for d in ["Bisector", "MeanOfMaximum", "SmallestOfMaximum", "LargestOfMaximum"]:
        for res in [100, 1000]:
            def c(e, d=d, res=res):
                e.output_variables[0].defuzzifier = f.defuzzifier.construct(d)
                e.output_variables[0].defuzzifier.resolution = res
            add(f"defuzzifier {d} {res}", mamdani, c)
    for a, p in [("First", "2 0.1"), ("Last", "2 0.1"), ("Highest", "2"), ("Lowest", "2"),
                 ("Proportional", ""), ("Threshold", "> 0.3"), ("Threshold", "<= 0.6")]:
        def c(e, a=a, p=p):
            act = f.activation.construct(a)
            act.configure(p)
            e.rule_blocks[0].activation = act
        add(f"activation {a} {p}", mamdani, c)
    for h in ["very", "somewhat", "seldom", "extremely", "not", "very not"]:
        def c(e, h=h):
            rb = e.rule_blocks[0]
            rb.rules.append(fl.Rule.create(f"if service is {h} good and food is any then tip is {h} cheap", e))
            rb.rules.append(fl.Rule.create(f"if (service is poor or service is {h} excellent) and food is delicious then tip is generous with 0.5", e))
        add(f"hedge {h}", mamdani, c)
    def lock(e):
        e.output_variables[0].lock_previous = True
        e.output_variables[0].lock_range = True
        e.output_variables[0].range = (10.0, 20.0)
        e.input_variables[0].lock_range = True
        e.input_variables[0].range = (2.0, 8.0)
    add("lock-previous lock-range", mamdani, lock)
    sugeno = "takagi_sugeno/matlab/tippersg.fll"
    def wsum(e):
        e.output_variables[0].defuzzifier = fl.WeightedSum()
    add("WeightedSum", sugeno, wsum)
    def wsum_default(e):
        e.output_variables[0].default_value = 3.5
        e.output_variables[0].aggregation = fl.Maximum()
    add("WeightedAverage grouped by Maximum, default 3.5", sugeno, wsum_default)
    return out


if __name__ == "__main__":
    main()
