"""The regressor ``Y(q, qd, qdd)``: ``tau = Y pi`` with ``pi`` the inertial parameters
(:func:`armkit.inertial_parameters`), from one compiled pass of Newton-Euler
(:mod:`armkit._kernels.regressor`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._dispatch import call, fast, kernels
from .._inputs import broadcast_joint_arrays, check_robot, flag, output
from ..model import Robot
from .parameters import per_link

__all__ = ["regressor"]

Array = NDArray[np.float64]
#: The single-call entry of each choice of columns (friction, armature).
ENTRIES = {
    (False, False): "regressor",
    (False, True): "regressor_armature",
    (True, False): "regressor_friction",
    (True, True): "regressor_friction_armature",
}
_FAST = {key: fast[name] for key, name in ENTRIES.items()}


def regressor(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    *,
    friction: bool = False,
    armature: bool = False,
    out: Array | None = None,
) -> Array:
    """The joint-torque regressor ``Y``, shape ``(..., n, p)``: ``Y @ pi ==
    inverse_dynamics(robot, q, qd, qdd, friction=friction, armature=armature)`` for the
    robot's parameters ``pi = inertial_parameters(robot, friction=..., armature=...)``,
    and for any other parameters of the same geometry (``tau`` is linear in them).

    Column block i (``p / n`` columns) holds link i's parameters, in frame {i} about its
    origin (``m, m c, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz``; then ``fv, fc`` with
    ``friction=True``, ``Ia`` with ``armature=True``); row j is joint j, so the block is
    zero above its diagonal (a joint carries only the links beyond it). It is computed in
    one Newton-Euler pass per configuration: each link's twist and acceleration give the
    wrench it needs, linear in its ten parameters, and each joint's twist projects it.
    The link masses are not read: a robot with geometry alone has a regressor.

    Args:
        robot: the manipulator.
        q, qd, qdd: ``(n,)`` or ``(..., n)``, broadcasting together.
        friction, armature: add each joint's friction columns (``qd_j``,
            ``sign(qd_j)``) and armature column (``qdd_j``).
        out: an array of the result's shape to write into and return (as in
            :func:`armkit.mass_matrix`).
    """
    if out is None and type(friction) is bool and type(armature) is bool:
        if isinstance(robot, Robot):
            Y = _FAST[friction, armature](robot.packed, q, qd, qdd)
            if Y is not None:
                return Y.reshape(robot.n, -1)
    check_robot(robot)
    friction, armature = flag(friction, "friction"), flag(armature, "armature")
    (Q, QD, QDD), bshape = broadcast_joint_arrays(robot, q=q, qd=qd, qdd=qdd)
    n, width = robot.n, per_link(friction, armature)
    Y = output(out, (*bshape, n, n * width), "regressor", Q, QD, QDD)
    call("regressor", kernels().regressor.regressor, Q.shape[0], robot.packed, Q, QD, QDD,
         Y.reshape(-1, n, n, width), names=("q", "qd", "qdd"), batch=bshape)  # fmt: skip
    return Y
