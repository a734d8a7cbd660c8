"""``armkit linearize``: the linear model ``d(dx)/dt = A dx + B du`` of the arm about a state
(:func:`armkit.linearize`): A, B, the poles and whether the state is an equilibrium."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..linear import linearize
from ._common import add_output, add_q, add_robot, emit, fmt_matrix, fmt_vec, joint_arg, robot_arg


def register(sub: Any) -> None:
    p = sub.add_parser(
        "linearize",
        help="A, B of the linear model about a state, its poles, and whether it is an equilibrium",
        description="The linear model d(dx)/dt = A dx + B du of the equations of motion "
        "about the state x0 = [q; qd] (x = [q; qd], u = tau), from the exact derivatives of "
        "the dynamics: A = [[0, I], [dqdd/dq, dqdd/dqd]], B = [[0], [D^-1]]. The torque is "
        "the one that holds the state unless --tau gives one. Prints A, B, the eigenvalues "
        "of A (a positive real part: a mode that grows) and whether the state is an "
        "equilibrium.",
    )
    add_robot(p)
    add_q(p)
    p.add_argument("--qd", metavar="QD", help="joint velocities (default 0: at rest)")
    p.add_argument("--tau", metavar="TAU", help="the joint torques (default: those that hold "
                   "the state, inverse dynamics at qdd = 0)")  # fmt: skip
    p.add_argument("--no-friction", action="store_true", help="leave the model's friction out")
    add_output(p)
    p.set_defaults(func=cmd_linearize)


def cmd_linearize(args: argparse.Namespace) -> int:
    robot = robot_arg(args)
    q = joint_arg(robot, args.q, args.deg)
    qd = None if args.qd is None else joint_arg(robot, args.qd, args.deg, "--qd")
    tau = None if args.tau is None else joint_arg(robot, args.tau, False, "--tau")
    lin = linearize(robot, q, qd, tau, friction=not args.no_friction)
    n = robot.n
    states = [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
    inputs = [f"tau{i}" for i in range(1, n + 1)]
    lam = lin.eigenvalues
    poles = ", ".join(_complex(z) for z in lam)
    tol = 1e-6 * max(1.0, float(np.abs(lam).max()))  # (eig of a defective zero: noise)
    growing = int(np.sum(lam.real > tol))
    verdict = "is an equilibrium" if lin.is_equilibrium else "is NOT an equilibrium"
    why = "" if lin.is_equilibrium else (
        " (it moves: qd != 0)" if np.any(lin.qd0) else
        f" (qdd = {fmt_vec(lin.qdd0)} under this tau)"
    )  # fmt: skip
    lines = [
        f"{robot.name} about q = {fmt_vec(lin.q0)}, qd = {fmt_vec(lin.qd0)}, "
        f"tau0 = {fmt_vec(lin.tau0)} (rad, rad/s, N m; m, m/s, N for prismatic joints)",
        f"the state {verdict}{why}",
        "A (x = [q; qd]):",
        fmt_matrix(lin.A, states, states),
        "B (u = tau):",
        fmt_matrix(lin.B, states, inputs),
        f"eigenvalues of A: {poles}",
        f"  {growing} with a positive real part: "
        + ("unstable about this state" if growing else "no mode grows"),
        f"controllable: {lin.controllable} (rank {lin.controllability_rank} of {2 * n})",
    ]
    data = {
        "robot": robot.name,
        "q": lin.q0,
        "qd": lin.qd0,
        "tau0": lin.tau0,
        "equilibrium": lin.is_equilibrium,
        "A": lin.A,
        "B": lin.B,
        "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "controllable": lin.controllable,
    }
    emit(args, data, "\n".join(lines))
    return 0


def _complex(z: complex) -> str:
    if abs(z.imag) <= 1e-12 * max(1.0, abs(z)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"
