"""armkit on a Dask cluster (armkit.scale): dask arrays in, the in-process numbers out, bit
for bit; simulations in blocks of runs; `armkit sample` with a worker killed mid-run and
a resumed run; every mistake refused before any task runs.

One LocalCluster of two single-threaded worker processes for the whole module (worker
processes, not threads: in-process workers would hide what does not pickle); the tests
run in one pytest-xdist worker (the "dask" group) so that only one cluster starts.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import dask
import dask.array as da
import numpy as np
import pytest
import zarr
from distributed import Client, LocalCluster

import armkit
from armkit.scale import Workers, open_sample
from armkit.scale.sample import prepare
from armkit.scale.workers import ClusterError, connect
from clirun import assert_user_error, run
from conftest import random_chain

pytestmark = pytest.mark.xdist_group("dask")

GROUPS = ("kinematics", "energy_and_mass", "newton_euler", "velocity", "simulate (rk4)")


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.CRITICAL)  # fmt: skip
    c = Client(cluster)
    c.register_plugin(Workers(groups=GROUPS))
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def panda():
    return armkit.load("panda")


def never(*shape):
    """A dask array whose one task fails if it ever runs: a call that refuses it before any
    task runs says so by its own error."""

    def boom():
        raise AssertionError("a task ran")

    return da.from_delayed(dask.delayed(boom)(), shape=shape, dtype=float)


# ------------------------------------------------------------------------------ workers
def test_each_worker_is_set_up_once_before_any_task(client):
    env = client.run(lambda: (os.environ["ARMKIT_THREADS"], os.environ.get("NUMBA_NUM_THREADS")))
    assert set(env.values()) == {("1", "1")}  # one armkit thread per Dask thread
    loaded = client.run(lambda: "armkit._kernels.chain" in sys.modules and "numba" in sys.modules)
    assert all(loaded.values())  # the kernels are loaded by the plugin, not by a first task


# ------------------------------------------------------------------------- batched calls
def test_batched_functions_equal_the_in_process_batch_bit_for_bit(client, panda):
    rng = np.random.default_rng(5)
    Q = panda.random_q(5000, seed=1)
    QD, X = rng.normal(size=(5000, 7)), rng.normal(size=(5000, 7))
    Qd = da.from_array(Q, chunks=((1200, 1800, 2000), (7,)))
    QDd = da.from_array(QD, chunks=700)  # other chunks: unified with q's
    cases = [
        (armkit.fk, (Qd,), (Q,), {}),
        (armkit.jacobian, (Qd,), (Q,), {}),
        (armkit.jacobian, (Qd,), (Q,), {"link": 3, "point": [0.1, 0, 0], "frame": "local"}),
        (armkit.mass_matrix, (Qd,), (Q,), {}),
        (armkit.inverse_dynamics, (Qd, QDd, X), (Q, QD, X), {}),  # a NumPy batch cut alongside
        (armkit.forward_dynamics, (Qd, QDd, np.ones(7)), (Q, QD, np.ones(7)), {}),
        (armkit.gravity_torques, (Qd,), (Q,), {}),
    ]
    lazy = [f(panda, *a, **kw) for f, a, _, kw in cases]
    for (f, *_), x in zip(cases, lazy, strict=True):
        assert isinstance(x, da.Array) and x.chunks[0] == (1200, 1800, 2000), f.__name__
    for (f, _, a, kw), got in zip(cases, dask.compute(*lazy), strict=True):
        assert np.array_equal(got, f(panda, *a, **kw)), f.__name__


def test_batch_axes_of_any_shape_and_a_joint_axis_split_in_chunks(client, panda):
    Q = panda.random_q((6, 40), seed=2)
    Qd = da.from_array(Q, chunks=(4, 15, 3))  # the joint axis split: rechunked
    T = armkit.fk(panda, Qd)
    assert T.shape == (6, 40, 4, 4) and T.chunks[:2] == ((4, 2), (15, 15, 10))
    assert np.array_equal(T.compute(), armkit.fk(panda, Q))
    one = armkit.mass_matrix(panda, da.from_array(Q[0, 0]))  # one configuration
    assert one.shape == (7, 7) and np.array_equal(one.compute(), armkit.mass_matrix(panda, Q[0, 0]))


def test_result_objects_come_back_with_dask_fields(client, panda):
    J = armkit.jacobian(panda, panda.random_q(3000, seed=3))
    J[5] = 0.0  # a rank-deficient one among them
    sol = armkit.solve_velocity(da.from_array(J, chunks=1000), np.ones(6))
    ref = armkit.solve_velocity(J, np.ones(6))
    assert isinstance(sol, armkit.VelocitySolution) and isinstance(sol.exact, da.Array)
    for name in ("qdot", "method", "exact", "residual", "rank", "condition", "singular_values"):
        assert np.array_equal(getattr(sol, name).compute(), getattr(ref, name)), name
    T = armkit.fk(panda, panda.random_q(40, seed=4))
    res = armkit.ik(panda, da.from_array(T, chunks=(15, 4, 4)), restarts=2)
    want = armkit.ik(panda, T, restarts=2)
    assert res.rows == want.rows and res.tol == want.tol  # the per-call fields as they are
    q, success = dask.compute(res.q, res.success)
    assert np.array_equal(q, want.q) and np.array_equal(success, want.success)


def test_mistakes_are_refused_before_any_task_runs(panda, monkeypatch):
    with pytest.raises(armkit.InputError, match=r"shape \(7,\).*got shape \(1000, 6\).*before"):
        armkit.fk(panda, never(1000, 6))
    with pytest.raises(armkit.InputError, match="must be numeric"):
        armkit.fk(panda, never(1000, 7).astype(bool))
    with pytest.raises(armkit.InputError, match="frame must be one of"):
        armkit.jacobian(panda, never(1000, 7), frame="tool")
    with pytest.raises(armkit.InputError, match="point is a dask array"):
        armkit.jacobian(panda, never(10, 7), link=2, point=da.zeros(3))
    with pytest.raises(armkit.InputError, match="out= takes a NumPy array"):
        armkit.fk(panda, never(10, 7), out=np.empty((10, 4, 4)))
    with pytest.raises(armkit.ModelError, match="inertial parameters"):
        armkit.mass_matrix(random_chain(1, 3, inertia=False), never(10, 3))
    with pytest.raises(armkit.InputError, match="do not broadcast"):
        armkit.coriolis_matrix(panda, never(10, 7), never(3, 7))
    # a joint axis split where joining it would make chunks too large: refused, with the
    # chunking to use instead
    monkeypatch.setattr("armkit.scale.arrays.CHUNK_LIMIT", 2**20)
    with pytest.raises(armkit.InputError, match=r"q.rechunk\(\{0: \d+, 1: -1\}\)"):
        armkit.fk(panda, da.zeros((10**6, 7), chunks=(10**5, 3)))
    with pytest.raises(armkit.InputError, match=r"a chunk of the result would be .* MB"):
        armkit.fk(panda, da.zeros((10**6, 7), chunks=(10**5, 7)))
    # a function that maps no dask array says so instead of computing it whole
    with pytest.raises(armkit.InputError, match="path is a dask array"):
        armkit.nearest_singularity(panda, never(10, 7))


def test_a_chunk_that_fails_names_the_chunk_and_the_input(client, panda):
    Q = panda.random_q(9000, seed=6)
    Q[7777, 3] = np.nan
    with pytest.raises(armkit.InputError) as e:
        armkit.fk(panda, da.from_array(Q, chunks=3000)).compute()
    text = str(e.value)
    assert "chunk (2,)" in text and "rows 6000:9000 of q" in text and "q must be finite" in text
    assert "q[1777, 3] is nan" in text  # the row within the chunk


# ---------------------------------------------------------------------------- simulation
def test_simulations_in_blocks_equal_the_in_process_batch(client, panda, tmp_path):
    Q0 = panda.random_q(10, seed=7)
    QD0 = np.random.default_rng(7).normal(size=(10, 7))
    options = dict(duration=0.1, method="rk4", dt=1e-3)
    lazy = armkit.simulate(panda, da.from_array(Q0, chunks=4), da.from_array(QD0, chunks=5),
                           **options)  # fmt: skip
    assert isinstance(lazy, armkit.Trajectory) and isinstance(lazy.q, da.Array)
    assert lazy.q.chunks[0] == (4, 1, 3, 2) and len(lazy) == 10
    assert "not computed yet" in repr(lazy)
    ref = armkit.simulate(panda, Q0, QD0, progress=False, **options)
    tr = lazy.compute()
    for name in ("t", "q", "qd", "qdd", "tau", "energy", "work", "dissipated", "count"):
        assert np.array_equal(getattr(tr, name), getattr(ref, name), equal_nan=True), name
    assert tr.status == ref.status and tr.events == ref.events and tr.steps == ref.steps
    assert not ref.completed  # some runs meet a joint limit: the events are compared
    b, r = tr.energy_balance, ref.energy_balance
    assert (b.drift, b.scale, b.relative, b.ok, b.passive) == (
        r.drift, r.scale, r.relative, r.ok, r.passive)  # fmt: skip
    assert np.array_equal(b.residual, r.residual, equal_nan=True)
    assert np.array_equal(lazy[6].q, ref[6].q)  # one member: its block computed alone
    # stored without loading it whole, and read back lazily
    lazy.to_zarr(tmp_path / "runs.zarr")
    back = armkit.Trajectory.from_zarr(tmp_path / "runs.zarr")
    assert isinstance(back.q, da.Array) and back.status == ref.status
    assert back.events == ref.events and back.energy_balance.ok == r.ok
    assert np.array_equal(back.q.compute(), ref.q, equal_nan=True)
    assert repr(back).split(":")[1:] == repr(ref).split(":")[1:]
    ref.to_zarr(tmp_path / "in-memory.zarr")  # a Trajectory in memory, the same layout
    again = armkit.Trajectory.from_zarr(tmp_path / "in-memory.zarr")
    assert repr(again) == repr(ref) and np.array_equal(again.tau.compute(), ref.tau, equal_nan=True)


def test_simulation_mistakes_are_refused_before_any_task(panda):
    with pytest.raises(armkit.InputError, match="unknown method"):
        armkit.simulate(panda, never(10, 7), duration=1.0, method="euler")
    with pytest.raises(armkit.InputError, match="shape \\(B, n\\)"):
        armkit.simulate(panda, never(3, 10, 7), duration=1.0)
    with pytest.raises(armkit.InputError, match="t_eval is a dask array"):
        armkit.simulate(panda, never(10, 7), duration=1.0, t_eval=da.linspace(0, 1, 5))


# -------------------------------------------------------------------------- armkit sample
def _check_sample(path: Path, robot: armkit.Robot) -> None:
    """Every chunk whole, and what an uninterrupted run writes: its q drawn from its own
    seed, and the quantities the in-process functions give for that q."""
    s = open_sample(path)
    assert s.complete
    g = zarr.open_group(str(path), mode="r")
    assert bool(np.all(g["done"][:]))
    for i in range(-(-s.count // s.chunk)):
        lo, hi = i * s.chunk, min(s.count, (i + 1) * s.chunk)
        q = robot.random_q(hi - lo, seed=np.random.SeedSequence(s.seed, spawn_key=(i,)))
        assert np.array_equal(g["q"][lo:hi], q), i
        assert np.array_equal(g["position"][lo:hi], armkit.fk(robot, q)[:, :3, 3]), i
        assert np.array_equal(g["manipulability"][lo:hi], armkit.manipulability(robot, q)), i
        assert np.array_equal(g["condition"][lo:hi], armkit.condition_number(robot, q)), i


def test_sample_with_a_worker_killed_mid_run_is_complete_and_equal(client, panda, tmp_path):
    out = tmp_path / "ws.zarr"
    args = ["sample", "panda", "--count", "80000", "--chunk", "5000", "--out", str(out),
            "--scheduler", client.scheduler.address, "--no-progress"]  # fmt: skip
    result: dict = {}
    job = threading.Thread(target=lambda: result.update(proc=run(*args, check=False)))
    job.start()  # the command as a user runs it (in this process: no second import)
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline and job.is_alive():
        if (out / "done").exists():
            done = int(np.count_nonzero(zarr.open_group(str(out), mode="r")["done"][:]))
            if done >= 2:
                break
        time.sleep(0.02)
    assert job.is_alive() and 2 <= done < 16, done  # killed mid-run
    pids = client.run(os.getpid)
    os.kill(next(iter(pids.values())), signal.SIGKILL)
    job.join(180)
    proc = result["proc"]
    assert proc.returncode == 0, proc.stderr
    assert "16 of 16 chunks" in proc.stdout
    _check_sample(out, panda)


def test_a_rerun_skips_the_chunks_written_and_other_arguments_are_refused(client, panda, tmp_path):
    out = tmp_path / "ws.zarr"
    rows: list[int] = []
    prepare(panda, 3e4, out=out, chunk=4e3, seed=3).run(
        client, progress=lambda r, n: rows.append(r)
    )
    assert rows[-1] == 30000
    g = zarr.open_group(str(out), mode="r+")  # a run cut short: chunks 2 and 7 never written
    for i in (2, 7):
        g["done"][i] = False
        g["q"][i * 4000 : (i + 1) * 4000] = np.nan
    plan = prepare(panda, 3e4, out=out, chunk=4e3, seed=3)
    assert plan.todo == (2, 7)
    rows.clear()
    plan.run(client, progress=lambda r, n: rows.append(r))
    assert len(rows) == 2 and rows[0] in (26000, 28000) and rows[1] == 30000  # two chunks
    _check_sample(out, panda)
    with pytest.raises(armkit.InputError, match="seed: 3 there, 4 asked"):
        prepare(panda, 3e4, out=out, chunk=4e3, seed=4)
    with pytest.raises(armkit.InputError, match="robot: another robot"):
        prepare(armkit.load("puma560"), 3e4, out=out, chunk=4e3, seed=3)


def test_the_sample_command_refuses_mistakes_in_one_line(tmp_path):
    out = str(tmp_path / "x.zarr")
    for args, fragment in [
        (["--count", "2.5"], "--count must be a whole number"),
        (["--count", "0"], "--count must be a number >= 1"),
        (["--count", "1e4", "--what", "position,speed"], "no quantity 'speed'"),
        (["--count", "1e4", "--chunk", "x"], "--chunk must be a number"),
        (["--count", "1e20"], "count must be between 1 and"),
        (["--count", "1e9", "--chunk", "100"], "make 10,000,000 chunks"),  # (was 23 GB)
        (["--count", "10", "--workers", "2", "--scheduler", "tcp://h:1"], "--workers sizes"),
    ]:
        assert_user_error(run("sample", "panda", "--out", out, *args, check=False), fragment)
    assert not Path(out).exists()  # refused before anything is written


def test_a_scheduler_that_does_not_answer_is_a_clear_error_within_its_timeout(tmp_path):
    with socket.socket() as s:  # a port where nothing listens: refused at once
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    with pytest.raises(ClusterError, match=f"no Dask scheduler at tcp://127.0.0.1:{port}: refused"):
        connect(f"tcp://127.0.0.1:{port}")
    assert time.monotonic() - start < 2
    with socket.socket() as silent:  # listens but never speaks: the timeout
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        address = f"127.0.0.1:{silent.getsockname()[1]}"
        start = time.monotonic()
        with pytest.raises(ClusterError, match=r"no Dask scheduler answered .* within 2 s"):
            connect(address, timeout=2)
        assert time.monotonic() - start < 6
    r = run("sample", "panda", "--count", "100", "--out", str(tmp_path / "x.zarr"),
            "--scheduler", f"tcp://127.0.0.1:{port}", check=False)  # fmt: skip
    assert_user_error(r, f"no Dask scheduler at tcp://127.0.0.1:{port}: refused")
    assert r.stderr.count("\n") == 1


def test_without_the_extra_armkit_says_how_to_install_it():
    code = (
        "import sys; sys.modules['zarr'] = None\n"
        "from armkit.cli import main\n"
        "sys.exit(main(['sample', 'panda', '--count', '10', '--out', 'x.zarr']))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "pip install 'armkit[dask]'" in r.stderr
    assert r.stderr.startswith("armkit: error: ") and "Traceback" not in r.stderr
