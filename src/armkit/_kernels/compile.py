"""How every kernel is compiled, stated once: ``@jit`` is numba's ``njit`` with

- ``cache=True``: compiled once per install, then read from numba's cache (``__pycache__``
  beside the sources, or numba's user-wide cache for a read-only install; ``NUMBA_CACHE_DIR``
  first when it is set), keyed on **all** the kernel sources (below);
- ``error_model="numpy"``: a division by zero gives inf or NaN instead of raising, so that
  no kernel raises (an exception inside a cfunc would be printed and the call would seem
  to succeed; the kernels report bad cases by their status instead).

Entry kernels add ``nogil=True`` (the batch driver runs them on several threads). numba
compiles every function on its own, about 0.1 s each, and a kernel's first call compiles
all it calls; numba's own inlining (``inline="always"``) saves that for the small leaf
helpers (vector arithmetic, reading an array), and for the chain step and a link's spatial
inertia, which every kernel runs per joint, it also saves a call (fk 240 -> 175 ns per
configuration on the PUMA 560). Inlining more small helpers makes the kernels slower to
compile, not faster to run (docs/dev/performance.md). The one other kind inlined is a thin
layer with one caller over a large call tree (the integrators' ``members`` and
``rk45_member``, IK's ``ik_one`` and ``descend``): numba links every function's callees
into it, then optimises and emits machine code for the whole again, so each such layer
compiled apart paid its tree's LLVM work once more (the "simulate (rk4)" warm task 58 ->
49 s).

One rule for calls between kernels: pass an integer as ``np.int64(...)``, never as a literal
or a module constant (``f(x, 0)``, ``f(x, WORLD)``) or a counter that starts at a literal:
numba compiles the callee once for the literal's own type and again for ``int64``.

**The cache.** numba keys a cached kernel on its own source file: a kernel that inlines or
calls code of another module would keep its old machine code after that module changed.
So armkit's kernels are cached by locators (numba's own, the ones
``NUMBA_CACHE_LOCATOR_CLASSES`` names) whose source stamp is :data:`FINGERPRINT`, the hash
of every kernel source and of the modules they import (``SOURCES``): after a change to any
of them every cached kernel is stale, and numba compiles it again and replaces its files
(written to a temporary file, then renamed: two processes never read each other's
half-written files).
Nothing is deleted, and nothing written, at import. The locators are set only while
armkit's kernels are decorated (:func:`_sources_stamp`), so other numba code in the
process keeps numba's own.
"""

from __future__ import annotations

import contextlib
import hashlib
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from numba import cfunc as numba_cfunc
from numba import njit
from numba.core import caching, config

OPTIONS = {"cache": True, "error_model": "numpy"}
HERE = Path(__file__).resolve().parent
#: Every source a kernel is compiled from: the kernels and the modules below them they import.
SOURCES = (
    *sorted(HERE.glob("*.py")),
    *(HERE.parent / f for f in ("_packed.py", "_boundary.py", "_linalg.py")),
)


def fingerprint() -> str:
    """The SHA-256 of every kernel source (``SOURCES``)."""
    h = hashlib.sha256()
    for path in SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


FINGERPRINT = fingerprint()


class _AllSources:
    """A locator mixin: a kernel's cache is fresh while every kernel source is unchanged
    (any other function keeps numba's stamp, its own file)."""

    _py_file: str

    def get_source_stamp(self) -> Any:
        if Path(self._py_file).resolve().parent == HERE:
            return FINGERPRINT
        return super().get_source_stamp()  # type: ignore[misc]


class UserProvided(_AllSources, caching.UserProvidedCacheLocator):
    """``NUMBA_CACHE_DIR``, when it is set."""


class InTree(_AllSources, caching.InTreeCacheLocator):
    """``__pycache__`` beside the sources."""


class UserWide(_AllSources, caching.UserWideCacheLocator):
    """numba's user-wide cache (a read-only install)."""


LOCATORS = ",".join(f"{__name__}.{c.__name__}" for c in (UserProvided, InTree, UserWide))
_lock = threading.RLock()  # (a kernel module imported while one compiles decorates its own)


@contextlib.contextmanager
def _sources_stamp() -> Iterator[None]:
    """numba's cache locators are armkit's while a kernel is decorated (numba makes a
    function's cache, and picks its locator, when it is decorated)."""
    with _lock:
        before = config.CACHE_LOCATOR_CLASSES
        config.CACHE_LOCATOR_CLASSES = LOCATORS
        try:
            yield
        finally:
            config.CACHE_LOCATOR_CLASSES = before


def jit(fn: Any = None, **options: Any) -> Any:
    """``@jit`` or ``@jit(nogil=True, ...)``: ``numba.njit`` with armkit's options."""

    def make(f: Any) -> Any:
        with _sources_stamp():
            return njit(f, **OPTIONS, **options)

    return make if fn is None else make(fn)


def cfunc(signature: Any, fn: Any) -> Any:
    """``fn`` compiled as a numba cfunc of ``signature`` with armkit's options."""
    with _sources_stamp():
        return numba_cfunc(signature, **OPTIONS)(fn)
