"""The kernels' linear algebra: the one Cholesky factorisation (forward dynamics solves
``D qdd = b`` with it, inverse kinematics its damped normal equations) and the one SVD of
small matrices (velocity solving)."""

from __future__ import annotations

import math

import numpy as np

from .compile import jit
from .lanes import every


@jit
def cholesky(A, k, L):
    """``A[:k, :k] = L L^T`` for a symmetric A; writes the lower triangle of ``L[:k, :k]``.

    Returns False when A is not positive definite (a pivot ``<= 1e-14 max |A_ii|``, or not
    finite), so that a singular mass matrix is reported instead of divided by.
    """
    big = 0.0
    for i in range(k):
        big = max(big, abs(A[i, i]))
    floor = 1e-14 * big
    for j in range(k):
        d = A[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not every(d > floor) or not every(math.isfinite(d)):  # (in lanes: every lane)
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, k):
            s = A[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s / L[j, j]
    return True


@jit
def cholesky_solve(L, k, b, x):
    """``x = (L L^T)^-1 b`` by two triangular solves (x may be b)."""
    for i in range(k):  # L y = b
        s = b[i]
        for p in range(i):
            s -= L[i, p] * x[p]
        x[i] = s / L[i, i]
    for i in range(k - 1, -1, -1):  # L^T x = y
        s = x[i]
        for p in range(i + 1, k):
            s -= L[p, i] * x[p]
        x[i] = s / L[i, i]


@jit
def cholesky_inverse(L, k, Li, X):
    """``X[:k, :k] = (L L^T)^-1`` from the Cholesky factor L: ``Li = L^-1`` (lower triangle;
    column by column, from the diagonal down, multiplying by ``1 / L_ii``), then ``X = Li^T
    Li``, both triangles. About a third of the work of k solves by ``cholesky_solve``."""
    for j in range(k):
        Li[j, j] = 1.0 / L[j, j]
    for j in range(k):
        for i in range(j + 1, k):
            s = L[i, j] * Li[j, j]
            for p in range(j + 1, i):
                s += L[i, p] * Li[p, j]
            Li[i, j] = -s * Li[i, i]
    for i in range(k):
        for j in range(i, k):
            s = Li[j, i] * Li[j, j]
            for p in range(j + 1, k):
                s += Li[p, i] * Li[p, j]
            X[i, j] = s
            X[j, i] = s


@jit
def svd(A):
    """The thin SVD ``A = U diag(s) V^T`` of a small matrix ``A (m, n)``: ``(U (m, k), s (k,),
    Vt (k, n))`` with ``k = min(m, n)`` and s descending, by one-sided Jacobi rotations
    (Hestenes): rotate pairs of columns (of A, or of A^T when it is wider than tall) until
    every pair is orthogonal to rounding; their norms are then the singular values. As
    accurate as LAPACK's gesdd and, for the 6 x 6 and 6 x 7 Jacobians of arms, several times
    faster through numba (docs/dev/performance.md). A zero singular value gets a zero
    column of U (or row of Vt, for a wide A)."""
    m, n = A.shape
    wide = m < n
    W = A.T.copy() if wide else A.copy()  # tall: becomes U diag(s); V collects the turns
    U, s, V = orthogonal_columns(W)
    if wide:  # A^T = U diag(s) V^T, so A = V diag(s) U^T
        return V, s, U.T.copy()
    return U, s, V.T.copy()


@jit
def orthogonal_columns(W):
    """``(U, s, V)`` with ``W = U diag(s) V^T`` for a tall ``W (m, k)`` (overwritten):
    U's columns orthonormal (or zero), s descending, V orthogonal ``(k, k)``."""
    m, k = W.shape
    V = np.zeros((k, k))
    for i in range(k):
        V[i, i] = 1.0
    for _ in range(60):  # sweeps; a handful suffice
        rotated = False
        for p in range(k - 1):
            for q in range(p + 1, k):
                a, b, c = 0.0, 0.0, 0.0
                for r in range(m):
                    a += W[r, p] * W[r, p]
                    b += W[r, q] * W[r, q]
                    c += W[r, p] * W[r, q]
                if c == 0.0 or abs(c) <= 1e-15 * math.sqrt(a * b):
                    continue
                rotated = True
                zeta = (b - a) / (2.0 * c)  # the turn that makes columns p and q orthogonal
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for r in range(m):
                    wp, wq = W[r, p], W[r, q]
                    W[r, p], W[r, q] = cs * wp - sn * wq, sn * wp + cs * wq
                for r in range(k):
                    vp, vq = V[r, p], V[r, q]
                    V[r, p], V[r, q] = cs * vp - sn * vq, sn * vp + cs * vq
        if not rotated:
            break
    norms = np.empty(k)
    for j in range(k):
        t = 0.0
        for r in range(m):
            t += W[r, j] * W[r, j]
        norms[j] = math.sqrt(t)
    order = np.empty(k, dtype=np.int64)  # by descending norm: insertion sort, k is small
    for i in range(k):  # (numba's argsort would compile its quicksort: seconds)
        j = i
        while j > 0 and norms[order[j - 1]] < norms[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    U, s, Vs = np.zeros((m, k)), np.empty(k), np.empty((k, k))
    for i in range(k):
        j = order[i]
        s[i] = norms[j]
        for r in range(m):
            U[r, i] = W[r, j] / norms[j] if norms[j] > 0.0 else 0.0
        for r in range(k):
            Vs[r, i] = V[r, j]
    return U, s, Vs
