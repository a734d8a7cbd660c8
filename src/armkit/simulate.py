"""Simulation (notes §5): given q(0), qd(0) and tau(t) on [0, t_f], solve the n coupled ODEs
``D(q) qdd + C(q, qd) qd + g(q) = tau`` for q(t), qd(t) and qdd(t).

:func:`simulate` integrates the state ``[q; qd]`` with ``qdd`` from the forward-dynamics
kernel (the one ``armkit.forward_dynamics`` runs), by one of

- scipy's adaptive solvers (``"RK45"``, ``"DOP853"``, ``"RK23"``, ``"Radau"``, ``"BDF"``,
  ``"LSODA"``): the classes ``scipy.integrate.solve_ivp`` runs, stepped here the way it
  steps them (samples from each step's dense output, events located on it by ``brentq``),
  so that a run can also stop on a budget, a joint limit or a blow-up and keep what it has;
- compiled fixed-step integrators (``"rk4"``, ``"semi-implicit-euler"``), which run whole
  in numba (no Python per step) when the torque is None, constant, sampled or a built-in
  controller, and B initial states in parallel.

The torque ``tau`` is None (zero), a constant ``(n,)``, samples ``(t_i, tau_i)`` (linear
between them), a callable ``tau(t, q, qd) -> (n,)`` or a controller (:class:`PD`,
:class:`PDGravity`, :class:`ComputedTorque`). It is what the joints' motors apply; the
robot's armature and friction act as in :func:`armkit.forward_dynamics`, with the Coulomb
term ``coulomb sign(qd)`` smoothed to ``coulomb tanh(qd / coulomb_speed)`` (an ODE with a
jump in it makes adaptive solvers crawl, and fixed steps chatter).

Alongside the motion the integration carries the work ``W = int qd . tau dt`` and the
energy friction takes, so the result checks itself: ``K + P - (W - W_f - W_stops)`` must
stay at its start value (:class:`EnergyBalance`).
"""

from __future__ import annotations

import json
import math
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _batch
from ._dispatch import announce, call, kernels, run_batch
from ._inputs import as_float_array, check_robot, joint_array, require_masses
from ._packed import with_changes
from .errors import InputError
from .model import Robot

__all__ = [
    "PD",
    "ComputedTorque",
    "EnergyBalance",
    "Event",
    "PDGravity",
    "SimulationWarning",
    "Trajectory",
    "simulate",
]

Array = NDArray[np.float64]

ADAPTIVE = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
FIXED = ("rk4", "semi-implicit-euler")
LIMIT_MODES = ("stop", "clamp", "ignore")
# how a run ended (per member)
COMPLETED, LIMIT_STOP, BLEW_UP, SINGULAR, FAILED = (
    "completed", "joint limit", "blew up", "singular", "solver failed"
)  # fmt: skip
STEP_BUDGET, TIME_BUDGET = "step budget", "time budget"
PROGRESS_AFTER = 2.0  # seconds of expected run time before a progress bar shows
SEGMENT_SECONDS = 0.1  # a compiled call's share of a long run (Ctrl-C, budgets, progress)


class SimulationWarning(RuntimeWarning):
    """A run stopped before its end for a reason other than a joint limit it was asked to
    stop at (a blow-up, a singular D, a budget, a solver failure)."""


# ------------------------------------------------------------------------------ results
@dataclass(frozen=True)
class Event:
    """Something that happened during a run: a joint reaching a limit (``"stopped"`` at it,
    or ``"held"`` there by a clamp, which took ``energy`` J of kinetic energy in an
    inelastic impact) or ``"released"`` from it; ``member`` is the batch index (0 for one
    run)."""

    t: float
    joint: int
    what: str
    side: str
    member: int = 0
    energy: float = 0.0

    def __str__(self) -> str:
        where = f" [{self.member}]" if self.member else ""
        extra = f", impact took {self.energy:.3g} J" if self.what == "held" else ""
        what = f"joint {self.joint} {self.what} at its {self.side} limit"
        return f"t = {self.t:.6g} s{where}: {what}{extra}"


@dataclass(frozen=True)
class EnergyBalance:
    """How well a run kept ``K + P = E_0 + W - W_f - W_stops``.

    Attributes:
        passive: no torque, no friction, no impacts: the check is the energy's drift.
        residual: ``(E - E_0) - (W - W_f - W_stops)`` at each sample, J; ``(k,)`` or
            ``(B, k)``.
        drift: ``max |residual|``, J (over every member).
        scale: the energy the run moved around (the largest of ``|E - E_0|``, ``|W|``,
            ``W_f``, ``W_stops`` and K), J.
        relative: ``drift / scale``.
        tolerance: the relative drift the method should hold (the ``energy_tol`` of the
            call).
        ok: ``relative <= tolerance``.
    """

    passive: bool
    residual: Array
    drift: float
    scale: float
    relative: float
    tolerance: float
    ok: bool

    def explain(self) -> str:
        what = "energy drift (passive run)" if self.passive else "energy balance K + P - work"
        verdict = "ok" if self.ok else "BEYOND TOLERANCE: integrate more tightly"
        return (
            f"{what}: {self.drift:.3g} J, {self.relative:.3g} of the {self.scale:.3g} J moved "
            f"(tolerance {self.tolerance:.1g}): {verdict}"
        )

    def __str__(self) -> str:
        return self.explain()


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The motion of a simulation: k samples (of B runs for a batch).

    Attributes:
        t: sample times, ``(k,)`` s; the last is the duration for a run that completed.
        q, qd, qdd: joint values, velocities, accelerations, ``(k, n)`` or ``(B, k, n)``.
        tau: the torques the source applied (after ``tau_max``), ``(k, n)`` or ``(B, k, n)``.
        energy: ``K + P`` at each sample, J, ``(k,)`` or ``(B, k)``.
        work: ``int qd . tau dt`` so far, J; ``dissipated``: the energy friction and the
            joint stops took so far, J.
        energy_balance: the check of the run (:class:`EnergyBalance`).
        status: how the run ended (``"completed"``, ``"joint limit"``, ``"blew up"``,
            ``"singular"``, ``"step budget"``, ``"time budget"``, ``"solver failed"``), one
            per member; ``message`` says it in words; ``completed``: every member reached
            the duration.
        count: real samples per member ``(B,)``: in a batch, the samples after a member
            stopped are NaN (``tr[b]`` is member b alone, without them).
        events: the joint-limit events (:class:`Event`).
        method, dt, rtol, atol, joint_limits, duration: how it was run; ``steps`` (solver
        or integrator steps, summed over members), ``elapsed`` (wall seconds).
        robot: the robot (for ``armkit.plot.animate``).
    """

    t: Array
    q: Array
    qd: Array
    qdd: Array
    tau: Array
    energy: Array
    work: Array
    dissipated: Array
    energy_balance: EnergyBalance
    status: tuple[str, ...]
    message: str
    count: NDArray[np.int64]
    events: tuple[Event, ...]
    method: str
    dt: float | None
    rtol: float
    atol: float
    joint_limits: str
    duration: float
    steps: int
    elapsed: float
    robot: Robot | None = field(default=None, repr=False)

    @property
    def batch(self) -> bool:
        return self.q.ndim == 3

    @property
    def completed(self) -> bool:
        return all(s == COMPLETED for s in self.status)

    def __len__(self) -> int:
        return self.q.shape[0] if self.batch else 1

    def __getitem__(self, b: int) -> Trajectory:
        """Member b of a batch, with only its real samples."""
        if not self.batch:
            raise InputError("this Trajectory is one run, not a batch: there is no member to take")
        B = self.q.shape[0]
        if not isinstance(b, (int, np.integer)) or not -B <= int(b) < B:
            raise InputError(f"member must be an integer in [{-B}, {B}); got {b!r}")
        b = int(b) % B
        k = int(self.count[b])
        bal = self.energy_balance
        residual = bal.residual[b, :k]
        drift = float(np.max(np.abs(residual))) if k else 0.0
        rel = drift / bal.scale
        balance = replace(
            bal, residual=residual, drift=drift, relative=rel, ok=rel <= bal.tolerance
        )
        return replace(
            self, t=self.t[:k], q=self.q[b, :k], qd=self.qd[b, :k], qdd=self.qdd[b, :k],
            tau=self.tau[b, :k], energy=self.energy[b, :k], work=self.work[b, :k],
            dissipated=self.dissipated[b, :k], energy_balance=balance,
            status=(self.status[b],), count=np.array([k]),
            events=tuple(replace(e, member=0) for e in self.events if e.member == b),
        )  # fmt: skip

    # -------------------------------------------------------------------------- output
    def __repr__(self) -> str:
        how = self.method + (f" dt={self.dt:g}" if self.method in FIXED else f" rtol={self.rtol:g}")
        name = self.robot.name if self.robot is not None else "robot"
        who = f"{self.q.shape[0]} runs of " if self.batch else ""
        head = f"Trajectory({who}{name}, {how}, {len(self.t)} samples over {self.t[-1]:.6g} s"
        if self.batch:
            done = sum(s == COMPLETED for s in self.status)
            state = f"{done}/{len(self.status)} completed"
        else:
            q, qd = np.round(self.q[-1], 4), np.round(self.qd[-1], 4)
            state = f"{self.status[0]}; final q={q.tolist()}, qd={qd.tolist()}"
        bal = self.energy_balance
        check = f"{'drift' if bal.passive else 'energy balance'} {bal.relative:.2g} relative"
        return f"{head}: {state}; {check} ({'ok' if bal.ok else 'beyond tolerance'}))"

    def explain(self) -> str:
        lines = [repr(self), self.message, self.energy_balance.explain()]
        lines += [str(e) for e in self.events[:20]]
        if len(self.events) > 20:
            lines.append(f"... and {len(self.events) - 20} more events")
        return "\n".join(lines)

    def plot(self, **options: Any) -> Any:
        """q, qd, tau and energy over time (:func:`armkit.plot.timeseries`; matplotlib is
        imported here). A batch whose members stopped early is drawn up to the first stop."""
        from . import plot

        tr = self
        if self.batch and not self.completed:
            k = int(self.count.min())
            tr = replace(self, t=self.t[:k], q=self.q[:, :k], qd=self.qd[:, :k],
                         tau=self.tau[:, :k], energy=self.energy[:, :k])  # fmt: skip
        options.setdefault("robot", self.robot)
        return plot.timeseries(tr, fields=("q", "qd", "tau", "energy"), **options)

    def _columns(self) -> tuple[list[str], list[Array]]:
        n = self.q.shape[-1]
        names = ["t"]
        names += [f"{f}{j}" for f in ("q", "qd", "qdd", "tau") for j in range(1, n + 1)]
        names += ["energy", "work", "dissipated"]
        return names, [self.q, self.qd, self.qdd, self.tau]

    def to_csv(self, path: str | Path) -> Path:
        """Write the samples as CSV (a header line; for a batch a first column ``member``
        and only each member's real samples)."""
        path = Path(path)
        names, arrays = self._columns()
        rows = []
        members = range(self.q.shape[0]) if self.batch else [None]
        for b in members:
            k = int(self.count[b]) if b is not None else len(self.t)

            def pick(a: Array, b: int | None = b, k: int = k) -> Array:
                return a if b is None else a[b, :k]

            block = np.column_stack(
                [self.t[:k], *[pick(a) for a in arrays],
                 pick(self.energy), pick(self.work), pick(self.dissipated)]
            )  # fmt: skip
            if b is not None:
                block = np.column_stack([np.full(k, b), block])
            rows.append(block)
        header = ",".join((["member"] if self.batch else []) + names)
        np.savetxt(path, np.vstack(rows), delimiter=",", header=header, comments="", fmt="%.17g")
        return path

    def save(self, path: str | Path) -> Path:
        """Write everything to a ``.npz`` file (the robot as its robot file, so that
        :meth:`load` gives it back)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise InputError(f"Trajectory.save writes a .npz file; got {str(path)!r}")
        meta = {
            "status": list(self.status), "message": self.message, "method": self.method,
            "dt": self.dt, "rtol": self.rtol, "atol": self.atol,
            "joint_limits": self.joint_limits, "duration": self.duration,
            "steps": self.steps, "elapsed": self.elapsed,
            "events": [e.__dict__ for e in self.events],
            "balance": {k: getattr(self.energy_balance, k)
                        for k in ("passive", "drift", "scale", "relative", "tolerance", "ok")},
        }  # fmt: skip
        robot_text = ""
        if self.robot is not None:
            from .files import dumps

            try:
                robot_text = dumps(self.robot)
            except Exception:  # a robot no robot file can hold: saved without it
                robot_text = ""
        np.savez_compressed(
            path, t=self.t, q=self.q, qd=self.qd, qdd=self.qdd, tau=self.tau,
            energy=self.energy, work=self.work, dissipated=self.dissipated,
            residual=self.energy_balance.residual, count=self.count,
            meta=np.array(json.dumps(meta)), robot=np.array(robot_text),
        )  # fmt: skip
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """A Trajectory written by :meth:`save`."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError) as e:
            raise InputError(f"{str(path)!r} is not a Trajectory file (.npz): {e}") from None
        if "meta" not in data:
            raise InputError(f"{str(path)!r} is not a Trajectory file written by Trajectory.save")
        meta = json.loads(str(data["meta"]))
        robot = None
        if str(data["robot"]):
            from .files import loads

            robot = loads(str(data["robot"]))
        b = meta["balance"]
        balance = EnergyBalance(residual=data["residual"], **b)
        return cls(
            t=data["t"], q=data["q"], qd=data["qd"], qdd=data["qdd"], tau=data["tau"],
            energy=data["energy"], work=data["work"], dissipated=data["dissipated"],
            energy_balance=balance, status=tuple(meta["status"]), message=meta["message"],
            count=data["count"], events=tuple(Event(**e) for e in meta["events"]),
            method=meta["method"], dt=meta["dt"], rtol=meta["rtol"], atol=meta["atol"],
            joint_limits=meta["joint_limits"], duration=meta["duration"],
            steps=meta["steps"], elapsed=meta["elapsed"], robot=robot,
        )  # fmt: skip


# --------------------------------------------------------------------------- controllers
@dataclass(frozen=True)
class _Controller:
    kp: Any
    kd: Any
    target: Any
    tau_max: Any = None
    robot: Robot | None = None

    kind = 0  # the compiled source's kind (armkit._kernels.integrate)
    law = ""

    def torque(self, robot: Robot, t: float, q: ArrayLike, qd: ArrayLike) -> Array:
        """The torque the controller gives at (t, q, qd) for ``robot`` (``(n,)``), computed
        by the same compiled code a simulation runs."""
        check_robot(robot)
        sim = _Simulation.build(robot, np.zeros(robot.n), None, 1.0, self, "rk4", 1.0)
        Q = joint_array(robot, q, "q")[0][:1]
        QD = joint_array(robot, qd, "qd")[0][:1]
        y = np.concatenate([Q[0], QD[0], [0.0, 0.0]])
        return sim.sample(np.array([float(t)]), y[None], np.zeros((1, robot.n)))[1][0]

    def __str__(self) -> str:
        return f"{type(self).__name__}: tau = {self.law}"


class PD(_Controller):
    """A PD controller ``tau = Kp e + Kd ed``, ``e = q_d - q``, ``ed = qd_d - qd``.

    Args:
        kp, kd: gains, a number or one per joint ``(n,)`` (N m/rad, N m s/rad).
        target: the set point ``q_d (n,)``, or a trajectory: samples ``(t_i, q_i)``
            (``(m,)``, ``(m, n)``; a cubic spline through them, held at rest outside), or
            a callable ``target(t) -> q_d`` or ``(q_d, qd_d, qdd_d)`` (run in Python).
        tau_max: saturate each torque at ``+-tau_max`` (a number, ``(n,)``, or
            ``"robot"``: the links' own ``tau_max``).
        robot: the model the controller believes in (PDGravity, ComputedTorque; default
            the robot simulated).
    """

    kind = 1
    law = "Kp e + Kd ed"


class PDGravity(_Controller):
    """PD with gravity compensation: ``tau = Kp e + Kd ed + g(q)`` (arguments as
    :class:`PD`; g from ``robot``, default the one simulated)."""

    kind = 2
    law = "Kp e + Kd ed + g(q)"


class ComputedTorque(_Controller):
    """Computed torque: ``tau = D(q) (qdd_d + Kd ed + Kp e) + C(q, qd) qd + g(q) +
    tau_f(qd)`` (Newton-Euler at ``qdd = qdd_d + Kd ed + Kp e`` on ``robot``'s model, with
    its friction): with a perfect model the error obeys ``e'' + Kd e' + Kp e = 0``
    (arguments as :class:`PD`)."""

    kind = 3
    law = "D(q)(qdd_d + Kd ed + Kp e) + C qd + g + tau_f"


# ------------------------------------------------------------------------- the simulation
class _Stop(Exception):
    def __init__(self, status: str, t: float, message: str) -> None:
        super().__init__(message)
        self.status, self.t, self.message = status, t, message


def _number(x: Any, name: str, positive: bool = True, allow_zero: bool = False) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a number; got {x!r}")
    v = float(x)
    if not math.isfinite(v) or (positive and (v < 0 or (v == 0 and not allow_zero))):
        want = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise InputError(f"{name} must be {want}; got {x!r}")
    return v


def _per_joint(x: Any, n: int, name: str, minimum: float = 0.0) -> Array:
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


def _samples(x: Any, n: int, name: str, what: str) -> tuple[Array, Array] | None:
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


def _tau_max(x: Any, robot: Robot) -> Array:
    n = robot.n
    if x is None:
        return np.full(n, np.inf)
    if isinstance(x, str):
        if x != "robot":
            raise InputError(f"tau_max must be a number, {n} numbers or 'robot'; got {x!r}")
        return np.array([lk.tau_max if lk.tau_max else np.inf for lk in robot.links], dtype=float)
    arr = _per_joint(x, n, "tau_max")
    if (arr <= 0).any():
        raise InputError(f"tau_max must be > 0; got {arr.tolist()}")
    return arr


class _Simulation:
    """One call's compiled pieces (the plant and the torque source as the integrate
    kernels take them) and the Python around them: events, samples, budgets."""

    @classmethod
    def build(cls, robot, q0, qd0, duration, tau, method, dt, **kw) -> _Simulation:
        self = cls()
        self.robot, self.n = robot, robot.n
        self.method = method
        self.friction, self.armature = kw.get("friction", True), kw.get("armature", True)
        self.speed = kw.get("coulomb_speed", 1e-2)
        self.ig = _integrate()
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
        self.tab = _tableau(method == "RK45")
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
        if isinstance(tau, _Controller):
            kind = tau.kind
            gains[0] = _per_joint(tau.kp, n, f"{type(tau).__name__} kp")
            gains[1] = _per_joint(tau.kd, n, f"{type(tau).__name__} kd")
            tau_max = _tau_max(tau.tau_max, robot)
            if tau.robot is not None:
                check_robot(tau.robot)
                if tau.robot.n != n:
                    raise InputError(
                        f"the controller's robot {tau.robot.name!r} has {tau.robot.n} joints; "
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
            pairs = _samples(tau, n, "tau", "tau")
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
        pairs = _samples(target, n, "target", "q")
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
            arr = _callable_result(out, n, "tau(t, q, qd)", t)
            self.src[2][0] = arr
            return
        try:
            out = self.target_fn(t)  # type: ignore[misc]
        except (KeyboardInterrupt, InputError):
            raise
        except Exception as e:
            raise InputError(f"target(t) raised {type(e).__name__}: {e} at t = {t:.6g} s") from e
        if isinstance(out, tuple) and len(out) == 3:
            parts = [_callable_result(p, n, "target(t)", t) for p in out]
        else:
            parts = [_callable_result(out, n, "target(t)", t), np.zeros(n), np.zeros(n)]
        knots, coef = self.src[4], self.src[5]
        knots[0] = t
        coef[0, 0], coef[0, 1], coef[0, 2] = parts[0], parts[1], 0.5 * parts[2]

    # --------------------------------------------------------------------- the rates
    def rate(self, t: float, y: Array, lock: Array) -> Array:
        """``dy`` at (t, y) (Python callables called here); raises _Stop if D is singular."""
        if not self.compiled:
            self._python_source(t, y[: self.n], y[self.n : 2 * self.n])
        dy = np.empty_like(y)
        status = self.ig.rates_entry(self.plant, self.src, float(t), y, lock, dy, self._lam)
        if status != 0:
            raise _Stop(SINGULAR, t, _singular_message(t, y[: self.n]))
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
                raise _Stop(SINGULAR, t, _singular_message(t, y[: self.n]))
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


def _callable_result(out: Any, n: int, what: str, t: float) -> Array:
    try:
        arr = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{what} returned {out!r} at t = {t:.6g} s; expected {n} numbers"
        ) from None
    if arr.shape != (n,):
        raise InputError(f"{what} returned shape {arr.shape} at t = {t:.6g} s; expected ({n},)")
    if not np.isfinite(arr).all():
        j = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise InputError(f"{what} returned a non-finite value at t = {t:.6g} s ([{j}] = {arr[j]})")
    return arr


def _singular_message(t: float, q: Array) -> str:
    return (
        f"D(q) is not positive definite at t = {t:.6g} s (q = {np.round(q, 6).tolist()}): a joint "
        "moves no inertia there; the run stops"
    )


_IG: Any = None
_TABLEAU: Any = None


def _tableau(rk45: bool) -> tuple[Array, ...]:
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


def _integrate() -> Any:
    global _IG
    if _IG is None:
        kernels()  # numba, and the kernels this one calls
        from ._kernels import integrate

        _IG = integrate
    return _IG


# ------------------------------------------------------------------------------- a run
class _Member:
    """What one run (one member of a batch) produced: its samples and how it ended."""

    def __init__(self) -> None:
        self.status = COMPLETED
        self.message = ""
        self.steps = 0
        self.extra: tuple[float, Array] | None = None  # a final sample off the grid
        self.events: list[Event] = []


class _Progress:
    """A tqdm bar for a run expected to take more than PROGRESS_AFTER seconds, judged from
    the pace after its first report (the first may include compiling the kernels)."""

    def __init__(self, enabled: bool, what: str) -> None:
        self.enabled, self.what = enabled, what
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


class _Runner:
    """The Python around the kernels: limits and events, budgets, progress, Ctrl-C."""

    def __init__(self, sim: _Simulation, limits: Array, mode: str, max_speed: float,
                 max_steps: int, deadline: float, progress: _Progress) -> None:  # fmt: skip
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

    results: list[_Member]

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
                raise _Stop(BLEW_UP, t_a, f"blew up between t = {t_a:.6g} and {t_b:.6g} s: {why}")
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
                y_hi = y_hi.copy()
                for j in joints:
                    name, _, lim = self.side(int(j), y_hi)
                    y_hi[j] = lim
                    res.events.append(Event(t_star, int(j) + 1, "stopped", name, member))
                res.status = LIMIT_STOP
                names = ", ".join(
                    f"joint {e.joint} at its {e.side} limit" for e in res.events[-len(joints) :]
                )
                res.message = f"stopped at t = {t_star:.6g} s: {names} (joint_limits='stop')"
                res.extra = (t_star, y_hi)
                return y_hi, True
            y = self.impact(t_star, y_hi, lock, member, joints)
            t_a = t_star
            self.anchors.append((t_a, y.copy(), lock.copy()))
        raise _Stop(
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

    def stop(self, member: int, stop: _Stop) -> None:
        res = self.results[member]
        res.status, res.message = stop.status, stop.message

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
class _FixedRun(_Runner):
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
        self.OUT = np.full((B, len(ks), m + 2 * self.n), np.nan)  # + each sample's qdd, tau
        self.OUT[:, 0, :m] = Y0
        self.Y = Y0.copy()
        self.LOCK = np.zeros((B, self.n))
        self.K = np.zeros(B, dtype=np.int64)
        self.INFO = np.zeros((B, 3), dtype=np.int64)
        self.count = np.ones(B, dtype=np.int64)
        self.results = [_Member() for _ in range(B)]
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
            self.OUT[b, r, : self.Y.shape[1]] = self.Y[b]
            self.count[b] = r + 1

    def finish(self, b: int) -> None:
        self.finished[b] = True
        self.K[b] = np.iinfo(np.int64).max // 2  # the kernel passes it by

    def work(self, lo: int, hi: int) -> int:
        try:
            self._work(lo, hi)
        except KeyboardInterrupt:
            self.cancel.set()
            raise
        return 0

    def _work(self, lo: int, hi: int) -> None:
        sim, ig = self.sim, self.sim.ig
        grid = (float(self.h), float(self.duration), int(self.steps))
        while not self.finished[lo:hi].all():
            live = [b for b in range(lo, hi) if not self.finished[b]]
            if any(self.budget(b, self.time(int(self.K[b]))) for b in live):
                for b in live:
                    if self.results[b].status == COMPLETED:
                        self.budget(b, self.time(int(self.K[b])))
                    self.finish(b)
                return
            base = min(int(self.K[b]) for b in live)
            until = min(self.steps, base + self.chunk)
            t0 = time.perf_counter()
            if sim.compiled:
                ig.run(sim.plant, sim.src, sim.code, sim.tab, self.limits, self.mode_code,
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
            self.stop(b, _Stop(SINGULAR, t, _singular_message(t, self.Y[b, : self.n])))
        elif status == ig.BLOWUP:
            t1 = self.time(k + 1)
            self.stop(b, _Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: joint "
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
        except _Stop as s:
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
                    raise _Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: {why}")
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
        except _Stop as s:
            self.stop(b, s)
            self.finish(b)
        self.results[b].steps = k


# ------------------------------------------------------------- compiled adaptive runs
class _CompiledRK45(_Runner):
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
        self.results = [_Member() for _ in range(B)]
        self.finished = np.zeros(B, dtype=bool)
        self.chunk = 32

    def work(self, lo: int, hi: int) -> int:
        try:
            self._work(lo, hi)
        except KeyboardInterrupt:
            self.cancel.set()
            raise
        return 0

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
            self.stop(b, _Stop(SINGULAR, t, _singular_message(t, self.Y[b, : self.n])))
        elif status == ig.TOO_SMALL:
            why = "the state blows up, or the problem is stiff: try 'Radau' or 'LSODA'"
            msg = f"RK45 failed at t = {t:.6g} s: its step fell below the smallest allowed ({why})"
            self.stop(b, _Stop(FAILED, t, msg))
        elif status == ig.BLOWUP:
            t1 = float(self.STATE[b, 2])
            why = f"joint {joint + 1} (not finite or past max_speed={self.max_speed:g})"
            self.stop(b, _Stop(BLEW_UP, t, f"blew up between t = {t:.6g} and {t1:.6g} s: {why}"))
        else:  # LIMIT: handled here, the samples within the step filled from known states
            t1 = float(self.STATE[b, 2])
            try:
                y, stopped = self.cross(b, t, t1, self.Y[b].copy(), self.LOCK[b])
            except _Stop as s:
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
class _AdaptiveRun(_Runner):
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
                    raise _Stop(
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
                    y_star = y_star.copy()
                    for j in joints:
                        name, _, lim = self.side(int(j), y_star)
                        y_star[j] = lim
                        res.events.append(Event(t_star, int(j) + 1, "stopped", name, b))
                    res.status = LIMIT_STOP
                    names = ", ".join(
                        f"joint {e.joint} at its {e.side} limit" for e in res.events[-len(joints) :]
                    )
                    res.message = f"stopped at t = {t_star:.6g} s: {names} (joint_limits='stop')"
                    res.extra = (t_star, y_star)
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
        except _Stop as s:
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


# ------------------------------------------------------------------------------ simulate
def simulate(
    robot: Robot,
    q0: ArrayLike,
    qd0: ArrayLike | None = None,
    *,
    duration: float,
    tau: Any = None,
    method: str = "RK45",
    dt: float | None = None,
    t_eval: ArrayLike | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    substeps: int = 1,
    friction: bool = True,
    armature: bool = True,
    coulomb_speed: float = 1e-2,
    joint_limits: str = "stop",
    max_speed: float = 1e4,
    max_steps: int = 1_000_000,
    max_time: float | None = 300.0,
    energy_tol: float | None = None,
    progress: bool = True,
) -> Trajectory:
    """Solve the equations of motion ``D(q) qdd + C(q, qd) qd + g(q) = tau`` from ``q(0) =
    q0``, ``qd(0) = qd0`` over ``[0, duration]`` (notes §5).

    Args:
        robot: the manipulator (every link with inertial parameters).
        q0: initial joint values ``(n,)``, or ``(B, n)`` for a batch of B runs.
        qd0: initial joint velocities, shaped as q0 (default zero).
        duration: ``t_f`` > 0, s.
        tau: the joint torques (forces): None (zero), a constant ``(n,)``, samples
            ``(t_i (m,), tau_i (m, n))`` interpolated linearly (held outside), a callable
            ``tau(t, q, qd) -> (n,)`` (Python, called at every stage), or a controller
            (:class:`PD`, :class:`PDGravity`, :class:`ComputedTorque`).
        method: ``"RK45"``, ``"DOP853"``, ``"RK23"``, ``"Radau"``, ``"BDF"``, ``"LSODA"``
            (scipy's adaptive solvers, at ``rtol``, ``atol``), or the compiled fixed-step
            ``"rk4"`` and ``"semi-implicit-euler"`` (step ``dt / substeps``).
        dt: the output sample spacing, s (samples at 0, dt, 2 dt, ..., and ``duration``);
            for the fixed-step methods also their step (default 1 ms). Adaptive methods
            without dt or t_eval give their own steps (a batch: 1001 samples).
        t_eval: sample times for the adaptive methods, increasing in ``[0, duration]``
            (``duration`` is added when missing).
        rtol, atol: the adaptive solvers' tolerances.
        substeps: fixed-step methods: steps per sample.
        friction, armature: the robot's friction (viscous and Coulomb) and armature, as in
            :func:`armkit.forward_dynamics`; False leaves them out.
        coulomb_speed: the Coulomb term is ``coulomb tanh(qd / coulomb_speed)``: within a
            few ``coulomb_speed`` (rad/s, m/s) of rest it grows smoothly instead of jumping
            (0: the bare sign, which makes adaptive solvers crawl).
        joint_limits: what a joint reaching its limit (``Link.qlim``) does: ``"stop"`` the
            run there (the last sample at the event), ``"clamp"`` it (an inelastic stop:
            the joint is held at the limit until the dynamics pull it away), or
            ``"ignore"`` the limits.
        max_speed: a joint speed past it counts as a blow-up and stops the run.
        max_steps: the adaptive solvers' step budget per run (a stiff problem runs out of
            it and says so); the fixed-step methods refuse a grid of more steps.
        max_time: wall-clock budget in seconds for the whole call (None: none).
        energy_tol: the relative energy balance (or drift) the run must hold to count as
            ``ok`` (default: ``1e3 max(rtol, atol)`` for the adaptive solvers, 1e-4 for
            rk4, 1e-2 for semi-implicit Euler).
        progress: show a progress bar (tqdm, on stderr) for a run expected to take more
            than about 2 s.

    Returns:
        A :class:`Trajectory`. A run that blows up, meets a singular D or runs out of a
        budget stops there and keeps its samples; its ``status`` and ``message`` say why,
        and a :class:`SimulationWarning` is issued.

    Raises:
        InputError: wrong shapes or values; a callable that raises or returns the wrong
            shape or a non-finite value (the message gives t).
        ModelError: a link without inertial parameters.
    """
    t_start = time.perf_counter()
    check_robot(robot)
    require_masses(robot, "simulate")
    n = robot.n
    Q0, bshape = joint_array(robot, q0, "q0")
    if len(bshape) > 1:
        raise InputError(f"q0 must have shape ({n},) or (B, {n}) for a batch; got {np.shape(q0)}")
    batch = len(bshape) == 1
    B = Q0.shape[0]
    if B == 0:
        raise InputError("q0 holds no initial state (shape (0, n))")
    if qd0 is None:
        QD0 = np.zeros_like(Q0)
    else:
        QD0_, qshape = joint_array(robot, qd0, "qd0")
        if len(qshape) > 1 or (qshape and qshape[0] not in (1, B)):
            raise InputError(
                f"qd0 must have shape ({n},) or ({B}, {n}) like q0; got {np.shape(qd0)}"
            )
        QD0 = np.broadcast_to(QD0_, Q0.shape).copy()
    duration = _number(duration, "duration")
    if not isinstance(method, str) or method not in ADAPTIVE + FIXED:
        raise InputError(
            f"unknown method {method!r}: the adaptive {', '.join(ADAPTIVE)} or the "
            f"fixed-step {', '.join(FIXED)}"
        )
    if not isinstance(joint_limits, str) or joint_limits not in LIMIT_MODES:
        raise InputError(
            f"joint_limits must be one of {', '.join(LIMIT_MODES)}; got {joint_limits!r}"
        )
    for name, flag in (("friction", friction), ("armature", armature), ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"{name} must be True or False; got {flag!r}")
    fixed = method in FIXED
    if dt is not None:
        dt = _number(dt, "dt")
        if dt > duration:
            raise InputError(f"dt = {dt:g} s is longer than the duration ({duration:g} s)")
    if fixed and dt is None:
        dt = min(1e-3, duration)
    if (
        isinstance(substeps, (bool, np.bool_))
        or not isinstance(substeps, (int, np.integer))
        or substeps < 1
    ):
        raise InputError(f"substeps must be an integer >= 1; got {substeps!r}")
    rtol, atol = _number(rtol, "rtol"), _number(atol, "atol")
    coulomb_speed = _number(coulomb_speed, "coulomb_speed", allow_zero=True)
    max_speed = _number(max_speed, "max_speed")
    if (
        isinstance(max_steps, (bool, np.bool_))
        or not isinstance(max_steps, (int, np.integer))
        or max_steps < 1
    ):
        raise InputError(f"max_steps must be an integer >= 1; got {max_steps!r}")
    deadline = math.inf if max_time is None else t_start + _number(max_time, "max_time")
    T_eval = None
    if t_eval is not None:
        if fixed:
            raise InputError(
                f"t_eval is for the adaptive methods; {method!r} samples every dt (substeps= "
                "steps between samples)"
            )
        T_eval = as_float_array(t_eval, "t_eval").ravel()
        if T_eval.size == 0 or not np.isfinite(T_eval).all():
            raise InputError("t_eval must be finite sample times")
        if np.any(np.diff(T_eval) <= 0) or T_eval[0] < 0 or T_eval[-1] > duration:
            raise InputError(f"t_eval must increase strictly within [0, duration = {duration:g}]")
        if T_eval[-1] != duration:
            T_eval = np.append(T_eval, duration)
    elif dt is not None and not fixed:
        T_eval = _grid(duration, dt)
    elif batch and not fixed:
        T_eval = np.linspace(0.0, duration, 1001)
    if fixed:
        steps = math.ceil(duration / (dt / substeps) - 1e-9)
        if steps > max_steps:
            raise InputError(
                f"{method} at dt = {dt:g} s (substeps={substeps}) over {duration:g} s is "
                f"{steps:,} steps, more than max_steps={max_steps:,}; raise max_steps"
            )
    if energy_tol is None:
        energy_tol = {"rk4": 1e-4, "semi-implicit-euler": 1e-2}.get(
            method, min(1e-2, max(1e-12, 1e3 * max(rtol, atol)))
        )
    energy_tol = _number(energy_tol, "energy_tol")

    with announce("simulate"):
        sim = _Simulation.build(robot, Q0, QD0, duration, tau, method, dt, friction=friction,
                                armature=armature, coulomb_speed=coulomb_speed)  # fmt: skip
    Y0 = np.zeros((B, 2 * n + 2))
    Y0[:, :n], Y0[:, n : 2 * n] = Q0, QD0
    limits = np.ascontiguousarray(robot.qlim, dtype=float)
    if joint_limits != "ignore":
        outside = (Q0 < limits[:, 0]) | (Q0 > limits[:, 1])
        if outside.any():
            b, j = np.argwhere(outside)[0]
            where = f"q0[{b}, {j}]" if batch else f"q0[{j}]"
            raise InputError(
                f"{where} = {Q0[b, j]:.6g} is outside joint {j + 1}'s limits "
                f"[{limits[j, 0]:.6g}, {limits[j, 1]:.6g}] (joint_limits='ignore' to run anyway)"
            )
    bar = _Progress(bool(progress), "simulate")
    runner_cls = _FixedRun if fixed else _AdaptiveRun
    runner = runner_cls(sim, limits, joint_limits, max_speed, max_steps, deadline, bar)
    was = _batch.progress_enabled
    try:
        if fixed:
            runner.setup(Y0, duration, float(dt), int(substeps))
            if not progress:
                _batch.progress_enabled = False
            if B == 1 or not sim.compiled:  # a Python torque: one member at a time
                runner.work(0, B)
            else:
                run_batch("simulate", runner.work, B)
            T, members = runner.T, runner.results
            OUT, count = runner.OUT, runner.count
        elif method == "RK45" and sim.compiled:
            runner = _CompiledRK45(sim, limits, joint_limits, max_speed, max_steps, deadline, bar)
            runner.setup(Y0, duration, T_eval, rtol, atol)
            if not progress:
                _batch.progress_enabled = False
            if B == 1:
                runner.work(0, 1)
            else:
                run_batch("simulate", runner.work, B)
            members, count = runner.results, runner.NEXT.copy()
            T = runner.OUT[0, : count[0], 0] if T_eval is None else T_eval
            OUT = np.ascontiguousarray(runner.OUT[:, : len(T), 1:])
        else:
            runner.results = [_Member() for _ in range(B)]
            series = [
                runner.member(b, Y0[b], duration, T_eval, method, rtol, atol, B) for b in range(B)
            ]
            members = runner.results
            if T_eval is None:
                T = np.array(series[0][0])
                OUT = np.array(series[0][1])[None]
                count = np.array([len(T)])
            else:
                T = T_eval
                OUT = np.full((B, len(T), 2 * n + 2), np.nan)
                count = np.zeros(B, dtype=np.int64)
                for b, (_, ys) in enumerate(series):
                    OUT[b, : len(ys)] = ys
                    count[b] = len(ys)
    finally:
        _batch.progress_enabled = was
        bar.close()
    if (
        not batch
        and members[0].extra is not None
        and (fixed or T_eval is not None or method == "RK45")
    ):
        # a stop between two samples: the event is the last sample
        t_x, y_x = members[0].extra
        k = int(count[0])
        T = np.append(T[:k], t_x)
        row = np.full((1, 1, OUT.shape[2]), np.nan)
        row[0, 0, : len(y_x)] = y_x
        OUT = np.concatenate([OUT[:, :k], row], axis=1)
        count = np.array([k + 1])
    if not batch:
        T, OUT = T[: count[0]], OUT[:, : count[0]]
    return _assemble(robot, sim, T, OUT, count, members, Y0, batch, method, dt, rtol, atol,
                     joint_limits, duration, energy_tol, time.perf_counter() - t_start)  # fmt: skip


def _grid(duration: float, dt: float) -> Array:
    """0, dt, 2 dt, ... and ``duration`` (the last interval possibly shorter)."""
    k = math.floor(duration / dt + 1e-9)
    T = np.arange(k + 1) * dt
    T = T[T < duration * (1 - 1e-12)] if k * dt >= duration * (1 - 1e-12) else T
    return np.append(T, duration)


def _locks_at(T: Array, events: list[Event], n: int) -> Array:
    """The held joints (+1 upper, -1 lower, 0 free) at each sample time, from the events."""
    LOCK = np.zeros((len(T), n))
    for e in sorted(events, key=lambda e: e.t):
        sign = 1.0 if e.side == "upper" else -1.0
        if e.what == "held":
            LOCK[T >= e.t, e.joint - 1] = sign
        elif e.what == "released":
            LOCK[T > e.t, e.joint - 1] = 0.0
    return LOCK


def _assemble(robot, sim, T, OUT, count, members, Y0, batch, method, dt, rtol, atol,
              joint_limits, duration, energy_tol, elapsed) -> Trajectory:  # fmt: skip
    from .dynamics import kinetic_energy, potential_energy

    n = robot.n
    m = 2 * n + 2
    B, k, width = OUT.shape
    valid = np.arange(k)[None, :] < count[:, None]  # (B, k)
    rows = np.argwhere(valid)
    Wv = OUT[valid]  # (N, width): the states, and qdd and tau where the kernel gave them
    Yv = np.ascontiguousarray(Wv[:, :m])
    Tv = T[rows[:, 1]]
    LOCK = np.zeros((len(Yv), n))
    for b in range(B):
        if members[b].events:
            sel = rows[:, 0] == b
            LOCK[sel] = _locks_at(Tv[sel], members[b].events, n)
    if width > m:
        QDD, TAU = Wv[:, m : m + n].copy(), Wv[:, m + n :].copy()
        todo = np.flatnonzero(np.isnan(QDD).any(axis=1))
    else:
        QDD, TAU = np.empty((len(Yv), n)), np.empty((len(Yv), n))
        todo = np.arange(len(Yv))
    if len(todo):
        QDD[todo], TAU[todo] = sim.sample(Tv[todo], Yv[todo], LOCK[todo])
    K = kinetic_energy(robot, Yv[:, :n], Yv[:, n : 2 * n], armature=sim.armature)
    P = potential_energy(robot, Yv[:, :n])
    first = np.flatnonzero(rows[:, 1] == 0)
    if len(first) == B and np.all(Tv[first] == 0.0) and np.array_equal(Yv[first], Y0):
        E0 = (K + P)[first]  # the first samples are the start
    else:
        K0 = kinetic_energy(robot, Y0[:, :n], Y0[:, n : 2 * n], armature=sim.armature)
        E0 = K0 + potential_energy(robot, Y0[:, :n])  # (B,)

    def full(values: Array, width: int | None) -> Array:
        shape = (B, k) if width is None else (B, k, width)
        out = np.full(shape, np.nan)
        out[valid] = values
        return out if batch else out[0]

    E = K + P
    W, Wf = Yv[:, 2 * n], Yv[:, 2 * n + 1]
    resid = (E - E0[rows[:, 0]]) - (W - Wf)
    moved = [np.abs(E - E0[rows[:, 0]]), np.abs(W), np.abs(Wf), K]
    floor = 1e-9 * max(1.0, float(np.max(np.abs(P))) if len(P) else 1.0)
    scale = max(floor, *(float(a.max()) if len(a) else 0.0 for a in moved))
    drift = float(np.max(np.abs(resid))) if len(resid) else 0.0
    events = [e for mem in members for e in mem.events]
    passive = sim.passive and not sim.rubbing and not any(e.what == "held" for e in events)
    relative = drift / scale
    balance = EnergyBalance(passive, full(resid, None), drift, scale, relative, float(energy_tol),
                            relative <= energy_tol)  # fmt: skip
    status = tuple(mem.status for mem in members)
    messages = [m_.message for m_ in members if m_.message]
    if all(s == COMPLETED for s in status):
        message = f"completed: {duration:g} s" + (f" for all {B} runs" if batch else "")
    elif batch:
        bad = [(b, mem) for b, mem in enumerate(members) if mem.status != COMPLETED]
        message = f"{len(bad)} of {B} runs stopped early; first [{bad[0][0]}]: {bad[0][1].message}"
    else:
        message = messages[0] if messages else status[0]
    failed = [s for s in status if s not in (COMPLETED, LIMIT_STOP)]
    if failed:
        warnings.warn(f"armkit.simulate: {message}", SimulationWarning, stacklevel=3)
    return Trajectory(
        t=np.asarray(T, dtype=float), q=full(Yv[:, :n], n), qd=full(Yv[:, n : 2 * n], n),
        qdd=full(QDD, n), tau=full(TAU, n), energy=full(E, None), work=full(W, None),
        dissipated=full(Wf, None), energy_balance=balance, status=status, message=message,
        count=count.astype(np.int64), events=tuple(sorted(events, key=lambda e: (e.t, e.member))),
        method=method, dt=dt, rtol=rtol, atol=atol, joint_limits=joint_limits,
        duration=duration, steps=int(sum(mem.steps for mem in members)), elapsed=elapsed,
        robot=robot,
    )  # fmt: skip
