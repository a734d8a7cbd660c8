"""Identification speed (issue 24): the regressor beside Pinocchio's, and identify on a long log.

- one state: ``armkit.regressor(puma, q, qd, qdd)`` (the single-call path) against
  ``pinocchio.computeJointTorqueRegressor`` from Python (both checked first: ``Y pi`` is
  the torque of inverse dynamics);
- a batch of 1e5 states: ``armkit.regressor`` in one call (goal: <= 1 s; a new result, and
  into ``out=``) against a Python loop of Pinocchio's that keeps each result in an array;
- ``armkit.identify`` on 1e5 samples of the PUMA 560 with friction and armature (qd, qdd
  given): least squares alone (goal <= 5 s) and with the physically consistent fit
  (goal <= 30 s).

Rounds alternate the jobs so that the shared machine's load falls on all; medians over the
rounds. The machine's load (``os.getloadavg``) is printed beside the figures. Writes
benchmarks/results/regressor.json.

    .venv/bin/python benchmarks/regressor.py [--rounds 3] [--samples 100000]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

import armkit

RESULTS = Path(__file__).parent / "results" / "regressor.json"


def best_of(fn: Any, calls: int) -> float:
    """Seconds per call over ``calls`` calls."""
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def main(argv: list[str] | None = None) -> None:
    import pinocchio as pin

    from armkit.interop import to_pinocchio

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--quick", action="store_true", help="one round of 10,000 samples")
    args = ap.parse_args(argv)
    if args.quick:
        args.rounds, args.samples = 1, 10_000

    robot = armkit.load("puma560")  # friction and armature from its motors
    pm = to_pinocchio(robot)
    rng = np.random.default_rng(0)
    q, qd, qdd = robot.random_q(seed=rng), rng.normal(size=6), rng.normal(size=6)

    # check before timing: both regressors give the rigid-body torques
    Y = armkit.regressor(robot, q, qd, qdd)
    pi = armkit.inertial_parameters(robot).values
    tau = armkit.inverse_dynamics(robot, q, qd, qdd, friction=False, armature=False)
    assert np.allclose(Y @ pi, tau, rtol=0, atol=1e-10)
    pm.model.armature[:] = 0.0
    Yp = pin.computeJointTorqueRegressor(pm.model, pm.data, q, qd, qdd)
    pin_pi = np.concatenate([pm.model.inertias[j].toDynamicParameters() for j in range(1, 7)])
    assert np.allclose(Yp @ pin_pi, tau, rtol=0, atol=1e-10)

    N = args.samples
    Q = robot.random_q(N, seed=rng)
    QD, QDD = rng.normal(size=Q.shape), rng.normal(size=Q.shape)
    Yb = armkit.regressor(robot, Q[:100], QD[:100], QDD[:100])
    for b in range(100):
        Yp = pin.computeJointTorqueRegressor(pm.model, pm.data, Q[b], QD[b], QDD[b])
        assert np.allclose(Yb[b] @ pi, Yp @ pin_pi, rtol=0, atol=1e-9)

    t = np.arange(N) * 1e-3  # a log: 1e5 samples at 1 kHz of a smooth motion
    w = 2 * np.pi * rng.uniform(0.05, 0.5, (3, 6))
    a, ph = rng.uniform(0.2, 0.6, (3, 6)), rng.uniform(0, 2 * np.pi, (3, 6))
    arg = t[:, None, None] * w + ph
    lq = (a * np.sin(arg)).sum(axis=1)
    lqd = (a * w * np.cos(arg)).sum(axis=1)
    lqdd = -(a * w * w * np.sin(arg)).sum(axis=1)
    ltau = armkit.inverse_dynamics(robot, lq, lqd, lqdd)
    ltau += rng.normal(size=ltau.shape) * 0.01 * np.abs(ltau).max(axis=0)
    log = {"t": t, "q": lq, "qd": lqd, "qdd": lqdd, "tau": ltau}
    armkit.identify(robot, {k: v[:2000] for k, v in log.items()}, armature=True)  # compile

    stored = np.empty((N, 6, 60))  # where a user keeps the regressors (and armkit's out=)

    def pin_loop() -> None:
        for b in range(N):
            stored[b] = pin.computeJointTorqueRegressor(pm.model, pm.data, Q[b], QD[b], QDD[b])

    jobs = {
        "regressor, one state: armkit": lambda: best_of(
            lambda: armkit.regressor(robot, q, qd, qdd), 20_000),
        "regressor, one state: pinocchio": lambda: best_of(
            lambda: pin.computeJointTorqueRegressor(pm.model, pm.data, q, qd, qdd), 20_000),
        f"regressor, {N} states: armkit (one call)": lambda: best_of(
            lambda: armkit.regressor(robot, Q, QD, QDD), 1),
        f"regressor, {N} states: armkit (one call, out=)": lambda: best_of(
            lambda: armkit.regressor(robot, Q, QD, QDD, out=stored), 1),
        f"regressor, {N} states: pinocchio (Python loop)": lambda: best_of(pin_loop, 1),
        f"identify, {N} samples, least squares": lambda: best_of(
            lambda: armkit.identify(robot, log, armature=True, physical=False), 1),
        f"identify, {N} samples, physical=True": lambda: best_of(
            lambda: armkit.identify(robot, log, armature=True, physical=True), 1),
    }  # fmt: skip
    times: dict[str, list[float]] = {k: [] for k in jobs}
    loads = []
    for _ in range(args.rounds):
        for name, job in jobs.items():
            times[name].append(job())
        loads.append(os.getloadavg()[0])
    med = {k: float(np.median(v)) for k, v in times.items()}
    print(f"PUMA 560, medians of {args.rounds} rounds; load average (1 min) during the rounds: "
          f"{min(loads):.1f} .. {max(loads):.1f} on {os.cpu_count()} cores")  # fmt: skip
    for name, s in med.items():
        shown = f"{s * 1e6:9.2f} us" if s < 1e-3 else f"{s:9.3f} s "
        print(f"  {name:<52} {shown}")
    one = med["regressor, one state: pinocchio"] / med["regressor, one state: armkit"]
    batch_a = med[f"regressor, {N} states: armkit (one call)"]
    batch_p = med[f"regressor, {N} states: pinocchio (Python loop)"]
    batch_o = med[f"regressor, {N} states: armkit (one call, out=)"]
    print(f"one state: armkit {one:.2f}x Pinocchio's speed; {N} states: "
          f"{batch_p / batch_a:.1f}x (a new result), {batch_p / batch_o:.1f}x (out=)")  # fmt: skip
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps({"medians_s": med, "load": loads, "samples": N}, indent=1))


if __name__ == "__main__":
    main()
