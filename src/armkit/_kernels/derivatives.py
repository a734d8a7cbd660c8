"""Compiled derivatives of the dynamics and of the Jacobian: ``dtau/dq``, ``dtau/dqd`` (the
derivatives of Newton-Euler), ``dqdd/dq``, ``dqdd/dqd``, ``dqdd/dtau`` (of forward dynamics)
and ``dJ/dt``, for a batch of configurations.

They differentiate the steps of armkit._kernels.dynamics, with the same spatial vectors
about the same point P (the origin of frame {n}, world axes). Those coordinates are fixed
for the instant, and in fixed coordinates a change of ``q_k`` moves everything beyond joint
k by the twist ``S_k``: a twist X fixed there changes by ``S_k x X`` and an inertia by
``S_k x* M - M S_k x``. Forward mode along ``q_k`` through the outward pass gives, for
every link l >= k (nothing before joint k changes),

    dV_l = S_k x V_l + a,          a = V_{k-1} x S_k
    dA_l = S_k x A_l + b_l,        b_l = A_{k-1} x S_k + (V_l - V_{k-1}) x (S_k x V_{k-1})
    dF_l = S_k x* F_l + M_l b_l + a x* (M_l V_l) + V_l x* (M_l a)

(``S_k x* F_l`` is the wrench carried along; the rest is what the joint's motion changes in
the link's own motion). With ``u_k = S_k x V_{k-1}`` (so ``a = -u_k``) and ``c_k = A_{k-1}
x S_k - V_{k-1} x u_k``, the rest is ``M_l c_k + G_l u_k``, where

    G_l = M_l (V_l x) - (V_l x*) M_l + (h_l x-bar) = [[0, 2 [f_l]], [0, Y_l + [n_l]]]

(``h_l = M_l V_l = [f_l; n_l]`` the momentum, ``X x-bar`` the matrix with ``u x* X =
-(X x-bar) u``, ``Y_l`` symmetric: ``motion_term``): it reads only the angular part of
what it multiplies. The sums over the links beyond joint i are then composites, as the
composite inertia ``Mc_i = M_i + ... + M_n``: ``Gc_i`` needs only the summed momentum
``Hc_i`` and the summed ``Y``. With ``E_k`` the end-effector wrench's own change and
``Fc_k`` the wrench joint k carries, the inward pass ``tau_i = S_i^T (F_i + ... + F_n +
F_ee)`` gives

    dtau_i/dq_k = p_i . c_k + y_i . u_k + S_i . E_k          (i >= k)
    dtau_i/dq_k = S_i^T (Mc_k c_k + Gc_k u_k + E_k + S_k x* Fc_k)   (i < k)

with joint i's columns ``p_i = Mc_i S_i`` and ``y_i = Gc_i^T S_i`` (``dS_i = S_k x S_i``
cancels ``S_k x*`` for i >= k). Along ``qd_k``: ``dV_l = S_k``, ``dA_l = S_k x V_l - 2 u_k``,
``dF_l = -G_l S_k - 2 M_l u_k``, so ``dtau_i/dqd_k = -y_i . S_k - 2 p_i . u_k`` (i >= k) and
``S_i^T (-Gc_k S_k - 2 Mc_k u_k)`` (i < k), plus the viscous friction on the diagonal. One
inward pass over k builds the composites and fills column k: O(n) 6-vector work per joint
and a few dot products per entry, O(n^2) per configuration as the algorithm of Carpentier
and Mansard (RSS 2018) it follows, in the same spatial algebra as the rest.

The end-effector wrench ``F = [f; n]`` is fixed in the world (about the moving
end-effector point): its moment about P changes by ``v_k(p_ee) x f``. Coulomb friction
``coulomb sign(qd)`` has derivative zero (away from ``qd = 0``, where it has none; armkit
takes zero there too).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .._boundary import BAD_SHAPE, EE, END_EFFECTOR, SINGULAR_ROW, WORLD
from .._packed import VISCOUS
from .chain import (
    dynamic_joints,
    is_prismatic,
    joint_axes,
    joints,
    row,
    rows_fit,
    target_frame,
    tool,
)
from .chain import frame as frame_of
from .compile import jit
from .dynamics import (
    ZERO6,
    base_acceleration,
    block,
    chain_at_point,
    composite_inertia,
    joint_loads,
    link_wrench,
    outward_step,
    rows_from,
    scratch,
    scratch_apart,
)
from .entry import N1, N, entry, packed, rows
from .lanes import LANES, empty_for, gather, lane_array, scatter_matrices, zeros_for
from .linalg import cholesky, cholesky_inverse, cholesky_solve
from .spatial import (
    add,
    add6,
    add_inertia,
    angular,
    axpy6,
    compose,
    cross,
    dot,
    dot6,
    force_cross,
    inertia_row,
    inertia_times,
    joint_twist,
    linear,
    motion_cross,
    origin,
    put,
    rotate_back,
    scale,
    six,
    sub,
    vec3,
    vec6,
)

# the columns of a link's row of the scratch W: its wrench, twist, acceleration, momentum
# (link_motions), and joint i's columns p_i and y_i (torque_derivatives)
_F, _V, _A, _H, _P, _Y = 0, 6, 12, 18, 24, 30
_WIDTH = 33


# ---------------------------------------------------------------- the passes, kept per link
@jit(inline="always")
def link_motions(model, QD, QDD, b, S, M, W):
    """The outward pass of Newton-Euler (``outward_step``, ``link_wrench``) at row b of QD,
    QDD, keeping what the derivatives need: row i of W (n, _WIDTH) holds link i's wrench ``F_i``,
    twist ``V_i``, acceleration ``A_i`` and momentum ``h_i = M_i V_i``."""
    qd, qdd = row(QD, b), row(QDD, b)
    V, A = ZERO6, base_acceleration(model)
    for i in range(S.shape[0]):
        M_i = inertia_row(M, i)
        V, A = outward_step(V, A, vec6(S, i), QD[qd, i], QDD[qdd, i])
        put(W, i, _F, link_wrench(M_i, V, A))
        put(W, i, _V, V)
        put(W, i, _A, A)
        put(W, i, _H, inertia_times(M_i, V))


@jit(inline="always")
def add_joint_accelerations(qdd, S, M, W):
    """``link_motions``' W at ``qdd = 0`` made W at the joint accelerations ``qdd[0]``: the
    outward pass is linear in qdd, so link i's acceleration gains ``dA_i = S_0 qdd_0 + ... +
    S_i qdd_i`` and its wrench ``M_i dA_i`` (twists and momenta stay)."""
    dA = ZERO6
    for i in range(S.shape[0]):
        dA = axpy6(qdd[0, i], vec6(S, i), dA)
        put(W, i, _A, add6(vec6(W, i, _A), dA))
        put(W, i, _F, add6(vec6(W, i, _F), inertia_times(inertia_row(M, i), dA)))


@jit(inline="always")
def wrench_at_point(F, r):
    """The end-effector wrench ``F = [f; n]`` about P, ``r = p_ee - P``: ``[f; n + r x f]``."""
    return six(linear(F), add(angular(F), cross(r, linear(F))))


@jit(inline="always")
def motion_term(M, V):
    """The symmetric 3x3 ``Y`` (``xx, yy, zz, xy, xz, yz``) of a link's
    ``G = M (V x) - (V x*) M + (h x-bar) = [[0, 2 [f]], [0, Y + [n]]]``, ``h = M V = [f; n]``
    (module docstring): with ``c`` the first moment and ``I`` the inertia about P,
    ``Y = v c^T + c v^T - 2 (c . v) 1 + X + X^T``, row i of ``X = I [omega]`` being
    ``I_i x omega``."""
    v, w, c = linear(V), angular(V), (M[1], M[2], M[3])
    x0 = cross((M[4], M[7], M[8]), w)
    x1 = cross((M[7], M[5], M[9]), w)
    x2 = cross((M[8], M[9], M[6]), w)
    cv = dot(c, v)
    return (
        2.0 * (v[0] * c[0] - cv + x0[0]),
        2.0 * (v[1] * c[1] - cv + x1[1]),
        2.0 * (v[2] * c[2] - cv + x2[2]),
        v[0] * c[1] + c[0] * v[1] + x0[1] + x1[0],
        v[0] * c[2] + c[0] * v[2] + x0[2] + x2[0],
        v[1] * c[2] + c[1] * v[2] + x1[2] + x2[1],
    )


@jit(inline="always")
def symmetric_times(Y, w):
    """``Y w`` for a symmetric 3x3 ``Y = (xx, yy, zz, xy, xz, yz)``."""
    return (
        Y[0] * w[0] + Y[3] * w[1] + Y[4] * w[2],
        Y[3] * w[0] + Y[1] * w[1] + Y[5] * w[2],
        Y[4] * w[0] + Y[5] * w[1] + Y[2] * w[2],
    )


@jit(inline="always")
def g_times(H, Y, X):
    """``G X = [2 f x omega_X; Y omega_X + n x omega_X]`` for the composite ``G`` of links
    i..n: ``H = [f; n]`` their momentum, ``Y`` the sum of their ``motion_term``."""
    w = angular(X)
    return six(scale(2.0, cross(linear(H), w)), add(symmetric_times(Y, w), cross(angular(H), w)))


@jit(inline="always")
def g_transpose_times(H, Y, S):
    """The angular part of ``G^T S = [0; 2 s x f + Y omega + omega x n]`` (its linear part is
    zero), ``S = [s; omega]``, G as in ``g_times``."""
    w = angular(S)
    return add(
        scale(2.0, cross(linear(S), linear(H))), add(symmetric_times(Y, w), cross(w, angular(H)))
    )


@jit
def torque_derivatives(model, S, M, W, Fc, r, dq, dqd):
    """``dq = dtau/dq`` and ``dqd = dtau/dqd`` (n, n), from the walk's S and M about P,
    ``link_motions``' W, the end-effector wrench ``Fc`` about P and ``r = p_ee - P`` (see
    the module docstring; entry ``[i, k]`` is ``dtau_i / dq_k``).

    One inward pass over k = n .. 1: the composites of links k..n (inertia ``Mc``, momentum
    ``Hc``, the sum ``Yc`` of their ``motion_term``, the wrench ``Fk`` joint k carries)
    grow by link k; joint k's columns ``p_k = Mc S_k`` and ``y_k`` (``G^T S_k``) go to W;
    then column k of both matrices from joint k's own ``u``, ``c``, ``E`` and the columns
    of the joints i >= k already in W: a few dot products per entry."""
    n = S.shape[0]
    f = linear(Fc)
    last = n - 1
    Mc, Hc = inertia_row(M, last), vec6(W, last, _H)
    Yc = motion_term(Mc, vec6(W, last, _V))
    Fk = add6(Fc, vec6(W, last, _F))
    for k in range(last, -1, -1):
        if k < last:
            M_k = inertia_row(M, k)
            Mc = add_inertia(M_k, Mc)
            Hc = add6(vec6(W, k, _H), Hc)
            Yc = add6(motion_term(M_k, vec6(W, k, _V)), Yc)
            Fk = add6(Fk, vec6(W, k, _F))
        S_k = vec6(S, k)
        put(W, k, _P, inertia_times(Mc, S_k))
        put(W, k, _Y, g_transpose_times(Hc, Yc, S_k))
        if k == 0:
            V_prev, A_prev = ZERO6, base_acceleration(model)
        else:
            V_prev, A_prev = vec6(W, k - 1, _V), vec6(W, k - 1, _A)
        u = motion_cross(S_k, V_prev)  # S_k x V_{k-1}
        c = axpy6(-1.0, motion_cross(V_prev, u), motion_cross(A_prev, S_k))
        v_ee = add(linear(S_k), cross(angular(S_k), r))  # the end effector's velocity
        # E: the end-effector wrench's change (fixed in the world) less its carried part
        E = axpy6(-1.0, force_cross(S_k, Fc), six((0.0, 0.0, 0.0), cross(v_ee, f)))
        u_w, s_w = angular(u), angular(S_k)
        for i in range(k, n):
            S_i, p_i, y_i = vec6(S, i), vec6(W, i, _P), vec3(W, i, _Y)
            dq[i, k] = dot6(p_i, c) + dot(y_i, u_w) + dot6(S_i, E)
            dqd[i, k] = -(dot(y_i, s_w) + 2.0 * dot6(p_i, u))
        R = add6(add6(inertia_times(Mc, c), g_times(Hc, Yc, u)), E)  # links k..n, along q_k
        before = add6(R, force_cross(S_k, Fk))
        Rd = axpy6(-2.0, inertia_times(Mc, u), axpy6(-1.0, g_times(Hc, Yc, S_k), ZERO6))
        for i in range(k):
            S_i = vec6(S, i)
            dq[i, k] = dot6(S_i, before)
            dqd[i, k] = dot6(S_i, Rd)
        dqd[k, k] += model[1 + k, VISCOUS]


@jit(inline="always")
def ee_offset(model, T_n, P):
    """``p_ee - P``: the end-effector point from the walk's point P (frame {n}'s origin)."""
    return sub(origin(compose(T_n, tool(model))), P)


@jit(inline="always")
def derivative_shapes(model, Q, QD, X, F, out, k):
    """``(n, N)`` when Q (N, n), QD and X (N or 1 rows of n), F (N or 1, 6) and ``out``
    (N, k, n, n) fit the robot; n is -1 otherwise."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not (rows_fit(QD, N, n) and rows_fit(X, N, n)):
        return -1, N
    if not rows_fit(F, N, 6) or out.shape[0] != N or out.shape[1] != k:
        return -1, N
    if out.shape[2] != n or out.shape[3] != n:
        return -1, N
    return n, N


# ------------------------------------------------------------ inverse dynamics derivatives
@jit(inline="always")
def inverse_derivatives_row(model, Q, QD, QDD, F, b, S, M, frames, W, dq, dqd):
    """``dq = dtau/dq``, ``dqd = dtau/dqd`` (n, n) at row b: the walk, the outward pass
    (``link_motions``), the wrench F at the point, and ``torque_derivatives``."""
    T_n, P = chain_at_point(model, Q, b, S, M, frames)
    link_motions(model, QD, QDD, b, S, M, W)
    r = ee_offset(model, T_n, P)
    Fc = wrench_at_point(vec6(F, row(F, b)), r)
    torque_derivatives(model, S, M, W, Fc, r, dq, dqd)


@jit(nogil=True)
def inverse_dynamics_derivatives(model, Q, QD, QDD, F, out):
    """``out[b, 0] = dtau/dq``, ``out[b, 1] = dtau/dqd`` (N, 2, n, n) for rows of Q, QD, QDD
    (N, n; QD, QDD may have one row for all) and end-effector wrenches F (N or 1, 6)."""
    n, N = derivative_shapes(model, Q, QD, QDD, F, out, 2)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    W = empty_for(Q, (n, _WIDTH))
    for b in range(N):
        inverse_derivatives_row(model, Q, QD, QDD, F, b, S, M, frames, W, out[b, 0], out[b, 1])
    return 0


# ------------------------------------------------------------ forward dynamics derivatives
class ForwardWork(NamedTuple):
    """Scratch of ``forward_derivatives_row``: the walk's S, M, frames; the passes' W; D (a
    batch of one), its Cholesky factor L and ``L^-1``; rows of zeros, the bias and qdd; a
    column; the torque derivatives (2, n, n)."""

    S: Any
    M: Any
    frames: Any
    W: Any
    D: Any
    L: Any
    Li: Any
    zero: Any
    bias: Any
    qdd: Any
    col: Any
    dtau: Any


@jit(inline="always")
def forward_work(X, n):
    S, M, frames = scratch(X, n)
    mats = empty_for(X, (3, 1, n, n))  # D (a batch of one), its Cholesky factor, L^-1
    vecs = zeros_for(X, (4, 1, n))  # qdd = 0, the bias, qdd, a column
    return ForwardWork(S, M, frames, empty_for(X, (n, _WIDTH)), mats[0], mats[1, 0], mats[2, 0],
                       vecs[0], vecs[1], vecs[2], vecs[3, 0], empty_for(X, (2, n, n)))  # fmt: skip


@jit
def forward_derivatives_row(model, Q, QD, TAU, F, b, hold, dx, w):
    """``dx = (dqdd/dq, dqdd/dqd, D^-1)`` (3, n, n) at row b, at ``qdd = FD(q, qd, tau)``:
    one walk, D by composite inertias and its Cholesky factor, the bias by the outward and
    inward passes with ``qdd = 0`` (``w.bias``), qdd from it (``w.qdd``) and the outward
    pass's accelerations with it (``add_joint_accelerations``), then ``D^-1`` from the factor
    (``cholesky_inverse``) and ``dqdd/dx = -D^-1 dtau/dx``. With
    ``hold`` tau is the torque that holds the state (the bias, left in ``w.bias``: TAU is
    not read) and qdd is 0. Returns False (dx as it was) when D is not positive definite."""
    n = w.S.shape[0]
    first = np.int64(0)
    T_n, P = chain_at_point(model, Q, b, w.S, w.M, w.frames)
    composite_inertia(model, w.S, w.M, w.D, first)
    if not cholesky(w.D[0], n, w.L):
        return False
    r = ee_offset(model, T_n, P)
    Fc = wrench_at_point(vec6(F, row(F, b)), r)
    link_motions(model, QD, w.zero, b, w.S, w.M, w.W)
    joint_loads(model, QD, w.zero, b, w.S, w.W, Fc, w.bias, first)  # C qd + g + ... + J^T F
    if not hold:
        t = row(TAU, b)
        for i in range(n):
            w.col[i] = TAU[t, i] - w.bias[0, i]
        cholesky_solve(w.L, n, w.col, w.qdd[0])
        add_joint_accelerations(w.qdd, w.S, w.M, w.W)
    torque_derivatives(model, w.S, w.M, w.W, Fc, r, w.dtau[0], w.dtau[1])
    Dinv = dx[2]
    cholesky_inverse(w.L, n, w.Li, Dinv)
    for m in range(2):  # dqdd/dx = -D^-1 dtau/dx
        for i in range(n):
            for j in range(n):
                s = 0.0
                for k in range(n):
                    s -= Dinv[i, k] * w.dtau[m, k, j]
                dx[m, i, j] = s
    return True


@jit(nogil=True)
def forward_dynamics_derivatives(model, Q, QD, TAU, F, out):
    """``out[b] = (dqdd/dq, dqdd/dqd, D^-1)`` (N, 3, n, n) at ``qdd = FD(q, qd, tau)`` for
    rows of Q, QD, TAU (QD, TAU may have one row for all) and wrenches F
    (``forward_derivatives_row``). Returns 0, or ``SINGULAR_ROW + b`` for the first row b
    whose D is not positive definite (its rows left as they were)."""
    n, N = derivative_shapes(model, Q, QD, TAU, F, out, 3)
    if n < 0:
        return BAD_SHAPE
    w = forward_work(Q, n)
    status = 0
    for b in range(N):
        if not forward_derivatives_row(model, Q, QD, TAU, F, b, False, out[b], w):
            if status == 0:
                status = SINGULAR_ROW + b
    return status


@jit(nogil=True)
def linear_model(model, Q, QD, F, out):
    """``out[b]`` (N, 2n + 2, 3n) the linear model about the state ``(q, qd)`` held by its
    own torque (``qdd = 0``): rows ``0 .. 2n - 1`` are ``[A | B]``, ``A = [[0, I], [dqdd/dq,
    dqdd/dqd]]``, ``B = [[0], [D^-1]]``; row 2n starts with that torque ``tau0`` (the rest,
    and row 2n + 1, zeros). Returns 0, or ``SINGULAR_ROW + b`` as
    ``forward_dynamics_derivatives``."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not rows_fit(QD, N, n) or not rows_fit(F, N, 6):
        return BAD_SHAPE
    if out.shape[0] != N or out.shape[1] != 2 * n + 2 or out.shape[2] != 3 * n:
        return BAD_SHAPE
    w = forward_work(Q, n)
    dx = empty_for(Q, (3, n, n))
    status = 0
    for b in range(N):
        if not forward_derivatives_row(model, Q, QD, QD, F, b, True, dx, w):
            if status == 0:
                status = SINGULAR_ROW + b
            continue
        R = out[b]
        for i in range(2 * n + 2):
            for j in range(3 * n):
                R[i, j] = 0.0
        for i in range(n):
            R[i, n + i] = 1.0
            for j in range(n):
                R[n + i, j] = dx[0, i, j]
                R[n + i, n + j] = dx[1, i, j]
                R[n + i, 2 * n + j] = dx[2, i, j]
            R[2 * n, i] = w.bias[0, i]
    return status


# ------------------------------------------------------------------------------ dJ/dt
@jit(nogil=True)
def jacobian_derivative(model, Q, QD, k, X, axes, out):
    """``out[b] = dJ/dt`` (N, 6, n) of the geometric Jacobian of ``p = T_world_k @ X`` (as
    ``chain.jacobian`` takes k, X and axes) at rows of Q (N, n) moving at QD (N or 1 rows).

    About p (world axes) column i of J is joint i's twist ``S_i``. In coordinates fixed at
    this instant it changes as ``V_{i-1} x S_i`` (``V_{i-1}`` the twist of the link that
    carries joint i); the point p itself moves at ``pdot``, which turns the moment arm of
    every column: ``dJ_i/dt = V_{i-1} x S_i + [omega_i x pdot; 0]``. In a moving frame R
    (``axes`` LOCAL or EE) ``d(R^T J)/dt = R^T (dJ/dt - omega_R x J)``, blockwise."""
    n = joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not rows_fit(QD, N, n) or out.shape[0] != N:
        return BAD_SHAPE
    if out.shape[1] != 6 or out.shape[2] != n:
        return BAD_SHAPE
    k, X_k, fits = target_frame(model, n, k, X)
    if not fits:
        return BAD_SHAPE
    S = np.empty((n, 6))  # row i: joint i's axis and origin, then its twist about p
    for b in range(N):
        r = row(QD, b)
        T_n = joint_axes(model, Q, b, n, S)  # row i: z_prev, o_prev
        T_p = compose(T_n if k == n else frame_of(model, Q, b, k), X_k)  # the point's frame
        p = origin(T_p)
        w_ee, V_p = (0.0, 0.0, 0.0), ZERO6  # the end effector's spin, p's link's twist
        for i in range(n):
            S_i = joint_twist(vec3(S, i, 0), vec3(S, i, 3), p, is_prismatic(model, i))
            put(S, i, 0, S_i)
            w_ee = add(w_ee, angular(axpy6(QD[r, i], S_i, ZERO6)))
            if i < k:
                V_p = axpy6(QD[r, i], S_i, V_p)
        p_dot = linear(V_p)
        if axes == EE:
            T_R, w_R = compose(T_n, tool(model)), w_ee
        else:
            T_R, w_R = T_p, angular(V_p)
        V = ZERO6
        for i in range(n):
            dJ, J_i = ZERO6, ZERO6
            if i < k:
                J_i = vec6(S, i)
                dJ = add6(motion_cross(V, J_i), six(cross(angular(J_i), p_dot), (0.0, 0.0, 0.0)))
                V = axpy6(QD[r, i], J_i, V)
            v, w = linear(dJ), angular(dJ)
            if axes != WORLD:
                v = rotate_back(T_R, sub(v, cross(w_R, linear(J_i))))
                w = rotate_back(T_R, sub(w, cross(w_R, angular(J_i))))
            out[b, 0, i], out[b, 1, i], out[b, 2, i] = v[0], v[1], v[2]
            out[b, 3, i], out[b, 4, i], out[b, 5, i] = w[0], w[1], w[2]
    return 0


# ------------------------------------------------- batches: LANES configurations at a time
@jit(nogil=True)
def inverse_dynamics_derivatives_blocks(model, Q, QD, QDD, F, out):
    """``inverse_dynamics_derivatives`` for a batch, ``LANES`` configurations at a time in
    vector registers (armkit._kernels.lanes: the same steps, a lane the bits of its
    configuration); the rows after the last full block go to the one-at-a-time kernel."""
    n, N = derivative_shapes(model, Q, QD, QDD, F, out, 2)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    W = empty_for(q_lanes, (n, _WIDTH))
    rows = np.empty((2, 1, n, LANES))  # qd and qdd of a block, and its wrenches f
    qd, qdd, f = rows[0], rows[1], np.empty((1, 6, LANES))
    qd_l, qdd_l, f_l = lane_array(qd), lane_array(qdd), lane_array(f)
    D = np.empty((1, 2, n, n, LANES))
    D_l = lane_array(D)
    flat, D_flat = out.reshape((N, 2 * n, n)), D.reshape((1, 2 * n, n, LANES))
    first = np.int64(0)
    full = N - N % LANES
    for b in range(0, full, LANES):
        gather(Q, b, q)
        gather(QD, b, qd)
        gather(QDD, b, qdd)
        gather(F, b, f)
        inverse_derivatives_row(model, q_lanes, qd_l, qdd_l, f_l, first, S, M, frames, W,
                                D_l[0, 0], D_l[0, 1])  # fmt: skip
        scatter_matrices(D_flat, b, flat)
    return inverse_dynamics_derivatives(
        model, Q[full:], rows_from(QD, full), rows_from(QDD, full), rows_from(F, full), out[full:]
    )


@jit(nogil=True)
def forward_dynamics_derivatives_blocks(model, Q, QD, TAU, F, out):
    """``forward_dynamics_derivatives`` for a batch, as
    ``inverse_dynamics_derivatives_blocks``; a block in which some D is not positive
    definite, and the rows after the last block, go to the one-at-a-time kernel (which says
    which row)."""
    n, N = derivative_shapes(model, Q, QD, TAU, F, out, 3)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    w = forward_work(q_lanes, n)
    rows = np.empty((2, 1, n, LANES))  # qd and tau of a block, and its wrenches f
    qd, tau, f = rows[0], rows[1], np.empty((1, 6, LANES))
    qd_l, tau_l, f_l = lane_array(qd), lane_array(tau), lane_array(f)
    D = np.empty((1, 3, n, n, LANES))
    D_l = lane_array(D)
    flat, D_flat = out.reshape((N, 3 * n, n)), D.reshape((1, 3 * n, n, LANES))
    first = np.int64(0)
    full = N - N % LANES
    status = 0
    for b in range(0, N, LANES):
        if b < full:
            gather(Q, b, q)
            gather(QD, b, qd)
            gather(TAU, b, tau)
            gather(F, b, f)
            if forward_derivatives_row(model, q_lanes, qd_l, tau_l, f_l, first, False, D_l[0], w):
                scatter_matrices(D_flat, b, flat)
                continue
        hi = min(b + LANES, N)
        one = forward_dynamics_derivatives(
            model, Q[b:hi], rows_from(QD, b)[: hi - b], rows_from(TAU, b)[: hi - b],
            rows_from(F, b)[: hi - b], out[b:hi],
        )  # fmt: skip
        if one > 0 and status == 0:  # 1 + the row in the block
            status = b + one
    return status


# ------------------------------------------------------------- one configuration, from C
@entry("inverse_dynamics_derivatives", inputs=(N, N, N), out=(2, N, N))
def one_inverse_dynamics_derivatives(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    Q, QD, QDD = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    ok = n >= 1 and oc == 2 * n * n
    out = rows(o, orr if ok else 0, oc).reshape((orr if ok else 0, 2, max(n, 0), max(n, 0)))
    F = np.zeros((1, 6))
    return inverse_dynamics_derivatives(packed(m, mr, mc), Q, QD, QDD, F, out)


@entry("forward_dynamics_derivatives", inputs=(N, N, N), out=(3, N, N))
def one_forward_dynamics_derivatives(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    Q, QD, TAU = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    ok = n >= 1 and oc == 3 * n * n
    out = rows(o, orr if ok else 0, oc).reshape((orr if ok else 0, 3, max(n, 0), max(n, 0)))
    F = np.zeros((1, 6))
    return forward_dynamics_derivatives(packed(m, mr, mc), Q, QD, TAU, F, out)


@entry("linear_model", inputs=(N, N), out=(2, N1, 3, N))
def one_linear_model(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    ok = n >= 1 and oc == 6 * n * (n + 1)
    k = max(n, 0)
    out = rows(o, orr if ok else 0, oc).reshape((orr if ok else 0, 2 * k + 2, 3 * k))
    F = np.zeros((1, 6))
    return linear_model(packed(m, mr, mc), rows(a, ar, ac), rows(b, br, bc), F, out)


@entry("jacobian_derivative", inputs=(N, N), out=(6, N))
def one_jacobian_derivative(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    model = packed(m, mr, mc)
    n = joints(model)
    ok = n >= 1 and oc == 6 * n
    out = rows(o, orr if ok else 0, oc).reshape((orr if ok else 0, 6, max(n, 0)))
    Q = rows(a, ar, ac)  # (also passed as the point, which END_EFFECTOR does not read)
    QD, k, axes = rows(b, br, bc), np.int64(END_EFFECTOR), np.int64(WORLD)
    return jacobian_derivative(model, Q, QD, k, Q, axes, out)
