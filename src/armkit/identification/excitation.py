"""Excitation trajectories (Swevers et al., 1997): a motion along which every base
parameter shows in the torques, so that identification is well conditioned.

Each joint follows a finite Fourier series of period T (the duration), ``w = 2 pi / T``:

    q_j(t) = c_j + sum_l  a_jl / (l w) sin(l w t) - b_jl / (l w) cos(l w t)    l = 1..H

so that the motion repeats (measurements over several periods can be averaged). It starts
at rest at the middle of the joint's range: ``qd_j(0) = sum_l a_jl = 0`` and ``qdd_j(0) =
w sum_l l b_jl = 0`` fix the first harmonic's coefficients, ``c_j`` puts ``q_j(0)`` there.
The other coefficients minimise the condition number of the base regressor stacked over
``samples`` points of the period, subject to the joint position limits (less a margin),
the speed limits and, when the robot has them, its torque limits at those points
(``scipy.optimize.minimize``, SLSQP, from the best of ``starts`` random feasible starts).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._inputs import as_float_array, check_robot, flag, integer, number
from ..errors import InputError, brief
from ..model import Robot
from .base import BaseParameters, base_parameters, one_blas_thread
from .regressor import regressor

__all__ = ["Excitation", "excitation_trajectory"]

Array = NDArray[np.float64]
SPEED = 1.0  # rad/s (m/s for a prismatic joint) where a joint gives no qd_max
RANGE = np.pi  # +- rad around 0 where a revolute joint has no limits (prismatic: 0.5 m)


@dataclass(frozen=True, eq=False)
class Excitation:
    """A periodic Fourier-series joint trajectory (the module docstring).

    Attributes:
        robot: the robot it is for; ``duration`` (the period T, s), ``harmonics`` (H).
        center: ``c (n,)``; ``a``, ``b``: the coefficients ``(n, H)``.
        condition: the condition number of the base regressor stacked over ``samples``
            points of the period; ``start_condition`` that of the best random start.
        base: the base parameters the condition is of.
    """

    robot: Robot
    duration: float
    harmonics: int
    center: Array
    a: Array
    b: Array
    condition: float
    start_condition: float
    samples: int
    base: BaseParameters

    @property
    def q0(self) -> Array:
        """``q(0) (n,)``, where the motion starts at rest (the middle of each range)."""
        return self.at(np.zeros(1))[0][0]

    def at(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """``(q, qd, qdd)`` at the times t ``(k,)``, each ``(k, n)``."""
        t = as_float_array(t, "t")
        if t.ndim != 1:
            raise InputError(f"t must be a 1-d array of times; got shape {t.shape}")
        return series(self.center, self.a, self.b, 2 * np.pi / self.duration, t)

    def sampled(self, dt: float) -> tuple[Array, Array, Array, Array]:
        """``(t, q, qd, qdd)`` every dt seconds over one period (t from 0 to the duration)."""
        dt = number(dt, "dt", above=0.0)
        t = np.linspace(0.0, self.duration, round(self.duration / dt) + 1)
        return (t, *self.at(t))

    def controller(self, kp: ArrayLike = 400.0, kd: ArrayLike = 40.0, *,
                   model: Robot | None = None, dt: float = 1e-3) -> object:  # fmt: skip
        """A :class:`armkit.ComputedTorque` that tracks this trajectory in
        :func:`armkit.simulate` (its samples every dt, a cubic spline through them), on
        ``model``'s dynamics (default the robot's: the model one believes before
        identifying it). ``simulate(robot, exc.q0, duration=exc.duration,
        tau=exc.controller())``."""
        from ..controllers import ComputedTorque

        t, q, _, _ = self.sampled(dt)
        return ComputedTorque(kp, kd, target=(t, q), robot=model)


def series(c: Array, a: Array, b: Array, w: float, t: Array) -> tuple[Array, Array, Array]:
    """q, qd, qdd ``(k, n)`` of the Fourier series at the times t ``(k,)``."""
    l = np.arange(1, a.shape[1] + 1) * w  # (H,) the harmonics' frequencies
    s, co = np.sin(t[:, None] * l), np.cos(t[:, None] * l)  # (k, H)
    q = c + s @ (a / l).T - co @ (b / l).T
    qd = co @ a.T + s @ b.T
    qdd = -s @ (a * l).T + co @ (b * l).T
    return q, qd, qdd


def coefficients(x: Array, n: int, H: int, w: float, q_mid: Array) -> tuple[Array, ...]:
    """``(c, a, b)`` from the free coefficients x (the harmonics 2..H of a and b): the first
    harmonic's make the motion start at rest, c puts ``q(0)`` at ``q_mid``."""
    free = x.reshape(2, n, H - 1)
    l = np.arange(2, H + 1)
    a = np.concatenate([-free[0].sum(axis=1, keepdims=True), free[0]], axis=1)
    b = np.concatenate([-(free[1] * l).sum(axis=1, keepdims=True), free[1]], axis=1)
    c = q_mid + (b / (np.arange(1, H + 1) * w)).sum(axis=1)  # q(0) = c - sum b / (l w)
    return c, a, b


def excitation_trajectory(
    robot: Robot,
    *,
    duration: float,
    harmonics: int = 5,
    samples: int = 60,
    margin: float = 0.1,
    friction: bool = True,
    armature: bool = False,
    starts: int = 10,
    iterations: int = 30,
    seed: int = 0,
) -> Excitation:
    """A Fourier-series trajectory of period ``duration`` (s) that makes the stacked base
    regressor well conditioned, within the robot's limits (the module docstring).

    Args:
        robot: the arm; its joint limits (``qlim``, less ``margin`` of each range at
            either end), speed limits (``qd_max``, else 1 rad/s or m/s) and, when every
            link has a mass and ``tau_max``, torque limits are kept at the sample points.
        duration: the period T (s); ``harmonics``: H.
        samples: points of the period the condition number and the limits are taken at.
        friction, armature: the base parameters to excite (as :func:`base_parameters`).
        starts, iterations, seed: random feasible starts, SLSQP iterations, their seed.
    """
    with one_blas_thread():
        return _design(robot, duration, harmonics, samples, margin, friction, armature, starts,
                       iterations, seed)  # fmt: skip


def _design(robot: Robot, duration: Any, harmonics: Any, samples: Any, margin: Any,
            friction: Any, armature: Any, starts: Any, iterations: Any,
            seed: Any) -> Excitation:  # fmt: skip
    import scipy.optimize

    check_robot(robot)
    T = number(duration, "duration", minimum=0.01, maximum=1e6)  # s
    H = integer(harmonics, "harmonics", minimum=2, maximum=50)
    k = integer(samples, "samples", minimum=2, maximum=10_000)
    margin = number(margin, "margin", minimum=0.0, below=0.5)
    friction, armature = flag(friction, "friction"), flag(armature, "armature")
    starts = integer(starts, "starts", minimum=1, maximum=1000)
    iterations = integer(iterations, "iterations", minimum=0, maximum=10_000)
    base = base_parameters(robot, friction=friction, armature=armature)
    n, w = robot.n, 2 * np.pi / T
    lo, hi, speed, torque = limits(robot, margin)
    q_mid = 0.5 * (lo + hi)
    t = np.linspace(0.0, T, k, endpoint=False)
    if k * n < base.count:
        raise InputError(
            f"excitation_trajectory: {k} samples of {n} joints cannot show "
            f"{base.count} base parameters; give samples >= {-(-base.count // n)}"
        )

    def motion(x: Array) -> tuple[Array, Array, Array]:
        return series(*coefficients(x, n, H, w, q_mid), w, t)

    def condition(x: Array) -> float:
        q, qd, qdd = motion(x)
        Y = regressor(robot, q, qd, qdd, friction=friction, armature=armature)
        return stacked_condition(base.regressor(Y).reshape(-1, base.count))

    def slack(x: Array) -> Array:  # >= 0 where the limits hold
        q, qd, qdd = motion(x)
        parts = [hi - q, q - lo, speed - np.abs(qd)]
        if torque is not None:
            tau = _torques(robot, q, qd, qdd)
            parts.append(torque - np.abs(tau))
        return np.concatenate([p.ravel() for p in parts])

    rng = np.random.default_rng(integer(seed, "seed", minimum=0))
    best, best_cond = None, np.inf
    for _ in range(starts):
        x = feasible(rng.normal(size=2 * n * (H - 1)), slack)
        if x is None:
            continue
        c = condition(x)
        if c < best_cond:
            best, best_cond = x, c
    if best is None:
        raise InputError(f"excitation_trajectory: no motion of robot {brief(robot.name, 40)} "
                         "keeps within its limits (its torque limits at rest?)")  # fmt: skip
    x = best
    if iterations:
        constraint = {"type": "ineq", "fun": slack}
        if torque is None:  # positions and speeds are linear in x: one Jacobian for all
            J = np.column_stack([slack(np.eye(x.size)[i]) - slack(np.zeros(x.size))
                                 for i in range(x.size)])  # fmt: skip
            q_part = 2 * k * n  # then the speed rows, speed - |qd|: qd is linear in x
            dqd = np.column_stack([motion(np.eye(x.size)[i])[1].ravel() - motion(
                np.zeros(x.size))[1].ravel() for i in range(x.size)])  # fmt: skip
            constraint["jac"] = lambda x: np.vstack(
                [J[:q_part], -np.sign(motion(x)[1]).reshape(-1, 1) * dqd]
            )
        fit = scipy.optimize.minimize(lambda x: np.log(condition(x)), best, method="SLSQP",
                                      constraints=[constraint],
                                      options={"maxiter": iterations})  # fmt: skip
        if np.all(slack(fit.x) >= -1e-9) and condition(fit.x) < best_cond:
            x = fit.x
    c, a, b = coefficients(x, n, H, w, q_mid)
    return Excitation(robot, T, H, c, a, b, condition(x), best_cond, k, base)


def stacked_condition(W: Array) -> float:
    """The condition number of W (rows, r), from the eigenvalues of ``W^T W`` (r x r): the
    Gram matrix by ``einsum``, not a multi-threaded BLAS call, which on a busy machine
    waits for threads longer than a small product takes."""
    G = np.einsum("ki,kj->ij", W, W)
    if not np.all(np.isfinite(G)):
        return 1e300
    lam = np.linalg.eigvalsh(G)
    return float(np.sqrt(lam[-1] / lam[0])) if lam[0] > 0 else 1e300


def feasible(x: Array, slack: Any) -> Array | None:
    """x scaled down (by halves) until the limits hold, or None."""
    for _ in range(40):
        if np.all(slack(x) >= 0):
            return x
        x = 0.5 * x
    return None


def limits(robot: Robot, margin: float) -> tuple[Array, Array, Array, Array | None]:
    """``(lo, hi, speed, torque)`` per joint: the position range less the margin, the speed
    limit, the torque limit (None unless every link has a mass and a tau_max)."""
    lo, hi, speed = [], [], []
    for lk in robot.links:
        span = RANGE if lk.is_revolute else 0.5
        a, b = lk.qlim if lk.qlim is not None else (-span, span)
        a, b = max(a, -span if np.isinf(a) else a), min(b, span if np.isinf(b) else b)
        cut = margin * (b - a)
        lo.append(a + cut)
        hi.append(b - cut)
        speed.append(lk.qd_max if lk.qd_max is not None else SPEED)
    torque = None
    if robot.has_inertia and all(lk.tau_max is not None for lk in robot.links):
        torque = np.array([lk.tau_max for lk in robot.links])
    return np.array(lo), np.array(hi), np.array(speed), torque


def _torques(robot: Robot, q: Array, qd: Array, qdd: Array) -> Array:
    from ..dynamics import inverse_dynamics

    return inverse_dynamics(robot, q, qd, qdd)
