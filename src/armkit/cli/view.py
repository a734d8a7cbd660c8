"""``armkit view``: the robot in the browser (the optional extra ``armkit[view]``); and the
``--view`` of ``armkit simulate``."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    Command,
    Option,
    UsageError,
    joint_arg,
    q_option,
    robot_and_notes,
)

#: ``--port``, ``--host`` and ``--open`` (also ``armkit simulate --view``'s).
SERVING: tuple[Option, ...] = (
    ("--port", dict(metavar="N", help="the port (default: the first free one from 8080)")),
    ("--host", dict(metavar="H", default="127.0.0.1", help="the address to listen on (default "
                    "127.0.0.1: this machine only; any other is seen by anyone on that "
                    "network)")),
    ("--open", dict(action="store_true", help="open the page in the browser")),
)  # fmt: skip
VIEW = Command(
    "view",
    help="the robot in the browser: sliders, frames, Jacobian, ellipsoids, readouts",
    description="Serve an interactive view of the robot (viser; pip install 'armkit[view]'): a "
    "slider per joint, the frames, the Jacobian's columns, the velocity and force ellipsoids, "
    "the workspace, and the numbers at q (T_world_ee, rank, sigma_min, condition number, the "
    "singularity report, gravity torques, tau = J^T F). Prints the page's URL on its first "
    "line and serves until Ctrl-C. A URDF file is drawn with its visual meshes.",
    options=(
        q_option(required=False),
        *SERVING,
        ("--deg", dict(action="store_true", help="--q in degrees")),
    ),
)


def register(sub: Any) -> None:
    VIEW.add(sub, cmd_view)


def port_arg(text: str | None) -> int | None:
    if text is None:
        return None
    if not text.strip().isdigit() or not 0 <= int(text) <= 65535:
        raise UsageError(f"--port must be an integer 0..65535 (0: any free port); got {text!r}")
    return int(text)


def serve(source: Any, args: argparse.Namespace, q: Any = None) -> int:
    """Start the view of ``source`` from the options, print its URL and serve until
    Ctrl-C; exit status 0."""
    import sys

    from ..viewer.app import view

    port = port_arg(args.port)
    v = view(source, q, port=port, host=args.host, open_browser=args.open)
    try:
        print(v.url, flush=True)
        print(f"armkit: serving {v.robot.name} at {v.url}; Ctrl-C stops", file=sys.stderr,
              flush=True)  # fmt: skip
        v.wait()
    except KeyboardInterrupt:
        print("armkit: view stopped", file=sys.stderr)
    finally:
        v.close()
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from ..urdf import is_urdf

    if is_urdf(args.robot):
        from ..urdf import read_urdf_file

        source: Any = read_urdf_file(args.robot, tip=args.tip, base=args.base, visuals=True)
        robot = source.robot
    else:
        robot, _ = robot_and_notes(args)
        source = robot
    q = joint_arg(robot, args.q, args.deg) if args.q else None
    return serve(source, args, q)
