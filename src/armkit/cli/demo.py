"""``armkit demo``: a tour of a built-in robot, one section per part of the notes.

Each section is a function ``section(robot, q, say)`` named in :data:`SECTIONS` as
``"module:function"``; later parts of armkit add theirs to the list.
"""

from __future__ import annotations

import argparse
import importlib
import time
from typing import Any

import numpy as np

from ..model import Robot
from ._common import CHAIN, Command, Say, fmt_matrix, fmt_vec, heading, robot_arg, timed

SECTIONS = (
    "armkit.cli.demo:kinematics_section",
    "armkit.cli.velocity:demo_section",
    "armkit.cli.statics:demo_section",
    "armkit.cli.dynamics:demo_section",
    "armkit.cli.simulate:demo_section",
)

# Named configurations for the tour (Corke's "nominal" PUMA pose, etc.).
TOUR_Q = {
    "puma560": [0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0],
    "panda": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, np.pi / 4],
}


DEMO = Command(
    "demo",
    help="a tour of a built-in robot (the notes, section by section)",
    options=(
        ("robot", dict(metavar="ROBOT", nargs="?", default="puma560", help="robot to tour "
                       "(default puma560)")),
        ("--pictures", dict(metavar="DIR", help="also write the tour's pictures (PNG, a GIF) "
                            "into DIR (created if missing)")),
        *CHAIN,
    ),
    robot=False,
)  # fmt: skip


def register(sub: Any) -> None:
    DEMO.add(sub, cmd_demo)


def tour_q(robot: Robot) -> np.ndarray:
    if robot.name in TOUR_Q:
        return np.array(TOUR_Q[robot.name], dtype=float)
    return robot.random_q(seed=7)


def cmd_demo(args: argparse.Namespace) -> int:
    robot = robot_arg(args)
    q = tour_q(robot)
    folder = None
    if args.pictures:
        from .draw import pictures_folder

        folder = pictures_folder(args.pictures)
    print(
        f"armkit tour of {robot.name}: the notes, section by section. (Kernels not yet "
        "compiled are compiled on first use and cached; `armkit warm --tour` compiles the "
        "tour's at once, about 80 s on two cores, and make demo runs it first; `armkit warm` "
        "compiles them all, about 135 s.)"
    )
    t0 = time.perf_counter()
    for spec in SECTIONS:
        mod, fn = spec.split(":")
        getattr(importlib.import_module(mod), fn)(robot, q, print)
    if folder is not None:
        from .draw import demo_pictures

        demo_pictures(robot, q, folder, print)
    print(f"\n(tour done in {time.perf_counter() - t0:.2f} s)")
    return 0


def kinematics_section(robot: Robot, q: np.ndarray, say: Say) -> None:
    """Notes §1-§3: the model, forward kinematics, and the Jacobian column by column."""
    from ..kinematics import fk, fk_all, jacobian, jacobian_numeric

    heading(say, f"The model: {robot.name}")
    say(repr(robot))

    heading(say, "Forward kinematics (T_world_ee = base A_1 ... A_n tool)")
    say(f"q = {fmt_vec(q)}")
    T = fk(robot, q)
    say(fmt_matrix(T))

    heading(say, "The Jacobian, column by column (notes §3)")
    frames = fk_all(robot, q)
    J = jacobian(robot, q)
    i = next((j for j, lk in enumerate(robot.links) if lk.is_revolute and j > 0), 0)
    pre, _ = robot.joint_placements
    T_axis = frames[i] @ pre[i]  # joint i+1's frame; z_{i}, o_{i} in the notes (std DH)
    z, o, p = T_axis[:3, 2], T_axis[:3, 3], T[:3, 3]
    say(f"joint {i + 1} is revolute: its axis z_prev = {fmt_vec(z)} through o_prev = {fmt_vec(o)}")
    say(f"  J_v{i + 1} = z_prev x (o_n - o_prev) = {fmt_vec(np.cross(z, p - o))}")
    say(f"  J_w{i + 1} = z_prev                  = {fmt_vec(z)}")
    say("J = [J_v; J_w] =")
    say(fmt_matrix(J, ["vx", "vy", "vz", "wx", "wy", "wz"], [f"q{j + 1}" for j in range(robot.n)]))

    heading(say, "The important fact: column i is the velocity when joint i moves at unit speed")
    dt = 1e-6
    worst = 0.0
    for j in range(robot.n):
        e = np.zeros(robot.n)
        e[j] = dt
        v = (fk(robot, q + e)[:3, 3] - fk(robot, q - e)[:3, 3]) / (2 * dt)
        worst = max(worst, float(np.abs(v - J[:3, j]).max()))
    say(f"moving each joint alone for +-{dt:g} s at unit speed: |v - J_v column| <= {worst:.1e}")
    Jn = jacobian_numeric(robot, q)
    say(
        "direct differentiation (§3.2) vs the geometric J: "
        f"max difference {np.abs(Jn - J).max():.1e}"
    )

    heading(say, "Batches: every function takes (..., n)")
    Q = robot.random_q(100_000, seed=1)
    JJ, dt_batch = timed(jacobian, robot, Q)
    say(
        f"jacobian of {len(Q):,} configurations: shape {JJ.shape}, {dt_batch * 1e3:.1f} ms "
        f"({dt_batch / len(Q) * 1e9:.0f} ns per configuration)"
    )
