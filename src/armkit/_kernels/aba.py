"""Forward dynamics in O(n): the articulated-body algorithm (Featherstone, *Rigid Body
Dynamics Algorithms*, 2008, ch. 7, Table 7.1), on the walk the other dynamics kernels
share (``dynamics.chain_at_point``: every joint's twist ``S_i`` and every link's spatial
inertia ``M_i`` about one point P, world axes).

With every spatial vector about one point in one set of axes, Featherstone's coordinate
transforms ``X`` between links are the identity, and his three passes read:

1. outward, the velocities: ``V_i = V_{i-1} + S_i qd_i``, and the acceleration a link has
   from them alone, ``c_i = (V_i x S_i) qd_i`` (S_i is fixed in the moving link, so it
   turns at ``V_i x S_i``);
2. inward, the **articulated inertias** ``IA_i`` and **bias forces** ``pA_i`` of the
   subchain from link i on (links i..n, their joints free to move): starting from link i's
   own ``M_i`` and ``p_i = V_i x* (M_i V_i)`` (and, for the last link, the end-effector
   wrench it passes on), then joint i's own terms

       U_i = IA_i S_i,    D_i = S_i^T U_i + I_a,    u_i = tau_i - tau_f - S_i^T pA_i,

   and what the subchain weighs on link i-1 through joint i,

       Ia_i = IA_i - U_i U_i^T / D_i,    pa_i = pA_i + Ia_i c_i + U_i u_i / D_i,

   added to link i-1's ``M_{i-1}`` and ``p_{i-1}``;
3. outward, the accelerations: from the base's ``A_0 = [-g; 0]`` (gravity as an upward
   acceleration of the base, as in Newton-Euler),

       qdd_i = (u_i - U_i^T (A_{i-1} + c_i)) / D_i,    A_i = A_{i-1} + c_i + S_i qdd_i.

``D_i`` is the inertia joint i moves, with everything beyond it free; ``D_1 ... D_n`` are
the pivots of a factorisation of the mass matrix D(q), so they are all positive exactly
when D is positive definite. The same physics as the composite-rigid-body path
(``dynamics.forward_row``: ``qdd = D^-1 (tau - C qd - g - tau_f - J^T F)``), the same
friction, armature and end-effector wrench, in O(n) instead of O(n^3).

A joint can be **held** (``qdd_i = 0``, a joint at its stop in a simulation): its
subchain then weighs on link i-1 rigidly, ``Ia_i = IA_i``, ``pa_i = pA_i + IA_i c_i``, and
the torque the stop supplies is ``lam_i = U_i^T (A_{i-1} + c_i) - u_i``.

An articulated inertia is a symmetric 6x6 matrix, no longer a rigid body's ten numbers:
here 21 numbers in its blocks ``[[IA_vv, IA_vw], [IA_vw^T, IA_ww]]`` (the wrench
``[f; n] = [IA_vv v + IA_vw omega; IA_vw^T v + IA_ww omega]`` for a twist ``[v; omega]``),
``IA_vv`` and ``IA_ww`` as ``xx, yy, zz, xy, xz, yz`` and ``IA_vw`` row by row.

Which path forward dynamics takes is ``armkit._boundary.ARTICULATED_FROM``: chosen by the number of
joints where this one was measured faster (benchmarks/aba.py).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from .._boundary import BAD_SHAPE, SINGULAR_ROW
from .._packed import ARMATURE, GRAVITY
from .chain import row
from .compile import jit
from .dynamics import (
    block,
    chain_at_point,
    ee_wrench_at,
    joint_friction,
    rows_from,
    scratch,
    scratch_apart,
    torque_shapes,
    walk_potential,
)
from .dynamics import forward_dynamics as composite_forward_dynamics
from .entry import N, entry, packed, rows
from .lanes import LANES, empty_for, every, gather, lane_array, scatter_rows
from .spatial import (
    add6,
    axpy6,
    dot6,
    force_cross,
    inertia_row,
    inertia_times,
    motion_cross,
    put,
    scale,
    six,
    vec3,
    vec6,
)

# (ARTICULATED_FROM, the joints from which forward dynamics takes this path: armkit._boundary)

#: A pivot ``D_i`` below this fraction of the largest is left to the composite-rigid-body
#: path to judge (``forward_row``): it decides, as it always has, whether D(q) is positive
#: definite, so that both paths refuse the same configurations.
DOUBTFUL_PIVOT = 1e-10

ZERO6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@jit(inline="always")
def scale6(s, X):
    """``s X`` for a twist or wrench X."""
    return axpy6(s, X, ZERO6)


# ---------------------------------------------------------------- articulated inertias
@jit(inline="always")
def as_articulated(M):
    """A rigid body's spatial inertia ``(m, h, I_O)`` as an articulated inertia (21 numbers):
    ``IA_vv = m 1``, ``IA_vw = -[h]x`` (so that ``IA_vw omega = -h x omega``), ``IA_ww =
    I_O``."""
    m, hx, hy, hz = M[0], M[1], M[2], M[3]
    return (
        m, m, m, 0.0, 0.0, 0.0,
        0.0, hz, -hy, -hz, 0.0, hx, hy, -hx, 0.0,
        M[4], M[5], M[6], M[7], M[8], M[9],
    )  # fmt: skip


@jit(inline="always")
def add_articulated(A, B):
    return (
        A[0] + B[0], A[1] + B[1], A[2] + B[2], A[3] + B[3], A[4] + B[4], A[5] + B[5],
        A[6] + B[6], A[7] + B[7], A[8] + B[8], A[9] + B[9], A[10] + B[10], A[11] + B[11],
        A[12] + B[12], A[13] + B[13], A[14] + B[14], A[15] + B[15], A[16] + B[16],
        A[17] + B[17], A[18] + B[18], A[19] + B[19], A[20] + B[20],
    )  # fmt: skip


@jit(inline="always")
def articulated_times(IA, X):
    """``IA X``: the wrench ``[IA_vv v + IA_vw omega; IA_vw^T v + IA_ww omega]`` for the
    twist (or acceleration) ``X = [v; omega]``."""
    v0, v1, v2, w0, w1, w2 = X
    return (
        IA[0] * v0 + IA[3] * v1 + IA[4] * v2 + IA[6] * w0 + IA[7] * w1 + IA[8] * w2,
        IA[3] * v0 + IA[1] * v1 + IA[5] * v2 + IA[9] * w0 + IA[10] * w1 + IA[11] * w2,
        IA[4] * v0 + IA[5] * v1 + IA[2] * v2 + IA[12] * w0 + IA[13] * w1 + IA[14] * w2,
        IA[6] * v0 + IA[9] * v1 + IA[12] * v2 + IA[15] * w0 + IA[18] * w1 + IA[19] * w2,
        IA[7] * v0 + IA[10] * v1 + IA[13] * v2 + IA[18] * w0 + IA[16] * w1 + IA[20] * w2,
        IA[8] * v0 + IA[11] * v1 + IA[14] * v2 + IA[19] * w0 + IA[20] * w1 + IA[17] * w2,
    )  # fmt: skip


@jit(inline="always")
def less_projection(IA, U, D):
    """``IA - U U^T / D``: the subchain's inertia as link i-1 feels it through a free joint
    (it gives way along S_i; ``U = IA S_i``, ``D`` the pivot)."""
    f0, f1, f2, n0, n1, n2 = U
    g0, g1, g2, m0, m1, m2 = f0 / D, f1 / D, f2 / D, n0 / D, n1 / D, n2 / D
    return (
        IA[0] - f0 * g0, IA[1] - f1 * g1, IA[2] - f2 * g2,
        IA[3] - f0 * g1, IA[4] - f0 * g2, IA[5] - f1 * g2,
        IA[6] - f0 * m0, IA[7] - f0 * m1, IA[8] - f0 * m2,
        IA[9] - f1 * m0, IA[10] - f1 * m1, IA[11] - f1 * m2,
        IA[12] - f2 * m0, IA[13] - f2 * m1, IA[14] - f2 * m2,
        IA[15] - n0 * m0, IA[16] - n1 * m1, IA[17] - n2 * m2,
        IA[18] - n0 * m1, IA[19] - n0 * m2, IA[20] - n1 * m2,
    )  # fmt: skip


# ------------------------------------------------------------------------ held joints
def is_held(lock, i):
    """Joint i+1 is held at its stop (``lock[i] != 0``; None: no joint is)."""


@overload(is_held, inline="always")
def _is_held(lock, i):
    if isinstance(lock, types.NoneType):
        return lambda lock, i: False
    return lambda lock, i: lock[i] != 0.0


def stop_torque(lam, i, x):
    """``lam[i] = x``, the torque joint i+1's stop supplies (None: no joint is held)."""


@overload(stop_torque, inline="always")
def _stop_torque(lam, i, x):
    if isinstance(lam, types.NoneType):
        return lambda lam, i, x: None

    def impl(lam, i, x):
        lam[i] = x

    return impl


# --------------------------------------------------------------------------- the passes
class Articulated(NamedTuple):
    """Scratch of the passes for a chain of n joints (``scratch_for``): per joint i, the
    twist ``V`` (n, 6) of link i, ``U_i`` (n, 6), the pivot ``D_i`` (n,) and ``u_i`` (n,)."""

    V: Any
    U: Any
    D: Any
    u: Any


@jit(inline="always")
def scratch_for(X, n):
    """An :class:`Articulated` for the rows X (``lanes.empty_for``)."""
    vectors, numbers = empty_for(X, (2, n, 6)), empty_for(X, (2, n))
    return Articulated(vectors[0], vectors[1], numbers[0], numbers[1])


@jit(inline="always")
def velocities(QD, b, S, V):
    """Pass 1: ``V[i] = V_i = V_{i-1} + S_i qd_i`` at row b of QD."""
    r = row(QD, b)
    V_i = ZERO6
    for i in range(S.shape[0]):
        V_i = axpy6(QD[r, i], vec6(S, i), V_i)
        put(V, i, 0, V_i)


@jit(inline="always")
def articulated_bodies(model, QD, TAU, b, S, M, Fc, lock, ab):
    """Pass 2, inward from the last link (whose bias force starts as ``Fc``, the wrench it
    passes on): each joint's ``U_i``, pivot ``D_i`` and ``u_i`` into ``ab`` (module
    docstring), from the articulated inertia ``IA`` and bias force ``pA`` of the links
    beyond it. Returns the largest pivot."""
    qd_r, tau_r = row(QD, b), row(TAU, b)
    V, U, D, u = ab.V, ab.U, ab.D, ab.u
    n = S.shape[0]
    IA = as_articulated((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    pA = Fc
    biggest = 0.0
    for i in range(n - 1, -1, -1):
        S_i, M_i, V_i = vec6(S, i), inertia_row(M, i), vec6(V, i)
        qd = QD[qd_r, i]
        IA = add_articulated(IA, as_articulated(M_i))  # links i..n, the joints beyond i free
        pA = add6(pA, force_cross(V_i, inertia_times(M_i, V_i)))
        U_i = articulated_times(IA, S_i)
        D_i = dot6(S_i, U_i) + model[1 + i, ARMATURE]
        u_i = TAU[tau_r, i] - joint_friction(model, i, qd) - dot6(S_i, pA)
        put(U, i, 0, U_i)
        D[i], u[i] = D_i, u_i
        biggest = max(biggest, D_i)
        if i == 0:
            break
        c_i = scale6(qd, motion_cross(V_i, S_i))
        if is_held(lock, i):  # the subchain moves with link i-1 as one body
            pA = add6(pA, articulated_times(IA, c_i))
        else:
            IA = less_projection(IA, U_i, D_i)
            pA = add6(pA, axpy6(u_i / D_i, U_i, articulated_times(IA, c_i)))
    return biggest


@jit(inline="always")
def accelerations_out(model, QD, b, S, lock, ab, QDD, o, lam):
    """Pass 3, outward from the base's ``A_0 = [-g; 0]``: ``QDD[o, i] = qdd_i`` (0 for a held
    joint, whose stop supplies ``lam[i]``; ``lam`` None when no joint is held)."""
    qd_r = row(QD, b)
    V, U, D, u = ab.V, ab.U, ab.D, ab.u
    A = six(scale(-1.0, vec3(model, 0, GRAVITY)), (0.0, 0.0, 0.0))
    for i in range(S.shape[0]):
        S_i = vec6(S, i)
        A = add6(A, scale6(QD[qd_r, i], motion_cross(vec6(V, i), S_i)))  # A_{i-1} + c_i
        U_i = vec6(U, i)
        if is_held(lock, i):
            QDD[o, i] = 0.0
            stop_torque(lam, i, dot6(U_i, A) - u[i])
        else:
            qdd = (u[i] - dot6(U_i, A)) / D[i]
            QDD[o, i] = qdd
            A = axpy6(qdd, S_i, A)
            stop_torque(lam, i, 0.0)


@jit(inline="always")
def articulated_row(model, Q, QD, TAU, F, b, out, o, S, M, frames, ab, lock, lam):
    """``out[o] = qdd`` at row b of Q, QD, TAU, F by the three passes (module docstring),
    with the joints ``lock != 0`` held (``lock`` None: none), ``lam`` the torques their stops
    supply. Returns ``(sure, P)``: False, and ``out[o]`` left as it was, when a pivot is
    not clearly positive (below ``DOUBTFUL_PIVOT`` of the largest, or not finite): the
    composite-rigid-body path then decides. P is the point S and M are about."""
    T_n, P = chain_at_point(model, Q, b, S, M, frames)
    velocities(QD, b, S, ab.V)
    Fc = ee_wrench_at(model, T_n, F[row(F, b)], P)
    biggest = articulated_bodies(model, QD, TAU, b, S, M, Fc, lock, ab)
    D = ab.D
    floor = DOUBTFUL_PIVOT * biggest
    for i in range(S.shape[0]):
        if not is_held(lock, i) and not every(D[i] > floor):  # (NaN too)
            return False, P
    accelerations_out(model, QD, b, S, lock, ab, out, o, lam)
    return True, P


# ---------------------------------------------------------------------------- kernels
@jit(nogil=True)
def forward_dynamics(model, Q, QD, TAU, F, out):
    """``out[b] = qdd`` for rows of Q, QD, TAU (N, n) and end-effector wrenches F (N or 1, 6),
    as ``dynamics.forward_dynamics`` (the same status: 0, or ``SINGULAR_ROW + b`` for the
    first row whose D is not positive definite, its ``out[b]`` left as it was), by the
    articulated-body algorithm; a row with a doubtful pivot goes to the composite path."""
    n, N = torque_shapes(model, Q, QD, TAU, F, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    ab = scratch_for(Q, n)
    status = 0
    for b in range(N):
        sure, _ = articulated_row(model, Q, QD, TAU, F, b, out, b, S, M, frames, ab, None, None)
        if not sure:
            one = composite_forward_dynamics(
                model, Q[b : b + 1], rows_from(QD, b)[:1], rows_from(TAU, b)[:1],
                rows_from(F, b)[:1], out[b : b + 1],
            )  # fmt: skip
            if one != 0 and status == 0:
                status = SINGULAR_ROW + b
    return status


@jit(nogil=True)
def forward_dynamics_blocks(model, Q, QD, TAU, F, out):
    """``forward_dynamics`` for a batch: blocks of LANES configurations at a time in lanes
    (armkit._kernels.lanes), the same steps, so each row gets the bits it gets alone; a
    block with a doubtful pivot, and the rows after the last block, go to the
    one-at-a-time kernel (which says which row)."""
    n, N = torque_shapes(model, Q, QD, TAU, F, out)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    ab = scratch_for(q_lanes, n)
    rows = np.empty((3, 1, n, LANES))  # qd, tau and qdd of a block
    qd, tau, qdd, f = rows[0], rows[1], rows[2], np.empty((1, 6, LANES))
    qd_l, tau_l, f_l, qdd_l = lane_array(qd), lane_array(tau), lane_array(f), lane_array(qdd)
    first = np.int64(0)
    full = N - N % LANES
    status = 0
    for b in range(0, N, LANES):
        if b < full:
            gather(Q, b, q)
            gather(QD, b, qd)
            gather(TAU, b, tau)
            gather(F, b, f)
            if articulated_row(model, q_lanes, qd_l, tau_l, f_l, first, qdd_l, first, S, M,
                               frames, ab, None, None)[0]:  # fmt: skip
                scatter_rows(qdd, b, out)
                continue
        hi = min(b + LANES, N)
        one = forward_dynamics(
            model, Q[b:hi], rows_from(QD, b)[: hi - b], rows_from(TAU, b)[: hi - b],
            rows_from(F, b)[: hi - b], out[b:hi],
        )  # fmt: skip
        if one > 0 and status == 0:  # SINGULAR_ROW + the row in the block
            status = b + one
    return status


@jit(inline="always")
def walk_energies(model, QD, b, S, M, P):
    """``(K, P)`` at row b of QD from a walk's joint twists S and link inertias M about the
    point P: ``K = 1/2 sum_i V_i^T M_i V_i + 1/2 sum_j I_a qd_j^2`` with the links' twists
    ``V_i`` as pass 1 makes them, in O(n) (``dynamics.walk_energies`` takes ``1/2 qd^T D
    qd``; the same to rounding)."""
    r = row(QD, b)
    K = 0.0
    V_i = ZERO6
    for i in range(M.shape[0]):
        V_i = axpy6(QD[r, i], vec6(S, i), V_i)
        K += dot6(V_i, inertia_times(inertia_row(M, i), V_i))
        K += model[1 + i, ARMATURE] * QD[r, i] * QD[r, i]
    return 0.5 * K, walk_potential(model, M, P)


# ------------------------------------------------------------- one configuration, from C
@entry("articulated_forward_dynamics", inputs=(N, N, N), out=(N,))
def one_forward_dynamics(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    """Forward dynamics of one configuration of a long chain (``ARTICULATED_FROM`` joints or
    more: the API chooses this entry by n, so that an arm's single call does not compile the
    articulated bodies; ``dynamics.one_forward_dynamics`` is an arm's)."""
    model, out = packed(m, mr, mc), rows(o, orr, oc)
    Q, QD, TAU = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    return forward_dynamics(model, Q, QD, TAU, np.zeros((1, 6)), out)
