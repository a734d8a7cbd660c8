"""What a benchmark case is: an operation and the implementations that compute it.

A case module ``cases_<topic>.py`` defines ``OPERATIONS``, a list of :class:`Operation`
(and optionally ``ROBOTS``, the built-in robots to run them on, and ``make_robot(name)``,
how to build each, by default ``armkit.load``). ``compare.py`` finds the
modules, builds every implementation for every robot, checks each result against armkit's
and only then times it, and writes ``results/<topic>.json``.

To add an operation (mass matrix, inverse dynamics, ...): write the ``bind`` functions that
turn a robot into callables for each library, list them in an ``Operation``, armkit's
first. The driver does the rest.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from _adapters import Models

INPUTS = ("q", "qd", "qdd", "tau")  # the names an operation may take, in this order


def as_array(result: Any, row: Sequence[np.ndarray]) -> np.ndarray:
    """Default conversion of a result to armkit's convention: it already is one."""
    return np.asarray(result, dtype=float)


@dataclass(frozen=True)
class Bound:
    """One implementation set up for one robot.

    Attributes:
        one: ``one(*row)`` computes the operation for one configuration (``row`` holds one
            ``(n,)`` array per input); this is what "one call" times. ``None`` for a way of
            calling that is only about batches (``armkit_into``): it has no one-call row.
        many: ``many(*batch)`` for a whole batch (``(N, n)`` arrays), returning armkit's
            batched layout ``(N, ...)``; ``None`` when the library has no batched call, and
            the batch is then a Python loop over ``one``. ``None`` in armkit's own
            implementation: the operation is compared one call at a time only.
        to_armkit: ``to_armkit(result, row)`` turns what ``one`` returned into armkit's
            convention (for the check; not timed).
        lead, trail: arguments before and after the row's arrays: the call timed is
            ``one(*lead, *row, *trail)``, e.g. ``armkit.inverse_dynamics(robot, q, qd,
            qdd)`` or ``pin.computeFrameJacobian(model, data, q, ee, axes)``, exactly a
            user's call, with no lambda around it.
    """

    one: Callable[..., Any] | None
    many: Callable[..., Any] | None = None
    to_armkit: Callable[[Any, Sequence[np.ndarray]], np.ndarray] = as_array
    lead: tuple = ()
    trail: tuple = ()

    def call(self, row: Sequence[np.ndarray]) -> tuple:
        """The arguments of ``one`` for a row of arrays."""
        return (*self.lead, *row, *self.trail)


@dataclass(frozen=True)
class Impl:
    """A library's way of computing an operation.

    Attributes:
        name: as shown in the table, e.g. ``"pinocchio"``.
        bind: ``bind(models)`` returns a :class:`Bound` for ``models.robot``; it may raise
            ``ImportError`` when the library is not installed.
        note: what exactly is called, shown under the table.
    """

    name: str
    bind: Callable[[Models], Bound]
    note: str = ""


@dataclass(frozen=True)
class Operation:
    """An operation compared across libraries.

    Attributes:
        name: e.g. ``"fk"``.
        what: the result in armkit's terms, e.g. ``"T_world_ee (4, 4)"``.
        inputs: the input names it takes, from :data:`INPUTS`.
        impls: armkit's first (it is the reference for the checks and the ratios).
    """

    name: str
    what: str
    inputs: tuple[str, ...]
    impls: tuple[Impl, ...]

    def __post_init__(self) -> None:
        if not self.impls or self.impls[0].name != "armkit":
            raise ValueError(f"operation {self.name!r}: armkit's implementation must come first")
        unknown = set(self.inputs) - set(INPUTS)
        if unknown:
            raise ValueError(f"operation {self.name!r}: unknown inputs {sorted(unknown)}")


def armkit_into(fn: Callable[..., Any], call: str) -> Impl:
    """armkit's batched call writing into an array it is given (``out=``), allocated by the
    first call and then reused, as a simulation or an optimiser that calls it every step
    would: the batch without the cost of fresh memory for its result (docs/benchmarks.md,
    "Fresh memory")."""

    def bind(m: Models) -> Bound:
        robot, kept = m.robot, {}

        def many(*batch: np.ndarray) -> np.ndarray:
            out = kept.get("out")
            if out is None:
                out = kept["out"] = fn(robot, *batch)
            return fn(robot, *batch, out=out)

        return Bound(one=None, many=many)

    return Impl("armkit, out=", bind, f"{call} into an array allocated once (batch only)")
