"""The ``armkit`` command.

Each group of subcommands lives in its own module with a ``register(subparsers)``
function; :data:`COMMAND_MODULES` lists them in the order ``armkit --help`` shows them.
User mistakes print one line (``armkit: error: ...``) and exit non-zero; only a bug in
armkit shows a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from ..errors import ArmkitError
from ._common import UsageError

COMMAND_MODULES = (
    "kinematics", "velocity", "statics", "dynamics", "simulate", "derive", "draw", "convert",
    "demo", "warm",
)  # fmt: skip


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(
        prog="armkit",
        description="Velocity kinematics, statics and dynamics of robot manipulators, "
        "as the course notes teach them.",
        epilog="ROBOT is a built-in name (armkit robots), a robot file (YAML) or a URDF "
        "file (--tip LINK and --base LINK choose the chain of its tree). "
        "Joint values: --q=0,pi/2,... (radians, or degrees with --deg; metres for "
        "prismatic joints).",
    )
    parser.add_argument("--version", action="version", version=f"armkit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"armkit: error: {e}", file=sys.stderr)
        print("(armkit --help, or armkit COMMAND --help)", file=sys.stderr)
        return 2
    except ArmkitError as e:
        print(f"armkit: error: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. armkit robots | head -1
        return 0
    except KeyboardInterrupt:
        print("armkit: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
