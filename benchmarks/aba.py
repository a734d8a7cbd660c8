"""Long chains (issue 26): forward dynamics by the articulated-body algorithm, beside the
mass matrix and its Cholesky factor and beside Pinocchio's ``aba``, in one run.

- **the crossover**: one configuration of a random revolute chain of n = 6 ... 300 joints,
  each of armkit's two kernels called from Python the same way (numba's dispatcher, the
  same arrays), so that the difference is the algorithm's: ``composite`` (Newton-Euler
  for the bias, the composite-rigid-body mass matrix, Cholesky) and ``articulated``
  (armkit._kernels.aba); then ``armkit.forward_dynamics`` (the C caller, the path the
  crossover chooses) and ``pin.aba``, one call each;
- **batches**: 10^4 states at once, ``armkit.forward_dynamics`` (threads) and each kernel
  through the same batch driver (both in lanes, ``*_blocks``; the articulated bodies also
  one configuration at a time), against a Python loop over ``pin.aba``;
- **simulation**: 1 s of RK4 at 1 ms (1,000 steps) of a 100-joint chain,
  ``armkit.simulate`` against the same RK4 written in Python over ``pin.aba``.

Every answer is checked before it is timed (armkit's and Pinocchio's accelerations, and
final states, agree). Rounds alternate the implementations (A B A B ...) so that the shared
machine's load falls on all; in a round each job is called as many times as take 20 ms
(once, for longer calls) and timed per call; medians over the rounds. The load average is
printed beside the figures. Writes benchmarks/results/aba.json.

    .venv/bin/python benchmarks/aba.py [--rounds 7] [--joints 6 7 10 ...] [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

import armkit
from armkit._boundary import ARTICULATED_FROM
from armkit._dispatch import call, dynamics_kernel, kernels
from armkit.interop import to_pinocchio

RESULTS = Path(__file__).parent / "results" / "aba.json"
JOINTS = [6, 7, 10, 12, 15, 20, 30, 50, 100, 300]
MIN_ROUND = [0.02]  # s: a job's calls in one round (--round)
NO_WRENCH = np.zeros((1, 6))


def chain(n: int, seed: int = 0) -> armkit.Robot:
    """A random revolute chain of n links (standard DH), each with mass and inertia, as in
    the issue's table."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        a, b, c = rng.uniform(0.02, 0.2, 3)
        rows.append(
            dict(
                joint="revolute",
                a=rng.uniform(-0.3, 0.3),
                d=rng.uniform(-0.3, 0.3),
                alpha=rng.uniform(-np.pi, np.pi),
                theta=rng.uniform(-np.pi, np.pi),
                mass=rng.uniform(0.2, 2.0),
                com=rng.uniform(-0.1, 0.1, 3),
                inertia=np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) / 12,
            )
        )
    return armkit.Robot.from_dh(
        rows, convention="standard", name=f"chain-{n}", gravity=[0, 0, -9.81]
    )


def timed_calls(fn, calls: int) -> float:
    """Seconds per call over ``calls`` back-to-back calls."""
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def interleaved(jobs: dict[str, Any], rounds: int) -> dict[str, list[float]]:
    """Per-call seconds of each job in each round, the jobs alternating within a round."""
    calls = {}
    for key, fn in jobs.items():
        first = timed_calls(fn, 1)
        calls[key] = max(1, math.ceil(MIN_ROUND[0] / max(first, 1e-9)))
    times: dict[str, list[float]] = {key: [] for key in jobs}
    for _ in range(rounds):
        for key, fn in jobs.items():
            times[key].append(timed_calls(fn, calls[key]))
    return times


def median(x: list[float]) -> float:
    return float(np.median(x))


def load() -> float:
    return os.getloadavg()[0]


def per_row(ns: list[int], rows: int, rounds: int) -> list[dict[str, Any]]:
    """Each kernel alone, one thread, one configuration after another (what a simulation's
    step pays for qdd, without Python's call), and in lanes (a batch's blocks of 8): the
    crossover, without the batch driver's threads."""
    return [kernel_rows(n, rows, rounds) for n in ns]


def kernel_rows(n: int, rows: int, rounds: int) -> dict[str, Any]:
    k = kernels()
    robot = chain(n)
    rng = np.random.default_rng(n)
    Q, QD, TAU = (
        robot.random_q(rows, seed=n),
        rng.normal(size=(rows, n)),
        rng.normal(size=(rows, n)),
    )
    A, C, AL, CL = (np.empty((rows, n)) for _ in range(4))
    P = robot.packed
    jobs = {
        "composite": lambda: k.dynamics.forward_dynamics(P, Q, QD, TAU, NO_WRENCH, C),
        "articulated": lambda: k.aba.forward_dynamics(P, Q, QD, TAU, NO_WRENCH, A),
        "composite in lanes": lambda: k.dynamics.forward_dynamics_blocks(
            P, Q, QD, TAU, NO_WRENCH, CL
        ),
        "articulated in lanes": lambda: k.aba.forward_dynamics_blocks(P, Q, QD, TAU, NO_WRENCH, AL),
    }
    for job in jobs.values():
        assert job() == 0
    for X in (A, AL, CL):
        assert np.abs(X - C).max() < 1e-9 * np.abs(C).max()
    times = interleaved(jobs, rounds)
    med = {key: median(v) / rows for key, v in times.items()}
    row = dict(joints=n, load=load(), median_us_per_row={key: 1e6 * v for key, v in med.items()})
    row["articulated_over_composite"] = med["articulated"] / med["composite"]
    row["in_lanes"] = med["articulated in lanes"] / med["composite in lanes"]
    print(f"{n:4d} joints  composite {1e6 * med['composite']:7.3f} us  articulated "
          f"{1e6 * med['articulated']:7.3f} us  ({row['articulated_over_composite']:.2f}x);  "
          f"in lanes {1e6 * med['composite in lanes']:7.3f} us and "
          f"{1e6 * med['articulated in lanes']:7.3f} us ({row['in_lanes']:.2f}x)  "
          f"load {row['load']:.1f}", flush=True)  # fmt: skip
    return row


def single_calls(ns: list[int], rounds: int) -> list[dict[str, Any]]:
    return [single_call(n, rounds) for n in ns]


def single_call(n: int, rounds: int) -> dict[str, Any]:
    k = kernels()
    robot = chain(n)
    pm = to_pinocchio(robot)
    model, data = pm.model, pm.data
    rng = np.random.default_rng(n)
    q, qd, tau = robot.random_q(seed=n), rng.normal(size=n), rng.normal(size=n)
    Q, QD, TAU = q[None].copy(), qd[None].copy(), tau[None].copy()
    out = np.empty((1, n))
    P = robot.packed
    expected = pin.aba(model, data, q, qd, tau)
    scale = np.abs(expected).max()
    for kernel in (k.dynamics.forward_dynamics, k.aba.forward_dynamics):
        assert kernel(P, Q, QD, TAU, NO_WRENCH, out) == 0
        assert np.abs(out[0] - expected).max() < 1e-9 * scale, n
    assert np.abs(armkit.forward_dynamics(robot, q, qd, tau) - expected).max() < 1e-9 * scale
    jobs = {
        "composite": lambda: k.dynamics.forward_dynamics(P, Q, QD, TAU, NO_WRENCH, out),
        "articulated": lambda: k.aba.forward_dynamics(P, Q, QD, TAU, NO_WRENCH, out),
        "forward_dynamics": lambda: armkit.forward_dynamics(robot, q, qd, tau),
        "pin.aba": lambda: pin.aba(model, data, q, qd, tau),
    }
    times = interleaved(jobs, rounds)
    med = {key: median(v) for key, v in times.items()}
    row = dict(joints=n, load=load(), median_us={key: 1e6 * v for key, v in med.items()})
    row["articulated_over_composite"] = med["articulated"] / med["composite"]
    row["forward_dynamics_over_pin"] = med["forward_dynamics"] / med["pin.aba"]
    print(f"{n:4d} joints  composite {1e6 * med['composite']:8.2f} us  articulated "
          f"{1e6 * med['articulated']:7.2f} us  ({row['articulated_over_composite']:.2f}x)  "
          f"forward_dynamics {1e6 * med['forward_dynamics']:7.2f} us  pin.aba "
          f"{1e6 * med['pin.aba']:7.2f} us  ({row['forward_dynamics_over_pin']:.2f}x pin)  "
          f"load {row['load']:.1f}", flush=True)  # fmt: skip
    return row


def batches(ns: list[int], N: int, rounds: int) -> list[dict[str, Any]]:
    return [batch(n, N, rounds) for n in ns]


def batch(n: int, N: int, rounds: int) -> dict[str, Any]:
    k = kernels()
    robot = chain(n)
    pm = to_pinocchio(robot)
    model, data = pm.model, pm.data
    rng = np.random.default_rng(n)
    Q, QD, TAU = robot.random_q(N, seed=n), rng.normal(size=(N, n)), rng.normal(size=(N, n))
    out = np.empty((N, n))

    def driven(kernel):
        return lambda: call("forward_dynamics", kernel, N, robot.packed, Q, QD, TAU,
                            NO_WRENCH, out)  # fmt: skip

    def pin_loop():
        return [pin.aba(model, data, Q[b], QD[b], TAU[b]) for b in range(N)]

    expected = np.array(pin_loop())
    scale = np.abs(expected).max()
    assert np.abs(armkit.forward_dynamics(robot, Q, QD, TAU) - expected).max() < 1e-9 * scale
    jobs = {
        "composite": driven(dynamics_kernel("forward_dynamics", N)),  # in lanes
        "articulated": driven(k.aba.forward_dynamics_blocks),  # in lanes
        "articulated, one at a time": driven(k.aba.forward_dynamics),
        "forward_dynamics": lambda: armkit.forward_dynamics(robot, Q, QD, TAU),
        "pin.aba loop": pin_loop,
    }
    for key in ("composite", "articulated", "articulated, one at a time"):
        jobs[key]()
        assert np.abs(out - expected).max() < 1e-9 * scale, (n, key)
    times = interleaved(jobs, rounds)
    med = {key: median(v) for key, v in times.items()}
    row = dict(joints=n, states=N, load=load(), median_ms={k_: 1e3 * v for k_, v in med.items()})
    row["articulated_over_composite"] = med["articulated"] / med["composite"]
    row["lanes_gain"] = med["articulated, one at a time"] / med["articulated"]
    row["pin_loop_over_forward_dynamics"] = med["pin.aba loop"] / med["forward_dynamics"]
    print(f"{n:4d} joints x {N} states  composite {1e3 * med['composite']:8.2f} ms  "
          f"articulated {1e3 * med['articulated']:7.2f} ms  "
          f"({row['articulated_over_composite']:.2f}x; lanes {row['lanes_gain']:.1f}x)  "
          f"forward_dynamics {1e3 * med['forward_dynamics']:7.2f} ms  pin.aba loop "
          f"{1e3 * med['pin.aba loop']:7.1f} ms  (pin loop / armkit "
          f"{row['pin_loop_over_forward_dynamics']:.1f}x)  load {row['load']:.1f}",
          flush=True)  # fmt: skip
    return row


def pinocchio_rk4(robot: armkit.Robot):
    """Classic RK4 in Python over ``pinocchio.aba``, as a user writes it (as in
    benchmarks/simulate.py)."""
    pm = to_pinocchio(robot)
    model, data, n = pm.model, pm.data, robot.n
    tau = np.zeros(n)

    def f(y):
        return np.concatenate([y[n:], pin.aba(model, data, y[:n], y[n:], tau)])

    def run(q0, qd0, h, steps):
        y = np.concatenate([q0, qd0])
        for _ in range(steps):
            k1 = f(y)
            k2 = f(y + h / 2 * k1)
            k3 = f(y + h / 2 * k2)
            k4 = f(y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y

    return run


def simulation(n: int, rounds: int) -> dict[str, Any]:
    robot = chain(n)
    q0 = robot.random_q(seed=1)
    qd0 = np.zeros(n)
    opts = dict(method="rk4", dt=1e-3, friction=False, joint_limits="ignore", progress=False)
    pin_run = pinocchio_rk4(robot)
    tr = armkit.simulate(robot, q0, qd0, duration=1.0, **opts)
    y = pin_run(q0, qd0, 1e-3, 1000)
    gap = np.abs(np.concatenate([tr.q[-1], tr.qd[-1]]) - y).max()
    assert gap < 1e-8 * max(1.0, np.abs(y).max()), gap
    jobs = {
        "armkit.simulate": lambda: armkit.simulate(robot, q0, qd0, duration=1.0, **opts),
        "pin.aba RK4 loop": lambda: pin_run(q0, qd0, 1e-3, 1000),
    }
    times = interleaved(jobs, rounds)
    med = {key: median(v) for key, v in times.items()}
    row = dict(joints=n, load=load(), median_s=med, final_state_gap=float(gap))
    row["pin_loop_over_armkit"] = med["pin.aba RK4 loop"] / med["armkit.simulate"]
    print(f"{n} joints, 1 s of RK4 at 1 ms: armkit.simulate {med['armkit.simulate']:.3f} s, "
          f"RK4 in Python over pin.aba {med['pin.aba RK4 loop']:.3f} s "
          f"(pin loop / armkit {row['pin_loop_over_armkit']:.1f}x), load {row['load']:.1f}",
          flush=True)  # fmt: skip
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--joints", type=int, nargs="*", default=JOINTS)
    ap.add_argument("--batch-joints", type=int, nargs="*", default=[6, 7, 10, 15, 30, 100])
    ap.add_argument("--states", type=int, default=10_000)
    ap.add_argument("--round", type=float, default=0.02, help="seconds of a job in a round")
    ap.add_argument("--quick", action="store_true", help="one size of each, 3 rounds")
    parts = ["rows", "single", "batch", "simulate"]
    ap.add_argument("--only", choices=parts, nargs="*", default=parts)
    args = ap.parse_args(argv)
    MIN_ROUND[0] = args.round
    if args.quick:
        args.joints, args.batch_joints, args.rounds = [6, 100], [100], 3
    print(f"ARTICULATED_FROM = {ARTICULATED_FROM}; {os.cpu_count()} CPUs; "
          f"load {load():.2f}", flush=True)  # fmt: skip
    out: dict[str, Any] = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "articulated_from": ARTICULATED_FROM,
        "rounds": args.rounds,
    }
    if "rows" in args.only:
        print("\neach kernel alone on one thread: one configuration after another, and in lanes "
              "(medians, us per configuration)")  # fmt: skip
        out["per_row"] = per_row([n for n in args.joints if n <= 50], 2000, args.rounds)
    if "single" in args.only:
        print("\none call from Python (medians, microseconds)")
        out["single"] = single_calls(args.joints, args.rounds)
    if "batch" in args.only:
        print(f"\na batch of {args.states} states (medians, milliseconds)")
        out["batch"] = batches(args.batch_joints, args.states, max(3, args.rounds // 2))
    if "simulate" in args.only:
        print("\nsimulation")
        out["simulate"] = simulation(100, max(3, args.rounds // 2))
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1))
    print(f"\nwritten to {RESULTS}")


if __name__ == "__main__":
    main()
