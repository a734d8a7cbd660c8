"""Exceptions and warnings raised by armkit.

Every exception armkit raises for bad input is a :class:`ValueError` subclass whose message
names what was wrong, where (file, link index and name, field) and what was expected. A
message never grows with its input: values it repeats are shortened by :func:`brief`.
"""

from __future__ import annotations

import reprlib
from typing import Any


class ArmkitError(ValueError):
    """Base class of armkit's errors about user input."""


class ModelError(ArmkitError):
    """A robot model is not valid (geometry, limits or inertial parameters)."""


class FileFormatError(ModelError):
    """A robot description file is malformed; the message names file, link and field."""


class ChainError(ModelError):
    """A URDF tree has no chain from ``base`` to ``tip`` as asked (a link that is not
    there, a tip not below the base), or several leaves and no ``tip`` to choose one."""


class InputError(ArmkitError):
    """A numeric argument (joint vector, point, wrench, ...) has the wrong shape or value."""


class RobotNotFoundError(ArmkitError, LookupError):
    """Neither a built-in robot nor a file has the requested name."""


class SingularityError(ArmkitError):
    """A quantity does not exist at this configuration (for example the inverse of a
    singular Euler-angle rate matrix); the message says where and why."""


class PhysicallyImplausibleWarning(UserWarning):
    """A link's inertia tensor is symmetric and positive semi-definite (so the dynamics are
    defined) but no real body has it: its principal moments break the triangle inequality
    ``I1 + I2 >= I3``. Textbook problems (a moment about the joint axis only, ``[0, 0, I]``)
    and some published models (the PUMA 560 of Armstrong et al.) do.

    Silence it with ``warnings.filterwarnings("ignore",
    category=armkit.PhysicallyImplausibleWarning)``; make it an error with ``"error"``
    instead of ``"ignore"``, with ``armkit.load(path, strict=True)`` or with ``strict: true``
    in a robot file.
    """


class ModelWarning(UserWarning):
    """Something armkit assumed about a robot model, said once per robot: gravity that does
    no work on any joint (the default ``[0, 0, -9.81]`` along every joint axis of an arm
    drawn in the x-y plane: give its ``gravity=``), links without inertial parameters
    taken as massless in statics. The message says what to change."""


_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxtuple = _REPR.maxlist = _REPR.maxarray = _REPR.maxset = _REPR.maxfrozenset = 6
_REPR.maxdeque = 6
_REPR.maxdict = 4
_REPR.maxstring = 60
_REPR.maxlong = 40
_REPR.maxother = 60

#: The longest a value shown in a message gets (characters).
BRIEF = 80


def brief(x: Any, limit: int = BRIEF) -> str:
    """``repr(x)`` for a message, at most ``limit`` characters, whatever ``x`` is (a long
    string, a deeply nested or self-referencing list, a huge integer, an array): nested
    containers and long strings are cut with ``...``, and the text is plain ASCII."""
    try:
        text = _REPR.repr(x)
    except Exception:  # a repr that fails: say what it is
        text = f"<{type(x).__name__}>"
    text = text.encode("ascii", "backslashreplace").decode("ascii")
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text
