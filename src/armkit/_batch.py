"""The one batch driver: every batched kernel call goes through :func:`run`.

A kernel processes rows ``lo:hi`` of a batch (it releases the GIL). ``run`` times two
small chunks on the calling thread, then splits the rest into chunks of at most about
``CHUNK_SECONDS`` each (and at least four per thread) and runs them on ``threads()``
threads, the calling one among them. So a large batch uses every core, a small one
(under ``PARALLEL_AFTER`` seconds of work) pays nothing for threads, Ctrl-C is noticed
between chunks (within a chunk's time: the other threads finish theirs, then
KeyboardInterrupt goes on), and a batch that will take more than ``PROGRESS_AFTER``
seconds shows a progress bar on a terminal's stderr (tqdm). Each row is computed by the same code
whatever the chunking, so a batch equals a loop of single calls.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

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
    env = os.environ.get("ARMKIT_THREADS", "")
    if env.strip().isdigit() and int(env) > 0:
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


def run(work: Work, N: int, *, what: str = "batch") -> tuple[int, int]:
    """Run ``work(lo, hi)`` over rows ``0:N``. Returns ``(status, lo)``: the first nonzero
    status a chunk returned, in row order, and that chunk's first row (``(0, 0)`` if all
    went well). A chunk that fails does not stop the others."""
    if N <= 0:
        return 0, 0
    lo, per_row = 0, float("inf")
    for _ in range(2):  # two small chunks on this thread, timed: the first may compile or load
        hi = min(N, lo + FIRST_ROWS)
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
    size = max(FIRST_ROWS, int(CHUNK_SECONDS / max(per_row, 1e-12)))
    if nthreads > 1:
        size = max(FIRST_ROWS, min(size, -(-rest // (4 * nthreads))))  # a few chunks each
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
