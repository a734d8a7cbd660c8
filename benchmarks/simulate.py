"""Simulation speed (issue 12): armkit.simulate beside the loops a user writes.

- one trajectory: 1 s of the PUMA 560 by RK4 at dt = 1 ms (1,000 steps, no friction, no
  torque), armkit's compiled ``"rk4"`` (the whole call: integration, then qdd, tau and the
  energies at the 1,001 samples) against classic RK4 in Python over ``pinocchio.aba``;
- a batch of 256 initial states, per trajectory, against the same Python loop;
- adaptive RK45 at equal tolerance against the Robotics Toolbox's ``fdyn`` (scipy's RK45
  over its dynamics), no friction: rtol = atol = 1e-9 (armkit's default) over 1 s, and
  1e-6 over 0.5 s (a few steps: the calls' fixed costs);
- with the PUMA's Coulomb friction: armkit's RK45 and rk4 over 1 s (``fdyn`` takes minutes:
  ``--fdyn-friction`` runs it);
- the machinery on trial (docs/dev/performance.md, "Simulation machinery"): the batch of
  256 without lanes (every run by the one-run loop), beside the batch with them.

Every result is checked before it is timed (the final states agree). Rounds alternate the
libraries so that the shared machine's load falls on both; in a round each job is called
as many times as take 50 ms (once, for the calls that take longer) and timed per call;
medians over the rounds, and the range of the ratios. Writes benchmarks/results/simulate.json.

    .venv/bin/python benchmarks/simulate.py [--rounds 5] [--fdyn-friction]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

import armkit

Q_NOMINAL = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
RESULTS = Path(__file__).parent / "results" / "simulate.json"
MIN_ROUND = 0.05  # s: a job's calls in one round


def pinocchio_rk4(robot: armkit.Robot):
    """Classic RK4 over pinocchio.aba, as a user writes it."""
    import pinocchio as pin

    from armkit.interop import to_pinocchio

    pm = to_pinocchio(robot)
    model, data, n = pm.model, pm.data, robot.n
    tau = np.zeros(n)

    def f(t, y):
        q, v = y[:n], y[n:]
        return np.concatenate([v, pin.aba(model, data, q, v, tau)])

    def run(q0, qd0, h, steps):
        y, t = np.concatenate([q0, qd0]), 0.0
        for _ in range(steps):
            k1 = f(t, y)
            k2 = f(t + h / 2, y + h / 2 * k1)
            k3 = f(t + h / 2, y + h / 2 * k2)
            k4 = f(t + h, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
        return y

    return run


def without_lanes(fn, *args, **kw):
    """``fn(*args, **kw)`` with every fixed-step run by the one-run loop (no lanes)."""
    from armkit.simulation import runners

    kernel = runners.FixedRun.kernel
    runners.FixedRun.kernel = lambda self, members: self.system.ig.run
    try:
        return timed(fn, *args, **kw)
    finally:
        runners.FixedRun.kernel = kernel


def lanes_switch() -> bool:
    """This armkit can run a batch without its lanes (armkit.simulation.runners)."""
    try:
        from armkit.simulation import runners
    except ImportError:
        return False
    return hasattr(runners.FixedRun, "kernel")


def timed(fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def ratio_range(a: list[float], b: list[float]) -> tuple[float, float]:
    r = [x / y for x, y in zip(a, b, strict=True)]
    return min(r), max(r)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--fdyn-friction", action="store_true", help="also time fdyn with friction")
    args = ap.parse_args()
    puma = armkit.load("puma560")
    free = puma.replace(links=tuple(lk.replace(viscous=0.0, coulomb=0.0) for lk in puma.links))
    pin_run = pinocchio_rk4(puma)
    opts = dict(method="rk4", dt=1e-3, friction=False, joint_limits="ignore", progress=False)
    rng = np.random.default_rng(0)
    Q0 = Q_NOMINAL + rng.uniform(-0.3, 0.3, (256, 6))

    # ---- check first: the same final states
    tr = armkit.simulate(puma, Q_NOMINAL, duration=1.0, **opts)
    y = pin_run(Q_NOMINAL, np.zeros(6), 1e-3, 1000)
    gap = np.abs(np.concatenate([tr.q[-1], tr.qd[-1]]) - y).max()
    assert gap < 1e-9, gap
    batch = armkit.simulate(puma, Q0[:8], duration=1.0, **opts)
    y8 = pin_run(Q0[7], np.zeros(6), 1e-3, 1000)
    assert np.abs(batch.q[7, -1] - y8[:6]).max() < 1e-9

    import roboticstoolbox  # noqa: F401  (import time not counted)

    from _adapters import rtb_robot

    rtb_free = rtb_robot(free)
    tol = dict(rtol=1e-6, atol=1e-6)
    tight = dict(rtol=1e-9, atol=1e-9)
    adaptive = dict(friction=False, joint_limits="ignore", progress=False)
    for T, t_ in ((0.5, tol), (1.0, tight)):
        fd = rtb_free.fdyn(T, Q_NOMINAL, qd0=np.zeros(6), solver="RK45", solver_args=t_)
        ours = armkit.simulate(puma, Q_NOMINAL, duration=T, **adaptive, **t_)
        gap = np.abs(fd.q[-1] - ours.q[-1]).max()
        assert gap < 1e3 * t_["rtol"], gap
        assert abs(len(fd.t) - ours.steps) <= 3, (len(fd.t), ours.steps)  # the same algorithm

    zero = np.zeros(6)
    jobs = {
        "armkit_rk4": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=1.0, **opts),
        "pin_rk4": lambda r: timed(pin_run, Q_NOMINAL, zero, 1e-3, 1000),
        "armkit_rk4_10s": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=10.0, **opts),
        "armkit_batch": lambda r: timed(armkit.simulate, puma, Q0, duration=1.0, **opts),
        "pin_rk4_b": lambda r: timed(pin_run, Q0[r], zero, 1e-3, 1000),
        "armkit_rk45": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=0.5,
                                       **adaptive, **tol),
        "fdyn": lambda r: timed(rtb_free.fdyn, 0.5, Q_NOMINAL, qd0=zero, solver="RK45",
                                solver_args=tol),
        "armkit_rk45_tight": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=1.0,
                                             **adaptive, **tight),
        "fdyn_tight": lambda r: timed(rtb_free.fdyn, 1.0, Q_NOMINAL, qd0=zero, solver="RK45",
                                      solver_args=tight),
        "armkit_rk45_friction": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=1.0,
                                                joint_limits="ignore", progress=False),
        "armkit_rk4_friction": lambda r: timed(armkit.simulate, puma, Q_NOMINAL, duration=1.0,
                                               method="rk4", dt=1e-3, joint_limits="ignore",
                                               progress=False),
    }  # fmt: skip
    if lanes_switch():
        jobs["armkit_batch_no_lanes"] = lambda r: without_lanes(armkit.simulate, puma, Q0,
                                                                duration=1.0, **opts)  # fmt: skip
    per = {"armkit_rk4_10s": 10.0, "armkit_batch": 256.0, "armkit_batch_no_lanes": 256.0}
    # each job is called enough times in a round to take MIN_ROUND (as timeit does): one
    # call of a fraction of a millisecond, timed alone, mostly measures what ran before it
    calls = {key: max(1, math.ceil(MIN_ROUND / job(0)[0])) for key, job in jobs.items()}
    rows: dict[str, list[float]] = {k: [] for k in jobs}
    for r in range(args.rounds):
        for key, job in jobs.items():
            spent = sum(job(r)[0] for _ in range(calls[key])) / calls[key]
            rows[key].append(spent / per.get(key, 1.0))
        print(f"round {r + 1}/{args.rounds} done", flush=True)
    med = {k: float(np.median(v)) for k, v in rows.items()}
    out = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}",
        "rounds": args.rounds,
        "calls_per_round": calls,
        "median_seconds": med,
        "ratios": {
            "pin_loop_over_armkit_rk4": ratio_range(rows["pin_rk4"], rows["armkit_rk4"]),
            "pin_loop_over_armkit_batch_per_trajectory": ratio_range(
                rows["pin_rk4_b"], rows["armkit_batch"]
            ),
            "fdyn_over_armkit_rk45_1e-6": ratio_range(rows["fdyn"], rows["armkit_rk45"]),
            "fdyn_over_armkit_rk45_1e-9": ratio_range(
                rows["fdyn_tight"], rows["armkit_rk45_tight"]
            ),
        },
        "rk4_steps_per_second": {
            "armkit_1s_call": 1000 / med["armkit_rk4"],
            "armkit_10s_call": 1000 / med["armkit_rk4_10s"],
            "armkit_batch_256": 1000 / med["armkit_batch"],
            "pinocchio_loop": 1000 / med["pin_rk4"],
        },
    }
    if args.fdyn_friction:
        rtb_puma = rtb_robot(puma)
        out["median_seconds"]["fdyn_friction_1s"] = timed(
            rtb_puma.fdyn, 1.0, Q_NOMINAL, qd0=np.zeros(6), solver="RK45"
        )[0]
    print(f"\nPUMA 560, {args.rounds} rounds (medians; ratios min-max over the rounds)")
    fmt = "  {:58s} {:>10s}"
    print(fmt.format("one trajectory, 1 s, rk4 at 1 ms: armkit (whole call)",
                     f"{med['armkit_rk4'] * 1e3:.2f} ms"))  # fmt: skip
    print(fmt.format("  the same, Python RK4 over pinocchio.aba", f"{med['pin_rk4'] * 1e3:.1f} ms"))
    lo, hi = out["ratios"]["pin_loop_over_armkit_rk4"]
    print(f"  -> {lo:.1f}-{hi:.1f}x; armkit {1000 / med['armkit_rk4']:,.0f} RK4 steps/s "
          f"({1000 / med['armkit_rk4_10s']:,.0f} over 10 s), Pinocchio loop "
          f"{1000 / med['pin_rk4']:,.0f}")  # fmt: skip
    print(fmt.format("batch of 256, per trajectory: armkit", f"{med['armkit_batch'] * 1e3:.2f} ms"))
    lo, hi = out["ratios"]["pin_loop_over_armkit_batch_per_trajectory"]
    print(f"  -> {lo:.1f}-{hi:.1f}x the Pinocchio loop")
    if "armkit_batch_no_lanes" in rows:
        lo, hi = ratio_range(rows["armkit_batch_no_lanes"], rows["armkit_batch"])
        out["ratios"]["lanes_over_no_lanes_batch"] = (lo, hi)
        print(fmt.format("  the same without lanes (one-run loop only)",
                         f"{med['armkit_batch_no_lanes'] * 1e3:.2f} ms"))  # fmt: skip
        print(f"  -> lanes {lo:.2f}-{hi:.2f}x")
    for key, label in (("_tight", "RK45 at rtol = atol = 1e-9, 1 s"), ("", "RK45 at 1e-6, 0.5 s")):
        print(fmt.format(f"{label}: armkit", f"{med['armkit_rk45' + key] * 1e3:.2f} ms"))
        print(fmt.format("  the Robotics Toolbox's fdyn", f"{med['fdyn' + key] * 1e3:.1f} ms"))
        lo, hi = out["ratios"]["fdyn_over_armkit_rk45_" + ("1e-9" if key else "1e-6")]
        print(f"  -> {lo:.1f}-{hi:.1f}x")
    print(fmt.format("with Coulomb friction, 1 s: armkit RK45",
                     f"{med['armkit_rk45_friction'] * 1e3:.0f} ms"))  # fmt: skip
    print(fmt.format("  armkit rk4 at 1 ms", f"{med['armkit_rk4_friction'] * 1e3:.1f} ms"))
    if args.fdyn_friction:
        print(fmt.format("  fdyn", f"{out['median_seconds']['fdyn_friction_1s']:.0f} s"))
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2))
    print(f"\nwritten to {RESULTS}")


if __name__ == "__main__":
    main()
