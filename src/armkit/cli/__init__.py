"""The ``armkit`` command.

Each group of subcommands lives in its own module with a ``register(subparsers)``
function; :data:`COMMAND_MODULES` lists them in the order ``armkit --help`` shows them.

Exit status: 0 done; 1 done, but the answer is "no" (``armkit ik``: the target was not
reached); 2 a mistake in what was given (the command line, a robot file, a value), with
one line ``armkit: error: ...`` on stderr and no traceback; 130 interrupted (Ctrl-C).
Only a bug in armkit shows a traceback. A warning (a link's inertia that no real body has)
is one line ``armkit: warning: ...`` on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from ..errors import ArmkitError, ModelWarning, PhysicallyImplausibleWarning
from ._common import UsageError

COMMAND_MODULES = (
    "kinematics", "velocity", "statics", "dynamics", "simulate", "derive", "draw", "convert",
    "demo", "warm",
    "view",
    "sample",
    "identify",
    "linearize",
)  # fmt: skip
#: Exit statuses (see the module docstring).
OK, NO, MISTAKE, INTERRUPTED = 0, 1, 2, 130

# A value that starts with a minus sign: "-1,0,0", "-pi/2,0", "-.5", "-(1+2)".
_NEGATIVE = re.compile(r"^-(?:[0-9.(]|(?:pi|tau|inf|e)(?:[^A-Za-z_]|$))")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        if "expected one argument" in message:
            message += " (a value that starts with '-' goes after '=': --q=-1,0,...)"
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


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """The options of every command that take one value (``--q``, ``--xdot`` ...)."""
    out: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for p in action.choices.values():
                out |= _value_options(p)
        elif action.option_strings and action.nargs is None:
            out |= {s for s in action.option_strings if s.startswith("--")}
    return out


def join_negative_values(argv: Sequence[str], options: set[str]) -> list[str]:
    """``--q -1,0`` as ``--q=-1,0``: argparse would take ``-1,0`` for an option and say
    "expected one argument"; a value option followed by a negative number gets it."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok in options and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    for stream in (sys.stdout, sys.stderr):  # never fail on a character the terminal lacks
        try:
            stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]
        except (AttributeError, ValueError):
            pass
    notes: list[str] = []
    with warnings.catch_warnings():
        warnings.simplefilter("default", PhysicallyImplausibleWarning)
        warnings.showwarning = lambda message, category, *a, **k: _warning(message, category,
                                                                           notes)  # fmt: skip
        code = _main(argv)
    if code in (OK, 1):  # the notes after the answer; a mistake's one line stands alone
        for note in notes:
            print(f"armkit: note: {note}", file=sys.stderr)
    return code


def _warning(message: Any, category: Any, notes: list[str]) -> None:
    """armkit's warnings (an inertia no real body has) as one line each on stderr; its
    notes (a ModelWarning: what it assumed of the model) kept for after the answer."""
    if issubclass(category, PhysicallyImplausibleWarning):
        text = str(message).split("; the dynamics use it as given")[0]
        print(f"armkit: warning: {_line(text)}; the dynamics use it as given (strict: true in "
              "the robot file refuses it)", file=sys.stderr)  # fmt: skip
    elif issubclass(category, ModelWarning):
        notes.append(_line(message))
    else:
        print(f"armkit: warning ({category.__name__}): {_line(message)}", file=sys.stderr)


def _single_values(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A UsageError for an option of one value that argparse gave a list (``--link=--``
    reads as the end of the options: an empty list)."""
    actions = list(parser._actions)
    for act in parser._actions:  # the subcommand's options too
        for sub in getattr(act, "choices", None) or {}:
            if isinstance(act.choices, dict):
                actions += list(act.choices[sub]._actions)
    for act in actions:
        if (
            act.nargs is None
            and act.option_strings
            and isinstance(getattr(args, act.dest, None), list)
        ):
            raise UsageError(f"{act.option_strings[-1]} needs one value; got none")


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args_in = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(join_negative_values(args_in, _value_options(parser)))
        _single_values(parser, args)
        if not getattr(args, "func", None):
            parser.print_help()
            return MISTAKE
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"armkit: error: {_line(e)}", file=sys.stderr)
        print("(armkit --help, or armkit COMMAND --help)", file=sys.stderr)
        return MISTAKE
    except ArmkitError as e:
        print(f"armkit: error: {_line(e)}", file=sys.stderr)
        return MISTAKE
    except BrokenPipeError:  # e.g. armkit robots | head -1: stop quietly
        import os

        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return OK
    except KeyboardInterrupt:
        print("armkit: interrupted", file=sys.stderr)
        return INTERRUPTED


def _line(e: BaseException) -> str:
    """The message on one line, at most 1,000 characters."""
    text = " ".join(str(e).split())
    return text if len(text) <= 1000 else text[:997] + "..."


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
