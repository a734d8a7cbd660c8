"""Solving ``xdot = J qdot`` for ``qdot`` (notes §1), and saying whether the answer is exact.

The notes' three cases, for ``J`` of shape ``m x n``:

- §1.1 square (``m = n``) and invertible: ``qdot = J^-1 xdot``, the one solution.
- §1.2 tall (``m > n``): the left pseudoinverse ``(J^T J)^-1 J^T`` "will always give an
  answer, but it might not be the correct answer": it is correct exactly when
  ``xdot = J J^+ xdot`` (a solution exists); otherwise it is the least-squares answer, the
  ``qdot`` whose task velocity ``J qdot`` is closest to ``xdot``.
- §1.3 fat (``m < n``) with independent rows: the right pseudoinverse
  ``J^T (J J^T)^-1`` gives, of the infinitely many solutions, the one with the smallest
  ``|qdot|``; any solution is that one plus a null-space motion ``(I - J^+ J) z``.

:func:`solve_velocity` covers all three, plus rank-deficient matrices (truncated SVD) and
damped least squares, through one singular value decomposition ``J = U diag(s) V^T``
(never an explicit inverse of ``J^T J``), and returns a :class:`VelocitySolution` that
states the method, whether ``J qdot = xdot`` holds, the residual, the rank and the
condition number. It works for any matrix, not only Jacobians (statics solves
``J^T F = tau`` with it). :func:`left_pinv` and :func:`right_pinv` are the notes' formulas
written out, for teaching and for checking.

:func:`joint_velocity` does the same from a robot and a configuration, for the task rows
asked for (``rows="x,y,z"``, ...), with an optional secondary objective in the null space
(:func:`joint_limit_gradient`, :func:`manipulability_gradient`, or a user ``z``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _boundary as kb  # the kernels' statuses, codes and result columns
from ._dispatch import announce, kernels, run_batch
from ._inputs import (
    as_float_array,
    check_robot,
    finite_result,
    joint_array,
    matrix_stack,
    nonfinite_error,
    number,
    row_labels,
    task_rows,
    writable,
)
from ._linalg import EPS, ILL_CONDITIONED, power_of_two, rcond_value
from .errors import InputError, SingularityError, brief
from .model import Robot
from .scale.hook import dask_input, over_blocks

__all__ = [
    "METHODS",
    "VelocitySolution",
    "joint_limit_gradient",
    "joint_velocity",
    "left_pinv",
    "manipulability_gradient",
    "null_space",
    "null_space_projector",
    "right_pinv",
    "solve_velocity",
]

Array = NDArray[np.float64]
Method = Literal["auto", "inverse", "left_pinv", "right_pinv", "svd", "damped"]
METHODS = ("auto", "inverse", "left_pinv", "right_pinv", "svd", "damped")

#: ``method="auto"`` switches to damped least squares above this condition number, where
#: the exact answer would amplify rounding errors and joint speeds by more than 1e8.
COND_MAX = 1e8
#: Damping used when none is given: this fraction of the largest singular value.
DEFAULT_DAMPING = 1e-3
#: ``exact`` means ``|J qdot - xdot| <= EXACT_RTOL * max(|xdot|, s_max |qdot|)``.
EXACT_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class VelocitySolution:
    """The answer of :func:`solve_velocity` for ``xdot = J qdot``, ``J`` of shape
    ``(..., m, n)``. For a single matrix the per-matrix fields are Python scalars; for a
    batch they are arrays of the batch shape ``(...)``.

    Attributes:
        qdot: the joint velocities, ``(..., n)`` (null-space part included, if asked).
        method: how it was computed, ``(...)``: ``"inverse"`` (square, invertible: the
            one solution), ``"left_pinv"`` (tall, independent columns: the solution if one
            exists, else the least-squares answer), ``"right_pinv"`` (fat, independent
            rows: the minimum-norm solution), ``"svd"`` (rank-deficient: truncated SVD
            pseudoinverse, singular values ``<= tolerance`` dropped; the minimum-norm
            least-squares answer), ``"damped"`` (damped least squares,
            ``qdot = J^T (J J^T + damping^2 I)^-1 xdot``: bounded near singularities, never
            exact unless ``xdot = 0``).
        exact: whether ``J qdot = xdot`` holds (the notes' check ``xdot = J J^+ xdot``):
            ``residual <= 1e-9 * max(|xdot|, s_max |qdot|)``, ``(...)``.
        residual: ``|J qdot - xdot|`` (2-norm, units of ``xdot``), ``(...)``. When
            ``exact`` is False and the method is a pseudoinverse, no ``qdot`` has a smaller
            residual: ``qdot`` is the least-squares answer.
        rank: numerical rank of ``J``: singular values ``> tolerance``, ``(...)``.
        condition: ``s_max / s_min`` over the ``min(m, n)`` singular values, capped at
            ``1/eps`` (about 4.5e15) where ``s_min`` is rounding noise or zero, ``(...)``.
        tolerance: the absolute singular-value threshold of ``rank``:
            ``rcond * s_max``, ``(...)``.
        damping: the damping ``lambda`` used (units of ``J``), 0.0 unless ``method`` is
            ``"damped"``, ``(...)``.
        singular_values: of ``J``, descending, ``(..., min(m, n))``.
        qdot_null: the null-space part ``(I - J^+ J) z`` included in ``qdot`` (zeros
            without ``z``), ``(..., n)``.
    """

    qdot: Array
    method: Any
    exact: Any
    residual: Any
    rank: Any
    condition: Any
    tolerance: Any
    damping: Any
    singular_values: Array
    qdot_null: Array

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape ``(...)``."""
        return self.qdot.shape[:-1]

    def explain(self) -> str:
        """What the answer means, in the notes' words (one configuration)."""
        if self.shape:
            raise InputError(f"explain() takes one solution; this is a batch of {self.shape}")
        r, meth = self.residual, self.method
        if meth == "inverse":
            text = "J is square and invertible: qdot = J^-1 xdot is the one solution"
        elif meth == "left_pinv":
            text = "J is tall with independent columns: qdot = (J^T J)^-1 J^T xdot " + (
                "is the solution (J qdot = xdot holds)"
                if self.exact
                else f"is NOT a solution: no qdot gives xdot; this one leaves the "
                f"smallest error |J qdot - xdot| = {r:.3g} (least squares)"
            )
        elif meth == "right_pinv":
            text = (
                "J is fat with independent rows: qdot = J^T (J J^T)^-1 xdot is the "
                "minimum-norm solution (every other solution adds a null-space motion)"
            )
        elif meth == "svd":
            text = (
                f"J is rank-deficient (rank {self.rank}, singular values <= "
                f"{self.tolerance:.2g} dropped): qdot is the minimum-norm least-squares answer"
                + ("; it solves J qdot = xdot" if self.exact else f", residual {r:.3g}")
            )
        else:
            text = (
                f"damped least squares (lambda = {self.damping:.3g}): qdot stays bounded "
                f"but J qdot = xdot is not exact (residual {r:.3g})"
            )
        if meth != "damped" and not self.exact and meth in ("inverse", "right_pinv"):
            text += f"; but J qdot = xdot is not exact: residual {r:.3g}"
        if meth in ("inverse", "left_pinv", "right_pinv") and self.condition > ILL_CONDITIONED:
            c = self.condition
            text += (
                f". Note: J is ill-conditioned (condition number {c:.3g}), near a singularity: "
                f"some task velocity needs joint speeds {c:.3g} times larger than another of "
                f"the same size, and errors in J or xdot grow by up to {c:.3g} times"
            )
        if np.any(self.qdot_null):
            text += "; plus a null-space motion (I - J^+ J) z that moves no task row"
        return text

    def __str__(self) -> str:
        if self.shape:
            return (
                f"VelocitySolution(batch {self.shape}: {np.mean(self.exact):.0%} exact, "
                f"methods {', '.join(sorted(set(np.ravel(self.method).tolist())))})"
            )
        return (
            f"qdot = {np.array2string(self.qdot, precision=4, suppress_small=True)}\n"
            f"method {self.method}, exact {self.exact}, residual {self.residual:.3g}, "
            f"rank {self.rank}, condition {self.condition:.3g}\n{self.explain()}"
        )

    def __repr__(self) -> str:
        if self.shape:
            return self.__str__()
        return (
            f"VelocitySolution(qdot={np.array2string(self.qdot, precision=4, separator=', ')}, "
            f"method={self.method!r}, exact={self.exact}, residual={self.residual:.3g}, "
            f"rank={self.rank}, condition={self.condition:.3g})"
        )


_NO_Z = np.empty(0)


def _svd(J: Array) -> tuple[Array, Array, Array]:
    """Thin SVD of a stack: ``U (..., m, k)``, ``s (..., k)``, ``Vt (..., k, n)``."""
    return np.linalg.svd(J, full_matrices=False)


def solve_velocity(
    J: ArrayLike,
    xdot: ArrayLike,
    *,
    method: Method = "auto",
    damping: float | None = None,
    rcond: float | None = None,
    z: ArrayLike | None = None,
    cond_max: float = COND_MAX,
) -> VelocitySolution:
    """Solve ``xdot = J qdot`` for ``qdot`` and say whether the answer is exact.

    Args:
        J: ``(m, n)`` or ``(..., m, n)``: any matrix (a Jacobian, a selection of its rows,
            ``J^T`` for statics ...).
        xdot: ``(m,)`` or ``(..., m)``; batch shapes broadcast with J's.
        method: ``"auto"`` (default) picks per matrix: ``"damped"`` if ``damping`` is
            given; ``"svd"`` if J is rank-deficient; ``"damped"`` if the condition number
            exceeds ``cond_max``; otherwise ``"inverse"`` (square), ``"left_pinv"`` (tall)
            or ``"right_pinv"`` (fat). Naming ``"inverse"``, ``"left_pinv"`` or
            ``"right_pinv"`` asks for that case of the notes: a matrix of the wrong shape
            or rank raises :class:`~armkit.errors.SingularityError`. ``"svd"`` and
            ``"damped"`` take any matrix. All are computed from one SVD (numerically
            sound: no ``J^T J`` is formed or inverted).
        damping: ``lambda`` of damped least squares (units of J); default
            ``1e-3 * s_max`` when damping is used.
        rcond: singular values ``<= rcond * s_max`` count as zero; default
            ``max(m, n) * eps`` (as ``numpy.linalg.matrix_rank``).
        z: optional joint-space vector ``(n,)`` or ``(..., n)``: adds its null-space part
            ``(I - J^+ J) z``, which changes no task row (the notes' "infinite number of
            solutions" of §1.3). A gradient of a secondary objective is the usual ``z``.
        cond_max: the condition number above which ``"auto"`` damps (default 1e8).

    Returns:
        A :class:`VelocitySolution`.
    """
    if (
        type(method) is str and method == "auto" and damping is None and rcond is None
        and z is None
        and cond_max is COND_MAX and type(J) is np.ndarray and type(xdot) is np.ndarray
        and J.ndim == 2 and xdot.ndim == 1 and J.dtype == xdot.dtype == np.float64
        and J.shape[0] == xdot.shape[0] and J.size
    ):  # fmt: skip
        return _solve_one(J, xdot, "auto", -1.0, J.shape[0], J.shape[1], max(J.shape) * EPS)
    if dask_input(J, xdot, z):
        return over_blocks(solve_velocity, locals())
    Jm = matrix_stack(J, "J", finite=False)  # the kernel checks J, xdot and z are finite
    m, n = Jm.shape[-2:]
    xd = as_float_array(xdot, "xdot")
    if xd.ndim == 0 or xd.shape[-1] != m:
        raise InputError(
            f"xdot must have shape ({m},) or (..., {m}) to match J of shape {Jm.shape} "
            f"(one entry per row of J); got shape {xd.shape}"
        )
    damping, rc, cond_max = _options(method, damping, rcond, cond_max, m, n)
    batch, zz = _batch_and_z(Jm, xd, z)
    lam_in = -1.0 if damping is None else damping
    if not batch:  # one matrix: straight into the kernel
        return _solve_one(Jm, xd, method, lam_in, m, n, rc, cond_max, zz)
    return _solve_batch(Jm, xd, zz, batch, method, lam_in, rc, cond_max)


def _options(
    method: Any, damping: Any, rcond: Any, cond_max: Any, m: int, n: int
) -> tuple[float | None, float, float]:
    """``method`` checked (and, for a case of the notes, J's shape), and ``damping``,
    ``rcond`` and ``cond_max`` as numbers: ``(damping, rcond, cond_max)``."""
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}; got {brief(method)}")
    if damping is not None:
        damping = number(damping, "damping", minimum=0.0)
        if method not in ("auto", "damped"):
            raise InputError(
                f"damping is used by method 'damped' (or 'auto'); got method {method!r}"
            )
    rc = rcond_value(rcond, m, n)
    if method in ("inverse", "left_pinv", "right_pinv"):
        _check_case(method, m, n, np.full(1, min(m, n)), ())  # the shape; rank comes later
    if cond_max is not COND_MAX:
        cond_max = number(cond_max, "cond_max", minimum=1.0)
    return damping, rc, cond_max


def _batch_and_z(Jm: Array, xd: Array, z: ArrayLike | None) -> tuple[tuple[int, ...], Any]:
    """The batch shape of J, xdot and z broadcast together, and z as floats (checked) or
    None."""
    n = Jm.shape[-1]
    if z is None and Jm.ndim == 2 and xd.ndim == 1:
        return (), None  # the common case, without broadcast_shapes' cost
    arrays = [Jm.shape[:-2], xd.shape[:-1]]
    zz = None
    if z is not None:
        zz = as_float_array(z, "z")
        if zz.ndim == 0 or zz.shape[-1] != n:
            raise InputError(
                f"z must have shape ({n},) or (..., {n}) (one entry per column of J); "
                f"got shape {zz.shape}"
            )
        arrays.append(zz.shape[:-1])
    try:
        return np.broadcast_shapes(*arrays), zz
    except ValueError:
        raise InputError(
            f"batch shapes do not broadcast (J: {Jm.shape}, xdot: {xd.shape}"
            + (f", z: {zz.shape})" if zz is not None else ")")
        ) from None


def _solve_batch(
    Jm: Array,
    xd: Array,
    zz: Array | None,
    batch: tuple[int, ...],
    method: str,
    lam_in: float,
    rc: float,
    cond_max: float,
) -> VelocitySolution:
    """A batch of matrices, broadcast to ``batch``, through the batch kernel."""
    m, n = Jm.shape[-2:]
    k = min(m, n)
    kern = kernels().velocity
    code = kb.METHOD_CODES[method]
    N = int(np.prod(batch))
    Jb = writable(np.broadcast_to(Jm, (*batch, m, n)).reshape(N, m, n))
    xb = writable(np.broadcast_to(xd, (*batch, m)).reshape(N, m))
    if zz is None:
        zb = np.empty((N, 0))
    else:
        zb = writable(np.broadcast_to(zz, (*batch, n)).reshape(N, n))
    qd, qn, sv, info = (
        np.empty((N, n)),
        np.empty((N, n)),
        np.empty((N, k)),
        np.empty((N, kb.VELOCITY_INFO)),
    )
    args = (code, rc, cond_max, lam_in, DEFAULT_DAMPING, EXACT_RTOL)

    def work(lo: int, hi: int) -> int:
        return int(kern.solve_batch(Jb[lo:hi], xb[lo:hi], zb[lo:hi], *args, qd[lo:hi],
                                    qn[lo:hi], sv[lo:hi], info[lo:hi]))  # fmt: skip

    status, _ = run_batch("solve_velocity", work, N)
    if status:
        raise _nonfinite(status % kb.VELOCITY_ROW, Jm, xd, zz)
    if code in (kb.INVERSE, kb.LEFT, kb.RIGHT):
        _check_case(method, m, n, info[:, kb.V_RANK].reshape(batch), batch)
    info = info.reshape(*batch, kb.VELOCITY_INFO)
    return VelocitySolution(
        qdot=qd.reshape(*batch, n),
        method=np.array(kb.METHOD_NAMES)[info[..., kb.V_METHOD].astype(np.int64)],
        exact=info[..., kb.V_EXACT] > 0,
        residual=info[..., kb.V_RESIDUAL].copy(),
        rank=info[..., kb.V_RANK].astype(np.int64),
        condition=info[..., kb.V_CONDITION].copy(),
        tolerance=info[..., kb.V_TOLERANCE].copy(),
        damping=info[..., kb.V_DAMPING].copy(),
        singular_values=sv.reshape(*batch, k),
        qdot_null=qn.reshape(*batch, n),
    )


def _solve_one(
    J: Array,
    xd: Array,
    method: str,
    lam_in: float,
    m: int,
    n: int,
    rc: float,
    cond_max: float = COND_MAX,
    zz: Array | None = None,
) -> VelocitySolution:
    """One matrix, checked, straight into the kernel (which checks it is finite)."""
    k = min(m, n)
    code = kb.METHOD_CODES[method]
    Jc = J if J.flags.c_contiguous and J.flags.writeable else np.array(J, order="C")
    xc = xd if xd.flags.c_contiguous and xd.flags.writeable else np.array(xd, order="C")
    zc = _NO_Z if zz is None else np.array(zz, order="C")
    out = np.empty(2 * n + k + kb.VELOCITY_INFO)  # qdot, its null-space part, singular values, info
    qd, qn, sv, info = out[:n], out[n : 2 * n], out[2 * n : 2 * n + k], out[2 * n + k :]
    bad = _solve(
        Jc, xc, zc, code, rc, cond_max, lam_in, DEFAULT_DAMPING, EXACT_RTOL, qd, qn, sv, info
    )
    if bad:
        raise _nonfinite(bad, J, xd, zz)
    if code in (kb.INVERSE, kb.LEFT, kb.RIGHT):
        _check_case(method, m, n, info[kb.V_RANK : kb.V_RANK + 1], ())
    return VelocitySolution(
        qdot=qd,
        method=kb.METHOD_NAMES[int(info[kb.V_METHOD])],
        exact=bool(info[kb.V_EXACT]),
        residual=float(info[kb.V_RESIDUAL]),
        rank=int(info[kb.V_RANK]),
        condition=float(info[kb.V_CONDITION]),
        tolerance=float(info[kb.V_TOLERANCE]),
        damping=float(info[kb.V_DAMPING]),
        singular_values=sv,
        qdot_null=qn,
    )


def _first_solve(*args: Any) -> int:
    """The compiled solve of one matrix, its first call (which compiles it, 20 s with an
    empty cache) announced on stderr; then ``_solve`` is the kernel itself."""
    global _solve
    with announce("solve_velocity"):
        kernel = kernels().velocity.solve_into
        status = int(kernel(*args))
    _solve = kernel
    return status


_solve: Any = _first_solve


def _nonfinite(status: int, J: Array, xdot: Array, z: Array | None) -> InputError:
    if status == kb.OUT_OF_RANGE:
        inputs = {"J": J, "xdot": xdot} if z is None else {"J": J, "xdot": xdot, "z": z}
        sizes = ", ".join(
            f"|{k}| from {np.abs(v).min():.3g} to {np.abs(v).max():.3g}" for k, v in inputs.items()
        )
        return InputError(
            f"solve_velocity: the answer is beyond float64's range (|qdot| or the residual "
            f"> 1.8e308) for these inputs ({sizes}); scale them"
        )
    arr, name = {kb.BAD_J: (J, "J"), kb.BAD_XDOT: (xdot, "xdot"), kb.BAD_Z: (z, "z")}[status]
    return nonfinite_error(arr, name)


def _check_case(method: str, m: int, n: int, rank: Array, bshape: tuple[int, ...]) -> None:
    need = {"inverse": "square (m = n)", "left_pinv": "tall or square (m >= n)",
            "right_pinv": "fat or square (m <= n)"}[method]  # fmt: skip
    ok_shape = {"inverse": m == n, "left_pinv": m >= n, "right_pinv": m <= n}[method]
    if not ok_shape:
        raise InputError(f"method {method!r} needs J {need}; J is {m} x {n}")
    k = min(m, n)
    bad = np.flatnonzero(np.ravel(rank) < k)
    if bad.size:
        b = int(bad[0])
        where = f" (matrix {np.unravel_index(b, bshape)})" if bshape else ""
        what = {"inverse": "J is singular", "left_pinv": "J^T J is singular",
                "right_pinv": "J J^T is singular"}[method]  # fmt: skip
        raise SingularityError(
            f"{what}{where}: rank {int(np.ravel(rank)[b])} < {k}, so the notes' "
            f"{method.replace('_', ' ')} does not exist; use method 'svd' or 'damped'"
        )


# ------------------------------------------------------------------ the notes' formulas
def left_pinv(J: ArrayLike) -> Array:
    """The notes' left pseudoinverse ``(J^T J)^-1 J^T`` (§1.2), ``(..., m, n)`` ->
    ``(..., n, m)``, for ``m >= n``.

    The formula as written (``J^T J`` is formed and solved), for teaching and checking:
    it squares the condition number, so :func:`solve_velocity` does not use it. Raises
    :class:`~armkit.errors.SingularityError` where ``J^T J`` is singular.
    """
    if dask_input(J):
        return over_blocks(left_pinv, locals())
    Jm = matrix_stack(J, "J")
    m, n = Jm.shape[-2:]
    if m < n:
        raise InputError(
            f"left_pinv needs J tall or square (m >= n); J is {m} x {n}: use right_pinv"
        )
    Js, scale = _scaled(Jm)  # J = scale J_s, J^+ = J_s^+ / scale: no entry squared overflows
    Jt = np.swapaxes(Js, -1, -2)
    with np.errstate(over="ignore", invalid="ignore"):
        out = _solve_gram(Jt @ Js, Jt, "J^T J") / scale
    finite_result(out, "left_pinv", {"J": Jm})
    return out


def right_pinv(J: ArrayLike) -> Array:
    """The notes' right pseudoinverse ``J^T (J J^T)^-1`` (§1.3), ``(..., m, n)`` ->
    ``(..., n, m)``, for ``m <= n``: it maps ``xdot`` to the minimum-norm solution.

    The formula as written; :class:`~armkit.errors.SingularityError` where ``J J^T`` is
    singular (dependent rows).
    """
    if dask_input(J):
        return over_blocks(right_pinv, locals())
    Jm = matrix_stack(J, "J")
    m, n = Jm.shape[-2:]
    if m > n:
        raise InputError(
            f"right_pinv needs J fat or square (m <= n); J is {m} x {n}: use left_pinv"
        )
    Js, scale = _scaled(Jm)
    Jt = np.swapaxes(Js, -1, -2)
    # J^T (J J^T)^-1 = ((J J^T)^-1 J)^T since J J^T is symmetric.
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.swapaxes(_solve_gram(Js @ Jt, Js, "J J^T"), -1, -2) / scale
    finite_result(out, "right_pinv", {"J": Jm})
    return out


def _scaled(J: Array) -> tuple[Array, Array]:
    """``(J / s, s)`` with ``s (..., 1, 1)`` the largest entry of each matrix (1 for a zero
    matrix)."""
    s = np.abs(J).max(axis=(-1, -2), keepdims=True) if J.size else np.ones((*J.shape[:-2], 1, 1))
    s = power_of_two(s)
    return J / s, s


def _solve_gram(G: Array, B: Array, what: str) -> Array:
    """``G^-1 B`` for symmetric Gram matrices ``G``; SingularityError where ``G`` is
    numerically singular (condition number beyond 1/eps)."""
    s = np.linalg.svd(G, compute_uv=False)
    bad = np.flatnonzero(np.ravel(s[..., -1] <= s[..., 0] * G.shape[-1] * EPS))
    if bad.size:
        b = int(bad[0])
        where = f" (matrix {np.unravel_index(b, G.shape[:-2])})" if G.ndim > 2 else ""
        raise SingularityError(
            f"{what} is singular{where}: its columns are dependent, so the notes' formula "
            "has no inverse; use solve_velocity (method 'svd' or 'damped')"
        )
    return np.linalg.solve(G, B)


def null_space(J: ArrayLike, *, rcond: float | None = None) -> Array:
    """An orthonormal basis of the null space of J: the joint motions that move nothing.

    ``(m, n)`` -> ``(n, n - rank)``; for a stack ``(..., m, n)`` -> ``(..., n, n - rank)``
    when every matrix has the same rank (else use :func:`null_space_projector`).
    ``J @ null_space(J)`` is zero to rounding.
    """
    Jm = matrix_stack(J, "J")
    m, n = Jm.shape[-2:]
    if Jm.size == 0:
        raise InputError(f"null_space needs at least one matrix; got an empty stack {Jm.shape}")
    _, s, Vt = np.linalg.svd(_scaled(Jm)[0], full_matrices=True)  # Vt (..., n, n)
    tol = rcond_value(rcond, m, n) * s[..., :1]
    rank = np.count_nonzero(s > tol, axis=-1)
    r = np.unique(rank)
    if r.size > 1:
        raise InputError(
            f"the matrices of this stack have different ranks ({', '.join(map(str, r))}), so "
            "their null spaces have different sizes; use null_space_projector"
        )
    return np.swapaxes(Vt[..., int(r[0]) :, :], -1, -2).copy()


def null_space_projector(J: ArrayLike, *, rcond: float | None = None) -> Array:
    """``I - J^+ J``, ``(..., m, n)`` -> ``(..., n, n)``: projects a joint velocity onto
    the motions that leave every row of ``J qdot`` unchanged."""
    if dask_input(J):
        return over_blocks(null_space_projector, locals())
    Jm = matrix_stack(J, "J")
    m, n = Jm.shape[-2:]
    _, s, Vt = _svd(_scaled(Jm)[0])
    keep = s > rcond_value(rcond, m, n) * s[..., :1]
    Vr = Vt * keep[..., None]
    return np.eye(n) - np.einsum("...kn,...kp->...np", Vr, Vr)


# ------------------------------------------------------------------ secondary objectives
def joint_limit_gradient(robot: Robot, q: ArrayLike) -> Array:
    """Gradient of the joint-limit objective ``H(q) = -1/(2n) sum_i ((q_i - c_i) / r_i)^2``
    (``c_i`` the middle of joint i's range, ``r_i`` its width): ``(..., n)``.

    Moving along it (in the null space) pulls joints toward the middle of their ranges;
    joints without limits contribute 0.
    """
    if dask_input(q):
        return over_blocks(joint_limit_gradient, locals())
    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    lim = robot.qlim
    finite = np.all(np.isfinite(lim), axis=1)
    safe = np.where(finite[:, None], lim, 0.0)  # no inf - inf for joints without limits
    mid = np.where(finite, safe.mean(axis=1), 0.0)
    width = np.where(finite, safe[:, 1] - safe[:, 0], 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        g = np.where(finite, -(Q - mid) / (robot.n * width**2), 0.0)
    finite_result(g, "joint_limit_gradient", {"q": Q})
    return g.reshape(*bshape, robot.n)


def manipulability_gradient(
    robot: Robot,
    q: ArrayLike,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    step: float = 1e-6,
) -> Array:
    """Gradient of the manipulability ``w(q) = sqrt(det(J J^T))`` (of the selected rows) by
    central differences, ``(..., n)``. Moving along it (in the null space) steers away from
    singularities."""
    if dask_input(q):
        return over_blocks(manipulability_gradient, locals())
    from .kinematics import jacobian
    from .singularity import manipulability

    check_robot(robot)
    Q, bshape = joint_array(robot, q)
    idx = list(task_rows(rows))
    step = number(step, "step", minimum=1e-10, maximum=0.1)
    n, N = robot.n, Q.shape[0]
    E = np.eye(n) * step
    Qs = np.concatenate([Q[:, None, :] + E, Q[:, None, :] - E], axis=1).reshape(-1, n)
    w = manipulability(jacobian(robot, Qs, link=link, point=point)[:, idx, :])
    w = w.reshape(N, 2, n)
    g = (w[:, 0] - w[:, 1]) / (2 * step)
    finite_result(g, "manipulability_gradient", {"q": Q})
    return g.reshape(*bshape, n)


Secondary = Literal["joint_limits", "manipulability"]


def joint_velocity(
    robot: Robot,
    q: ArrayLike,
    xdot: ArrayLike,
    *,
    rows: Any = None,
    link: int | str | None = None,
    point: ArrayLike | None = None,
    frame: Literal["world", "ee", "local"] = "world",
    method: Method = "auto",
    damping: float | None = None,
    rcond: float | None = None,
    secondary: Secondary | ArrayLike | None = None,
    gain: float = 1.0,
) -> VelocitySolution:
    """Joint velocities of a robot at ``q`` that give the task velocity ``xdot``.

    ``J = jacobian(robot, q, link=link, point=point, frame=frame)[..., rows, :]`` and
    ``qdot`` from :func:`solve_velocity`. With ``rows`` only those task rows are asked for
    (the notes' "simple case": ``"x,y,z"`` position only, ``"x,y"`` planar, a list of
    indices or names, a mask), the others are left free.

    Args:
        robot, q: the manipulator and its configuration, ``(n,)`` or ``(..., n)``.
        xdot: the wanted velocity of the selected rows, ``(len(rows),)`` or
            ``(..., len(rows))``; a full twist ``(..., 6)`` is accepted too (its selected
            rows are used).
        rows: task rows, see :func:`armkit._inputs.task_rows`; default all six
            ``[vx, vy, vz, wx, wy, wz]``.
        link, point, frame: the point whose velocity is asked for, as in
            :func:`armkit.jacobian`.
        method, damping, rcond: as in :func:`solve_velocity`.
        secondary: a null-space objective: ``"joint_limits"`` (gradient of
            :func:`joint_limit_gradient`), ``"manipulability"``
            (:func:`manipulability_gradient`), or a joint-space vector z ``(..., n)``;
            ``gain * z`` is projected into the null space and added.
        gain: the step along the secondary objective.
    """
    if dask_input(q, xdot):
        return over_blocks(joint_velocity, locals())
    from .kinematics import jacobian

    check_robot(robot)
    idx = list(task_rows(rows))
    xd = as_float_array(xdot, "xdot")
    if xd.ndim and xd.shape[-1] == 6 and len(idx) != 6:
        xd = xd[..., idx]
    elif xd.ndim == 0 or xd.shape[-1] != len(idx):
        raise InputError(
            f"xdot must have {len(idx)} entries (rows {', '.join(row_labels(tuple(idx)))}) "
            f"or 6 (a full twist [vx, vy, vz, wx, wy, wz]); got shape {xd.shape}"
        )
    J = jacobian(robot, q, link=link, point=point, frame=frame)[..., idx, :]
    z = None
    if secondary is not None:
        if isinstance(secondary, str):
            if secondary == "joint_limits":
                z = joint_limit_gradient(robot, q)
            elif secondary == "manipulability":
                z = manipulability_gradient(robot, q, rows=idx, link=link, point=point)
            else:
                raise InputError(
                    "secondary must be 'joint_limits', 'manipulability' or a joint-space "
                    f"vector; got {brief(secondary)}"
                )
        else:
            z = as_float_array(secondary, "secondary")
        g = number(gain, "gain")
        with np.errstate(over="ignore"):
            z = g * z
        if not np.all(np.isfinite(z)):
            raise InputError(f"gain * secondary overflows (gain {g:.3g}); use a smaller gain")
    return solve_velocity(J, xd, method=method, damping=damping, rcond=rcond, z=z)
