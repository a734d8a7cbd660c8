"""``armkit statics``: the joint torques that hold a wrench, a payload and the arm's weight."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..statics import (
    gravity_torques,
    joint_torques,
    payload_capacity,
    payload_torques,
    wrench_from_torques,
)
from ._common import (
    OUTPUT,
    Command,
    UsageError,
    emit,
    fmt_vec,
    joint_out,
    joint_units,
    link_point,
    link_point_options,
    q_option,
    robot_at_q,
    vector_arg,
)

STATICS = Command(
    "statics",
    help="joint torques tau = J^T F for a wrench, a payload and the arm's weight (§4)",
    description="Joint torques (forces for prismatic joints) that hold the robot still. By "
    "default the force/moment is what the robot exerts on its environment (the notes' 'way "
    "one'); with --applied it is applied to the robot ('way two').",
    options=(
        q_option(),
        ("--force", dict(metavar="FX,FY,FZ", help="force f (N), world axes")),
        ("--moment", dict(metavar="NX,NY,NZ", help="moment n (N m), world axes")),
        *link_point_options("the wrench or payload"),
        ("--applied", dict(action="store_true", help="the wrench is applied to the robot")),
        ("--payload", dict(metavar="M", type=str, help="hold a point mass of M kg there")),
        ("--gravity", dict(action="store_true", help="add g(q), the arm's own weight")),
        ("--capacity", dict(action="store_true", help="the largest payload there within the "
                            "robot's tau_max (own weight included)")),
        ("--tau-max", dict(metavar="T1,...", help="torque limits for --capacity: one per joint, "
                           "or one for every joint")),
        ("--tau", dict(metavar="T1,...", help="inverse statics: the wrench these joint torques "
                       "make the robot exert (solves J^T F = tau and says whether it is exact)")),
        ("--rows", dict(metavar="ROWS", help="with --tau: solve for these rows only, e.g. x,y,z")),
        *OUTPUT,
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    STATICS.add(sub, cmd_statics)


def cmd_statics(args: argparse.Namespace) -> int:
    robot, q = robot_at_q(args)
    link, point, where = link_point(args)
    if not (args.force or args.moment or args.payload or args.gravity or args.capacity or args.tau):
        raise UsageError(
            "give --force and/or --moment, --payload M, --gravity, --capacity or --tau"
        )
    parts: dict[str, np.ndarray] = {}
    labels: dict[str, str] = {}
    lines = [f"{robot.name} at q = {fmt_vec(joint_out(robot, q, args.deg))}"]
    data: dict[str, Any] = {"robot": robot.name, "q": joint_out(robot, q, args.deg),
                            "q_units": joint_units(robot, args.deg), "link": link,
                            "point": point}  # fmt: skip
    if args.force or args.moment:
        f = vector_arg(args.force, "--force", 3) if args.force else np.zeros(3)
        n = vector_arg(args.moment, "--moment", 3) if args.moment else np.zeros(3)
        F = np.concatenate([f, n])
        parts["wrench"] = joint_torques(robot, q, F, link=link, point=point, applied=args.applied)
        how = "applied to the robot (way two)" if args.applied else "exerted by the robot (way one)"
        lines.append(f"F = [f; n] = {fmt_vec(F)} {how} at {where}, world axes")
        labels["wrench"] = f"{'-' if args.applied else ''}J^T F"
        data["F"], data["applied"] = F, args.applied
    if args.payload:
        m = float(vector_arg(args.payload, "--payload", 1)[0])
        parts["payload"] = payload_torques(robot, q, m, link=link, point=point)
        labels["payload"] = f"payload {m:g} kg at {where}"
        data["payload_kg"] = m
    if args.gravity:
        parts["gravity"] = gravity_torques(robot, q)
        labels["gravity"] = "own weight g(q)"
    units = ["N m" if lk.is_revolute else "N" for lk in robot.links]
    if parts:
        total = sum(parts.values())
        labels["total"] = "tau, total"
        w = max(len(v) for v in labels.values())
        lines.append("joint torques (N m; N for prismatic joints):")
        for key, vec in [*parts.items(), ("total", total)]:
            lines.append(f"  {labels[key]:<{w}}  {fmt_vec(vec)}")
        data["tau_parts"] = parts
        data["tau"] = total
        data["tau_units"] = units
    if args.capacity:
        tau_max = vector_arg(args.tau_max, "--tau-max") if args.tau_max else None
        if tau_max is not None and len(tau_max) not in (1, robot.n):
            raise UsageError(
                f"--tau-max needs one value for every joint or {robot.n} (one per joint); got "
                f"{len(tau_max)}"
            )
        tau_max = tau_max[0] if tau_max is not None and len(tau_max) == 1 else tau_max
        cap = payload_capacity(robot, q, link=link, point=point, tau_max=tau_max)
        if not cap.feasible:
            lines.append(f"payload capacity: none ({cap})")
        else:
            by = f" (joint {cap.limiting_joint} reaches its limit)" if cap.limiting_joint else ""
            lines.append(f"largest payload at {where} within tau_max: {cap.value:.4g} kg{by}")
        data["capacity"] = {"kg": cap.value, "limiting_joint": cap.limiting_joint,
                            "feasible": cap.feasible}  # fmt: skip
    if args.tau:
        tau_in = vector_arg(args.tau, "--tau", robot.n)
        sol = wrench_from_torques(robot, q, tau_in, link=link, point=point, rows=args.rows)
        lines.append(f"tau = {fmt_vec(tau_in)} makes the robot exert, at {where} (world axes):")
        lines.append(f"  F = [f; n] = {fmt_vec(sol.F)}")
        lines.append(
            f"  exact: {sol.exact} (|J^T F - tau| = {sol.residual:.3g}), method {sol.method}, "
            f"rank {sol.rank}"
        )
        lines.append(f"  {sol.explain()}")
        data["inverse"] = {"tau": tau_in, "F": sol.F, "exact": sol.exact,
                           "residual": sol.residual, "method": sol.method,
                           "rank": sol.rank, "rows": list(sol.rows)}  # fmt: skip
    emit(args, data, "\n".join(lines))
    return 0


def demo_section(robot: Any, q: np.ndarray, say: Any) -> None:
    """Notes §4: tau = J^T F, joint by joint, virtual work, gravity and payloads."""
    from ..kinematics import fk, jacobian
    from ..statics import Wrench
    from ._common import heading

    heading(say, "Statics: tau = J^T F (notes §4)")
    F = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    tau = joint_torques(robot, q, F)
    say(f"the end effector pushes down with 10 N (F = {fmt_vec(F, 1)}):")
    say(f"  tau = J^T F = {fmt_vec(tau)}")
    p_ee = fk(robot, q)[:3, 3]
    slid = joint_torques(robot, q, Wrench(F[:3], point=p_ee + [0.0, 0.0, 0.5]))
    say(f"  the same force 0.5 m up its line of action: {fmt_vec(slid)} (unchanged)")
    dq = 1e-6 * np.linspace(1.0, -1.0, robot.n)
    dX = jacobian(robot, q) @ dq
    say(f"  virtual work: F . dX = {F @ dX:.3e}, tau . dq = {tau @ dq:.3e}")
    if robot.has_inertia:
        say(f"holding its own weight: g(q) = {fmt_vec(gravity_torques(robot, q))}")
        say(f"holding 1 kg more at the tip: {fmt_vec(payload_torques(robot, q, 1.0))}")
        if all(lk.tau_max for lk in robot.links):
            cap = payload_capacity(robot, q)
            say(f"largest payload within tau_max here: {cap.value:.3g} kg")
