"""Numerical inverse kinematics: find q with ``fk(robot, q) = T_target``.

Velocity kinematics run as an iteration (notes §1): the pose error
``e = [p_d - p; log(R_d R^T)]`` is treated as a task velocity and each step is its damped
least-squares joint velocity ``dq = J^T (J J^T + lambda I)^-1 e`` (Levenberg-Marquardt:
``lambda`` shrinks after a good step, towards Newton's method, and grows after a bad one).
Joints stay within their limits; rows can be masked (position only, ...); when an attempt
stalls the solver restarts from a random configuration within the limits. The iteration is
compiled (:mod:`armkit._kernels.ik`) and runs over batches of targets in parallel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _boundary as kb  # the kernels' statuses, codes and result columns
from ._dispatch import call, kernels
from ._inputs import (
    as_float_array,
    check_finite,
    check_robot,
    finite_result,
    flag,
    integer,
    nonfinite_error,
    number,
    point_target,
    rigid_transforms,
    row_labels,
    show_matrix,
    task_rows,
    writable,
)
from ._packed import sub_chain, with_changes
from .errors import InputError, brief
from .model import Robot
from .scale.hook import dask_input, over_blocks

__all__ = ["IKResult", "ik", "pose_error"]

Array = NDArray[np.float64]

#: Defaults: stop at |e| < TOL; at most MAX_ITER steps per attempt, RESTARTS restarts.
TOL, MAX_ITER, RESTARTS, LAMBDA0 = 1e-10, 50, 20, 1e-3


@dataclass(frozen=True, eq=False)
class IKResult:
    """The answer of :func:`ik`; per-target fields are scalars for one target and arrays
    of the batch shape ``(...)`` for a batch.

    Attributes:
        q: the configuration found, ``(..., n)`` (the best one when not successful).
        success: ``error < tol``.
        error: ``|e|`` over the rows asked for, ``e = [p_d - p; log(R_d R^T)]`` (m and rad).
        position_error: ``|p_d - p|`` in metres (all three rows, asked for or not).
        orientation_error: the angle of ``R_d R^T`` in radians.
        iterations: damped Newton steps taken, over all attempts.
        attempts: 1 + the number of random restarts used.
        rows: the task rows solved for.
        tol: the tolerance on ``error``.
    """

    q: Array
    success: Any
    error: Any
    position_error: Any
    orientation_error: Any
    iterations: Any
    attempts: Any
    rows: tuple[str, ...]
    tol: float

    def __str__(self) -> str:
        if self.q.ndim > 1:
            return (
                f"IKResult({self.q.shape[:-1]} targets: {np.mean(self.success):.1%} solved, "
                f"median {np.median(self.iterations):.0f} iterations)"
            )
        return (
            f"q = {np.array2string(self.q, precision=6)}\n"
            f"{'solved' if self.success else 'NOT solved'}: error {self.error:.2e} "
            f"(position {self.position_error:.2e} m, orientation {self.orientation_error:.2e} "
            f"rad) after {self.iterations} iterations, {self.attempts} attempt(s)"
        )


def _weights(rows: Any) -> tuple[Array, tuple[str, ...]]:
    idx = task_rows(rows)
    w = np.zeros(6)
    w[list(idx)] = 1.0
    return w, tuple(row_labels(idx))


_FULL = (np.ones(6), tuple(row_labels(tuple(range(6)))))


def ik(
    robot: Robot,
    T_target: ArrayLike,
    *,
    q0: ArrayLike | None = None,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    tol: float = TOL,
    max_iter: int = MAX_ITER,
    restarts: int = RESTARTS,
    joint_limits: bool = True,
    seed: Any = 0,
    damping: float = LAMBDA0,
) -> IKResult:
    """Joint values that put the end effector (or a point of a link) at ``T_target``.

    Args:
        robot: the manipulator.
        T_target: the wanted ``T_world_ee``, ``(4, 4)`` or a batch ``(..., 4, 4)``; with
            ``link``/``point``, the wanted world pose of that frame (its position is the
            point's).
        q0: starting configuration ``(n,)`` or ``(..., n)`` (broadcast with the targets);
            default the middle of every joint's range (0 for a joint without limits).
        rows: the task rows to match (see :func:`armkit.joint_velocity`): default the full
            pose; ``"position"`` (or ``"x,y,z"``) for position only; any list or mask.
        link, point: the frame to place, as in :func:`armkit.jacobian`: default the end
            effector (``T_world_ee``, moved by ``point`` in its own axes); ``link=k`` (1..n
            or a name) frame {k} moved by ``point`` in its axes (``point=[0, 0, 0.1]`` on
            link 3: a point of link 3). Only joints 1..k move it: the others keep their
            ``q0`` (default mid-range) and count as solved.
        tol: success when ``|e| < tol`` on those rows (m and rad).
        max_iter: steps per attempt.
        restarts: random restarts after a failed attempt (configurations drawn within the
            limits with ``seed``; the same sequence for every target).
        joint_limits: keep every joint within its limits (clipping after each step).
        seed: seed of the restart configurations.
        damping: initial ``lambda`` of the Levenberg-Marquardt steps.

    Returns:
        An :class:`IKResult`. The default budget is ``max_iter * (restarts + 1)`` = 1,050
        steps per target; random reachable targets of the PUMA 560 and the Panda take a
        median of about 15, and more than 99.5% are solved (see the README). Ctrl-C stops
        a long solve within a fraction of a second.
    """
    if dask_input(T_target, q0):
        return over_blocks(ik, locals())
    check_robot(robot)
    max_iter = integer(max_iter, "max_iter", minimum=1, maximum=MAX_STEPS)
    restarts = integer(restarts, "restarts", minimum=0, maximum=MAX_STEPS)
    tol = number(tol, "tol", above=0.0)
    lam0 = number(damping, "damping", above=0.0)
    joint_limits = flag(joint_limits, "joint_limits")
    seed = _seed(seed)
    w, labels = _FULL if rows is None else _weights(rows)
    n = robot.n
    k, X = (n, None) if link is None and point is None else point_target(robot, link, point)
    if k == 0:
        raise InputError("link 0 is the base frame {0}: no joint moves it; give a link 1..n")

    T = _targets(T_target)
    Q0, rest = _starts(robot, q0, k)
    model = robot.packed if joint_limits else with_changes(robot.packed, joint_limits=False)
    if X is not None:
        model = sub_chain(model, k, X)  # the joints that move the frame, the frame as tool
    batch, Tb, Qb = _rows_of(T, Q0, k)
    N = Tb.shape[0]
    Q = np.empty((N, k))
    info = np.empty((N, kb.IK_INFO))
    stop = np.zeros(1)
    # Time: a target takes at most (restarts + 1) * max_iter steps of about STEP_SECONDS * n.
    worst = (restarts + 1) * max_iter * STEP_SECONDS * k
    args = (Tb, Qb, restarts, seed, w, tol, max_iter, lam0, stop, Q, info)
    status, lo = call("ik", kernels().ik.ik, N, model, *args, results=2,
                      names=("T_target", "q0"), batch=batch,
                      max_rows=max(1, int(CHUNK_WORST / worst)),
                      stop=stop if worst > CHUNK_WORST else None)  # fmt: skip
    if status:
        b = lo + status // kb.IK_ROW - 1
        raise _status_error(status % kb.IK_ROW, Tb[b], Qb[min(b, Qb.shape[0] - 1)],
                            np.unravel_index(b, batch) if batch else ())  # fmt: skip
    if k < n:
        Q = np.concatenate([Q, np.broadcast_to(rest, (*batch, n - k)).reshape(N, n - k)], axis=1)
    return _result(Q, info, batch, labels, tol)


def _targets(T_target: ArrayLike) -> Array:
    """The targets as floats, checked to be ``(4, 4)`` or ``(..., 4, 4)``."""
    T = as_float_array(T_target, "T_target")
    if T.ndim < 2 or T.shape[-2:] != (4, 4):
        raise InputError(
            f"T_target must be a homogeneous transform of shape (4, 4) or (..., 4, 4); "
            f"got shape {T.shape}"
        )
    return T


def _starts(robot: Robot, q0: ArrayLike | None, k: int) -> tuple[Array, Array | None]:
    """The starts of joints 1..k (NaN: the kernel starts mid-range) and the values the
    joints after k keep (``q0``'s, or mid-range; None when k is n)."""
    n = robot.n
    if q0 is None:
        Q0 = _MIDDLE.get(k)
        if Q0 is None:
            Q0 = _MIDDLE.setdefault(k, np.full(k, np.nan))
        return Q0, (_middle(robot)[k:] if k < n else None)
    Q0 = as_float_array(q0, "q0")
    if Q0.ndim == 0 or Q0.shape[-1] != n:
        raise InputError(
            f"q0 must have shape ({n},) or (..., {n}) for robot {brief(robot.name, 40)}; "
            f"got shape {Q0.shape}"
        )
    check_finite(Q0, "q0")
    return Q0[..., :k], Q0[..., k:]


def _rows_of(T: Array, Q0: Array, k: int) -> tuple[tuple[int, ...], Array, Array]:
    """The batch shape, and the targets ``(N, 4, 4)`` and starts ``(N, k)`` broadcast
    against each other as rows (call() makes them writable and contiguous)."""
    if T.ndim == 2 and Q0.ndim == 1:  # one target: no broadcasting to pay for
        return (), T.reshape(1, 4, 4), Q0[None]
    batch = _broadcast(T, Q0)
    N = int(np.prod(batch))
    Tb = np.broadcast_to(T, (*batch, 4, 4)).reshape(N, 4, 4)
    return batch, Tb, np.broadcast_to(Q0, (*batch, k)).reshape(-1, k)


def _result(Q: Array, info: Array, batch: tuple[int, ...], labels: Any, tol: float) -> IKResult:
    """The IKResult of the solved rows ``Q`` and their ``info`` rows, in the batch's shape
    (plain numbers for one target)."""
    if not batch:
        return IKResult(
            q=Q[0], success=bool(info[0, kb.IK_SUCCESS]), error=float(info[0, kb.IK_ERROR]),
            position_error=float(info[0, kb.IK_POSITION_ERROR]),
            orientation_error=float(info[0, kb.IK_ORIENTATION_ERROR]),
            iterations=int(info[0, kb.IK_ITERATIONS]), attempts=int(info[0, kb.IK_ATTEMPTS]),
            rows=labels, tol=tol,
        )  # fmt: skip
    info = info.reshape(*batch, kb.IK_INFO)
    return IKResult(
        q=Q.reshape(*batch, Q.shape[-1]),
        success=info[..., kb.IK_SUCCESS] > 0,
        error=info[..., kb.IK_ERROR].copy(),
        position_error=info[..., kb.IK_POSITION_ERROR].copy(),
        orientation_error=info[..., kb.IK_ORIENTATION_ERROR].copy(),
        iterations=info[..., kb.IK_ITERATIONS].astype(np.int64),
        attempts=info[..., kb.IK_ATTEMPTS].astype(np.int64),
        rows=labels,
        tol=tol,
    )


#: Most steps or restarts asked for (a solve of that many would take days).
MAX_STEPS = 10**9
#: The time of one damped Newton step per joint, with a margin (measured: 0.3 us per joint
#: on the PUMA 560 and the Panda, 1.7-1.8 us a step).
STEP_SECONDS = 0.5e-6
#: A chunk of targets takes at most about this long, even if none is solved.
CHUNK_WORST = 0.1


def _middle(robot: Robot) -> Array:
    """The middle of every joint's range (0 for a joint without limits), ``(n,)``."""
    lim = robot.qlim
    finite = np.all(np.isfinite(lim), axis=1)
    safe = np.where(finite[:, None], lim, 0.0)
    return np.where(finite, safe.mean(axis=1), 0.0)


_MIDDLE: dict[int, Array] = {}


def _seed(seed: Any) -> int:
    """The restarts' seed: an integer 0 .. 2**32 - 1, or None for a fresh random one."""
    if seed is None:
        return int(np.random.default_rng().integers(2**32))
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be an integer >= 0 or None; got {brief(seed)}")
    if not 0 <= int(seed) < 2**32:
        raise InputError(f"seed must be between 0 and 2**32 - 1; got {brief(int(seed))}")
    return int(seed)


def _broadcast(T: Array, Q0: Array) -> tuple[int, ...]:
    try:
        return np.broadcast_shapes(T.shape[:-2], Q0.shape[:-1])
    except ValueError:
        raise InputError(
            f"batch shapes do not broadcast (T_target: {T.shape}, q0: {Q0.shape})"
        ) from None


def _status_error(status: int, T: Array, q0: Array, where: tuple) -> InputError:
    at = f"T_target[{', '.join(str(int(i)) for i in where)}]" if where else "T_target"
    if status == kb.IK_BAD_TARGET:
        if not np.all(np.isfinite(T)):
            return nonfinite_error(np.asarray(T), at)
        return InputError(
            f"{at} must be a rigid transform: orthonormal rotation with det +1 (to 1e-6) and "
            f"last row [0, 0, 0, 1]; got {show_matrix(T)}"
        )
    if status == kb.IK_STOPPED:  # stopped: Ctrl-C reached the waiting thread, which raises instead
        raise KeyboardInterrupt
    return nonfinite_error(np.asarray(q0), "q0")


def pose_error(T_target: ArrayLike, T: ArrayLike) -> Array:
    """The pose error ``e = [p_d - p; log(R_d R^T)]`` that :func:`ik` drives to zero:
    ``(..., 4, 4)`` pairs -> ``(..., 6)`` (metres; a rotation vector in radians, world
    axes). For a small error it is the twist that carries ``T`` to ``T_target`` in unit
    time."""
    if dask_input(T_target, T):
        return over_blocks(pose_error, locals())
    Td = rigid_transforms(T_target, "T_target")
    Tc = rigid_transforms(T, "T")
    try:
        batch = np.broadcast_shapes(Td.shape[:-2], Tc.shape[:-2])
    except ValueError:
        raise InputError(
            f"batch shapes do not broadcast (T_target: {Td.shape}, T: {Tc.shape})"
        ) from None
    A = writable(np.broadcast_to(Td, (*batch, 4, 4)).reshape(-1, 4, 4))
    B = writable(np.broadcast_to(Tc, (*batch, 4, 4)).reshape(-1, 4, 4))
    e = np.empty((A.shape[0], 6))
    kernels().ik.pose_error_batch(A, B, e)
    finite_result(e, "pose_error", {"T_target": A, "T": B})
    return e.reshape(*batch, 6)
