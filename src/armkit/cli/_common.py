"""Shared pieces of the ``armkit`` command: arguments, parsing and printing."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._expr import parse_vector
from ..errors import ChainError, brief
from ..model import Robot


class UsageError(Exception):
    """A mistake on the command line; printed as one line, exit status 2."""


#: An option of a command: its flag (or a positional's name) and argparse's keywords.
Option = tuple[str, dict[str, Any]]

#: ``--tip`` and ``--base``: which chain of a URDF tree to model.
CHAIN: tuple[Option, ...] = (
    ("--tip", dict(metavar="LINK", help="URDF: the link the chain ends at (default: the "
                   "tree's only leaf)")),
    ("--base", dict(metavar="LINK", help="URDF: the link the chain starts from, fixed in the "
                    "world (default: the root)")),
)  # fmt: skip
#: ``ROBOT`` (with ``--tip`` and ``--base``): the first argument of most commands.
ROBOT: tuple[Option, ...] = (
    ("robot", dict(metavar="ROBOT", help="a built-in robot name, a robot file (YAML) or a "
                   "URDF file")),
    *CHAIN,
)  # fmt: skip
JSON: Option = ("--json", dict(action="store_true", help="print JSON instead of text"))
DEG: Option = ("--deg", dict(action="store_true", help="joint angles in (and out) in degrees"))
#: ``--json`` and ``--deg``: the last options of most commands.
OUTPUT: tuple[Option, ...] = (JSON, DEG)


def q_option(name: str = "--q", required: bool = True) -> Option:
    """The option of the joint values (``--q``, ``--q0``)."""
    return (name, dict(required=required, metavar="Q", help="joint values, comma-separated; "
                       "arithmetic allowed: --q=0,pi/2,-pi/4 (write --q=... when the first "
                       "value is negative)"))  # fmt: skip


def link_point_options(what: str = "the point") -> tuple[Option, Option]:
    """``--link`` and ``--point``: a point of a link (``what`` names what is there)."""
    return (
        ("--link", dict(metavar="K", help=f"{what} is on link K (1..n or a name)")),
        ("--point", dict(metavar="X,Y,Z", help="the point, in frame {K} (default origin)")),
    )


@dataclass(frozen=True)
class Command:
    """A subcommand as data: its name, its line in ``armkit --help``, its description and
    its options in the order ``--help`` lists them, after :data:`ROBOT` unless ``robot`` is
    False; ``exclusive`` names options that exclude each other."""

    name: str
    help: str
    description: str | None = None
    options: tuple[Option, ...] = ()
    exclusive: tuple[str, ...] = ()
    robot: bool = True

    def add(self, sub: Any, func: Callable[[argparse.Namespace], int]) -> None:
        """Add the subcommand to ``sub`` (argparse's subparsers), run by ``func``."""
        p = sub.add_parser(self.name, help=self.help, description=self.description)
        group = p.add_mutually_exclusive_group() if self.exclusive else None
        for flag, keywords in (*ROBOT, *self.options) if self.robot else self.options:
            (group if flag in self.exclusive else p).add_argument(flag, **keywords)
        p.set_defaults(func=func)


def add_options(p: argparse.ArgumentParser, options: tuple[Option, ...]) -> None:
    """Add a table of options to the parser ``p``, in order."""
    for flag, keywords in options:
        p.add_argument(flag, **keywords)


# The same pieces as calls, for a register() written with argparse's own calls.
def add_robot(p: argparse.ArgumentParser, urdf: bool = True) -> None:
    """``ROBOT``, and ``--tip`` and ``--base`` unless ``urdf`` is False."""
    add_options(p, ROBOT if urdf else ROBOT[:1])


def add_chain(p: argparse.ArgumentParser) -> None:
    """``--tip`` and ``--base``: which chain of a URDF tree to model (:data:`CHAIN`)."""
    add_options(p, CHAIN)


def add_q(p: argparse.ArgumentParser, required: bool = True, name: str = "--q") -> None:
    """The joint values' option (:func:`q_option`)."""
    add_options(p, (q_option(name, required),))


def add_output(p: argparse.ArgumentParser, angles: bool = True) -> None:
    """``--json``, and ``--deg`` unless ``angles`` is False."""
    add_options(p, OUTPUT if angles else (JSON,))


def add_link_point(p: argparse.ArgumentParser, what: str = "the point") -> None:
    """``--link`` and ``--point`` (:func:`link_point_options`)."""
    add_options(p, link_point_options(what))


def link_point(args: argparse.Namespace) -> tuple[Any, np.ndarray | None, str]:
    """``(link, point, description)`` from ``--link``/``--point``; link is an int or name."""
    link: Any = args.link
    if (link is not None and not isinstance(link, str)) or link == "":
        raise UsageError(f"--link needs a link number (1..n) or a name; got {brief(link)}")
    if link is not None and link.lstrip("-").isdigit():
        link = int(link)
    point = vector_arg(args.point, "--point", 3) if args.point else None
    where = "the end effector" if link is None else f"link {link}"
    if point is not None:
        where = f"the point {fmt_vec(point)} of {where}"
    return link, point, where


def load_robot(name: str) -> Robot:
    from ..files import load

    return load(name)


def robot_arg(args: argparse.Namespace) -> Robot:
    """The robot of ``ROBOT`` (with ``--tip``/``--base`` for a URDF file)."""
    return robot_and_notes(args)[0]


def robot_and_notes(args: argparse.Namespace) -> tuple[Robot, list[str]]:
    """The robot of ``ROBOT`` and what its robot file left to defaults (see
    :func:`armkit.files.read_file`)."""
    from .. import robots
    from ..files import read_file
    from ..urdf import is_urdf

    tip, base = getattr(args, "tip", None), getattr(args, "base", None)
    if (
        (tip is not None or base is not None)
        and not is_urdf(args.robot)
        and (is_file(args.robot) or robots.path(args.robot) is not None)
    ):
        raise UsageError(
            f"--tip and --base choose a chain in a URDF file; {brief(args.robot, 200)} is not "
            "one (a URDF file's name ends in .urdf)"
        )
    try:
        return read_file(args.robot, tip=tip, base=base)
    except ChainError as e:  # the chain asked for on the command line: a usage mistake
        raise UsageError(str(e)) from None


def robot_at_q(args: argparse.Namespace) -> tuple[Robot, np.ndarray]:
    """The robot of ``ROBOT`` and its joint values ``--q`` (``--deg``: degrees for revolute
    joints)."""
    robot = robot_arg(args)
    return robot, joint_arg(robot, args.q, args.deg)


def at_q(robot: Robot, q: np.ndarray, deg: bool) -> str:
    """``NAME at q = [...] (rad; m for prismatic)``: the first line of an answer at q."""
    unit = "deg" if deg else "rad"
    return f"{robot.name} at q = {fmt_vec(joint_out(robot, q, deg))} ({unit}; m for prismatic)"


def is_file(name: str) -> bool:
    """``Path(name).is_file()``, False for a name the system refuses (too long, say)."""
    try:
        return Path(name).is_file()
    except (OSError, ValueError):
        return False


def vector_arg(text: str, what: str, size: int | None = None) -> np.ndarray:
    """Parse ``"1, 2, pi/2"``; a UsageError names the option and what was expected."""
    try:
        values = parse_vector(text)
    except ValueError as e:
        raise UsageError(f"{what}: {e}") from None
    if size is not None and len(values) != size:
        raise UsageError(f"{what} needs {size} values; got {len(values)} ({brief(text)})")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{what} must be finite numbers; got {brief(text)}")
    return np.array(values)


def joint_arg(robot: Robot, text: str, deg: bool, what: str = "--q") -> np.ndarray:
    """Joint values from the command line (degrees converted for revolute joints)."""
    try:
        values = parse_vector(text)
    except ValueError as e:
        raise UsageError(f"{what}: {e}") from None
    if len(values) != robot.n:
        raise UsageError(
            f"{what} needs {robot.n} values for {brief(robot.name, 40)[1:-1]} "
            f"({robot.structure}); got {len(values)}"
        )
    q = np.array(values)
    if not np.all(np.isfinite(q)):
        raise UsageError(f"{what} must be finite; got {brief(text)}")
    if deg:
        q = np.where([lk.is_revolute for lk in robot.links], np.radians(q), q)
    return q


def joint_out(robot: Robot, q: np.ndarray, deg: bool) -> list[float]:
    """Joint values for printing, in degrees for revolute joints when asked."""
    if not deg:
        return [float(v) for v in q]
    out = np.where([lk.is_revolute for lk in robot.links], np.degrees(q), q)
    return [round(float(v), 10) for v in out]  # 30, not 29.999999999999996


def joint_units(robot: Robot, deg: bool) -> list[str]:
    return [
        "deg" if deg and lk.is_revolute else ("rad" if lk.is_revolute else "m")
        for lk in robot.links
    ]


def fmt_matrix(
    M: np.ndarray, rows: list[str] | None = None, cols: list[str] | None = None, digits: int = 4
) -> str:
    """A matrix as aligned text with optional row and column labels."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    cells = [[fmt_num(v, digits) for v in r] for r in M]
    w = max([len(c) for r in cells for c in r] + [len(c) for c in (cols or [])])
    lw = max((len(r) for r in rows), default=0) if rows else 0
    lines = []
    if cols:
        lines.append(" " * (lw + 2) + "  ".join(c.rjust(w) for c in cols))
    for i, r in enumerate(cells):
        label = rows[i].ljust(lw) + "  " if rows else ""
        lines.append(label + "[" + "  ".join(c.rjust(w) for c in r) + "]")
    return "\n".join(lines)


def fmt_num(v: float, digits: int = 4) -> str:
    if abs(v) < 0.5 * 10**-digits:
        v = 0.0
    return f"{v:.{digits}f}"


def fmt_vec(v: Any, digits: int = 4) -> str:
    return "[" + ", ".join(fmt_num(float(x), digits) for x in np.ravel(v)) + "]"


def emit(args: argparse.Namespace, data: dict[str, Any], text: str) -> None:
    """Print JSON (``--json``) or the text."""
    if getattr(args, "json", False):
        print(to_json(data))
    else:
        print(text)


def to_json(data: Any) -> str:
    """JSON with one line per vector and per matrix row (readable, and still JSON)."""
    return _dump(_jsonable(data), 0)


def _dump(x: Any, level: int) -> str:
    pad, inner = "  " * level, "  " * (level + 1)
    if isinstance(x, dict):
        if not x:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_dump(v, level + 1)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(x, list) and x and all(isinstance(v, list) for v in x):
        rows = [f"{inner}{_dump(v, level + 1)}" for v in x]
        return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    if isinstance(x, list) and any(isinstance(v, dict) for v in x):
        rows = [f"{inner}{_dump(v, level + 1)}" for v in x]
        return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    return json.dumps(x)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else str(v)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def warn(msg: str) -> None:
    print(f"armkit: note: {msg}", file=sys.stderr)


Say = Callable[[str], None]


def timed(f: Callable[..., Any], robot: Robot, *batches: np.ndarray) -> tuple[Any, float]:
    """``f(robot, *batches)`` and the seconds it took, after a first call on two rows of
    each batch (which compiles or loads the kernel: only the work is timed)."""
    import time

    f(robot, *(b[:2] for b in batches))
    t0 = time.perf_counter()
    out = f(robot, *batches)
    return out, time.perf_counter() - t0


def heading(say: Say, text: str) -> None:
    """A section heading of the tour, underlined."""
    say("")
    say(text)
    say("=" * len(text))
