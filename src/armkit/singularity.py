"""Singular configurations: where the Jacobian loses rank and the arm loses a direction.

At a singularity ``J`` has fewer than ``min(m, n)`` independent columns: some task
velocity cannot be produced at any joint speed (a *lost direction*, a left singular vector
``u`` with ``u^T J = 0``), and some joint motions move nothing (the *null motions*,
``J qdot = 0``). Everything here comes from the singular value decomposition
``J = U diag(s) V^T``:

- :func:`singularity` -> :class:`SingularityReport` for one configuration: rank, singular
  values, manipulability ``sqrt(det(J J^T))``, condition number, lost directions, null
  motions, velocity-ellipsoid axes, and the same for ``J_v`` and ``J_omega`` separately.
- batched scalars: :func:`singular_values`, :func:`manipulability`,
  :func:`condition_number`, :func:`is_singular`.
- :func:`nearest_singularity`: scan a joint path for the configuration closest to singular.

Each function takes either a robot and ``q`` (the Jacobian of the end effector, or of a
point of a link, restricted to ``rows``) or a matrix ``J`` directly (then ``q`` is None).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._inputs import (
    check_robot,
    finite_result,
    flag,
    joint_array,
    matrix_stack,
    overflow_error,
    robot_error,
    row_labels,
    task_rows,
)
from ._linalg import CONDITION_CAP, EPS, condition, power_of_two, rcond_value
from .errors import InputError
from .kinematics import jacobian
from .model import Robot
from .scale.hook import dask_input, over_blocks

__all__ = [
    "PathScan",
    "SingularityReport",
    "condition_number",
    "is_singular",
    "manipulability",
    "nearest_singularity",
    "singular_values",
    "singularity",
]

Array = NDArray[np.float64]
ALL_ROWS = tuple(range(6))
TWIST = tuple(row_labels(ALL_ROWS))
#: A path "passes through" a singularity when its smallest singular value gets this close
#: to zero, relative to the largest.
PATH_RESOLUTION = 1e-9


def _matrix(
    source: Robot | ArrayLike,
    q: ArrayLike | None,
    rows: Any,
    link: int | str | None,
    point: ArrayLike | None,
) -> tuple[Array, tuple[int, ...], int]:
    """(J restricted to ``rows``, the row indices, the number of rows before selection)
    from a robot and q, or from a matrix."""
    if isinstance(source, Robot):
        if q is None:
            raise InputError("q is needed with a robot: singularity(robot, q, ...)")
        J = jacobian(source, q, link=link, point=point)
        if rows is None:
            return J, ALL_ROWS, 6
        idx = task_rows(rows)
        return J[..., list(idx), :], idx, 6
    if isinstance(source, str) or (
        q is not None and not isinstance(source, (np.ndarray, list, tuple))
    ):
        raise robot_error(source)
    if q is not None or link is not None or point is not None:
        raise InputError("q, link and point go with a robot; with a matrix J pass J alone")
    J = matrix_stack(source, "J")
    idx = task_rows(rows, J.shape[-2])
    return J[..., list(idx), :], idx, J.shape[-2]


def _svd_values(J: Array) -> tuple[Array, Array]:
    """``(s', scale)``: the singular values of ``J / scale`` (descending) and ``scale (...,
    1)``, the largest entry of each matrix, so that no entry squared overflows inside the
    SVD; the singular values of J are ``s' * scale``."""
    scale = np.abs(J).max(axis=(-1, -2)) if J.size else np.ones(J.shape[:-2])
    scale = power_of_two(scale)[..., None]
    return np.linalg.svd(J / scale[..., None], compute_uv=False), scale


def singular_values(
    source: Robot | ArrayLike,
    q: ArrayLike | None = None,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
) -> Array:
    """Singular values of J, descending: ``(..., m, n)`` -> ``(..., min(m, n))``."""
    if dask_input(source, q):
        return over_blocks(singular_values, locals())
    J, _, _ = _matrix(source, q, rows, link, point)
    s, scale = _svd_values(J)
    with np.errstate(over="ignore"):
        out = s * scale
    finite_result(out, "singular_values", {"J": J})
    return out


def manipulability(
    source: Robot | ArrayLike,
    q: ArrayLike | None = None,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
) -> Array:
    """Yoshikawa's manipulability ``w = sqrt(det(J J^T))`` = the product of the singular
    values, ``(...)``: the volume of the velocity ellipsoid (up to a constant), 0 exactly at
    a singularity. For a tall J (``m > n``, where ``det(J J^T)`` is always 0) it is
    ``sqrt(det(J^T J))``."""
    if dask_input(source, q):
        return over_blocks(manipulability, locals())
    J, _, _ = _matrix(source, q, rows, link, point)
    return _product(*_svd_values(J), "manipulability", J)


def _product(s: Array, scale: Array, what: str, J: Array) -> Array:
    """The product of the singular values ``s * scale`` (see :func:`_svd_values`), ``(...)``,
    without overflowing on the way; an InputError if the product itself overflows."""
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        direct = np.prod(s * scale, axis=-1)
        # where a partial product overflows but the product does not: by logarithms
        logs = np.sum(np.log(s), axis=-1) + s.shape[-1] * np.log(scale[..., 0])
        w = np.where(np.isfinite(direct), direct, np.exp(logs))
    finite_result(w, what, {"J": J})
    return w


def condition_number(
    source: Robot | ArrayLike,
    q: ArrayLike | None = None,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
) -> Array:
    """``s_max / s_min`` of J, ``(...)``; capped at ``1/eps`` (about 4.5e15), its value at
    and numerically at a singularity."""
    if dask_input(source, q):
        return over_blocks(condition_number, locals())
    J, _, _ = _matrix(source, q, rows, link, point)
    return condition(_svd_values(J)[0])


def is_singular(
    source: Robot | ArrayLike,
    q: ArrayLike | None = None,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    rcond: float | None = None,
) -> Any:
    """True where J has rank ``< min(m, n)``: singular values ``<= rcond * s_max`` count as
    zero (default ``rcond = max(m, n) * eps``). A bool, or a bool array ``(...)``."""
    if dask_input(source, q):
        return over_blocks(is_singular, locals())
    J, _, _ = _matrix(source, q, rows, link, point)
    s, _ = _svd_values(J)
    out = s[..., -1] <= rcond_value(rcond, *J.shape[-2:]) * s[..., 0]
    return bool(out) if out.ndim == 0 else out


@dataclass(frozen=True, eq=False)
class SingularityReport:
    """How close one Jacobian ``J (m, n)`` is to singular, and what it loses there.

    Attributes:
        rows: names of J's rows (``vx ... wz`` for a twist).
        rank: numerical rank (singular values ``> tolerance``).
        singular_values: ``(min(m, n),)``, descending.
        tolerance: the absolute threshold ``rcond * s_max``.
        manipulability: ``sqrt(det(J J^T))``, the product of the singular values.
        condition: ``s_max / s_min``, capped at ``1/eps``.
        lost_directions: ``(m, m - rank)``: orthonormal task directions that no joint
            velocity produces (left singular vectors with ``s ~ 0``, and for a tall J the
            directions beyond its n columns). ``lost_directions.T @ J`` is zero.
        null_motions: ``(n, n - rank)``: orthonormal joint velocities that move nothing,
            ``J @ null_motions = 0``.
        ellipsoid_axes: ``(m, min(m, n))``: column i is ``s_i u_i``, a principal semi-axis
            of the velocity ellipsoid ``{J qdot : |qdot| <= 1}``.
        linear, angular: the same report for ``J_v`` (rows vx, vy, vz) and ``J_omega``
            (wx, wy, wz) when J is a full twist Jacobian, else None (made when first read).

    Singular vectors are signed so that their largest entry is positive.
    """

    rows: tuple[str, ...]
    rank: int
    singular_values: Array
    tolerance: float
    manipulability: float
    condition: float
    lost_directions: Array
    null_motions: Array
    ellipsoid_axes: Array
    jacobian: Array = field(repr=False)
    rcond: float | None = field(default=None, repr=False)

    @cached_property
    def linear(self) -> SingularityReport | None:
        """The report of ``J_v`` (rows vx, vy, vz) of a full twist Jacobian."""
        if self.rows != TWIST:
            return None
        return _report(self.jacobian[:3], self.rows[:3], self.rcond)

    @cached_property
    def angular(self) -> SingularityReport | None:
        """The report of ``J_omega`` (rows wx, wy, wz) of a full twist Jacobian."""
        if self.rows != TWIST:
            return None
        return _report(self.jacobian[3:], self.rows[3:], self.rcond)

    @property
    def is_singular(self) -> bool:
        """Rank below ``min(m, n)``: a direction is lost."""
        return self.rank < len(self.singular_values)

    def _lines(self) -> list[str]:
        k = len(self.singular_values)
        s = np.array2string(self.singular_values, precision=4, suppress_small=False)
        lines = [
            f"rank {self.rank} of {k} ({'SINGULAR' if self.is_singular else 'not singular'}), "
            f"singular values {s}, manipulability {self.manipulability:.4g}, "
            f"condition {self.condition:.3g}"
            + (" (capped: numerically singular)" if self.condition >= CONDITION_CAP else "")
        ]
        for j in range(self.lost_directions.shape[1]):
            u = self.lost_directions[:, j]
            lines.append(f"  lost task direction: {_labelled(u, self.rows)}")
        for j in range(self.null_motions.shape[1]):
            v = self.null_motions[:, j]
            names = tuple(f"q{i + 1}" for i in range(len(v)))
            lines.append(f"  joint motion that moves nothing: {_labelled(v, names)}")
        return lines

    def explain(self) -> str:
        """The report in words. For a full twist Jacobian, also the reports of ``J_v`` and
        ``J_omega``; for an arm of fewer than six joints, which rows were judged: its
        ``6 x n`` J has rank at most n, so "rank n of n" says only that the columns are
        independent, while the rows the arm is meant to control (its position, say) can
        still be singular: ask for them (``rows="position"``) or read J_v below."""
        lines = self._lines()
        linear, angular = self.linear, self.angular
        if linear is None or angular is None:
            return "\n".join(lines)
        m, n = self.jacobian.shape
        if n < m:
            lines.append(
                f"  (judged on all six rows [v; w]: with {n} joint{'s' if n > 1 else ''} the "
                f"arm moves in at most {n} of the 6 task directions, so rank {self.rank} of "
                f"{len(self.singular_values)} is about its {n} columns; for the rows it "
                'controls ask for them, e.g. singularity(robot, q, rows="position"), or '
                "read J_v and J_w below)"
            )
        lines += ["J_v (linear rows vx, vy, vz):", *("  " + x for x in linear._lines())]
        lines += ["J_w (angular rows wx, wy, wz):", *("  " + x for x in angular._lines())]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.explain()


def _labelled(v: Array, names: tuple[str, ...]) -> str:
    parts = [f"{x:+.4f} {n}" for x, n in zip(v, names, strict=True) if abs(x) > 5e-5]
    return " ".join(parts) or "0"


def _signed(M: Array) -> Array:
    """Columns flipped so that each one's largest-magnitude entry is positive."""
    if M.size == 0:
        return M
    big = M[np.argmax(np.abs(M), axis=0), np.arange(M.shape[1])]
    return M * np.where(big < 0, -1.0, 1.0)


#: A matrix whose largest singular value lies in this range is decomposed as it is (its
#: entries are no larger, and none squared leaves float64's range); any other is divided
#: first by a power of two near its largest entry, which is exact, and decomposed again.
_UNSCALED = (1e-150, 1e150)


def _svd(J: Array) -> tuple[Array, Array, Array, float]:
    """``U, s, Vt`` of ``J / scale`` and the scale (1.0 for ordinary matrices)."""
    U, s, Vt = np.linalg.svd(J)
    if _UNSCALED[0] < s[0] < _UNSCALED[1]:
        return U, s, Vt, 1.0
    big = float(np.abs(J).max())
    scale = float(power_of_two(big))
    U, s, Vt = np.linalg.svd(J / scale)
    return U, s, Vt, scale


def _report(J: Array, labels: tuple[str, ...], rcond: float | None) -> SingularityReport:
    """The report of one finite matrix ``J (m, n)``. One SVD; the rest is arithmetic on its
    Python floats (a report is of one configuration: NumPy calls on a handful of numbers
    would cost more than the SVD)."""
    m, n = J.shape
    U, s, Vt, scale = _svd(J)
    values = s.tolist()
    k = len(values)
    tol = rcond_value(rcond, m, n) * values[0]
    rank = sum(v > tol for v in values)
    # the product of the singular values, by logarithms where a partial product overflows
    try:
        w = math.prod(values) * scale**k
    except OverflowError:
        w = math.inf
    if not math.isfinite(w) and all(v > 0 for v in values):
        logs = sum(math.log(v) for v in values) + k * math.log(scale)
        w = math.exp(logs) if logs < 709.78 else math.inf  # past 1.8e308: refused below
    if scale != 1.0:
        with np.errstate(over="ignore"):
            s = s * scale
        tol, values = tol * scale, s.tolist()
    if not (math.isfinite(w) and math.isfinite(values[0])):  # the largest first
        raise overflow_error("singularity", {"J": J}, None)
    smax, smin = values[0], values[-1]
    return SingularityReport(
        rows=labels,
        rank=rank,
        singular_values=s,
        tolerance=tol,
        manipulability=w,
        condition=smax / smin if smin > smax * EPS else CONDITION_CAP,  # _linalg.condition
        lost_directions=_signed(U[:, rank:].copy()) if rank < m else U[:, m:],
        null_motions=_signed(Vt[rank:].T.copy()) if rank < n else Vt[n:].T,
        ellipsoid_axes=U[:, :k] * s,
        jacobian=J,
        rcond=rcond,
    )


def singularity(
    source: Robot | ArrayLike,
    q: ArrayLike | None = None,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    rcond: float | None = None,
) -> SingularityReport:
    """The singularity report of one Jacobian: ``singularity(robot, q)`` (end effector,
    all six twist rows unless ``rows`` says otherwise; ``link``/``point`` as in
    :func:`armkit.jacobian`) or ``singularity(J)`` for any ``(m, n)`` matrix.

    The report's sizes depend on the rank, so it takes one configuration; the batched
    scalars are :func:`singular_values`, :func:`manipulability`, :func:`condition_number`
    and :func:`is_singular`.
    """
    J, idx, m = _matrix(source, q, rows, link, point)
    if J.ndim != 2:
        raise InputError(
            f"singularity() reports on one configuration; got a batch of shape {J.shape[:-2]} "
            "(use manipulability, condition_number or is_singular on batches)"
        )
    labels = TWIST if idx == ALL_ROWS and m == 6 else tuple(row_labels(idx, m))
    report = _report(J, labels, rcond)
    if labels is TWIST and not report.singular_values[0] < 1e100:
        # the reports of J_v and J_w are made when read: they must not overflow then (with
        # entries below 1e100 a product of three singular values cannot)
        manipulability(J[:3]), manipulability(J[3:])
    return report


@dataclass(frozen=True, eq=False)
class PathScan:
    """The result of :func:`nearest_singularity` along a joint path ``(N, n)``.

    Attributes:
        sigma_min: the smallest singular value of J at each path point, ``(N,)``.
        manipulability: at each path point, ``(N,)``.
        index: the path point with the smallest ``sigma_min``.
        t: where along the path the refined minimum lies, in path-index units
            (``index - 1 <= t <= index + 1``; linear interpolation between points).
        q: the configuration there, ``(n,)``.
        sigma: the smallest singular value there.
        singular: the path passes through a singularity: ``sigma <= 1e-9 * s_max`` (the
            resolution of the search; ``report.rank`` says whether ``q`` itself is
            numerically singular).
        report: the :class:`SingularityReport` at ``q``.
    """

    sigma_min: Array
    manipulability: Array
    index: int
    t: float
    q: Array
    sigma: float
    singular: bool
    report: SingularityReport

    def explain(self) -> str:
        """A summary in words (the arrays stay in the attributes)."""
        N = len(self.sigma_min)
        at = f"path point {self.index}" if self.t == self.index else f"t = {self.t:.4g}"
        head = (
            f"{N} path point{'s' if N != 1 else ''}: the nearest singularity is at {at} "
            f"(between points {max(int(np.floor(self.t)), 0)} and "
            f"{min(int(np.ceil(self.t)), N - 1)}), smallest singular value {self.sigma:.3g}"
        )
        verdict = (
            "the path passes through a singularity there"
            if self.singular
            else "the path does not pass through a singularity (within 1e-9 of s_max)"
        )
        q = np.array2string(self.q, precision=4, suppress_small=True)
        return f"{head}; {verdict}\nq there = {q}\n{self.report._lines()[0]}"

    def __str__(self) -> str:
        return self.explain()

    def __repr__(self) -> str:
        return (
            f"PathScan({len(self.sigma_min)} points, t={self.t:.4g}, sigma={self.sigma:.3g}, "
            f"singular={self.singular})"
        )


def nearest_singularity(
    robot: Robot,
    path: ArrayLike,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    rcond: float | None = None,
    refine: bool = True,
) -> PathScan:
    """Scan a joint path for its configuration nearest to a singularity.

    Computes the smallest singular value of J at every point of ``path (N, n)`` (one batched
    call), takes the smallest, and (``refine=True``) narrows it down on the straight joint
    segments on either side with a golden-section search, so that a singularity crossed
    between two samples is found too.
    """
    check_robot(robot)
    P, pshape = joint_array(robot, path, "path")
    if len(pshape) != 1 or P.shape[0] < 1:
        raise InputError(
            f"path must be configurations one after another, shape (N, {robot.n}) with N >= 1; "
            f"got shape {(*pshape, robot.n)}"
        )
    refine = flag(refine, "refine")
    idx = list(task_rows(rows))

    def smin(Q: Array) -> Array:
        s, scale = _svd_values(jacobian(robot, Q, link=link, point=point)[..., idx, :])
        with np.errstate(over="ignore"):
            out = s * scale
        finite_result(out, "nearest_singularity", {"path": P})
        return out

    J = jacobian(robot, P, link=link, point=point)[..., idx, :]
    s = smin(P)
    sig, w = s[:, -1], _product(*_svd_values(J), "nearest_singularity", J)
    i = int(np.argmin(sig))
    t, q, best = float(i), P[i].copy(), float(sig[i])
    if refine and P.shape[0] > 1:

        def at(tt: float) -> Array:
            j = min(int(np.floor(tt)), P.shape[0] - 2)
            f = tt - j
            return (1 - f) * P[j] + f * P[j + 1]

        a, b = max(i - 1, 0), min(i + 1, P.shape[0] - 1)
        g = (np.sqrt(5.0) - 1) / 2
        x1, x2 = b - g * (b - a), a + g * (b - a)
        f1, f2 = smin(at(x1))[-1], smin(at(x2))[-1]
        for _ in range(80):
            if f1 < f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - g * (b - a)
                f1 = smin(at(x1))[-1]
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + g * (b - a)
                f2 = smin(at(x2))[-1]
        tt = x1 if f1 < f2 else x2
        ft = min(f1, f2)
        if ft < best:
            t, q, best = float(tt), at(tt), float(ft)
    report = singularity(robot, q, rows=idx, link=link, point=point, rcond=rcond)
    return PathScan(
        sigma_min=sig,
        manipulability=w,
        index=i,
        t=t,
        q=q,
        sigma=best,
        singular=bool(best <= PATH_RESOLUTION * report.singular_values[0]),
        report=report,
    )
