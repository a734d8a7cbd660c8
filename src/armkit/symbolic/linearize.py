"""The linear model of the arm in closed form: ``A(q0, qd0)`` and ``B(q0)`` of ``d(dx)/dt =
A dx + B du`` about a state held by its own torque (as :func:`armkit.linearize` with its
default ``tau0``), from the symbolic equations of motion.

At ``tau0 = C(q0, qd0) qd0 + g(q0) + tau_f(qd0)`` the acceleration is zero, so the term
``dD/dq qdd`` drops and

    A = [[0, I], [-D^-1 d(C qd + g)/dq, -D^-1 d(C qd + tau_f)/dqd]],   B = [[0], [D^-1]]

in the joint symbols ``q1..qn``, ``qd1..qdn`` standing for ``q0``, ``qd0``. Friction: the
viscous term (Coulomb's derivative is taken as zero, as in the numeric one).
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from ..model import Robot
from .dynamics import coriolis_matrix, gravity_torques, mass_matrix
from .model import SymbolicRobot, joint_symbols

__all__ = ["linearize"]


def linearize(
    robot: Robot | SymbolicRobot,
    *,
    parameters: str | None = None,
    simplify: Any = "auto",
    friction: bool = True,
) -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]:
    """``(A, B)``: ``A (2n, 2n)`` in ``q1..qn``, ``qd1..qdn`` (the state ``q0``, ``qd0``) and
    ``B (2n, n)`` in ``q1..qn`` (see the module docstring). ``parameters``, ``simplify`` as
    :func:`armkit.symbolic.mass_matrix`; ``friction=False`` leaves the viscous term out.
    D is inverted symbolically (by LU): quick for two or three joints, slow beyond."""
    q, qd, _ = joint_symbols(robot)
    n = len(q)
    D = sp.Matrix(mass_matrix(robot, parameters=parameters, simplify=simplify))
    C = sp.Matrix(coriolis_matrix(robot, parameters=parameters, simplify=simplify))
    g = sp.Matrix(gravity_torques(robot, parameters=parameters, simplify=simplify))
    qdv = sp.Matrix(qd)
    bias = C * qdv + g
    if friction and isinstance(robot, Robot):
        bias += sp.Matrix([sp.nsimplify(lk.viscous) * qd[i] for i, lk in enumerate(robot.links)])
    dq = bias.jacobian(sp.Matrix(q))
    dqd = bias.jacobian(qdv)
    Dinv_dq = D.LUsolve(-dq)
    Dinv_dqd = D.LUsolve(-dqd)
    Dinv = D.LUsolve(sp.eye(n))
    A = sp.zeros(2 * n, 2 * n)
    A[:n, n:] = sp.eye(n)
    A[n:, :n] = Dinv_dq
    A[n:, n:] = Dinv_dqd
    B = sp.zeros(2 * n, n)
    B[n:, :] = Dinv
    if simplify is True or (simplify == "auto" and n <= 2):
        A, B = A.applyfunc(sp.simplify), B.applyfunc(sp.simplify)
    return sp.ImmutableMatrix(A), sp.ImmutableMatrix(B)
