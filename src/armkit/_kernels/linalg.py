"""The one Cholesky factorisation of the kernels: forward dynamics solves ``D qdd = b`` with
it, inverse kinematics its damped normal equations."""

from __future__ import annotations

import math

from .compile import jit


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
        if not d > floor or not math.isfinite(d):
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
