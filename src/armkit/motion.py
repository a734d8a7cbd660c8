"""Resolved-rate motion: drive the end effector by integrating velocity kinematics.

At every step the joint velocity is the solution of ``xdot = J qdot`` (notes §1) for the
wanted task velocity plus a correction of the accumulated error,

    qdot = J^+ (xdot_d + K e),     e = [p_d - p; log(R_d R^T)],

integrated with ``q <- q + qdot dt``. The desired pose either moves with a given task
velocity ``xdot_d`` (a twist, or some of its rows) or is a fixed target (``xdot_d = 0``:
the arm converges to it). Joints stop at their limits (the step is solved again for the
other joints), joint speeds are scaled down to ``qd_max`` where the model gives one, and
every step that passes near a singularity is reported.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._inputs import (
    as_float_array,
    check_robot,
    flag,
    joint_array,
    number,
    rigid_transforms,
    row_labels,
    task_rows,
)
from .errors import InputError, brief
from .model import Robot
from .transforms import skew
from .velocity import solve_velocity

__all__ = ["Motion", "resolved_rate"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Motion:
    """A resolved-rate trajectory of ``N`` samples (``N - 1`` steps of ``dt``).

    Attributes:
        t: times, ``(N,)`` s.
        q: configurations, ``(N, n)``.
        qdot: the joint velocity applied after each sample, ``(N, n)`` (last row zero).
        error: ``|e|`` on the task rows at each sample, ``(N,)`` (m and rad).
        condition: condition number of the task Jacobian at each sample, ``(N,)``.
        limited: joints held at a limit during the step from each sample, ``(N, n)`` bool.
        near_singular: indices of the samples where ``condition > cond_warn``.
        reached: target mode: the error fell below ``tol``; velocity mode: the tracking
            error stayed below ``tol`` throughout.
        rows: the task rows controlled.
    """

    t: Array
    q: Array
    qdot: Array
    error: Array
    condition: Array
    limited: NDArray[np.bool_]
    near_singular: tuple[int, ...]
    reached: bool
    rows: tuple[str, ...]

    def explain(self) -> str:
        lines = [
            f"{len(self.t) - 1} steps over {self.t[-1]:.3g} s: final error "
            f"{self.error[-1]:.3g} ({'reached' if self.reached else 'not reached'})"
        ]
        if self.near_singular:
            i = self.near_singular[int(np.argmax(self.condition[list(self.near_singular)]))]
            lines.append(
                f"passed near a singularity at {len(self.near_singular)} samples; worst at "
                f"t = {self.t[i]:.3g} s (condition {self.condition[i]:.3g}, q = "
                f"{np.array2string(self.q[i], precision=3)})"
            )
        if self.limited.any():
            joints = sorted({int(j) + 1 for j in np.flatnonzero(self.limited.any(axis=0))})
            lines.append(f"joints held at a limit: {joints}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.explain()


def _pose_error(T_d: Array, T: Array) -> Array:
    from .ik import pose_error

    return pose_error(T_d, T)


def resolved_rate(
    robot: Robot,
    q0: ArrayLike,
    *,
    target: ArrayLike | None = None,
    xdot: ArrayLike | Callable[[float], ArrayLike] | None = None,
    rows: Any = None,
    dt: float = 0.01,
    duration: float | None = None,
    gain: float = 5.0,
    damping: float | None = None,
    tol: float | None = None,
    cond_warn: float = 1e3,
    joint_limits: bool = True,
    speed_limits: bool = True,
) -> Motion:
    """Integrate ``qdot = J^+ (xdot_d + gain * e)`` from ``q0``.

    Args:
        robot: the manipulator.
        q0: start configuration ``(n,)``.
        target: a fixed goal pose ``T_world_ee (4, 4)``; the motion stops when the error is
            below ``tol`` (or after ``duration``, default 10 s).
        xdot: instead of a target, a task velocity of the end effector to follow: the
            selected rows of a twist ``[v; omega]`` (world axes), constant or a function of
            time; the desired pose starts at ``fk(q0)`` and moves with it for ``duration``
            (default 1 s).
        rows: task rows controlled (default all six; ``"position"`` for position only).
        dt: time step, s.
        gain: ``K`` of the error feedback, 1/s.
        damping: damped least squares throughout (``lambda``); default: the exact
            pseudoinverse, damped automatically only very near a singularity (see
            :func:`armkit.solve_velocity`).
        tol: a target counts as reached when the error is below ``tol`` (default 1e-6);
            a velocity as followed when the error stays below it (default 1e-3).
        cond_warn: samples whose task-Jacobian condition number exceeds this are reported
            in ``near_singular``.
        joint_limits: stop joints at their limits.
        speed_limits: scale ``qdot`` down so that no joint exceeds its ``qd_max``.
    """
    from .kinematics import fk, jacobian

    check_robot(robot)
    Q, bshape = joint_array(robot, q0, "q0")
    if bshape != (1,) and bshape != ():
        raise InputError(f"q0 must be one configuration ({robot.n},); got shape {Q.shape}")
    if (target is None) == (xdot is None):
        raise InputError("give exactly one of target (a pose to reach) or xdot (a velocity)")
    idx = list(task_rows(rows))
    labels = tuple(row_labels(tuple(idx)))
    tol = (1e-6 if target is not None else 1e-3) if tol is None else number(tol, "tol", above=0)
    dt = number(dt, "dt", above=0.0)
    gain = number(gain, "gain", minimum=0.0)
    cond_warn = number(cond_warn, "cond_warn", minimum=1.0)
    joint_limits = flag(joint_limits, "joint_limits")
    speed_limits = flag(speed_limits, "speed_limits")
    if damping is not None:
        damping = number(damping, "damping", minimum=0.0)
    q = Q[0].copy()
    T_d, velocity, duration = _goal(robot, q, target, xdot, duration, labels)
    steps = _step_count(duration, dt)
    n = robot.n
    lim, qd_max = _limits(robot, q, joint_limits, speed_limits)

    ts, qs, qds, errs, conds, lims = [], [], [], [], [], []
    reached = False
    for step in range(steps + 1):
        t = step * dt
        T = fk(robot, q)
        e = _pose_error(T_d, T)[idx]
        J = jacobian(robot, q)[idx]
        err = float(np.hypot.reduce(e)) if e.size else 0.0  # no square overflows
        xd = velocity(t)
        ts.append(t)
        qs.append(q.copy())
        errs.append(err)
        if target is not None and err < tol:
            reached = True
        if not reached and step < steps:
            want = _command(xd, e, gain, t, err)
            qd, held, cond = _within_limits(J, want, q, lim, dt, damping)
            q, qd = _move(q, qd, qd_max, lim, dt, t)
        else:  # the last sample, or the target reached: no step
            qd, held = np.zeros(n), np.zeros(n, dtype=bool)
            cond = float(solve_velocity(J, np.zeros(len(idx))).condition)
        conds.append(cond)
        qds.append(qd)
        lims.append(held)
        if xdot is not None:  # the desired pose moves with the commanded twist
            T_d = _advance(T_d, xd, idx, dt, t)
        if reached:
            break
    if xdot is not None:
        reached = bool(max(errs) < tol)
    return _motion(ts, qs, qds, errs, conds, lims, cond_warn, reached, labels)


def _motion(
    ts: list[float],
    qs: list[Array],
    qds: list[Array],
    errs: list[float],
    conds: list[float],
    lims: list[Array],
    cond_warn: float,
    reached: bool,
    labels: tuple[str, ...],
) -> Motion:
    """The Motion of the samples (time, q, qdot, error, condition number, held joints)."""
    cond_arr = np.array(conds)
    return Motion(
        t=np.array(ts),
        q=np.array(qs),
        qdot=np.array(qds),
        error=np.array(errs),
        condition=cond_arr,
        limited=np.array(lims),
        near_singular=tuple(int(i) for i in np.flatnonzero(cond_arr > cond_warn)),
        reached=bool(reached),
        rows=labels,
    )


#: Most steps of one resolved-rate motion.
MAX_STEPS = 1_000_000


def _goal(
    robot: Robot,
    q: Array,
    target: ArrayLike | None,
    xdot: Any,
    duration: float | None,
    labels: tuple[str, ...],
) -> tuple[Array, Callable[[float], Array], float]:
    """The desired pose to start from (the target's, or ``fk(q0)`` to move with ``xdot``),
    the task velocity to follow as a function of time, and the duration (default 10 s
    to reach a target, 1 s to follow a velocity)."""
    from .kinematics import fk

    if xdot is not None:
        velocity = _velocity_function(xdot, len(labels), labels)
        return fk(robot, q), velocity, number(1.0 if duration is None else duration,
                                               "duration", above=0.0)  # fmt: skip
    T_d = as_float_array(target, "target")
    if T_d.shape != (4, 4) or not np.all(np.isfinite(T_d)):
        raise InputError(f"target must be a finite (4, 4) transform; got shape {T_d.shape}")
    T_d = rigid_transforms(T_d, "target")
    duration = number(10.0 if duration is None else duration, "duration", above=0.0)
    return T_d, lambda t: np.zeros(len(labels)), duration


def _step_count(duration: float, dt: float) -> int:
    """How many steps of ``dt`` make ``duration`` (at most :data:`MAX_STEPS`)."""
    with np.errstate(over="ignore"):
        ratio = duration / dt
    if not ratio <= MAX_STEPS:
        raise InputError(
            f"duration / dt = {ratio:.3g} steps; resolved_rate takes at most "
            f"{MAX_STEPS:,} (a longer dt, or a shorter duration)"
        )
    return int(np.ceil(ratio - 1e-9))


def _limits(robot: Robot, q: Array, joint_limits: bool, speed_limits: bool) -> tuple[Array, Array]:
    """The joint limits ``(n, 2)`` and speed limits ``(n,)`` that hold (infinite where
    not asked for); a start outside the joint limits is refused."""
    n = robot.n
    lim = robot.qlim if joint_limits else np.tile([-np.inf, np.inf], (n, 1))
    outside = (q < lim[:, 0]) | (q > lim[:, 1])
    if outside.any():
        j = int(np.argmax(outside))
        raise InputError(
            f"q0[{j}] = {q[j]:.6g} is outside joint {j + 1}'s limits [{lim[j, 0]:.6g}, "
            f"{lim[j, 1]:.6g}]; start within them (or joint_limits=False)"
        )
    qd_max = np.array([lk.qd_max if lk.qd_max else np.inf for lk in robot.links])
    if not speed_limits:
        qd_max[:] = np.inf
    return lim, qd_max


def _command(xd: Array, e: Array, gain: float, t: float, err: float) -> Array:
    """The commanded task velocity ``xdot_d + gain * e`` (refused beyond float64's range)."""
    with np.errstate(over="ignore", invalid="ignore"):
        want = xd + gain * e
    if not np.all(np.isfinite(want)):
        raise InputError(
            f"resolved_rate: at t = {t:.4g} s the commanded velocity xdot + gain * e is "
            f"beyond float64's range (error {err:.3g}, gain {gain:.3g}): the target is "
            "too far or the gain too large"
        )
    return want


def _move(
    q: Array, qd: Array, qd_max: Array, lim: Array, dt: float, t: float
) -> tuple[Array, Array]:
    """One step: ``qdot`` scaled down so that no joint exceeds its speed limit, then
    ``q + qdot dt`` within the joint limits; returns the new ``q`` and that ``qdot``."""
    worst = np.max(np.abs(qd) / qd_max)
    if worst > 1.0:
        qd = qd / worst
    with np.errstate(over="ignore", invalid="ignore"):
        q = np.clip(q + qd * dt, lim[:, 0], lim[:, 1])
    if not np.all(np.isfinite(q)):
        raise InputError(
            f"resolved_rate: at t = {t:.4g} s the joint values left float64's range "
            f"(|qdot| up to {np.abs(qd).max():.3g}): the task velocity, the gain or "
            "dt is too large"
        )
    return q, qd


def _within_limits(
    J: Array, want: Array, q: Array, lim: Array, dt: float, damping: float | None
) -> tuple[Array, Array, float]:
    """Solve ``J qdot = want`` for one step: a joint that would cross a limit moves onto it
    and stops there, and the step is solved again for the other joints with what is left
    to do. Returns ``qdot``, the held joints and the condition number of the last solve."""
    n = len(q)
    held = np.zeros(n, dtype=bool)
    fixed = np.zeros(n)  # velocities of the held joints (onto their limits)
    for _ in range(n + 1):
        with np.errstate(over="ignore", invalid="ignore"):
            rest = want - J @ fixed
        sol = solve_velocity(np.where(held, 0.0, J), rest, damping=damping)
        qd = np.where(held, fixed, sol.qdot)
        q_next = q + qd * dt
        over = ~held & ((q_next > lim[:, 1]) | (q_next < lim[:, 0]))
        if not over.any():
            break
        bound = np.where(q_next > lim[:, 1], lim[:, 1], lim[:, 0])
        fixed = np.where(over, (bound - q) / dt, fixed)
        held |= over
    return qd, held, float(sol.condition)


def _velocity_function(xdot: Any, m: int, labels: tuple[str, ...]) -> Callable[[float], Array]:
    def check(v: Any) -> Array:
        a = as_float_array(v, "xdot")
        if a.shape == (6,) and m != 6:
            a = a[[["vx", "vy", "vz", "wx", "wy", "wz"].index(lb) for lb in labels]]
        if a.shape != (m,) or not np.all(np.isfinite(a)):
            raise InputError(
                f"xdot must be {m} finite numbers (rows {', '.join(labels)}); got {brief(v)}"
            )
        return a

    if callable(xdot):
        return lambda t: check(xdot(t))
    const = check(xdot)
    return lambda t: const


def _advance(T_d: Array, xd: Array, idx: list[int], dt: float, t: float) -> Array:
    """Move the desired pose by the commanded rows of the twist for ``dt``: ``p += v dt``,
    ``R <- exp([omega dt]x) R`` (rows not controlled do not move); refused beyond
    float64's range."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = _advanced(T_d, xd, idx, dt)
    if not np.all(np.isfinite(out)):
        raise InputError(
            f"resolved_rate: at t = {t:.4g} s the desired pose left float64's range: "
            f"xdot (up to {np.abs(xd).max():.3g}) is too large"
        )
    return out


def _advanced(T_d: Array, xd: Array, idx: list[int], dt: float) -> Array:
    """The desired pose moved by the commanded twist for ``dt`` (:func:`_advance`)."""
    xi = np.zeros(6)
    xi[idx] = xd
    v, w = xi[:3], xi[3:]
    out = T_d.copy()
    out[:3, 3] += v * dt
    th = np.linalg.norm(w) * dt
    if th > 0:
        K = skew(w * dt / th)
        R = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)  # Rodrigues
        out[:3, :3] = R @ T_d[:3, :3]
    return out
