"""One configuration from the C caller (``armkit._fastcall.Kernel``, ``armkit._dispatch.fast``).

A kernel that answers single calls declares its entry beside it::

    @entry("mass_matrix", inputs=(N,), out=(N, N))
    def one_mass_matrix(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
        D = matrices(o, orr, oc, mr - 1, mr - 1)
        return mass_matrix(packed(m, mr, mc), rows(a, ar, ac), D)

a function of ``SIGNATURE``'s arguments: the packed robot, up to three inputs and the
result, each a pointer with its rows and columns (``ar = 1`` row of ``ac`` numbers for an
input; ``oc`` the result's numbers). ``inputs`` are the inputs' lengths and ``out`` the
result's shape, ``N`` standing for the robot's n and ``N1`` for n + 1 (``()``: a number).
The C caller gets ``(cfunc, inputs, out)`` from :func:`compiled` when it first calls the
entry, checks every array against ``inputs`` and makes the result. The API asks for it by
its name (``fast["mass_matrix"]``); nothing else lists the entries.

Nothing here may raise: an exception in a cfunc is printed and the call returns 0, which
would pass for success. So an entry views an array only with sizes that fit what the
caller gave (``rows``; ``matrices`` and ``cubes``: an empty view otherwise, which the kernel
refuses), and the kernels check every shape against the robot and are compiled with
numpy's error model (a division by zero gives inf, not an exception).
"""

from __future__ import annotations

import importlib
import pkgutil
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba import carray, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic

from .compile import cfunc, jit

_P, _I = types.CPointer(types.float64), types.int64
SIGNATURE = _I(_P, _I, _I, _P, _I, _I, _P, _I, _I, _P, _I, _I, _P, _I, _I)
N, N1 = -1, -2  # the robot's n and n + 1, in an entry's input lengths and result shape

ENTRIES: dict[str, tuple[Callable, tuple[int, ...], tuple[int, ...]]] = {}


def entry(name: str, *, inputs: tuple[int, ...], out: tuple[int, ...]) -> Callable:
    """Declare the function below as the single-call entry ``name`` (see the module
    docstring)."""

    def declare(fn: Callable) -> Callable:
        ENTRIES[name] = (fn, inputs, out)
        return fn

    return declare


_compiled: dict[str, tuple[Any, tuple[int, ...], tuple[int, ...]]] = {}
_lock = threading.Lock()


def declared() -> list[str]:
    """The names of every entry (every kernel module imported: each declares its own)."""
    for module in pkgutil.iter_modules([str(Path(__file__).parent)]):
        importlib.import_module(f"{__package__}.{module.name}")
    return sorted(ENTRIES)


def compiled(name: str) -> tuple[Any, tuple[int, ...], tuple[int, ...]]:
    """``(cfunc, inputs, out)`` of the entry ``name``, compiled as a cfunc on first use
    (cached on disk like every kernel), once however many threads ask at a time."""
    with _lock:
        if name not in _compiled:
            if name not in ENTRIES:
                declared()
            fn, inputs, out = ENTRIES[name]
            _compiled[name] = (cfunc(SIGNATURE, fn), inputs, out)
        return _compiled[name]


@intrinsic
def readonly(typingctx, a):
    """The same array, typed read-only: a robot's packed array is read-only, so the
    kernels are compiled for that type once, whether called from Python or from here."""
    ro = a.copy(readonly=True)

    def codegen(context, builder, signature, args):  # the same array; only its type changes
        return impl_ret_borrowed(context, builder, signature.return_type, args[0])

    return ro(a), codegen


@jit
def packed(m, mr, mc):
    """The packed robot behind a pointer."""
    return readonly(carray(m, (mr, mc)))


@jit(inline="always")
def rows(a, ar, ac):
    """The ``(ar, ac)`` array behind a pointer: an input's one row, or a result of ``ac``
    numbers a row."""
    return carray(a, (ar, ac))


@jit(inline="always")
def matrices(o, orr, oc, r, c):
    """The result behind a pointer as ``(orr, r, c)``, or ``(0, r, c)`` when a row of it does
    not hold ``r * c`` numbers (the kernel then refuses it)."""
    return carray(o, (orr if r >= 0 and c >= 0 and oc == r * c else 0, max(r, 0), max(c, 0)))


@jit(inline="always")
def cubes(o, orr, oc, n):
    """``(orr, n, n, n)``, as ``matrices``."""
    return carray(o, (orr if n >= 0 and oc == n * n * n else 0, max(n, 0), max(n, 0), max(n, 0)))
