"""The one batch driver (armkit._batch): chunks on several threads at once, the first failing
chunk reported in row order, every row done exactly once, a small batch on the calling
thread, and Ctrl-C noticed between chunks."""

from __future__ import annotations

import contextlib
import inspect
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import armkit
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
# As at a terminal: a runner started in the background (`make test &`) passes SIGINT on
# ignored, and Python then installs no KeyboardInterrupt handler.
signal.signal(signal.SIGINT, signal.default_int_handler)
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


def test_broadcast_inputs_reach_the_kernels_writable():
    """numba compiles a kernel again for read-only arrays (the views np.broadcast_to makes):
    a broadcast call must pass writable copies, or a user's first broadcast call compiles
    for seconds after `armkit warm` (the demo's batch IK did). Every kernel signature seen
    after broadcast calls of each batch function has writable arrays only."""
    import numba

    import armkit
    from armkit._kernels import chain, dynamics, ik, statics, velocity

    r = armkit.load("puma560")
    Q = r.random_q(3, seed=0)
    T = armkit.fk(r, Q)
    qd = np.ones(6)
    armkit.ik(r, T[0], q0=Q)  # one target, several starts
    armkit.ik(r, T[:2])
    armkit.pose_error(T[0], T)
    J = armkit.jacobian(r, Q)
    armkit.solve_velocity(J, np.ones(6))
    armkit.solve_velocity(J[0], np.ones((3, 6)))
    armkit.joint_torques(r, Q, np.ones(6))
    armkit.joint_torques(r, Q[0], np.ones((3, 6)))
    armkit.inverse_dynamics(r, Q, qd, qd)
    armkit.forward_dynamics(r, Q[0], np.ones((3, 6)), qd)
    armkit.coriolis_matrix(r, Q, qd)
    armkit.kinetic_energy(r, Q, qd)
    Q_read_only = Q.copy()
    Q_read_only.setflags(write=False)  # a user's read-only array
    for f in (
        armkit.fk,
        armkit.fk_all,
        armkit.jacobian,
        armkit.mass_matrix,
        armkit.gravity_torques,
    ):
        f(r, Q_read_only)
    armkit.ik(r, T[0], q0=Q_read_only)
    seen = 0
    for module in (chain, dynamics, ik, statics, velocity):
        for name, obj in vars(module).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher):
                params = list(inspect.signature(obj.py_func).parameters)
                for sig in obj.signatures:
                    seen += 1
                    # The packed model is read-only by design; nothing else.
                    read_only = [
                        params[i]
                        for i, t in enumerate(sig)
                        if isinstance(t, numba.types.Array)
                        and not t.mutable
                        and params[i] != "model"
                    ]
                    assert not read_only, f"{module.__name__}.{name}{sig}"
    assert seen >= 10


def test_warm_lanes_hold_every_task_once_and_report_each():
    """`armkit warm` runs its tasks in lanes (one process each): every task in exactly one
    lane, and a line for every task (here on one core, in this process)."""
    from armkit import _warm

    in_lanes = [name for lane in _warm.LANES for name in lane]
    assert sorted(in_lanes) == sorted(_warm.TASKS)
    lines: list[str] = []
    seconds = _warm.warm(jobs=1, say=lines.append)
    assert [line.split()[0] for line in lines] == [name.split()[0] for name in _warm.TASKS]
    assert seconds > 0


def test_warm_tour_runs_only_the_tours_tasks_and_names_a_wrong_one(capsys):
    """``armkit warm --tour`` (make demo's) runs the tasks of ``TOUR`` only, each once and in
    a lane; a task that does not exist is named with the list of those that do."""
    from armkit import _warm
    from armkit.cli import main

    assert set(_warm.TOUR) < set(_warm.TASKS)
    assert "derivatives" not in _warm.TOUR and "simulate (long chain)" not in _warm.TOUR
    lines: list[str] = []
    _warm.warm(jobs=1, say=lines.append, tasks=("velocity", "statics"))
    assert [line.split()[0] for line in lines] == ["statics", "velocity"]  # TASKS' order
    with pytest.raises(ValueError, match=r"no task 'nope'.*'velocity'"):
        _warm.warm(jobs=1, tasks=("nope",))
    assert main(["warm", "--tour", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert f"the tour's kernels of {len(_warm.TOUR)} groups" in out
    reported = [ln.split("  ")[1].strip() for ln in out.splitlines() if ln.startswith("  ")]
    assert sorted(reported) == sorted(_warm.TOUR)


def test_a_long_first_compile_is_said_and_timed(monkeypatch, capsys):
    """A first call that takes longer than ANNOUNCE_AFTER says it is compiling, then how
    long it has taken every TICK, then that it is ready; a second call of the same says
    nothing, nor does a quick one."""
    from armkit import _dispatch

    monkeypatch.delenv("ARMKIT_QUIET", raising=False)
    monkeypatch.setattr(_dispatch, "ANNOUNCE_AFTER", 0.05)
    monkeypatch.setattr(_dispatch, "TICK", 0.1)
    with _dispatch.announce("test-long-kernel"):
        time.sleep(0.38)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0].startswith("armkit: compiling test-long-kernel (only on first use")
    ticks = [line.split(":")[1].strip() for line in lines[1:-1]]  # at 0.15, 0.25, 0.35 s
    assert 2 <= len(ticks) <= 4 and set(ticks) == {"still compiling test-long-kernel"}
    assert lines[-1].startswith("armkit: test-long-kernel ready after 0 s")
    with _dispatch.announce("test-long-kernel"):
        time.sleep(0.1)
    with _dispatch.announce("test-quick-kernel"):
        pass
    assert capsys.readouterr().err == ""


def test_threads_and_progress_are_per_call_or_per_context(monkeypatch):
    """``settings`` (armkit.batch_settings) holds within its block and in its thread only;
    ``run(progress=False)`` for one call; nothing is switched for the process."""
    import io

    monkeypatch.setattr(_batch, "CHUNK_SECONDS", 1e-4)
    monkeypatch.setattr(_batch, "PROGRESS_AFTER", 0.0)
    monkeypatch.setenv("ARMKIT_THREADS", "2")

    def used(**kw):
        seen = set()

        def work(lo, hi):
            time.sleep(2e-5 * (hi - lo))
            seen.add(threading.get_ident())
            return 0

        _batch.run(work, 20_000, **kw)
        return len(seen)

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    assert _batch.threads() == 2
    with armkit.batch_settings(threads=1):
        assert _batch.threads() == 1 and used() == 1
        other = []
        helper = threading.Thread(target=lambda: other.append(_batch.threads()))
        helper.start()
        helper.join()
        assert other == [2]  # another thread keeps its own settings
        with armkit.batch_settings(progress=False):
            assert _batch.threads() == 1
        assert _batch.threads() == 1
    assert _batch.threads() == 2 and used() == 2
    for kw, context, shown in (({}, {}, True), ({"progress": False}, {}, False),
                               ({}, {"progress": False}, False)):  # fmt: skip
        stream = Terminal()
        with armkit.batch_settings(**context), contextlib.redirect_stderr(stream):
            used(**kw)
        assert ("armkit batch" in stream.getvalue()) == shown, (kw, context)
    for bad in ({"threads": 0}, {"threads": 1.5}, {"threads": True}, {"progress": "no"}):
        with pytest.raises(armkit.InputError):
            armkit.batch_settings(**bad)


def test_a_larger_pool_shuts_the_one_it_replaces_down(monkeypatch):
    monkeypatch.setattr(_batch, "_pool", None)
    monkeypatch.setattr(_batch, "_pool_size", 0)
    for f in _batch._submit(1, lambda: None):
        f.result()
    first = _batch._pool
    for f in _batch._submit(2, lambda: None):
        f.result()
    assert _batch._pool is not first and first._shutdown and not _batch._pool._shutdown
    for f in _batch._submit(1, lambda: None):  # a smaller batch keeps the larger pool
        f.result()
    assert _batch._pool_size == 2
    _batch._pool.shutdown()
