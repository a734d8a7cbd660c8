"""What the backends of :func:`armkit.symbolic.lambdify` compile: a :class:`Program`, the
tape of a list of outputs in a list of inputs (each line one operation on atoms)."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import sympy as sp

from ._tape import Tape, free_symbols, operation_count

__all__ = ["Program", "Unsupported", "named"]


class Unsupported(Exception):
    """A function a backend cannot compile (its name is the message)."""


class Program:
    """The tape of a list of outputs in a list of input symbols: ``lines`` in order, each
    ``(symbol, expr)`` with ``expr`` one operation on atoms; ``outputs`` atoms or lines."""

    def __init__(
        self,
        inputs: Sequence[sp.Symbol],
        outputs: Sequence[sp.Expr],
        tape: Tape | None = None,
        subs: dict | None = None,
    ) -> None:
        self.inputs = list(inputs)
        if tape is None:  # write the expressions onto a tape of their own
            tape = Tape()
            self.outputs = [tape.absorb(o) for o in outputs]
            self.lines = tape.needed(self.outputs)
        else:  # the tape they were derived on (a robot's), its lines as they are
            self.outputs = list(outputs)
            self.lines = tape.needed(self.outputs)
        if subs:
            self.lines = [(s, e.xreplace(subs)) for s, e in self.lines]
            self.outputs = [o.xreplace(subs) for o in self.outputs]
        known = set(self.inputs) | {s for s, _ in self.lines}
        self.free = {
            f for f in free_symbols(*[x for _, x in self.lines], *self.outputs) if f not in known
        }

    @property
    def operations(self) -> int:
        """Arithmetic operations and function calls of the lines (as ``count_ops``)."""
        return operation_count([e for _, e in self.lines])


def named(text: str, placeholder: str = "NAME") -> tuple[str, str]:
    """Code with its placeholder function name replaced by one made from its hash (the
    same code gets the same name: a key for the caches)."""
    name = "armkit_" + hashlib.sha256(text.encode()).hexdigest()[:24]
    return text.replace(placeholder, name), name


# ------------------------------------------------------------------------- LLVM IR
