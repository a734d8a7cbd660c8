"""Statics (notes §4): forces, moments, wrenches and the joint torques that hold them.

- :class:`Wrench`: a force ``f`` and a moment ``n`` about a point, in some frame's axes;
  ``[f; n]`` as a 6-vector. Wrenches at one point add; moving one to another point adds
  the moment of its force (``n' = n + (p_old - p_new) x f``); a force slides along its line
  of action without changing anything.
- :func:`joint_torques`: ``tau = J(q)^T F`` for a wrench at the end effector or at any point
  of any link.
- :func:`gravity_torques`: ``g(q)``, the torques that hold the arm still under its own
  weight (the same ``g(q)`` as in the equations of motion, notes §5).
- :func:`payload_torques`: the extra torques that hold a point mass.

Sign convention (the notes' §4.1): ``F = [f; n]`` is what the robot **exerts on** its
environment ("way one": the end effector pushes on an unmovable object with ``(f, n)``).
Equivalently ``-F`` is applied **to** the robot and ``tau`` holds it still ("way two").
Pass ``applied=True`` to give the wrench applied to the robot instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._dispatch import call, fast, kernels
from ._inputs import (
    as_float_array,
    check_finite,
    check_robot,
    finite_result,
    flag,
    gravity_note,
    joint_array,
    massless_note,
    number,
    per_joint,
    point_target,
    task_rows,
    vector,
)
from .errors import InputError, ModelError, brief
from .kinematics import fk_all, jacobian
from .model import Robot
from .scale.hook import dask_input, over_blocks

__all__ = [
    "Capacity",
    "ForceEllipsoid",
    "Wrench",
    "WrenchSolution",
    "force_capacity",
    "force_ellipsoid",
    "gravity_torques",
    "joint_torques",
    "payload_capacity",
    "payload_torques",
    "wrench_from_torques",
]

Array = NDArray[np.float64]
_JOINT_TORQUES, _GRAVITY = fast["joint_torques"], fast["gravity_torques"]


def _rotation(R: Any, name: str) -> Array:
    R = as_float_array(R, name)
    if R.shape != (3, 3):
        raise InputError(f"{name} must be a 3x3 rotation matrix; got shape {R.shape}")
    check_finite(R, name)
    with np.errstate(over="ignore", invalid="ignore"):
        ok = np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
    if not ok:
        raise InputError(f"{name} must be a rotation matrix (orthonormal, det +1)")
    return R


def _finite_wrench(f: Array, n: Array, what: str) -> None:
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(n))):
        raise InputError(
            f"{what}: the wrench is beyond float64's range there (|f| up to "
            f"{np.abs(f[np.isfinite(f)]).max(initial=0):.3g}); scale it down"
        )


@dataclass(frozen=True, eq=False)
class Wrench:
    """A force ``f`` and a moment ``n`` acting about ``point``, in the axes of ``frame``.

    Args:
        force: ``f``, shape ``(3,)`` (N), components in the axes of ``frame``.
        moment: ``n``, shape ``(3,)`` (N m), about ``point``; default zero.
        point: where the force acts / the moment is taken about, in world coordinates,
            shape ``(3,)``; ``None`` means "the point the wrench is used at" (the end
            effector, or the point given to :func:`joint_torques`).
        frame: the name of the axes the components are in (default ``"world"``).
        R_world_frame: the rotation of those axes in the world, shape ``(3, 3)``.

    ``vector`` is the 6-vector ``[f; n]`` of the notes.
    """

    force: Array
    moment: Array = field(default_factory=lambda: np.zeros(3))
    point: Array | None = None
    frame: str = "world"
    R_world_frame: Array = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.frame, str):
            raise InputError(f"Wrench: frame must be a name (a string); got {brief(self.frame)}")
        for name in ("force", "moment"):
            arr = vector(getattr(self, name), 3, name).copy()
            arr.setflags(write=False)
            set_(self, name, arr)
        if self.point is not None:
            p = vector(self.point, 3, "point").copy()
            p.setflags(write=False)
            set_(self, "point", p)
        R = _rotation(self.R_world_frame, "R_world_frame").copy()
        R.setflags(write=False)
        set_(self, "R_world_frame", R)

    @classmethod
    def from_vector(cls, F: ArrayLike, point: ArrayLike | None = None, **kw: Any) -> Wrench:
        """From the 6-vector ``[f; n]``."""
        F = vector(F, 6, "F")
        return cls(F[:3], F[3:], point, **kw)

    @property
    def vector(self) -> Array:
        """``[f; n]``, shape ``(6,)``."""
        return np.concatenate([self.force, self.moment])

    def in_world(self) -> Wrench:
        """The same wrench with its components in world axes."""
        R = self.R_world_frame
        with np.errstate(over="ignore", invalid="ignore"):
            f, n = R @ self.force, R @ self.moment
        _finite_wrench(f, n, "Wrench.in_world")
        return Wrench(f, n, self.point, "world", np.eye(3))

    def expressed_in(self, R_world_frame: ArrayLike, frame: str = "frame") -> Wrench:
        """The same wrench with components in the axes of another frame
        (``f_B = R_world_B^T f_world``). The point stays in world coordinates."""
        R = _rotation(R_world_frame, "R_world_frame")
        w = self.in_world()
        with np.errstate(over="ignore", invalid="ignore"):
            f, n = R.T @ w.force, R.T @ w.moment
        _finite_wrench(f, n, "Wrench.expressed_in")
        return Wrench(f, n, self.point, frame, R)

    def at(self, point: ArrayLike) -> Wrench:
        """The equivalent wrench about another point (notes §4): the force is unchanged and
        the moment gains the moment of the force, ``n' = n + (p_old - p_new) x f``."""
        if self.point is None:
            raise InputError("this wrench has no point; give it one before moving it")
        new = vector(point, 3, "point")
        R = self.R_world_frame
        with np.errstate(over="ignore", invalid="ignore"):
            f_world = R @ self.force
            n_world = R @ self.moment + np.cross(self.point - new, f_world)
            n_frame = R.T @ n_world
        _finite_wrench(f_world, n_frame, "Wrench.at")
        return Wrench(self.force, n_frame, new, self.frame, R)

    def __add__(self, other: Wrench) -> Wrench:
        """Wrenches about the same point add (in the same axes)."""
        if not isinstance(other, Wrench):
            raise InputError(f"a Wrench adds only to a Wrench; got {brief(other)}")
        same_point = (self.point is None and other.point is None) or (
            self.point is not None and other.point is not None
            and np.allclose(self.point, other.point, rtol=0, atol=1e-12)
        )  # fmt: skip
        if not same_point:
            raise InputError(
                "wrenches add only about the same point; move one first with .at(point)"
            )
        if not np.allclose(self.R_world_frame, other.R_world_frame, atol=1e-12):
            other = other.expressed_in(self.R_world_frame, self.frame)
        with np.errstate(over="ignore", invalid="ignore"):
            f, n = self.force + other.force, self.moment + other.moment
        _finite_wrench(f, n, "Wrench +")
        return Wrench(f, n, self.point, self.frame, self.R_world_frame)

    def equivalent(self, other: Wrench, atol: float = 1e-9) -> bool:
        """True when both have the same effect on a rigid body: the same resultant force and
        the same moment about a common point (notes §4: a force anywhere on its line of
        action is equivalent)."""
        if not isinstance(other, Wrench):
            raise InputError(f"equivalent compares two Wrench objects; got {brief(other)}")
        atol = number(atol, "atol", minimum=0.0)
        a, b = self.in_world(), other.in_world()
        if a.point is not None and b.point is not None:
            b = b.at(a.point)
        elif (a.point is None) != (b.point is None):
            raise InputError("compare wrenches that both have a point, or both have none")
        return bool(
            np.allclose(a.force, b.force, rtol=0, atol=atol)
            and np.allclose(a.moment, b.moment, rtol=0, atol=atol)
        )

    def __repr__(self) -> str:
        def six(v: Array) -> str:
            return "[" + ", ".join(f"{x + 0.0:.6g}" for x in v) + "]"

        at = "" if self.point is None else f" about {six(self.point)}"
        return (
            f"Wrench(f={six(self.force)} N, n={six(self.moment)} N m{at}, "
            f"{brief(self.frame, 40)[1:-1]} axes)"
        )


def wrench_vectors(
    robot: Robot, Q: Array, bshape: tuple, F: Any, link: Any, point: Any
) -> tuple[Array, Array, tuple]:
    """``(F_rows, Q_rows, shape)``: the world-frame 6-vectors ``[f; n]`` about the point that
    ``link``/``point`` name (as in :func:`armkit.jacobian`), one per configuration of the
    broadcast batch ``shape``, with the configurations broadcast to match. ``F`` is a
    :class:`Wrench` (moved from its point) or 6-vectors ``(..., 6)``; ``Q (N, n)`` comes
    from ``joint_array`` with batch shape ``bshape``."""
    if isinstance(F, Wrench):
        w = F.in_world()
        vec = w.vector
        if w.point is None:
            return np.broadcast_to(vec, (Q.shape[0], 6)), Q, bshape
        # Move the wrench from its point to the point the Jacobian is taken at.
        k, X = point_target(robot, link, point)
        frames = fk_all(robot, Q)[:, k] @ X  # (N, 4, 4)
        p_jac = frames[:, :3, 3]
        with np.errstate(over="ignore", invalid="ignore"):
            moments = vec[3:] + np.cross(w.point - p_jac, vec[:3])
        finite_result(moments, "the wrench moved to the Jacobian's point", {"F": vec})
        return np.concatenate([np.broadcast_to(vec[:3], moments.shape), moments], 1), Q, bshape
    arr = as_float_array(F, "F")
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise InputError(
            f"F must be a Wrench or a 6-vector [f; n] of shape (..., 6); got shape {arr.shape}"
        )
    check_finite(arr, "F")
    try:
        shape = np.broadcast_shapes(bshape, arr.shape[:-1])
    except ValueError:
        raise InputError(
            f"the batch shapes of q {bshape} and F {arr.shape[:-1]} do not broadcast"
        ) from None
    Qb = np.broadcast_to(Q.reshape(*bshape, robot.n), (*shape, robot.n)).reshape(-1, robot.n)
    Fb = np.broadcast_to(arr, (*shape, 6)).reshape(-1, 6)
    return Fb, Qb, shape


def joint_torques(
    robot: Robot,
    q: ArrayLike,
    F: Wrench | ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    applied: bool = False,
) -> Array:
    """``tau = J(q)^T F`` (notes §4.1): the joint torques (forces, for prismatic joints) for
    a wrench at the end effector or at a point of a link.

    In the notes' words: by default ``F = [f^0; n^0]`` is the force/moment pair the robot
    **exerts** on its environment while held still ("way one"); with ``applied=True``,
    ``F`` is the pair **applied to** the robot and ``tau`` keeps it from moving ("way two",
    which gives ``-J^T F``).

    Args:
        robot: the manipulator.
        q: joint values ``(n,)`` or ``(..., n)``.
        F: a :class:`Wrench` (moved to the Jacobian's point if it has one) or world-frame
            6-vectors ``[f; n]`` about that point, shape ``(6,)`` or ``(..., 6)``,
            broadcasting with q.
        link, point: where the wrench acts, as in :func:`armkit.jacobian` (default the end
            effector).
        applied: ``F`` is applied to the robot rather than exerted by it.

    Returns:
        ``tau``, shape ``(..., n)``.
    """
    check_robot(robot)
    if link is None and point is None and applied is False:
        tau = _JOINT_TORQUES(robot.packed, q, F)  # one configuration (None for anything else)
        if tau is not None:
            return tau
    if dask_input(q, F):
        return over_blocks(joint_torques, locals())
    applied = flag(applied, "applied")
    Q, bshape = joint_array(robot, q)
    Fw, Qb, shape = wrench_vectors(robot, Q, bshape, F, link, point)
    k, X = point_target(robot, link, point)
    X12 = np.ascontiguousarray(X[:3].reshape(1, 12))
    Fw = -Fw if applied else Fw
    tau = np.empty((Qb.shape[0], robot.n))
    call("joint_torques", kernels().statics.joint_torques, Qb.shape[0], robot.packed, Qb, k,
         X12, Fw, tau, names=("q", "", "point", "F"), batch=shape)  # fmt: skip
    return tau.reshape(*shape, robot.n)


def gravity_torques(robot: Robot, q: ArrayLike) -> Array:
    """``g(q)``: the joint torques that hold the arm still under its own weight.

    Each joint carries the weight of the links beyond it (notes §4.2 joint by joint); this is
    also ``g(q) = dP/dq`` in ``D(q) qdd + C(q, qd) qd + g(q) = tau`` (notes §5). Gravity is
    ``robot.gravity`` (world frame).

    Returns:
        ``(..., n)``.

    A link without inertial parameters counts as massless (said once:
    :class:`armkit.ModelWarning`), as the links of a textbook statics problem.
    """
    check_robot(robot)
    if robot.idle_gravity:
        gravity_note(robot, "gravity_torques")
    g = _GRAVITY(robot.packed, q)  # one configuration (None for anything else: a dask array)
    if g is not None:
        return g
    if dask_input(q):
        return over_blocks(gravity_torques, locals())
    if not robot.has_inertia:
        massless_note(robot, "gravity_torques")
        robot = robot.with_massless_links()
        g = _GRAVITY(robot.packed, q)
        if g is not None:
            return g
    Q, bshape = joint_array(robot, q)
    out = np.empty((Q.shape[0], robot.n))
    call("gravity_torques", kernels().statics.gravity_torques, Q.shape[0], robot.packed, Q, out,
         names=("q",), batch=bshape)  # fmt: skip
    return out.reshape(*bshape, robot.n)


def payload_torques(
    robot: Robot,
    q: ArrayLike,
    mass: float,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
) -> Array:
    """The extra joint torques that hold a point mass ``mass`` (kg) at the end effector (or
    at ``point`` of ``link``) in the robot's gravity field: ``J_v^T (-mass * gravity)``.

    Returns:
        ``(..., n)``.
    """
    if dask_input(q):
        return over_blocks(payload_torques, locals())
    check_robot(robot)
    m = number(mass, "mass", minimum=0.0)
    if robot.idle_gravity:
        gravity_note(robot, "payload_torques")
    with np.errstate(over="ignore"):
        weight = np.concatenate([m * robot.gravity, np.zeros(3)])  # applied to the robot
    finite_result(weight, "payload_torques", {"mass": np.array([m])})
    return joint_torques(robot, q, weight, link=link, point=point, applied=True)


# ---------------------------------------------------------------------- capacity
@dataclass(frozen=True)
class Capacity:
    """The largest load the joints can hold within their torque limits.

    Attributes:
        value: the largest payload (kg) or force magnitude (N); ``inf`` when no joint
            feels the load (e.g. a force along a singular direction the structure takes),
            0 when the arm cannot even hold itself (see ``feasible``).
        limiting_joint: the joint (1..n) whose limit is reached first, or None.
        tau: the joint torques at that load, shape ``(n,)`` (gravity included if asked).
        tau_max: the limits used, shape ``(n,)``.
        feasible: False when the torques without any load already exceed a limit.
        note: what was assumed, or "": links without inertial parameters taken as
            massless (their weight is not in ``tau``).
    """

    value: float
    limiting_joint: int | None
    tau: Array
    tau_max: Array
    feasible: bool
    note: str = ""

    def __str__(self) -> str:
        note = f" ({self.note})" if self.note else ""
        if not self.feasible:
            return f"infeasible: the arm cannot hold itself within its torque limits{note}"
        lim = f", limited by joint {self.limiting_joint}" if self.limiting_joint else ""
        return f"{self.value:.6g}{lim}{note}"


def _limits(robot: Robot, tau_max: ArrayLike | None) -> Array:
    if tau_max is None:
        missing = [i for i, lk in enumerate(robot.links, 1) if lk.tau_max is None]
        if missing:
            raise ModelError(
                f"robot {robot.name!r} has no torque limit (tau_max) for link(s) {missing}; "
                "give the limits (tau_max=[...], or --tau-max on the command line) or add "
                "tau_max to the robot file"
            )
        return np.array([lk.tau_max for lk in robot.links], dtype=float)
    lim = per_joint(robot, tau_max, "tau_max")
    if np.any(lim <= 0):
        raise InputError(f"tau_max must be positive; got {brief(lim.tolist())}")
    return lim


def _largest_scale(base: Array, per_unit: Array, lim: Array) -> tuple[float, int | None, bool]:
    """The largest s >= 0 with |base + s * per_unit| <= lim componentwise."""
    if np.any(np.abs(base) > lim * (1 + 1e-12)):
        return 0.0, None, False
    s_max, joint = np.inf, None
    # A joint feels the load when its torque per unit is more than rounding of the others'.
    felt = 1e-14 * float(np.abs(per_unit).max(initial=0.0))
    for i in range(base.size):
        with np.errstate(over="ignore"):
            if per_unit[i] > felt:
                s = (lim[i] - base[i]) / per_unit[i]
            elif per_unit[i] < -felt:
                s = (-lim[i] - base[i]) / per_unit[i]
            else:
                continue
        if not math.isfinite(s):
            raise InputError(
                f"the capacity is beyond float64's range (tau_max up to {lim.max():.3g} against "
                f"{abs(per_unit[i]):.3g} per unit at joint {i + 1}); scale tau_max down"
            )
        if s < s_max:
            s_max, joint = float(s), i + 1
    return s_max, joint, True


def _capacity(
    robot: Robot, q: Any, per_unit: Array, tau_max: Any, gravity: bool, what: str
) -> Capacity:
    lim = _limits(robot, tau_max)
    note = massless_note(robot, what) if gravity else ""
    base = gravity_torques(robot, q) if gravity else np.zeros(robot.n)
    s, joint, ok = _largest_scale(base, per_unit, lim)
    tau = base + (s if np.isfinite(s) else 0.0) * per_unit
    return Capacity(s, joint, tau, lim, ok, note.split(": ", 1)[-1])


def _single_q(robot: Robot, q: Any) -> Array:
    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    if bshape:
        raise InputError(
            f"q must be one configuration of shape ({robot.n},) here; got a batch {bshape}"
        )
    return Q[0]


def payload_capacity(
    robot: Robot,
    q: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    include_gravity: bool = True,
) -> Capacity:
    """The largest point mass (kg) the arm can hold still at q (at the end effector, or
    at ``point`` of ``link``) without any joint exceeding ``|tau_i| <= tau_max_i``.

    The holding torques are ``g(q) + m * payload_torques(q, 1 kg)`` (``g`` only when
    ``include_gravity``: the arm's own weight uses up part of each joint's torque; links
    without inertial parameters count as massless, as ``note`` says). ``tau_max``: a
    limit per joint ``(n,)`` or one for all; default the robot's ``tau_max`` limits.
    """
    q1 = _single_q(robot, q)
    gravity = flag(include_gravity, "include_gravity")
    if robot.idle_gravity:
        gravity_note(robot, "payload_capacity")
    per_kg = payload_torques(robot, q1, 1.0, link=link, point=point)
    return _capacity(robot, q1, per_kg, tau_max, gravity, "payload_capacity")


def force_capacity(
    robot: Robot,
    q: ArrayLike,
    direction: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    include_gravity: bool = False,
) -> Capacity:
    """The largest force (N) the arm can exert along ``direction`` (world axes, any
    length) at the end effector or a link point, within ``|tau_i| <= tau_max_i``.

    ``tau = J_v^T (s u)`` for the unit direction ``u`` (plus ``g(q)`` when
    ``include_gravity``, links without inertial parameters massless). ``inf`` means no
    joint feels that force: the structure takes it (a singular direction of ``J_v^T``).
    ``tau_max``: as in :func:`payload_capacity`.
    """
    q1 = _single_q(robot, q)
    u = vector(direction, 3, "direction")
    u = u / np.abs(u).max() if np.any(u) else u  # no overflow in the norm
    norm = np.linalg.norm(u)
    if norm == 0:
        raise InputError("direction must be a nonzero 3-vector")
    gravity = flag(include_gravity, "include_gravity")
    if gravity and robot.idle_gravity:
        gravity_note(robot, "force_capacity with include_gravity=True")
    F = np.concatenate([u / norm, np.zeros(3)])
    per_newton = joint_torques(robot, q1, F, link=link, point=point)
    return _capacity(robot, q1, per_newton, tau_max, gravity, "force_capacity")


@dataclass(frozen=True)
class ForceEllipsoid:
    """The forces the joints produce with ``|tau| <= 1``: ``{F : F^T J J^T F <= 1}``.

    Attributes:
        axes: unit directions of the principal axes, columns, shape ``(m, m)``.
        radii: their half-lengths, shape ``(m,)``, largest first; ``inf`` along directions
            the joints do not feel (singular directions of ``J^T``): the structure holds
            any force there. Force and velocity ellipsoids share axes with inverse radii.
        rank: the rank of ``J``.
        is_singular: ``rank < m``: some radius is ``inf`` (the configuration is singular
            for these rows); :meth:`explain` says along which directions.
    """

    axes: Array
    radii: Array
    rank: int
    is_singular: bool

    def explain(self) -> str:
        """The ellipsoid in words: its radii, and the directions without a bound."""
        m = len(self.radii)
        finite = self.radii[np.isfinite(self.radii)]
        head = (
            f"force ellipsoid (|tau| <= 1): radii {np.array2string(finite, precision=4)}"
            if finite.size
            else "force ellipsoid (|tau| <= 1): no finite radius"
        )
        if not self.is_singular:
            return f"{head}; rank {self.rank} of {m}: every force direction is bounded"
        free = self.axes[:, ~np.isfinite(self.radii)]
        dirs = "; ".join(np.array2string(u, precision=4, suppress_small=True) for u in free.T)
        return (
            f"{head}; rank {self.rank} of {m}, SINGULAR: unbounded (radius inf) along {dirs}: "
            "no joint feels a force there, the structure holds any force along it"
        )

    def __str__(self) -> str:
        return self.explain()


def force_ellipsoid(
    robot: Robot,
    q: ArrayLike,
    *,
    rows: Any = "position",
    link: int | str | None = None,
    point: ArrayLike | None = None,
    rtol: float = 1e-10,
) -> ForceEllipsoid:
    """The force ellipsoid at q (default: forces, rows ``J_v``; ``rows="all"`` for
    wrenches; any task rows, see :func:`armkit.joint_velocity`). Radii are ``1 / sigma_i``
    of the singular values of the selected rows of J."""
    q1 = _single_q(robot, q)
    sel = list(task_rows(rows))
    rtol = number(rtol, "rtol", above=0.0, below=1.0)
    J = jacobian(robot, q1, link=link, point=point)[sel]
    U, sigma, _ = np.linalg.svd(J)
    m = J.shape[0]
    sig = np.zeros(m)
    sig[: sigma.size] = sigma
    tol = rtol * max(sig.max(), 1.0)
    with np.errstate(divide="ignore"):
        radii = np.where(sig > tol, 1.0 / np.where(sig > tol, sig, 1.0), np.inf)
    order = np.argsort(-radii, kind="stable")
    rank = int(np.sum(sig > tol))
    return ForceEllipsoid(U[:, order], radii[order], rank, rank < m)


# ---------------------------------------------------------------- inverse statics
@dataclass(frozen=True, eq=False)
class WrenchSolution:
    """The end-effector wrench that given joint torques produce: ``J^T F = tau``.

    Attributes:
        F: ``[f; n]``, world axes, about the Jacobian's point, shape ``(..., 6)``; rows not
            asked for (``rows``) are zero.
        rows: the wrench components solved for (indices into ``[fx, fy, fz, nx, ny, nz]``).
        exact: whether ``J^T F = tau`` holds. False for a redundant arm whose torques have
            a part no end-effector wrench makes (it moves the arm internally), or when the
            selected rows cannot balance tau.
        residual: ``|J^T F - tau|`` (N m / N); when not exact, no wrench does better.
        method, rank, condition: as in :class:`armkit.velocity.VelocitySolution`, for the
            matrix ``J^T``.
        solution: the underlying :class:`~armkit.velocity.VelocitySolution`.
    """

    F: Array
    rows: tuple[int, ...]
    exact: Any
    residual: Any
    method: Any
    rank: Any
    condition: Any
    solution: Any

    def explain(self) -> str:
        """What the wrench means, in the notes' words (one configuration)."""
        if self.F.ndim > 1:
            raise InputError("explain() takes one solution; this is a batch")
        meth, r = self.method, self.residual
        if meth == "inverse":
            return "J^T is square and invertible: F is the one wrench these torques produce"
        if meth == "left_pinv":
            if self.exact:
                return "these torques produce exactly this wrench (J^T F = tau holds)"
            return (
                "no end-effector wrench produces these torques exactly: part of tau moves "
                "the arm without loading the end effector (the null space of J); F is the "
                f"least-squares wrench, |J^T F - tau| = {r:.3g}"
            )
        if meth == "right_pinv":
            return (
                "many wrenches give these torques: the structure carries any wrench in the "
                "null space of J^T without joint torque; F is the smallest of them"
            )
        if meth == "svd":
            return f"J is singular (rank {self.rank}): F is the smallest least-squares wrench" + (
                "; it balances tau exactly" if self.exact else f", residual {r:.3g}"
            )
        return f"damped least squares: F is bounded but J^T F = tau is not exact ({r:.3g})"


def wrench_from_torques(
    robot: Robot,
    q: ArrayLike,
    tau: ArrayLike,
    *,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    rows: Any = None,
    method: str = "auto",
    rcond: float | None = None,
) -> WrenchSolution:
    """Inverse statics: the wrench ``F = [f; n]`` that joint torques ``tau`` make the robot
    exert at the end effector (or a link point), solving ``J(q)^T F = tau`` with the same
    solver, and the same report of exactness, as velocity solving.

    Args:
        robot, q: the manipulator and its configuration(s) ``(..., n)``.
        tau: joint torques ``(n,)`` or ``(..., n)``.
        link, point: where, as in :func:`armkit.jacobian`.
        rows: the wrench components to solve for (e.g. ``"x,y,z"`` for a pure force);
            the others are held at zero.
        method, rcond: passed to :func:`armkit.solve_velocity`.
    """
    if dask_input(q, tau):
        return over_blocks(wrench_from_torques, locals())
    from .velocity import solve_velocity

    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    T, tshape = joint_array(robot, tau, "tau")
    try:
        shape = np.broadcast_shapes(bshape, tshape)
    except ValueError:
        raise InputError(
            f"the batch shapes of q {bshape} and tau {tshape} do not broadcast"
        ) from None
    sel = task_rows(rows, 6)
    J = jacobian(robot, Q.reshape(*bshape, robot.n), link=link, point=point)
    A = np.swapaxes(J[..., sel, :], -1, -2)  # (..., n, len(sel)): J^T restricted to rows
    sol = solve_velocity(A, T.reshape(*tshape, robot.n), method=method, rcond=rcond)  # type: ignore[arg-type]
    F = np.zeros((*shape, 6))
    F[..., list(sel)] = sol.qdot
    return WrenchSolution(F, sel, sol.exact, sol.residual, sol.method, sol.rank, sol.condition, sol)
