"""Simulation (notes §5): given q(0), qd(0) and tau(t) on [0, t_f], solve the n coupled ODEs
``D(q) qdd + C(q, qd) qd + g(q) = tau`` for q(t), qd(t) and qdd(t).

:func:`simulate` integrates the state ``[q; qd]`` with ``qdd`` from the forward-dynamics
kernel's steps (composed as ``armkit.forward_dynamics`` composes them), by one of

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

import math
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _batch
from ._dispatch import announce, kernels, run_batch
from ._inputs import as_float_array, check_robot, joint_array, require_masses
from ._simrun import AdaptiveRun, CompiledRK45, FixedRun, Member, Progress, Simulation, number
from .controllers import PD, ComputedTorque, PDGravity
from .errors import InputError, brief
from .model import Robot
from .scale.hook import dask_input, simulate_blocks
from .trajectory import (
    COMPLETED,
    FIXED,
    LIMIT_STOP,
    EnergyBalance,
    Event,
    SimulationWarning,
    Trajectory,
)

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
LIMIT_MODES = ("stop", "clamp", "ignore")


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
    if dask_input(q0, qd0, tau):  # runs on a Dask cluster (armkit.scale.simulation)
        return simulate_blocks(locals())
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
    duration = number(duration, "duration")
    if not isinstance(method, str) or method not in ADAPTIVE + FIXED:
        raise InputError(
            f"unknown method {brief(method)}: the adaptive {', '.join(ADAPTIVE)} or the "
            f"fixed-step {', '.join(FIXED)}"
        )
    if not isinstance(joint_limits, str) or joint_limits not in LIMIT_MODES:
        raise InputError(
            f"joint_limits must be one of {', '.join(LIMIT_MODES)}; got {brief(joint_limits)}"
        )
    for name, flag in (("friction", friction), ("armature", armature), ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"{name} must be True or False; got {brief(flag)}")
    fixed = method in FIXED
    if dt is not None:
        dt = number(dt, "dt")
        if dt > duration:
            raise InputError(f"dt = {dt:g} s is longer than the duration ({duration:g} s)")
    if fixed and dt is None:
        dt = min(1e-3, duration)
    if (
        isinstance(substeps, (bool, np.bool_))
        or not isinstance(substeps, (int, np.integer))
        or substeps < 1
    ):
        raise InputError(f"substeps must be an integer >= 1; got {brief(substeps)}")
    rtol, atol = number(rtol, "rtol"), number(atol, "atol")
    coulomb_speed = number(coulomb_speed, "coulomb_speed", allow_zero=True)
    max_speed = number(max_speed, "max_speed")
    if (
        isinstance(max_steps, (bool, np.bool_))
        or not isinstance(max_steps, (int, np.integer))
        or max_steps < 1
    ):
        raise InputError(f"max_steps must be an integer >= 1; got {brief(max_steps)}")
    deadline = math.inf if max_time is None else t_start + number(max_time, "max_time")
    T_eval = None
    if t_eval is not None:
        if fixed:
            raise InputError(
                f"t_eval is for the adaptive methods; {brief(method)} samples every dt (substeps= "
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
        if not duration / dt <= max_steps:
            raise InputError(
                f"dt = {dt:g} s over {duration:g} s is {duration / dt:.3g} samples, more than "
                f"max_steps={max_steps:,}; take a larger dt or raise max_steps"
            )
        T_eval = _grid(duration, dt)
    elif batch and not fixed:
        T_eval = np.linspace(0.0, duration, 1001)
    if fixed:
        ratio = duration / (dt / substeps)  # may be inf for a huge duration
        if not ratio <= max_steps:
            raise InputError(
                f"{method} at dt = {dt:g} s (substeps={substeps}) over {duration:g} s is "
                f"{ratio:.3g} steps, more than max_steps={max_steps:,}; raise max_steps"
            )
    if energy_tol is None:
        energy_tol = {"rk4": 1e-4, "semi-implicit-euler": 1e-2}.get(
            method, min(1e-2, max(1e-12, 1e3 * max(rtol, atol)))
        )
    energy_tol = number(energy_tol, "energy_tol")

    with announce("simulate"):
        sim = Simulation.build(robot, Q0, QD0, duration, tau, method, dt, friction=friction,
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
    bar = Progress(bool(progress), "simulate")
    runner_cls = FixedRun if fixed else AdaptiveRun
    runner = runner_cls(sim, limits, joint_limits, max_speed, max_steps, deadline, bar)
    was = _batch.progress_enabled
    try:
        if fixed:
            runner.setup(Y0, duration, float(dt), int(substeps))
            if not progress:
                _batch.progress_enabled = False
            if B == 1 or not sim.compiled:  # a Python torque: one member at a time
                runner.work(0, B)
            else:  # chunks of one block of lanes each, so that every core has its share
                run_batch("simulate", runner.work, B, max_rows=kernels().lanes.LANES)
            T, members = runner.T, runner.results
            OUT, count = runner.OUT, runner.count
        elif method == "RK45" and sim.compiled:
            runner = CompiledRK45(sim, limits, joint_limits, max_speed, max_steps, deadline, bar)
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
            runner.results = [Member() for _ in range(B)]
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
    whole = bool(valid.all())  # every run has every sample: the results are views of OUT
    # (N, width): the states, and qdd and tau where the kernel gave them
    Wv = OUT.reshape(B * k, width) if whole else OUT[valid]
    Yv = Wv[:, :m]
    N = len(Yv)
    rows = None if whole else np.argwhere(valid)  # (run, sample) of each row of Wv

    def run_and_sample(i: Array) -> tuple[Array, Array]:
        return (i // k, i % k) if whole else (rows[i, 0], rows[i, 1])

    LOCK = None  # the held joints at each row, when some run has events
    for b in range(B):
        if members[b].events:
            LOCK = np.zeros((N, n)) if LOCK is None else LOCK
            sel = np.flatnonzero(run_and_sample(np.arange(N))[0] == b)
            LOCK[sel] = _locks_at(T[run_and_sample(sel)[1]], members[b].events, n)
    if width > m:
        QDD, TAU = Wv[:, m : m + n], Wv[:, m + n : m + 2 * n]
        todo = np.flatnonzero(np.isnan(QDD[:, 0]))  # the kernel writes a row whole, or not
    else:
        QDD, TAU = np.empty((len(Yv), n)), np.empty((len(Yv), n))
        todo = np.arange(len(Yv))
    if len(todo):
        held = np.zeros((len(todo), n)) if LOCK is None else LOCK[todo]
        QDD[todo], TAU[todo] = sim.sample(T[run_and_sample(todo)[1]], Yv[todo], held)
    if width == m + 2 * n + 2:  # the kernel gave K and P at its samples; the others here
        K, P = Wv[:, m + 2 * n], Wv[:, m + 2 * n + 1]
        rest = np.flatnonzero(np.isnan(K))
    else:
        K, P = np.empty(len(Yv)), np.empty(len(Yv))
        rest = np.arange(len(Yv))
    if len(rest):
        Yr = Yv[rest]
        K[rest] = kinetic_energy(robot, Yr[:, :n], Yr[:, n : 2 * n], armature=sim.armature)
        P[rest] = potential_energy(robot, Yr[:, :n])
    first = np.arange(B) * k if whole else np.flatnonzero(rows[:, 1] == 0)
    if len(first) == B and T[0] == 0.0 and np.array_equal(Yv[first], Y0):
        E0 = (K + P)[first]  # the first samples are the start
    else:
        K0 = kinetic_energy(robot, Y0[:, :n], Y0[:, n : 2 * n], armature=sim.armature)
        E0 = K0 + potential_energy(robot, Y0[:, :n])  # (B,)

    def full(values: Array, width: int | None) -> Array:
        shape = (B, k) if width is None else (B, k, width)
        if whole:
            out = values.reshape(shape)
        else:
            out = np.full(shape, np.nan)
            out[valid] = values
        return out if batch else out[0]

    W, Wf = Yv[:, 2 * n], Yv[:, 2 * n + 1]
    E, resid = np.empty(len(K)), np.empty(len(K))
    drift, moved, peak = sim.ig.energy_balance(
        K, P, W, Wf, E0 if whole else E0[rows[:, 0]], k if whole else -1, E, resid
    )
    scale = max(1e-9 * max(1.0, peak), moved)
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
