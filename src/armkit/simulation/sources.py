"""The plant and the torque source one call's kernels take (:class:`System`), made from the
robot and ``tau``: None, a constant, samples ``(t_i, tau_i)``, a controller, or a Python
callable (run inside the compiled loops through armkit._simlayout)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _simlayout
from .._boundary import ARTICULATED_FROM
from .._dispatch import call, kernels
from .._inputs import as_float_array, check_robot, require_masses
from .._packed import with_changes
from .._simlayout import Integrator, Method, Plant, Source, Status, TorqueLaw, columns, plain
from ..controllers import Controller
from ..errors import InputError, brief
from ..model import Robot
from ..trajectory import SINGULAR
from .events import Stop, singular_message

Array = NDArray[np.float64]

_TABLEAU: tuple[Array, ...] | None = None


class System:
    """One call's compiled pieces: the ``plant`` (the robot, its friction), the torque
    ``source`` and the ``integrator``, and the Python around them. A context manager: a
    Python torque or target is reachable from the kernels while it is open."""

    def __init__(self, robot: Robot, tau: Any, *, method: str = "rk4", friction: bool = True,
                 armature: bool = True, coulomb_speed: float = 1e-2) -> None:  # fmt: skip
        self.robot, self.n, self.armature = robot, robot.n, armature
        self.cols = columns(self.n)
        self.model = with_changes(robot.packed, friction=False, armature=armature)
        rows = friction_rows(robot, friction)
        self.ig = integrate_kernels()
        articulated = True if self.n >= ARTICULATED_FROM else None
        self.plant = Plant(self.model, rows, float(coulomb_speed), bool(rows.any()), articulated)
        self.integrator = Integrator(int(Method.of(method)), *tableau(method == "RK45"))
        self.passive = tau is None
        self.python: PythonSource | None = None
        self._exit: contextlib.ExitStack | None = None
        kind, table, target, controller = source_parts(self, tau, friction)
        token = -1
        if self.python is not None:  # reachable from the kernels while the System is open
            self._exit = contextlib.ExitStack()
            token = self._exit.enter_context(_simlayout.registered(self.python))
        self.source = Source(int(kind), *table, *target, *controller, token)
        # what every integrator kernel takes first, as plain tuples (_simlayout.plain)
        self.kernel_args = plain(self.plant, self.source, self.integrator)
        self._lam = np.empty(self.n)

    def __enter__(self) -> System:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._exit is not None:
            self._exit.close()

    @cached_property
    def rate_args(self) -> tuple[tuple, ...]:
        """The plant and the source for ``rates_entry`` (the Python callable is called
        before it, from Python: ``rate``)."""
        return self.quiet_args[:2]

    @property
    def quiet_args(self) -> tuple[tuple, ...]:
        """``kernel_args`` without the Python callable: to compile the kernels on no work."""
        return plain(self.plant, self.source._replace(callback=-1), self.integrator)

    @property
    def rubbing(self) -> bool:
        return self.plant.rubbing

    @property
    def compiled(self) -> bool:
        """Every torque comes from compiled code (no Python callable)."""
        return self.python is None

    # ------------------------------------------------------------------ calls into the kernels
    def check(self, status: int, t: float, y: Array) -> None:
        """Raise what a status from the kernels means: the Python callable's error, or Stop
        for a singular D."""
        if status == Status.CALLBACK and self.python is not None:
            self.python.raise_error()
        if status != Status.OK:
            raise Stop(SINGULAR, t, singular_message(t, y[self.cols.q : self.cols.q + self.n]))

    def rate(self, t: float, y: Array, lock: Array, lam: Array | None = None) -> Array:
        """``dy`` at (t, y) (scipy's solvers' right-hand side, called from Python: the Python
        callable, if any, is called here, before the kernel); ``lam`` gets the held joints'
        stop torques."""
        if self.python is not None:
            self.python.put(float(t), y)  # (its errors raised here, as they are)
        dy = np.empty_like(y)
        plant, source = self.rate_args
        status = self.ig.rates_entry(plant, source, float(t), y, lock, dy,
                                     self._lam if lam is None else lam)  # fmt: skip
        if status:  # not OK
            self.check(status, t, y)
        return dy

    def step(self, t: float, h: float, y: Array, lock: Array) -> Array:
        """One step of the method from (t, y)."""
        out = np.empty_like(y)
        status = self.ig.step_entry(*self.kernel_args, float(t), float(h), y, lock, out)
        self.check(status, t, y)
        return out

    def stops(self, t: float, y: Array, lock: Array) -> Array:
        """The torques the stops of the held joints supply at (t, y) (``lam``)."""
        lam = np.empty(self.n)
        self.rate(t, y, lock, lam)
        return lam

    def mass_matrix(self, q: Array) -> Array:
        D = np.empty((1, self.n, self.n))
        kernels().dynamics.mass_matrix(self.model, np.ascontiguousarray(q[None]), D)
        return D[0]

    def sample(self, T: Array, Y: Array, LOCK: Array) -> tuple[Array, Array]:
        """``(qdd, tau)`` at samples ``T (N,)``, ``Y (N, state)``, ``LOCK (N, n)`` (NaN qdd
        where D is singular)."""
        N, n = len(T), self.n
        QDD, TAU = np.empty((N, n)), np.empty((N, n))
        T2 = np.ascontiguousarray(np.asarray(T, dtype=float).reshape(N, 1))
        Y, LOCK = np.ascontiguousarray(Y), np.ascontiguousarray(LOCK, dtype=float)
        args = (*self.kernel_args[:2], T2, Y, LOCK, QDD, TAU)
        if self.compiled:
            call("simulate", self.ig.sample_rates, N, *args)
        elif N:  # a Python callable: on this thread, in order
            status = self.ig.sample_rates(*args)
            self.check(status, 0.0, Y[0])
        return QDD, TAU


# ------------------------------------------------------------------------ the torque source
def source_parts(system: System, tau: Any, friction: bool) -> tuple[Any, ...]:
    """``(kind, (times, values), (gains, knots, coef), (tau_max, cmodel, cfriction))`` of the
    Source for ``tau`` (a Python callable goes to ``system.python``)."""
    n = system.n
    table = (np.zeros(1), np.zeros((1, n)))
    target = (np.zeros((2, n)), np.array([0.0, np.inf]), np.zeros((1, 4, n)))
    controller = (np.full(n, np.inf), system.model, system.plant.friction)
    kind = TorqueLaw.TABLE
    if isinstance(tau, Controller):
        kind = tau.kind
        knots, coef = target_spline(system, tau.target)
        target = (tau.source_gains(n), knots, coef)
        controller = controller_model(system, tau, friction)
    elif callable(tau):
        system.python = PythonTorque(tau, table[1], system)
    elif tau is not None:
        table = sample_pairs(tau, n, "tau", "tau") or (np.zeros(1), constant(tau, n))
    return kind, table, target, controller


def constant(tau: Any, n: int) -> Array:
    arr = as_float_array(tau, "tau")
    if arr.shape != (n,):
        raise InputError(
            f"tau must be None, {n} numbers (a constant torque), samples (t_i, tau_i), a "
            f"callable tau(t, q, qd) or a controller; got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise InputError(f"tau must be finite; got {arr.tolist()}")
    return arr[None].copy()


def controller_model(system: System, ctrl: Any, friction: bool) -> tuple[Array, Any, Array]:
    """``(tau_max, cmodel, cfriction)``: the saturation and the model the controller
    believes in (its own robot's, or the one simulated)."""
    n, robot = system.n, system.robot
    tau_max = tau_limits(ctrl.tau_max, robot)
    if ctrl.robot is None:
        return tau_max, system.model, system.plant.friction
    check_robot(ctrl.robot)
    if ctrl.robot.n != n:
        raise InputError(
            f"the controller's robot {brief(ctrl.robot.name)} has {ctrl.robot.n} joints; the "
            f"robot simulated has {n}"
        )
    require_masses(ctrl.robot, "the controller's model")
    cmodel = with_changes(ctrl.robot.packed, friction=False, armature=system.armature)
    return tau_max, cmodel, friction_rows(ctrl.robot, friction)


def target_spline(system: System, target: Any) -> tuple[Array, Array]:
    """``(knots, coef)`` of a controller's target: a set point, a cubic spline through
    samples, or (a Python callable) one segment rewritten at every stage."""
    n = system.n
    if target is None:
        raise InputError(
            "the controller needs a target: a set point q_d, samples (t_i, q_i) or a callable"
        )
    knots, coef = np.array([0.0, np.inf]), np.zeros((1, 4, n))
    if callable(target):
        system.python = PythonTarget(target, knots, coef, system)
        return knots, coef
    pairs = sample_pairs(target, n, "target", "q")
    if pairs is None:
        arr = as_float_array(target, "target")
        if arr.shape != (n,) or not np.isfinite(arr).all():
            raise InputError(
                f"target must be a set point of {n} finite numbers, samples (t_i, q_i) or a "
                f"callable; got {arr.tolist() if arr.size < 20 else arr.shape}"
            )
        coef[0, 0] = arr
        return knots, coef
    ts, qs = pairs
    if len(ts) < 2 or np.any(np.diff(ts) <= 0):
        raise InputError("target samples need two or more strictly increasing times t_i")
    from scipy.interpolate import CubicSpline

    c = CubicSpline(ts, qs, axis=0).c  # (4, m - 1, n), highest power first
    return ts, np.ascontiguousarray(np.transpose(c[::-1], (1, 0, 2)))


def friction_rows(robot: Robot, friction: bool) -> Array:
    """The viscous and Coulomb coefficients ``(2, n)`` (zeros without friction)."""
    rows = np.zeros((2, robot.n))
    if friction:
        rows[0] = [lk.viscous for lk in robot.links]
        rows[1] = [lk.coulomb for lk in robot.links]
    return rows


def per_joint(x: Any, n: int, name: str, minimum: float = 0.0) -> Array:
    """A number or n numbers (one per joint), each >= ``minimum``."""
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
    """A controller's ``tau_max``: None (none), a number, n numbers or ``"robot"``."""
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


# ------------------------------------------------------------------- Python torques and targets
class PythonSource:
    """A user's callable, called by the kernels at every stage (armkit._simlayout):
    it writes what it computed where the compiled law reads it, and keeps the error it met
    (returned as ``Status.CALLBACK``; :meth:`raise_error` raises it)."""

    what = ""

    def __init__(self, fn: Callable[..., Any], system: System) -> None:
        self.fn, self.n, self.cols = fn, system.n, system.cols
        self.error: BaseException | None = None

    def __call__(self, t: float, y: Array) -> int:
        try:
            self.put(float(t), y)
        except BaseException as e:  # kept for the runner; KeyboardInterrupt included
            self.error = e
            return int(Status.CALLBACK)
        return int(Status.OK)

    def put(self, t: float, y: Array) -> None:
        raise NotImplementedError

    def called(self, t: float, *args: Any) -> Array | list[Array]:
        """``fn(*args)``, its errors as InputErrors that give t."""
        try:
            return self.fn(*args)
        except (KeyboardInterrupt, InputError):
            raise
        except Exception as e:
            raise InputError(f"{self.what} raised {type(e).__name__}: {e} at t = {t:.6g} s") from e

    def raise_error(self) -> None:
        error, self.error = self.error, None
        if error is not None:
            raise error

    def result(self, out: Any, t: float) -> Array:
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{self.what} returned {brief(out)} at t = {t:.6g} s; expected {self.n} numbers"
            ) from None
        if arr.shape != (self.n,):
            raise InputError(
                f"{self.what} returned shape {arr.shape} at t = {t:.6g} s; expected ({self.n},)"
            )
        if not np.isfinite(arr).all():
            j = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise InputError(
                f"{self.what} returned a non-finite value at t = {t:.6g} s ([{j}] = {arr[j]})"
            )
        return arr


class PythonTorque(PythonSource):
    """``tau(t, q, qd)``, written into the table's one row."""

    what = "tau(t, q, qd)"

    def __init__(self, fn: Callable[..., Any], values: Array, system: System) -> None:
        super().__init__(fn, system)
        self.values = values

    def put(self, t: float, y: Array) -> None:
        c, n = self.cols, self.n
        out = self.called(t, t, y[c.q : c.q + n].copy(), y[c.qd : c.qd + n].copy())
        self.values[0] = self.result(out, t)


class PythonTarget(PythonSource):
    """A controller's ``target(t) -> q_d`` or ``(q_d, qd_d, qdd_d)``, written as the one
    segment of the target's cubic, starting at t."""

    what = "target(t)"

    def __init__(self, fn: Callable[..., Any], knots: Array, coef: Array, system: System) -> None:
        super().__init__(fn, system)
        self.knots, self.coef = knots, coef

    def put(self, t: float, y: Array) -> None:
        out = self.called(t, t)
        if isinstance(out, tuple) and len(out) == 3:
            q_d, qd_d, qdd_d = (self.result(p, t) for p in out)
        else:
            q_d, qd_d, qdd_d = self.result(out, t), np.zeros(self.n), np.zeros(self.n)
        self.knots[0] = t
        self.coef[0, 0], self.coef[0, 1], self.coef[0, 2] = q_d, qd_d, 0.5 * qdd_d


# ---------------------------------------------------------------------------------- kernels
def tableau(rk45: bool) -> tuple[Array, ...]:
    """scipy's RK45 (Dormand-Prince) coefficients ``(A, B, C, E, P)`` for the compiled
    RK45; arrays of the same kinds, unused, for the other methods (scipy is imported only
    for RK45)."""
    global _TABLEAU
    if not rk45:
        return (np.zeros((6, 5)), np.zeros(6), np.zeros(6), np.zeros(7), np.zeros((7, 4)))
    if _TABLEAU is None:
        from scipy.integrate import RK45

        coefficients = (RK45.A, RK45.B, RK45.C, RK45.E, RK45.P)
        _TABLEAU = tuple(np.ascontiguousarray(a, dtype=float) for a in coefficients)
    return _TABLEAU


def integrate_kernels() -> Any:
    """armkit._kernels.integrate (numba, and the kernels it calls, imported on first use)."""
    integrate = sys.modules.get("armkit._kernels.integrate")
    if integrate is None:
        kernels()
        from .._kernels import integrate
    return integrate
