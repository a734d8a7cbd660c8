"""Dynamics, library by library: the mass matrix, inverse and forward dynamics and the
Coriolis matrix (notes §5).

| | armkit | Pinocchio | Robotics Toolbox | Modern Robotics |
| --- | --- | --- | --- | --- |
| D(q) | ``mass_matrix`` | ``crba`` | ``inertia`` | ``MassMatrix`` |
| tau | ``inverse_dynamics`` | ``rnea`` | ``rne`` | ``InverseDynamics`` |
| qdd | ``forward_dynamics`` | ``aba`` | ``accel`` | ``ForwardDynamics`` |
| C(q, qd) | ``coriolis_matrix`` | ``computeCoriolisMatrix`` | ``coriolis`` | - |

The robots are the built-in ones as rigid bodies (:func:`make_robot`: armature and friction
set to zero), the common ground of the four libraries: Modern Robotics has neither,
Pinocchio's algorithms no friction. armkit's calls are its defaults, so they take the fast
path a user's call takes.
"""

from __future__ import annotations

import numpy as np

import armkit
from _adapters import Models
from _cases import Bound, Impl, Operation, armkit_into

ROBOTS = ("puma560", "panda")


def make_robot(name: str) -> armkit.Robot:
    """The built-in robot without armature and friction."""
    robot = armkit.load(name)
    links = tuple(lk.replace(armature=0.0, viscous=0.0, coulomb=0.0) for lk in robot.links)
    return robot.replace(links=links)


def symmetric(M, row):  # Pinocchio's crba fills the upper triangle of data.M only
    M = np.asarray(M)
    return np.triu(M) + np.triu(M, 1).T


# ------------------------------------------------------------------------- armkit
# One function per arity; the call timed is fn(robot, q, ...), exactly a user's call.
def armkit_q(fn):
    def bind(m: Models) -> Bound:
        robot = m.robot
        return Bound(one=fn, lead=(robot,), many=lambda Q: fn(robot, Q))

    return bind


def armkit_q_qd(fn):
    def bind(m: Models) -> Bound:
        robot = m.robot
        return Bound(one=fn, lead=(robot,), many=lambda Q, QD: fn(robot, Q, QD))

    return bind


def armkit_q_qd_x(fn):
    def bind(m: Models) -> Bound:
        robot = m.robot
        return Bound(one=fn, lead=(robot,), many=lambda Q, QD, X: fn(robot, Q, QD, X))

    return bind


# ---------------------------------------------------------------------- Pinocchio
def pin_crba(m: Models) -> Bound:
    import pinocchio as pin

    model, data = m.pinocchio.model, m.pinocchio.data
    return Bound(one=pin.crba, lead=(model, data), to_armkit=symmetric)


def pin_coriolis(m: Models) -> Bound:
    import pinocchio as pin

    model, data = m.pinocchio.model, m.pinocchio.data
    return Bound(one=pin.computeCoriolisMatrix, lead=(model, data))


def pin_q_qd_x(name: str):
    """``pin.rnea(model, data, q, qd, qdd)`` or ``pin.aba(model, data, q, qd, tau)``."""

    def bind(m: Models) -> Bound:
        import pinocchio as pin

        model, data = m.pinocchio.model, m.pinocchio.data
        return Bound(one=getattr(pin, name), lead=(model, data))

    return bind


# ------------------------------------------------------------------ Robotics Toolbox
def rtb_op(name: str, batched: bool = False):
    """``DHRobot.<name>(q, ...)``; ``batched``: it takes an (N, n) trajectory in C (rne)."""

    def bind(m: Models) -> Bound:
        fn = getattr(m.rtb, name)
        return Bound(one=fn, many=fn if batched else None)

    return bind


# ------------------------------------------------------------------ Modern Robotics
def mr_mass_matrix(m: Models) -> Bound:
    import modern_robotics as mr

    return Bound(one=mr.MassMatrix, trail=(m.mr.Mlist, m.mr.Glist, m.mr.Slist))


def mr_dynamics(name: str):
    """``InverseDynamics(q, qd, qdd, g, Ftip, ...)`` or ``ForwardDynamics(q, qd, tau, ...)``."""

    def bind(m: Models) -> Bound:
        import modern_robotics as mr

        trail = (m.mr.g, np.zeros(6), m.mr.Mlist, m.mr.Glist, m.mr.Slist)
        return Bound(one=getattr(mr, name), trail=trail)

    return bind


OPERATIONS = [
    Operation(
        "mass_matrix",
        "D(q), (n, n)",
        ("q",),
        (
            Impl("armkit", armkit_q(armkit.mass_matrix), "armkit.mass_matrix(robot, q)"),
            armkit_into(armkit.mass_matrix, "armkit.mass_matrix(robot, Q, out=D)"),
            Impl(
                "pinocchio",
                pin_crba,
                "pin.crba(model, data, q) (upper triangle; mirrored, untimed, for the check)",
            ),
            Impl("rtb DHRobot", rtb_op("inertia"), "DHRobot.inertia(q)"),
            Impl("modern_robotics", mr_mass_matrix, "mr.MassMatrix(q, Mlist, Glist, Slist)"),
        ),
    ),
    Operation(
        "inverse_dynamics",
        "tau = D qdd + C qd + g, (n,)",
        ("q", "qd", "qdd"),
        (
            Impl(
                "armkit",
                armkit_q_qd_x(armkit.inverse_dynamics),
                "armkit.inverse_dynamics(robot, q, qd, qdd)",
            ),
            armkit_into(
                armkit.inverse_dynamics, "armkit.inverse_dynamics(robot, Q, QD, QDD, out=tau)"
            ),
            Impl("pinocchio", pin_q_qd_x("rnea"), "pin.rnea(model, data, q, qd, qdd)"),
            Impl(
                "rtb DHRobot",
                rtb_op("rne", batched=True),
                "DHRobot.rne(q, qd, qdd) (C extension; batch: rne(Q, QD, QDD), looped in C)",
            ),
            Impl(
                "modern_robotics",
                mr_dynamics("InverseDynamics"),
                "mr.InverseDynamics(q, qd, qdd, g, 0, Mlist, Glist, Slist)",
            ),
        ),
    ),
    Operation(
        "forward_dynamics",
        "qdd = D^-1 (tau - C qd - g), (n,)",
        ("q", "qd", "tau"),
        (
            Impl(
                "armkit",
                armkit_q_qd_x(armkit.forward_dynamics),
                "armkit.forward_dynamics(robot, q, qd, tau)",
            ),
            armkit_into(
                armkit.forward_dynamics, "armkit.forward_dynamics(robot, Q, QD, TAU, out=qdd)"
            ),
            Impl("pinocchio", pin_q_qd_x("aba"), "pin.aba(model, data, q, qd, tau)"),
            Impl("rtb DHRobot", rtb_op("accel"), "DHRobot.accel(q, qd, tau)"),
            Impl(
                "modern_robotics",
                mr_dynamics("ForwardDynamics"),
                "mr.ForwardDynamics(q, qd, tau, g, 0, Mlist, Glist, Slist)",
            ),
        ),
    ),
    Operation(
        "coriolis_matrix",
        "C(q, qd), (n, n), Christoffel form",
        ("q", "qd"),
        (
            Impl(
                "armkit",
                armkit_q_qd(armkit.coriolis_matrix),
                "armkit.coriolis_matrix(robot, q, qd)",
            ),
            armkit_into(armkit.coriolis_matrix, "armkit.coriolis_matrix(robot, Q, QD, out=C)"),
            Impl(
                "pinocchio",
                pin_coriolis,
                "pin.computeCoriolisMatrix(model, data, q, qd)",
            ),
            Impl("rtb DHRobot", rtb_op("coriolis"), "DHRobot.coriolis(q, qd)"),
        ),
    ),
]
