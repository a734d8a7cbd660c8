"""The workloads a user runs, timed in this process: what a piece of machinery is judged on.

    python benchmarks/workloads.py [--only PATTERN] [--batch N] [--rounds R] [--json]

- ``batch <robot> <function>``: one call of the public function on ``--batch``
  configurations (default 100,000) from Python, a new result each time (no ``out=``), as a
  user makes it; ns per configuration.
- ``single <robot> <function>``: one call on one configuration; µs per call (a run of
  calls lasts about 20 ms, timeit's practice).

The robots are the built-in PUMA 560 and Panda. Every workload is called once before it
is timed (numba's cache loaded, or the kernel compiled); then ``--rounds`` rounds each time
every workload once in turn (a busy moment of the shared machine hits all alike). Prints
the median of the rounds per workload, or JSON (``--json``, for ``ab.py``).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import statistics
import sys
import time
import timeit
from collections.abc import Callable

import numpy as np

import armkit

ROBOTS = ("puma560", "panda")


def calls(robot: armkit.Robot, N: int, seed: int = 0) -> dict[str, tuple[Callable, tuple]]:
    """``name: (function, arguments)`` of the public functions timed, on N configurations
    (N = 1: one configuration, 1-d arrays)."""
    rng = np.random.default_rng(seed)
    n = robot.n
    q = robot.random_q(N, seed=rng) if N > 1 else robot.random_q(seed=rng)
    shape = (N, n) if N > 1 else (n,)
    qd, x = rng.normal(size=shape), rng.normal(size=shape)
    return {
        "fk": (armkit.fk, (robot, q)),
        "jacobian": (armkit.jacobian, (robot, q)),
        "gravity_torques": (armkit.gravity_torques, (robot, q)),
        "kinetic_energy": (armkit.kinetic_energy, (robot, q, qd)),
        "mass_matrix": (armkit.mass_matrix, (robot, q)),
        "inverse_dynamics": (armkit.inverse_dynamics, (robot, q, qd, x)),
        "forward_dynamics": (armkit.forward_dynamics, (robot, q, qd, x)),
        "coriolis_matrix": (armkit.coriolis_matrix, (robot, q, qd)),
    }


def workloads(N: int, pattern: str) -> dict[str, tuple[Callable, tuple, int, int]]:
    """``name: (function, arguments, calls a run, items a call)``."""
    out = {}
    for name in ROBOTS:
        robot = armkit.load(name)
        for kind, rows in (("batch", N), ("single", 1)):
            for fn_name, (fn, args) in calls(robot, rows).items():
                key = f"{kind} {name} {fn_name}"
                if fnmatch.fnmatch(key, pattern):
                    out[key] = (fn, args, 1 if rows > 1 else 0, rows)
    return out


def run(N: int, pattern: str, rounds: int) -> dict[str, float]:
    """The median over the rounds of each workload, in ns per configuration (batch) or µs
    per call (single)."""
    jobs = workloads(N, pattern)
    timers, numbers = {}, {}
    for key, (fn, args, number, _) in jobs.items():
        fn(*args)  # compile or load
        timers[key] = timeit.Timer("fn(*args)", globals={"fn": fn, "args": args})
        if number == 0:  # single calls: a run of about 20 ms
            t = timers[key].timeit(100) / 100
            number = max(1, int(0.02 / max(t, 1e-9)))
        numbers[key] = number
    runs: dict[str, list[float]] = {k: [] for k in jobs}
    for _ in range(rounds):
        for key, (_, _, _, items) in jobs.items():
            t = timers[key].timeit(numbers[key]) / numbers[key]
            runs[key].append(t / items * 1e9 if items > 1 else t * 1e6)
    return {k: statistics.median(v) for k, v in runs.items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", default="*", help="a pattern of workload names (fnmatch)")
    p.add_argument("--batch", type=int, default=100_000)
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    result = run(a.batch, a.only, a.rounds)
    if a.json:
        print(json.dumps(result))
        return 0
    for key, v in result.items():
        unit = "ns/conf" if key.startswith("batch") else "us/call"
        print(f"{key:40s} {v:10.3f} {unit}")
    print(f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
