"""How every kernel is compiled, stated once: ``@jit`` is numba's ``njit`` with

- ``cache=True``: compiled once per install, then read from ``__pycache__``;
- ``error_model="numpy"``: a division by zero gives inf or NaN instead of raising, so that
  no kernel raises (an exception inside a cfunc would be printed and the call would seem
  to succeed; the kernels report bad cases by their status instead).

Entry kernels add ``nogil=True`` (the batch driver runs them on several threads). numba
compiles every function on its own, about 0.1 s each, and a kernel's first call compiles
all it calls; numba's own inlining (``inline="always"``) saves that for the small leaf
helpers (vector arithmetic, reading an array), and for the chain step and a link's spatial
inertia, which every kernel runs per joint, it also saves a call (fk 240 -> 175 ns per
configuration on the PUMA 560). Inlining more makes the kernels slower to compile, not
faster to run (docs/dev/performance.md).

One rule for calls between kernels: pass an integer as ``np.int64(...)``, never as a literal
or a module constant (``f(x, 0)``, ``f(x, WORLD)``) or a counter that starts at a literal:
numba compiles the callee once for the literal's own type and again for ``int64``.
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
