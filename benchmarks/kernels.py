"""The compiled batch kernels alone: time per configuration, no Python in between.

    python benchmarks/kernels.py [--threads 1] [--only fk,rnea] [--batch 100000]

Calls each ``*_batch`` kernel of ``armkit._kernels`` directly on the same configurations as
``compare.py`` (the built-in PUMA 560 and Panda without armature and friction), on one
thread by default: the cost of the kernel itself, which is what a change to a kernel
changes. Prints the median and the best of 7 runs, in ns per configuration.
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
    from armkit._kernels import chain, dynamics

    n, N = robot.n, Q.shape[0]
    geom, flags, inertial, g = robot._geom, robot._flags, robot._inertial, robot._gravity
    no_wrench = np.zeros((1, 6))
    T, J, v, nn = np.empty((N, 4, 4)), np.empty((N, 6, n)), np.empty((N, n)), np.empty((N, n, n))
    return {
        "fk": lambda: chain.fk_batch(Q, geom, flags, T),
        "jacobian": lambda: chain.jacobian_batch(Q, geom, flags, n, robot._tool, 0, J),
        "crba": lambda: dynamics.crba_batch(Q, geom, flags, inertial, nn),
        "rnea": lambda: dynamics.newton_euler_batch(
            False, Q, QD, X, geom, flags, inertial, g, no_wrench, v
        ),
        "fd": lambda: dynamics.newton_euler_batch(
            True, Q, QD, X, geom, flags, inertial, g, no_wrench, v
        ),
        "coriolis": lambda: dynamics.coriolis_batch(Q, QD, geom, flags, inertial, nn),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--only", default="", help="comma-separated kernels (default: all)")
    ap.add_argument("--batch", type=int, default=100_000)
    args = ap.parse_args()
    import numba

    numba.set_num_threads(args.threads)
    only = set(filter(None, args.only.split(",")))
    N = args.batch
    print(f"ns per configuration, batch of {N:,}, {args.threads} thread(s): median (best) of 7")
    for name in ("puma560", "panda"):
        robot = make_robot(name)
        rng = np.random.default_rng(0)
        Q = robot.random_q(N, seed=rng)
        QD, X = rng.normal(size=(2, N, robot.n))
        for kernel, run in cases(robot, Q, QD, X).items():
            if only and kernel not in only:
                continue
            run()  # compile or load
            times = []
            for _ in range(7):
                t = time.perf_counter()
                run()
                times.append((time.perf_counter() - t) / N * 1e9)
            print(f"  {name:8s} {kernel:9s} {statistics.median(times):7.1f} ({min(times):.1f})")


if __name__ == "__main__":
    main()
