"""Writes tests/fuzzy/parity.json: systems, random inputs and the outputs of
scikit-fuzzy and pyfuzzylite (see fuzzy_refs.py), which the Rust integration
test tests/fuzzy.rs checks forcectl against (to 1e-9) without Python; and
tests/fuzzy/position_interface_fuzzy_pi.fll, exported by pyfuzzylite.

    python tests/python/gen_fuzzy_parity.py [N_PER_SYSTEM]
"""

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import fuzzy_refs as R  # noqa: E402

FIXTURES = os.path.join(HERE, "..", "fuzzy")


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 120
    cases = []
    for i, (name, spec, refs) in enumerate(R.parity_systems(FIXTURES)):
        x = R.inputs_for(spec, n, 1000 + i)
        ys = R.reference(spec, x, refs)
        y = next(iter(ys.values()))
        # Floats as repr strings and the spec as TOML: both read back bit for
        # bit in Rust (serde_json's default float parser may be 1 ulp off).
        cases.append(
            {
                "name": name,
                "refs": sorted(ys),
                "spec": spec,
                "toml": R.to_toml(spec),
                "inputs": [[repr(float(v)) for v in row] for row in x],
                "expected": [repr(float(v)) for v in y],
            }
        )
    path = os.path.join(FIXTURES, "parity.json")
    with open(path, "w") as f:
        json.dump({"generator": "tests/python/gen_fuzzy_parity.py", "tolerance": 1e-9, "cases": cases}, f)
    print(f"{path}: {len(cases)} systems x {n} inputs")

    # An FLL file exported by pyfuzzylite: [PositionInterface]'s fuzzy PI at resolution 129
    # (fuzzylite's midpoint grid over the widened range = forcectl's grid).
    import tomllib

    import fuzzylite as fl

    with open(os.path.join(FIXTURES, "position_interface_fuzzy_pi.toml"), "rb") as f:
        spec = tomllib.load(f)
    spec["resolution"] = 129
    fl.settings.decimals = 17
    eng = R.fuzzylite_engine(spec)
    eng.name = "position_interface_fuzzy_pi"
    text = fl.FllExporter().to_string(eng)
    with open(os.path.join(FIXTURES, "position_interface_fuzzy_pi.fll"), "w") as f:
        f.write(text + "\n")


if __name__ == "__main__":
    main()
