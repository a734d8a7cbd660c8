"""``armkit velocity | singular | ik``: solving xdot = J qdot, singularities, inverse kinematics."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .._inputs import TWIST_ROWS, task_rows
from ._common import (
    OUTPUT,
    Command,
    Option,
    UsageError,
    at_q,
    emit,
    fmt_vec,
    joint_arg,
    joint_out,
    joint_units,
    link_point,
    link_point_options,
    q_option,
    robot_arg,
    robot_at_q,
    vector_arg,
)

#: ``--rows``: which rows of the task (of J) to take.
ROWS: Option = ("--rows", dict(metavar="ROWS", help="task rows: names (vx,vy,vz,wx,wy,wz; "
                "x,y,z; position; orientation) or indices 0-5, comma-separated"))  # fmt: skip
VELOCITY = Command(
    "velocity",
    help="joint velocities for a task velocity: solve xdot = J qdot (notes §1)",
    description="Solve xdot = J qdot for qdot and say whether the answer is exact: the inverse "
    "(square J), the left pseudoinverse (tall: maybe no exact solution) or the right "
    "pseudoinverse (fat: the minimum-norm solution).",
    options=(
        q_option(),
        ("--xdot", dict(required=True, metavar="V", help="task velocity, one value per row in "
                        "--rows (default all six: vx,vy,vz,wx,wy,wz; m/s and rad/s)")),
        ROWS,
        *link_point_options("the point whose velocity is asked for"),
        ("--method", dict(choices=["auto", "inverse", "left_pinv", "right_pinv", "svd", "damped"],
                          default="auto", help="how to solve (default auto: chosen from J's "
                          "shape and rank)")),
        ("--damping", dict(type=float, metavar="L", help="damped least squares, lambda")),
        *OUTPUT,
    ),
)  # fmt: skip
SINGULAR = Command(
    "singular",
    help="singularity report at q: rank, singular values, lost directions",
    description="Rank, singular values, manipulability, condition number, the task directions "
    "the arm cannot move in and the joint motions that move nothing, for J and for J_v and "
    "J_w separately.",
    options=(q_option(), ROWS, *link_point_options(), *OUTPUT),
)
IK = Command(
    "ik",
    help="inverse kinematics: q for a target position (and orientation)",
    description="Numerical inverse kinematics (damped Newton / Levenberg-Marquardt with joint "
    "limits and random restarts). With three target values only the position is matched.",
    options=(
        ("--target", dict(required=True, metavar="X,Y,Z[,R,P,Y]", help="target position (m) "
                          "and optionally roll, pitch, yaw (rad, or deg with --deg)")),
        q_option("--q0", required=False),
        ROWS,
        ("--tol", dict(type=float, default=1e-10, help="error tolerance (default 1e-10)")),
        ("--seed", dict(type=int, default=0, help="seed of the random restarts")),
        *OUTPUT,
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    VELOCITY.add(sub, cmd_velocity)
    SINGULAR.add(sub, cmd_singular)
    IK.add(sub, cmd_ik)


def _rows(text: str | None) -> tuple[int, ...]:
    if text is None:
        return tuple(range(6))
    items: list[Any] = [t.strip() for t in text.split(",") if t.strip()]
    return task_rows([int(t) if t.lstrip("-").isdigit() else t for t in items], name="--rows")


def cmd_velocity(args: argparse.Namespace) -> int:
    from ..velocity import joint_velocity

    robot, q = robot_at_q(args)
    idx = _rows(args.rows)
    xdot = vector_arg(args.xdot, "--xdot")
    if len(xdot) not in (len(idx), 6):
        raise UsageError(
            f"--xdot needs {len(idx)} values (rows {','.join(TWIST_ROWS[i] for i in idx)}); "
            f"got {len(xdot)}"
        )
    link, point, where = link_point(args)
    sol = joint_velocity(
        robot,
        q,
        xdot,
        rows=list(idx),
        link=link,
        point=point,
        method=args.method,
        damping=args.damping,
    )
    rows = [TWIST_ROWS[i] for i in idx]
    xdot_rows = xdot if len(xdot) == len(idx) else xdot[list(idx)]
    qdot = joint_out(robot, sol.qdot, args.deg)
    units = [u + "/s" for u in joint_units(robot, args.deg)]
    text = "\n".join(
        [
            at_q(robot, q, args.deg),
            f"task rows {', '.join(rows)} of {where}: xdot = {fmt_vec(xdot_rows)}",
            f"qdot = {fmt_vec(qdot)} ({', '.join(dict.fromkeys(units))})",
            f"method {sol.method}; exact: {'yes' if sol.exact else 'NO'}; residual "
            f"|J qdot - xdot| = {sol.residual:.3g}; rank {sol.rank}; condition {sol.condition:.3g}"
            + (f"; damping {sol.damping:.3g}" if sol.damping else ""),
            sol.explain(),
        ]
    )
    emit(
        args,
        {
            "robot": robot.name,
            "q": joint_out(robot, q, args.deg),
            "rows": rows,
            "xdot": xdot_rows,
            "qdot": qdot,
            "qdot_units": units,
            "method": sol.method,
            "exact": sol.exact,
            "residual": sol.residual,
            "rank": sol.rank,
            "condition": sol.condition,
            "tolerance": sol.tolerance,
            "damping": sol.damping,
            "singular_values": sol.singular_values,
        },
        text,
    )
    return 0


def _report_dict(rep: Any) -> dict[str, Any]:
    d = {
        "rows": list(rep.rows),
        "rank": rep.rank,
        "is_singular": rep.is_singular,
        "singular_values": rep.singular_values,
        "manipulability": rep.manipulability,
        "condition": rep.condition,
        "tolerance": rep.tolerance,
        "lost_directions": rep.lost_directions.T,
        "null_motions": rep.null_motions.T,
        "ellipsoid_axes": rep.ellipsoid_axes.T,
    }
    return d


def cmd_singular(args: argparse.Namespace) -> int:
    from ..singularity import singularity

    robot, q = robot_at_q(args)
    idx = _rows(args.rows)
    link, point, where = link_point(args)
    rep = singularity(robot, q, rows=list(idx), link=link, point=point)
    # explain() holds the reports of J_v and J_w of a full twist Jacobian: printed once
    lines = [at_q(robot, q, args.deg), f"J of {where}:", rep.explain()]
    data = {"robot": robot.name, "q": joint_out(robot, q, args.deg), **_report_dict(rep)}
    if rep.linear is not None and rep.angular is not None:
        data["linear"] = _report_dict(rep.linear)
        data["angular"] = _report_dict(rep.angular)
    emit(args, data, "\n".join(lines))
    return 0


def _indent(text: str) -> str:
    return "\n".join("  " + line for line in text.splitlines())


def cmd_ik(args: argparse.Namespace) -> int:
    from ..ik import ik
    from ..kinematics import fk
    from ..transforms import transform_from_xyz_rpy

    robot = robot_arg(args)
    target = vector_arg(args.target, "--target")
    if len(target) not in (3, 6):
        raise UsageError(
            f"--target needs 3 values (x,y,z: position only) or 6 (x,y,z,roll,pitch,yaw); "
            f"got {len(target)}"
        )
    rpy = np.radians(target[3:]) if args.deg else target[3:]
    T = transform_from_xyz_rpy(target[:3], rpy if len(rpy) else np.zeros(3))
    rows = _rows(args.rows) if args.rows else (tuple(range(6)) if len(target) == 6 else (0, 1, 2))
    if len(target) == 3 and any(i >= 3 for i in rows):
        raise UsageError("--rows asks for orientation rows but --target gives no orientation")
    q0 = joint_arg(robot, args.q0, args.deg, "--q0") if args.q0 else None
    if not (np.isfinite(args.tol) and args.tol > 0):
        raise UsageError(f"--tol must be a positive number; got {args.tol}")
    res = ik(robot, T, q0=q0, rows=list(rows), tol=args.tol, seed=args.seed)
    T_q = fk(robot, res.q)
    qout = joint_out(robot, res.q, args.deg)
    text = "\n".join(
        [
            f"{robot.name}: target {fmt_vec(target)} (rows {', '.join(res.rows)})",
            f"{'solved' if res.success else 'NOT solved'} after {res.iterations} iterations "
            f"({res.attempts} attempt(s)): error {res.error:.2e} (position "
            f"{res.position_error:.2e} m, orientation {res.orientation_error:.2e} rad)",
            f"q = {fmt_vec(qout, 6)} ({'deg' if args.deg else 'rad'}; m for prismatic)",
            f"fk(q) position: {fmt_vec(T_q[:3, 3], 6)}",
        ]
    )
    emit(
        args,
        {
            "robot": robot.name,
            "target": target,
            "rows": list(res.rows),
            "success": res.success,
            "q": qout,
            "q_units": joint_units(robot, args.deg),
            "error": res.error,
            "position_error": res.position_error,
            "orientation_error": res.orientation_error,
            "iterations": res.iterations,
            "attempts": res.attempts,
            "T_world_ee": T_q,
        },
        text,
    )
    return 0 if res.success else 1


def _shape(m: int, n: int) -> str:
    return "square" if m == n else ("tall" if m > n else "fat")


def demo_section(robot: Any, q: np.ndarray, say: Any) -> None:
    """``armkit demo``: notes §1 on the toured robot, its singularities, and IK."""

    from ..ik import ik
    from ..kinematics import fk, jacobian
    from ..singularity import singularity
    from ..velocity import joint_velocity, solve_velocity
    from ._common import heading, timed

    heading(say, "Velocity kinematics: solving xdot = J qdot (notes §1)")
    J = jacobian(robot, q)
    xdot = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    sol = solve_velocity(J, xdot)
    say(
        f"J is 6 x {robot.n} ({_shape(6, robot.n)}); move the end effector at 0.1 m/s "
        "along x, no rotation:"
    )
    say(f"  qdot = {fmt_vec(sol.qdot)} (method {sol.method}, exact {sol.exact})")
    say(f"  check: J qdot = {fmt_vec(J @ sol.qdot)}")
    say(f"  {sol.explain()}")
    pos = joint_velocity(robot, q, xdot[:3], rows="position")
    say(f"position rows only (the notes' simple case, 3 x {robot.n}, {_shape(3, robot.n)}):")
    say(f"  qdot = {fmt_vec(pos.qdot)} (method {pos.method}, exact {pos.exact})")
    say(f"  {pos.explain()}")
    if robot.n > 2:
        tall = solve_velocity(J[:, :2], xdot)
        say("with only joints 1 and 2 free (6 x 2, tall), the same xdot:")
        say(f"  qdot = {fmt_vec(tall.qdot)}: exact {tall.exact}, residual {tall.residual:.4f}")
        say(f"  {tall.explain()}")

    heading(say, "Singularities: where J loses rank")
    rep = singularity(robot, q)
    say(f"at the tour pose: {rep.explain()}")
    if robot.name == "puma560":
        q_wrist = q.copy()
        q_wrist[4] = 0.0
        say("with the wrist aligned (q5 = 0: joints 4 and 6 on one axis):")
        say(_indent(singularity(robot, q_wrist).explain()))

    heading(say, "Inverse kinematics: damped Newton steps on the pose error")
    Q = robot.random_q(1000, seed=3)
    T = fk(robot, Q)
    res, dt = timed(ik, robot, T)
    say(
        f"1,000 random reachable targets: {np.mean(res.success):.1%} solved, max error "
        f"{np.max(res.error[res.success]):.1e}, median {np.median(res.iterations):.0f} "
        f"iterations, {dt / len(Q) * 1e6:.0f} us per target (batched)"
    )
