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
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from ._env import setting

CHUNK_SECONDS = 0.02  # a chunk's work: short enough to stop within it, long enough to amortise
FIRST_ROWS = 32  # the timed first chunk
PROGRESS_AFTER = 2.0  # seconds of estimated work before a progress bar shows
PARALLEL_AFTER = 5e-4  # seconds of work below which a batch stays on the calling thread
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_pool_lock = threading.Lock()
progress_enabled = True

Work = Callable[[int, int], int]


def threads() -> int:
    """How many threads a batch uses: ``ARMKIT_THREADS`` if set, else the CPUs this process
    may run on."""
    env = setting("ARMKIT_THREADS", "a whole number of threads >= 1", integer=True, minimum=1)
    if env is not None:
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _executor(workers: int) -> ThreadPoolExecutor:
    """The pool of helper threads, made (again, larger) when a batch needs more."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < workers:
            _pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="armkit")
            _pool_size = workers
        return _pool


def run(
    work: Work,
    N: int,
    *,
    what: str = "batch",
    max_rows: int | None = None,
    stop: Any = None,
) -> tuple[int, int]:
    """Run ``work(lo, hi)`` over rows ``0:N``. Returns ``(status, lo)``: the first nonzero
    status a chunk returned, in row order, and that chunk's first row (``(0, 0)`` if all
    went well). A chunk that fails does not stop the others. ``max_rows``: the most rows
    in a chunk; ``stop``: see the module docstring."""
    if N <= 0:
        return 0, 0
    if stop is not None and threading.current_thread() is threading.main_thread():
        return _interruptible(work, N, what, max_rows, stop)
    return _run(work, N, what, max_rows)


def _interruptible(
    work: Work, N: int, what: str, max_rows: int | None, stop: Any
) -> tuple[int, int]:
    """``_run`` on a helper thread while this (the main) thread waits, so that Ctrl-C is
    seen at once: it sets ``stop[0]``, waits for the kernels to notice (within a step) and
    raises KeyboardInterrupt."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["result"] = _run(work, N, what, max_rows)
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


def _run(work: Work, N: int, what: str, max_rows: int | None) -> tuple[int, int]:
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
    bar = _progress(what, N, lo) if seconds / nthreads > PROGRESS_AFTER else None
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

    helpers = [_executor(nthreads - 1).submit(loop) for _ in range(nthreads - 1)]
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


def _progress(what: str, total: int, done: int):
    if not progress_enabled or not sys.stderr or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, initial=done, desc=f"armkit {what}", unit="rows", leave=False)
