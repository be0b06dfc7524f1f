"""forcectl.controllers: every law stepped by the caller's loop. The step-by-step
law fed a run's logged measurements gives the run's logged commands, to the bit."""

import json
import pathlib

import numpy as np
import pytest

import forcectl
from forcectl import controllers

ROOT = pathlib.Path(__file__).resolve().parents[3]
ICFT = ROOT / "experiments" / "baptista-predictive" / "icft.toml"
FORCE_P = ROOT / "experiments" / "robust-adaptive-impedance" / "force_p_wall.toml"

PUMA = {"preset": "puma560_links_2_3", "gravity": 9.81}
START = [0.5, -0.3]
IMPEDANCE = {"mass": [2.5, 2.5], "stiffness": [250.0, 2500.0], "damping": "critical"}


def logged(path):
    """Per period: the measurement, the reference and the command, from the log."""
    from mcap.reader import make_reader

    by_topic = {}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(
            topics=["/robot/joint_state", "/sensor/wrench", "/reference"]
        ):
            by_topic.setdefault(channel.topic, []).append(json.loads(message.data))
    rows = zip(by_topic["/robot/joint_state"], by_topic["/sensor/wrench"], by_topic["/reference"])
    for js, w, r in rows:
        meas = {"q": js["position"], "qd": js["velocity"], "force": w["force"], "torque": w["torque"], "time": js["stamp"]}
        ref = {"force": r["force"], "position": r["position"], "velocity": r["velocity"]}
        yield meas, ref, js["effort"]


def test_every_kind_has_a_class():
    assert "icft" in controllers.KINDS and "mpa" in controllers.KINDS
    for kind in controllers.KINDS:
        name = "".join(p.capitalize() for p in kind.split("_"))
        assert issubclass(getattr(controllers, name), controllers.Controller)


def test_icft_stepped_by_hand_reproduces_the_run_to_the_bit(tmp_path):
    log = tmp_path / "icft.mcap"
    forcectl.run(str(ICFT), output=str(log))
    c = controllers.Icft(experiment=str(ICFT))
    assert (c.kind, c.dof, c.period, c.interface) == ("icft", 2, 0.001, "torque")
    n = 0
    for meas, ref, effort in logged(log):
        out = c.update(meas, ref)
        assert list(out["torque"]) == effort, f"period {n}"
        n += 1
    assert n == 3000
    assert "x_v" in c.internals


def test_a_position_interface_law_returns_set_points(tmp_path):
    log = tmp_path / "force_p.mcap"
    r = forcectl.run(str(FORCE_P), output=str(log))
    c = controllers.ForceP(experiment=str(FORCE_P))
    assert c.interface == "position"
    q_c = None
    for k, (meas, ref, _) in enumerate(logged(log)):
        out = c.update(meas, ref)
        q_c = out["position"]
        assert list(q_c) == c.internals["q_c"]
        if k == 200:
            break
    assert q_c is not None and r.metrics["steps"] > 200


def test_built_from_dicts_and_reset():
    c = controllers.Icft(robot=PUMA, start=START, period=1e-3, force_axis="x", surface_estimate=0.5, impedance=IMPEDANCE)
    assert c.internals == {} and c.state is None
    q = np.array([-0.5, 1.9])
    meas = {"q": q, "qd": [0.0, 0.0], "force": [3.0, 0.0, 0.0]}
    ref = {"force": 10.0, "position": [0.5, -0.3]}
    forces = [3.0, 6.0, 12.0]
    sequence = [c.update({**meas, "force": [f, 0.0, 0.0]}, ref)["torque"] for f in forces]
    first = sequence[0]
    assert first.shape == (2,) and np.all(np.isfinite(first))
    assert "x_v" in c.state
    c.reset()
    assert c.state is None
    again = [c.update({**meas, "force": [f, 0.0, 0.0]}, ref)["torque"] for f in forces]
    assert all(np.array_equal(a, b) for a, b in zip(sequence, again))
    x = c.task_position(q)
    assert x.shape == (2,)
    # the generic class takes the kind by name
    g = controllers.Controller("icft", robot=PUMA, start=START, force_axis="x", surface_estimate=0.5, impedance=IMPEDANCE)
    assert np.array_equal(g.update(meas, ref)["torque"], first)


def test_bad_input_says_what_and_where():
    with pytest.raises(ValueError, match="controller.impedance.mass"):
        controllers.Icft(robot=PUMA, start=START, force_axis="x", surface_estimate=0.5,
                         impedance={"mass": [-2.5, 2.5], "stiffness": [250.0, 2500.0]})
    with pytest.raises(ValueError, match=r"start=\[x, y\]"):
        controllers.Icft(robot=PUMA, surface_estimate=0.5, impedance=IMPEDANCE)
    with pytest.raises(ValueError, match="unknown controller kind"):
        controllers.Controller("pid", robot=PUMA)
    with pytest.raises(ValueError, match="robot="):
        controllers.Icft(surface_estimate=0.5, impedance=IMPEDANCE)
    with pytest.raises(ValueError, match="not \"mpa\""):
        controllers.Mpa(experiment=str(ICFT))
    with pytest.raises(ValueError, match="period"):
        controllers.Icft(robot=PUMA, start=START, period=0.0, surface_estimate=0.5, impedance=IMPEDANCE)
    c = controllers.Icft(robot=PUMA, start=START, surface_estimate=0.5, impedance=IMPEDANCE)
    with pytest.raises(ValueError, match="q: expected 2 values"):
        c.update({"q": [0.1], "qd": [0.0, 0.0]}, {"force": 1.0, "position": [0.5, -0.3]})
    with pytest.raises(ValueError, match=r"position: expected 2 values"):
        c.update({"q": [0.1, 1.0], "qd": [0.0, 0.0]}, {"force": 1.0, "position": [0.5, -0.3, 0.0]})
    with pytest.raises(KeyError, match="force"):
        c.update({"q": [0.1, 1.0], "qd": [0.0, 0.0]}, {"position": [0.5, -0.3]})
