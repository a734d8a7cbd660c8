"""The compiled batch kernels alone: time per configuration, no Python in between.

    python benchmarks/kernels.py [--threads 1] [--only fk,rnea] [--batch 100000]

Calls each kernel of ``armkit._kernels`` directly on a whole batch (``--threads 1``, the
default: on the calling thread, no batch driver) or through the batch driver
(``--threads 2``), on the same configurations as ``compare.py`` (the built-in PUMA 560 and
Panda): the cost of the kernel itself, which is what a change to a kernel changes; the
dynamics kernels also as their `_blocks` forms, which a batch runs (lanes). Prints
the median and the best of 7 runs, in ns per configuration.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np

from cases_dynamics import make_robot


def cases(robot, Q, QD, X):
    from armkit._kernels import chain, dynamics, statics

    n, N = robot.n, Q.shape[0]
    m = robot.packed
    no_wrench = np.zeros((1, 6))
    tool = np.ascontiguousarray(robot.tool[:3].reshape(1, 12))
    T, J, v, nn = np.empty((N, 4, 4)), np.empty((N, 6, n)), np.empty((N, n)), np.empty((N, n, n))
    e = np.empty((N, 1))
    return {
        "fk": (chain.fk, (m, Q, T)),
        "jacobian": (chain.jacobian, (m, Q, n, tool, 0, J)),
        "gravity": (statics.gravity_torques, (m, Q, v)),
        "kinetic": (dynamics.kinetic_energy, (m, Q, QD, e)),
        "crba": (dynamics.mass_matrix, (m, Q, nn)),
        "rnea": (dynamics.inverse_dynamics, (m, Q, QD, X, no_wrench, v)),
        "fd": (dynamics.forward_dynamics, (m, Q, QD, X, no_wrench, v)),
        "coriolis": (dynamics.coriolis_matrix, (m, Q, QD, nn)),
        # the same four on blocks of lanes.LANES configurations (what a batch runs)
        "crba_blocks": (dynamics.mass_matrix_blocks, (m, Q, nn)),
        "rnea_blocks": (dynamics.inverse_dynamics_blocks, (m, Q, QD, X, no_wrench, v)),
        "fd_blocks": (dynamics.forward_dynamics_blocks, (m, Q, QD, X, no_wrench, v)),
        "coriolis_blocks": (dynamics.coriolis_matrix_blocks, (m, Q, QD, nn)),
    }


def runner(kernel, args, threads):
    if threads == 1:
        return lambda: kernel(*args)
    from armkit._dispatch import call

    return lambda: call("bench", kernel, args[1].shape[0], *args)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--only", default="", help="comma-separated kernels (default: all)")
    ap.add_argument("--batch", type=int, default=100_000)
    args = ap.parse_args()
    import os

    os.environ["ARMKIT_THREADS"] = str(args.threads)
    only = set(filter(None, args.only.split(",")))
    N = args.batch
    print(f"ns per configuration, batch of {N:,}, {args.threads} thread(s): median (best) of 7")
    for name in ("puma560", "panda"):
        robot = make_robot(name)
        rng = np.random.default_rng(0)
        Q = robot.random_q(N, seed=rng)
        QD, X = rng.normal(size=(2, N, robot.n))
        for kernel, (fn, kargs) in cases(robot, Q, QD, X).items():
            if only and kernel not in only:
                continue
            run = runner(fn, kargs, args.threads)
            run()  # compile or load
            times = []
            for _ in range(7):
                t = time.perf_counter()
                run()
                times.append((time.perf_counter() - t) / N * 1e9)
            print(f"  {name:8s} {kernel:15s} {statistics.median(times):7.1f} ({min(times):.1f})")


if __name__ == "__main__":
    main()
