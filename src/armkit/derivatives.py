"""Derivatives of the dynamics and of the Jacobian: what control and trajectory optimisation
need beyond the equations of motion (past the notes' last page).

- :func:`inverse_dynamics_derivatives` ``(dtau/dq, dtau/dqd)`` of
  ``tau = D qdd + C qd + g + tau_f + J^T F`` (``dtau/dqdd`` is :func:`armkit.mass_matrix`);
- :func:`forward_dynamics_derivatives` ``(dqdd/dq, dqdd/dqd, dqdd/dtau)`` of
  ``qdd = D^-1 (tau - C qd - g - tau_f - J^T F)``: ``dqdd/dx = -D^-1 dtau/dx`` at that qdd,
  and ``dqdd/dtau = D^-1``;
- :func:`jacobian_derivative` ``dJ/dt`` and :func:`bias_acceleration` ``dJ/dt qd``: the
  acceleration-level kinematics ``xdd = J qdd + dJ/dt qd``.

All are exact (the recursions differentiated, armkit._kernels.derivatives), not finite
differences, and take a batch like every function: ``q``, ``qd``, ... ``(n,)`` or ``(...,
n)``, broadcasting together; results ``(..., n, n)`` or ``(..., 6, n)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._boundary import AXES
from ._dispatch import call, dynamics_kernel, fast, kernels
from ._inputs import (
    broadcast_joint_arrays,
    check_robot,
    finite_result,
    gravity_note,
    point_target,
)
from .dynamics import Payload, joint_inputs, model_for_call, singular_error
from .errors import InputError, brief
from .model import Robot
from .statics import Wrench

__all__ = [
    "bias_acceleration",
    "forward_dynamics_derivatives",
    "inverse_dynamics_derivatives",
    "jacobian_derivative",
]

Array = NDArray[np.float64]

_INVERSE = fast["inverse_dynamics_derivatives"]
_FORWARD = fast["forward_dynamics_derivatives"]
_JDOT = fast["jacobian_derivative"]


def inverse_dynamics_derivatives(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    *,
    wrench: Wrench | ArrayLike | None = None,
    applied: bool = False,
    payload: Payload | float | None = None,
    friction: bool = True,
    armature: bool = True,
) -> tuple[Array, Array]:
    """The derivatives of inverse dynamics, ``tau = D qdd + C qd + g + tau_f + J^T F``.

    Exact: the recursive Newton-Euler passes differentiated joint by joint (forward mode in
    spatial algebra, O(n^2), as Carpentier and Mansard's RNEA derivatives), not finite
    differences. ``dtau/dqdd`` is :func:`armkit.mass_matrix`.

    Friction ``tau_f = viscous qd + coulomb sign(qd)``: the viscous term gives ``viscous``
    on the diagonal of ``dtau/dqd``; Coulomb friction is constant away from ``qd = 0`` and
    has no derivative at it: its derivative is taken as zero everywhere. ``friction=False``
    leaves both out. The wrench F (fixed in the world, at the moving end-effector point)
    adds ``d(J^T)/dq F`` to ``dtau/dq``.

    Args:
        robot, q, qd, qdd, wrench, applied, payload, friction, armature: as
            :func:`armkit.inverse_dynamics`.

    Returns:
        ``(dtau_dq, dtau_dqd)``, each ``(..., n, n)``: entry ``[..., i, k]`` is
        ``dtau_i / dq_k`` (and ``dtau_i / dqd_k``).
    """
    if wrench is payload is None and friction is armature is True and applied is False:
        if isinstance(robot, Robot):
            if robot.idle_gravity:
                gravity_note(robot, "the gravity term of inverse_dynamics_derivatives")
            d = _INVERSE(robot.packed, q, qd, qdd)
            if d is not None:
                return d[0], d[1]
    what = "inverse_dynamics_derivatives"
    model = model_for_call(robot, what, payload, friction, armature)
    if robot.idle_gravity:
        gravity_note(robot, f"the gravity term of {what}")
    (Q, QD, QDD), bshape, Fw = joint_inputs(robot, wrench, applied, q=q, qd=qd, qdd=qdd)
    n, N = robot.n, Q.shape[0]
    out = np.empty((N, 2, n, n))
    call(what, dynamics_kernel(what, N, "derivatives"), N, model, Q, QD, QDD, Fw, out,
         names=("q", "qd", "qdd", "wrench"), batch=bshape)  # fmt: skip
    out = out.reshape(*bshape, 2, n, n)
    return out[..., 0, :, :], out[..., 1, :, :]


def forward_dynamics_derivatives(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    *,
    wrench: Wrench | ArrayLike | None = None,
    applied: bool = False,
    payload: Payload | float | None = None,
    friction: bool = True,
    armature: bool = True,
) -> tuple[Array, Array, Array]:
    """The derivatives of forward dynamics, ``qdd = D^-1 (tau - C qd - g - tau_f - J^T F)``.

    At ``qdd = FD(q, qd, tau)``, ``tau(q, qd, qdd)`` holds, so ``dqdd/dx = -D^-1 dtau/dx``
    for ``x = q, qd`` (:func:`inverse_dynamics_derivatives` at that qdd) and ``dqdd/dtau =
    D^-1``: one walk, one Cholesky factor of D, n + 2n solves. Friction as in
    :func:`inverse_dynamics_derivatives` (Coulomb's derivative taken as zero).

    Args:
        robot, q, qd, tau, wrench, applied, payload, friction, armature: as
            :func:`armkit.forward_dynamics`.

    Returns:
        ``(dqdd_dq, dqdd_dqd, dqdd_dtau)``, each ``(..., n, n)``; ``dqdd_dtau = D(q)^-1``.

    Raises:
        SingularityError: ``D(q)`` is not positive definite (as :func:`armkit.forward_dynamics`).
    """
    if wrench is payload is None and friction is armature is True and applied is False:
        if isinstance(robot, Robot):
            if robot.idle_gravity:
                gravity_note(robot, "the gravity term of forward_dynamics_derivatives")
            d = _FORWARD(robot.packed, q, qd, tau)
            if d is not None:
                return d[0], d[1], d[2]
    what = "forward_dynamics_derivatives"
    model = model_for_call(robot, what, payload, friction, armature)
    if robot.idle_gravity:
        gravity_note(robot, f"the gravity term of {what}")
    (Q, QD, TAU), bshape, Fw = joint_inputs(robot, wrench, applied, q=q, qd=qd, tau=tau)
    n, N = robot.n, Q.shape[0]
    out = np.empty((N, 3, n, n))
    status, row = call(what, dynamics_kernel(what, N, "derivatives"), N, model, Q, QD, TAU, Fw, out,
                       names=("q", "qd", "tau", "wrench"), batch=bshape)  # fmt: skip
    if status:
        singular_error(robot, model, Q, row + status - 1, bshape)
    out = out.reshape(*bshape, 3, n, n)
    return out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]


def _axes(frame: Any) -> int:
    if isinstance(frame, str) and frame in AXES:
        return AXES[frame]
    raise InputError(
        f"frame must be one of {sorted(AXES)} (the axes dJ/dt is expressed in); got {brief(frame)}"
    )


def jacobian_derivative(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    frame: str = "world",
) -> Array:
    """``dJ/dt``, the time derivative of the geometric Jacobian (:func:`armkit.jacobian`)
    while the joints move at ``qd``; shape ``(..., 6, n)``.

    With it the acceleration of the point is ``xdd = [a; alpha] = J qdd + dJ/dt qd`` (``a``
    the point's linear acceleration, ``alpha`` its link's angular acceleration). Column i
    is the rate of joint i's column: about the point p, ``V_{i-1} x S_i + [omega_{i-1} x
    pdot; 0]`` (``V_{i-1}`` the twist of the link that carries joint i, ``S_i`` the column,
    ``pdot`` the point's velocity); exact, not a finite difference.

    Args:
        robot, q, link, point, frame: as :func:`armkit.jacobian` (for ``"local"`` and
            ``"ee"`` it is the derivative of that frame's J, whose axes turn: ``R^T (dJ/dt -
            omega_R x J)`` blockwise).
        qd: joint velocities, broadcasting with q.
    """
    if link is None and point is None and frame == "world" and isinstance(robot, Robot):
        Jd = _JDOT(robot.packed, q, qd)
        if Jd is not None:
            return Jd
    check_robot(robot)
    k, X = point_target(robot, link, point)
    axes = _axes(frame)
    (Q, QD), bshape = broadcast_joint_arrays(robot, q=q, qd=qd)
    n = robot.n
    out = np.empty((Q.shape[0], 6, n))
    X12 = np.ascontiguousarray(X[:3].reshape(1, 12))
    kernel = kernels().derivatives.jacobian_derivative
    call("jacobian_derivative", kernel, Q.shape[0], robot.packed, Q, QD, k, X12, axes, out,
         names=("q", "qd", "", "point"), batch=bshape)  # fmt: skip
    return out.reshape(*bshape, 6, n)


def bias_acceleration(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    frame: str = "world",
) -> Array:
    """``dJ/dt qd``, shape ``(..., 6)``: the point's acceleration ``[a; alpha]`` when
    ``qdd = 0`` (``xdd = J qdd + dJ/dt qd``). Arguments as :func:`jacobian_derivative`."""
    Jd = jacobian_derivative(robot, q, qd, link=link, point=point, frame=frame)
    (Q, QD), bshape = broadcast_joint_arrays(robot, q=q, qd=qd)
    with np.errstate(over="ignore", invalid="ignore"):  # checked below
        a = np.einsum("bij,bj->bi", Jd.reshape(-1, 6, robot.n), QD)
    finite_result(a, "bias_acceleration", {"q": Q, "qd": QD})
    return a.reshape(*bshape, 6)
