"""Every control law of forcectl, stepped by your own loop: ``forcectl.controllers``.

    >>> from forcectl.controllers import Icft
    >>> c = Icft(experiment="experiments/baptista-predictive/icft.toml")   # its [robot] and [controller]
    >>> out = c.update({"q": q, "qd": qd, "force": [fx, fy, fz]},
    ...                {"force": 10.0, "position": [0.5, -0.3], "velocity": [0.0, -0.13]})
    >>> out["torque"], c.internals["x_v"]

or without a file, with the ``[robot]`` table as a dict and the
``[controller]`` keys as keywords (the same keys, checks and messages as in
an experiment):

    >>> c = Icft(robot={"preset": "puma560_links_2_3", "gravity": 9.81}, period=1e-3,
    ...          force_axis="x", surface_estimate=0.5,
    ...          impedance={"mass": [2.5, 2.5], "stiffness": [250.0, 2500.0], "damping": "critical"})

``update`` returns ``{"torque": array}`` (torque-interface laws) or
``{"position": array}`` (joint set-points: admittance, fuzzy PI, force P);
``c.interface`` says which. ``c.internals`` is the last update's internals
(the names of ``/controller/state``), ``c.state`` the law's state as text
(virtual positions, integrators, learned parameters; ``None`` before the first
update), ``c.summary`` the accumulated figures,
``c.reset()`` goes back to before the first update, ``c.task_position(q)``
is the tool's task coordinates in the law's model. A predictive law (the
MPA) looks ahead along the reference continued at its velocity.

One class per kind, named after it (``icft`` → ``Icft``, ``force_p`` →
``ForceP``); ``Controller(kind, ...)`` takes the kind by name, and
``KINDS`` lists them.
"""

from ._forcectl import Controller, controller_kinds

KINDS = list(controller_kinds())


def _class_name(kind: str) -> str:
    return "".join(part.capitalize() for part in kind.split("_"))


def _make(kind: str):
    def __new__(cls, *args, **kwargs):
        return Controller.__new__(cls, kind, *args, **kwargs)

    doc = (
        f"The ``{kind}`` law, stepped by the caller: "
        f"{_class_name(kind)}(robot=None, period=0.001, experiment=None, overrides=None, **params). "
        "See the module's documentation."
    )
    return type(_class_name(kind), (Controller,), {"__new__": __new__, "__doc__": doc, "__module__": __name__})


for _kind in KINDS:
    globals()[_class_name(_kind)] = _make(_kind)

__all__ = ["Controller", "KINDS"] + [_class_name(k) for k in KINDS]
