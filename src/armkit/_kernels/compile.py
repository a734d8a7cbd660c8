"""How every kernel is compiled, stated once: ``@jit`` is numba's ``njit`` with

- ``cache=True``: compiled once per install, then read from ``__pycache__``;
- ``error_model="numpy"``: a division by zero gives inf or NaN instead of raising, so that
  no kernel raises (an exception inside a cfunc would be printed and the call would seem
  to succeed; the kernels report bad cases by their status instead).

Entry kernels add ``nogil=True`` (the batch driver runs them on several threads); the few
steps that every walk along the chain takes add ``inline="always"`` (measured: fk 240 ->
165 ns and the mass matrix 560 -> 320 ns per configuration on the PUMA 560, see
docs/dev/performance.md).
"""

from __future__ import annotations

from typing import Any

from numba import njit

OPTIONS = {"cache": True, "error_model": "numpy"}


def jit(fn: Any = None, **options: Any) -> Any:
    """``@jit`` or ``@jit(nogil=True, ...)``: ``numba.njit`` with armkit's options."""
    if fn is None:
        return lambda f: njit(f, **OPTIONS, **options)
    return njit(fn, **OPTIONS)
