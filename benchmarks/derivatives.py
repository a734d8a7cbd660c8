"""The derivatives of the dynamics beside Pinocchio (issue 23), in one run:

    python benchmarks/derivatives.py [--quick] [--batch N]

- one call of ``armkit.inverse_dynamics_derivatives`` / ``forward_dynamics_derivatives``
  against ``pin.computeRNEADerivatives`` / ``pin.computeABADerivatives`` from Python;
- a batch (default 10,000 states): armkit's batched call against a Python loop over
  Pinocchio's call (Pinocchio has no batched one);
- ``armkit.linearize`` (one call; Pinocchio has none);

on the PUMA 560 and the 7-joint Panda as rigid bodies (cases_dynamics.make_robot: no
armature, no friction; Pinocchio's derivatives have neither). Every result is checked
against Pinocchio's first (to 1e-10 of its size; Pinocchio's results are views of its
``data``, copied for the check, not in the timed calls). Timed with benchmarks/_timing.py,
interleaved (A B A B, medians); the load average is printed beside the table.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))  # pin_dh: Pinocchio's model of a DH robot

import numpy as np  # noqa: E402

import armkit  # noqa: E402
from _timing import Job, calibrate, interleaved  # noqa: E402
from cases_dynamics import make_robot  # noqa: E402

ROBOTS = ("puma560", "panda")
REL = 1e-10


def check(name: str, ours: tuple, theirs: tuple) -> None:
    for a, b in zip(ours, theirs, strict=True):
        err = float(np.abs(np.asarray(a) - np.asarray(b)).max())
        scale = float(np.abs(np.asarray(b)).max())
        if not err <= REL * scale:
            raise SystemExit(f"{name}: armkit and Pinocchio differ by {err:.2e} (size {scale:.2e})")


def symmetric(M: np.ndarray) -> np.ndarray:
    return np.triu(M) + np.triu(M, 1).T  # Pinocchio's Minv: its upper triangle


def one_robot(name: str, batch: int, repeats: int, target: float) -> list[tuple]:
    import pinocchio as pin

    from pin_dh import build

    robot = make_robot(name)
    model, data, _, _ = build(robot)
    n, rng = robot.n, np.random.default_rng(0)
    Q = robot.random_q(batch, seed=1)
    QD, QDD = rng.normal(size=(batch, n)), rng.normal(size=(batch, n))
    TAU = armkit.inverse_dynamics(robot, Q, QD, QDD) + rng.normal(size=(batch, n))
    for b in range(20):  # the answers first
        pin.computeRNEADerivatives(model, data, Q[b], QD[b], QDD[b])
        check("rnea derivatives", armkit.inverse_dynamics_derivatives(robot, Q[b], QD[b], QDD[b]),
              (data.dtau_dq.copy(), data.dtau_dv.copy()))  # fmt: skip
        pin.computeABADerivatives(model, data, Q[b], QD[b], TAU[b])
        check("aba derivatives", armkit.forward_dynamics_derivatives(robot, Q[b], QD[b], TAU[b]),
              (data.ddq_dq.copy(), data.ddq_dv.copy(), symmetric(data.Minv)))  # fmt: skip

    def loop(f, X3):
        for x, y, z in zip(*X3, strict=True):
            f(model, data, x, y, z)

    rows = []
    cases = (
        ("inverse_dynamics_derivatives", armkit.inverse_dynamics_derivatives,
         pin.computeRNEADerivatives, (Q, QD, QDD)),
        ("forward_dynamics_derivatives", armkit.forward_dynamics_derivatives,
         pin.computeABADerivatives, (Q, QD, TAU)),
    )  # fmt: skip
    for what, ours, theirs, X3 in cases:
        one = tuple(X[0] for X in X3)
        jobs = []
        for fn, args in ((ours, (robot, *one)), (theirs, (model, data, *one))):
            number, _ = calibrate(fn, args, target)
            jobs.append(Job(fn, args, number))
        t_ours, t_theirs = interleaved(jobs, repeats)
        rows.append((what, name, "one call", t_ours.median, t_theirs.median))
        big = Job(ours, (robot, *X3), items=batch)
        looped = Job(loop, (theirs, X3), items=batch)
        b_ours, b_theirs = interleaved([big, looped], repeats)
        rows.append((what, name, f"batch {batch:,}", b_ours.median, b_theirs.median))
    q = Q[0]
    number, _ = calibrate(armkit.linearize, (robot, q), target)
    (t_lin,) = interleaved([Job(armkit.linearize, (robot, q), number)], repeats)
    rows.append(("linearize", name, "one call", t_lin.median, None))
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats")
    p.add_argument("--batch", type=int, default=10_000, help="states in a batch (10,000)")
    args = p.parse_args(argv)
    repeats, target = (5, 0.01) if args.quick else (15, 0.02)
    start = os.getloadavg()
    rows = [r for name in ROBOTS for r in one_robot(name, args.batch, repeats, target)]
    end = os.getloadavg()
    print(f"{'operation':30s} {'robot':8s} {'mode':13s} {'armkit us':>10s} {'Pinocchio us':>13s}"
          f" {'Pinocchio/armkit':>17s}")  # fmt: skip
    for what, name, mode, ours, theirs in rows:
        ratio = f"{theirs / ours:16.2f}x" if theirs else f"{'-':>17s}"
        other = f"{theirs * 1e6:13.3f}" if theirs else f"{'-':>13s}"
        print(f"{what:30s} {name:8s} {mode:13s} {ours * 1e6:10.3f} {other} {ratio}")
    print("(batch rows: per state; Pinocchio's a Python loop over its one call)")
    print(f"load average at the start {start[0]:.2f} {start[1]:.2f} {start[2]:.2f}, at the end "
          f"{end[0]:.2f} {end[1]:.2f} {end[2]:.2f}; {os.cpu_count()} cores")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
