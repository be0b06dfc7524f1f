"""forcectl.fuzzy: Mamdani and zero-order Sugeno fuzzy systems.

    >>> from forcectl.fuzzy import System
    >>> fis = System.from_file("tests/fuzzy/position_interface_fuzzy_pi.toml")  # .toml, .fll or .fis
    >>> fis.eval([0.1, -0.2])            # one value per input -> the first output
    >>> fis.eval_many(x)                 # ndarray (n, k) -> ndarray (n,), GIL released
    >>> fis.fired()                      # [(rule index, strength)] of the last evaluation
    >>> fis.rule_text(0), fis.inputs, fis.outputs

`System.from_dict(spec)` and `System.from_toml(text)` take the schema of
INTERFACE.md ("Fuzzy systems"); `from_fll(text)` and `from_fis(text)` import
fuzzylite and MATLAB texts. Also `eval_outputs(list)` (every output) and
`shift_output_set(output, set, delta)`. Invalid input raises ValueError with
the message the CLI prints.

`Lite` runs fuzzylite's semantics (and MATLAB's, from a .fis): every FLL
term, hedge, norm, activation, several rule blocks, first-order Sugeno
(`Linear` / MATLAB `linear`), Tsukamoto, `default: nan`, `lock-previous`:

    >>> from forcectl.fuzzy import Lite
    >>> lite = Lite.from_file("anfis.fis")   # .fll or .fis; from_fll(text), from_fis(text)
    >>> lite.eval([0.1, -0.2])               # -> every output, NaN where fuzzylite gives NaN
    >>> lite.to_fll(), lite.to_fis()
"""

from ._forcectl import FuzzyLite as Lite
from ._forcectl import FuzzySystem as System

__all__ = ["Lite", "System"]
