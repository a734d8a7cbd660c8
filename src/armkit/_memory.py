"""Large results in memory that was used before.

A batch's result (D for 100,000 configurations of a 7-joint arm: 39 MB; a simulation of
256 runs: 57 MB) is a new array. glibc serves an allocation of more than 32 MB (its
largest reuse threshold) from a new mapping and unmaps it when it is freed, so every such
result is fresh memory: the kernel faults in and zeroes every page as the kernels first
write it, and on a VM that hands freed memory back to its host (Firecracker's free page
reporting, this machine) the host must back it again, which costs more than computing
the result (docs/dev/performance.md, "Fresh memory").

``empty(shape)`` keeps the memory of such results for the next one: it is ``np.empty``
for anything under ``MIN_BYTES``; above, it takes a buffer of the same size that an
earlier result released, or a new one, and returns a float64 array on it. The buffer goes
back to the pool when that array and every view of it are gone (``weakref.finalize`` on
the array the views share), so a result in use is never handed out again. At most
``ARMKIT_KEEP_MB`` megabytes (default 256; 0 turns the pool off) of released buffers are
kept, the most recently released; beyond that the oldest are freed as before.
"""

from __future__ import annotations

import math
import threading
import weakref

import numpy as np

from ._env import setting

MIN_BYTES = 32 * 2**20  # below this, glibc reuses freed memory itself
DEFAULT_KEEP_MB = 256

_lock = threading.RLock()  # (a finalizer may run while this thread holds it)
_free: list[np.ndarray] = []  # released buffers, the most recently released last
_kept = 0  # bytes in _free


def keep_limit() -> int:
    """Bytes of released buffers the pool may hold (``ARMKIT_KEEP_MB``)."""
    mb = setting("ARMKIT_KEEP_MB", "a number of megabytes >= 0", integer=False, minimum=0.0)
    return int((DEFAULT_KEEP_MB if mb is None else mb) * 2**20)


def empty(shape: tuple[int, ...]) -> np.ndarray:
    """``np.empty(shape)`` (float64, C order), on recycled memory when it is large."""
    global _kept
    count = math.prod(shape)
    nbytes = 8 * count
    limit = keep_limit()
    if nbytes < MIN_BYTES or limit == 0:
        return np.empty(shape)
    buffer = None
    with _lock:
        for i in range(len(_free) - 1, -1, -1):  # the most recent of this size
            if _free[i].nbytes == nbytes:
                buffer = _free.pop(i)
                _kept -= nbytes
                break
    if buffer is None:
        buffer = np.empty(nbytes, dtype=np.uint8)
    # an array on a memoryview: numpy's views of it keep it (not the buffer) as their base,
    # so it lives exactly as long as the result and its views
    shared = np.frombuffer(memoryview(buffer), dtype=np.float64, count=count)
    done = weakref.finalize(shared, _release, buffer)
    done.atexit = False
    return shared.reshape(shape)


def _release(buffer: np.ndarray) -> None:
    """Keep a buffer for the next result of its size; past the limit, the buffers released
    longest ago are freed first (a size no longer asked for does not stay)."""
    global _kept
    with _lock:
        limit = keep_limit()
        if buffer.nbytes > limit:
            return
        _free.append(buffer)
        _kept += buffer.nbytes
        while _kept > limit:
            _kept -= _free.pop(0).nbytes


def kept() -> int:
    """Bytes of released buffers held now."""
    return _kept


def clear() -> None:
    """Free every released buffer the pool holds."""
    global _kept
    with _lock:
        _free.clear()
        _kept = 0
