"""Serial-chain kinematics and dynamics (forcectl-core's chain algorithms).

    >>> from forcectl.dynamics import Robot
    >>> r = Robot.from_urdf("robot.urdf", base="base_link", tip="tool0")
    >>> r.dof, r.mass_matrix(q), r.rnea(q, qd, qdd), r.gravity(q)
    >>> r.forward_kinematics(q)  # 4x4: the tip frame in the base frame
    >>> r.jacobian(q)            # 6 x dof: rows 0-2 linear velocity of the tip origin,
    ...                          # rows 3-5 angular velocity, both in the base frame

`Robot.from_urdf(path, base, tip, gravity=None)`: the movable joints from
`base` to `tip` in that order; fixed joints merged, joints off the path locked
at zero, meshes ignored. `Robot.from_dh(rows, convention="standard"|"modified",
gravity=None)`: rows `[a, alpha, d, theta]`, optionally `sigma` (0 revolute,
1 prismatic) and the link's `m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Iyz, Ixz`.
Gravity defaults to (0, 0, -9.81) m/s² in the base frame. Also:
`coriolis(q, qd)`, `forward_dynamics(q, qd, tau)`, `jdot_qdot(q, qd)`,
`joint_names`. Bad input raises ValueError naming what is wrong.
"""

from ._forcectl import dynamics as _dynamics

Robot = _dynamics.Robot

__all__ = ["Robot"]
