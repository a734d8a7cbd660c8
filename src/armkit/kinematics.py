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
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _fast
from ._inputs import (
    as_float_array,
    check_finite,
    joint_array,
    link_index,
    nonfinite_error,
    output,
    vector,
)
from .errors import InputError, SingularityError
from .model import Robot
from .transforms import rpy_from_matrix, transform, vee, zyz_from_matrix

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
_kernels: Any = None


_call = _fast.call
# The single-configuration kernels for ``_call``, bound by the first call of one
# configuration (``_fast.first_call``), which then takes them; None until then (the call
# returns None or raises TypeError, which sends it to the slow path).
_fk: Any = None
_jacobian: Any = None


def kernels() -> Any:
    """The compiled chain kernels, imported (and numba with them) on first use."""
    global _kernels
    if _kernels is None:
        from ._kernels import chain

        _kernels = chain
    return _kernels


def _run(
    robot: Robot,
    q: Any,
    single: Callable,
    batch: Callable,
    shape: tuple,
    *args: Any,
    out: Any = None,
    what: str,
):
    """Validate q, run the one-configuration kernel or the batch kernel into a new array
    or the caller's ``out`` (checked by ``output``), in the batch shape."""
    Q, bshape = joint_array(robot, q)
    result = output(out, (*bshape, *shape), what, Q)
    flat = result.reshape(-1, *shape)
    if Q.shape[0] == 1:
        bad = single(Q[0], robot._geom, robot._flags, *args, flat[0])  # type: ignore[attr-defined]
    else:
        bad = batch(Q, robot._geom, robot._flags, *args, flat)  # type: ignore[attr-defined]
    if bad:  # cannot happen after joint_array's check; kept as the kernels' contract
        raise nonfinite_error(Q, "q")
    return result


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
    if out is None:
        try:  # the fast path for one configuration (see _one); anything else fails over
            T = _call(_fk, robot._chain, 3, q)  # type: ignore[attr-defined]
            if T is not None:
                return T
        except (AttributeError, TypeError):
            pass
        if _fast.first_call(globals(), "fk", kernels, q):
            return fk(robot, q)
    k = kernels()
    return _run(robot, q, k.fk_into, k.fk_batch, (4, 4), out=out, what="fk")


def fk_all(robot: Robot, q: ArrayLike, *, out: Array | None = None) -> Array:
    """World poses of the DH frames {0} (the base) ... {n}: shape ``(..., n + 1, 4, 4)``.

    Frame {i} is fixed to link i; the tool transform is not applied (``fk`` applies it).
    ``out``: as in :func:`fk`.
    """
    k = kernels()
    shape = (robot.n + 1, 4, 4)
    return _run(robot, q, k.fk_all_into, k.fk_all_batch, shape, out=out, what="fk_all")


_AXES = {"world": 0, "local": 1, "ee": 2}


def _target(robot: Robot, link: Any, point: Any) -> tuple[int, Array]:
    """(k, X): the point is ``T_world_k @ X``; X is fixed to link k."""
    if link is None:
        k, X = robot.n, robot._tool  # type: ignore[attr-defined]
        if point is not None:
            X = X @ transform(p=vector(point, 3, "point"))
    else:
        k = link_index(robot, link)
        X = transform(p=np.zeros(3) if point is None else vector(point, 3, "point"))
    return k, np.ascontiguousarray(X)


def _axes(frame: str) -> int:
    try:
        return _AXES[frame]
    except (KeyError, TypeError):
        raise InputError(
            f"frame must be one of {sorted(_AXES)} (the axes J is expressed in); got {frame!r}"
        ) from None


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
    if link is point is out is None and frame == "world":
        try:  # the fast path for one configuration, as in fk
            J = _call(_jacobian, robot._chain, 4, q)  # type: ignore[attr-defined]
            if J is not None:
                return J
        except (AttributeError, TypeError):
            pass
        if _fast.first_call(globals(), "jacobian", kernels, q):
            return jacobian(robot, q)
    k = kernels()
    kk, X = _target(robot, link, point)
    return _run(
        robot, q, k.jacobian_into, k.jacobian_batch, (6, robot.n), kk, X, _axes(frame),
        out=out, what="jacobian",
    )  # fmt: skip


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
    to about ``1e-9``. Use it to check :func:`jacobian`, not in a loop.
    """
    Q, bshape = joint_array(robot, q)
    kk, X = _target(robot, link, point)
    axes = _axes(frame)
    n, N = robot.n, Q.shape[0]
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
    Q = as_float_array(q, "q")
    if Q.ndim == 0:
        raise InputError(f"q must have shape (n,) or (..., n); got a scalar {q!r}")
    check_finite(Q, "q")
    h0 = np.finfo(float).eps ** (1 / 3) if step is None else float(step)
    if not h0 > 0:
        raise InputError(f"step must be positive; got {step}")
    bshape, n = Q.shape[:-1], Q.shape[-1]
    flat = Q.reshape(-1, n)

    def call(x: Array) -> Array:
        y = np.asarray(f(x), dtype=float)
        return y.reshape(-1) if y.ndim else y.reshape(1)

    rows = []
    for x in flat:
        cols = []
        for i in range(n):
            h = h0 * max(1.0, abs(x[i]))
            xp, xm = x.copy(), x.copy()
            xp[i] += h
            xm[i] -= h
            cols.append((call(xp) - call(xm)) / (2 * h))
        rows.append(np.stack(cols, axis=-1))
    m = rows[0].shape[0]
    return np.stack(rows).reshape(*bshape, m, n)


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
        raise InputError(f"representation must be 'rpy' or 'zyz'; got {representation!r}")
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
    J = jacobian(robot, q, link=link, point=point)
    Q, bshape = joint_array(robot, q)
    kk, X = _target(robot, link, point)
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
