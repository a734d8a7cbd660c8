"""``armkit dynamics``: the terms of ``D(q) qdd + C(q, qd) qd + g(q) = tau`` (notes §5), and
the dynamics section of ``armkit demo``."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..dynamics import (
    Payload,
    coriolis_matrix,
    forward_dynamics,
    inverse_dynamics,
    kinetic_energy,
    lagrangian,
    mass_matrix,
    potential_energy,
)
from ..model import Robot
from ..statics import gravity_torques, joint_torques, payload_torques
from ._common import (
    OUTPUT,
    Command,
    at_q,
    emit,
    fmt_matrix,
    fmt_vec,
    joint_arg,
    joint_out,
    q_option,
    robot_at_q,
    timed,
    vector_arg,
)

DYNAMICS = Command(
    "dynamics",
    help="D(q), C(q, qd) qd, g(q), and tau (inverse) or qdd (forward dynamics)",
    description="The terms of the equations of motion D(q) qdd + C(q, qd) qd + g(q) = tau "
    "(notes §5) at (q, qd); with --qdd the joint torques tau (recursive Newton-Euler), with "
    "--tau the joint accelerations qdd (forward dynamics). The model's armature and friction "
    "are included (--no-friction leaves friction out).",
    options=(
        q_option(),
        ("--qd", dict(metavar="QD", help="joint velocities (default 0)")),
        ("--qdd", dict(metavar="QDD", help="joint accelerations: print tau")),
        ("--tau", dict(metavar="TAU", help="joint torques (forces): print qdd")),
        ("--payload", dict(metavar="KG", help="a point mass held at the end effector")),
        ("--wrench", dict(metavar="F", help="f,f,f,n,n,n: the wrench the end effector exerts on "
                          "its environment (world axes, about the end-effector point; tau gains "
                          "J^T F)")),
        ("--no-friction", dict(action="store_true", help="leave the model's friction out")),
        *OUTPUT,
    ),
    exclusive=("--qdd", "--tau"),
)  # fmt: skip


def register(sub: Any) -> None:
    DYNAMICS.add(sub, cmd_dynamics)


def _rates(robot: Robot, text: str | None, deg: bool, what: str) -> np.ndarray:
    """Joint velocities or accelerations (deg/s, deg/s^2 for revolute joints with --deg)."""
    return np.zeros(robot.n) if text is None else joint_arg(robot, text, deg, what)


def _float(text: str, what: str) -> float:
    v = vector_arg(text, what, 1)[0]
    return float(v)


def cmd_dynamics(args: argparse.Namespace) -> int:
    robot, q = robot_at_q(args)
    deg = args.deg
    qd = _rates(robot, args.qd, deg, "--qd")
    payload = Payload(_float(args.payload, "--payload")) if args.payload else None
    F = vector_arg(args.wrench, "--wrench", 6) if args.wrench else None
    friction = not args.no_friction
    opts: dict[str, Any] = dict(payload=payload, friction=friction)

    D = mass_matrix(robot, q, payload=payload)
    Cqd = coriolis_matrix(robot, q, qd, payload=payload) @ qd
    g = gravity_torques(robot, q)
    if payload is not None:
        g = g + payload_torques(robot, q, payload.mass)
    zero = np.zeros(robot.n)
    tau_f = inverse_dynamics(robot, q, qd, zero, **opts) - inverse_dynamics(
        robot, q, qd, zero, payload=payload, friction=False
    )
    JtF = joint_torques(robot, q, F) if F is not None else zero
    bias = Cqd + g + tau_f + JtF

    unit = "deg" if deg else "rad"
    names = [f"q{i}" for i in range(1, robot.n + 1)]
    lines = [
        at_q(robot, q, deg),
        f"  qd = {fmt_vec(joint_out(robot, qd, deg))} ({unit}/s; m/s)",
        "D(q), the mass matrix (armature on the diagonal):",
        fmt_matrix(D, names, names),
        f"C(q, qd) qd (Coriolis, centrifugal) = {fmt_vec(Cqd)}",
        f"g(q) (gravity)                      = {fmt_vec(g)}",
    ]
    data: dict[str, Any] = {
        "robot": robot.name,
        "q": joint_out(robot, q, deg),
        "qd": joint_out(robot, qd, deg),
        "units": unit,
        "payload_kg": None if payload is None else payload.mass,
        "wrench": F,
        "D": D,
        "C_qd": Cqd,
        "g": g,
        "friction": tau_f,
        "JT_F": JtF,
    }
    if np.any(tau_f):
        lines.append(f"friction (viscous, Coulomb)         = {fmt_vec(tau_f)}")
    if F is not None:
        lines.append(f"J^T F (end-effector wrench)         = {fmt_vec(JtF)}")
    terms = (
        "C qd + g"
        + (" + friction" if np.any(tau_f) else "")
        + (" + J^T F" if F is not None else "")
    )
    if args.tau is not None:
        tau = joint_arg(robot, args.tau, False, "--tau")
        qdd = forward_dynamics(robot, q, qd, tau, wrench=F, **opts)
        check = np.abs(D @ qdd + bias - tau).max()
        lines += [
            f"tau (given)                         = {fmt_vec(tau)}",
            f"qdd = D^-1 (tau - ({terms})) = {fmt_vec(joint_out(robot, qdd, deg))}"
            f" ({unit}/s^2; m/s^2)",
            f"  (D qdd + {terms} - tau = {check:.1e})",
        ]
        data.update(tau=tau, qdd=joint_out(robot, qdd, deg))
    else:
        qdd = _rates(robot, args.qdd, deg, "--qdd")
        tau = inverse_dynamics(robot, q, qd, qdd, wrench=F, **opts)
        check = np.abs(D @ qdd + bias - tau).max()
        lines += [
            f"  qdd = {fmt_vec(joint_out(robot, qdd, deg))} ({unit}/s^2; m/s^2)",
            f"tau = D qdd + {terms} = {fmt_vec(tau)} (N m; N)",
            f"  (recursive Newton-Euler; the sum of the terms above differs by {check:.1e})",
        ]
        data.update(qdd=joint_out(robot, qdd, deg), tau=tau)
    emit(args, data, "\n".join(lines))
    return 0


# ------------------------------------------------------------------------ armkit demo
def demo_section(robot: Robot, q: np.ndarray, say: Any) -> None:
    """Notes §5: energies, the terms of the equations of motion, their identities."""
    from ._common import heading

    heading(say, "Dynamics: D(q) qdd + C(q, qd) qd + g(q) = tau (notes §5)")
    if not robot.has_inertia:
        say(f"{robot.name} has no inertial parameters: its dynamics are not defined.")
        return
    n = robot.n
    qd = np.linspace(0.5, -0.5, n)
    qdd = np.linspace(-1.0, 1.0, n)
    K, P, L = kinetic_energy(robot, q, qd), potential_energy(robot, q), lagrangian(robot, q, qd)
    say(f"qd = {fmt_vec(qd)}, qdd = {fmt_vec(qdd)}")
    say(f"K = 1/2 qd^T D qd = {K:.4f} J,  P = {P:.4f} J,  L = K - P = {L:.4f} J")
    D = mass_matrix(robot, q)
    say("D(q) = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi] (+ armature):")
    say(fmt_matrix(D))
    say(f"  symmetric; eigenvalues {fmt_vec(np.linalg.eigvalsh(D))} > 0")
    C = coriolis_matrix(robot, q, qd)
    g = gravity_torques(robot, q)
    tau = inverse_dynamics(robot, q, qd, qdd, friction=False)
    say(f"C(q, qd) qd = {fmt_vec(C @ qd)}")
    say(f"g(q)        = {fmt_vec(g)}")
    say(f"tau (Newton-Euler) = {fmt_vec(tau)}")
    say(f"  D qdd + C qd + g - tau = {np.abs(D @ qdd + C @ qd + g - tau).max():.1e}")
    h = 1e-6
    Ddot = (mass_matrix(robot, q + h * qd) - mass_matrix(robot, q - h * qd)) / (2 * h)
    N = Ddot - 2 * C
    say(f"dD/dt - 2C is skew-symmetric: max |N + N^T| = {np.abs(N + N.T).max():.1e} "
        f"(dD/dt by finite differences)")  # fmt: skip
    back = forward_dynamics(robot, q, qd, tau, friction=False)
    say(f"forward dynamics of that tau gives qdd back to {np.abs(back - qdd).max():.1e}")
    if any(lk.armature or lk.viscous or lk.coulomb for lk in robot.links):
        tau_m = inverse_dynamics(robot, q, qd, qdd)
        say(f"with the model's armature and friction: tau = {fmt_vec(tau_m)}")
    Q = robot.random_q(100_000, seed=1)
    QD = np.broadcast_to(qd, Q.shape)
    _, dt = timed(inverse_dynamics, robot, Q, QD, QD)
    say(f"inverse dynamics of {len(Q):,} configurations: {dt * 1e3:.1f} ms "
        f"({dt / len(Q) * 1e9:.0f} ns each)")  # fmt: skip
