"""Forward kinematics and Jacobians (notes §1-§3).

- :func:`fk`, :func:`fk_all`: ``T_world_ee`` and the frames {0} ... {n}.
- :func:`jacobian`: the geometric Jacobian built column by column as in §3, for the end
  effector or any point fixed to any link, in world, local or end-effector axes.
- :func:`jacobian_numeric`: the same by direct differentiation (§3.2): position rows by
  central differences, angular rows from ``dR R^T``.
- :func:`jacobian_of`: the "simple case" of §1, the Jacobian of any ``f: R^n -> R^m``.
- :func:`analytic_jacobian`: rows ``[v; d(angles)/dt]`` for roll-pitch-yaw or ZYZ angles.

Every function takes ``q`` of shape ``(n,)`` or ``(..., n)``; results carry the same batch
shape in front.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._boundary import AXES
from ._dispatch import call, fast, kernels
from ._inputs import (
    as_float_array,
    check_finite,
    check_robot,
    finite_result,
    joint_array,
    number,
    output,
    point_target,
)
from .errors import InputError, SingularityError, brief
from .model import Robot
from .scale.hook import dask_input, over_blocks
from .transforms import rpy_from_matrix, vee, zyz_from_matrix

__all__ = [
    "analytic_jacobian",
    "euler_rate_matrix",
    "fk",
    "fk_all",
    "jacobian",
    "jacobian_numeric",
    "jacobian_of",
]

Array = NDArray[np.float64]
Frame = Literal["world", "ee", "local"]
_FK, _JACOBIAN = fast["fk"], fast["jacobian"]


def fk(robot: Robot, q: ArrayLike, *, out: Array | None = None) -> Array:
    """Forward kinematics: ``T_world_ee = base @ A_1(q_1) ... A_n(q_n) @ tool``.

    Args:
        robot: the manipulator.
        q: joint values, shape ``(n,)`` or ``(..., n)`` (rad for revolute, m for prismatic).
        out: an array of the result's shape (float64, C-contiguous) to write into and
            return, instead of a new one (see "Writing into ``out``" in docs/kinematics.md).

    Returns:
        Homogeneous transforms, shape ``(..., 4, 4)``.
    """
    if out is None and isinstance(robot, Robot):
        T = _FK(robot.packed, q)  # one configuration (None for anything else)
        if T is not None:
            return T
    if dask_input(q):
        return over_blocks(fk, locals())
    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    result = output(out, (*bshape, 4, 4), "fk", Q)
    call("fk", kernels().chain.fk, Q.shape[0], robot.packed, Q, result.reshape(-1, 4, 4),
         names=("q",), batch=bshape)  # fmt: skip
    return result


def fk_all(robot: Robot, q: ArrayLike, *, out: Array | None = None) -> Array:
    """World poses of the DH frames {0} (the base) ... {n}: shape ``(..., n + 1, 4, 4)``.

    Frame {i} is fixed to link i; the tool transform is not applied (``fk`` applies it).
    ``out``: as in :func:`fk`.
    """
    if dask_input(q):
        return over_blocks(fk_all, locals())
    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    shape = (robot.n + 1, 4, 4)
    result = output(out, (*bshape, *shape), "fk_all", Q)
    flat = result.reshape(-1, *shape)
    call("fk_all", kernels().chain.fk_all, Q.shape[0], robot.packed, Q, flat, names=("q",),
         batch=bshape)  # fmt: skip
    return result


def _axes(frame: str) -> int:
    if isinstance(frame, str) and frame in AXES:
        return AXES[frame]
    raise InputError(
        f"frame must be one of {sorted(AXES)} (the axes J is expressed in); got {brief(frame)}"
    )


def jacobian(
    robot: Robot,
    q: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    frame: Frame = "world",
    out: Array | None = None,
) -> Array:
    """The geometric Jacobian ``J = [J_v; J_omega]`` (notes §3), shape ``(..., 6, n)``.

    ``xi = J(q) qdot`` is the velocity ``[v; omega]`` of the chosen point: ``v`` its linear
    velocity, ``omega`` the angular velocity of the link it is fixed to. Column i is that
    velocity when joint i alone moves at unit speed (the notes' "important fact"):
    ``[z_{i-1} x (p - o_{i-1}); z_{i-1}]`` for a revolute joint, ``[z_{i-1}; 0]`` for a
    prismatic one.

    Args:
        robot: the manipulator.
        q: joint values, ``(n,)`` or ``(..., n)``.
        link: ``None`` for the end effector, or a link number 1..n (or name): then the
            columns of later joints are zero.
        point: a point fixed to that link, in that link's frame {k} (in the end-effector
            frame when ``link`` is None). Default: the frame's origin.
        frame: the axes J is expressed in: ``"world"``; ``"ee"`` (the end-effector frame);
            ``"local"`` (the frame of the link the point is fixed to, the end-effector
            frame when ``link`` is None). ``J_ee = blockdiag(R^T, R^T) J_world``.
        out: as in :func:`fk`.
    """
    if link is None and point is None and out is None and frame == "world":
        if isinstance(robot, Robot):
            J = _JACOBIAN(robot.packed, q)
            if J is not None:
                return J
    if dask_input(q):
        return over_blocks(jacobian, locals())
    check_robot(robot)
    k, X = point_target(robot, link, point)
    axes = _axes(frame)
    Q, bshape = joint_array(robot, q)
    n = robot.n
    result = output(out, (*bshape, 6, n), "jacobian", Q)
    X12 = np.ascontiguousarray(X[:3].reshape(1, 12))
    flat = result.reshape(-1, 6, n)
    call("jacobian", kernels().chain.jacobian, Q.shape[0], robot.packed, Q, k, X12, axes, flat,
         names=("q", "", "point"), batch=bshape)  # fmt: skip
    return result


def _point_pose(robot: Robot, Q: Array, k: int, X: Array) -> Array:
    """World pose of ``T_world_k @ X`` for every row of ``Q (N, n)``: ``(N, 4, 4)``."""
    if k == robot.n and np.array_equal(X, robot.tool):
        return fk(robot, Q)
    return fk_all(robot, Q)[:, k] @ X


def jacobian_numeric(
    robot: Robot,
    q: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    frame: Frame = "world",
    step: float = 1e-6,
) -> Array:
    """The Jacobian by direct differentiation of forward kinematics (notes §3.2).

    ``J_v = d p / d q`` by central differences; the angular rows from
    ``[omega_i]x = (dR/dq_i) R^T``. Same arguments and result as :func:`jacobian`; accurate
    to about ``1e-9``. Use it to check :func:`jacobian`, not in a loop. ``step`` (rad or m)
    is between 1e-10 and 0.1: smaller, rounding errors win; larger, the differences stop
    being derivatives.
    """
    if dask_input(q):
        return over_blocks(jacobian_numeric, locals())
    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    kk, X = point_target(robot, link, point)
    axes = _axes(frame)
    step = number(step, "step", minimum=1e-10, maximum=0.1)
    n, N = robot.n, Q.shape[0]
    with np.errstate(over="ignore", invalid="ignore"):  # checked below
        E = np.eye(n) * step
        Qs = np.concatenate([Q[:, None, :] + E, Q[:, None, :] - E], axis=1)  # (N, 2n, n)
        T = _point_pose(robot, Qs.reshape(-1, n), kk, X).reshape(N, 2, n, 4, 4)
        T0 = _point_pose(robot, Q, kk, X)  # (N, 4, 4)
        dT = (T[:, 0] - T[:, 1]) / (2 * step)  # (N, n, 4, 4): dT/dq_i
        J = np.empty((N, 6, n))
        J[:, :3, :] = np.swapaxes(dT[..., :3, 3], -1, -2)
        omega_hat = dT[..., :3, :3] @ np.swapaxes(T0[:, None, :3, :3], -1, -2)  # dR R^T
        J[:, 3:, :] = np.swapaxes(vee(omega_hat), -1, -2)
        if axes:
            R = T0[:, :3, :3] if axes == 1 else fk(robot, Q)[:, :3, :3]
            Rt = np.swapaxes(R, -1, -2)
            J = np.concatenate([Rt @ J[:, :3], Rt @ J[:, 3:]], axis=1)
    finite_result(J, "jacobian_numeric", {"q": Q})
    return J.reshape(*bshape, 6, n)


def jacobian_of(
    f: Callable[[Array], ArrayLike], q: ArrayLike, *, step: float | None = None
) -> Array:
    """The Jacobian ``df/dq`` of any function ``f: R^n -> R^m`` (notes §1, "the simple case").

    Central differences with step ``h_i = step * max(1, |q_i|)`` (default
    ``step = eps**(1/3)``, about 6e-6), error about ``1e-10``.

    Args:
        f: takes a ``(n,)`` array and returns ``m`` numbers (a scalar counts as m = 1).
        q: where to evaluate, ``(n,)`` or ``(..., n)``.

    Returns:
        ``(..., m, n)``: entry ``[j, i]`` is ``df_j / dq_i``; column i is the task velocity
        when ``q_i`` alone changes at unit speed.
    """
    if not callable(f):
        raise InputError(
            f"jacobian_of(f, q): f must be a function of q (R^n -> R^m); got {brief(f)}"
        )
    Q = as_float_array(q, "q")
    if Q.ndim == 0 or Q.shape[-1] == 0:
        raise InputError(f"q must have shape (n,) or (..., n) with n >= 1; got {brief(q)}")
    check_finite(Q, "q")
    h0 = np.finfo(float).eps ** (1 / 3) if step is None else number(step, "step", minimum=1e-10,
                                                                    maximum=0.1)  # fmt: skip
    bshape, n = Q.shape[:-1], Q.shape[-1]
    flat = Q.reshape(-1, n)
    m: int | None = None
    first: tuple[int, ...] | None = None  # the shape of f's first value

    def call(x: Array) -> Array:
        nonlocal m, first
        y = as_float_array(f(x), "f(q)")
        if first is None:
            first = y.shape
        if y.shape != first or y.size == 0:
            raise InputError(
                f"f must return values of one shape (at least one value) at every q; got "
                f"shape {y.shape} after {first}"
            )
        y = y.reshape(-1) if y.ndim else y.reshape(1)
        m = y.shape[0]
        if not np.all(np.isfinite(y)):
            raise InputError(f"f returned a NaN or an infinity at q = {brief(x.tolist())}")
        return y

    rows = []
    for x in flat:
        cols = []
        for i in range(n):
            h = h0 * max(1.0, abs(x[i]))
            xp, xm = x.copy(), x.copy()
            xp[i] += h
            xm[i] -= h
            with np.errstate(over="ignore", invalid="ignore"):
                cols.append((call(xp) - call(xm)) / (2 * h))
        rows.append(np.stack(cols, axis=-1))
    if not rows:
        return np.zeros((*bshape, 1 if m is None else m, n))
    out = np.stack(rows).reshape(*bshape, rows[0].shape[0], n)
    finite_result(out, "jacobian_of", {"q": Q})
    return out


def euler_rate_matrix(angles: ArrayLike, representation: str = "rpy") -> Array:
    """``B(phi)`` with ``omega = B(phi) d(phi)/dt`` (world-frame angular velocity).

    - ``"rpy"``, ``phi = (roll, pitch, yaw)``, ``R = Rz(yaw) Ry(pitch) Rx(roll)``:
      ``B = [[c_y c_p, -s_y, 0], [s_y c_p, c_y, 0], [-s_p, 0, 1]]``, ``det B = cos(pitch)``.
    - ``"zyz"``, ``phi = (phi, theta, psi)``, ``R = Rz(phi) Ry(theta) Rz(psi)``:
      ``B = [[0, -s_phi, c_phi s_theta], [0, c_phi, s_phi s_theta], [1, 0, c_theta]]``,
      ``det B = -sin(theta)``.

    Shape ``(..., 3)`` -> ``(..., 3, 3)``.
    """
    a = as_float_array(angles, "angles")
    if a.shape[-1:] != (3,):
        raise InputError(f"angles must have shape (..., 3); got {a.shape}")
    check_finite(a, "angles")
    B = np.zeros((*a.shape[:-1], 3, 3))
    if representation == "rpy":
        p, y = a[..., 1], a[..., 2]
        cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        B[..., 0, 0], B[..., 1, 0], B[..., 2, 0] = cy * cp, sy * cp, -sp
        B[..., 0, 1], B[..., 1, 1] = -sy, cy
        B[..., 2, 2] = 1.0
    elif representation == "zyz":
        ph, th = a[..., 0], a[..., 1]
        cph, sph, cth, sth = np.cos(ph), np.sin(ph), np.cos(th), np.sin(th)
        B[..., 2, 0] = 1.0
        B[..., 0, 1], B[..., 1, 1] = -sph, cph
        B[..., 0, 2], B[..., 1, 2], B[..., 2, 2] = cph * sth, sph * sth, cth
    else:
        raise InputError(f"representation must be 'rpy' or 'zyz'; got {brief(representation)}")
    return B


def analytic_jacobian(
    robot: Robot,
    q: ArrayLike,
    representation: Literal["rpy", "zyz"] = "rpy",
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    tol: float = 1e-9,
) -> Array:
    """The analytic Jacobian ``J_a = blockdiag(I, B(phi)^-1) J``: rows ``[v; d(phi)/dt]``.

    ``phi`` are the roll-pitch-yaw or ZYZ Euler angles of the end effector (or of the link
    frame) at q, see :func:`euler_rate_matrix`. Where the representation is singular
    (``|det B| < tol``: pitch = +-pi/2 for rpy, theta = 0 or pi for zyz) no analytic
    Jacobian exists and :class:`armkit.errors.SingularityError` says so.
    """
    if dask_input(q):
        return over_blocks(analytic_jacobian, locals())
    if not isinstance(representation, str) or representation not in ("rpy", "zyz"):
        raise InputError(f"representation must be 'rpy' or 'zyz'; got {brief(representation)}")
    tol = number(tol, "tol", minimum=0.0, below=1.0)
    J = jacobian(robot, q, link=link, point=point)
    Q, bshape = joint_array(robot, q)
    kk, X = point_target(robot, link, point)
    R = _point_pose(robot, Q, kk, X)[:, :3, :3]
    angles = rpy_from_matrix(R) if representation == "rpy" else zyz_from_matrix(R)
    B = euler_rate_matrix(angles, representation)
    det = np.linalg.det(B)
    bad = np.flatnonzero(np.abs(det) < tol)
    if bad.size:
        b = int(bad[0])
        where = "" if not bshape else f" (configuration {np.unravel_index(b, bshape)})"
        raise SingularityError(
            f"the {representation} angles {np.round(angles[b], 6).tolist()} are singular "
            f"(det B = {det[b]:.3g}){where}: angle rates are not defined there; use the "
            f"geometric jacobian"
        )
    Ja = J.reshape(-1, 6, robot.n).copy()
    Ja[:, 3:] = np.linalg.solve(B, Ja[:, 3:])
    return Ja.reshape(*bshape, 6, robot.n)
