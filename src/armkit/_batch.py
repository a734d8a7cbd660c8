"""The one batch driver: every batched kernel call goes through :func:`run`.

A kernel processes rows ``lo:hi`` of a batch (it releases the GIL). ``run`` times two
small chunks on the calling thread (the first may compile or load the kernel), then splits
the rest into chunks of at most about ``CHUNK_SECONDS`` each (and at least four per thread)
and runs them on ``threads()`` threads, the calling one among them. So a large batch uses
every core, a small one (under ``PARALLEL_AFTER`` seconds of work) pays nothing for
threads, Ctrl-C is noticed between chunks (within a chunk's time: the other threads finish
theirs, then KeyboardInterrupt goes on), and a batch that will take more than
``PROGRESS_AFTER`` seconds shows a progress bar on a terminal's stderr (tqdm). Each row is
computed by the same code whatever the chunking, so a batch equals a loop of single calls.

Rows whose time varies (inverse kinematics: a reachable target takes a dozen steps, an
unreachable one the whole budget) give the driver ``max_rows``, the most rows a chunk may
hold. Work that may take long even for one row (many restarts) gives it ``stop``, a
one-element array the kernel reads between its steps: every chunk then runs on helper
threads while the calling thread waits, and Ctrl-C sets ``stop[0] = 1``, so that the
kernel returns within a step and KeyboardInterrupt goes on at once (measured: under 0.3 s
for a 1e7-row forward kinematics, a 2e5-target IK batch and one IK call of 200,000
restarts).

Settings are per call or per context, never process-wide switches: ``run(..., threads=,
progress=)``, or ``with settings(threads=2, progress=False):`` around several calls (a
context variable: it holds in the block, in that thread, and goes with the block). The one
thing shared is the pool of helper threads, which grows when a batch needs more (the old
pool is shut down: its threads finish their chunks and exit).
"""

from __future__ import annotations

import contextvars
import os
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from ._env import setting
from .errors import InputError, brief

CHUNK_SECONDS = 0.02  # a chunk's work: short enough to stop within it, long enough to amortise
FIRST_ROWS = 32  # the timed first chunk
PROGRESS_AFTER = 2.0  # seconds of estimated work before a progress bar shows
PARALLEL_AFTER = 5e-4  # seconds of work below which a batch stays on the calling thread
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_pool_lock = threading.Lock()
#: ``settings``' values in the current context: {"threads": int, "progress": bool}
_settings: contextvars.ContextVar[dict[str, Any]] = contextvars.ContextVar("armkit_batch")

Work = Callable[[int, int], int]


class settings:  # a function to its callers: ``with settings(threads=2):``
    """Within ``with settings(threads=..., progress=...):`` (in this thread), batches use at
    most ``threads`` threads and show a progress bar or not (None: as outside the block).
    Public as ``armkit.batch_settings``."""

    def __init__(self, *, threads: int | None = None, progress: bool | None = None) -> None:
        if threads is not None and (
            isinstance(threads, (bool, np.bool_))
            or not isinstance(threads, (int, np.integer))
            or threads < 1
        ):
            raise InputError(f"threads must be an integer >= 1; got {brief(threads)}")
        if progress is not None and not isinstance(progress, (bool, np.bool_)):
            raise InputError(f"progress must be True or False or None; got {brief(progress)}")
        self.changes = {"threads": threads, "progress": progress}
        self.tokens: list[contextvars.Token[dict[str, Any]]] = []

    def __enter__(self) -> settings:
        now = dict(_settings.get({}))
        now.update({k: v for k, v in self.changes.items() if v is not None})
        self.tokens.append(_settings.set(now))
        return self

    def __exit__(self, *exc: Any) -> None:
        _settings.reset(self.tokens.pop())


def threads() -> int:
    """How many threads a batch uses: ``settings(threads=)`` within such a block, else
    ``ARMKIT_THREADS`` if set, else the CPUs this process may run on."""
    chosen = _settings.get({}).get("threads")
    if chosen is not None:
        return int(chosen)
    env = setting("ARMKIT_THREADS", "a whole number of threads >= 1", integer=True, minimum=1)
    if env is not None:
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _submit(workers: int, fn: Callable[[], None]) -> list[Future[None]]:
    """``fn`` on ``workers`` helper threads of the pool, which is made (again, larger) when
    a batch needs more; the pool it replaces is shut down (its threads finish what they run
    and exit). Under the lock, so that no batch submits to a pool being replaced."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < workers:
            old = _pool
            _pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="armkit")
            _pool_size = workers
            if old is not None:
                old.shutdown(wait=False)
        return [_pool.submit(fn) for _ in range(workers)]


def run(
    work: Work,
    N: int,
    *,
    what: str = "batch",
    max_rows: int | None = None,
    stop: Any = None,
    progress: bool | None = None,
) -> tuple[int, int]:
    """Run ``work(lo, hi)`` over rows ``0:N``. Returns ``(status, lo)``: the first nonzero
    status a chunk returned, in row order, and that chunk's first row (``(0, 0)`` if all
    went well). A chunk that fails does not stop the others. ``max_rows``: the most rows
    in a chunk; ``stop``: see the module docstring; ``progress``: False hides the bar
    (None: as ``settings`` says, by default shown)."""
    if N <= 0:
        return 0, 0
    if progress is None:
        progress = _settings.get({}).get("progress", True)
    if stop is not None and threading.current_thread() is threading.main_thread():
        return _interruptible(work, N, what, max_rows, stop, progress)
    return _run(work, N, what, max_rows, progress)


def _interruptible(
    work: Work, N: int, what: str, max_rows: int | None, stop: Any, progress: bool
) -> tuple[int, int]:
    """``_run`` on a helper thread while this (the main) thread waits, so that Ctrl-C is
    seen at once: it sets ``stop[0]``, waits for the kernels to notice (within a step) and
    raises KeyboardInterrupt."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["result"] = _run(work, N, what, max_rows, progress)
        except BaseException as e:  # handed to the waiting thread
            box["error"] = e

    helper = threading.Thread(target=target, name="armkit-batch", daemon=True)
    helper.start()
    try:
        while helper.is_alive():
            helper.join(0.05)
    except BaseException:
        stop[0] = 1.0
        helper.join()
        raise
    if "error" in box:
        raise box["error"]
    return box["result"]


def _run(work: Work, N: int, what: str, max_rows: int | None, progress: bool) -> tuple[int, int]:
    first = FIRST_ROWS if max_rows is None else max(1, min(FIRST_ROWS, max_rows))
    lo, per_row = 0, float("inf")
    for _ in range(2):  # two small chunks on this thread, timed: the first may compile or load
        hi = min(N, lo + first)
        t0 = time.perf_counter()
        status = work(lo, hi)
        per_row = min(per_row, (time.perf_counter() - t0) / (hi - lo))
        if status:
            return status, lo
        lo = hi
        if lo >= N:
            return 0, 0
    rest = N - lo
    seconds = per_row * rest
    nthreads = threads() if seconds > PARALLEL_AFTER else 1
    size = max(first, int(CHUNK_SECONDS / max(per_row, 1e-12)))
    if max_rows is not None:
        size = max(1, min(size, max_rows))
    if nthreads > 1:
        size = max(first, min(size, -(-rest // (4 * nthreads))))  # a few chunks each
    chunks = [(a, min(N, a + size)) for a in range(lo, N, size)]
    nthreads = min(nthreads, len(chunks))
    slow = progress and seconds / nthreads > PROGRESS_AFTER
    bar = progress_bar(what, N, initial=lo, unit="rows") if slow else None
    results: dict[int, int] = {}
    stop = threading.Event()
    taken = iter(range(len(chunks)))
    lock = threading.Lock()

    def loop() -> None:
        while not stop.is_set():
            with lock:
                k = next(taken, None)
            if k is None:
                return
            a, b = chunks[k]
            results[k] = work(a, b)
            if bar is not None:
                bar.update(b - a)

    helpers = _submit(nthreads - 1, loop) if nthreads > 1 else []
    try:
        loop()
        for h in helpers:
            h.result()
    except BaseException:
        stop.set()
        for h in helpers:
            h.exception()  # wait for the chunk each is on
        raise
    finally:
        if bar is not None:
            bar.close()
    for k in range(len(chunks)):
        if results.get(k, 0):
            return results[k], chunks[k][0]
    return 0, 0


def progress_bar(what: str, total: int, **options: Any) -> Any:
    """A tqdm bar ``armkit {what}`` on stderr, or None when stderr is not a terminal."""
    if not sys.stderr or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, desc=f"armkit {what}", leave=False, **options)
