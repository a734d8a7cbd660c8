"""The arguments of one :func:`armkit.simulate` call, checked: :func:`plan` makes the
:class:`Plan` every other piece reads (or raises the InputError that names what is wrong)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._inputs import as_float_array, check_robot, flag, joint_array, number, require_masses
from .._simlayout import columns
from ..errors import InputError, brief
from ..model import Robot
from ..trajectory import FIXED

Array = NDArray[np.float64]

ADAPTIVE = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
LIMIT_MODES = ("stop", "clamp", "ignore")


@dataclass(frozen=True, eq=False)
class Plan:
    """What to run: B initial states ``Q0``, ``QD0`` (B, n), the method, its steps or
    samples, tolerances, limits and budgets (``simulate``'s arguments, checked)."""

    robot: Robot
    Q0: Array
    QD0: Array
    batch: bool
    duration: float
    method: str
    dt: float | None
    substeps: int
    T_eval: Array | None
    rtol: float
    atol: float
    friction: bool
    armature: bool
    coulomb_speed: float
    joint_limits: str
    max_speed: float
    max_steps: int
    deadline: float
    energy_tol: float
    progress: bool

    @property
    def fixed(self) -> bool:
        return self.method in FIXED

    @property
    def B(self) -> int:
        return self.Q0.shape[0]

    @cached_property
    def start(self) -> Array:
        """The start states ``y(0) = [q0; qd0; 0; 0]`` (B, state); a run's arrays are copies."""
        n = self.robot.n
        c = columns(n)
        Y0 = np.zeros((self.B, c.state))
        Y0[:, c.q : c.q + n], Y0[:, c.qd : c.qd + n] = self.Q0, self.QD0
        return Y0

    @cached_property
    def limits(self) -> Array:
        return np.ascontiguousarray(self.robot.qlim, dtype=float)


def plan(robot: Robot, q0: Any, qd0: Any, started: float, **kw: Any) -> Plan:
    """The :class:`Plan` of ``simulate(robot, q0, qd0, **kw)`` called at ``started``
    (``time.perf_counter``)."""
    check_robot(robot)
    require_masses(robot, "simulate")
    Q0, QD0, batch = initial_states(robot, q0, qd0)
    duration = positive(kw["duration"], "duration")
    method, joint_limits = kw["method"], kw["joint_limits"]
    if not isinstance(method, str) or method not in ADAPTIVE + FIXED:
        raise InputError(
            f"unknown method {brief(method)}: the adaptive {', '.join(ADAPTIVE)} or the "
            f"fixed-step {', '.join(FIXED)}"
        )
    if not isinstance(joint_limits, str) or joint_limits not in LIMIT_MODES:
        raise InputError(
            f"joint_limits must be one of {', '.join(LIMIT_MODES)}; got {brief(joint_limits)}"
        )
    flags = {name: flag(kw[name], name) for name in ("friction", "armature", "progress")}
    fixed = method in FIXED
    dt = step_length(kw["dt"], duration, fixed)
    substeps, max_steps = count(kw["substeps"], "substeps"), count(kw["max_steps"], "max_steps")
    rtol, atol = positive(kw["rtol"], "rtol"), positive(kw["atol"], "atol")
    coulomb_speed = number(kw["coulomb_speed"], "coulomb_speed", minimum=0.0, terse=True)
    max_speed = positive(kw["max_speed"], "max_speed")
    max_time = kw["max_time"]
    deadline = math.inf if max_time is None else started + positive(max_time, "max_time")
    T_eval = samples(kw["t_eval"], method, duration, dt, max_steps, batch)
    if fixed:
        ratio = duration / (dt / substeps)  # may be inf for a huge duration
        if not ratio <= max_steps:
            raise InputError(
                f"{method} at dt = {dt:g} s (substeps={substeps}) over {duration:g} s is "
                f"{ratio:.3g} steps, more than max_steps={max_steps:,}; raise max_steps"
            )
    energy_tol = kw["energy_tol"]
    if energy_tol is None:
        energy_tol = {"rk4": 1e-4, "semi-implicit-euler": 1e-2}.get(
            method, min(1e-2, max(1e-12, 1e3 * max(rtol, atol)))
        )
    within_limits(robot, Q0, joint_limits, batch)
    return Plan(robot, Q0, QD0, batch, duration, method, dt, substeps, T_eval, rtol, atol,
                flags["friction"], flags["armature"], coulomb_speed, joint_limits, max_speed,
                max_steps, deadline, positive(energy_tol, "energy_tol"),
                flags["progress"])  # fmt: skip


def positive(x: Any, name: str) -> float:
    return number(x, name, above=0.0, terse=True)


def count(x: Any, name: str) -> int:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)) or x < 1:
        raise InputError(f"{name} must be an integer >= 1; got {brief(x)}")
    return int(x)


def initial_states(robot: Robot, q0: Any, qd0: Any) -> tuple[Array, Array, bool]:
    """``(Q0, QD0, batch)``: q0 ``(n,)`` or ``(B, n)``, qd0 (default zero) as q0 or one
    row for all."""
    n = robot.n
    Q0, bshape = joint_array(robot, q0, "q0")
    if len(bshape) > 1:
        raise InputError(f"q0 must have shape ({n},) or (B, {n}) for a batch; got {np.shape(q0)}")
    B = Q0.shape[0]
    if B == 0:
        raise InputError("q0 holds no initial state (shape (0, n))")
    if qd0 is None:
        return Q0, np.zeros_like(Q0), len(bshape) == 1
    QD0, qshape = joint_array(robot, qd0, "qd0")
    if len(qshape) > 1 or (qshape and qshape[0] not in (1, B)):
        raise InputError(f"qd0 must have shape ({n},) or ({B}, {n}) like q0; got {np.shape(qd0)}")
    return Q0, np.broadcast_to(QD0, Q0.shape).copy(), len(bshape) == 1


def step_length(dt: Any, duration: float, fixed: bool) -> float | None:
    """dt, checked (default 1 ms, or the duration if shorter, for the fixed-step methods)."""
    if dt is not None:
        dt = positive(dt, "dt")
        if dt > duration:
            raise InputError(f"dt = {dt:g} s is longer than the duration ({duration:g} s)")
    if fixed and dt is None:
        dt = min(1e-3, duration)
    return dt


def samples(t_eval: Any, method: str, duration: float, dt: float | None, max_steps: int,
            batch: bool) -> Array | None:  # fmt: skip
    """The adaptive methods' sample times (None: the solver's own steps)."""
    fixed = method in FIXED
    if t_eval is not None:
        if fixed:
            raise InputError(
                f"t_eval is for the adaptive methods; {brief(method)} samples every dt (substeps= "
                "steps between samples)"
            )
        T = as_float_array(t_eval, "t_eval").ravel()
        if T.size == 0 or not np.isfinite(T).all():
            raise InputError("t_eval must be finite sample times")
        if np.any(np.diff(T) <= 0) or T[0] < 0 or T[-1] > duration:
            raise InputError(f"t_eval must increase strictly within [0, duration = {duration:g}]")
        return T if T[-1] == duration else np.append(T, duration)
    if fixed:
        return None
    if dt is not None:
        if not duration / dt <= max_steps:
            raise InputError(
                f"dt = {dt:g} s over {duration:g} s is {duration / dt:.3g} samples, more than "
                f"max_steps={max_steps:,}; take a larger dt or raise max_steps"
            )
        return grid(duration, dt)
    return np.linspace(0.0, duration, 1001) if batch else None


def grid(duration: float, dt: float) -> Array:
    """0, dt, 2 dt, ... and ``duration`` (the last interval possibly shorter)."""
    k = math.floor(duration / dt + 1e-9)
    T = np.arange(k + 1) * dt
    T = T[T < duration * (1 - 1e-12)] if k * dt >= duration * (1 - 1e-12) else T
    return np.append(T, duration)


def within_limits(robot: Robot, Q0: Array, joint_limits: str, batch: bool) -> None:
    """Refuse a start outside the joint limits (unless they are ignored)."""
    if joint_limits == "ignore":
        return
    limits = robot.qlim
    outside = (Q0 < limits[:, 0]) | (Q0 > limits[:, 1])
    if outside.any():
        b, j = np.argwhere(outside)[0]
        where = f"q0[{b}, {j}]" if batch else f"q0[{j}]"
        raise InputError(
            f"{where} = {Q0[b, j]:.6g} is outside joint {j + 1}'s limits "
            f"[{limits[j, 0]:.6g}, {limits[j, 1]:.6g}] (joint_limits='ignore' to run anyway)"
        )
