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
    json.dump({"version": fl.__version__, "root": root, "cases": cases}, sys.stdout)


if __name__ == "__main__":
    main()
