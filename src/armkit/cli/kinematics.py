"""``armkit robots | info | fk | jacobian``: models, forward kinematics and Jacobians."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .. import robots as builtin
from ..errors import ChainError
from ..kinematics import fk, jacobian
from ..model import Robot
from ..transforms import rpy_from_matrix
from ._common import (
    JSON,
    OUTPUT,
    Command,
    UsageError,
    at_q,
    emit,
    fmt_matrix,
    fmt_vec,
    is_file,
    joint_out,
    joint_units,
    link_point,
    link_point_options,
    load_robot,
    q_option,
    robot_and_notes,
    robot_at_q,
)

TWIST_ROWS = ["vx", "vy", "vz", "wx", "wy", "wz"]


ROBOTS = Command("robots", help="list the built-in robots", options=(JSON,), robot=False)
INFO = Command(
    "info",
    help="a robot's DH table, joints, limits and inertias",
    description="The model: its DH table (or joint placements and axes), limits and inertial "
    "parameters; for a URDF file also the chain read from its tree and the links lumped into "
    "it.",
    options=(
        ("--dh", dict(action="store_true", help="also print an equivalent standard DH table (the "
                      "notes' convention)")),
        *OUTPUT,
    ),
)  # fmt: skip
FK = Command("fk", help="forward kinematics: T_world_ee at q", options=(q_option(), *OUTPUT))
JACOBIAN = Command(
    "jacobian",
    help="the geometric Jacobian [J_v; J_w] at q (notes §3)",
    description="The 6 x n geometric Jacobian: column i is the velocity [v; omega] of the point "
    "when joint i alone moves at unit speed.",
    options=(
        q_option(),
        *link_point_options(),
        ("--frame", dict(choices=["world", "ee", "local"], default="world", help="axes of the "
                         "result (default world)")),
        *OUTPUT,
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    ROBOTS.add(sub, cmd_robots)
    INFO.add(sub, cmd_info)
    FK.add(sub, cmd_fk)
    JACOBIAN.add(sub, cmd_jacobian)


def cmd_robots(args: argparse.Namespace) -> int:
    rows = []
    for name in builtin.names():
        r = load_robot(name)
        rows.append(
            {
                "name": name,
                "joints": r.n,
                "structure": r.structure,
                "convention": r.convention,
                "inertia": r.has_inertia,
            }
        )
    w = max(len(r["name"]) for r in rows)
    text = "\n".join(
        f"{r['name']:<{w}}  {r['joints']} joints  {r['structure']:<8} {r['convention']:<9}"
        f"{'  inertial parameters' if r['inertia'] else ''}"
        for r in rows
    )
    emit(args, {"robots": rows}, text)
    return 0


def _inertia_text(robot: Robot) -> list[str]:
    lines = []
    for i, lk in enumerate(robot.links, start=1):
        if not lk.has_inertia:
            lines.append(f"  {i} {lk.name}: no inertial parameters")
            continue
        I = lk.inertia
        Itxt = (
            fmt_vec(np.diag(I), 5)
            if np.count_nonzero(I - np.diag(np.diag(I))) == 0
            else (fmt_vec(I.ravel(), 5))
        )
        extra = "".join(
            f", {f} {getattr(lk, f):.4g}"
            for f in ("armature", "viscous", "coulomb")
            if getattr(lk, f)
        )
        lines.append(
            f"  {i} {lk.name}: m = {lk.mass:.4g} kg, com = {fmt_vec(lk.com)} m, "
            f"I = {Itxt} kg m^2{extra}"
        )
    return lines


def robot_mapping(robot: Robot) -> dict[str, Any]:
    from ..files import to_mapping

    return to_mapping(robot)


def cmd_info(args: argparse.Namespace) -> int:
    from ..urdf import is_urdf, read_urdf_file

    chain = None
    notes: list[str] = []
    if is_urdf(args.robot) and is_file(args.robot):
        try:
            chain = read_urdf_file(args.robot, tip=args.tip, base=args.base)
        except ChainError as e:
            raise UsageError(str(e)) from None
        robot = chain.robot
    else:
        robot, notes = robot_and_notes(args)
    conv = {
        "standard": "standard DH (the notes, Spong: joint i about z_{i-1}, "
        "A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i))",
        "modified": "modified DH (Craig: joint i about z_i, "
        "A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i))",
        "general": "a general chain (each joint a placement and an axis, as in URDF)",
    }[robot.convention]
    lines = [robot.describe(degrees=args.deg), "", f"convention: {conv}"]
    lines += [f"  ({note})" for note in notes]
    lines += ["", "joint limits:"]
    for i, lk in enumerate(robot.links, start=1):
        unit = "m" if not lk.is_revolute else ("deg" if args.deg else "rad")
        if lk.qlim is None:
            lim = "none"
        else:
            lo, hi = np.degrees(lk.qlim) if args.deg and lk.is_revolute else lk.qlim
            lim = f"[{lo:.4g}, {hi:.4g}] {unit}"
        lines.append(f"  {i} {lk.name} ({lk.joint}): {lim}")
    lines += ["inertial parameters (com in frame {i}, I about the com in frame {i} axes):"]
    lines += _inertia_text(robot)
    if chain is not None:
        lines += ["", *chain.explain()]
    elif robot.description:
        lines += ["", robot.description]
    if robot.sources:
        lines += ["sources:"] + [f"  - {s}" for s in robot.sources]
    data = robot_mapping(robot)
    data["notes"] = notes
    if chain is not None:
        data["urdf"] = {
            "base": chain.base,
            "tip": chain.tip,
            "joints": list(chain.joints),
            "leaves": list(chain.leaves),
            "lumped": [
                {"link": lp.link, "into": lp.into, "locked": list(lp.locked)} for lp in chain.lumped
            ],
            "outside": list(chain.outside),
        }
    if args.dh:
        table = robot.to_dh()
        lines += ["", "An equivalent standard DH table (the notes' convention; base and tool "
                  "take up the rest):", repr(table)]  # fmt: skip
        data["dh"] = robot_mapping(table)
    elif robot.convention != "standard":
        lines += ["", f"(an equivalent standard DH table: armkit info {args.robot} --dh)"]
    emit(args, data, "\n".join(lines))
    return 0


def cmd_fk(args: argparse.Namespace) -> int:
    robot, q = robot_at_q(args)
    T = fk(robot, q)
    rpy = rpy_from_matrix(T[:3, :3])
    rpy_out = np.degrees(rpy) if args.deg else rpy
    text = "\n".join(
        [
            at_q(robot, q, args.deg),
            "T_world_ee =",
            fmt_matrix(T),
            f"position [m]: {fmt_vec(T[:3, 3])}",
            f"roll-pitch-yaw [{'deg' if args.deg else 'rad'}]: {fmt_vec(rpy_out)}",
        ]
    )
    emit(
        args,
        {
            "robot": robot.name,
            "q": joint_out(robot, q, args.deg),
            "q_units": joint_units(robot, args.deg),
            "T_world_ee": T,
            "position": T[:3, 3],
            "rpy": rpy_out,
            "rpy_units": "deg" if args.deg else "rad",
        },
        text,
    )
    return 0


def cmd_jacobian(args: argparse.Namespace) -> int:
    robot, q = robot_at_q(args)
    link, point, where = link_point(args)
    J = jacobian(robot, q, link=link, point=point, frame=args.frame)
    cols = [f"q{i}" for i in range(1, robot.n + 1)]
    text = "\n".join(
        [
            at_q(robot, q, args.deg),
            f"J = [J_v; J_w] of {where}, {args.frame} axes "
            "(column i: velocity when joint i moves at unit speed; rad/s or m/s)",
            fmt_matrix(J, TWIST_ROWS, cols),
        ]
    )
    emit(
        args,
        {
            "robot": robot.name,
            "q": joint_out(robot, q, args.deg),
            "q_units": joint_units(robot, args.deg),
            "link": link,
            "point": point,
            "frame": args.frame,
            "rows": TWIST_ROWS,
            "jacobian": J,
        },
        text,
    )
    return 0
