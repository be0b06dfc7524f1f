"""forcectl: robot force/position control.

    >>> import forcectl
    >>> r = forcectl.run("experiments/baptista-predictive/icft.toml", overrides={"controller.pd.kd": 300})
    >>> r.metrics["force_error_norm"], r.series["force"][:3]

`run(path, overrides=None, output=None)` and `run_toml(text, ...)` return a
`Result` with `.metrics` (dict, the keys of INTERFACE.md), `.series` (dict of
numpy arrays: t, force, force_ref, force_measured, friction, position,
position_ref, position_error, x, tau1 ... tauN (one per joint),
penetration, supervised, and every numeric internal of the controller by
name: x_v for ICFT, also gamma, e_m, e_mf, cost, nodes... for the MPA,
force_error for force_p) and `.log` (the MCAP path written, or None).
`check(path)` builds an experiment without running it.
`forcectl.controllers.<Law>` steps any control law in your own loop. Invalid input
raises ValueError with the message the CLI prints.
`sweep(path, grid=..., sample=..., samples=..., seed=..., backend="local"|"ray")`
runs a study and returns a table (see forcectl.sweeps).
"""

from ._forcectl import Result, __version__, check, run, run_toml
from .sweeps import sweep, sweep_map  # noqa: E402
from . import controllers, dynamics, fuzzy, mpa  # noqa: E402  forcectl.controllers.<Law>, forcectl.dynamics.Robot, forcectl.fuzzy.System, forcectl.mpa.ForceMpa

__all__ = ["Result", "check", "controllers", "dynamics", "fuzzy", "mpa", "run", "run_toml", "sweep", "sweep_map", "__version__"]
