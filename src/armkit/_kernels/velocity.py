"""Compiled solve of ``xdot = J qdot`` through the SVD ``J = U diag(s) V^T`` (notes §1).

``qdot = V diag(g(s)) U^T xdot`` with ``g(s) = 1/s`` for the kept singular values
(``s > rcond * s_max``) and 0 for the others (inverse, left and right pseudoinverse and the
truncated SVD are all this formula; the method only names the case), or
``g(s) = s / (s^2 + lambda^2)`` for damped least squares. No ``J^T J`` is formed.

``info`` per matrix: [method, exact, residual, rank, condition, tolerance, damping].
"""

from __future__ import annotations

import math

import numpy as np

from .compile import jit

INVERSE, LEFT, RIGHT, SVD, DAMPED, AUTO = 0, 1, 2, 3, 4, -1
EPS = float(np.finfo(np.float64).eps)
CAP = 1.0 / EPS


@jit
def solve_into(
    J, x, z, method, rcond, cond_max, damping, rel_damping, exact_rtol, qd, qn, s_out, info
):
    """Solve one ``J (m, n)``, ``x (m,)``; ``z (n,)`` or ``(0,)`` for no null-space term.

    ``damping < 0``: not given (damped solves use ``rel_damping * s_max``). Writes ``qd``,
    ``qn`` (the null-space part), ``s_out (min(m, n),)`` and ``info (7,)``. Returns 0, or
    1 / 2 / 3 when J / x / z has a NaN or an infinity (then nothing is written).
    """
    m, n = J.shape
    k = min(m, n)
    for r in range(m):
        if not math.isfinite(x[r]):
            return 2
        for j in range(n):
            if not math.isfinite(J[r, j]):
                return 1
    for j in range(z.shape[0]):
        if not math.isfinite(z[j]):
            return 3
    U, s, Vt = np.linalg.svd(J, full_matrices=False)  # (m, k), (k,), (k, n)
    smax = s[0]
    tol = rcond * smax
    rank = 0
    for i in range(k):
        s_out[i] = s[i]
        if s[i] > tol:
            rank += 1
    cond = smax / s[k - 1] if s[k - 1] > smax * EPS else CAP
    meth = method
    if method == AUTO:
        if damping >= 0.0:
            meth = DAMPED
        elif rank < k:
            meth = SVD
        elif cond > cond_max:
            meth = DAMPED
        elif m == n:
            meth = INVERSE
        elif m > n:
            meth = LEFT
        else:
            meth = RIGHT
    lam = 0.0
    if meth == DAMPED:
        lam = damping if damping >= 0.0 else rel_damping * smax
    lam2 = lam * lam
    for j in range(n):
        qd[j] = 0.0
    for i in range(k):
        c = 0.0
        for r in range(m):
            c += U[r, i] * x[r]  # (U^T x)_i
        if meth == DAMPED:
            d = s[i] * s[i] + lam2
            g = s[i] / d if d > 0.0 else 0.0
        else:
            g = 1.0 / s[i] if s[i] > tol else 0.0
        gc = g * c
        for j in range(n):
            qd[j] += Vt[i, j] * gc
    for j in range(n):
        qn[j] = 0.0
    if z.shape[0] == n:
        # (I - V_r V_r^T) z: z less its parts along the kept right singular vectors.
        for j in range(n):
            qn[j] = z[j]
        for i in range(k):
            if s[i] > tol:
                p = 0.0
                for j in range(n):
                    p += Vt[i, j] * z[j]
                for j in range(n):
                    qn[j] -= Vt[i, j] * p
        for j in range(n):
            qd[j] += qn[j]
    res2, x2, q2 = 0.0, 0.0, 0.0
    for r in range(m):
        y = -x[r]
        for j in range(n):
            y += J[r, j] * qd[j]
        res2 += y * y
        x2 += x[r] * x[r]
    for j in range(n):
        q2 += qd[j] * qd[j]
    residual = math.sqrt(res2)
    scale = max(math.sqrt(x2), smax * math.sqrt(q2))
    info[0] = meth
    info[1] = 1.0 if residual <= exact_rtol * scale else 0.0
    info[2] = residual
    info[3] = rank
    info[4] = cond
    info[5] = tol
    info[6] = lam
    return 0


@jit(nogil=True)
def solve_batch(
    J, x, z, method, rcond, cond_max, damping, rel_damping, exact_rtol, qd, qn, s_out, info
):
    """``solve_into`` over ``J (N, m, n)``, ``x (N, m)``, ``z (N, n)`` or ``(N, 0)``: 0, or
    ``4 * b + status`` for the first matrix b that ``solve_into`` refused."""
    for b in range(J.shape[0]):
        status = solve_into(
            J[b], x[b], z[b], method, rcond, cond_max, damping, rel_damping, exact_rtol,
            qd[b], qn[b], s_out[b], info[b],
        )  # fmt: skip
        if status:
            return 4 * b + status
    return 0
