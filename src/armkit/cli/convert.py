"""``armkit convert IN OUT``: a robot as a robot file (YAML) or as URDF, by OUT's name."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InputError, brief
from ._common import Command, UsageError, robot_arg

FORMATS = {".yaml": "robot file (YAML)", ".yml": "robot file (YAML)", ".urdf": "URDF"}


CONVERT = Command(
    "convert",
    help="write a robot as a robot file (YAML) or as URDF",
    description="Read IN (a built-in robot, a robot file or a URDF file) and write it to OUT in "
    "the format its name says: .yaml or .yml (a robot file) or .urdf. A DH table goes into URDF "
    "as its general chain (link frames on the joint axes); gravity, description, sources and "
    "armature go into armkit's own URDF elements, which other readers skip.",
    options=(
        ("out", dict(metavar="OUT", help="the file to write (.yaml, .yml or .urdf)")),
        ("--dh", dict(action="store_true", help="write the equivalent standard DH table instead "
                      "(Robot.to_dh())")),
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    CONVERT.add(sub, cmd_convert)


def cmd_convert(args: argparse.Namespace) -> int:
    from ..files import save

    out = Path(args.out)
    kind = FORMATS.get(out.suffix.lower())
    if kind is None:
        raise UsageError(
            f"OUT {brief(args.out, 200)}: the name must end in .yaml, .yml or .urdf (the "
            "format to write)"
        )
    try:
        same = Path(args.robot).is_file() and Path(args.robot).resolve() == out.resolve()
    except (OSError, RuntimeError):  # a name too long, a symlink loop: load says what
        same = False
    if same:
        raise UsageError(f"OUT {brief(args.out, 200)} is the file being read; write another file")
    robot = robot_arg(args)
    if args.dh:
        robot = robot.to_dh()
    try:
        save(robot, out)
    except InputError as e:  # cannot write there: a mistake on the command line
        raise UsageError(str(e)) from None
    note = ""
    if kind == "URDF" and robot.convention != "general":
        note = f"; its {robot.convention} DH table written as the general chain"
    print(
        f"wrote {out}: {kind}, robot {brief(robot.name, 60)}, {robot.n} joints "
        f"({robot.structure}), "
        f"{robot.convention}{note}"
    )
    return 0
