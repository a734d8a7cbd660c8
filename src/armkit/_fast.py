"""One step from Python to a compiled single-configuration kernel.

``call(kernel, model, kind, *inputs)`` runs a kernel on one configuration and returns a new
result array, or None when an input is not a float64, C-contiguous, writable ``(n,)`` array
or the kernel refuses it (a NaN, a wrong length): the caller then takes its general path,
which validates the input and says what is wrong. ``model`` is the robot packed in one
float64 array ending with n; ``kind`` is the result's shape: 0 ``(n,)``, 1 ``(n, n)``,
2 ``(n, n, n)``, 3 ``(4, 4)``, 4 ``(6, n)``.

With the C extension ``armkit._fastcall`` (built at install when a C compiler is there),
``kernel`` is the address of a numba ``cfunc`` taking the arrays' data pointers
(``bind``), and the call skips numba's dispatcher, which costs about 0.1 us plus 0.05 us
per array. Without it, ``kernel`` is the numba function compiled for exactly one signature
(``*_one``) and ``call`` is a Python stand-in with the same contract.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from ._fastcall import call as _c_call
except ImportError:  # pragma: no cover - installed without a C compiler
    _c_call = None

COMPILED = _c_call is not None


def _shape(kind: int, n: int) -> tuple[int, ...]:
    return ((n,), (n, n), (n, n, n), (4, 4), (6, n))[kind]


def _numba_call(kernel: Any, model: np.ndarray, kind: int, *inputs: Any) -> Any:
    """``call`` without the extension: the ``*_one`` kernel through numba's dispatcher
    (which raises TypeError for an input of another type)."""
    for x in inputs:
        if x.ndim != 1:  # a batch: numba would take ~0.1 ms to word its TypeError
            return None
    out = np.empty(_shape(kind, int(model[-1])))
    return None if kernel(*inputs, model, out) else out


call = _c_call if COMPILED else _numba_call


def first_call(namespace: dict[str, Any], name: str, kernels: Any, q: Any) -> bool:
    """On the slow path after a fast path failed: if q is one configuration and the kernel
    ``namespace["_" + name]`` is not bound yet, bind it now (``bind``; only this kernel is
    compiled) and return True, so that the caller takes its fast path at once. Going on
    through the general path would compile its batch kernels too (a cold first call of
    ``inverse_dynamics`` took 50 s that way, most of it the SIMD-lane batch kernels)."""
    key = f"_{name}"
    if namespace[key] is not None or not (isinstance(q, np.ndarray) and q.ndim == 1):
        return False
    namespace[key] = bind(kernels(), name)
    return True


def bind(module: Any, name: str) -> Any:
    """The kernel ``call`` takes for ``module.<name>``: the address of ``<name>_c`` compiled
    as a cfunc, or, without the extension, ``<name>_one`` compiled for exactly its
    signature ``module.ONE_SIGS[name]`` (so that numba rejects any other input instead of
    compiling for it). Either is cached like every kernel; only the one used is compiled."""
    if COMPILED:
        from numba import cfunc, types

        ptr = types.CPointer(types.float64)
        sig = types.int64(ptr, ptr, ptr, ptr, ptr, types.int64)
        return cfunc(sig, cache=True)(getattr(module, f"{name}_c")).address
    from numba import njit

    return njit(module.ONE_SIGS[name], cache=True)(getattr(module, f"{name}_one"))
