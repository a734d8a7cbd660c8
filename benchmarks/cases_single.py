"""The calls beside the headline ones, on the PUMA 560: gravity torques and the energies
beside Pinocchio, statics beside armkit's own Jacobian, velocity solving and singularity
reports beside the NumPy calls a user would write instead.

| | armkit | the other |
| --- | --- | --- |
| g(q) | ``gravity_torques`` | Pinocchio ``computeGeneralizedGravity`` |
| K(q, qd) | ``kinetic_energy`` | Pinocchio ``computeKineticEnergy`` |
| P(q) | ``potential_energy`` | Pinocchio ``computePotentialEnergy`` |
| tau = J^T F | ``joint_torques`` | ``armkit.jacobian(robot, q).T @ F`` |
| qdot from J qdot = xdot | ``solve_velocity(J, xdot)`` | ``numpy.linalg.lstsq(J, xdot)`` |
| singular values of J | ``singularity(robot, q)`` | ``numpy.linalg.svd(jacobian(robot, q))`` |

For velocity solving the row's six numbers are the task velocity ``xdot`` and J is the
Jacobian at one fixed, well-conditioned configuration (a 6 x 6 system, as on the PUMA).
The robot is rigid bodies (``cases_dynamics.make_robot``), as Pinocchio models it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import armkit
from _adapters import Models
from _cases import Bound, Impl, Operation
from cases_dynamics import make_robot  # noqa: F401 (compare.py builds the robots with it)

ROBOTS = ("puma560",)
WRENCH = np.array([10.0, -5.0, 20.0, 1.0, 2.0, -0.5])  # [f; n] at the end effector


def fixed_jacobian(robot: armkit.Robot) -> np.ndarray:
    return armkit.jacobian(robot, np.array([0.1, 0.7, -2.0, 0.3, 0.9, -0.4]))


def armkit_q(fn, *trail: Any):
    def bind(m: Models) -> Bound:
        robot = m.robot
        return Bound(one=fn, lead=(robot,), trail=trail, many=lambda *b: fn(robot, *b, *trail))

    return bind


def pin_call(name: str):
    def bind(m: Models) -> Bound:
        import pinocchio as pin

        model, data = m.pinocchio.model, m.pinocchio.data
        return Bound(one=getattr(pin, name), lead=(model, data))

    return bind


def transpose_times_wrench(m: Models) -> Bound:
    robot = m.robot

    def one(q: np.ndarray) -> np.ndarray:
        return armkit.jacobian(robot, q).T @ WRENCH

    return Bound(one=one)


def armkit_solve(m: Models) -> Bound:
    J = fixed_jacobian(m.robot)
    return Bound(
        one=armkit.solve_velocity,
        lead=(J,),
        to_armkit=lambda res, row: res.qdot,
        many=lambda XD: armkit.solve_velocity(J, XD).qdot,
    )


def numpy_lstsq(m: Models) -> Bound:
    J = fixed_jacobian(m.robot)
    return Bound(one=np.linalg.lstsq, lead=(J,), trail=(None,), to_armkit=lambda r, row: r[0])


def armkit_singularity(m: Models) -> Bound:
    robot = m.robot
    return Bound(
        one=armkit.singularity,
        lead=(robot,),
        to_armkit=lambda rep, row: rep.singular_values,
    )  # no many: a singularity report is of one configuration (one calls only)


def numpy_svd(m: Models) -> Bound:
    robot = m.robot

    def one(q: np.ndarray) -> tuple:
        return np.linalg.svd(armkit.jacobian(robot, q))

    return Bound(one=one, to_armkit=lambda r, row: r[1])


OPERATIONS = [
    Operation(
        "gravity_torques",
        "g(q), (n,)",
        ("q",),
        (
            Impl("armkit", armkit_q(armkit.gravity_torques), "armkit.gravity_torques(robot, q)"),
            Impl(
                "pinocchio",
                pin_call("computeGeneralizedGravity"),
                "pin.computeGeneralizedGravity(model, data, q)",
            ),
        ),
    ),
    Operation(
        "kinetic_energy",
        "K = qd^T D(q) qd / 2, a number",
        ("q", "qd"),
        (
            Impl("armkit", armkit_q(armkit.kinetic_energy), "armkit.kinetic_energy(robot, q, qd)"),
            Impl(
                "pinocchio",
                pin_call("computeKineticEnergy"),
                "pin.computeKineticEnergy(model, data, q, qd)",
            ),
        ),
    ),
    Operation(
        "potential_energy",
        "P(q), a number",
        ("q",),
        (
            Impl("armkit", armkit_q(armkit.potential_energy), "armkit.potential_energy(robot, q)"),
            Impl(
                "pinocchio",
                pin_call("computePotentialEnergy"),
                "pin.computePotentialEnergy(model, data, q)",
            ),
        ),
    ),
    Operation(
        "joint_torques",
        "tau = J^T F for a wrench F at the end effector, (n,)",
        ("q",),
        (
            Impl(
                "armkit",
                armkit_q(armkit.joint_torques, WRENCH),
                "armkit.joint_torques(robot, q, F)",
            ),
            Impl(
                "armkit jacobian, J.T @ F",
                transpose_times_wrench,
                "armkit.jacobian(robot, q).T @ F (the Jacobian call it must stay within 2x of)",
            ),
        ),
    ),
    Operation(
        "solve_velocity",
        "qdot with J qdot = xdot, J 6 x 6",
        ("q",),
        (
            Impl("armkit", armkit_solve, "armkit.solve_velocity(J, xdot) (the row as xdot)"),
            Impl("numpy lstsq", numpy_lstsq, "numpy.linalg.lstsq(J, xdot, None)"),
        ),
    ),
    Operation(
        "singularity",
        "the singular values of J (and the report)",
        ("q",),
        (
            Impl(
                "armkit",
                armkit_singularity,
                "armkit.singularity(robot, q) (the report: rank, condition, lost directions)",
            ),
            Impl(
                "numpy svd",
                numpy_svd,
                "numpy.linalg.svd(armkit.jacobian(robot, q)) (U, s, Vt only)",
            ),
        ),
    ),
]
