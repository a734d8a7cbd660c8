"""Compiled solve of ``xdot = J qdot`` through the SVD ``J = U diag(s) V^T`` (notes §1).

``qdot = V diag(g(s)) U^T xdot`` with ``g(s) = 1/s`` for the kept singular values
(``s > rcond * s_max``) and 0 for the others (inverse, left and right pseudoinverse and the
truncated SVD are all this formula; the method only names the case), or
``g(s) = s / (s^2 + lambda^2)`` for damped least squares. No ``J^T J`` is formed.

``info`` per matrix: ``VELOCITY_INFO`` numbers, the method, exact, the residual, the rank,
the condition number, the tolerance and the damping (columns named in armkit._boundary).

Scale: J, x and z are each divided by a power of two near their largest entry before
anything else (and the answers multiplied back), so that the method chosen, the rank, the
condition number and ``exact`` are the same for ``c J`` and ``c x`` at any scale c from
1e-320 to 1e308: no square of an entry overflows or underflows. Dividing by a power of two
is exact, so in the ordinary range the answers are bit for bit those without scaling. An
answer beyond float64's range is refused (OUT_OF_RANGE), never returned as NaN or infinity.
The power of two is armkit._linalg's, the one the API scales its matrices by.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from .._boundary import (
    AUTO,
    BAD_J,
    BAD_XDOT,
    BAD_Z,
    DAMPED,
    INVERSE,
    LEFT,
    OUT_OF_RANGE,
    RIGHT,
    SVD,
    V_CONDITION,
    V_DAMPING,
    V_EXACT,
    V_METHOD,
    V_RANK,
    V_RESIDUAL,
    V_TOLERANCE,
    VELOCITY_ROW,
)
from .._linalg import CONDITION_CAP, EPS, power_of_two
from .compile import jit
from .linalg import svd

register_jitable(power_of_two)  # the same function from Python and from the kernels


@jit
def scales(J, x, z):
    """``(status, sJ, sx, sz)``: the power of two near the largest entry of each of J, x and
    z; status BAD_J / BAD_XDOT / BAD_Z for a NaN or an infinity in one (else 0)."""
    m, n = J.shape
    sJ, sx, sz = 0.0, 0.0, 0.0
    for r in range(m):
        if not math.isfinite(x[r]):
            return BAD_XDOT, 1.0, 1.0, 1.0
        sx = max(sx, abs(x[r]))
        for j in range(n):
            if not math.isfinite(J[r, j]):
                return BAD_J, 1.0, 1.0, 1.0
            sJ = max(sJ, abs(J[r, j]))
    for j in range(z.shape[0]):
        if not math.isfinite(z[j]):
            return BAD_Z, 1.0, 1.0, 1.0
        sz = max(sz, abs(z[j]))
    return 0, power_of_two(sJ), power_of_two(sx), power_of_two(sz)


@jit
def pick_method(method, damping, rank, k, cond, cond_max, m, n):
    """The method AUTO stands for: damped when a damping is given or J is ill-conditioned,
    the truncated SVD when J has lost rank, else the inverse or a pseudoinverse by shape."""
    if method != AUTO:
        return method
    if damping >= 0.0:
        return DAMPED
    if rank < k:
        return SVD
    if cond > cond_max:
        return DAMPED
    if m == n:
        return INVERSE
    return LEFT if m > n else RIGHT


@jit
def through_svd(U, s, Vt, xs, meth, tol, lam2):
    """``w = V diag(g(s)) U^T x'`` (module docstring): ``g(s) = s / (s^2 + lambda^2)``
    damped, ``1/s`` for the kept singular values (``s > tol``) otherwise."""
    m, k = U.shape
    w = np.zeros(Vt.shape[1])
    for i in range(k):
        c = 0.0
        for r in range(m):
            c += U[r, i] * xs[r]  # (U^T x')_i
        if meth == DAMPED:
            d = s[i] * s[i] + lam2
            g = s[i] / d if d > 0.0 else 0.0
        else:
            g = 1.0 / s[i] if s[i] > tol else 0.0
        gc = g * c
        for j in range(w.shape[0]):
            w[j] += Vt[i, j] * gc
    return w


@jit
def null_space_part(z, sz, s, Vt, tol):
    """``(I - V_r V_r^T) z / sz``: z less its parts along the kept right singular vectors
    (zeros when there is no z)."""
    n = Vt.shape[1]
    null = np.zeros(n)
    if z.shape[0] == n:
        for j in range(n):
            null[j] = z[j] / sz
        for i in range(s.shape[0]):
            if s[i] > tol:
                p = 0.0
                for j in range(n):
                    p += Vt[i, j] * null[j]
                for j in range(n):
                    null[j] -= Vt[i, j] * p
    return null


@jit
def solve_into(
    J, x, z, method, rcond, cond_max, damping, rel_damping, exact_rtol, qd, qn, s_out, info
):
    """Solve one ``J (m, n)``, ``x (m,)``; ``z (n,)`` or ``(0,)`` for no null-space term.

    ``damping < 0``: not given (damped solves use ``rel_damping * s_max``). Writes ``qd``,
    ``qn`` (the null-space part), ``s_out (min(m, n),)`` and ``info (VELOCITY_INFO,)``.
    Returns 0, or BAD_J / BAD_XDOT / BAD_Z when J / x / z has a NaN or an infinity (then
    nothing is written), or OUT_OF_RANGE when an answer (qdot, the residual, a singular
    value) is beyond float64's range.
    """
    m, n = J.shape
    k = min(m, n)
    status, sJ, sx, sz = scales(J, x, z)
    if status:
        return status
    # Solve J' w = x' with J' = J / sJ, x' = x / sx: qdot = (sx / sJ) w.
    Js = np.empty((m, n))
    xs = np.empty(m)
    for r in range(m):
        xs[r] = x[r] / sx
        for j in range(n):
            Js[r, j] = J[r, j] / sJ
    U, s, Vt = svd(Js)  # (m, k), (k,), (k, n)
    smax = s[0]
    tol = rcond * smax
    rank = 0
    for i in range(k):
        if s[i] > tol:
            rank += 1
    cond = smax / s[k - 1] if s[k - 1] > smax * EPS else CONDITION_CAP
    meth = pick_method(method, damping, rank, k, cond, cond_max, m, n)
    lam = 0.0  # of J' (J's own units: lam * sJ)
    if meth == DAMPED:
        lam = damping / sJ if damping >= 0.0 else rel_damping * smax
    w = through_svd(U, s, Vt, xs, meth, tol, lam * lam)  # the solution of J' w = x'
    ratio = sx / sJ  # inf when the answer is (unless w = 0 exactly)
    null = null_space_part(z, sz, s, Vt, tol)
    # qdot = ratio w + sz null; the residual in J' units: J' (qdot / ratio) - x'.
    back = (sz / sx) * sJ
    res2, x2, q2 = 0.0, 0.0, 0.0
    for j in range(n):
        w[j] += null[j] * back  # w is now qdot / ratio
        q2 += w[j] * w[j]
    for r in range(m):
        y = -xs[r]
        for j in range(n):
            y += Js[r, j] * w[j]
        res2 += y * y
        x2 += xs[r] * xs[r]
    residual = math.sqrt(res2)
    scale = max(math.sqrt(x2), smax * math.sqrt(q2))
    ok = math.isfinite(residual * sx) and math.isfinite(smax * sJ) and math.isfinite(lam * sJ)
    for j in range(n):
        ok = ok and (w[j] == 0.0 or math.isfinite(w[j] * ratio))
    if not ok:
        return OUT_OF_RANGE
    for j in range(n):
        qd[j] = w[j] * ratio if w[j] != 0.0 else 0.0
        qn[j] = null[j] * sz
    for i in range(k):
        s_out[i] = s[i] * sJ
    info[V_METHOD] = meth
    info[V_EXACT] = 1.0 if residual <= exact_rtol * scale else 0.0
    info[V_RESIDUAL] = residual * sx
    info[V_RANK] = rank
    info[V_CONDITION] = cond
    info[V_TOLERANCE] = tol * sJ
    info[V_DAMPING] = lam * sJ
    return 0


@jit(nogil=True)
def solve_batch(
    J, x, z, method, rcond, cond_max, damping, rel_damping, exact_rtol, qd, qn, s_out, info
):
    """``solve_into`` over ``J (N, m, n)``, ``x (N, m)``, ``z (N, n)`` or ``(N, 0)``: 0, or
    ``VELOCITY_ROW * b + status`` for the first matrix b that ``solve_into`` refused."""
    for b in range(J.shape[0]):
        status = solve_into(
            J[b], x[b], z[b], method, rcond, cond_max, damping, rel_damping, exact_rtol,
            qd[b], qn[b], s_out[b], info[b],
        )  # fmt: skip
        if status:
            return VELOCITY_ROW * b + status
    return 0
