"""armkit on Dask against armkit in one process (issue 25), on this machine.

- ``fk`` + ``jacobian`` of 10**7 configurations of the Panda (7 joints): the in-process
  batch on 2 threads (``ARMKIT_THREADS=2``) against a ``LocalCluster`` of 2 worker
  processes x 1 thread, the configurations already in memory on both sides (drawn on the
  workers for the cluster) and the results kept there (``client.persist``: nothing comes
  back to the client, as nothing is copied in-process); at several chunk sizes, the best
  one recommended.
- 10**4 one-second RK4 simulations (dt = 1 ms) of the Panda: ``armkit.simulate`` of the
  batch in process against the same with the initial states a dask array, its runs'
  arrays persisted on the workers, at several blocks of runs.
- The per-chunk overhead: the same fk + jacobian in chunks of 2,000 rows against the best
  chunking (the extra time per extra chunk, the cluster's 2 workers together), and the
  scheduler's own CPU per task (its event loop thread's time over 4,000 tasks); from them
  the projected throughput on 10 and 100 workers and the chunk below which the scheduler
  is the limit.

Each case alternates in-process and cluster rounds (A B A B ...); medians. Prints a table
and writes benchmarks/results/scale.json with the load average beside each figure.

    .venv/bin/python benchmarks/scale.py [--rows 1e7] [--runs 1e4] [--rounds 3]
    .venv/bin/python benchmarks/scale.py --best 2e6 --rounds 3   # the overhead alone
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("ARMKIT_THREADS", "2")  # the in-process batch: both cores

import dask
import dask.array as da
import numpy as np
from distributed import Client, LocalCluster, wait

import armkit
from armkit.scale import Workers

RESULTS = Path(__file__).parent / "results" / "scale.json"


def load() -> float:
    return os.getloadavg()[0]


def random_q(robot: armkit.Robot, rows: int, chunk: int) -> da.Array:
    """Configurations drawn on the workers, chunk by chunk (its seed from its index)."""
    n = robot.n

    def block(block_id=None):
        size = min(chunk, rows - block_id[0] * chunk)
        return robot.random_q(size, seed=np.random.SeedSequence(0, spawn_key=(block_id[0],)))

    return da.map_blocks(block, chunks=(da.core.normalize_chunks(chunk, (rows,))[0], (n,)),
                         dtype=float)  # fmt: skip


def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def kinematics_case(client, robot, rows, chunks, rounds) -> dict:
    Q = robot.random_q(rows, seed=1)

    def in_process():
        T, J = armkit.fk(robot, Q), armkit.jacobian(robot, Q)
        del T, J

    out = {"rows": rows, "in_process": [], "cluster": {c: [] for c in chunks}, "load": []}
    armkit.fk(robot, Q[:1000]), armkit.jacobian(robot, Q[:1000])
    for _ in range(rounds):
        for c in chunks:
            Qd = client.persist(random_q(robot, rows, c))
            wait(Qd)

            def on_cluster(Qd=Qd):
                T, J = client.persist([armkit.fk(robot, Qd), armkit.jacobian(robot, Qd)])
                wait([T, J])
                del T, J

            out["in_process"].append(timed(in_process))
            out["cluster"][c].append(timed(on_cluster))
            out["load"].append(load())
            del Qd
    return out


def overhead_case(client, robot, rows, small, big, rounds) -> dict:
    """Seconds per extra chunk (both workers busy) and the scheduler's CPU per task."""
    times = {small: [], big: []}
    for _ in range(rounds):
        for c in (small, big):
            Qd = client.persist(random_q(robot, rows, c))
            wait(Qd)
            times[c].append(timed(lambda Qd=Qd: wait(client.persist(armkit.fk(robot, Qd)))))
            del Qd
    n_small, n_big = -(-rows // small), -(-rows // big)
    t_small, t_big = float(np.median(times[small])), float(np.median(times[big]))
    workers = len(client.scheduler_info()["workers"])
    per_chunk = (t_small - t_big) * workers / (n_small - n_big)
    tasks = 4000
    futures = client.map(lambda x: x, range(tasks), pure=False)  # warm the path
    wait(futures)
    del futures
    cpu0 = client.run_on_scheduler(time.thread_time)
    t0 = time.perf_counter()
    futures = client.map(lambda x: x, range(tasks), key=[f"noop-{i}" for i in range(tasks)])
    wait(futures)
    wall = time.perf_counter() - t0
    cpu = client.run_on_scheduler(time.thread_time) - cpu0
    del futures
    return {"rows": rows, "small": small, "big": big, "t_small": t_small, "t_big": t_big,
            "per_chunk_s": per_chunk, "scheduler_cpu_per_task_s": cpu / tasks,
            "noop_tasks_per_s": tasks / wall, "load": load()}  # fmt: skip


def simulate_case(client, robot, runs, blocks, rounds) -> dict:
    Q0 = robot.random_q(runs, seed=2) * 0.5  # away from the limits: every run completes
    opts = dict(duration=1.0, method="rk4", dt=1e-3, joint_limits="ignore")

    def in_process():
        tr = armkit.simulate(robot, Q0, progress=False, **opts)
        del tr

    armkit.simulate(robot, Q0[:16], progress=False, **opts)
    out = {"runs": runs, "in_process": [], "cluster": {b: [] for b in blocks}, "load": []}
    for _ in range(rounds):
        for b in blocks:
            Q0d = client.persist(da.from_array(Q0, chunks=(b, robot.n)))
            wait(Q0d)

            def on_cluster(Q0d=Q0d):
                lazy = armkit.simulate(robot, Q0d, **opts)
                kept = client.persist([lazy.q, lazy.qd, lazy.qdd, lazy.tau, lazy.energy,
                                       lazy.summaries])  # fmt: skip
                wait(kept)
                del kept

            out["in_process"].append(timed(in_process))
            out["cluster"][b].append(timed(on_cluster))
            out["load"].append(load())
    return out


def project(kin: dict, over: dict, best: int, workers: tuple[int, ...] = (10, 100)) -> dict:
    """Rows per second on W workers (fk + jacobian) from this machine's figures: each
    worker thread computes a chunk in ``c t_row + o`` (t_row from the best cluster time,
    o the per-chunk overhead), the scheduler handles 1 / s tasks a second (s its CPU per
    task; each chunk of this job is 2 tasks, fk's and jacobian's)."""
    t = float(np.median(kin["cluster"][best]))
    w_here = 2
    o, s = over["per_chunk_s"], over["scheduler_cpu_per_task_s"]
    chunks_here = -(-kin["rows"] // best)
    t_row = (t * w_here - chunks_here * o) / kin["rows"]  # a worker's seconds per row
    out = {"t_row_s": t_row, "per_chunk_s": o, "scheduler_s_per_task": s}
    for W in workers:
        work = W * best / (best * t_row + o)
        scheduler = best / (2 * s)
        out[str(W)] = {"rows_per_s": min(work, scheduler), "workers_limit": work,
                       "scheduler_limit": scheduler,
                       "smallest_chunk": (2 * s * W - o) / t_row}  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=float, default=1e7)
    ap.add_argument("--runs", type=float, default=1e4)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--chunks", default="2e5,5e5,1e6,2e6")
    ap.add_argument("--blocks", default="250,1000,2500")
    ap.add_argument("--best", type=float, help="overhead only: the chunk to compare with")
    args = ap.parse_args()
    rows, runs = int(args.rows), int(args.runs)
    chunks = [int(float(c)) for c in args.chunks.split(",")]
    blocks = [int(float(b)) for b in args.blocks.split(",")]
    robot = armkit.load("panda")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR,
                           memory_limit="8GiB")  # fmt: skip
    client = Client(cluster)
    t = time.perf_counter()
    client.register_plugin(Workers(groups=("kinematics", "simulate (rk4)")))
    setup = time.perf_counter() - t
    print(f"load {load():.2f}; workers set up (kernels loaded) in {setup:.1f} s")
    if args.best:  # the per-chunk overhead alone (a quick figure to repeat at a quiet time)
        over = overhead_case(client, robot, 2 * 10**6, 2000, int(args.best), args.rounds)
        print(json.dumps(over, indent=1))
        return
    kin = kinematics_case(client, robot, rows, chunks, args.rounds)
    med_in = float(np.median(kin["in_process"]))
    best = min(chunks, key=lambda c: np.median(kin["cluster"][c]))
    print(f"\nfk + jacobian of {rows:,} Panda configurations (load {np.mean(kin['load']):.2f})")
    print(f"  in process, 2 threads: {med_in:.2f} s")
    for c in chunks:
        m = float(np.median(kin["cluster"][c]))
        print(f"  LocalCluster 2x1, chunks of {c:>9,}: {m:.2f} s = {m / med_in:.3f} x in-process")
    print(f"  best chunk: {best:,} rows")
    sim = simulate_case(client, robot, runs, blocks, args.rounds)
    sim_in = float(np.median(sim["in_process"]))
    print(f"\n{runs:,} one-second RK4 simulations of the Panda (load {np.mean(sim['load']):.2f})")
    print(f"  in process, 2 threads: {sim_in:.2f} s")
    for b in blocks:
        m = float(np.median(sim["cluster"][b]))
        print(f"  LocalCluster 2x1, blocks of {b:>6,} runs: {m:.2f} s = {m / sim_in:.3f} x")
    over = overhead_case(client, robot, min(rows, 2 * 10**6), 2000, best, args.rounds)
    o, s = over["per_chunk_s"], over["scheduler_cpu_per_task_s"]
    print(f"\nper-chunk overhead: {o * 1e3:.2f} ms a chunk (chunks of 2,000 against {best:,} "
          f"rows); the scheduler's CPU {s * 1e6:.0f} us a task; "
          f"{over['noop_tasks_per_s']:,.0f} empty tasks/s (load {over['load']:.2f})")  # fmt: skip
    proj = project(kin, over, best)
    for W in (10, 100):
        p = proj[str(W)]
        print(f"  {W} workers, chunks of {best:,}: {p['rows_per_s']:.3g} rows/s (workers "
              f"{p['workers_limit']:.3g}, scheduler {p['scheduler_limit']:.3g}); the scheduler "
              f"limits below chunks of {p['smallest_chunk']:,.0f} rows")  # fmt: skip
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps({
        "machine": platform.node(), "python": platform.python_version(),
        "dask": dask.__version__, "armkit_threads": os.environ["ARMKIT_THREADS"],
        "setup_s": setup, "kinematics": kin, "best_chunk": best, "simulate": sim,
        "overhead": over, "projection": proj,
    }, indent=1, default=str))  # fmt: skip
    client.close()
    cluster.close()


if __name__ == "__main__":
    main()
