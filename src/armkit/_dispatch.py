"""How the API reaches the compiled kernels: one fast path for single configurations, one
batch path, and a word on stderr while a kernel compiles.

- ``fast[name](robot.packed, q, ...)`` runs the single-call entry ``name`` (declared beside
  its kernel: armkit._kernels.entry) on one configuration through the C caller
  ``armkit._fastcall.Kernel`` (compiled at install; a Python stand-in with the same
  contract when it is missing, or when the C caller cannot bind): a new result, or None
  when an input is not one float64 configuration of the right length, is not finite, or
  the result is not finite. The API then takes its general path, which says what is wrong.
- ``kernels()`` is the compiled kernel modules (numba imported on first use), and
  ``run_batch(name, work, N)`` runs ``work(lo, hi)`` over a batch through the one batch
  driver (armkit._batch), announcing a first compile.
"""

from __future__ import annotations

import contextlib
import contextvars
import importlib
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from . import _batch
from ._boundary import BAD_SHAPE
from ._inputs import all_finite, overflow_error, writable

ANNOUNCE_AFTER = 2.0  # seconds of compiling before armkit says so
TICK = 5.0  # then a line every this many seconds until it is done
_compiled: set[str] = set()
_lock = threading.Lock()


_quiet: contextvars.ContextVar[bool] = contextvars.ContextVar("armkit_quiet", default=False)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """No word of compiling within the block (in this thread): ``armkit warm`` says what it
    compiles itself. ``ARMKIT_QUIET`` set in the environment silences every call."""
    token = _quiet.set(True)
    try:
        yield
    finally:
        _quiet.reset(token)


@contextlib.contextmanager
def announce(what: str) -> Iterator[None]:
    """Say on stderr, once ``ANNOUNCE_AFTER`` seconds have passed, that ``what`` is being
    compiled (the first use after an install; numba caches the result on disk), then how
    long it has taken every ``TICK`` seconds, and when it is done."""
    if what in _compiled or _quiet.get() or os.environ.get("ARMKIT_QUIET"):
        yield
        return
    done = threading.Event()
    start = time.monotonic()

    def tell() -> None:
        if done.wait(ANNOUNCE_AFTER):
            return
        print(
            f"armkit: compiling {what} (only on first use after an install; cached after)...",
            file=sys.stderr,
            flush=True,
        )
        while not done.wait(TICK):
            print(f"armkit: still compiling {what}: {time.monotonic() - start:.0f} s",
                  file=sys.stderr, flush=True)  # fmt: skip
        print(f"armkit: {what} ready after {time.monotonic() - start:.0f} s", file=sys.stderr,
              flush=True)  # fmt: skip

    teller = threading.Thread(target=tell, name="armkit-announce", daemon=True)
    teller.start()
    try:
        yield
    finally:
        done.set()
        teller.join()
        with _lock:
            _compiled.add(what)


class _Kernels:
    """The compiled kernel modules by name (``kernels().dynamics``), each imported, and
    numba with it, on first use."""

    def __getattr__(self, name: str) -> Any:
        module = importlib.import_module(f"armkit._kernels.{name}")
        setattr(self, name, module)
        return module


_KERNELS = _Kernels()


def kernels() -> Any:
    """The compiled kernel modules (``kernels().chain``, ``.dynamics``, ...)."""
    return _KERNELS


def dynamics_kernel(name: str, N: int, module: str = "dynamics") -> Any:
    """The kernel ``name`` of ``armkit._kernels.<module>`` (the dynamics, the articulated
    bodies', the derivatives') for a batch of N rows: its ``_blocks`` form, which runs
    ``lanes.LANES`` configurations at a time, once N fills a block (the same bits, 2-5x
    faster), else the one-configuration-at-a-time kernel."""
    k = kernels()
    return getattr(getattr(k, module), name + "_blocks" if N >= k.lanes.LANES else name)


def run_batch(
    what: str,
    work: Callable[[int, int], int],
    N: int,
    *,
    max_rows: int | None = None,
    stop: np.ndarray | None = None,
) -> tuple[int, int]:
    """``armkit._batch.run(work, N)``, announcing the kernel's compile on its first use."""
    with announce(what):
        return _batch.run(work, N, what=what, max_rows=max_rows, stop=stop)


#: The status of a chunk whose result has a NaN or an infinity in its row b: OVERFLOW - b.
OVERFLOW = -2


def first_nonfinite(a: np.ndarray) -> int:
    """The first row of ``a`` with a NaN or an infinity, or -1 (see
    :func:`armkit._inputs.all_finite`)."""
    if all_finite(a):
        return -1
    bad = ~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)
    return int(np.argmax(bad))


def call(
    what: str,
    kernel: Any,
    N: int,
    model: np.ndarray,
    *args: Any,
    results: int = 1,
    names: tuple[str, ...] = (),
    batch: tuple[int, ...] = (),
    max_rows: int | None = None,
    stop: np.ndarray | None = None,
) -> tuple[int, int]:
    """Run ``kernel(model, *args)`` over a batch of N rows: every array argument of two or
    more dimensions with N rows is cut into the driver's chunks; the others (scalars, 1-d
    arrays, arrays of one row shared by all rows, such as a wrench or a point) are passed
    whole. The last ``results`` arguments are the results: a chunk whose results hold a NaN
    or an infinity (finite inputs too large for float64) raises an InputError
    (:func:`armkit._inputs.overflow_error`) naming the configuration (in ``batch``, the
    batch shape) and how large the first ``len(names)`` arguments were there. Returns
    ``(status, row)`` as :func:`armkit._batch.run`, the row absolute; a status of
    BAD_SHAPE (an array that does not fit) is a bug in armkit and raises. ``max_rows`` and
    ``stop`` go to the driver (see :mod:`armkit._batch`)."""
    split = len(args) - results
    # numba compiles a kernel again for read-only or strided arrays (a user's, or a view
    # from np.broadcast_to): the kernels get writable C-contiguous ones (copies only where
    # needed), so that one compile serves all.
    args = tuple(writable(a) if isinstance(a, np.ndarray) else a for a in args)

    def work(lo: int, hi: int) -> int:
        cut = args if hi - lo == N else [
            a[lo:hi] if isinstance(a, np.ndarray) and a.ndim > 1 and a.shape[0] == N else a
            for a in args
        ]  # fmt: skip
        status = int(kernel(model, *cut))
        if status == 0:
            for a in cut[split:]:
                b = first_nonfinite(a)
                if b >= 0:
                    return OVERFLOW - b
        return status

    if N == 1 and stop is None and what in _compiled:  # one row: no chunks, no threads
        status, lo = work(0, 1), 0
    else:
        status, lo = run_batch(what, work, N, max_rows=max_rows, stop=stop)
    if status == BAD_SHAPE:
        raise RuntimeError(f"armkit bug: {what} got arrays that do not fit the robot")
    if status <= OVERFLOW:
        row = lo + OVERFLOW - status
        inputs = {name: (a[row] if isinstance(a, np.ndarray) and a.ndim > 1 and a.shape[0] == N
                         else a) for name, a in zip(names, args, strict=False)}  # fmt: skip
        where = None
        if batch:
            where = f"configuration {tuple(int(i) for i in np.unravel_index(row, batch))}"
        raise overflow_error(what, inputs, where)
    return status, lo


def _loader(name: str) -> Callable[[], Any]:
    def load() -> Any:
        with announce(name):
            return kernels().entry.compiled(name)

    return load


class PythonKernel:
    """The C caller's contract in Python, for an install without a C compiler (and for the
    C caller to hand calls to when it cannot bind): the same checks, then the cfunc through
    ctypes (slower by a microsecond or two)."""

    def __init__(self, loader: Callable[[], Any]):
        self.loader = loader
        self.fn: Any = None
        self.inputs: tuple[int, ...] = ()
        self.out: tuple[int, ...] = ()

    @property
    def bound(self) -> bool:
        return self.fn is not None

    def __call__(self, model: Any, *xs: Any) -> Any:
        if self.fn is None:
            cf, self.inputs, self.out = self.loader()
            self.fn = cf.ctypes
        if len(xs) != len(self.inputs) or not _plain(model, 2) or model.shape[0] < 2:
            return None
        n = model.shape[0] - 1
        for x, want in zip(xs, self.inputs, strict=True):
            length = n if want == -1 else want
            if not _plain(x, 1) or x.shape[0] != length or not np.isfinite(x).all():
                return None
        shape = tuple(n if d == -1 else n + 1 if d == -2 else d for d in self.out)
        result = np.empty(shape)
        import ctypes

        def ptr(a: np.ndarray) -> Any:
            return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

        slots: list[Any] = []
        for i in range(3):
            slots += [ptr(xs[i]), 1, xs[i].shape[0]] if i < len(xs) else [ptr(_EMPTY), 0, 0]
        status = self.fn(ptr(model), *model.shape, *slots, ptr(result), 1, result.size)
        if status != 0 or not np.isfinite(result).all():
            return None
        return result


_EMPTY = np.zeros(1)


def _plain(x: Any, ndim: int) -> bool:
    return (
        type(x) is np.ndarray
        and x.ndim == ndim
        and x.dtype == np.float64
        and x.flags.c_contiguous
        and x.flags.aligned
    )


try:
    from ._fastcall import Kernel as _Caller
except ImportError:  # pragma: no cover - installed without a C compiler
    _Caller = PythonKernel
COMPILED = _Caller is not PythonKernel


class _Singles(dict):
    """``fast[name]``: the caller of the single-call entry ``name``
    (armkit._kernels.entry), made on first use: the C one, which hands every call to the
    Python one if it cannot bind the cfunc (numba changed), or the Python one alone."""

    def __missing__(self, name: str) -> Any:
        python = PythonKernel(_loader(name))
        self[name] = _Caller(_loader(name), python) if COMPILED else python
        return self[name]


fast: dict[str, Any] = _Singles()
