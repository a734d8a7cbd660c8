"""The compiled runs of one :func:`armkit.simulate` call, driven from Python in segments:
:class:`FixedRun` (the fixed-step loop, ``integrate.run``) and :class:`CompiledRK45`
(``integrate.adaptive_run``). The kernels stop at whatever needs Python (a joint limit, a
blow-up, a held joint let go, a budget); :class:`CompiledRun` handles it (armkit.
simulation.events), and calls the kernel again. Each segment is sized to take about
``SEGMENT_SECONDS``, so that Ctrl-C, the time budget and the progress bar are looked at
that often; a batch's members go through the batch driver's threads, a Python torque's one
after the other on the calling thread."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import _batch
from .._dispatch import announce
from .._memory import empty
from .._simlayout import (
    RK45_STATE,
    RUN_END,
    Grid,
    Guard,
    LimitMode,
    Status,
    Tolerance,
    plain,
)
from ..trajectory import COMPLETED, FAILED
from .events import Budget, Limits, Record, Stop, blew_up
from .inputs import Plan
from .progress import Progress
from .sources import System

Array = NDArray[np.float64]

SEGMENT_SECONDS = 0.1  # a compiled call's share of a long run (Ctrl-C, budgets, progress)
#: The kernels' uses this process has compiled or loaded (``CompiledRun.run``): a handful of
#: names, so that a later call does not prepare them again (numba holds the code).
PREPARED: set[str] = set()


@dataclass
class Samples:
    """What a run gave: sample times ``T (k,)``, the samples ``OUT (B, k, width)`` (the
    states; a fixed-step run's also qdd, tau, K and P: ``_simlayout.columns``), the real
    samples of each member ``count (B,)`` and how each run went."""

    T: Array
    OUT: Array
    count: NDArray[np.int64]
    records: list[Record]


class CompiledRun:
    """A run in the kernels, segment by segment: budgets, Ctrl-C, progress, and the events
    between segments (a subclass's ``advance`` calls the kernel, ``after`` reads how each
    member's segment ended)."""

    min_segment = 64
    max_growth = math.inf  # how much a segment may grow at once

    def __init__(self, system: System, plan: Plan, progress: Progress) -> None:
        self.system, self.plan, self.progress, self.n = system, plan, progress, system.n
        self.cols = system.cols
        self.limits = Limits(system, plan)
        self.budget = Budget(plan.deadline)
        mode = int(LimitMode[plan.joint_limits.upper()])
        (self.guard,) = plain(Guard(plan.limits, mode, float(plan.max_speed)))
        B = plan.B
        self.records = [Record() for _ in range(B)]
        self.finished = np.zeros(B, dtype=bool)
        self.END = np.zeros(B, dtype=RUN_END)
        self.segment = self.min_segment

    def run(self) -> Samples:
        """Every member to its end; the kernels compiled (or loaded) first, announced."""
        B = self.plan.B
        lanes = B >= self.system.ig.LANES and self.system.compiled
        what = f"simulate ({self.plan.method}{', batch' if lanes else ''})"
        if what not in PREPARED:
            with announce(what):
                self.prepare()
            PREPARED.add(what)
        if B == 1 or not self.system.compiled:  # a Python torque: one member at a time
            self.work(0, B)
        else:  # chunks of one block of lanes each, so that every core has its share
            _batch.run(self.work, B, what="simulate", max_rows=self.system.ig.LANES,
                       progress=self.plan.progress)  # fmt: skip
        return self.samples()

    def work(self, lo: int, hi: int) -> int:
        """Members ``lo:hi`` to their end (the batch driver's work); Ctrl-C in one chunk
        tells the others to stop."""
        try:
            self.segments(lo, hi)
        except KeyboardInterrupt:
            self.budget.cancelled = True
            raise
        return 0

    def segments(self, lo: int, hi: int) -> None:
        while not self.finished[lo:hi].all():
            live = [b for b in range(lo, hi) if not self.finished[b]]
            if any(self.budget.spent(self.records[b], self.time_of(b)) for b in live):
                for b in live:
                    if self.records[b].status == COMPLETED:
                        self.budget.spent(self.records[b], self.time_of(b))
                    self.stop_early(b)
                return
            t0 = time.perf_counter()
            done = self.advance(lo, hi, live)
            spent = time.perf_counter() - t0
            if spent > 0 and done > 0:
                grow = min(SEGMENT_SECONDS / spent, self.max_growth)
                self.segment = int(min(max(self.min_segment, done * grow), 10**7))
            for b in live:
                self.after(b)
            if self.progress.enabled and hi - lo == len(self.finished):
                self.progress.update(self.fraction())

    def sample_prepare(self) -> None:
        """Compile (or load) the kernels a run's events and samples take, on no work."""
        ig, n, m = self.system.ig, self.n, self.cols.state
        y, none = self.plan.start[0].copy(), np.zeros(0)
        ig.sample_rates(*self.system.quiet_args[:2], np.zeros((0, 1)), np.zeros((0, m)),
                        np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n)))  # fmt: skip
        ig.energy_balance(none, none, none, none, none, -1, none, none)
        if self.plan.joint_limits != "ignore":  # events take single steps
            ig.step_entry(*self.system.quiet_args, 0.0, 0.0, y, np.zeros(n), np.empty(m))

    def ended(self, b: int, t0: float, t1: float) -> None:
        """Record how member b's segment ended when that ends the run (not OK, not an event
        handled here): the Python callable's error is raised; the others are its status."""
        end = self.END[b]
        status = int(end["status"])
        try:
            if status == Status.BLOWUP:
                why = (f"joint {int(end['joint']) + 1} (not finite or past "
                       f"max_speed={self.plan.max_speed:g})")  # fmt: skip
                raise blew_up(t0, t1, why + ("; integrate with a smaller dt" if self.fixed else ""))
            if status == Status.TOO_SMALL:
                why = "the state blows up, or the problem is stiff: try 'Radau' or 'LSODA'"
                raise Stop(FAILED, t0, f"RK45 failed at t = {t0:.6g} s: its step fell below the "
                                       f"smallest allowed ({why})")  # fmt: skip
            self.system.check(status, t0, self.Y[b])
        except Stop as s:
            self.records[b].end(s)
        self.finish(b)

    fixed = False
    Y: Array


# -------------------------------------------------------------------------- fixed steps
class FixedRun(CompiledRun):
    """``rk4`` / ``semi-implicit-euler`` on the time grid: the kernel steps, Python handles
    the events."""

    fixed = True

    def __init__(self, system: System, plan: Plan, progress: Progress) -> None:
        super().__init__(system, plan, progress)
        B, duration, h = plan.B, plan.duration, plan.dt / plan.substeps
        steps = max(1, math.ceil(duration / h - 1e-9))
        self.grid = Grid(float(h), float(duration), int(steps), int(plan.substeps))
        (self.grid_args,) = plain(self.grid)
        ks = list(range(0, steps + 1, plan.substeps))
        if ks[-1] != steps:
            ks.append(steps)
        self.sample_steps = np.array(ks)
        self.T = np.where(self.sample_steps >= steps, duration, self.sample_steps * h)
        # a sample's first qdd and its K are NaN until the step that leaves it has given
        # them, and samples no member reaches are never read (count). No pass over the
        # whole array here: the kernels' threads write it, from the start (sample 0) on,
        # and its fresh memory costs them in parallel
        self.OUT = empty((B, len(ks), self.cols.width))
        self.Y = plan.start.copy()
        self.LOCK = np.zeros((B, self.n))
        self.K = np.zeros(B, dtype=np.int64)
        self.count = np.ones(B, dtype=np.int64)

    def time(self, k: int) -> float:
        return self.grid.duration if k >= self.grid.steps else k * self.grid.h

    def time_of(self, b: int) -> float:
        return self.time(int(self.K[b]))

    def kernel(self, members: int) -> object:
        """The loop in lanes for a chunk that fills a block (``run_blocks``), else one member
        at a time: a single run never compiles the lane forms (a cold first call 38 -> 22 s)."""
        ig = self.system.ig
        return ig.run_blocks if members >= ig.LANES else ig.run

    def prepare(self) -> None:
        one = slice(0, 1)
        kernel = self.kernel(self.plan.B if self.system.compiled else 1)
        kernel(*self.system.quiet_args, self.guard, self.grid_args, self.Y[one].copy(),
               self.LOCK[one].copy(), self.K[one].copy(), 0, np.empty((1, 1, self.cols.width)),
               self.END[one].copy())  # fmt: skip
        self.sample_prepare()

    def advance(self, lo: int, hi: int, live: list[int]) -> int:
        base = min(int(self.K[b]) for b in live)
        until = min(self.grid.steps, base + self.segment)
        self.kernel(hi - lo)(*self.system.kernel_args, self.guard, self.grid_args, self.Y[lo:hi],
                             self.LOCK[lo:hi], self.K[lo:hi], until, self.OUT[lo:hi],
                             self.END[lo:hi])  # fmt: skip
        for b in live:
            self.count[b] = max(self.count[b], self.samples_before(int(self.K[b])))
        return until - base

    def samples_before(self, k: int) -> int:
        """Samples stored once the state is at step k."""
        return int(np.searchsorted(self.sample_steps, k, side="right"))

    def sample_index(self, k: int) -> int | None:
        if k % self.grid.stride == 0:
            return k // self.grid.stride
        return len(self.sample_steps) - 1 if k == self.grid.steps else None

    def store(self, b: int, k: int) -> None:
        """The state of member b at step k as its sample, if step k has one."""
        r = self.sample_index(k)
        if r is not None:
            c = self.cols
            self.OUT[b, r, : c.state] = self.Y[b]
            self.OUT[b, r, c.state :] = np.nan  # until a step leaves it
            self.count[b] = r + 1

    def finish(self, b: int) -> None:
        self.finished[b] = True
        self.K[b] = np.iinfo(np.int64).max // 2  # the kernel passes it by

    def stop_early(self, b: int) -> None:
        if int(self.K[b]) == 0:  # the start, which no kernel may have written
            self.store(b, 0)
        self.finish(b)

    def fraction(self) -> float:
        return float(np.mean(np.minimum(self.K, self.grid.steps))) / self.grid.steps

    def after(self, b: int) -> None:
        status, k = int(self.END[b]["status"]), int(self.K[b])
        record = self.records[b]
        record.steps = k
        if status == Status.RELEASED:
            self.limits.released(record, self.time(k), self.Y[b], int(self.END[b]["joint"]), b)
        elif status == Status.LIMIT:
            self.event_step(b, k)
        elif status != Status.OK:
            self.ended(b, self.time(k), self.time(k + 1))
        if not self.finished[b] and int(self.K[b]) >= self.grid.steps:
            self.finish(b)

    def event_step(self, b: int, k: int) -> None:
        """The step from k crossed a limit: through it, with the event handled."""
        try:
            y, stopped, _ = self.limits.cross(self.records[b], b, self.time(k), self.time(k + 1),
                                              self.Y[b].copy(), self.LOCK[b])  # fmt: skip
        except Stop as s:
            self.records[b].end(s)
            self.finish(b)
            return
        if stopped:
            self.finish(b)
            return
        self.Y[b] = y
        self.K[b] = k + 1
        self.store(b, k + 1)

    def samples(self) -> Samples:
        return Samples(self.T, self.OUT, self.count, self.records)


# -------------------------------------------------------------------------- compiled RK45
class CompiledRK45(CompiledRun):
    """scipy's RK45 in the kernel (its algorithm, compiled); Python handles the events."""

    min_segment = 16
    max_growth = 4.0

    def __init__(self, system: System, plan: Plan, progress: Progress) -> None:
        super().__init__(system, plan, progress)
        B, m, T_eval = plan.B, self.cols.state, plan.T_eval
        self.duration = plan.duration
        (self.tol,) = plain(Tolerance(float(plan.duration), float(plan.rtol), float(plan.atol)))
        self.T = np.zeros(0) if T_eval is None else np.ascontiguousarray(T_eval)
        cap = 256 if T_eval is None else len(T_eval)
        # rows past a member's count are never read (the result pads them with NaN)
        self.T_OUT, self.Y_OUT = np.empty((B, cap)), np.empty((B, cap, m))
        self.NEXT = np.zeros(B, dtype=np.int64)
        self.Y = plan.start.copy()
        if T_eval is None or T_eval[0] == 0.0:
            self.T_OUT[:, 0], self.Y_OUT[:, 0] = 0.0, self.Y
            self.NEXT[:] = 1
        self.LOCK = np.zeros((B, self.n))
        self.STATE = np.zeros(B, dtype=RK45_STATE)
        self.FS = np.zeros((B, m))
        self.segment = 32

    def time_of(self, b: int) -> float:
        return float(self.STATE[b]["t"])

    def finish(self, b: int) -> None:
        self.finished[b] = True
        self.STATE[b]["t"] = np.inf  # the kernel passes it by

    stop_early = finish

    def fraction(self) -> float:
        return float(np.mean(np.minimum(self.STATE["t"], self.duration) / self.duration))

    def kernel_call(self, rows: slice, budget: int) -> None:
        self.system.ig.adaptive_run(*self.system.kernel_args, self.guard, self.tol, self.T,
                                    self.Y[rows], self.LOCK[rows], self.STATE[rows],
                                    self.FS[rows], self.NEXT[rows], budget, self.T_OUT[rows],
                                    self.Y_OUT[rows], self.END[rows])  # fmt: skip

    def prepare(self) -> None:
        one = [a[:1].copy() for a in (self.Y, self.LOCK, self.STATE, self.FS, self.NEXT)]
        self.system.ig.adaptive_run(*self.system.quiet_args, self.guard, self.tol, self.T, *one,
                                    0, self.T_OUT[:1].copy(), self.Y_OUT[:1].copy(),
                                    self.END[:1].copy())  # fmt: skip
        self.sample_prepare()

    def advance(self, lo: int, hi: int, live: list[int]) -> int:
        left = min(self.plan.max_steps - int(self.STATE[b]["steps"]) for b in live)
        budget = max(1, min(self.segment, left))
        self.kernel_call(slice(lo, hi), budget)
        return budget

    def after(self, b: int) -> None:
        status = int(self.END[b]["status"])
        record = self.records[b]
        record.steps = int(self.STATE[b]["steps"])
        t = float(self.STATE[b]["t"])
        if status == Status.OK:
            if t >= self.duration:
                self.finish(b)
            elif record.steps >= self.plan.max_steps:
                record.out_of_steps(self.plan.max_steps, t)
                self.finish(b)
        elif status == Status.RELEASED:
            self.limits.released(record, t, self.Y[b], int(self.END[b]["joint"]), b)
        elif status == Status.FULL:  # one run on its own steps: more room
            self.grow()
        elif status == Status.LIMIT:
            self.event_step(b, t, float(self.STATE[b]["t_end"]))
        else:
            self.ended(b, t, float(self.STATE[b]["t_end"]))

    def event_step(self, b: int, t: float, t1: float) -> None:
        """The step from t to t1 crossed a limit: handled here, the samples within the step
        filled from the states known in it."""
        record = self.records[b]
        try:
            y, stopped, anchors = self.limits.cross(record, b, t, t1, self.Y[b].copy(),
                                                    self.LOCK[b])  # fmt: skip
        except Stop as s:
            record.end(s)
            self.finish(b)
            return
        self.fill(b, record.extra[0] if stopped else t1, not stopped, anchors)
        if stopped:
            if self.T.size == 0:
                self.put(b, *record.extra)
                record.extra = None
            self.finish(b)
            return
        if self.T.size == 0:
            self.put(b, t1, y)
        self.Y[b], self.STATE[b]["t"], self.STATE[b]["h"] = y, t1, 0.0
        if t1 >= self.duration:
            self.finish(b)

    def grow(self) -> None:
        """Twice the room for samples (a run on its own steps)."""
        self.T_OUT = np.concatenate([self.T_OUT, np.empty_like(self.T_OUT)], axis=1)
        self.Y_OUT = np.concatenate([self.Y_OUT, np.empty_like(self.Y_OUT)], axis=1)

    def put(self, b: int, t: float, y: Array) -> None:
        r = int(self.NEXT[b])
        if r >= self.T_OUT.shape[1]:
            self.grow()
        self.T_OUT[b, r], self.Y_OUT[b, r] = t, y
        self.NEXT[b] = r + 1

    def fill(self, b: int, end: float, inclusive: bool, anchors: list) -> None:
        """The samples of T up to ``end``, each a step from the last known state before it."""
        T = self.T
        while self.NEXT[b] < len(T):
            ti = float(T[self.NEXT[b]])
            if ti > end or (ti == end and not inclusive):
                break
            t_a, y_a, lock_a = [a for a in anchors if a[0] <= ti][-1]
            y = y_a if ti == t_a else self.system.step(t_a, ti - t_a, y_a, lock_a)
            self.T_OUT[b, self.NEXT[b]], self.Y_OUT[b, self.NEXT[b]] = ti, y
            self.NEXT[b] += 1

    def samples(self) -> Samples:
        count = self.NEXT.copy()
        T = self.T_OUT[0, : count[0]] if self.T.size == 0 else self.T
        return Samples(T, np.ascontiguousarray(self.Y_OUT[:, : len(T)]), count, self.records)
