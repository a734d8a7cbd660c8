"""Compiled dynamics (notes §5): ``D(q) qdd + C(q, qd) qd + g(q) = tau``, for a batch of
configurations.

Everything is written in world axes with the notes' spatial vectors, a twist ``[v; omega]``
and a wrench ``[f; n]``, all taken **about one reference point P**, the origin of frame {n}
(armkit._kernels.spatial). Then nothing is carried from frame to frame:

- ``S_i``, the twist of everything beyond joint i when joint i alone moves at unit speed:
  the notes' §3 Jacobian column for the point P, ``[z_prev x (P - o_prev); z_prev]``
  (revolute) or ``[z_prev; 0]`` (prismatic).
- ``V_i = S_1 qd_1 + ... + S_i qd_i``, the twist of link i, so link i's Jacobian (about P) is
  ``J_i = [S_1 ... S_i 0 ... 0]``.
- ``M_i``, link i's spatial inertia about P (``spatial_inertia``); ``K = 1/2 sum V_i^T M_i V_i``.
- ``D = sum_i J_i^T M_i J_i``, the notes' Lagrangian sum with every Jacobian taken at one
  point; its entries are ``D_kj = S_k^T Ic_j S_j`` (k <= j) with the composite inertia
  ``Ic_j = M_j + ... + M_n`` (``mass_matrix``: the composite-rigid-body algorithm).
- Newton-Euler (``inverse_dynamics``) is §4.2's balance joint by joint, with each link's
  weight joined by its inertial force: link i needs ``F_i = M_i A_i + V_i x* (M_i V_i)``,
  joint i carries ``F_i + ... + F_n`` (and the end-effector wrench) and gives ``S_i^T`` of it.
  Gravity enters as an upward acceleration of the base, ``A_0 = [-g; 0]``.
- ``C = sum_i J_i^T (M_i dJ_i/dt + B_i J_i)`` with ``B_i X = 1/2 (V_i x* (M_i X) - M_i (V_i x X)
  + X x* (M_i V_i))``: the one factorisation whose entries are ``C_kj = sum_i c_ijk qd_i``
  with the Christoffel symbols (``coriolis_matrix``; Echeandia and Wensing, 2021). Column j
  of ``dJ_i/dt`` is ``V_j x S_j``.

A joint's armature ``I_a`` adds ``I_a qdd_j`` (it is on the diagonal of D) and its friction
``viscous qd_j + coulomb sign(qd_j)`` to the torque it must give. The external wrench ``[f;
n]`` is about the end-effector point, world axes, the one the robot **exerts on** its
environment (as in statics): it adds ``J^T [f; n]`` to tau.
"""

from __future__ import annotations

import numpy as np

from .._boundary import BAD_SHAPE, SINGULAR_ROW
from .._packed import ARMATURE, COM, COULOMB, GRAVITY, INERTIA, MASS, VISCOUS
from .chain import (
    base,
    dynamic_joints,
    enter_joint,
    is_prismatic,
    leave_joint,
    row,
    rows_fit,
    tool,
)
from .compile import jit
from .entry import N, cubes, entry, matrices, packed, rows
from .lanes import (
    LANES,
    empty_for,
    gather,
    lane_array,
    scatter_matrices,
    scatter_rows,
    sign,
    zeros_for,
)
from .linalg import cholesky, cholesky_solve
from .spatial import (
    add,
    add6,
    add_inertia,
    apply,
    axpy6,
    compose,
    cross,
    dot,
    dot6,
    force_cross,
    inertia_row,
    inertia_times,
    joint_twist,
    motion_cross,
    origin,
    put,
    rotate_back,
    scale,
    six,
    spatial_inertia,
    sub,
    transform,
    vec3,
    vec6,
    z_axis,
)

ZERO6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


# ------------------------------------------------------------------ the pass along the chain
@jit(inline="always")
def scratch(X, n):
    """``(S, M, frames)``: room for n joint twists (6 numbers), link inertias (10) and link
    frames (12) for a step on the rows X, in one allocation (what a single call pays for;
    ``scratch_apart`` for a long loop)."""
    work = empty_for(X, (3, n, 12))
    return work[0], work[1], work[2]


@jit
def chain_at_point(model, Q, b, S, M, frames):
    """Walk the chain at the configuration ``Q[b]`` and take every joint's twist ``S[i]``
    (n, 6) and every link's spatial inertia ``M[i]`` (n, 10) about P, the origin of frame
    {n}; ``frames`` (n, 12) is scratch for the link frames. Returns ``(T_world_n, P)``."""
    n = S.shape[0]
    T = base(model)
    for i in range(n):
        T = enter_joint(T, model, i)
        put(S, i, 0, z_axis(T))  # z_prev, o_prev: joint i+1's axis and origin, for now
        put(S, i, 3, origin(T))
        T = leave_joint(T, model, i, Q[b, i])
        put(frames, i, 0, T)  # frame {i+1}
    P = origin(T)
    for i in range(n):
        z_prev, o_prev = vec3(S, i, 0), vec3(S, i, 3)
        put(S, i, 0, joint_twist(z_prev, o_prev, P, is_prismatic(model, i)))
        j = 1 + i  # the joint's row of the packed robot
        c_local, I_local = vec3(model, j, COM), vec6(model, j, INERTIA)
        put(M, i, 0, spatial_inertia(transform(frames, i, 0), model[j, MASS], c_local, I_local, P))
    return T, P


@jit(inline="always")
def joint_friction(model, i, qd):
    """``viscous qd + coulomb sign(qd)`` of joint i+1 (``sign(0) = 0``: Coulomb friction holds
    nothing at rest)."""
    return model[1 + i, VISCOUS] * qd + model[1 + i, COULOMB] * sign(qd)


@jit
def ee_wrench_at(model, T_n, F, P):
    """The end-effector wrench ``F = [f; n]`` (about the end-effector point) about P:
    ``[f; n + (p_ee - P) x f]``."""
    p_ee = origin(compose(T_n, tool(model)))
    f, n = (F[0], F[1], F[2]), (F[3], F[4], F[5])
    return six(f, add(n, cross(sub(p_ee, P), f)))


@jit(inline="always")
def torque_shapes(model, Q, QD, X, F, out):
    """``(n, N)`` when rows Q (N, n), QD and X (N or 1 rows of n), wrenches F (N or 1, 6)
    and ``out`` (N, n) fit the robot (inverse and forward dynamics); n is -1 otherwise."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not (rows_fit(QD, N, n) and rows_fit(X, N, n)):
        return -1, N
    if not rows_fit(F, N, 6) or out.shape[0] != N or out.shape[1] != n:
        return -1, N
    return n, N


@jit(inline="always")
def matrix_shapes(model, Q, QD, out):
    """``(n, N)`` when rows Q (N, n), QD (N or 1 rows of n) and ``out`` (N, n, n) fit the
    robot (the mass and Coriolis matrices); n is -1 otherwise."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not rows_fit(QD, N, n):
        return -1, N
    if out.shape[0] != N or out.shape[1] != n or out.shape[2] != n:
        return -1, N
    return n, N


# ------------------------------------------------------------------ inverse dynamics (RNEA)
@jit(inline="always")
def link_wrenches(model, QD, QDD, b, S, M, wrenches):
    """The outward pass of Newton-Euler at row b of QD, QDD: each link's twist ``V_i =
    V_{i-1} + S_i qd_i``, its acceleration ``A_i = A_{i-1} + S_i qdd_i + (V_i x S_i) qd_i``
    (gravity as the base's upward acceleration ``A_0 = [-g; 0]``), and the wrench it needs,
    ``F_i = M_i A_i + V_i x* (M_i V_i)``, into ``wrenches[i]`` (n, 6); S and M as
    ``chain_at_point`` makes them."""
    qd, qdd = row(QD, b), row(QDD, b)
    V, A = ZERO6, base_acceleration(model)
    for i in range(S.shape[0]):
        V, A = outward_step(V, A, vec6(S, i), QD[qd, i], QDD[qdd, i])
        put(wrenches, i, 0, link_wrench(inertia_row(M, i), V, A))


@jit(inline="always")
def base_acceleration(model):
    """``A_0 = [-g; 0]``: gravity as an upward acceleration of the base."""
    return six(scale(-1.0, vec3(model, 0, GRAVITY)), (0.0, 0.0, 0.0))


@jit(inline="always")
def outward_step(V, A, S_i, qd_i, qdd_i):
    """``(V_i, A_i)`` from the previous link's ``(V, A)``: ``V_i = V + S_i qd_i``, ``A_i = A
    + S_i qdd_i + (V_i x S_i) qd_i``."""
    V = axpy6(qd_i, S_i, V)
    return V, axpy6(qdd_i, S_i, axpy6(qd_i, motion_cross(V, S_i), A))


@jit(inline="always")
def link_wrench(M_i, V, A):
    """``F_i = M_i A_i + V_i x* (M_i V_i)``: the wrench link i needs to move as it does."""
    return add6(inertia_times(M_i, A), force_cross(V, inertia_times(M_i, V)))


@jit(inline="always")
def joint_loads(model, QD, QDD, b, S, wrenches, Fc, tau, t):
    """The inward pass: joint i+1 carries links i+1..n and ``Fc``, the wrench beyond the
    last link, so ``tau[t, i] = S_i^T (Fc + F_{i+1} + ... + F_n)`` (wrenches[i] is link
    i+1's), plus its armature's ``I_a qdd`` and its friction."""
    qd, qdd = row(QD, b), row(QDD, b)
    for i in range(S.shape[0] - 1, -1, -1):
        Fc = add6(Fc, vec6(wrenches, i))
        tau[t, i] = (
            dot6(vec6(S, i), Fc)
            + model[1 + i, ARMATURE] * QDD[qdd, i]
            + joint_friction(model, i, QD[qd, i])
        )


@jit
def newton_euler(model, Q, QD, QDD, F, b, tau, t, S, M, frames):
    """``tau[t] = D qdd + C qd + g + friction + J^T F`` at row b of Q, QD, QDD, F (see the
    module docstring): the walk (``chain_at_point``), the outward pass (``link_wrenches``)
    and the inward one (``joint_loads``); QDD may be zeros (the bias of forward dynamics).
    Leaves S and M as ``chain_at_point`` makes them, and returns P, the point they are
    taken about."""
    T_n, P = chain_at_point(model, Q, b, S, M, frames)
    wrenches = frames  # row i: F_i, once the link frames are no longer needed
    link_wrenches(model, QD, QDD, b, S, M, wrenches)
    Fc = ee_wrench_at(model, T_n, F[row(F, b)], P)  # what the last link passes on
    joint_loads(model, QD, QDD, b, S, wrenches, Fc, tau, t)
    return P


@jit(nogil=True)
def inverse_dynamics(model, Q, QD, QDD, F, out):
    """``out[b] = tau`` for rows of Q, QD, QDD (N, n) and end-effector wrenches F (N or 1, 6);
    QD, QDD may have one row for all."""
    n, N = torque_shapes(model, Q, QD, QDD, F, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    for b in range(N):
        newton_euler(model, Q, QD, QDD, F, b, out, b, S, M, frames)
    return 0


# --------------------------------------------------------------------- mass matrix (CRBA)
@jit
def composite_inertia(model, S, M, D, b):
    """``D[b, k, j] = D[b, j, k] = S_k^T Ic_j S_j`` (k <= j), with the composite inertia
    ``Ic_j = M_j + ... + M_n``, armature on the diagonal."""
    n = S.shape[0]
    Ic = inertia_row(M, n - 1)
    for j in range(n - 1, -1, -1):
        if j < n - 1:
            Ic = add_inertia(inertia_row(M, j), Ic)
        F_j = inertia_times(Ic, vec6(S, j))  # the wrench that moves links j..n along S_j
        D[b, j, j] = dot6(vec6(S, j), F_j) + model[1 + j, ARMATURE]
        for k in range(j):
            D[b, k, j] = dot6(vec6(S, k), F_j)
            D[b, j, k] = D[b, k, j]


@jit(nogil=True)
def mass_matrix(model, Q, out):
    """``out[b] = D(q)`` (N, n, n) for the rows of Q."""
    n, N = matrix_shapes(model, Q, Q, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    for b in range(N):
        chain_at_point(model, Q, b, S, M, frames)
        composite_inertia(model, S, M, out, b)
    return 0


# -------------------------------------------------------------------- forward dynamics
@jit(inline="always")
def forward_row(model, Q, QD, TAU, F, b, out, S, M, frames, D, L, zero, bias, rhs):
    """``out[b] = qdd = D^-1 (tau - C qd - g - friction - J^T F)`` at row b: the bias by
    Newton-Euler with ``qdd = 0`` (``zero``, a row of zeros), D from the same walk by
    composite inertias (``D``: a batch of one), then a Cholesky solve (``L`` its factor,
    ``bias`` a row, ``rhs`` n numbers: scratch). Returns ``(solved, P)``: False, and
    ``out[b]`` left as it was, when D is not positive definite; P is the point the walk's S
    and M are about (``walk_energies`` takes them)."""
    n = S.shape[0]
    first = np.int64(0)  # (not the literal 0: numba would compile the callees again)
    P = newton_euler(model, Q, QD, zero, F, b, bias, first, S, M, frames)
    composite_inertia(model, S, M, D, first)
    if not cholesky(D[0], n, L):
        return False, P
    t = row(TAU, b)
    for i in range(n):
        rhs[i] = TAU[t, i] - bias[0, i]
    cholesky_solve(L, n, rhs, out[b])
    return True, P


@jit(inline="always")
def forward_scratch(X, n):
    """``(D, L, zero, bias, rhs)`` for ``forward_row`` on the rows X."""
    mats = empty_for(X, (2, 1, n, n))  # D (a batch of one) and its Cholesky factor
    vecs = zeros_for(X, (3, 1, n))  # qdd = 0, the bias (rows of one), the right side
    return mats[0], mats[1, 0], vecs[0], vecs[1], vecs[2, 0]


@jit(nogil=True)
def forward_dynamics(model, Q, QD, TAU, F, out):
    """``out[b] = qdd`` (``forward_row``) for rows of Q, QD, TAU (N, n) and end-effector
    wrenches F (N or 1, 6): 0, or ``SINGULAR_ROW + b`` for the first row b whose D is not
    positive definite (its ``out[b]`` left as it was)."""
    n, N = torque_shapes(model, Q, QD, TAU, F, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    D, L, zero, bias, rhs = forward_scratch(Q, n)
    status = 0
    for b in range(N):
        solved, _ = forward_row(model, Q, QD, TAU, F, b, out, S, M, frames, D, L, zero, bias, rhs)
        if not solved and status == 0:
            status = SINGULAR_ROW + b
    return status


# ----------------------------------------------------------------- Coriolis and Christoffel
@jit
def coriolis_term(M, V, h, S, dS):
    """``M dS + B S`` of one link for one joint's twist S and its rate dS, with the link's
    factor ``B X = 1/2 (V x* (M X) - M (V x X) + X x* h)`` (``h = M V``: ``B + B^T = dM/dt``
    and ``B V = V x* h``), as ``M (dS - 1/2 V x S) + 1/2 (V x* (M S) + S x* h)``: two
    products with M instead of three."""
    moved = inertia_times(M, axpy6(-0.5, motion_cross(V, S), dS))
    crossed = add6(force_cross(V, inertia_times(M, S)), force_cross(S, h))
    return axpy6(0.5, crossed, moved)


@jit
def coriolis_at(S, M, QD, r, C, c, V, h):
    """``C[c] = C(q, qd)`` with ``qd = QD[r]``, from the joint twists S and link inertias M of
    one configuration: ``C_kj = S_k^T W_j(max(k, j))``, ``W_j(m) = sum_{l >= m} (M_l dS_j +
    B_l S_j)`` (``coriolis_term``), where ``dS_j = V_j x S_j`` is the rate of joint j's
    twist and ``B_l`` link l's factor. ``V`` and ``h`` (n, 6) are scratch: the links' twists
    and momenta ``M_l V_l``."""
    n = S.shape[0]
    V_l = ZERO6
    for l in range(n):
        V_l = axpy6(QD[r, l], vec6(S, l), V_l)
        put(V, l, 0, V_l)
        put(h, l, 0, inertia_times(inertia_row(M, l), V_l))
    for j in range(n):
        S_j = vec6(S, j)
        dS_j = motion_cross(vec6(V, j), S_j)
        W = ZERO6
        for l in range(n - 1, j - 1, -1):
            W = add6(W, coriolis_term(inertia_row(M, l), vec6(V, l), vec6(h, l), S_j, dS_j))
            if l > j:
                C[c, l, j] = dot6(vec6(S, l), W)
        for k in range(j + 1):
            C[c, k, j] = dot6(vec6(S, k), W)


@jit(nogil=True)
def coriolis_matrix(model, Q, QD, out):
    """``out[b] = C(q, qd)`` (N, n, n); QD may have one row for all."""
    n, N = matrix_shapes(model, Q, QD, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    twists = empty_for(Q, (2, n, 6))  # each link's twist and momentum, in one allocation
    V, h = twists[0], twists[1]
    for b in range(N):
        chain_at_point(model, Q, b, S, M, frames)
        coriolis_at(S, M, QD, row(QD, b), out, b, V, h)
    return 0


@jit(nogil=True)
def christoffel(model, Q, out):
    """``out[b, i, j, k] = c_ijk(q)`` (N, n, n, n): C is linear in qd, ``C_kj = sum_i c_ijk
    qd_i``, so ``c_ijk`` is entry (k, j) of ``C(q, e_i)`` (averaged with entry (k, i) of
    ``C(q, e_j)``, its equal, so that the symbols are symmetric in i and j to the bit)."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != n:
        return BAD_SHAPE
    if out.shape[2] != n or out.shape[3] != n:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    twists = np.empty((2, n, 6))  # each link's twist and momentum
    V, h = twists[0], twists[1]
    CE = np.zeros((n + 1, n, n))  # C(q, e_i) for every i, then the unit vectors e_i
    C, E = CE[:n], CE[n]
    for i in range(n):
        E[i, i] = 1.0
    for b in range(N):
        chain_at_point(model, Q, b, S, M, frames)
        for i in range(n):
            coriolis_at(S, M, E, i, C, i, V, h)  # C[i] = C(q, e_i)
        for i in range(n):  # symmetric in i and j, exactly (C[i] gives it to rounding)
            for j in range(n):
                for k in range(n):
                    out[b, i, j, k] = 0.5 * (C[i, k, j] + C[j, k, i])
    return 0


# ---------------------------------------------------------------------------- energies
@jit(nogil=True)
def kinetic_energy(model, Q, QD, out):
    """``out[b, 0] = K = 1/2 sum_i (m_i |v_ci|^2 + omega_i^T I_i omega_i) + 1/2 sum_j
    armature_j qd_j^2`` (``v_ci`` the velocity of link i's centre of mass, ``omega_i`` its
    angular velocity in frame {i}'s axes, where ``I_i`` is given); QD may have one row."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not rows_fit(QD, N, n) or out.shape[0] != N:
        return BAD_SHAPE
    if out.shape[1] != 1:
        return BAD_SHAPE
    for b in range(N):
        r = row(QD, b)
        T = base(model)
        V = ZERO6  # link twists about the world origin
        K = 0.0
        for i in range(n):
            j = 1 + i
            T = enter_joint(T, model, i)
            S_i = joint_twist(z_axis(T), origin(T), (0.0, 0.0, 0.0), is_prismatic(model, i))
            V = axpy6(QD[r, i], S_i, V)
            T = leave_joint(T, model, i, Q[b, i])
            c = apply(T, vec3(model, j, COM))  # the world centre of mass
            w = (V[3], V[4], V[5])
            v_c = add((V[0], V[1], V[2]), cross(w, c))  # V is about the world origin
            K += 0.5 * (model[j, MASS] * dot(v_c, v_c) + quadratic(model, j, rotate_back(T, w)))
            K += 0.5 * model[j, ARMATURE] * QD[r, i] * QD[r, i]
        out[b, 0] = K
    return 0


@jit(inline="always")
def walk_energies(model, QD, b, D, M, P):
    """``(K, P)`` at row b of QD from a walk's mass matrix ``D`` (a batch of one) and link
    inertias ``M`` about the point P (``forward_row``'s): ``K = 1/2 qd^T D qd`` (the
    armature is in D's diagonal) and ``P = -g^T sum_i m_i c_i = -g^T (m P + sum_i h_i)``,
    with ``h_i = m_i (c_i - P)`` the first moments in M and m the arm's mass. The same
    numbers as ``kinetic_energy`` and ``potential_energy`` up to rounding."""
    n = M.shape[0]
    r = row(QD, b)
    K = 0.0
    for i in range(n):
        Dqd = 0.0
        for j in range(n):
            Dqd += D[0, i, j] * QD[r, j]
        K += QD[r, i] * Dqd
    return 0.5 * K, walk_potential(model, M, P)


@jit(inline="always")
def walk_potential(model, M, P):
    """``P = -g^T sum_i m_i c_i = -g^T (m P + sum_i h_i)`` from a walk's link inertias M about
    the point P (``walk_energies``)."""
    m, hx, hy, hz = 0.0, 0.0, 0.0, 0.0
    for i in range(M.shape[0]):
        m += M[i, 0]
        hx += M[i, 1]
        hy += M[i, 2]
        hz += M[i, 3]
    g = vec3(model, 0, GRAVITY)
    return -(g[0] * (m * P[0] + hx) + g[1] * (m * P[1] + hy) + g[2] * (m * P[2] + hz))


@jit
def quadratic(model, j, w):
    """``w^T I w`` for link j's inertia tensor I (about its centre of mass, its frame's
    axes)."""
    xx, yy, zz, xy, xz, yz = vec6(model, j, INERTIA)
    return (
        xx * w[0] * w[0] + yy * w[1] * w[1] + zz * w[2] * w[2]
        + 2.0 * (xy * w[0] * w[1] + xz * w[0] * w[2] + yz * w[1] * w[2])
    )  # fmt: skip


@jit(nogil=True)
def potential_energy(model, Q, out):
    """``out[b, 0] = P(q) = -sum_i m_i g^T c_i`` (``c_i`` link i's world centre of mass)."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != 1:
        return BAD_SHAPE
    g = vec3(model, 0, GRAVITY)
    for b in range(N):
        T = base(model)
        P = 0.0
        for i in range(n):
            T = leave_joint(enter_joint(T, model, i), model, i, Q[b, i])
            P -= model[1 + i, MASS] * dot(g, apply(T, vec3(model, 1 + i, COM)))
        out[b, 0] = P
    return 0


# ------------------------------------------------- batches: LANES configurations at a time
# The batch kernels run the steps above on blocks of LANES configurations, each number a
# vector of LANES lanes (armkit._kernels.lanes): the same code, so a lane gets the bits
# the one-configuration kernel gets. The rows after the last full block go to the
# one-at-a-time kernel. Measured 3-4.5x it on one thread (docs/dev/performance.md).
@jit(inline="always")
def rows_from(X, b):
    """Rows b.. of X, or X itself when it has one row for all."""
    return X if X.shape[0] == 1 else X[b:]


@jit(inline="always")
def scratch_apart(X, n):
    """``scratch(X, n)`` in three allocations: the steps run faster when LLVM can see that
    S, M and the frames do not overlap (a batch in lanes, a simulation: they allocate them
    once, where a single call would pay for each)."""
    return empty_for(X, (n, 6)), empty_for(X, (n, 10)), empty_for(X, (n, 12))


@jit(inline="always")
def block(n):
    """A block's joint values: the array ``gather`` fills, and it as a LaneArray."""
    q = np.empty((1, n, LANES))
    return q, lane_array(q)


@jit(nogil=True)
def mass_matrix_blocks(model, Q, out):
    """``mass_matrix`` for a batch."""
    n, N = matrix_shapes(model, Q, Q, out)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    D = np.empty((1, n, n, LANES))
    D_lanes, first = lane_array(D), np.int64(0)
    full = N - N % LANES
    for b in range(0, full, LANES):
        gather(Q, b, q)
        chain_at_point(model, q_lanes, first, S, M, frames)
        composite_inertia(model, S, M, D_lanes, first)
        scatter_matrices(D, b, out)
    return mass_matrix(model, Q[full:], out[full:])


@jit(nogil=True)
def inverse_dynamics_blocks(model, Q, QD, QDD, F, out):
    """``inverse_dynamics`` for a batch."""
    n, N = torque_shapes(model, Q, QD, QDD, F, out)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    rows = np.empty((3, 1, n, LANES))  # qd, qdd and tau of a block, and its wrenches f
    qd, qdd, tau, f = rows[0], rows[1], rows[2], np.empty((1, 6, LANES))
    qd_l, qdd_l, f_l, tau_l = lane_array(qd), lane_array(qdd), lane_array(f), lane_array(tau)
    first = np.int64(0)
    full = N - N % LANES
    for b in range(0, full, LANES):
        gather(Q, b, q)
        gather(QD, b, qd)
        gather(QDD, b, qdd)
        gather(F, b, f)
        newton_euler(model, q_lanes, qd_l, qdd_l, f_l, first, tau_l, first, S, M, frames)
        scatter_rows(tau, b, out)
    return inverse_dynamics(
        model, Q[full:], rows_from(QD, full), rows_from(QDD, full), rows_from(F, full), out[full:]
    )


@jit(nogil=True)
def forward_dynamics_blocks(model, Q, QD, TAU, F, out):
    """``forward_dynamics`` for a batch; a block in which some D is not positive definite,
    and the rows after the last block, go to the one-at-a-time kernel (which says which
    row)."""
    n, N = torque_shapes(model, Q, QD, TAU, F, out)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    rows = np.empty((3, 1, n, LANES))  # qd, tau and qdd of a block
    qd, tau, qdd, f = rows[0], rows[1], rows[2], np.empty((1, 6, LANES))
    D_l, L_l, zero_l, bias_l, rhs_l = forward_scratch(q_lanes, n)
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
            if forward_row(model, q_lanes, qd_l, tau_l, f_l, first, qdd_l, S, M, frames,
                           D_l, L_l, zero_l, bias_l, rhs_l)[0]:  # fmt: skip
                scatter_rows(qdd, b, out)
                continue
        hi = min(b + LANES, N)
        one = forward_dynamics(
            model, Q[b:hi], rows_from(QD, b)[: hi - b], rows_from(TAU, b)[: hi - b],
            rows_from(F, b)[: hi - b], out[b:hi],
        )  # fmt: skip
        if one > 0 and status == 0:  # 1 + the row in the block
            status = b + one
    return status


@jit(nogil=True)
def coriolis_matrix_blocks(model, Q, QD, out):
    """``coriolis_matrix`` for a batch."""
    n, N = matrix_shapes(model, Q, QD, out)
    if n < 0:
        return BAD_SHAPE
    q, q_lanes = block(n)
    S, M, frames = scratch_apart(q_lanes, n)
    qd = np.empty((1, n, LANES))
    C = np.empty((1, n, n, LANES))
    twists = empty_for(q_lanes, (2, n, 6))
    qd_l, C_l = lane_array(qd), lane_array(C)
    V_l, h_l = twists[0], twists[1]
    first = np.int64(0)
    full = N - N % LANES
    for b in range(0, full, LANES):
        gather(Q, b, q)
        gather(QD, b, qd)
        chain_at_point(model, q_lanes, first, S, M, frames)
        coriolis_at(S, M, qd_l, first, C_l, first, V_l, h_l)
        scatter_matrices(C, b, out)
    return coriolis_matrix(model, Q[full:], rows_from(QD, full), out[full:])


# ------------------------------------------------------------- one configuration, from C
@entry("mass_matrix", inputs=(N,), out=(N, N))
def one_mass_matrix(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    D = matrices(o, orr, oc, mr - 1, mr - 1)
    return mass_matrix(packed(m, mr, mc), rows(a, ar, ac), D)


@entry("christoffel", inputs=(N,), out=(N, N, N))
def one_christoffel(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return christoffel(packed(m, mr, mc), rows(a, ar, ac), cubes(o, orr, oc, mr - 1))


@entry("coriolis_matrix", inputs=(N, N), out=(N, N))
def one_coriolis_matrix(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    C = matrices(o, orr, oc, mr - 1, mr - 1)
    return coriolis_matrix(packed(m, mr, mc), rows(a, ar, ac), rows(b, br, bc), C)


@entry("inverse_dynamics", inputs=(N, N, N), out=(N,))
def one_inverse_dynamics(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    Q, QD, QDD = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    F = np.zeros((1, 6))
    return inverse_dynamics(packed(m, mr, mc), Q, QD, QDD, F, rows(o, orr, oc))


@entry("forward_dynamics", inputs=(N, N, N), out=(N,))
def one_forward_dynamics(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    """An arm's forward dynamics, one configuration (a long chain's single call is
    ``aba.one_forward_dynamics``: the API chooses by n)."""
    Q, QD, TAU = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    F = np.zeros((1, 6))
    return forward_dynamics(packed(m, mr, mc), Q, QD, TAU, F, rows(o, orr, oc))


@entry("kinetic_energy", inputs=(N, N), out=())
def one_kinetic_energy(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return kinetic_energy(packed(m, mr, mc), rows(a, ar, ac), rows(b, br, bc), rows(o, orr, oc))


@entry("potential_energy", inputs=(N,), out=())
def one_potential_energy(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return potential_energy(packed(m, mr, mc), rows(a, ar, ac), rows(o, orr, oc))
