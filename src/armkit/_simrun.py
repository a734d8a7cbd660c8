"""How :func:`armkit.simulate` runs: the compiled pieces of one call (the plant and the torque
source as armkit._kernels.integrate takes them, :class:`Simulation`) and the Python around
the kernels (:class:`Runner`): joint-limit events located and handled, impacts, blow-ups,
budgets, progress and Ctrl-C, for the fixed-step methods (:class:`FixedRun`), the compiled
RK45 (:class:`CompiledRK45`) and scipy's solvers stepped as solve_ivp steps them
(:class:`AdaptiveRun`)."""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._dispatch import call, kernels
from ._inputs import as_float_array, check_robot, require_masses
from ._memory import empty
from ._packed import with_changes
from .controllers import Controller
from .errors import InputError, brief
from .model import Robot
from .trajectory import (
    BLEW_UP,
    COMPLETED,
    FAILED,
    LIMIT_STOP,
    SINGULAR,
    STEP_BUDGET,
    TIME_BUDGET,
    Event,
)

Array = NDArray[np.float64]

PROGRESS_AFTER = 2.0  # seconds of expected run time before a progress bar shows
SEGMENT_SECONDS = 0.1  # a compiled call's share of a long run (Ctrl-C, budgets, progress)


# ------------------------------------------------------------------------- the simulation
class Stop(Exception):
    def __init__(self, status: str, t: float, message: str) -> None:
        super().__init__(message)
        self.status, self.t, self.message = status, t, message


def number(x: Any, name: str, positive: bool = True, allow_zero: bool = False) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a number; got {brief(x)}")
    v = float(x)
    if not math.isfinite(v) or (positive and (v < 0 or (v == 0 and not allow_zero))):
        want = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise InputError(f"{name} must be {want}; got {brief(x)}")
    return v


def per_joint(x: Any, n: int, name: str, minimum: float = 0.0) -> Array:
    arr = as_float_array(x, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise InputError(
            f"{name} must be a number or {n} numbers (one per joint); got shape {arr.shape}"
        )
    if np.isnan(arr).any() or (arr < minimum).any() or np.isneginf(arr).any():
        raise InputError(f"{name} must be numbers >= {minimum:g}; got {arr.tolist()}")
    return np.ascontiguousarray(arr)


def sample_pairs(x: Any, n: int, name: str, what: str) -> tuple[Array, Array] | None:
    """``(t_i (m,), v_i (m, n))`` if x is a pair of sample arrays, else None."""
    if not isinstance(x, (tuple, list)) or len(x) != 2:
        return None
    try:
        ts, vs = np.asarray(x[0], dtype=float), np.asarray(x[1], dtype=float)
    except (TypeError, ValueError):
        return None
    if ts.ndim != 1 or vs.ndim != 2:
        return None
    if vs.shape != (ts.shape[0], n) or ts.shape[0] < 1:
        raise InputError(
            f"{name} samples (t_i, {what}_i) must have shapes (m,) and (m, {n}); got {ts.shape} "
            f"and {vs.shape}"
        )
    if not (np.isfinite(ts).all() and np.isfinite(vs).all()):
        raise InputError(f"{name} samples must be finite")
    if np.any(np.diff(ts) < 0):
        raise InputError(f"{name} sample times t_i must not decrease")
    return np.ascontiguousarray(ts), np.ascontiguousarray(vs)


def tau_limits(x: Any, robot: Robot) -> Array:
    n = robot.n
    if x is None:
        return np.full(n, np.inf)
    if isinstance(x, str):
        if x != "robot":
            raise InputError(f"tau_max must be a number, {n} numbers or 'robot'; got {brief(x)}")
        return np.array([lk.tau_max if lk.tau_max else np.inf for lk in robot.links], dtype=float)
    arr = per_joint(x, n, "tau_max")
    if (arr <= 0).any():
        raise InputError(f"tau_max must be > 0; got {arr.tolist()}")
    return arr


class Simulation:
    """One call's compiled pieces (the plant and the torque source as the integrate
    kernels take them) and the Python around them: events, samples, budgets."""

    @classmethod
    def build(cls, robot, q0, qd0, duration, tau, method, dt, **kw) -> Simulation:
        self = cls()
        self.robot, self.n = robot, robot.n
        self.method = method
        self.friction, self.armature = kw.get("friction", True), kw.get("armature", True)
        self.speed = kw.get("coulomb_speed", 1e-2)
        self.ig = integrate_kernels()
        packed = with_changes(robot.packed, friction=False, armature=self.armature)
        self.model = packed
        fr = np.zeros((2, self.n))
        if self.friction:
            fr[0] = [lk.viscous for lk in robot.links]
            fr[1] = [lk.coulomb for lk in robot.links]
        self.rubbing = bool(np.any(fr))
        self.plant = (packed, fr, float(self.speed), self.rubbing)
        ig = self.ig
        self.code = {"semi-implicit-euler": ig.SEMI_IMPLICIT_EULER, "RK45": ig.DORMAND_PRINCE}.get(
            method, ig.RK4
        )
        self.tab = tableau(method == "RK45")
        self._lam = np.zeros(self.n)
        self._source(tau)
        return self

    # ---------------------------------------------------------------- the torque source
    def _source(self, tau: Any) -> None:
        n, robot = self.n, self.robot
        self.user: Callable[..., Any] | None = None  # a Python torque or target
        self.target_fn: Callable[..., Any] | None = None
        kind = 0
        times, values = np.zeros(1), np.zeros((1, n))
        gains = np.zeros((2, n))
        knots, coef = np.array([0.0, np.inf]), np.zeros((1, 4, n))
        tau_max = np.full(n, np.inf)
        cmodel, cfric = self.model, self.plant[1]
        self.passive = tau is None
        if isinstance(tau, Controller):
            kind = tau.kind
            gains[0] = per_joint(tau.kp, n, f"{type(tau).__name__} kp")
            gains[1] = per_joint(tau.kd, n, f"{type(tau).__name__} kd")
            tau_max = tau_limits(tau.tau_max, robot)
            if tau.robot is not None:
                check_robot(tau.robot)
                if tau.robot.n != n:
                    raise InputError(
                        f"the controller's robot {brief(tau.robot.name)} has {tau.robot.n} joints; "
                        f"the robot simulated has {n}"
                    )
                require_masses(tau.robot, "the controller's model")
                cmodel = with_changes(tau.robot.packed, friction=False, armature=self.armature)
                cfric = np.zeros((2, n))
                if self.friction:
                    cfric[0] = [lk.viscous for lk in tau.robot.links]
                    cfric[1] = [lk.coulomb for lk in tau.robot.links]
            knots, coef = self._target(tau.target)
        elif callable(tau):
            self.user = tau
        elif tau is not None:
            pairs = sample_pairs(tau, n, "tau", "tau")
            if pairs is not None:
                times, values = pairs
            else:
                arr = as_float_array(tau, "tau")
                if arr.shape != (n,):
                    raise InputError(
                        f"tau must be None, {n} numbers (a constant torque), samples (t_i, "
                        f"tau_i), a callable tau(t, q, qd) or a controller; got shape {arr.shape}"
                    )
                if not np.isfinite(arr).all():
                    raise InputError(f"tau must be finite; got {arr.tolist()}")
                values = arr[None].copy()
        self.src = (kind, times, values, gains, knots, coef, tau_max, cmodel, cfric)

    def _target(self, target: Any) -> tuple[Array, Array]:
        n = self.n
        if target is None:
            raise InputError(
                "the controller needs a target: a set point q_d, samples (t_i, q_i) or a callable"
            )
        if callable(target):
            self.target_fn = target
            return np.array([0.0, np.inf]), np.zeros((1, 4, n))
        pairs = sample_pairs(target, n, "target", "q")
        if pairs is None:
            arr = as_float_array(target, "target")
            if arr.shape != (n,) or not np.isfinite(arr).all():
                raise InputError(
                    f"target must be a set point of {n} finite numbers, samples (t_i, q_i) or a "
                    f"callable; got {arr.tolist() if arr.size < 20 else arr.shape}"
                )
            coef = np.zeros((1, 4, n))
            coef[0, 0] = arr
            return np.array([0.0, np.inf]), coef
        ts, qs = pairs
        if len(ts) < 2 or np.any(np.diff(ts) <= 0):
            raise InputError("target samples need two or more strictly increasing times t_i")
        from scipy.interpolate import CubicSpline

        c = CubicSpline(ts, qs, axis=0).c  # (4, m - 1, n), highest power first
        return ts, np.ascontiguousarray(np.transpose(c[::-1], (1, 0, 2)))

    @property
    def compiled(self) -> bool:
        """Every torque comes from compiled code (no Python callable)."""
        return self.user is None and self.target_fn is None

    def _python_source(self, t: float, q: Array, qd: Array) -> None:
        """Put the Python callable's torque (or target) for (t, q, qd) into the source."""
        n = self.n
        if self.user is not None:
            try:
                out = self.user(t, q.copy(), qd.copy())
            except (KeyboardInterrupt, InputError):
                raise
            except Exception as e:
                raise InputError(
                    f"tau(t, q, qd) raised {type(e).__name__}: {e} at t = {t:.6g} s"
                ) from e
            arr = callable_result(out, n, "tau(t, q, qd)", t)
            self.src[2][0] = arr
            return
        try:
            out = self.target_fn(t)  # type: ignore[misc]
        except (KeyboardInterrupt, InputError):
            raise
        except Exception as e:
            raise InputError(f"target(t) raised {type(e).__name__}: {e} at t = {t:.6g} s") from e
        if isinstance(out, tuple) and len(out) == 3:
            parts = [callable_result(p, n, "target(t)", t) for p in out]
        else:
            parts = [callable_result(out, n, "target(t)", t), np.zeros(n), np.zeros(n)]
        knots, coef = self.src[4], self.src[5]
        knots[0] = t
        coef[0, 0], coef[0, 1], coef[0, 2] = parts[0], parts[1], 0.5 * parts[2]

    # --------------------------------------------------------------------- the rates
    def rate(self, t: float, y: Array, lock: Array) -> Array:
        """``dy`` at (t, y) (Python callables called here); raises Stop if D is singular."""
        if not self.compiled:
            self._python_source(t, y[: self.n], y[self.n : 2 * self.n])
        dy = np.empty_like(y)
        status = self.ig.rates_entry(self.plant, self.src, float(t), y, lock, dy, self._lam)
        if status != 0:
            raise Stop(SINGULAR, t, singular_message(t, y[: self.n]))
        return dy

    def step(self, t: float, h: float, y: Array, lock: Array) -> Array:
        """One step of the fixed-step method from (t, y)."""
        ig = self.ig
        if self.compiled:
            out = np.empty_like(y)
            status = ig.step_entry(
                self.plant, self.src, self.code, self.tab, float(t), float(h), y, lock, out
            )
            if status != 0:
                raise Stop(SINGULAR, t, singular_message(t, y[: self.n]))
            return out
        n = self.n
        if self.code == ig.SEMI_IMPLICIT_EULER:
            k = self.rate(t, y, lock)
            out = y + h * k
            out[:n] = y[:n] + h * out[n : 2 * n]
            return out
        k1 = self.rate(t, y, lock)
        k2 = self.rate(t + 0.5 * h, y + 0.5 * h * k1, lock)
        k3 = self.rate(t + 0.5 * h, y + 0.5 * h * k2, lock)
        k4 = self.rate(t + h, y + h * k3, lock)
        return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def stops(self, t: float, y: Array, lock: Array) -> Array:
        """The torques the stops of the held joints supply at (t, y) (``lam``)."""
        self.rate(t, y, lock)
        return self._lam.copy()

    def sample(self, T: Array, Y: Array, LOCK: Array) -> tuple[Array, Array]:
        """``(qdd, tau)`` at samples ``T (N,)``, ``Y (N, m)``, ``LOCK (N, n)``."""
        N, n = len(T), self.n
        QDD, TAU = np.empty((N, n)), np.empty((N, n))
        T2 = np.ascontiguousarray(np.asarray(T, dtype=float).reshape(N, 1))
        Y, LOCK = np.ascontiguousarray(Y), np.ascontiguousarray(LOCK, dtype=float)
        if self.compiled:
            call("simulate", self.ig.sample_rates, N, self.plant, self.src, T2, Y, LOCK, QDD, TAU)
            return QDD, TAU
        for i in range(N):
            self._python_source(float(T[i]), Y[i, :n], Y[i, n : 2 * n])
            self.ig.sample_rates(self.plant, self.src, T2[i : i + 1], Y[i : i + 1],
                                 LOCK[i : i + 1], QDD[i : i + 1], TAU[i : i + 1])  # fmt: skip
        return QDD, TAU

    _lam: Array


def callable_result(out: Any, n: int, what: str, t: float) -> Array:
    try:
        arr = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{what} returned {brief(out)} at t = {t:.6g} s; expected {n} numbers"
        ) from None
    if arr.shape != (n,):
        raise InputError(f"{what} returned shape {arr.shape} at t = {t:.6g} s; expected ({n},)")
    if not np.isfinite(arr).all():
        j = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InputError(f"{what} returned a non-finite value at t = {t:.6g} s ([{j}] = {arr[j]})")
    return arr


def singular_message(t: float, q: Array) -> str:
    return (
        f"D(q) is not positive definite at t = {t:.6g} s (q = {np.round(q, 6).tolist()}): a joint "
        "moves no inertia there; the run stops"
    )


_IG: Any = None
_TABLEAU: Any = None


def tableau(rk45: bool) -> tuple[Array, ...]:
    """scipy's RK45 (Dormand-Prince) coefficients ``(A, B, C, E, P)`` for the compiled RK45;
    arrays of the same kinds, unused, for the other methods (scipy is imported only for
    RK45)."""
    global _TABLEAU
    if not rk45:
        return (np.zeros((6, 5)), np.zeros(6), np.zeros(6), np.zeros(7), np.zeros((7, 4)))
    if _TABLEAU is None:
        from scipy.integrate import RK45

        coefficients = (RK45.A, RK45.B, RK45.C, RK45.E, RK45.P)
        _TABLEAU = tuple(np.ascontiguousarray(a, dtype=float) for a in coefficients)
    return _TABLEAU


def integrate_kernels() -> Any:
    global _IG
    if _IG is None:
        kernels()  # numba, and the kernels this one calls
        from ._kernels import integrate

        _IG = integrate
    return _IG


# ------------------------------------------------------------------------------- a run
class Member:
    """What one run (one member of a batch) produced: its samples and how it ended."""

    def __init__(self) -> None:
        self.status = COMPLETED
        self.message = ""
        self.steps = 0
        self.extra: tuple[float, Array] | None = None  # a final sample off the grid
        self.events: list[Event] = []


class Progress:
    """A tqdm bar on a terminal's stderr for a run expected to take more than PROGRESS_AFTER
    seconds, judged from the pace after its first report (the first may include compiling
    the kernels)."""

    def __init__(self, enabled: bool, what: str) -> None:
        tty = sys.stderr is not None and sys.stderr.isatty()  # as the batch driver: a terminal
        self.enabled, self.what = enabled and tty, what
        self.first: tuple[float, float] | None = None
        self.bar: Any = None
        self.lock = threading.Lock()

    def update(self, fraction: float) -> None:
        if not self.enabled:
            return
        with self.lock:
            now = time.perf_counter()
            if self.first is None:
                self.first = (now, fraction)
                return
            if self.bar is None:
                t1, f1 = self.first
                if now - t1 < 0.2 or fraction <= f1:
                    return
                if (now - t1) / (fraction - f1) * (1 - fraction) < PROGRESS_AFTER:
                    return
                try:
                    from tqdm import tqdm
                except ImportError:  # pragma: no cover - tqdm is a dependency
                    self.enabled = False
                    return
                form = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}"
                self.bar = tqdm(total=100, desc=f"armkit {self.what}", leave=False, bar_format=form)
            self.bar.n = min(100.0, round(100 * fraction, 1))
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class Runner:
    """The Python around the kernels: limits and events, budgets, progress, Ctrl-C."""

    def __init__(self, sim: Simulation, limits: Array, mode: str, max_speed: float,
                 max_steps: int, deadline: float, progress: Progress) -> None:  # fmt: skip
        self.sim, self.n = sim, sim.n
        self.limits = np.ascontiguousarray(limits)
        self.mode = mode
        self.mode_code = {"ignore": 0, "stop": 1, "clamp": 2}[mode]
        self.max_speed, self.max_steps, self.deadline = max_speed, max_steps, deadline
        self.progress = progress
        self.cancel = threading.Event()

    # ------------------------------------------------------------------ state checks
    def outside(self, y: Array, lock: Array) -> Array:
        """The free joints past a limit in state y (indices)."""
        if self.mode == "ignore":
            return np.zeros(0, dtype=int)
        q = y[: self.n]
        bad = (lock == 0) & ((q < self.limits[:, 0]) | (q > self.limits[:, 1]))
        return np.flatnonzero(bad)

    def blown(self, y: Array) -> str | None:
        n = self.n
        if not np.isfinite(y[: 2 * n]).all():
            return "the state is no longer finite"
        fast = np.abs(y[n : 2 * n])
        if fast.max() > self.max_speed:
            j = int(np.argmax(fast))
            speed = f"{y[n + j]:.3g} (rad/s or m/s)"
            return f"joint {j + 1} moves at {speed}, past max_speed={self.max_speed:g}"
        return None

    def side(self, j: int, y: Array) -> tuple[str, float, float]:
        """``(name, sign, limit)`` of the limit joint j is at or past."""
        upper = y[j] > 0.5 * (self.limits[j, 0] + self.limits[j, 1])
        return ("upper", 1.0, self.limits[j, 1]) if upper else ("lower", -1.0, self.limits[j, 0])

    # ------------------------------------------------------------------ impacts
    def stop_at_limits(self, res: Any, t: float, y: Array, joints: Array, member: int) -> Array:
        """``joint_limits="stop"``: the state with ``joints`` put on the limits they reached,
        recorded in ``res`` (events, status, message, the final sample) as the run's end."""
        y = y.copy()
        for j in joints:
            name, _, lim = self.side(int(j), y)
            y[j] = lim
            res.events.append(Event(t, int(j) + 1, "stopped", name, member))
        res.status = LIMIT_STOP
        names = ", ".join(
            f"joint {e.joint} at its {e.side} limit" for e in res.events[-len(joints) :]
        )
        res.message = f"stopped at t = {t:.6g} s: {names} (joint_limits='stop')"
        res.extra = (t, y)
        return y

    def impact(self, t: float, y: Array, lock: Array, member: int, joints: Array) -> Array:
        """Hold ``joints`` at the limits they reached: an inelastic impact, the impulse on the
        held joints that brings their speeds to zero (``qd+ = qd- + D^-1 E L``), its energy
        added to what was dissipated; returns the new state (lock updated)."""
        n = self.n
        y = y.copy()
        for j in joints:
            name, sign, lim = self.side(int(j), y)
            y[j] = lim
            lock[j] = sign
        held = np.flatnonzero(lock != 0)
        dyn = kernels().dynamics
        D = np.empty((1, n, n))
        dyn.mass_matrix(self.sim.model, np.ascontiguousarray(y[None, :n]), D)
        D = D[0]
        qd = y[n : 2 * n].copy()
        K_before = 0.5 * qd @ D @ qd
        Dinv_E = np.linalg.solve(D, np.eye(n)[:, held])  # (n, h)
        impulse = np.linalg.solve(Dinv_E[held], -qd[held])
        qd_after = qd + Dinv_E @ impulse
        qd_after[held] = 0.0
        loss = max(0.0, float(K_before - 0.5 * qd_after @ D @ qd_after))
        y[n : 2 * n] = qd_after
        y[2 * n + 1] += loss
        for j in joints:
            name, _, _ = self.side(int(j), y)
            self.record(member).append(
                Event(t, int(j) + 1, "held", name, member, loss / len(joints))
            )
        return y

    def record(self, member: int) -> list[Event]:
        return self.results[member].events

    results: list[Member]

    # ------------------------------------------------------------------ a step, with events
    def cross(
        self, member: int, t_a: float, t_b: float, y: Array, lock: Array
    ) -> tuple[Array, bool]:
        """Advance from t_a to t_b when the step crossed a limit: locate the crossing by
        bisection on the step's length, then stop there or hold the joint and go on.
        Returns ``(state at t_b or where it stopped, stopped)``."""
        sim, res = self.sim, self.results[member]
        self.anchors = [(t_a, y.copy(), lock.copy())]  # known states, for samples within
        for _ in range(4 * self.n + 4):
            y_b = sim.step(t_a, t_b - t_a, y, lock)
            why = self.blown(y_b)
            if why is not None:
                raise Stop(BLEW_UP, t_a, f"blew up between t = {t_a:.6g} and {t_b:.6g} s: {why}")
            if not len(self.outside(y_b, lock)):
                return y_b, False
            lo, hi, y_hi = 0.0, t_b - t_a, y_b
            for _ in range(200):
                if hi - lo <= 4e-16 * max(1.0, abs(t_a) + hi):
                    break
                mid = 0.5 * (lo + hi)
                y_m = sim.step(t_a, mid, y, lock)
                if len(self.outside(y_m, lock)):
                    hi, y_hi = mid, y_m
                else:
                    lo = mid
            t_star = t_a + hi
            joints = self.outside(y_hi, lock)
            if self.mode == "stop":
                return self.stop_at_limits(res, t_star, y_hi, joints, member), True
            y = self.impact(t_star, y_hi, lock, member, joints)
            t_a = t_star
            self.anchors.append((t_a, y.copy(), lock.copy()))
        raise Stop(
            FAILED,
            t_a,
            f"more than {4 * self.n + 4} joint-limit events in one step at t = {t_a:.6g} s",
        )

    def release(self, member: int, t: float, y: Array, lock: Array) -> None:
        """Let go of the held joints whose stops would have to pull (Python steps)."""
        if not lock.any():
            return
        lam = self.sim.stops(t, y, lock)
        for j in np.flatnonzero(lock * lam > 0):
            name = "upper" if lock[j] > 0 else "lower"
            lock[j] = 0.0
            self.results[member].events.append(Event(t, int(j) + 1, "released", name, member))

    def stop(self, member: int, stop: Stop) -> None:
        res = self.results[member]
        res.status, res.message = stop.status, stop.message

    def work(self, lo: int, hi: int) -> int:
        """The batch driver's work on members ``lo:hi`` (``_work``, the subclass's); Ctrl-C
        in one chunk tells the others to stop."""
        try:
            self._work(lo, hi)
        except KeyboardInterrupt:
            self.cancel.set()
            raise
        return 0

    def _work(self, lo: int, hi: int) -> None:
        raise NotImplementedError

    def budget(self, member: int, t: float) -> bool:
        """True (and the member's status set) when the time budget or Ctrl-C ends it."""
        if self.cancel.is_set():
            self.results[member].status = "interrupted"
            return True
        if time.perf_counter() > self.deadline:
            res = self.results[member]
            res.status = TIME_BUDGET
            res.message = (
                f"ran out of its time budget (max_time) at t = {t:.6g} s; raise max_time, or "
                "integrate with larger steps"
            )
            return True
        return False


# -------------------------------------------------------------------- fixed-step runs
class FixedRun(Runner):
    """``rk4`` / ``semi-implicit-euler`` on the time grid: the kernel steps, Python handles
    the events."""

    def setup(self, Y0: Array, duration: float, dt: float, substeps: int) -> None:
        B, m = Y0.shape
        h = dt / substeps
        steps = max(1, math.ceil(duration / h - 1e-9))
        self.h, self.duration, self.steps, self.stride = h, duration, steps, substeps
        ks = list(range(0, steps + 1, substeps))
        if ks[-1] != steps:
            ks.append(steps)
        self.sample_steps = np.array(ks)
        self.T = np.where(self.sample_steps >= steps, duration, self.sample_steps * h)
        # + each sample's qdd, tau, K and P; a sample's qdd and K are NaN until the step that
        # leaves it has given them (integrate.unfilled), and samples no member reaches are
        # never read (count). No pass over the whole array here: the kernels' threads write
        # it, from the start (sample 0) on, and its fresh memory costs them in parallel
        self.OUT = empty((B, len(ks), m + 2 * self.n + 2))
        if not self.sim.compiled:
            self.OUT[:, 0, :m] = Y0
            self.OUT[:, 0, m:] = np.nan
        self.Y = Y0.copy()
        self.LOCK = np.zeros((B, self.n))
        self.K = np.zeros(B, dtype=np.int64)
        self.INFO = np.zeros((B, 3), dtype=np.int64)
        self.count = np.ones(B, dtype=np.int64)
        self.results = [Member() for _ in range(B)]
        self.finished = np.zeros(B, dtype=bool)
        self.chunk = 64

    def time(self, k: int) -> float:
        return self.duration if k >= self.steps else k * self.h

    def sample_index(self, k: int) -> int | None:
        if k % self.stride == 0:
            return k // self.stride
        return len(self.sample_steps) - 1 if k == self.steps else None

    def store(self, b: int, k: int) -> None:
        r = self.sample_index(k)
        if r is not None:
            m = self.Y.shape[1]
            self.OUT[b, r, :m] = self.Y[b]
            self.OUT[b, r, m:] = np.nan  # until a step leaves it (integrate.unfilled)
            self.count[b] = r + 1

    def finish(self, b: int) -> None:
        self.finished[b] = True
        self.K[b] = np.iinfo(np.int64).max // 2  # the kernel passes it by

    def _work(self, lo: int, hi: int) -> None:
        sim, ig = self.sim, self.sim.ig
        grid = (float(self.h), float(self.duration), int(self.steps))
        while not self.finished[lo:hi].all():
            live = [b for b in range(lo, hi) if not self.finished[b]]
            if any(self.budget(b, self.time(int(self.K[b]))) for b in live):
                for b in live:
                    if self.results[b].status == COMPLETED:
                        self.budget(b, self.time(int(self.K[b])))
                    if int(self.K[b]) == 0:  # the start, which no kernel may have written
                        self.store(b, 0)
                    self.finish(b)
                return
            base = min(int(self.K[b]) for b in live)
            until = min(self.steps, base + self.chunk)
            t0 = time.perf_counter()
            if sim.compiled:
                # a block of lanes needs LANES runs: fewer go one at a time, and a single
                # run never compiles the lane forms (a cold first call 38 -> 22 s)
                kernel = ig.run_blocks if hi - lo >= ig.LANES else ig.run
                kernel(sim.plant, sim.src, sim.code, sim.tab, self.limits, self.mode_code,
                       float(self.max_speed), grid, self.stride, self.Y[lo:hi],
                       self.LOCK[lo:hi], self.K[lo:hi], until, self.OUT[lo:hi],
                       self.INFO[lo:hi])  # fmt: skip
                for b in live:
                    self.count[b] = max(self.count[b], self._samples_before(int(self.K[b])))
                    self._after_kernel(b)
            else:
                for b in live:
                    self._python_steps(b, until)
            spent = time.perf_counter() - t0
            done = until - base
            if spent > 0 and done > 0:
                per_step = spent / (done * len(live))
                self.chunk = int(
                    min(max(64, SEGMENT_SECONDS / max(per_step * len(live), 1e-9)), 10**7)
                )
            for b in live:
                if not self.finished[b] and int(self.K[b]) >= self.steps:
                    self.finish(b)
            if lo == 0 and hi - lo == len(self.Y):
                self.progress.update(float(np.mean(np.minimum(self.K, self.steps))) / self.steps)

    def _samples_before(self, k: int) -> int:
        """Samples stored once the state is at step k."""
        return int(np.searchsorted(self.sample_steps, k, side="right"))

    def _after_kernel(self, b: int) -> None:
        ig = self.sim.ig
        status, k = int(self.INFO[b, 0]), int(self.K[b])
        res = self.results[b]
        res.steps = k
        if status == ig.OK:
            return
        t = self.time(k)
        if status == ig.RELEASED:
            j = int(self.INFO[b, 2])
            side = "upper" if self.Y[b, j] > 0.5 * self.limits[j].sum() else "lower"
            res.events.append(Event(t, j + 1, "released", side, b))
            return
        if status == ig.SINGULAR:
            self.stop(b, Stop(SINGULAR, t, singular_message(t, self.Y[b, : self.n])))
        elif status == ig.BLOWUP:
            t1 = self.time(k + 1)
            self.stop(b, Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: joint "
                                           f"{int(self.INFO[b, 2]) + 1} (not finite or past "
                                           f"max_speed={self.max_speed:g}); integrate with a "
                                           "smaller dt"))  # fmt: skip
        else:  # LIMIT
            self._event_step(b, k)
            return
        self.finish(b)

    def _event_step(self, b: int, k: int) -> None:
        try:
            y, stopped = self.cross(
                b, self.time(k), self.time(k + 1), self.Y[b].copy(), self.LOCK[b]
            )
        except Stop as s:
            self.stop(b, s)
            self.finish(b)
            return
        if stopped:
            self.finish(b)
            return
        self.Y[b] = y
        self.K[b] = k + 1
        self.store(b, k + 1)

    def _python_steps(self, b: int, until: int) -> None:
        """Steps of a run whose torque comes from Python (the same scheme as the kernel)."""
        y, lock = self.Y[b], self.LOCK[b]
        k = int(self.K[b])
        try:
            while k < until:
                t = self.time(k)
                self.release(b, t, y, lock)
                y_next = self.sim.step(t, self.time(k + 1) - t, y, lock)
                if self.blown(y_next) is not None:
                    t1 = self.time(k + 1)
                    why = f"{self.blown(y_next)}; integrate with a smaller dt"
                    raise Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: {why}")
                if len(self.outside(y_next, lock)):
                    self.K[b] = k
                    self._event_step(b, k)
                    if self.finished[b]:
                        return
                    k = int(self.K[b])
                    continue
                y[:] = y_next
                k += 1
                self.K[b] = k
                self.store(b, k)
        except Stop as s:
            self.stop(b, s)
            self.finish(b)
        self.results[b].steps = k


# ------------------------------------------------------------- compiled adaptive runs
class CompiledRK45(Runner):
    """RK45 in the kernel (scipy's algorithm, compiled); Python handles the events."""

    def setup(self, Y0: Array, duration: float, T_eval: Array | None, rtol: float,
              atol: float) -> None:  # fmt: skip
        B, m = Y0.shape
        self.duration, self.tol = duration, (float(duration), float(rtol), float(atol))
        self.T = np.zeros(0) if T_eval is None else np.ascontiguousarray(T_eval)
        cap = 256 if T_eval is None else len(T_eval)
        self.OUT = np.full((B, cap, 1 + m), np.nan)
        self.NEXT = np.zeros(B, dtype=np.int64)
        if T_eval is None or T_eval[0] == 0.0:
            self.OUT[:, 0, 0], self.OUT[:, 0, 1:] = 0.0, Y0
            self.NEXT[:] = 1
        self.Y, self.LOCK = Y0.copy(), np.zeros((B, self.n))
        self.STATE = np.zeros((B, 4))
        self.FS = np.zeros((B, m))
        self.INFO = np.zeros((B, 3), dtype=np.int64)
        self.results = [Member() for _ in range(B)]
        self.finished = np.zeros(B, dtype=bool)
        self.chunk = 32

    def _work(self, lo: int, hi: int) -> None:
        sim, ig = self.sim, self.sim.ig
        while not self.finished[lo:hi].all():
            live = [b for b in range(lo, hi) if not self.finished[b]]
            if any(self.budget(b, float(self.STATE[b, 0])) for b in live):
                for b in live:
                    if self.results[b].status == COMPLETED:
                        self.budget(b, float(self.STATE[b, 0]))
                    self._finish(b)
                return
            left = min(self.max_steps - int(self.STATE[b, 3]) for b in live)
            t0 = time.perf_counter()
            ig.adaptive_run(sim.plant, sim.src, sim.tab, self.limits, self.mode_code,
                            float(self.max_speed), self.tol, self.T, self.Y[lo:hi],
                            self.LOCK[lo:hi], self.STATE[lo:hi], self.FS[lo:hi],
                            self.NEXT[lo:hi], max(1, min(self.chunk, left)), self.OUT[lo:hi],
                            self.INFO[lo:hi])  # fmt: skip
            spent = time.perf_counter() - t0
            if spent > 0:
                grow = SEGMENT_SECONDS / spent
                self.chunk = int(min(max(16, self.chunk * min(grow, 4.0)), 10**7))
            for b in live:
                self._after_kernel(b)
            if hi - lo == len(self.Y):
                done = np.minimum(self.STATE[:, 0], self.duration) / self.duration
                self.progress.update(float(np.mean(done)))

    def _finish(self, b: int) -> None:
        self.finished[b] = True
        self.STATE[b, 0] = np.inf  # the kernel passes it by

    def _after_kernel(self, b: int) -> None:
        ig = self.sim.ig
        status, joint = int(self.INFO[b, 0]), int(self.INFO[b, 2])
        res = self.results[b]
        res.steps = int(self.STATE[b, 3])
        t = float(self.STATE[b, 0])
        if status == ig.OK:
            if t >= self.duration:
                self._finish(b)
            elif res.steps >= self.max_steps:
                res.status = STEP_BUDGET
                res.message = (
                    f"ran out of its step budget (max_steps={self.max_steps}) at t = {t:.6g} "
                    "s; the problem may be stiff (Coulomb friction, stiff gains): try "
                    "method='Radau' or 'LSODA', a larger coulomb_speed, or raise max_steps"
                )
                self._finish(b)
            return
        if status == ig.RELEASED:
            side = "upper" if self.Y[b, joint] > 0.5 * self.limits[joint].sum() else "lower"
            res.events.append(Event(t, joint + 1, "released", side, b))
            return
        if status == ig.FULL:  # one run on its own steps: more room
            self.OUT = np.concatenate([self.OUT, np.full_like(self.OUT, np.nan)], axis=1)
            return
        if status == ig.SINGULAR:
            self.stop(b, Stop(SINGULAR, t, singular_message(t, self.Y[b, : self.n])))
        elif status == ig.TOO_SMALL:
            why = "the state blows up, or the problem is stiff: try 'Radau' or 'LSODA'"
            msg = f"RK45 failed at t = {t:.6g} s: its step fell below the smallest allowed ({why})"
            self.stop(b, Stop(FAILED, t, msg))
        elif status == ig.BLOWUP:
            t1 = float(self.STATE[b, 2])
            why = f"joint {joint + 1} (not finite or past max_speed={self.max_speed:g})"
            self.stop(b, Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: {why}"))
        else:  # LIMIT: handled here, the samples within the step filled from known states
            t1 = float(self.STATE[b, 2])
            try:
                y, stopped = self.cross(b, t, t1, self.Y[b].copy(), self.LOCK[b])
            except Stop as s:
                self.stop(b, s)
                self._finish(b)
                return
            end = res.extra[0] if stopped else t1
            self._fill(b, end, inclusive=not stopped)
            if stopped:
                if self.T.size == 0:
                    self._put(b, *res.extra)
                    res.extra = None
                self._finish(b)
                return
            if self.T.size == 0:
                self._put(b, t1, y)
            self.Y[b], self.STATE[b, 0], self.STATE[b, 1] = y, t1, 0.0
            if t1 >= self.duration:
                self._finish(b)
            return
        self._finish(b)

    def _put(self, b: int, t: float, y: Array) -> None:
        r = int(self.NEXT[b])
        if r >= self.OUT.shape[1]:
            self.OUT = np.concatenate([self.OUT, np.full_like(self.OUT, np.nan)], axis=1)
        self.OUT[b, r, 0], self.OUT[b, r, 1:] = t, y
        self.NEXT[b] = r + 1

    def _fill(self, b: int, end: float, inclusive: bool) -> None:
        """The samples of T up to ``end``, each a step from the last known state before it."""
        T = self.T
        while self.NEXT[b] < len(T):
            ti = float(T[self.NEXT[b]])
            if ti > end or (ti == end and not inclusive):
                break
            t_a, y_a, lock_a = [a for a in self.anchors if a[0] <= ti][-1]
            y = y_a if ti == t_a else self.sim.step(t_a, ti - t_a, y_a, lock_a)
            self.OUT[b, self.NEXT[b], 0], self.OUT[b, self.NEXT[b], 1:] = ti, y
            self.NEXT[b] += 1


# ------------------------------------------------------------------------ adaptive runs
class AdaptiveRun(Runner):
    """scipy's solvers stepped one step at a time, as solve_ivp steps them."""

    def member(self, b: int, y0: Array, duration: float, t_eval: Array | None, method: str,
               rtol: float, atol: float, B: int) -> tuple[list[float], list[Array]]:  # fmt: skip
        import scipy.integrate as si

        res = self.results[b]
        cls = getattr(si, method)
        lock = np.zeros(self.n)
        ts: list[float] = []
        ys: list[Array] = []
        y = y0.copy()
        i = 0  # the next t_eval sample
        if t_eval is None:
            ts.append(0.0)
            ys.append(y.copy())
        sim = self.sim

        def fun(tt: float, yy: Array) -> Array:
            return sim.rate(tt, yy, lock)

        def emit_until(dense: Any, t_end: float, inclusive: bool, y_end: Array) -> None:
            nonlocal i
            if t_eval is None:
                return
            while i < len(t_eval) and (t_eval[i] < t_end or (inclusive and t_eval[i] == t_end)):
                ts.append(float(t_eval[i]))
                ys.append(y_end.copy() if t_eval[i] == t_end else dense(t_eval[i]))
                i += 1

        try:
            if t_eval is not None:
                emit_until(None, 0.0, True, y)
            solver = cls(fun, 0.0, y, duration, rtol=rtol, atol=atol)
            while True:
                if res.steps >= self.max_steps:
                    res.status = STEP_BUDGET
                    res.message = (
                        f"ran out of its step budget (max_steps={self.max_steps}) at t = "
                        f"{solver.t:.6g} s; the problem may be stiff (Coulomb friction, stiff "
                        "gains): try method='Radau' or 'LSODA', a larger coulomb_speed, or "
                        "raise max_steps"
                    )
                    break
                if self.budget(b, solver.t):
                    break
                message = solver.step()
                res.steps += 1
                if solver.status == "failed":
                    res.status, res.message = (
                        FAILED,
                        f"{method} failed at t = {solver.t:.6g} s: {message}",
                    )
                    break
                t_old, t_new, y_new = solver.t_old, solver.t, solver.y
                why = self.blown(y_new)
                if why is not None:
                    raise Stop(
                        BLEW_UP, t_old, f"blew up between t = {t_old:.6g} and {t_new:.6g} s: {why}"
                    )
                event = self._event(solver, t_old, t_new, y_new, lock)
                if event is None:
                    dense = solver.dense_output() if t_eval is not None else None
                    emit_until(dense, t_new, True, y_new)
                    if t_eval is None:
                        ts.append(float(t_new))
                        ys.append(y_new.copy())
                    if solver.status == "finished":
                        break
                    self.progress.update((b + t_new / duration) / B)
                    continue
                t_star, y_star, kind, joints = event
                emit_until(solver.dense_output(), t_star, False, y_star)
                if kind == "release":
                    for j in joints:
                        name = "upper" if lock[j] > 0 else "lower"
                        lock[j] = 0.0
                        res.events.append(Event(t_star, int(j) + 1, "released", name, b))
                    y_next = y_star
                elif self.mode == "stop":
                    y_star = self.stop_at_limits(res, t_star, y_star, joints, b)
                    if t_eval is None:
                        ts.append(t_star)
                        ys.append(y_star)
                    break
                else:
                    y_next = self.impact(t_star, y_star, lock, b, joints)
                if t_eval is None:
                    ts.append(t_star)
                    ys.append(y_next.copy())
                if t_star >= duration:
                    break
                solver = cls(fun, t_star, y_next, duration, rtol=rtol, atol=atol)
        except Stop as s:
            self.stop(b, s)
        return ts, ys

    def _event(self, solver: Any, t_old: float, t_new: float, y_new: Array, lock: Array) -> Any:
        """The first event in the step (a free joint crossing a limit, a held one to let go):
        ``(t, y, "limit" | "release", joints)``, or None."""
        from scipy.optimize import brentq

        crossing = self.outside(y_new, lock)
        letting_go = np.zeros(0, dtype=int)
        if lock.any():
            lam = self.sim.stops(t_new, y_new, lock)
            letting_go = np.flatnonzero(lock * lam > 0)
        if not len(crossing) and not len(letting_go):
            return None
        dense = solver.dense_output()
        best: Any = None
        for j in crossing:
            _, sign, lim = self.side(int(j), y_new)

            def g(tt: float, j: int = int(j), sign: float = sign, lim: float = lim) -> float:
                return sign * (lim - dense(tt)[j])

            tj = t_new if g(t_old) < 0 else brentq(g, t_old, t_new, xtol=4 * np.finfo(float).eps)
            if best is None or tj < best[0]:
                best = (tj, "limit", [int(j)])
        for j in letting_go:

            def f(tt: float, j: int = int(j)) -> float:
                return float(lock[j] * self.sim.stops(tt, dense(tt), lock)[j])

            tj = t_old if f(t_old) > 0 else brentq(f, t_old, t_new, xtol=4 * np.finfo(float).eps)
            if best is None or tj < best[0]:
                best = (tj, "release", [int(j)])
        t_star, kind, joints = best
        if kind == "limit":  # every joint past its limit at that time
            y_star = dense(t_star)
            joints = sorted(set(joints) | set(self.outside(y_star, lock).tolist()))
        y_star = y_new.copy() if t_star == t_new else dense(t_star)
        return t_star, y_star, kind, np.array(joints)
