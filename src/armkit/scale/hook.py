"""The two lines by which armkit's API reaches Dask, and the one-line message when the
extra is missing. Light: nothing here imports dask (or any other part of armkit).

A batched function's general path (after its one-configuration fast path, which a dask
array never takes) begins with::

    if dask_input(q, qd):
        return over_blocks(coriolis_matrix, locals())

and :func:`armkit.simulate` with the same two lines calling :func:`simulate_blocks`. So a
batch with NumPy inputs pays :func:`dask_input`'s check (0.07-0.1 us measured on a loaded
machine: no dask array can exist before ``dask.array`` is imported, and a NumPy array is
told apart by its type) and the single-configuration fast path nothing at all: a
decorator's wrapper would cost 55-170 ns on every call (11-34% of a 0.5 us ``fk``).
``locals()`` there holds exactly the call's arguments (nothing is assigned before it).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

INSTALL = "pip install 'armkit[dask]'"


class MissingExtraError(ImportError):
    """The optional extra ``armkit[dask]`` is not installed; the message says how to."""


def require(what: str) -> None:
    """A :class:`MissingExtraError` naming ``what`` and the install command unless dask
    (with dask.array), distributed and zarr import."""
    for module in ("zarr", "dask.array", "distributed"):
        try:
            __import__(module)
        except ImportError as e:
            raise MissingExtraError(
                f"{what} needs the optional extra armkit[dask] (dask, distributed, zarr; "
                f"{module} is missing: {e}): {INSTALL}"
            ) from None


_modules = sys.modules
_ndarray: Any = None  # numpy.ndarray, once numpy is imported (armkit imports it first)
_Array: Any = None  # dask.array.Array, once dask.array is imported


def dask_input(*xs: Any) -> bool:
    """Whether any of ``xs`` is a ``dask.array.Array``."""
    global _Array, _ndarray
    if _Array is None:
        da = _modules.get("dask.array")
        if da is None:  # no dask array can exist before dask.array is imported
            return False
        _Array = getattr(da, "Array", None)  # (None while dask.array is being imported)
        if _Array is None:
            return False
        _ndarray = _modules["numpy"].ndarray
    for x in xs:
        if type(x) is not _ndarray and isinstance(x, _Array):  # (isinstance is the slow one)
            return True
    return False


def refuse_dask(x: Any, name: str) -> None:
    """An InputError when ``x`` is a dask array where armkit takes only NumPy arrays (which
    would otherwise compute it whole, silently)."""
    if dask_input(x):
        from ..errors import InputError

        raise InputError(
            f"{name} is a dask array, which armkit takes only for the configuration inputs of "
            f"its batched functions (docs/scale.md): give {name} as a NumPy array "
            f"({name}.compute() if it is small)"
        )


def over_blocks(fn: Callable[..., Any], given: dict[str, Any]) -> Any:
    """``fn`` (a public function of armkit) called with the arguments in ``given``, some of
    them dask arrays: lazy dask results (see :mod:`armkit.scale.arrays`)."""
    from .arrays import over_blocks as run

    return run(fn, given)


def simulate_blocks(given: dict[str, Any]) -> Any:
    """:func:`armkit.simulate` with the arguments in ``given``, the initial states (and
    per-run parameters) dask arrays: a lazy trajectory (see :mod:`armkit.scale.simulation`)."""
    from .simulation import simulate

    return simulate(given)
