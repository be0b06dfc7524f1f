"""forcectl.dynamics.Robot against Pinocchio (PyPI `pin`), an independent
implementation, on real robot URDFs from example-robot-data (PyPI
`example-robot-data`) and on forcectl's hand-written PA10 URDF.

Mass matrix, inverse dynamics (RNEA), gravity, forward kinematics and the
geometric Jacobian (LOCAL_WORLD_ALIGNED: linear velocity of the tip origin
and angular velocity, base axes) at random states agree to 1e-9 relative to
the largest entry.

Run as a script to time Pinocchio beside forcectl through Python:
    python3 tests/python/test_dynamics_parity.py
"""

import importlib.metadata
import pathlib
import timeit

import numpy as np
import pytest

import forcectl.dynamics as fd

pin = pytest.importorskip("pinocchio") if __name__ != "__main__" else __import__("pinocchio")

REPO = pathlib.Path(__file__).resolve().parents[2]
TOL = 1e-9


def erd_robots():
    dist = importlib.metadata.distribution("example-robot-data")
    return pathlib.Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


# name: (URDF path relative to example-robot-data's robots/ or absolute, base, tip, joints locked in Pinocchio)
ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "world", "tool0", []),
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        ["panda_finger_joint1", "panda_finger_joint2"],
    ),
    "kinova_j2s6s200": ("kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector", []),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "world", "link_eef", []),
    "pa10": (str(REPO / "crates/sim/tests/data/pa10.urdf"), "base_link", "flange", []),
}


def urdf_path(rel):
    p = pathlib.Path(rel)
    return p if p.is_absolute() else erd_robots() / rel


def load(name):
    rel, base, tip, locked = ROBOTS[name]
    path = urdf_path(rel)
    robot = fd.Robot.from_urdf(str(path), base=base, tip=tip)
    model = pin.buildModelFromUrdf(str(path))
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return robot, model, tip


def to_pin_q(model, q):
    """Our q (one angle per joint) as Pinocchio's configuration (cos, sin for continuous joints)."""
    out = []
    for k, j in enumerate(model.joints[1:]):
        if j.nq == 2:
            out += [np.cos(q[k]), np.sin(q[k])]
        else:
            out.append(q[k])
    return np.array(out)


def rel_err(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def pin_all(model, data, fid, qp, v, a):
    m = pin.crba(model, data, qp).copy()
    m = np.triu(m) + np.triu(m, 1).T
    tau = pin.rnea(model, data, qp, v, a).copy()
    g = pin.computeGeneralizedGravity(model, data, qp).copy()
    pin.framesForwardKinematics(model, data, qp)
    fk = data.oMf[fid].homogeneous.copy()
    jac = pin.computeFrameJacobian(model, data, qp, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()
    return m, tau, g, fk, jac


@pytest.mark.parametrize("name", list(ROBOTS))
def test_parity_with_pinocchio(name):
    robot, model, tip = load(name)
    data = model.createData()
    fid = model.getFrameId(tip)
    assert robot.dof == model.nv
    assert robot.joint_names == list(model.names)[1:]
    rng = np.random.default_rng(20240605)
    worst = dict(M=0.0, rnea=0.0, g=0.0, fk=0.0, J=0.0)
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        v = rng.uniform(-2, 2, robot.dof)
        a = rng.uniform(-5, 5, robot.dof)
        qp = to_pin_q(model, q)
        m, tau, g, fk, jac = pin_all(model, data, fid, qp, v, a)
        worst["M"] = max(worst["M"], rel_err(robot.mass_matrix(q), m))
        worst["rnea"] = max(worst["rnea"], rel_err(robot.rnea(q, v, a), tau))
        worst["g"] = max(worst["g"], rel_err(robot.gravity(q), g))
        worst["fk"] = max(worst["fk"], rel_err(robot.forward_kinematics(q), fk))
        worst["J"] = max(worst["J"], rel_err(robot.jacobian(q), jac))
    print(name, {k: f"{v:.1e}" for k, v in worst.items()})
    assert all(w < TOL for w in worst.values()), (name, worst)


def test_forward_dynamics_and_coriolis_consistent():
    robot, _, _ = load("panda")
    rng = np.random.default_rng(7)
    q, v, tau = rng.normal(size=(3, robot.dof))
    qdd = robot.forward_dynamics(q, v, tau)
    assert np.allclose(robot.rnea(q, v, qdd), tau, atol=1e-9)
    c = robot.coriolis(q, v)
    assert np.allclose(robot.rnea(q, v, np.zeros(robot.dof)), c + robot.gravity(q), atol=1e-12)


def test_pa10_dh_matches_urdf():
    h = np.pi / 2
    # [LlamaPA10] Table 7.2 with the inertias of crates/sim/tests/data/pa10.urdf (assumed values)
    rows = [
        [0.0, 0.0, 0.317, 0.0, 0.0, 9.78, 0.0, 0.01, -0.09, 0.15, 0.15, 0.05, 0.0, 0.002, 0.0],
        [0.0, -h, 0.0, -h, 0.0, 8.41, 0.2, 0.0, 0.03, 0.035, 0.29, 0.28, 0.002, 0.0, 0.001],
        [0.45, 0.0, 0.0, h, 0.0, 3.51, 0.0, -0.18, 0.02, 0.08, 0.012, 0.08, 0.0, 0.001, 0.0],
        [0.0, h, 0.48, 0.0, 0.0, 4.31, 0.0, 0.01, -0.12, 0.05, 0.05, 0.01, 0.0, 0.0, 0.0],
        [0.0, -h, 0.0, 0.0, 0.0, 3.45, 0.0, -0.03, 0.0, 0.015, 0.01, 0.015, 0.0, 0.0, 0.0],
        [0.0, h, 0.07, 0.0, 0.0, 1.46, 0.0, 0.0, -0.02, 0.003, 0.003, 0.002, 0.0, 0.0, 0.0],
    ]
    d = fd.Robot.from_dh(rows, convention="modified")
    u, _, _ = load("pa10")
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v, a = rng.uniform(-3, 3, size=(3, 6))
        assert rel_err(d.forward_kinematics(q), u.forward_kinematics(q)) < 1e-12
        assert rel_err(d.jacobian(q), u.jacobian(q)) < 1e-12
        assert rel_err(d.mass_matrix(q), u.mass_matrix(q)) < 1e-12
        assert rel_err(d.rnea(q, v, a), u.rnea(q, v, a)) < 1e-12


def test_bad_input_raises_value_error_naming_the_problem(tmp_path):
    robot, _, _ = load("ur5")
    with pytest.raises(ValueError, match="q has 5 entries; the robot has 6 joints"):
        robot.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="qdd has 7 entries"):
        robot.rnea(np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match="no tip link `nowhere`"):
        fd.Robot.from_urdf(str(urdf_path(ROBOTS["ur5"][0])), base="world", tip="nowhere")
    with pytest.raises(ValueError, match="D-H row 2 has 3 values"):
        fd.Robot.from_dh([[0, 0, 0.1, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match="unknown D-H convention `craigish`"):
        fd.Robot.from_dh([[0, 0, 0.1, 0]], convention="craigish")
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="b"><link name="a"/><link name="b"><inertial><mass value="-1"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>'
    )
    with pytest.raises(ValueError, match="link `b` has mass -1"):
        fd.Robot.from_urdf(str(bad), base="a", tip="b")


def timing_report(number=20000):
    """Per-call times (µs) of Pinocchio and forcectl from Python, same states."""
    print(f"{'robot':<18}{'dof':>4}{'pin rnea':>10}{'pin crba':>10}{'fc rnea':>10}{'fc crba':>10}")
    for name in ["pa10", "ur5", "panda", "xarm7"]:
        robot, model, _ = load(name)
        data = model.createData()
        rng = np.random.default_rng(0)
        q, v, a = rng.uniform(-1, 1, size=(3, robot.dof))
        qp = to_pin_q(model, q)
        t = {}
        for key, fn in {
            "pin rnea": lambda: pin.rnea(model, data, qp, v, a),
            "pin crba": lambda: pin.crba(model, data, qp),
            "fc rnea": lambda: robot.rnea(q, v, a),
            "fc crba": lambda: robot.mass_matrix(q),
        }.items():
            t[key] = min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6
        print(f"{name:<18}{robot.dof:>4}" + "".join(f"{t[k]:>10.2f}" for k in t))


if __name__ == "__main__":
    timing_report()
