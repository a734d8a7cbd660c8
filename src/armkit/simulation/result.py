"""A run's samples made into a :class:`~armkit.trajectory.Trajectory`: qdd, tau, K and P
where the kernels did not give them, the energy balance, the message, and the warning of a
run that ended before its duration."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..trajectory import (
    COMPLETED,
    LIMIT_STOP,
    EnergyBalance,
    SimulationWarning,
    StoppedEarlyWarning,
    Trajectory,
)
from .events import Record
from .inputs import Plan
from .runners import Samples
from .sources import System

Array = NDArray[np.float64]


def trajectory(system: System, plan: Plan, samples: Samples, elapsed: float) -> Trajectory:
    """The Trajectory of a call (and its warning, if a run ended early)."""
    T, OUT, count = with_final_sample(plan, samples)
    rows = Rows(OUT, count)
    c, n = system.cols, system.n
    Y = rows.flat[:, : c.state]
    QDD, TAU = rates_at_samples(system, T, rows, locks(samples.records, T, rows, n))
    records = samples.records
    E, W, Wf, balance = energy(system, plan, rows, Y, records)
    message = summary(plan, records)
    events = sorted((e for r in records for e in r.events), key=lambda e: (e.t, e.member))
    warn(plan, records, message)
    full = rows.full if plan.batch else (lambda v, w: rows.full(v, w)[0])
    return Trajectory(
        t=np.asarray(T, dtype=float), q=full(Y[:, c.q : c.q + n], n),
        qd=full(Y[:, c.qd : c.qd + n], n), qdd=full(QDD, n), tau=full(TAU, n),
        energy=full(E, None), work=full(W, None), dissipated=full(Wf, None),
        energy_balance=balance(full), status=tuple(r.status for r in records), message=message,
        count=count.astype(np.int64), events=tuple(events), method=plan.method, dt=plan.dt,
        rtol=plan.rtol, atol=plan.atol, joint_limits=plan.joint_limits,
        duration=plan.duration, steps=int(sum(r.steps for r in records)), elapsed=elapsed,
        robot=plan.robot,
    )  # fmt: skip


def with_final_sample(plan: Plan, samples: Samples) -> tuple[Array, Array, NDArray[np.int64]]:
    """``(T, OUT, count)``; a single run that stopped between two samples has the stop as
    its last sample, and has no rows past its count."""
    T, OUT, count = samples.T, samples.OUT, samples.count
    if plan.batch:
        return T, OUT, count
    k = int(count[0])
    extra = samples.records[0].extra
    if extra is not None:
        t_x, y_x = extra
        row = np.full((1, 1, OUT.shape[2]), np.nan)
        row[0, 0, : len(y_x)] = y_x
        T, OUT, k = np.append(T[:k], t_x), np.concatenate([OUT[:, :k], row], axis=1), k + 1
    return T[:k], OUT[:, :k], np.array([k])


class Rows:
    """The real samples of ``OUT (B, k, width)`` as rows ``flat (N, width)``: a view of OUT
    when every run has every sample, else a copy of the real ones."""

    def __init__(self, OUT: Array, count: NDArray[np.int64]) -> None:
        self.B, self.k, width = OUT.shape
        self.valid = np.arange(self.k)[None, :] < count[:, None]  # (B, k)
        self.whole = bool(self.valid.all())
        self.flat = OUT.reshape(self.B * self.k, width) if self.whole else OUT[self.valid]
        self.index = None if self.whole else np.argwhere(self.valid)  # (run, sample) per row

    def __len__(self) -> int:
        return len(self.flat)

    def run_and_sample(self, i: Array) -> tuple[Array, Array]:
        if self.whole:
            return i // self.k, i % self.k
        return self.index[i, 0], self.index[i, 1]

    def full(self, values: Array, width: int | None) -> Array:
        """Per-row values as ``(B, k)`` or ``(B, k, width)``, NaN past each run's count."""
        shape = (self.B, self.k) if width is None else (self.B, self.k, width)
        if self.whole:
            return values.reshape(shape)
        out = np.full(shape, np.nan)
        out[self.valid] = values
        return out


def locks(records: list[Record], T: Array, rows: Rows, n: int) -> Array | None:
    """The held joints (+1 upper, -1 lower) at each row, when some run has events."""
    LOCK = None
    for b, record in enumerate(records):
        if not record.events:
            continue
        LOCK = np.zeros((len(rows), n)) if LOCK is None else LOCK
        sel = np.flatnonzero(rows.run_and_sample(np.arange(len(rows)))[0] == b)
        times = T[rows.run_and_sample(sel)[1]]
        for e in sorted(record.events, key=lambda e: e.t):
            sign = 1.0 if e.side == "upper" else -1.0
            if e.what == "held":
                LOCK[sel[times >= e.t], e.joint - 1] = sign
            elif e.what == "released":
                LOCK[sel[times > e.t], e.joint - 1] = 0.0
    return LOCK


def rates_at_samples(
    system: System, T: Array, rows: Rows, LOCK: Array | None
) -> tuple[Array, Array]:
    """qdd and tau at each row: the kernel's, where it gave them, else computed here."""
    c, n, flat = system.cols, system.n, rows.flat
    if flat.shape[1] == c.width:
        QDD, TAU = flat[:, c.qdd : c.qdd + n], flat[:, c.tau : c.tau + n]
        todo = np.flatnonzero(np.isnan(QDD[:, 0]))  # the kernel writes a row whole, or not
    else:
        QDD, TAU = np.empty((len(rows), n)), np.empty((len(rows), n))
        todo = np.arange(len(rows))
    if len(todo):
        held = np.zeros((len(todo), n)) if LOCK is None else LOCK[todo]
        Y = flat[todo, : c.state]
        QDD[todo], TAU[todo] = system.sample(T[rows.run_and_sample(todo)[1]], Y, held)
    return QDD, TAU


def energy(system: System, plan: Plan, rows: Rows, Y: Array,
           records: list[Record]) -> tuple[Any, ...]:  # fmt: skip
    """``(E, W, W_f, balance)``: K + P, the work and the friction loss at each row, and a
    function of ``full`` that makes the EnergyBalance."""
    from ..dynamics import kinetic_energy, potential_energy

    c, n, flat = system.cols, system.n, rows.flat
    if flat.shape[1] == c.width:  # the kernel gave K and P at its samples; the others here
        K, P = flat[:, c.kinetic], flat[:, c.potential]
        rest = np.flatnonzero(np.isnan(K))
    else:
        K, P = np.empty(len(rows)), np.empty(len(rows))
        rest = np.arange(len(rows))
    if len(rest):
        q, qd = Y[rest, c.q : c.q + n], Y[rest, c.qd : c.qd + n]
        K[rest] = kinetic_energy(system.robot, q, qd, armature=system.armature)
        P[rest] = potential_energy(system.robot, q)
    E0 = start_energy(system, plan, rows, Y, K + P)
    W, Wf = Y[:, c.work], Y[:, c.dissipated]
    E, resid = np.empty(len(K)), np.empty(len(K))
    runs = rows.k if rows.whole else -1
    drift, moved, peak = system.ig.energy_balance(
        K, P, W, Wf, E0 if rows.whole else E0[rows.index[:, 0]], runs, E, resid
    )
    scale = max(1e-9 * max(1.0, peak), moved)
    held = any(e.what == "held" for r in records for e in r.events)
    passive = system.passive and not system.rubbing and not held
    relative = drift / scale

    def balance(full: Any) -> EnergyBalance:
        return EnergyBalance(passive, full(resid, None), drift, scale, relative,
                             float(plan.energy_tol), relative <= plan.energy_tol)  # fmt: skip

    return E, W, Wf, balance


def start_energy(system: System, plan: Plan, rows: Rows, Y: Array, E: Array) -> Array:
    """K + P at each run's start ``(B,)``: its first row's when that is the start."""
    from ..dynamics import kinetic_energy, potential_energy

    c, n = system.cols, system.n
    Y0 = plan.start
    first = np.arange(rows.B) * rows.k if rows.whole else np.flatnonzero(rows.index[:, 1] == 0)
    if len(first) == rows.B and np.array_equal(Y[first], Y0):
        return E[first]
    q0, qd0 = Y0[:, c.q : c.q + n], Y0[:, c.qd : c.qd + n]
    K0 = kinetic_energy(system.robot, q0, qd0, armature=system.armature)
    return K0 + potential_energy(system.robot, q0)


def summary(plan: Plan, records: list[Record]) -> str:
    """The call's message."""
    B = plan.B
    if all(r.status == COMPLETED for r in records):
        return f"completed: {plan.duration:g} s" + (f" for all {B} runs" if plan.batch else "")
    if plan.batch:
        bad = [(b, r) for b, r in enumerate(records) if r.status != COMPLETED]
        return f"{len(bad)} of {B} runs stopped early; first [{bad[0][0]}]: {bad[0][1].message}"
    return records[0].message or records[0].status


def warn(plan: Plan, records: list[Record], message: str) -> None:
    """One warning for a call where a run ended before its duration: a SimulationWarning
    when one failed (a blow-up, a singular D, a budget), else a StoppedEarlyWarning for
    joint limits it was asked to stop at."""
    if any(r.status not in (COMPLETED, LIMIT_STOP) for r in records):
        warnings.warn(f"armkit.simulate: {message}", SimulationWarning, stacklevel=4)
    elif any(r.status == LIMIT_STOP for r in records):
        text = (f"{message}, before the duration of {plan.duration:g} s; joint_limits='clamp' "
                "holds a joint at its limit and goes on, 'ignore' runs through it")  # fmt: skip
        warnings.warn(f"armkit.simulate: {text}", StoppedEarlyWarning, stacklevel=4)
