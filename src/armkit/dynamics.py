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

from . import _fast
from ._inputs import broadcast_joint_arrays, joint_array, output, vector, writable
from .errors import InputError, SingularityError
from .kinematics import _target
from .model import Robot
from .statics import Wrench, _require_masses, _wrench_rows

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
_kernels: Any = None
_NO_WRENCH = np.zeros((1, 6))
_call = _fast.call
# The single-configuration kernels for ``_call``, each bound by its first call of one
# configuration (``_first``); None until then (the call returns None or raises TypeError).
_crba: Any = None
_christoffel: Any = None
_coriolis: Any = None
_rnea: Any = None
_fd: Any = None


def kernels() -> Any:
    """The compiled dynamics kernels, imported (and numba with them) on first use."""
    global _kernels
    if _kernels is None:
        from ._kernels import dynamics as k

        _kernels = k
    return _kernels


def _first(robot: Robot, what: str, name: str, q: Any) -> bool:
    """``_fast.first_call`` for the kernel ``name`` of ``what``, which also packs a robot
    met for the first time (``_checked``): True when the caller should take its fast path
    again at once, instead of compiling the general path's batch kernels."""
    single = isinstance(q, np.ndarray) and q.ndim == 1
    fresh = single and robot.__dict__.get("_dynamics_pack") is None
    if fresh:
        _checked(robot, what)
    return _fast.first_call(globals(), name, kernels, q) or fresh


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
        m = float(self.mass)
        if not np.isfinite(m) or m < 0:
            raise InputError(f"payload mass must be a finite number >= 0 (kg); got {self.mass!r}")
        object.__setattr__(self, "mass", m)
        if self.point is not None:
            p = vector(self.point, 3, "payload point").copy()
            p.setflags(write=False)
            object.__setattr__(self, "point", p)


def _checked(robot: Robot, what: str) -> None:
    """ModelError unless every link has inertial parameters. Once checked, the robot keeps
    its packed form for the single-configuration kernels (``_dynamics_pack``).

    The fast path of each function below is ``_call(kernel, pack, kind, q, ...)``
    (``armkit._fast``): it returns None when an input is not one float64 ``(n,)``
    configuration or the kernel refuses it (a wrong length, a non-finite value), and fails
    with AttributeError before the first check (or, without the C extension, with
    TypeError for a list). Every failure goes on to the general path, which validates the
    inputs and raises the error that names them.
    """
    if robot.__dict__.get("_dynamics_pack") is None:
        _require_masses(robot, what)
        k = _kernels or kernels()
        pack = k.pack(robot._geom, robot._flags, robot._inertial, robot._gravity)  # type: ignore[attr-defined]
        object.__setattr__(robot, "_dynamics_pack", pack)


def _with_point_mass(robot: Robot, inertial: Array, payload: Payload) -> None:
    """Add a point mass to the packed inertial row of the link that holds it (in place)."""
    k, X = _target(robot, payload.link, payload.point)
    if k == 0 or payload.mass == 0:  # held by the base: no joint feels it
        return
    row = inertial[k - 1]
    m0, c0, mp, p = row[0], row[1:4].copy(), payload.mass, X[:3, 3]
    m = m0 + mp
    c = (m0 * c0 + mp * p) / m
    I = np.array([[row[4], row[7], row[8]], [row[7], row[5], row[9]], [row[8], row[9], row[6]]])
    for mass, r in ((m0, c0 - c), (mp, p - c)):  # parallel axes to the new centre of mass
        I += mass * (r @ r * np.eye(3) - np.outer(r, r))
    row[:10] = [m, *c, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


def _inertial(
    robot: Robot, what: str, payload: Any = None, friction: bool = True, armature: bool = True
) -> Array:
    """The packed inertial parameters ``(n, 13)`` the kernels get, with the call's options."""
    _checked(robot, what)
    inertial = robot._inertial  # type: ignore[attr-defined]
    if payload is None and friction and armature:
        return inertial
    inertial = inertial.copy()
    if not armature:
        inertial[:, 10] = 0.0
    if not friction:
        inertial[:, 11:] = 0.0
    if payload is not None:
        if not isinstance(payload, Payload):
            if isinstance(payload, (int, float, np.floating, np.integer)) and not isinstance(
                payload, (bool, np.bool_)
            ):
                payload = Payload(float(payload))
            else:
                raise InputError(
                    f"payload must be a mass in kg or an armkit.Payload; got {payload!r}"
                )
        _with_point_mass(robot, inertial, payload)
    return inertial


def _joint_inputs(
    robot: Robot, wrench: Any, applied: bool, **arrays: Any
) -> tuple[list[Array], tuple[int, ...], Array]:
    """Validate and broadcast the joint arrays (and the wrench): the ``(N, n)`` arrays, the
    batch shape, and the end-effector wrenches ``(N, 6)`` (or ``(1, 6)`` zeros)."""
    flat, bshape = broadcast_joint_arrays(robot, **arrays)
    if wrench is None:
        return flat, bshape, _NO_WRENCH
    Fw, _, shape = _wrench_rows(robot, flat[0], bshape, wrench, None, None)
    if shape != bshape:  # the wrench's batch shape widened the others'
        n = robot.n
        flat = [np.broadcast_to(a.reshape(*bshape, n), (*shape, n)).reshape(-1, n) for a in flat]
    return [writable(a) for a in flat], shape, writable(-Fw if applied else Fw)


def _args(robot: Robot, inertial: Array) -> tuple:
    return (robot._geom, robot._flags, inertial)  # type: ignore[attr-defined]


# ------------------------------------------------------------------------------ energies
def _energies(robot: Robot, q: Any, qd: Any, payload: Any, armature: bool, what: str) -> Array:
    k = _kernels or kernels()
    inertial = _inertial(robot, what, payload, True, armature)
    (Q, QD), bshape, _ = _joint_inputs(robot, None, False, q=q, qd=qd)
    out = np.empty((Q.shape[0], 2))
    args = (*_args(robot, inertial), robot._gravity)  # type: ignore[attr-defined]
    k.energy_batch(Q, QD, *args, out)
    return out.reshape(*bshape, 2)


def kinetic_energy(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, armature: bool = True
) -> Array:
    """``K(q, qd) = 1/2 sum_i (m_i |v_ci|^2 + omega_i^T R_i I_i R_i^T omega_i)`` (+ the
    armature's ``1/2 I_a qd_i^2``) ``= 1/2 qd^T D(q) qd``, in J. Shape ``(...)``."""
    return _energies(robot, q, qd, payload, armature, "kinetic_energy")[..., 0][()]


def potential_energy(robot: Robot, q: ArrayLike, *, payload: Any = None) -> Array:
    """``P(q) = -sum_i m_i g^T c_i`` (J): zero with every centre of mass at the world
    origin; ``g`` is ``robot.gravity``, ``c_i`` the world centre of mass of link i.
    Shape ``(...)``."""
    Q, bshape = joint_array(robot, q)
    E = _energies(robot, Q, np.zeros(robot.n), payload, True, "potential_energy")
    return E[..., 1].reshape(bshape)[()]


def lagrangian(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, armature: bool = True
) -> Array:
    """``L(q, qd) = K(q, qd) - P(q)`` (J), shape ``(...)``."""
    E = _energies(robot, q, qd, payload, armature, "lagrangian")
    return (E[..., 0] - E[..., 1])[()]


# --------------------------------------------------------------------------- D, c_ijk, C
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
    if payload is out is None and armature is True:
        try:  # the fast path (see _checked)
            D = _call(_crba, robot._dynamics_pack, 1, q)  # type: ignore[attr-defined]
            if D is not None:
                return D
        except (AttributeError, TypeError):
            pass
        if _first(robot, "mass_matrix", "crba", q):
            return mass_matrix(robot, q)
    k = kernels()
    inertial = _inertial(robot, "mass_matrix", payload, True, armature)
    Q, bshape = joint_array(robot, q)
    Q = writable(Q)
    n = robot.n
    D = output(out, (*bshape, n, n), "mass_matrix", Q)
    k.crba_batch(Q, *_args(robot, inertial), D.reshape(-1, n, n))
    return D


def christoffel(
    robot: Robot, q: ArrayLike, *, payload: Any = None, out: Array | None = None
) -> Array:
    """The Christoffel symbols ``c[..., i, j, k] = c_ijk(q)``, shape ``(..., n, n, n)``:

        c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)

    (Spong's indices: symmetric in i and j; the k-th equation of motion is
    ``sum_j d_kj qdd_j + sum_ij c_ijk qd_i qd_j + g_k = tau_k``). The derivatives of D are
    exact, not finite differences. ``out``: as in :func:`mass_matrix`.
    """
    if payload is out is None:
        try:  # the fast path (see _checked)
            c = _call(_christoffel, robot._dynamics_pack, 2, q)  # type: ignore[attr-defined]
            if c is not None:
                return c
        except (AttributeError, TypeError):
            pass
        if _first(robot, "christoffel", "christoffel", q):
            return christoffel(robot, q)
    k = kernels()
    inertial = _inertial(robot, "christoffel", payload)
    Q, bshape = joint_array(robot, q)
    Q = writable(Q)
    n = robot.n
    c = output(out, (*bshape, n, n, n), "christoffel", Q)
    k.christoffel_batch(Q, *_args(robot, inertial), c.reshape(-1, n, n, n))
    return c


def coriolis_matrix(
    robot: Robot, q: ArrayLike, qd: ArrayLike, *, payload: Any = None, out: Array | None = None
) -> Array:
    """The Coriolis/centrifugal matrix ``C(q, qd)``, shape ``(..., n, n)``:
    ``C_kj = sum_i c_ijk(q) qd_i``, so that ``C qd`` holds the Coriolis and centrifugal
    torques and ``dD/dt - 2C`` is skew-symmetric (``dD/dt = C + C^T``). ``out``: as in
    :func:`mass_matrix`."""
    if payload is out is None:
        try:  # the fast path (see _checked)
            C = _call(_coriolis, robot._dynamics_pack, 1, q, qd)  # type: ignore[attr-defined]
            if C is not None:
                return C
        except (AttributeError, TypeError):
            pass
        if _first(robot, "coriolis_matrix", "coriolis", q):
            return coriolis_matrix(robot, q, qd)
    k = kernels()
    inertial = _inertial(robot, "coriolis_matrix", payload)
    (Q, QD), bshape, _ = _joint_inputs(robot, None, False, q=q, qd=qd)
    n = robot.n
    C = output(out, (*bshape, n, n), "coriolis_matrix", Q, QD)
    k.coriolis_batch(Q, QD, *_args(robot, inertial), C.reshape(-1, n, n))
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
    if wrench is payload is out is None and friction is armature is True:
        try:  # the fast path (see _checked)
            tau = _call(_rnea, robot._dynamics_pack, 0, q, qd, qdd)  # type: ignore[attr-defined]
            if tau is not None:
                return tau
        except (AttributeError, TypeError):
            pass
        if _first(robot, "inverse_dynamics", "rnea", q):
            return inverse_dynamics(robot, q, qd, qdd)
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

    One pass computes ``D`` (composite rigid bodies) and the bias ``C qd + g + tau_f +
    J^T F`` (Newton-Euler with ``qdd = 0``); ``D = L L^T`` (Cholesky) then gives ``qdd``
    by two triangular solves. For the arms armkit models (n <= 7 or so) this is as fast as
    the articulated-body algorithm and it reuses the CRBA and RNEA (see docs/dynamics.md).

    Arguments as :func:`inverse_dynamics`, with ``tau (..., n)`` in place of ``qdd``. With
    ``out``, a SingularityError leaves the rows before the singular configuration written.

    Returns:
        ``qdd``, shape ``(..., n)``.

    Raises:
        SingularityError: ``D(q)`` is not positive definite (a joint that moves no
            inertia: a massless link and no armature), so ``qdd`` is not determined.
    """
    if wrench is payload is out is None and friction is armature is True:
        try:  # the fast path (see _checked)
            qdd = _call(_fd, robot._dynamics_pack, 0, q, qd, tau)  # type: ignore[attr-defined]
            if qdd is not None:
                return qdd
        except (AttributeError, TypeError):
            pass
        if _first(robot, "forward_dynamics", "fd", q):
            return forward_dynamics(robot, q, qd, tau)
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
    dynamics: validate, broadcast, run the kernel for one row or a batch."""
    k = kernels()
    forward = "tau" in third
    inertial = _inertial(robot, what, payload, friction, armature)
    (Q, QD, X), bshape, Fw = _joint_inputs(robot, wrench, applied, q=q, qd=qd, **third)
    n = robot.n
    result = output(out, (*bshape, n), what, Q, QD, X, Fw)
    args = (*_args(robot, inertial), robot._gravity)  # type: ignore[attr-defined]
    bad = k.newton_euler_batch(forward, Q, QD, X, *args, Fw, result.reshape(-1, n))
    if bad:  # the inputs were checked: only forward dynamics fails, where D is singular
        _singular(robot, Q, bad - 1, bshape, inertial)
    return result


def _singular(robot: Robot, Q: Array, b: int, bshape: tuple, inertial: Array) -> None:
    k = kernels()
    D = np.empty((1, robot.n, robot.n))
    k.crba_batch(Q[b : b + 1], *_args(robot, inertial), D)
    D = D[0]
    still = [i + 1 for i in range(robot.n) if not D[i, i] > 1e-12 * max(np.abs(D).max(), 1e-300)]
    where = (
        "" if not bshape else f" at configuration {tuple(map(int, np.unravel_index(b, bshape)))}"
    )
    why = (
        f"joint(s) {still} move no inertia (massless links and no armature)"
        if still
        else f"its smallest eigenvalue is {np.linalg.eigvalsh(D)[0]:.3g}"
    )
    raise SingularityError(
        f"forward_dynamics: the mass matrix D(q) of robot {robot.name!r} is not positive "
        f"definite{where} (q = {np.round(Q[b], 6).tolist()}): {why}, so qdd is not determined"
    )
