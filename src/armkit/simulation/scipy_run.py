"""scipy's solvers (``"RK45"`` with a Python torque, ``"DOP853"``, ``"RK23"``, ``"Radau"``,
``"BDF"``, ``"LSODA"``) stepped one step at a time, as ``solve_ivp`` steps them: samples from
each step's dense output, events located on it by ``brentq``, so that a run can stop on a
budget, a joint limit or a blow-up and keep what it has. The rate is the kernels' own
(``System.rate``); members run one after the other."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..trajectory import FAILED, Event
from .events import Budget, Limits, Record, Stop, blew_up
from .inputs import Plan
from .progress import Progress
from .runners import PREPARED, Samples
from .sources import System

Array = NDArray[np.float64]


class ScipyRun:
    """The members of a call, one after the other, each by a scipy solver."""

    def __init__(self, system: System, plan: Plan, progress: Progress) -> None:
        self.system, self.plan, self.progress = system, plan, progress
        self.limits = Limits(system, plan)
        self.budget = Budget(plan.deadline)
        self.records = [Record() for _ in range(plan.B)]

    def run(self) -> Samples:
        from .._dispatch import announce

        plan, Y0 = self.plan, self.plan.start
        if "simulate (rates)" not in PREPARED:
            with announce("simulate (rates)"):
                y, lock = Y0[0].copy(), np.zeros(self.system.n)
                self.system.ig.rates_entry(*self.system.quiet_args[:2], 0.0, y, lock,
                                           np.empty_like(y), np.empty(self.system.n))  # fmt: skip
            PREPARED.add("simulate (rates)")
        series = [Member(self, b).run(Y0[b]) for b in range(plan.B)]
        if plan.T_eval is None:  # one run on its own steps
            ts, ys = series[0]
            return Samples(np.array(ts), np.array(ys)[None], np.array([len(ts)]), self.records)
        T = plan.T_eval
        OUT = np.full((plan.B, len(T), self.system.cols.state), np.nan)
        count = np.zeros(plan.B, dtype=np.int64)
        for b, (_, ys) in enumerate(series):
            OUT[b, : len(ys)] = ys
            count[b] = len(ys)
        return Samples(T, OUT, count, self.records)


class Member:
    """One run: the solver, its samples ``ts``, ``ys``, the held joints ``lock``."""

    def __init__(self, runner: ScipyRun, b: int) -> None:
        import scipy.integrate as si

        self.runner, self.b = runner, b
        self.plan, self.limits, self.system = runner.plan, runner.limits, runner.system
        self.record = runner.records[b]
        self.solver_class = getattr(si, self.plan.method)
        self.lock = np.zeros(self.system.n)
        self.ts: list[float] = []
        self.ys: list[Array] = []
        self.i = 0  # the next t_eval sample

    def solver(self, t: float, y: Array) -> Any:
        rate, lock = self.system.rate, self.lock

        def fun(tt: float, yy: Array) -> Array:  # the rate, called at every stage
            return rate(tt, yy, lock)

        return self.solver_class(fun, t, y, self.plan.duration, rtol=self.plan.rtol,
                                 atol=self.plan.atol)  # fmt: skip

    def emit(self, dense: Any, t_end: float, inclusive: bool, y_end: Array) -> None:
        """The samples of t_eval before t_end (and at it, if ``inclusive``)."""
        T = self.plan.T_eval
        if T is None:
            return
        while self.i < len(T) and (T[self.i] < t_end or (inclusive and T[self.i] == t_end)):
            self.ts.append(float(T[self.i]))
            self.ys.append(y_end.copy() if T[self.i] == t_end else dense(T[self.i]))
            self.i += 1

    def own(self, t: float, y: Array) -> None:
        """A sample at the solver's own step (no t_eval)."""
        if self.plan.T_eval is None:
            self.ts.append(float(t))
            self.ys.append(y.copy())

    def run(self, y0: Array) -> tuple[list[float], list[Array]]:
        y = y0.copy()
        self.own(0.0, y)
        self.emit(None, 0.0, True, y)
        try:
            solver = self.solver(0.0, y)
            while solver is not None:
                solver = self.advance(solver)
        except Stop as s:
            self.record.end(s)
        return self.ts, self.ys

    def advance(self, solver: Any) -> Any:
        """One step of the solver, and what it met; the solver to go on with, or None."""
        record, plan = self.record, self.plan
        if record.steps >= plan.max_steps:
            record.out_of_steps(plan.max_steps, solver.t)
            return None
        if self.runner.budget.spent(record, solver.t):
            return None
        message = solver.step()
        record.steps += 1
        if solver.status == "failed":
            record.status, record.message = (
                FAILED,
                f"{plan.method} failed at t = {solver.t:.6g} s: {message}",
            )
            return None
        t_old, t_new, y_new = solver.t_old, solver.t, solver.y
        why = self.limits.blown(y_new)
        if why is not None:
            raise blew_up(t_old, t_new, why)
        event = self.event(solver, t_old, t_new, y_new)
        if event is None:
            self.emit(
                solver.dense_output() if plan.T_eval is not None else None, t_new, True, y_new
            )
            self.own(t_new, y_new)
            if solver.status == "finished":
                return None
            self.runner.progress.update((self.b + t_new / plan.duration) / plan.B)
            return solver
        t_star, y_star, kind, joints = event
        self.emit(solver.dense_output(), t_star, False, y_star)
        if kind == "release":
            for j in joints:
                name = "upper" if self.lock[j] > 0 else "lower"
                self.lock[j] = 0.0
                record.events.append(Event(t_star, int(j) + 1, "released", name, self.b))
            y_next = y_star
        elif plan.joint_limits == "stop":
            y_star = self.limits.stop_at(record, t_star, y_star, joints, self.b)
            if plan.T_eval is None:
                self.own(t_star, y_star)
                record.extra = None  # it is the last of the run's own samples
            return None
        else:
            y_next = self.limits.impact(record, t_star, y_star, self.lock, self.b, joints)
        self.own(t_star, y_next)
        return None if t_star >= plan.duration else self.solver(t_star, y_next)

    def event(self, solver: Any, t_old: float, t_new: float, y_new: Array) -> Any:
        """The first event in the step (a free joint crossing a limit, a held one to let go):
        ``(t, y, "limit" | "release", joints)``, or None."""
        from scipy.optimize import brentq

        lock, limits = self.lock, self.limits
        crossing = limits.outside(y_new, lock)
        letting_go = np.zeros(0, dtype=int)
        if lock.any():
            lam = self.system.stops(t_new, y_new, lock)
            letting_go = np.flatnonzero(lock * lam > 0)
        if not len(crossing) and not len(letting_go):
            return None
        dense = solver.dense_output()
        q = self.system.cols.q
        xtol = 4 * np.finfo(float).eps
        best: Any = None
        for j in crossing:
            _, sign, lim = limits.side(int(j), y_new)

            def g(tt: float, j: int = int(j), sign: float = sign, lim: float = lim) -> float:
                return sign * (lim - dense(tt)[q + j])

            tj = t_new if g(t_old) < 0 else brentq(g, t_old, t_new, xtol=xtol)
            if best is None or tj < best[0]:
                best = (tj, "limit", [int(j)])
        for j in letting_go:

            def f(tt: float, j: int = int(j)) -> float:
                return float(lock[j] * self.system.stops(tt, dense(tt), lock)[j])

            tj = t_old if f(t_old) > 0 else brentq(f, t_old, t_new, xtol=xtol)
            if best is None or tj < best[0]:
                best = (tj, "release", [int(j)])
        t_star, kind, joints = best
        if kind == "limit":  # every joint past its limit at that time
            joints = sorted(set(joints) | set(limits.outside(dense(t_star), lock).tolist()))
        y_star = y_new.copy() if t_star == t_new else dense(t_star)
        return t_star, y_star, kind, np.array(joints)
