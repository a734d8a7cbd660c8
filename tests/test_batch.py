"""The one batch driver (armkit._batch): chunks on several threads at once, the first failing
chunk reported in row order, every row done exactly once, a small batch on the calling
thread, and Ctrl-C noticed between chunks."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import numpy as np

from armkit import _batch


def test_every_row_once_and_the_first_failure_in_row_order(monkeypatch):
    monkeypatch.setattr(_batch, "CHUNK_SECONDS", 1e-4)
    monkeypatch.setenv("ARMKIT_THREADS", "3")
    N = 5000
    seen = np.zeros(N, dtype=int)

    def work(lo, hi):
        time.sleep(1e-4)  # releases the GIL, as the kernels do
        seen[lo:hi] += 1
        return 7 if lo <= 4000 < hi or lo <= 2000 < hi else 0

    status, row = _batch.run(work, N)
    assert (seen == 1).all()
    assert status == 7 and row <= 2000 < row + 5000 and row > 0
    assert _batch.run(lambda lo, hi: 0, N) == (0, 0)
    assert _batch.run(lambda lo, hi: 0, 0) == (0, 0)


def test_chunks_run_on_several_threads_at_once(monkeypatch):
    """Two chunks meet at a barrier: they can only pass it if they run at the same time."""
    monkeypatch.setattr(_batch, "CHUNK_SECONDS", 1e-4)
    monkeypatch.setenv("ARMKIT_THREADS", "2")
    barrier = threading.Barrier(2, timeout=20)
    met = []

    def work(lo, hi):
        if lo >= 2 * _batch.FIRST_ROWS and not met:  # past the two timed chunks
            barrier.wait()
            met.append(threading.get_ident())
        else:
            time.sleep(1e-5 * (hi - lo))  # enough work to be worth threads
        return 0

    assert _batch.run(work, 100_000) == (0, 0)
    assert len(set(met)) == 2


def test_a_small_batch_stays_on_the_calling_thread():
    threads = set()

    def work(lo, hi):
        threads.add(threading.get_ident())
        return 0

    _batch.run(work, 200)
    assert threads == {threading.get_ident()}


def test_ctrl_c_stops_a_long_batch_within_a_chunk():
    code = """
import os, signal, threading, time, sys
import numpy as np
import armkit
r = armkit.load("puma560")
Q = r.random_q(3_000_000, seed=0)
armkit.fk(r, Q[:100])                     # compiled or loaded before the clock starts
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.perf_counter()
try:
    for _ in range(1000):
        armkit.fk(r, Q)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted after", time.perf_counter() - t)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert out.stdout.startswith("interrupted after"), out.stdout + out.stderr
    after = float(out.stdout.split()[-1])
    assert after < 1.0 + 0.5 + 5.0  # the signal at 1 s, then a chunk's time (generous here)
