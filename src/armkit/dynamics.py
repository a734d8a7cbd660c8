"""Dynamics (notes §5): the Euler-Lagrange equations of motion, numerically.

With ``L = K - P`` the equations ``d/dt dL/dqd_k - dL/dq_k = tau_k`` take the form

    D(q) qdd + C(q, qd) qd + g(q) = tau

- :func:`kinetic_energy` ``K(q, qd) = 1/2 qd^T D(q) qd``, :func:`potential_energy`
  ``P(q)``, :func:`lagrangian` ``K - P``.
- :func:`mass_matrix` ``D(q) = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]``
  (computed by the composite-rigid-body algorithm, see :mod:`armkit._kernels.dynamics`).
- :func:`christoffel` ``c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)`` and
  :func:`coriolis_matrix` ``C_kj = sum_i c_ijk qd_i``, for which ``dD/dt - 2C`` is
  skew-symmetric.
- ``g(q) = dP/dq`` is :func:`armkit.gravity_torques` (statics).
- :func:`inverse_dynamics` ``tau`` from ``(q, qd, qdd)`` (recursive Newton-Euler);
  :func:`forward_dynamics` ``qdd`` from ``(q, qd, tau)`` (``D`` and the bias from one pass,
  then the Cholesky factor of ``D``).

Beyond rigid links, each off unless the model or the call asks for it:

- **armature** (motor inertia reflected to the joint, ``Link.armature``): on the diagonal
  of ``D``, so also in ``K``; ``armature=False`` leaves it out.
- **friction** ``tau_f = viscous qd + coulomb sign(qd)`` (``Link.viscous``,
  ``Link.coulomb``; ``sign(0) = 0``, so Coulomb friction does not hold a joint at rest):
  the motor supplies it, ``tau = D qdd + C qd + g + tau_f``; ``friction=False`` leaves it
  out.
- an **external wrench** ``F = [f; n]`` at the end effector (``wrench=``): a
  :class:`armkit.Wrench` or world-frame 6-vectors about the end-effector point. As in
  statics (:func:`armkit.joint_torques`), F is what the robot **exerts on** its
  environment, so the joints supply ``J^T F`` on top:
  ``tau = D qdd + C qd + g + tau_f + J^T F``. With ``applied=True`` F is applied **to**
  the robot (``-J^T F``).
- a **payload** (``payload=``): a point mass held at the end effector, or at a point of a
  link (:class:`Payload`); it joins that link's inertia, so it shows in D, C, g and tau.

Shapes: ``q``, ``qd``, ``qdd``, ``tau`` are ``(n,)`` or ``(..., n)`` and broadcast
together; results are ``(...)`` (energies), ``(..., n)``, ``(..., n, n)`` or
``(..., n, n, n)`` (Christoffel symbols).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._boundary import ARTICULATED_FROM, SINGULAR_ROW
from ._dispatch import call, dynamics_kernel, fast, kernels
from ._inputs import (
    broadcast_joint_arrays,
    check_robot,
    finite_result,
    flag,
    gravity_note,
    joint_array,
    number,
    output,
    point_target,
    require_masses,
    vector,
    writable,
)
from ._packed import link_inertial, with_changes
from .errors import InputError, SingularityError, brief
from .model import Robot
from .scale.hook import dask_input, over_blocks
from .statics import Wrench, wrench_vectors

__all__ = [
    "Payload",
    "christoffel",
    "coriolis_matrix",
    "forward_dynamics",
    "inverse_dynamics",
    "kinetic_energy",
    "lagrangian",
    "mass_matrix",
    "potential_energy",
]

Array = NDArray[np.float64]
_NO_WRENCH = np.zeros((1, 6))


@dataclass(frozen=True)
class Payload:
    """A point mass held by the robot.

    Args:
        mass: kg (>= 0).
        link: ``None`` for the end effector, or the link (1..n or a name) it is fixed to.
        point: where, in the end-effector frame (``link=None``) or in frame {link};
            default that frame's origin. Shape ``(3,)``.

    It joins the inertia of the link that holds it (mass, centre of mass and, by the
    parallel-axis theorem, the inertia tensor), so every term of the dynamics sees it.
    """

    mass: float
    link: int | str | None = None
    point: ArrayLike | None = None

    def __post_init__(self) -> None:
        m = number(self.mass, "payload mass", minimum=0.0)
        object.__setattr__(self, "mass", m)
        if self.link is not None and (
            isinstance(self.link, (bool, np.bool_))
            or not isinstance(self.link, (int, np.integer, str))
        ):
            raise InputError(f"payload link must be a link number or name; got {brief(self.link)}")
        if self.point is not None:
            p = vector(self.point, 3, "payload point").copy()
            p.setflags(write=False)
            object.__setattr__(self, "point", p)


def _model(
    robot: Robot, what: str, payload: Any = None, friction: bool = True, armature: bool = True
) -> Array:
    """The packed robot for this call: the robot's own, or a copy with the call's options
    (no friction, no armature, a payload joined to the link that holds it)."""
    check_robot(robot)
    require_masses(robot, what)
    friction = flag(friction, f"{what}: friction")
    armature = flag(armature, f"{what}: armature")
    if payload is None and friction and armature:
        return robot.packed
    changed = None
    if payload is not None:
        changed = _with_payload(robot, _payload(payload))
    return with_changes(robot.packed, friction=bool(friction), armature=bool(armature),
                        link_inertia=changed)  # fmt: skip


def _payload(payload: Any) -> Payload:
    if isinstance(payload, Payload):
        return payload
    if isinstance(payload, (int, float, np.floating, np.integer)) and not isinstance(
        payload, (bool, np.bool_)
    ):
        return Payload(payload)
    raise InputError(f"payload must be a mass in kg or an armkit.Payload; got {brief(payload)}")


def _with_payload(robot: Robot, payload: Payload) -> Any:
    """``(k, mass, com, inertia)`` of the link that holds the payload, with it; None when no
    joint feels it (held by the base, or no mass)."""
    k, X = point_target(robot, payload.link, payload.point)
    if k == 0 or payload.mass == 0:
        return None
    m0, c0, I = link_inertial(robot.packed, k)
    mp, p = payload.mass, X[:3, 3]
    with np.errstate(over="ignore", invalid="ignore"):
        m = m0 + mp
        c = (m0 * c0 + mp * p) / m
        for mass, r in ((m0, c0 - c), (mp, p - c)):  # parallel axes to the new centre of mass
            I = I + mass * (r @ r * np.eye(3) - np.outer(r, r))
    finite_result(np.concatenate([[m], c, I.ravel()]), "payload",
                  {"payload mass": np.array([mp]), "payload point": p})  # fmt: skip
    return k, m, c, I


def _joint_inputs(
    robot: Robot, wrench: Any, applied: bool, **arrays: Any
) -> tuple[list[Array], tuple[int, ...], Array]:
    """Validate and broadcast the joint arrays (and the wrench): the ``(N, n)`` arrays, the
    batch shape, and the end-effector wrenches ``(N, 6)`` (or ``(1, 6)`` zeros)."""
    applied = flag(applied, "applied")
    flat, bshape = broadcast_joint_arrays(robot, **arrays)
    if wrench is None:
        return flat, bshape, _NO_WRENCH
    Fw, _, shape = wrench_vectors(robot, flat[0], bshape, wrench, None, None)
    if shape != bshape:  # the wrench's batch shape widened the others'
        n = robot.n
        flat = [np.broadcast_to(a.reshape(*bshape, n), (*shape, n)).reshape(-1, n) for a in flat]
    return [writable(a) for a in flat], shape, writable(-Fw if applied else Fw)


# ------------------------------------------------------------------------------ energies
def _energy(robot: Robot, what: str, payload: Any, armature: bool, **arrays: Any) -> Array:
    """The energy ``what`` (the kernel of that name: ``kinetic_energy`` of q and qd,
    ``potential_energy`` of q) through the batch path; shape ``(...)``. Every array is
    checked as every other path checks it (a missing qd is an error, not P)."""
    model = _model(robot, what, payload, True, armature)
    if what == "potential_energy" and robot.idle_gravity:
        gravity_note(robot, what)
    flat, bshape, _ = _joint_inputs(robot, None, False, **arrays)
    out = np.empty((flat[0].shape[0], 1))
    call(what, getattr(kernels().dynamics, what), out.shape[0], model, *flat, out,
         names=tuple(arrays), batch=bshape)  # fmt: skip
    return out.reshape(bshape)[()]


_KINETIC, _POTENTIAL = fast["kinetic_energy"], fast["potential_energy"]


def kinetic_energy(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, armature: bool = True
) -> Array:
    """``K(q, qd) = 1/2 sum_i (m_i |v_ci|^2 + omega_i^T R_i I_i R_i^T omega_i)`` (+ the
    armature's ``1/2 I_a qd_i^2``) ``= 1/2 qd^T D(q) qd``, in J. Shape ``(...)``."""
    if payload is None and armature is True and isinstance(robot, Robot):
        K = _KINETIC(robot.packed, q, qd)
        if K is not None:
            return K
    if dask_input(q, qd):
        return over_blocks(kinetic_energy, locals())
    return _energy(robot, "kinetic_energy", payload, armature, q=q, qd=qd)


def potential_energy(robot: Robot, q: ArrayLike, *, payload: Any = None) -> Array:
    """``P(q) = -sum_i m_i g^T c_i`` (J): zero with every centre of mass at the world
    origin; ``g`` is ``robot.gravity``, ``c_i`` the world centre of mass of link i.
    Shape ``(...)``."""
    if payload is None and isinstance(robot, Robot):
        if robot.idle_gravity:
            gravity_note(robot, "potential_energy")
        P = _POTENTIAL(robot.packed, q)
        if P is not None:
            return P
    if dask_input(q):
        return over_blocks(potential_energy, locals())
    return _energy(robot, "potential_energy", payload, True, q=q)


def lagrangian(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, armature: bool = True
) -> Array:
    """``L(q, qd) = K(q, qd) - P(q)`` (J), shape ``(...)``."""
    if dask_input(q, qd):
        return over_blocks(lagrangian, locals())
    K = kinetic_energy(robot, q, qd, payload=payload, armature=armature)
    Q, bshape = joint_array(robot, q)
    P = potential_energy(robot, Q.reshape(*bshape, robot.n), payload=payload)
    return K - P


# --------------------------------------------------------------------------- D, c_ijk, C
_MASS_MATRIX, _CHRISTOFFEL, _CORIOLIS = (
    fast["mass_matrix"], fast["christoffel"], fast["coriolis_matrix"]
)  # fmt: skip
_INVERSE, _FORWARD = fast["inverse_dynamics"], fast["forward_dynamics"]
# a long chain's single call: its own entry, so that an arm's does not compile that path
_ARTICULATED = fast["articulated_forward_dynamics"]


def _forward_kernel(n: int, N: int) -> Any:
    """The forward-dynamics kernel for N rows of n joints: the articulated-body algorithm,
    O(n), from ``armkit._boundary.ARTICULATED_FROM`` joints on (the crossover measured
    by benchmarks/aba.py; a single call chooses its entry the same way), else the mass
    matrix and its Cholesky factor, O(n^3)."""
    return dynamics_kernel("forward_dynamics", N, "aba" if n >= ARTICULATED_FROM else "dynamics")


def mass_matrix(
    robot: Robot,
    q: ArrayLike,
    *,
    payload: Any = None,
    armature: bool = True,
    out: Array | None = None,
) -> Array:
    """The mass (inertia) matrix ``D(q)``, shape ``(..., n, n)``, symmetric positive
    definite: ``D = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]`` with the
    Jacobians of each link's centre of mass (notes §3 for a point of link i), plus the
    armature on the diagonal. ``K = 1/2 qd^T D qd``.

    Computed by the composite-rigid-body algorithm: ``D_kj = S_k^T (I_j + ... + I_n) S_j``
    (k <= j), the same sum with every Jacobian taken at one point (frame {n}'s origin).

    ``out``: an array of the result's shape (float64, C-contiguous) to write ``D`` into and
    return, instead of a new one (see "Writing into ``out``" in docs/kinematics.md).
    """
    if payload is None and out is None and armature is True and isinstance(robot, Robot):
        D = _MASS_MATRIX(robot.packed, q)
        if D is not None:
            return D
    if dask_input(q):
        return over_blocks(mass_matrix, locals())
    model = _model(robot, "mass_matrix", payload, True, armature)
    Q, bshape = joint_array(robot, q)
    n = robot.n
    D = output(out, (*bshape, n, n), "mass_matrix", Q)
    kernel = dynamics_kernel("mass_matrix", Q.shape[0])
    call("mass_matrix", kernel, Q.shape[0], model, Q, D.reshape(-1, n, n),
         names=("q",), batch=bshape)  # fmt: skip
    return D


def christoffel(
    robot: Robot, q: ArrayLike, *, payload: Any = None, out: Array | None = None
) -> Array:
    """The Christoffel symbols ``c[..., i, j, k] = c_ijk(q)``, shape ``(..., n, n, n)``:

        c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)

    (Spong's indices: symmetric in i and j; the k-th equation of motion is
    ``sum_j d_kj qdd_j + sum_ij c_ijk qd_i qd_j + g_k = tau_k``). They are exact, not finite
    differences: ``c_ijk`` is entry (k, j) of ``C(q, e_i)`` (:func:`coriolis_matrix`, which is
    linear in qd). ``out``: as in :func:`mass_matrix`.
    """
    if payload is None and out is None and isinstance(robot, Robot):
        c = _CHRISTOFFEL(robot.packed, q)
        if c is not None:
            return c
    if dask_input(q):
        return over_blocks(christoffel, locals())
    model = _model(robot, "christoffel", payload)
    Q, bshape = joint_array(robot, q)
    n = robot.n
    c = output(out, (*bshape, n, n, n), "christoffel", Q)
    flat = c.reshape(-1, n, n, n)
    call("christoffel", kernels().dynamics.christoffel, Q.shape[0], model, Q, flat, names=("q",),
         batch=bshape)  # fmt: skip
    return c


def coriolis_matrix(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, out: Array | None = None
) -> Array:
    """The Coriolis/centrifugal matrix ``C(q, qd)``, shape ``(..., n, n)``:
    ``C_kj = sum_i c_ijk(q) qd_i``, so that ``C qd`` holds the Coriolis and centrifugal
    torques and ``dD/dt - 2C`` is skew-symmetric (``dD/dt = C + C^T``). ``out``: as in
    :func:`mass_matrix`."""
    if payload is None and out is None and isinstance(robot, Robot):
        C = _CORIOLIS(robot.packed, q, qd)
        if C is not None:
            return C
    if dask_input(q, qd):
        return over_blocks(coriolis_matrix, locals())
    model = _model(robot, "coriolis_matrix", payload)
    (Q, QD), bshape, _ = _joint_inputs(robot, None, False, q=q, qd=qd)
    n = robot.n
    C = output(out, (*bshape, n, n), "coriolis_matrix", Q, QD)
    flat = C.reshape(-1, n, n)
    kernel = dynamics_kernel("coriolis_matrix", Q.shape[0])
    call("coriolis_matrix", kernel, Q.shape[0], model, Q, QD, flat,
         names=("q", "qd"), batch=bshape)  # fmt: skip
    return C


# ------------------------------------------------------------------ inverse and forward
def inverse_dynamics(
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
    out: Array | None = None,
) -> Array:
    """The joint torques (forces) for a motion: ``tau = D qdd + C qd + g + tau_f + J^T F``.

    Recursive Newton-Euler: velocities and accelerations outward from the base (gravity as
    an upward acceleration of the base), then each link's ``m a`` and ``I alpha + omega x
    I omega`` inward, joint by joint as in the statics of §4.2.

    Args:
        robot: the manipulator (every link with inertial parameters).
        q, qd, qdd: ``(n,)`` or ``(..., n)``, broadcasting together.
        wrench: at the end effector, exerted by the robot (see the module docstring): a
            :class:`armkit.Wrench` or world-frame ``[f; n]`` about the end-effector point,
            ``(6,)`` or ``(..., 6)``.
        applied: the wrench is applied to the robot instead.
        payload: a point mass (kg) at the end effector, or a :class:`Payload`.
        friction, armature: include the model's friction / armature (default True).
        out: an array of the result's shape to write ``tau`` into and return (as in
            :func:`mass_matrix`).

    Returns:
        ``tau``, shape ``(..., n)``.
    """
    if wrench is payload is out is None and friction is armature is True and applied is False:
        if isinstance(robot, Robot):
            if robot.idle_gravity:
                gravity_note(robot, "the gravity term of inverse_dynamics")
            tau = _INVERSE(robot.packed, q, qd, qdd)
            if tau is not None:
                return tau
    if dask_input(q, qd, qdd, wrench):
        return over_blocks(inverse_dynamics, locals())
    return _newton_euler(
        robot, "inverse_dynamics", q, qd, {"qdd": qdd}, wrench, applied, payload, friction,
        armature, out,
    )  # fmt: skip


def forward_dynamics(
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
    out: Array | None = None,
) -> Array:
    """The joint accelerations under given torques:
    ``qdd = D(q)^-1 (tau - C qd - g - tau_f - J^T F)``.

    For an arm (fewer joints than ``armkit._boundary.ARTICULATED_FROM``), one pass
    computes the bias ``C qd + g + tau_f + J^T F`` (Newton-Euler with ``qdd = 0``) and ``D``
    (composite rigid bodies); ``D = L L^T`` (Cholesky) then gives ``qdd`` by two triangular
    solves: O(n^3), and the fastest for a few joints. A longer chain takes Featherstone's
    articulated-body algorithm, O(n), the same numbers to rounding (docs/long_chains.md).

    Arguments as :func:`inverse_dynamics`, with ``tau (..., n)`` in place of ``qdd``. With
    ``out``, a SingularityError leaves the rows of the other configurations written.

    Returns:
        ``qdd``, shape ``(..., n)``.

    Raises:
        SingularityError: ``D(q)`` is not positive definite (a joint that moves no
            inertia: a massless link and no armature), so ``qdd`` is not determined.
    """
    if wrench is payload is out is None and friction is armature is True and applied is False:
        if isinstance(robot, Robot):
            if robot.idle_gravity:
                gravity_note(robot, "the gravity term of forward_dynamics")
            long_chain = len(robot.links) >= ARTICULATED_FROM  # (robot.n: a property, 40 ns more)
            one = _ARTICULATED if long_chain else _FORWARD
            qdd = one(robot.packed, q, qd, tau)
            if qdd is not None:
                return qdd
    if dask_input(q, qd, tau, wrench):
        return over_blocks(forward_dynamics, locals())
    return _newton_euler(
        robot, "forward_dynamics", q, qd, {"tau": tau}, wrench, applied, payload, friction,
        armature, out,
    )  # fmt: skip


def _newton_euler(
    robot: Robot,
    what: str,
    q: Any,
    qd: Any,
    third: dict[str, Any],
    wrench: Any,
    applied: bool,
    payload: Any,
    friction: bool,
    armature: bool,
    out: Any,
) -> Array:
    """The general path of inverse (``third = {"qdd": ...}``) and forward (``{"tau": ...}``)
    dynamics: validate, broadcast, run the kernel over the batch."""
    model = _model(robot, what, payload, friction, armature)
    if robot.idle_gravity:
        gravity_note(robot, f"the gravity term of {what}")
    (Q, QD, X), bshape, Fw = _joint_inputs(robot, wrench, applied, q=q, qd=qd, **third)
    n = robot.n
    result = output(out, (*bshape, n), what, Q, QD, X, Fw)
    name = "forward_dynamics" if "tau" in third else "inverse_dynamics"
    if name == "forward_dynamics":
        kernel = _forward_kernel(n, Q.shape[0])
    else:
        kernel = dynamics_kernel(name, Q.shape[0])
    third_name = "tau" if "tau" in third else "qdd"
    status, row = call(what, kernel, Q.shape[0], model, Q, QD, X, Fw, result.reshape(-1, n),
                       names=("q", "qd", third_name, "wrench"), batch=bshape)  # fmt: skip
    if status:  # the inputs were checked: only forward dynamics fails, where D is singular
        _singular(robot, model, Q, row + status - SINGULAR_ROW, bshape)
    return result


def _singular(robot: Robot, model: Array, Q: Array, b: int, bshape: tuple) -> None:
    D = np.empty((1, robot.n, robot.n))
    kernels().dynamics.mass_matrix(model, Q[b : b + 1], D)
    D = D[0]
    where = (
        "" if not bshape else f" at configuration {tuple(map(int, np.unravel_index(b, bshape)))}"
    )
    if not np.all(np.isfinite(D)):
        raise InputError(
            f"forward_dynamics: the mass matrix D(q) of robot {brief(robot.name, 40)} is beyond "
            f"float64's range{where} (|q| up to {np.abs(Q[b]).max():.3g}): the inputs or the "
            "robot's parameters are too large; scale them down"
        )
    still = [i + 1 for i in range(robot.n) if not D[i, i] > 1e-12 * max(np.abs(D).max(), 1e-300)]
    why = (
        f"joint(s) {still} move no inertia (massless links and no armature)"
        if still
        else f"its smallest eigenvalue is {np.linalg.eigvalsh(D)[0]:.3g}"
    )
    q = brief([float(f"{v:.6g}") for v in Q[b]], 100)
    raise SingularityError(
        f"forward_dynamics: the mass matrix D(q) of robot {brief(robot.name, 40)} is not "
        f"positive definite{where} (q = {q}): {why}, so qdd is not determined"
    )


# The derivatives of the dynamics (armkit.derivatives) take the same options and inputs,
# checked the same way, and report a singular D the same way.
model_for_call, joint_inputs, singular_error = _model, _joint_inputs, _singular
