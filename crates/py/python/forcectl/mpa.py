"""The [BaptistaPredictive] predictive force problem: ``forcectl.mpa.ForceMpa``.

    >>> from forcectl.mpa import ForceMpa
    >>> mpa = ForceMpa()                       # [BaptistaPredictive]'s values
    >>> state = {"x": 0.509, "xdot": 0.01, "xv_prev": 0.55, "f_ref": [9.5, 9.6]}
    >>> mpa.solve(state)["sequence"], mpa.solve(state, method="exhaustive")["cost"]

See ``help(ForceMpa)`` for every keyword and state key.
"""

from ._forcectl import ForceMpa

__all__ = ["ForceMpa"]
