"""Compiled numerical inverse kinematics: damped Newton steps (Levenberg-Marquardt) on the
pose error, with joint limits, a row mask and random restarts.

The pose error of the end effector at ``T`` against a target ``T_d`` is the twist-like
6-vector ``e = [p_d - p; log(R_d R^T)]`` (metres; radians about a world axis). Each step
solves the damped least-squares problem of velocity kinematics,

    dq = J^T (J J^T + lambda I)^-1 e       (= (J^T J + lambda I)^-1 J^T e),

on the rows the mask keeps (weights ``w_r``: the rows of ``J`` and ``e`` scaled by
``sqrt(w_r)``), with the smaller of the two systems, solved by Cholesky. A step that
lowers ``|e|`` is kept and ``lambda`` shrinks tenfold (towards Newton's method, quadratic
convergence); one that does not is undone and ``lambda`` grows tenfold (towards a short
gradient step). Joints are clipped to their limits after every step. An attempt ends when
``|e| < tol``, after ``max_iter`` steps, or when ``lambda`` grows past 1e6 (stuck); the
next attempt starts from the next row of ``starts``.

Statuses (armkit._boundary): 0, IK_BAD_START (a start is not finite), IK_BAD_TARGET (the
target is not a finite rigid transform), IK_STOPPED (``stop[0]`` was set: Ctrl-C, noticed
before every step), BAD_SHAPE (an array does not fit the robot).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from .._boundary import (
    BAD_SHAPE,
    END_EFFECTOR,
    IK_ATTEMPTS,
    IK_BAD_START,
    IK_BAD_TARGET,
    IK_ERROR,
    IK_INFO,
    IK_ITERATIONS,
    IK_ORIENTATION_ERROR,
    IK_POSITION_ERROR,
    IK_ROW,
    IK_STOPPED,
    IK_SUCCESS,
    WORLD,
)
from .._packed import QLIM
from .chain import fk, is_prismatic, jacobian, joints, row, rows_fit
from .compile import jit
from .linalg import cholesky, cholesky_solve

LAMBDA_MIN, LAMBDA_MAX = 1e-10, 1e6
TWO_PI = 2.0 * math.pi
STALL = 12


@jit
def finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@jit
def rigid(T):
    """A finite 4x4 array whose rotation part is orthonormal (to 1e-6) with det +1 and
    whose last row is [0, 0, 0, 1]."""
    for r in range(4):
        for c in range(4):
            if not math.isfinite(T[r, c]):
                return False
    if abs(T[3, 0]) + abs(T[3, 1]) + abs(T[3, 2]) + abs(T[3, 3] - 1.0) > 1e-9:
        return False
    for a in range(3):
        for b in range(3):
            d = T[0, a] * T[0, b] + T[1, a] * T[1, b] + T[2, a] * T[2, b]
            if abs(d - (1.0 if a == b else 0.0)) > 1e-6:
                return False
    det = (
        T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1])
        - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
        + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0])
    )
    return det > 0.0


@jit
def pose_error_into(Td, T, e):
    """``e = [p_d - p; log(R_d R^T)]``, the rotation as a rotation vector (axis * angle,
    angle in [0, pi]) about world axes; ``Td``, ``T`` (4, 4), ``e`` (6,)."""
    for r in range(3):
        e[r] = Td[r, 3] - T[r, 3]
    R = np.empty((3, 3))  # R = R_d R^T: entry (i, j) = sum_k Rd[i, k] R[j, k]
    for i in range(3):
        for j in range(3):
            R[i, j] = Td[i, 0] * T[j, 0] + Td[i, 1] * T[j, 1] + Td[i, 2] * T[j, 2]
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    vx = 0.5 * (r21 - r12)  # sin(angle) * axis
    vy = 0.5 * (r02 - r20)
    vz = 0.5 * (r10 - r01)
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = min(1.0, max(-1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    angle = math.atan2(s, c)
    if c > -0.9:  # angle < ~154 deg: the axis from the skew part
        f = 1.0 + s * s / 6.0 if s < 1e-8 else angle / s
        e[3], e[4], e[5] = f * vx, f * vy, f * vz
        return
    # Near pi the skew part vanishes: the axis from the symmetric part,
    # (R + R^T)/2 = cos(angle) I + (1 - cos(angle)) a a^T, signed by the skew part.
    d = 1.0 - c
    if r00 >= r11 and r00 >= r22:
        ax = math.sqrt(max((r00 - c) / d, 0.0))
        ay, az = 0.5 * (r01 + r10) / (d * ax), 0.5 * (r02 + r20) / (d * ax)
    elif r11 >= r22:
        ay = math.sqrt(max((r11 - c) / d, 0.0))
        ax, az = 0.5 * (r01 + r10) / (d * ay), 0.5 * (r12 + r21) / (d * ay)
    else:
        az = math.sqrt(max((r22 - c) / d, 0.0))
        ax, ay = 0.5 * (r02 + r20) / (d * az), 0.5 * (r12 + r21) / (d * az)
    f = angle / math.sqrt(ax * ax + ay * ay + az * az)
    if ax * vx + ay * vy + az * vz < 0.0:
        f = -f
    e[3], e[4], e[5] = f * ax, f * ay, f * az


@jit
def weighted_sq(e, w):
    out = 0.0
    for r in range(6):
        out += w[r] * e[r] * e[r]
    return out


@jit
def solve_spd(A, b, k, L):
    """Solve ``A x = b`` (A: k x k symmetric positive definite) into b; L is scratch for the
    Cholesky factor. False if A is not positive definite."""
    if not cholesky(A, k, L):
        return False
    cholesky_solve(L, k, b, b)
    return True


@jit(inline="always")
def lm_step(J, e, sw, rows, m, fm, lam, A, L, y, dq):
    """``dq = J^T (J J^T + lam I)^-1 e`` on the kept rows (scaled by ``sw = sqrt(w)``) and
    the free joints (``fm[c]`` 1.0, else 0.0: that column counts as zero), via the m x m
    system when m <= n, else ``(J^T J + lam I)^-1 J^T e`` (n x n): the same ``dq``."""
    n = J.shape[1]
    if m <= n:
        for a in range(m):
            ra = rows[a]
            for b in range(a + 1):
                rb = rows[b]
                s = 0.0
                for c in range(n):
                    s += J[ra, c] * J[rb, c] * fm[c]
                A[a, b] = s * sw[ra] * sw[rb]
                A[b, a] = A[a, b]
            A[a, a] += lam
            y[a] = sw[ra] * e[ra]
        if not solve_spd(A, y, m, L):
            return False
        for c in range(n):
            s = 0.0
            for a in range(m):
                s += J[rows[a], c] * sw[rows[a]] * y[a]
            dq[c] = s * fm[c]
        return True
    for a in range(n):
        for b in range(a + 1):
            s = 0.0
            for i in range(m):
                r = rows[i]
                s += J[r, a] * J[r, b] * sw[r] * sw[r]
            A[a, b] = s * fm[a] * fm[b]
            A[b, a] = A[a, b]
        A[a, a] += lam
        s = 0.0
        for i in range(m):
            r = rows[i]
            s += J[r, a] * sw[r] * sw[r] * e[r]
        dq[a] = s * fm[a]
    return solve_spd(A, dq, n, L)


@jit(inline="always")
def limited_step(J, e, sw, rows, m, lam, qc, lo, hi, model, fm, e_eff, A, L, y, dq, q_try):
    """One damped step from ``qc`` that respects the joint limits: ``q_try``.

    A revolute joint that would leave its range is first turned by -+2 pi if that lands
    inside (the same pose); otherwise it stops at its limit and the step is solved again
    for the other joints, with the error that the move to the limit leaves (an active
    set: the step stays a least-squares step of the free joints). False if a system was
    not positive definite.
    """
    n = qc.shape[0]
    for c in range(n):
        fm[c] = 1.0
        q_try[c] = qc[c]
    for r in range(6):
        e_eff[r] = e[r]
    for _ in range(n + 1):
        if not lm_step(J, e_eff, sw, rows, m, fm, lam, A, L, y, dq):
            return False
        hit = False
        for c in range(n):
            if fm[c] == 0.0:
                continue
            qt = qc[c] + dq[c]
            if lo[c] <= qt <= hi[c]:
                q_try[c] = qt
                continue
            if not is_prismatic(model, c):
                turned = qt - TWO_PI if qt > hi[c] else qt + TWO_PI
                if lo[c] <= turned <= hi[c]:
                    q_try[c] = turned
                    continue
            bound = hi[c] if qt > hi[c] else lo[c]
            d = bound - qc[c]
            q_try[c] = bound
            fm[c] = 0.0
            for r in range(6):
                e_eff[r] -= J[r, c] * d  # the error left after moving joint c to its limit
            hit = True
        if not hit:
            return True
    return True


@jit
def clip_into(q, lo, hi):
    for i in range(q.shape[0]):
        if q[i] < lo[i]:
            q[i] = lo[i]
        elif q[i] > hi[i]:
            q[i] = hi[i]


@jit
def random_start(model, lo, hi, q):
    """A configuration drawn uniformly within the joint limits (``[-pi, pi]`` for a revolute
    joint without limits, ``[-1, 1]`` m for a prismatic one), from numba's generator."""
    for i in range(q.shape[0]):
        a, b = lo[i], hi[i]
        if not (math.isfinite(a) and math.isfinite(b)):
            a, b = (-1.0, 1.0) if is_prismatic(model, i) else (-math.pi, math.pi)
        q[i] = a + (b - a) * np.random.random()  # noqa: NPY002 (numba's per-thread generator)


@jit
def middle_start(lo, hi, q):
    """The middle of each joint's range (0 for a joint without limits)."""
    for i in range(q.shape[0]):
        both = math.isfinite(lo[i]) and math.isfinite(hi[i])
        q[i] = 0.5 * (lo[i] + hi[i]) if both else 0.0


#: One target's scratch: the Jacobian ``J (1, 6, n)`` and a pose ``T (1, 4, 4)`` as the
#: chain kernels take them, the configuration and a tried one as rows of one (``qc``,
#: ``q_try``: ``(1, n)``), the error and a tried one (6), and the damped step's arrays
#: (``limited_step``): ``dq``, ``fm`` (n), ``e_eff``, the row weights' roots ``sw`` and the
#: kept rows ``rows`` (6), and the normal equations ``A``, ``L``, ``y``.
Work = namedtuple("Work", "J T qc q_try e e_try dq fm e_eff sw rows A L y")


@jit(inline="always")
def work_for(w, n):
    """``(work, m)``: the scratch of one target for the row weights ``w`` (6,) and n joints,
    and m, the number of rows kept (``w > 0``)."""
    sw, rows = np.empty(6), np.empty(6, dtype=np.int64)
    m = np.int64(0)
    for r in range(6):
        sw[r] = math.sqrt(w[r])
        if w[r] > 0.0:
            rows[m] = r
            m += 1
    size = m if m <= n else n
    work = Work(
        np.empty((1, 6, n)), np.empty((1, 4, 4)), np.empty((1, n)), np.empty((1, n)),
        np.empty(6), np.empty(6), np.empty(n), np.empty(n), np.empty(6), sw, rows,
        np.empty((size, size)), np.empty((size, size)), np.empty(size),
    )  # fmt: skip
    return work, m


@jit
def error_at(model, Td, Q, w, work, e):
    """``e`` = the pose error at the configuration ``Q[0]`` (``pose_error_into``); returns
    its weighted square ``sum w e^2``."""
    fk(model, Q, work.T)
    pose_error_into(Td, work.T[0], e)
    return weighted_sq(e, w)


@jit(inline="always")
def descend(Td, model, w, m, tol2, max_iter, lam0, stop, lo, hi, work):
    """Damped steps from ``work.qc`` (its error in ``work.e``) until ``|e| < tol``,
    ``max_iter`` steps, a stall (``STALL`` steps without the error falling by a third) or
    ``lambda > LAMBDA_MAX``: ``(E, steps, stopped)``, E the weighted square error at the
    configuration left in ``work.qc``; stopped when ``stop[0]`` was set."""
    qc, q_try, e, e_try = work.qc[0], work.q_try[0], work.e, work.e_try
    world, ee = np.int64(WORLD), np.int64(END_EFFECTOR)  # (np.int64: compile.py)
    E = weighted_sq(e, w)
    lam = lam0
    fresh = False  # is J the Jacobian at qc?
    E_mark, since = E, 0
    steps = 0
    for _ in range(max_iter):
        if E < tol2:
            break
        if stop[0] != 0.0:
            return E, steps, True
        if since >= STALL:
            break  # crawling, most likely into a joint limit or a local minimum
        steps += 1
        since += 1
        if not fresh:
            jacobian(model, work.qc, ee, work.qc, world, work.J)  # (qc: a point not read)
            fresh = True
        E_try = np.inf
        if limited_step(work.J[0], e, work.sw, work.rows, m, lam, qc, lo, hi, model, work.fm,
                        work.e_eff, work.A, work.L, work.y, work.dq, q_try):  # fmt: skip
            E_try = error_at(model, Td, work.q_try, w, work, e_try)
        if E_try < E:
            qc[:] = q_try
            e[:] = e_try
            E, fresh = E_try, False
            lam = max(lam * 0.1, LAMBDA_MIN)
            if E < 0.45 * E_mark:
                E_mark, since = E, 0
        else:
            lam *= 10.0
            if lam > LAMBDA_MAX:
                break
    return E, steps, False


@jit(inline="always")
def start_at(attempt, q0, middle, model, seed, lo, hi, qc):
    """The configuration attempt ``attempt`` starts from: q0 (or the middle of the joint
    ranges) first, then random ones within the limits (drawn after ``np.random.seed(seed)``),
    clipped to the limits."""
    if attempt == 0:
        if middle:
            middle_start(lo, hi, qc)
        else:
            qc[:] = q0
    else:
        if attempt == 1:
            np.random.seed(seed)  # noqa: NPY002 (numba's per-thread generator)
        random_start(model, lo, hi, qc)
    clip_into(qc, lo, hi)


@jit(inline="always")
def ik_one(Td, q0, model, restarts, seed, w, tol, max_iter, lam0, stop, q, info):
    """Solve ``fk(q) = Td`` from ``q0`` (NaN in ``q0[0]``: the middle of the joint ranges),
    then from up to ``restarts`` random configurations within the robot's joint limits
    (drawn after ``np.random.seed(seed)``, so the same for every target).

    ``w (6,)``: row weights (0 drops a row). Writes the best ``q (n,)`` found and ``info
    (IK_INFO,)`` (its columns named in armkit._boundary: the error ``sqrt(sum w e^2)``, the
    position and orientation errors, the steps taken, the attempts made, success).
    """
    n = q0.shape[0]
    if not rigid(Td):
        return IK_BAD_TARGET
    lo, hi = model[1:, QLIM].copy(), model[1:, QLIM + 1].copy()
    middle = math.isnan(q0[0])
    if not middle and not finite(q0):
        return IK_BAD_START
    work, m = work_for(w, n)
    tol2 = tol * tol
    best = np.inf
    iterations, attempts = 0, 0
    for attempt in range(restarts + 1):
        if stop[0] != 0.0:
            return IK_STOPPED
        attempts += 1
        start_at(attempt, q0, middle, model, seed, lo, hi, work.qc[0])
        error_at(model, Td, work.qc, w, work, work.e)
        E, steps, stopped = descend(Td, model, w, m, tol2, max_iter, lam0, stop, lo, hi, work)
        iterations += steps
        if stopped:
            return IK_STOPPED
        if E < best:
            best = E
            q[:] = work.qc[0]
        if best < tol2:
            break
    # Revolute joints without limits: report the angle in (-pi, pi].
    for i in range(n):
        if not is_prismatic(model, i) and not (math.isfinite(lo[i]) or math.isfinite(hi[i])):
            q[i] = math.atan2(math.sin(q[i]), math.cos(q[i]))
    work.qc[0, :] = q
    e = work.e
    info[IK_ERROR] = math.sqrt(error_at(model, Td, work.qc, w, work, e))
    info[IK_POSITION_ERROR] = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    info[IK_ORIENTATION_ERROR] = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
    info[IK_ITERATIONS] = iterations
    info[IK_ATTEMPTS] = attempts
    info[IK_SUCCESS] = 1.0 if info[IK_ERROR] < tol else 0.0
    return 0


@jit(nogil=True)
def ik(model, Td, Q0, restarts, seed, w, tol, max_iter, lam0, stop, Q, info):
    """``ik_one`` for every target ``Td[b] (4, 4)`` from ``Q0[b]`` (or Q0's one row): writes
    ``Q (N, n)`` and ``info (N, IK_INFO)``; returns 0, BAD_SHAPE, or ``IK_ROW * (b + 1) +
    status`` for the first target b that ``ik_one`` refused (or stopped at: ``stop (1,)``
    nonzero)."""
    n = joints(model)
    N = Td.shape[0]
    if n < 0 or not rows_fit(Q0, N, n) or Td.shape[1] != 4 or Td.shape[2] != 4:
        return BAD_SHAPE
    if Q.shape[0] != N or Q.shape[1] != n or info.shape[0] != N or info.shape[1] != IK_INFO:
        return BAD_SHAPE
    if w.shape[0] != 6 or stop.shape[0] != 1:
        return BAD_SHAPE
    for b in range(N):
        q0 = Q0[row(Q0, b)]
        status = ik_one(
            Td[b], q0, model, restarts, seed, w, tol, max_iter, lam0, stop, Q[b], info[b]
        )
        if status:
            return IK_ROW * (b + 1) + status
    return 0


@jit
def pose_error_batch(Td, T, e):
    """``pose_error_into`` over stacks ``(N, 4, 4)`` -> ``e (N, 6)``."""
    for b in range(T.shape[0]):
        pose_error_into(Td[b], T[b], e[b])
