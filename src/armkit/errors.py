"""Exceptions raised by armkit.

Every exception armkit raises for bad input is a :class:`ValueError` subclass whose message
names what was wrong, where (file, link index and name, field) and what was expected.
"""

from __future__ import annotations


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
