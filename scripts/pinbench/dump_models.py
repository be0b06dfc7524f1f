#!/usr/bin/env python3
"""Writes each robot as Pinocchio parses it (through the `pin` wheel's own
URDF parser, fingers locked where asked) to a plain text file that
bench.cpp rebuilds the model from, together with the benchmark state and
Pinocchio's results at that state (for bench.cpp to check itself against).

    dump_models.py OUT_DIR name=URDF[,lock=joint1;joint2] ...

The state is the one benches/dynamics.rs uses, per joint i = 0..nv-1:
    q_i = 0.8 sin(1.3 i + 0.5),  v_i = 1.2 cos(0.7 i + 0.2),  a_i = 0.3 i - 0.5
and tau = rnea(q, v, a), the input of forward dynamics (which must give a back).

File format (whitespace separated): `nq nv njoints`, then one line per joint
`type parent R00 R01 R02 R10 .. R22 px py pz sx sy sz m cx cy cz Ixx Ixy Iyy Ixz Iyz Izz`
(placement in the parent joint's frame, the 1-dof axis from the joint's motion
subspace, the body's mass, centre of mass and inertia about it), then the lines
`q`, `v`, `a`, `tau`, `ddq` (Pinocchio's aba at tau) and `M` (row-major, full).
"""
import sys

import numpy as np
import pinocchio as pin


def state(nv):
    i = np.arange(nv, dtype=float)
    return 0.8 * np.sin(1.3 * i + 0.5), 1.2 * np.cos(0.7 * i + 0.2), 0.3 * i - 0.5


def load(spec):
    name, rest = spec.split("=", 1)
    path, _, lock = rest.partition(",lock=")
    model = pin.buildModelFromUrdf(path)
    if lock:
        ids = []
        for j in lock.split(";"):
            if not model.existJointName(j):
                sys.exit(f"{path}: no joint `{j}` to lock")
            ids.append(model.getJointId(j))
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return name, model


def pin_q(model, q):
    """One angle per joint as Pinocchio's configuration (cos, sin for continuous joints)."""
    out = []
    for k, j in enumerate(model.joints[1:]):
        out += [np.cos(q[k]), np.sin(q[k])] if j.nq == 2 else [q[k]]
    return np.array(out)


def dump(out_dir, spec):
    name, model = load(spec)
    if model.nv != model.njoints - 1:
        sys.exit(f"{name}: only 1-dof joints are supported (nv {model.nv}, joints {model.njoints - 1})")
    q, v, a = state(model.nv)
    qp = pin_q(model, q)
    data = model.createData()
    tau = pin.rnea(model, data, qp, v, a).copy()
    ddq = pin.aba(model, data, qp, v, tau).copy()
    m = pin.crba(model, data, qp).copy()
    m = np.triu(m) + np.triu(m, 1).T
    fmt = lambda xs: " ".join(repr(float(x)) for x in np.ravel(xs))
    lines = [f"{model.nq} {model.nv} {model.njoints - 1}"]
    for i in range(1, model.njoints):
        j = model.joints[i]
        jd = j.createData()
        j.calc(jd, qp)
        s = np.array(jd.S).ravel()  # (linear, angular)
        axis = s[3:] if np.linalg.norm(s[3:]) > 0 else s[:3]
        typ = j.shortname().removeprefix("JointModel")
        x = model.jointPlacements[i]
        body = model.inertias[i]
        ic = body.inertia
        lines.append(
            f"{typ} {model.parents[i]} {fmt(x.rotation)} {fmt(x.translation)} {fmt(axis)} "
            f"{fmt([body.mass])} {fmt(body.lever)} "
            f"{fmt([ic[0, 0], ic[0, 1], ic[1, 1], ic[0, 2], ic[1, 2], ic[2, 2]])}"
        )
    for key, val in [("q", qp), ("v", v), ("a", a), ("tau", tau), ("ddq", ddq), ("M", m)]:
        lines.append(f"{key} {fmt(val)}")
    with open(f"{out_dir}/{name}.model", "w") as f:
        f.write("\n".join(lines) + "\n")
    joints = " ".join(j.shortname().removeprefix("JointModel") for j in model.joints[1:])
    print(f"# {name}: {model.njoints - 1} joints ({joints}), |tau| {np.linalg.norm(tau):.6g}, |M| {np.linalg.norm(m):.6g}")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    for spec in sys.argv[2:]:
        dump(sys.argv[1], spec)
