"""``armkit draw``: a picture of a robot at q; and the pictures of ``armkit demo --pictures``."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, brief
from ..model import Robot
from ._common import (
    OUTPUT,
    Command,
    UsageError,
    emit,
    fmt_vec,
    joint_arg,
    joint_out,
    link_point,
    link_point_options,
    load_robot,
    q_option,
)

DRAW = Command(
    "draw",
    help="a picture of the robot at q: links, joints, DH frames, ellipsoids",
    description="Draw the robot at q: links through the frame origins, revolute joints as "
    "circles, prismatic joints as squares on their travel, the DH frames {0}..{n} as x/y/z "
    "triads in red/green/blue, the base and the tool. A planar arm is drawn in 2D, any other "
    "in 3D with equal scales.",
    options=(
        q_option(),
        ("--out", dict(metavar="FILE", help="the picture: .png, .svg, .pdf or .jpg (default "
                       "ROBOT.png here)")),
        ("--ellipsoid", dict(choices=["velocity", "force"], help="the velocity or force "
                             "ellipsoid of the position rows at the point")),
        ("--jacobian", dict(action="store_true", help="the Jacobian's columns (linear part) as "
                            "arrows at the point (notes §3)")),
        *link_point_options("the point of --ellipsoid and --jacobian"),
        ("--view", dict(choices=["auto", "2d", "3d"], default="auto", help="default auto")),
        ("--no-frames", dict(action="store_true", help="leave the frame triads out")),
        ("--no-labels", dict(action="store_true", help="leave the {i} labels out")),
        ("--size", dict(metavar="WxH", default="480x480", help="pixels (default 480x480)")),
        ("--dpi", dict(type=float, default=100, help="dots per inch (default 100)")),
        *OUTPUT,
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    DRAW.add(sub, cmd_draw)


def size_arg(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(s.strip().isdigit() for s in parts):
        raise UsageError(f"--size must be WIDTHxHEIGHT in pixels, e.g. 640x480; got {brief(text)}")
    w, h = (int(s) for s in parts)
    if not (16 <= w <= 8000 and 16 <= h <= 8000):
        raise UsageError(f"--size: width and height must be 16..8000 pixels; got {brief(text)}")
    return w, h


def out_arg(text: str, kind: str, option: str = "--out") -> Path:
    """An output file, checked before anything is computed (a mistake exits 2)."""
    from ..plot.checks import output_path

    try:
        return output_path(text, kind, option)
    except InputError as e:
        raise UsageError(str(e)) from None


def cmd_draw(args: argparse.Namespace) -> int:
    out = out_arg(args.out, "picture") if args.out else None  # before any work
    size = size_arg(args.size)
    robot = load_robot(args.robot)
    out = out or out_arg(f"{robot.name}.png", "picture")
    if not (np.isfinite(args.dpi) and 10 <= args.dpi <= 1000):
        raise UsageError(f"--dpi must be between 10 and 1000; got {args.dpi}")
    q = joint_arg(robot, args.q, args.deg)
    link, point, where = link_point(args)
    from .. import plot

    fig = plot.arm(
        robot,
        q,
        ellipsoid=args.ellipsoid,
        jacobian_columns=args.jacobian,
        link=link,
        point=point,
        view=args.view,
        frames=not args.no_frames,
        labels=not args.no_labels,
        size=size,
        dpi=args.dpi,
    )
    view = "3d" if fig.axes[0].name == "3d" else "2d"
    plot.save(fig, out)
    extras = [
        x
        for x in (
            args.ellipsoid and f"{args.ellipsoid} ellipsoid",
            args.jacobian and "Jacobian columns",
        )
        if x
    ]
    text = (
        f"wrote {out}: {robot.name} at q = {fmt_vec(joint_out(robot, q, args.deg))}, "
        f"{view.upper()}, {size[0]} x {size[1]} px"
        + (f"; {' and '.join(extras)} at {where}" if extras else "")
    )
    data = {
        "out": str(out),
        "robot": robot.name,
        "q": joint_out(robot, q, args.deg),
        "view": view,
        "size": list(size),
        "ellipsoid": args.ellipsoid,
        "jacobian_columns": bool(args.jacobian),
    }
    emit(args, data, text)
    return 0


# ----------------------------------------------------------------------------- the tour's
def pictures_folder(text: str) -> Path:
    """``--pictures DIR``: created if missing (with its parents); a file there is a mistake."""
    folder = Path(text)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"--pictures: '{folder}' is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--pictures: cannot create the folder '{folder}': {e.strerror}") from None
    return folder


def singular_path(robot: Robot, q: np.ndarray, samples: int = 60) -> np.ndarray:
    """A joint path from ``q`` through a singular configuration and a little beyond: every
    revolute joint after the first turned to 0 (a stretched elbow, an aligned wrist); an
    arm without such joints sweeps its last joint over its range."""
    target = q.copy()
    revolute = np.array([t == "revolute" for t in robot.joint_types])
    later = revolute & (np.arange(robot.n) > int(np.argmax(revolute)))
    target[later] = 0.0
    if np.allclose(target, q):
        lo, hi = robot.qlim[-1]
        span = (lo, hi) if np.isfinite([lo, hi]).all() else (-np.pi, np.pi)
        path = np.repeat(q[None], samples, axis=0)
        path[:, -1] = np.linspace(*span, samples)
        return path
    s = np.linspace(0.0, 1.25, samples)[:, None]
    return q + s * (target - q)


def plane_rows(plane: Any) -> str | None:
    """The position rows in a planar arm's plane (``"x,y"`` ...) when it is a world plane:
    the rows its Jacobian can lose rank in (the others are zero or constant)."""
    if plane is None:
        return None
    names = [a for a, e in zip("xyz", np.eye(3), strict=True) if abs(e @ plane.normal) < 1e-9]
    return ",".join(names) if len(names) == 2 else None


def circle_motion(robot: Robot, q: np.ndarray, plane: Any, radius: float) -> Any:
    """A resolved-rate motion (``armkit.resolved_rate``): the end effector runs once round
    a circle of ``radius`` in 2 s, in the arm's plane (planar) or horizontally."""
    from ..motion import resolved_rate

    e1, e2 = (plane.e1, plane.e2) if plane is not None else (np.eye(3)[0], np.eye(3)[1])
    w = np.pi  # rad/s: once round in 2 s
    rows = plane_rows(plane) or "position"
    idx = ["xyz".index(a) for a in rows.split(",")] if rows != "position" else [0, 1, 2]

    def xdot(t: float) -> np.ndarray:
        return (radius * w * (-np.sin(w * t) * e1 + np.cos(w * t) * e2))[idx]

    return resolved_rate(robot, q, xdot=xdot, rows=rows, duration=2.0)


def demo_pictures(robot: Robot, q: np.ndarray, folder: Path, say: Callable[[str], None]) -> None:
    """Write the tour's pictures into ``folder`` and say what each shows."""
    import time

    from .. import plot
    from ._common import heading

    heading(say, f"Pictures (armkit.plot), in {folder}")
    t0 = time.perf_counter()
    plane = plot.plane_of(robot)
    size = plot.scene(robot, q).size()

    def wrote(name: str, what: str) -> None:
        say(f"  {name:<24} {what}")

    fig = plot.arm(robot, q)
    plot.save(fig, folder / "arm.png")
    wrote(
        "arm.png",
        f"{robot.name} at the tour pose, frames {{0}}..{{{robot.n}}} as the DH "
        f"table places them ({'2D: a planar arm' if plane else '3D'})",
    )
    fig = plot.arm(robot, q, jacobian_columns=True, ellipsoid="velocity", frames=[0, robot.n])
    plot.save(fig, folder / "jacobian_columns.png")
    wrote(
        "jacobian_columns.png",
        "column i of J_v = the velocity when joint i alone moves at "
        "unit speed (§3), inside the velocity ellipsoid",
    )
    fig = plot.arm(robot, q, ellipsoid="force", frames=[0, robot.n])
    plot.save(fig, folder / "force_ellipsoid.png")
    wrote(
        "force_ellipsoid.png",
        "forces the joints make with |tau| <= 1 (§4): long where the velocity ellipsoid is thin",
    )
    path = singular_path(robot, q)
    rows = plane_rows(plane)  # a planar arm: the rows of its plane; else the whole twist
    fig = plot.singularities(robot, path, rows=rows)
    plot.save(fig, folder / "singularities.png")
    wrote(
        "singularities.png",
        "sigma_min and the condition number of J"
        + (f" (rows {rows})" if rows else "")
        + " on a path through a singular configuration",
    )
    fig = plot.workspace(robot, 2000, q=q)
    plot.save(fig, folder / "workspace.png")
    wrote("workspace.png", "2,000 reachable positions coloured by manipulability")
    motion = circle_motion(robot, q, plane, radius=0.08 * size)
    plot.animate(motion, folder / "motion.gif", robot=robot, fps=15, size=(400, 400))
    wrote("motion.gif", "resolved-rate motion (§1): the end effector once round a circle in 2 s")
    fig = plot.timeseries(motion, robot=robot)
    plot.save(fig, folder / "motion_timeseries.png")
    wrote("motion_timeseries.png", "q and qdot of that motion over time")
    say(f"(pictures done in {time.perf_counter() - t0:.2f} s)")
