"""Compiled dynamics: ``D(q) qdd + C(q, qd) qd + g(q) = tau`` (notes §5), numerically.

Everything here is written in world axes, with the spatial vectors of the notes: a twist
``[v; omega]`` and a wrench ``[f; n]``, both taken **at one reference point P**, "the
origin" below. Then nothing has to be carried from frame to frame, and the pieces are the
notes' own. (P is the origin of frame {n}, from the same pass over the chain
(``walk``): positions are measured from it. At the world origin a light wrist link,
1e-5 kg m^2 about its centre of mass but m |c|^2 about a point a metre away, would keep
only a few digits of its own inertia, and none 100 m away.)

- ``S_i``, the velocity of everything beyond joint i when joint i alone moves at unit
  speed, taken at P: the §3 Jacobian column with the point ``p = P``,
  ``S_i = [z_prev x (0 - o_prev); z_prev]`` (revolute) or ``[z_prev; 0]`` (prismatic).
- ``V_i = S_1 qd_1 + ... + S_i qd_i``, the twist of link i; so link i's Jacobian at the
  origin is ``J_i = [S_1 ... S_i 0 ... 0]``.
- The spatial inertia of link i about P, kept as 10 numbers
  ``(m, h, I_O) = (m, m c, I_c + m (|c|^2 1 - c c^T))`` (``c`` its centre of mass from P,
  ``I_c = R I R^T``, ``I_O`` stored as xx, yy, zz, xy, xz, yz). It maps a twist to the
  momentum ``[m v - h x omega; h x v + I_O omega]``; the inertias of several links add.
- Kinetic energy ``K = 1/2 sum_i V_i^T I_i V_i``, so ``D = sum_i J_i^T I_i J_i``: the
  Lagrangian form of the notes with every link's Jacobian taken at one point. Since
  ``J_i``'s columns are the ``S_j``, ``D_kj = S_k^T (I_j + ... + I_n) S_j`` for k <= j:
  the composite-rigid-body algorithm (CRBA).
- The recursive Newton-Euler algorithm (RNEA) is §4.2's moment balance joint by joint,
  with each link's weight joined by its inertial force: link i needs the wrench
  ``F_i = I_i A_i + V_i x* (I_i V_i)``; joint i carries ``sum_{j >= i} F_j`` and its torque
  is ``S_i^T`` of that (= ``z^T n`` about ``o_prev``, or ``z^T f``). Gravity enters as an
  upward acceleration of the base, ``A_0 = [-g; 0]``.

Per-joint extras come from ``inertial[i] = [m, c (3), I (6), armature, viscous, coulomb]``:
armature ``I_a`` adds ``I_a qdd_i`` (it is on the diagonal of D); friction adds
``viscous qd_i + coulomb sign(qd_i)`` (``sign(0) = 0``) to the torque the joint must give.
An external wrench ``[f; n]`` about the end-effector point, world axes, is the one the
robot **exerts on** its environment (as in statics): it adds ``J^T [f; n]`` to tau.

A batch of inverse dynamics runs the same steps on blocks of BLOCK configurations at once,
in SIMD lanes (``rnea_block``, below); everything else runs a ``*_into`` kernel row by row.

Kernels return a status: 0 ok; 1 a joint input was not finite (the ``*_batch`` kernels:
1 + the index of the first bad configuration); forward dynamics also returns 2 (batch:
1 + index) when ``D`` is not positive definite.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit, prange

from .chain import (
    DH_MODIFIED,
    DH_STANDARD,
    HAS_POST,
    HAS_PRE,
    PRISMATIC,
    REDUCE_BELOW,
    address,
    cos_sin,
    cos_sin_near,
    dh_leave,
    dh_numbers,
    enter_joint,
    f64_at,
    finite,
    first_bad,
    i64_at,
    joint_move,
    leave_joint,
    mdh_enter,
    mdh_leave,
    mdh_step,
    mdh_turn,
    origin,
    tf,
    tf_mul_t,
    z_axis,
)

NOT_FINITE, SINGULAR, BAD_SHAPE = 1, 2, 3
SCRATCH = 37  # columns of scratch per joint the kernels need at most (coriolis_into), + n
SERIAL_BELOW = 64  # batches smaller than this run on the calling thread

# The fast path for one configuration from Python (``armkit._fast``) calls ``<name>_c``, a
# cfunc on the arrays' data pointers, from a C caller that has checked them; without the C
# extension it calls ``<name>_one`` through numba's dispatcher, compiled for exactly these
# types, so that numba rejects anything else (a list, float32, a read-only or strided array,
# a batch) with a TypeError. Either way the robot comes packed in one array (``pack``), and
# a refused input goes to the API's general path, which validates it and says what is wrong.
V1 = "float64[::1]"
ONE_SIG = f"int64({V1}, {V1}, {V1}, {V1}, {V1})"  # (q, qd, qdd or tau, model, out)
# The signature each ``<name>_one`` is compiled for (by ``armkit._fast.bind``, and only when
# the C caller is missing: with it, the ``<name>_c`` cfuncs are the kernels).
ONE_SIGS = {
    "rnea": ONE_SIG,
    "fd": ONE_SIG,
    "crba": f"int64({V1}, {V1}, float64[:, ::1])",
    "christoffel": f"int64({V1}, {V1}, float64[:, :, ::1])",
    "coriolis": f"int64({V1}, {V1}, {V1}, float64[:, ::1])",
}


def pack(geom, flags, inertial, g):
    """The robot in one float array: ``[geom, inertial, g, flags (int64 bits), no wrench (6
    zeros), scratch (n rows of SCRATCH + n), n]``. The ``*_one`` kernels use the scratch
    instead of allocating their own (two allocations cost ~0.1 us a call); the calls of one
    robot can share it because a kernel holds the GIL while it runs (none is ``nogil``)."""
    n = flags.shape[0]
    return np.concatenate(
        [
            geom.ravel(),
            inertial.ravel(),
            g,
            flags.astype(np.int64).view(np.float64),
            np.zeros(6 + n * (SCRATCH + n)),
            [n],
        ]
    )


@njit(cache=True, inline="always")
def unpack(model):
    """``(geom, flags, inertial, g, no_wrench, scratch)``: views of a packed robot.

    The views are ``carray``s at addresses inside ``model`` (which the caller holds for the
    call): ``reshape`` would cost ~20 ns a view here, a tenth of a kernel's call overhead."""
    n = int(model[model.shape[0] - 1])
    m = 32 * (n + 1)
    geom = carray(f64_at(address(model, 0)), (2 * n + 2, 4, 4))
    inertial = carray(f64_at(address(model, m)), (n, 13))
    m += 13 * n
    g = model[m : m + 3]
    flags = carray(i64_at(address(model, m + 3)), n)
    m += 3 + n
    no_wrench = model[m : m + 6]
    scratch = carray(f64_at(address(model, m + 6)), (n, SCRATCH + n))
    return geom, flags, inertial, g, no_wrench, scratch


@njit(cache=True, inline="always")
def pack_size(n):
    """The length of a packed robot of n joints (``pack``)."""
    return 32 * (n + 1) + 13 * n + 3 + n + 6 + n * (SCRATCH + n) + 1


# ------------------------------------------------------------ 3-vectors and spatial algebra
@njit(cache=True, inline="always")
def cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always")
def dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@njit(cache=True, inline="always")
def row6(A, i):
    return A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4], A[i, 5]


@njit(cache=True, inline="always")
def put6(A, i, x, at=0):
    """``A[i, at:at + 6] = x`` (written out: a tuple indexed by a loop variable would be
    spilled to memory)."""
    A[i, at], A[i, at + 1], A[i, at + 2] = x[0], x[1], x[2]
    A[i, at + 3], A[i, at + 4], A[i, at + 5] = x[3], x[4], x[5]


@njit(cache=True, inline="always")
def put10(A, i, x, at):
    """``A[i, at:at + 10] = x``."""
    A[i, at], A[i, at + 1], A[i, at + 2], A[i, at + 3] = x[0], x[1], x[2], x[3]
    A[i, at + 4], A[i, at + 5], A[i, at + 6] = x[4], x[5], x[6]
    A[i, at + 7], A[i, at + 8], A[i, at + 9] = x[7], x[8], x[9]


@njit(cache=True, inline="always")
def add6(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]


@njit(cache=True, inline="always")
def axpy6(s, a, b):
    """``s a + b``."""
    return (
        s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2],
        s * a[3] + b[3], s * a[4] + b[4], s * a[5] + b[5],
    )  # fmt: skip


@njit(cache=True, inline="always")
def motion_cross(V, X):
    """``V x X`` for twists ``[v; w]``: ``[w x x_v + v x x_w; w x x_w]``."""
    a = cross(V[3], V[4], V[5], X[0], X[1], X[2])
    b = cross(V[0], V[1], V[2], X[3], X[4], X[5])
    c = cross(V[3], V[4], V[5], X[3], X[4], X[5])
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], c[0], c[1], c[2]


@njit(cache=True, inline="always")
def force_cross(V, F):
    """``V x* F`` for a twist ``[v; w]`` and a wrench ``[f; n]``: ``[w x f; w x n + v x f]``."""
    a = cross(V[3], V[4], V[5], F[0], F[1], F[2])
    b = cross(V[3], V[4], V[5], F[3], F[4], F[5])
    c = cross(V[0], V[1], V[2], F[0], F[1], F[2])
    return a[0], a[1], a[2], b[0] + c[0], b[1] + c[1], b[2] + c[2]


@njit(cache=True, inline="always")
def twist(z, o, prismatic):
    """``S_i`` for joint i's axis ``z`` through ``o`` (``z_prev``, ``o_prev`` taken from the
    reference point): the §3 column at the reference point, ``[z x (0 - o); z]`` or
    ``[z; 0]``."""
    if prismatic:
        return z[0], z[1], z[2], 0.0, 0.0, 0.0
    v = cross(z[0], z[1], z[2], -o[0], -o[1], -o[2])  # z_prev x (P - o_prev), P = 0
    return v[0], v[1], v[2], z[0], z[1], z[2]


@njit(cache=True, inline="always")
def joint_twist(T, prismatic):
    """``S_i`` at the world origin for the joint frame T (before the joint moves)."""
    return twist(z_axis(T), origin(T), prismatic)


@njit(cache=True, inline="always")
def link_inertia(T, inertial, i):
    """Link i+1's spatial inertia about the origin of T's coordinates, ``(m, h, I_O)`` (10
    numbers), from its frame T (pose of frame {i+1}) and ``inertial[i]`` (com and tensor in
    {i+1}): ``spatial_inertia`` of its row."""
    return spatial_inertia(T, inertial_row(inertial, i))


@njit(cache=True, inline="always")
def spatial_inertia(T, I):
    """``(m, h, I_O)`` of a link with frame T and the row ``I = inertial[i]``: its centre of
    mass ``c = R c_local + p`` and ``I_O = R I R^T + m (|c|^2 1 - c c^T)``."""
    m = I[0]
    lx, ly, lz = I[1], I[2], I[3]
    cx = T[0] * lx + T[1] * ly + T[2] * lz + T[3]  # c = R c_local + p
    cy = T[4] * lx + T[5] * ly + T[6] * lz + T[7]
    cz = T[8] * lx + T[9] * ly + T[10] * lz + T[11]
    xx, yy, zz = I[4], I[5], I[6]
    xy, xz, yz = I[7], I[8], I[9]
    # M = R I (rows of R times the symmetric I), then I_c = M R^T (upper triangle).
    m00 = T[0] * xx + T[1] * xy + T[2] * xz
    m01 = T[0] * xy + T[1] * yy + T[2] * yz
    m02 = T[0] * xz + T[1] * yz + T[2] * zz
    m10 = T[4] * xx + T[5] * xy + T[6] * xz
    m11 = T[4] * xy + T[5] * yy + T[6] * yz
    m12 = T[4] * xz + T[5] * yz + T[6] * zz
    m20 = T[8] * xx + T[9] * xy + T[10] * xz
    m21 = T[8] * xy + T[9] * yy + T[10] * yz
    m22 = T[8] * xz + T[9] * yz + T[10] * zz
    c2 = cx * cx + cy * cy + cz * cz
    Ixx = m00 * T[0] + m01 * T[1] + m02 * T[2] + m * (c2 - cx * cx)
    Iyy = m10 * T[4] + m11 * T[5] + m12 * T[6] + m * (c2 - cy * cy)
    Izz = m20 * T[8] + m21 * T[9] + m22 * T[10] + m * (c2 - cz * cz)
    Ixy = m00 * T[4] + m01 * T[5] + m02 * T[6] - m * cx * cy
    Ixz = m00 * T[8] + m01 * T[9] + m02 * T[10] - m * cx * cz
    Iyz = m10 * T[8] + m11 * T[9] + m12 * T[10] - m * cy * cz
    return m, m * cx, m * cy, m * cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz


@njit(cache=True, inline="always")
def inertia_apply(B, X):
    """``I X`` for a spatial inertia ``B = (m, h, I_O)`` and a twist ``X = [v; w]``:
    ``[m v - h x w; h x v + I_O w]``."""
    m, hx, hy, hz = B[0], B[1], B[2], B[3]
    a = cross(hx, hy, hz, X[3], X[4], X[5])
    b = cross(hx, hy, hz, X[0], X[1], X[2])
    wx, wy, wz = X[3], X[4], X[5]
    return (
        m * X[0] - a[0],
        m * X[1] - a[1],
        m * X[2] - a[2],
        b[0] + B[4] * wx + B[7] * wy + B[8] * wz,
        b[1] + B[7] * wx + B[5] * wy + B[9] * wz,
        b[2] + B[8] * wx + B[9] * wy + B[6] * wz,
    )


@njit(cache=True, inline="always")
def get10(A, i):
    return (
        A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4],
        A[i, 5], A[i, 6], A[i, 7], A[i, 8], A[i, 9],
    )  # fmt: skip


@njit(cache=True, inline="always")
def friction(I, qdi):
    """``viscous qd + coulomb sign(qd)`` of a joint with the row ``I = inertial[i]``
    (``sign(0) = 0``; without branches, which the random signs of a batch's rates would
    mispredict)."""
    sign = (qdi > 0.0) * 1.0 - (qdi < 0.0) * 1.0
    return I[11] * qdi + I[12] * sign


@njit(cache=True, inline="always")
def inertial_row(inertial, i):
    """``inertial[i]`` as a tuple of its 13 numbers (read once, before a loop over a block of
    configurations, they stay in registers)."""
    return (
        inertial[i, 0], inertial[i, 1], inertial[i, 2], inertial[i, 3], inertial[i, 4],
        inertial[i, 5], inertial[i, 6], inertial[i, 7], inertial[i, 8], inertial[i, 9],
        inertial[i, 10], inertial[i, 11], inertial[i, 12],
    )  # fmt: skip


@njit(cache=True, inline="always")
def tool_offset(geom, n):
    """The tool's translation ``p_X``: the end-effector point in frame {n}."""
    X = geom[2 * n + 1]
    return X[0, 3], X[1, 3], X[2, 3]


@njit(cache=True, inline="always")
def ee_wrench_at(T, t, fext, P):
    """The end-effector wrench ``[f; n_ee]`` (about the end-effector point) moved to the
    reference point P: ``[f; n_ee + (p_ee - P) x f]``. ``T`` is frame {n} and ``t`` the
    tool's translation (``tool_offset``): ``p_ee`` = origin of ``T @ X = R_T p_X + p_T``."""
    tx, ty, tz = t
    px = T[0] * tx + T[1] * ty + T[2] * tz + T[3]
    py = T[4] * tx + T[5] * ty + T[6] * tz + T[7]
    pz = T[8] * tx + T[9] * ty + T[10] * tz + T[11]
    m = cross(px - P[0], py - P[1], pz - P[2], fext[0], fext[1], fext[2])
    return fext[0], fext[1], fext[2], fext[3] + m[0], fext[4] + m[1], fext[5] + m[2]


# ------------------------------------------------------------- the two passes over the chain
@njit(cache=True, inline="always")
def walk(q, geom, flags, w):
    """The chain, as in the notes: ``w[i, 0:6] = (z_prev, o_prev)`` of joint i+1 and
    ``w[i, 6:18]`` the world pose of frame {i+1} (top three rows). Returns frame {n}."""
    T = tf(geom[0])
    for i in range(q.shape[0]):
        T = enter_joint(T, geom, flags, i)
        z, o = z_axis(T), origin(T)
        w[i, 0], w[i, 1], w[i, 2], w[i, 3], w[i, 4], w[i, 5] = z[0], z[1], z[2], o[0], o[1], o[2]
        T = leave_joint(T, geom, flags, i, q[i])
        w[i, 6], w[i, 7], w[i, 8], w[i, 9] = T[0], T[1], T[2], T[3]
        w[i, 10], w[i, 11], w[i, 12], w[i, 13] = T[4], T[5], T[6], T[7]
        w[i, 14], w[i, 15], w[i, 16], w[i, 17] = T[8], T[9], T[10], T[11]
    return T


@njit(cache=True, inline="always")
def link_at(w, i, flags, P):
    """``at_point`` for ``walk``'s record ``w[i, :18]``."""
    z, o = (w[i, 0], w[i, 1], w[i, 2]), (w[i, 3], w[i, 4], w[i, 5])
    T = (
        w[i, 6], w[i, 7], w[i, 8], w[i, 9], w[i, 10], w[i, 11],
        w[i, 12], w[i, 13], w[i, 14], w[i, 15], w[i, 16], w[i, 17],
    )  # fmt: skip
    return at_point(z, o, T, P, flags[i] & PRISMATIC)


@njit(cache=True, inline="always")
def at_point(z, o, T, P, prismatic):
    """``(S_i, T)``: joint i+1's twist (axis z through o) and the pose T of frame {i+1},
    both taken at the reference point P (positions from P)."""
    o = (o[0] - P[0], o[1] - P[1], o[2] - P[2])
    T = (
        T[0], T[1], T[2], T[3] - P[0],
        T[4], T[5], T[6], T[7] - P[1],
        T[8], T[9], T[10], T[11] - P[2],
    )  # fmt: skip
    return twist(z, o, prismatic), T


@njit(cache=True, inline="always")
def link_wrench(T, I, V, A):
    """``F = I A + V x* (I V)`` for link i+1 (frame T, positions from the reference point;
    ``I = inertial[i]``),
    its twist ``V = [v; w]`` and spatial acceleration ``A = [a; al]``, both at the reference
    point: Newton and Euler at the centre of mass c, moved to the reference point,

        f = m a_c,   n = c x f + R (I al_b + w_b x I w_b),

    with the centre of mass's velocity ``v_c = v + w x c`` and acceleration ``a_c = a +
    al x c + w x v_c``, and ``w_b = R^T w``, ``al_b = R^T al`` in frame {i+1}'s axes, where
    the inertia tensor I is given (so the world tensor ``R I R^T`` is never formed)."""
    m = I[0]
    lx, ly, lz = I[1], I[2], I[3]
    cx = T[0] * lx + T[1] * ly + T[2] * lz + T[3]  # c = R c_local + p
    cy = T[4] * lx + T[5] * ly + T[6] * lz + T[7]
    cz = T[8] * lx + T[9] * ly + T[10] * lz + T[11]
    wx, wy, wz = V[3], V[4], V[5]
    u = cross(wx, wy, wz, cx, cy, cz)
    vcx, vcy, vcz = V[0] + u[0], V[1] + u[1], V[2] + u[2]
    e = cross(A[3], A[4], A[5], cx, cy, cz)
    k = cross(wx, wy, wz, vcx, vcy, vcz)
    fx, fy, fz = m * (A[0] + e[0] + k[0]), m * (A[1] + e[1] + k[1]), m * (A[2] + e[2] + k[2])
    # Euler's equation in frame {i+1}'s axes: R^T w, R^T al, then I of each
    bx = T[0] * wx + T[4] * wy + T[8] * wz
    by = T[1] * wx + T[5] * wy + T[9] * wz
    bz = T[2] * wx + T[6] * wy + T[10] * wz
    gx = T[0] * A[3] + T[4] * A[4] + T[8] * A[5]
    gy = T[1] * A[3] + T[5] * A[4] + T[9] * A[5]
    gz = T[2] * A[3] + T[6] * A[4] + T[10] * A[5]
    xx, yy, zz, xy, xz, yz = I[4], I[5], I[6], I[7], I[8], I[9]
    hx = xx * bx + xy * by + xz * bz  # I w_b
    hy = xy * bx + yy * by + yz * bz
    hz = xz * bx + yz * by + zz * bz
    wh = cross(bx, by, bz, hx, hy, hz)
    nx = xx * gx + xy * gy + xz * gz + wh[0]
    ny = xy * gx + yy * gy + yz * gz + wh[1]
    nz = xz * gx + yz * gy + zz * gz + wh[2]
    cf = cross(cx, cy, cz, fx, fy, fz)
    return (
        fx, fy, fz,
        T[0] * nx + T[1] * ny + T[2] * nz + cf[0],
        T[4] * nx + T[5] * ny + T[6] * nz + cf[1],
        T[8] * nx + T[9] * ny + T[10] * nz + cf[2],
    )  # fmt: skip


@njit(cache=True, inline="always")
def outward(q, qd, qdd, geom, flags, inertial, g, w, moving, inertias):
    """The pass from the base out: ``w[i, :6] = S_i`` and (if ``inertias``) ``w[i, 12:22]``
    = link i's spatial inertia. When ``moving``, also Newton-Euler's ``w[i, 6:12] = F_i =
    I_i A_i + V_i x* (I_i V_i)``, the wrench link i needs for its motion and against gravity,
    with ``V_i = V_{i-1} + S_i qd_i`` and ``A_i = A_{i-1} + S_i qdd_i + (V_i x S_i) qd_i``.
    Everything is taken at the reference point P, the origin of frame {n}.
    Returns (frame {n}, P)."""
    T = walk(q, geom, flags, w)
    P = origin(T)
    V = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    A = (-g[0], -g[1], -g[2], 0.0, 0.0, 0.0)  # gravity as an upward base acceleration
    for i in range(q.shape[0]):
        S, Ti = link_at(w, i, flags, P)  # reads w[i, :18] before it is overwritten
        put6(w, i, S)
        if inertias:
            put10(w, i, link_inertia(Ti, inertial, i), 12)
        if moving:
            V, A, F = outward_step(V, A, S, Ti, inertial_row(inertial, i), qd[i], qdd[i])
            put6(w, i, F, 6)
    return T, P


@njit(cache=True, inline="always")
def outward_step(V, A, S, T, I, qdi, qddi):
    """Newton-Euler outward at joint i+1 (twist S, link frame T, ``I = inertial[i]``, all at
    the reference point): ``V_i = V_{i-1} + S_i qd_i``, ``A_i = A_{i-1} + S_i qdd_i + (V_i x
    S_i) qd_i`` and the wrench ``F_i = I_i A_i + V_i x* (I_i V_i)`` link i needs. Returns
    ``(V_i, A_i, F_i)``."""
    V = axpy6(qdi, S, V)
    A = axpy6(qddi, S, axpy6(qdi, motion_cross(V, S), A))
    return V, A, link_wrench(T, I, V, A)


@njit(cache=True, inline="always")
def joint_torque(Fc, F, S, I, qdi, qddi):
    """Newton-Euler inward at joint i+1: it carries ``Fc + F_i`` (the wrenches of links i..n
    and the end effector's) and gives ``tau_i = S_i^T (Fc + F_i) + armature qdd_i +
    friction``. Returns ``(Fc + F_i, tau_i)``."""
    Fc = add6(Fc, F)
    return Fc, dot6(S, Fc) + I[10] * qddi + friction(I, qdi)


@njit(cache=True, inline="always")
def composite(w, inertial, D):
    """The CRBA, inward: ``w[j, 12:22]`` becomes the composite inertia ``Ic_j = I_j + ... +
    I_n`` and ``D_kj = D_jk = S_k^T Ic_j S_j`` (k <= j), armature on the diagonal
    (``composite_step``)."""
    n = D.shape[0]
    for j in range(n - 1, -1, -1):
        last = j == n - 1
        Ic, F = composite_step(get10(w[:, 12:22], j), get10(w[:, 12:22], min(j + 1, n - 1)),
                               row6(w, j), last)  # fmt: skip
        put10(w, j, Ic, 12)
        for k in range(j):
            D[k, j] = dot6(row6(w, k), F)
            D[j, k] = D[k, j]
        D[j, j] = diagonal(F, row6(w, j), inertial[j, 10])


@njit(cache=True, inline="always")
def composite_step(B, Ic, S, last):
    """The CRBA at joint j+1, inward: the composite inertia of links j+1..n, ``Ic_j = I_j +
    Ic_{j+1}`` (``I_j`` alone for the last link), and the wrench ``F_j = Ic_j S_j`` it needs
    to accelerate along joint j+1 at unit rate; then ``D_kj = S_k^T F_j`` (k <= j). Returns
    ``(Ic_j, F_j)``."""
    if not last:
        B = (
            B[0] + Ic[0], B[1] + Ic[1], B[2] + Ic[2], B[3] + Ic[3], B[4] + Ic[4],
            B[5] + Ic[5], B[6] + Ic[6], B[7] + Ic[7], B[8] + Ic[8], B[9] + Ic[9],
        )  # fmt: skip
    return B, inertia_apply(B, S)


@njit(cache=True, inline="always")
def diagonal(F, S, armature):
    """``D_jj = S_j^T F_j + armature_j``."""
    return dot6(S, F) + armature


@njit(cache=True, inline="always")
def shapes_ok(n, a, b, c, out):
    """The ``*_one`` kernels' check: every argument has n rows."""
    return a.shape[0] == n and b.shape[0] == n and c.shape[0] == n and out.shape[0] == n


@njit(cache=True, inline="always")
def chunking(N):
    """How a batch of N rows is split: ``(chunks, rows per chunk)``. Under SERIAL_BELOW rows
    one chunk, run on the calling thread (waking the thread pool costs more); otherwise a
    few chunks per thread, each with its own scratch array."""
    if N < SERIAL_BELOW:
        return 1, N
    chunks = min(64, (N + 31) // 32)  # a fixed split: the same for any thread count
    return chunks, (N + chunks - 1) // chunks


# ------------------------------------------------------------------ inverse dynamics (RNEA)
@njit(cache=True)
def rnea_into(q, qd, qdd, geom, flags, inertial, g, fext, out, w):
    """``out = tau = D(q) qdd + C(q, qd) qd + g(q) + friction + J^T fext`` by Newton-Euler:
    the outward pass, then inward each joint carries the wrenches of the links beyond it
    (§4.2's balance joint by joint) and its torque is ``S_i^T`` of their sum.

    ``fext`` (6,) is the end-effector wrench the robot exerts (world axes, about the
    end-effector point); ``w`` is scratch of at least (n, 22). Returns 1 if q, qd or qdd is
    not finite.
    """
    if not (finite(q) and finite(qd) and finite(qdd)):
        return NOT_FINITE
    n = q.shape[0]
    T, P = outward(q, qd, qdd, geom, flags, inertial, g, w, True, False)
    Fc = ee_wrench_at(T, tool_offset(geom, n), fext, P)  # what the last link pushes on
    for i in range(n - 1, -1, -1):
        F = (w[i, 6], w[i, 7], w[i, 8], w[i, 9], w[i, 10], w[i, 11])
        Fc, out[i] = joint_torque(Fc, F, row6(w, i), inertial_row(inertial, i), qd[i], qdd[i])
    return 0


def rnea_one(q, qd, qdd, model, out):
    """``rnea_into`` for the packed robot, without an external wrench."""
    geom, flags, inertial, g, no_wrench, w = unpack(model)
    if not shapes_ok(flags.shape[0], q, qd, qdd, out):
        return BAD_SHAPE
    return rnea_into(q, qd, qdd, geom, flags, inertial, g, no_wrench, out, w)


def rnea_c(model, out, a, b, c, n):
    """``rnea_one`` for the C caller (``armkit._fast``): data pointers, n last."""
    geom, flags, inertial, g, no_wrench, w = unpack(carray(model, pack_size(n)))
    q, qd, qdd = carray(a, n), carray(b, n), carray(c, n)
    return rnea_into(q, qd, qdd, geom, flags, inertial, g, no_wrench, carray(out, n), w)


# ------------------------------------------------ inverse dynamics, a block of configurations
# The batch runs the same RNEA on BLOCK configurations at a time, in SIMD lanes: every step
# of it (a joint's move, its link's wrench, its torque) is a loop over the block's lanes
# with no call inside, so LLVM computes 8 lanes per AVX-512 instruction (4 with AVX2). What
# differs from joint to joint is the same for every lane: the kind of its factors picks the
# loop (standard DH, modified DH, general), and revolute or prismatic is a choice on a
# value that does not change in the loop, which LLVM takes once, outside it. (One loop for
# all kinds was 25% slower; a loop for every kind and joint type compiled 4 s longer.) The
# steps are the scalar kernel's own functions (``dh_leave``, ``outward_step``,
# ``joint_torque``, ...), so the two cannot drift apart; the tests hold them equal.
#
# The lanes' numbers live in scratch ``buf`` as rows of BLOCK (structure of arrays: row r,
# lane b at ``r * BLOCK + b``), ROWS rows per joint ("its block of rows"), with one block
# before the first joint (the base: its frame, V = 0 and A = gravity) and one after the last
# (the end-effector wrench). A step at joint i+1 reads and writes its own rows and the
# carried V, A (outward) or wrench (inward) of its neighbour: all at fixed distances, which
# is what lets LLVM vectorise a loop without checking at run time that its rows do not
# overlap. The indices are unsigned: a signed index makes numba test it for "from the end"
# (Python's negative indices), which hides those distances from LLVM.
#
# BLOCK = 32 lanes (measured on AVX-512: 16 is 1.4x and 8 2x slower, 64 no faster): a step
# of a few lanes' vectors is too short to hide the latency of its chain of operations, and
# the scratch, (n + 2) ROWS rows of BLOCK (94 kB for n = 7), must stay in the L2 cache.
BLOCK = 32
UB = np.uint64(BLOCK)
ROWS = 41  # a joint's rows, at these offsets:
R_T, R_ZO, R_F, R_VA, R_Q, R_QD, R_QDD, R_CS = 0, 12, 18, 24, 36, 37, 38, 39
# R_T: frame {i+1} (12 rows); R_ZO: joint i+1's axis z and origin o, then its twist S (6);
# R_F: link i+1's wrench F (6); R_VA: V_i and A_i (12), inward the carried wrench (6); R_Q,
# R_QD, R_QDD: q_i (inward: tau_i), qd_i, qdd_i; R_CS: cos q_i, sin q_i.
KU = np.uint64(ROWS) * UB  # from one joint's rows to the next joint's


@njit(cache=True, inline="always")
def at(row):
    """The index of lane 0 of scratch row ``row``."""
    return np.uint64(row) * UB


@njit(cache=True, inline="always")
def ld(buf, r, k, b):
    """Lane b of row k of the rows from ``r = at(row)`` (``ld3`` and so on: rows k.. k+2).
    Written out, not one through the other: each inlined call costs numba compile time."""
    return buf[r + np.uint64(k) * UB + b]


@njit(cache=True, inline="always")
def ld3(buf, r, k, b):
    return (
        buf[r + np.uint64(k + 0) * UB + b],
        buf[r + np.uint64(k + 1) * UB + b],
        buf[r + np.uint64(k + 2) * UB + b],
    )


@njit(cache=True, inline="always")
def ld6(buf, r, k, b):
    return (
        buf[r + np.uint64(k + 0) * UB + b],
        buf[r + np.uint64(k + 1) * UB + b],
        buf[r + np.uint64(k + 2) * UB + b],
        buf[r + np.uint64(k + 3) * UB + b],
        buf[r + np.uint64(k + 4) * UB + b],
        buf[r + np.uint64(k + 5) * UB + b],
    )


@njit(cache=True, inline="always")
def ld12(buf, r, k, b):
    return (
        buf[r + np.uint64(k + 0) * UB + b],
        buf[r + np.uint64(k + 1) * UB + b],
        buf[r + np.uint64(k + 2) * UB + b],
        buf[r + np.uint64(k + 3) * UB + b],
        buf[r + np.uint64(k + 4) * UB + b],
        buf[r + np.uint64(k + 5) * UB + b],
        buf[r + np.uint64(k + 6) * UB + b],
        buf[r + np.uint64(k + 7) * UB + b],
        buf[r + np.uint64(k + 8) * UB + b],
        buf[r + np.uint64(k + 9) * UB + b],
        buf[r + np.uint64(k + 10) * UB + b],
        buf[r + np.uint64(k + 11) * UB + b],
    )


@njit(cache=True, inline="always")
def st(buf, r, k, b, x):
    buf[r + np.uint64(k) * UB + b] = x


@njit(cache=True, inline="always")
def st3(buf, r, k, b, x):
    buf[r + np.uint64(k + 0) * UB + b] = x[0]
    buf[r + np.uint64(k + 1) * UB + b] = x[1]
    buf[r + np.uint64(k + 2) * UB + b] = x[2]


@njit(cache=True, inline="always")
def st6(buf, r, k, b, x):
    buf[r + np.uint64(k + 0) * UB + b] = x[0]
    buf[r + np.uint64(k + 1) * UB + b] = x[1]
    buf[r + np.uint64(k + 2) * UB + b] = x[2]
    buf[r + np.uint64(k + 3) * UB + b] = x[3]
    buf[r + np.uint64(k + 4) * UB + b] = x[4]
    buf[r + np.uint64(k + 5) * UB + b] = x[5]


@njit(cache=True, inline="always")
def st12(buf, r, k, b, x):
    buf[r + np.uint64(k + 0) * UB + b] = x[0]
    buf[r + np.uint64(k + 1) * UB + b] = x[1]
    buf[r + np.uint64(k + 2) * UB + b] = x[2]
    buf[r + np.uint64(k + 3) * UB + b] = x[3]
    buf[r + np.uint64(k + 4) * UB + b] = x[4]
    buf[r + np.uint64(k + 5) * UB + b] = x[5]
    buf[r + np.uint64(k + 6) * UB + b] = x[6]
    buf[r + np.uint64(k + 7) * UB + b] = x[7]
    buf[r + np.uint64(k + 8) * UB + b] = x[8]
    buf[r + np.uint64(k + 9) * UB + b] = x[9]
    buf[r + np.uint64(k + 10) * UB + b] = x[10]
    buf[r + np.uint64(k + 11) * UB + b] = x[11]


@njit(cache=True, inline="always")
def entered(buf, b, r, T, prismatic):
    """A lane at the joint whose rows start at r, T its frame before it moves (after
    ``enter_joint``): stores its z axis and origin, returns ``(q, cos q, sin q)``."""
    st6(buf, r, R_ZO, b, (T[2], T[6], T[10], T[3], T[7], T[11]))
    qi = ld(buf, r, R_Q, b)
    if prismatic:
        return qi, 1.0, 0.0
    return qi, ld(buf, r, R_CS, b), ld(buf, r, R_CS + 1, b)


# One lane of ``enter_joint`` and ``leave_joint``: frame {i} from the rows before the joint's,
# (z, o) and frame {i+1} to its own; one function for each kind of joint.
@njit(cache=True, inline="always")
def dh_lane(buf, b, r, prismatic, p):
    """A standard-DH joint, ``p = dh_numbers(post)``."""
    T = ld12(buf, r - KU, R_T, b)
    qi, c, s = entered(buf, b, r, T, prismatic)
    st12(buf, r, R_T, b, dh_leave(T, p, prismatic, qi, c, s))


@njit(cache=True, inline="always")
def mdh_lane(buf, b, r, prismatic, p):
    """A modified-DH joint, ``p = mdh_enter(pre) + mdh_turn(pre)``."""
    T = mdh_step(ld12(buf, r - KU, R_T, b), p[0], p[1], p[2], p[3], p[4])
    qi, c, s = entered(buf, b, r, T, prismatic)
    st12(buf, r, R_T, b, mdh_leave(T, (p[5], p[6]), prismatic, qi, c, s))


@njit(cache=True, inline="always")
def general_lane(buf, b, r, prismatic, pre, post):
    """Any other joint, its factors as tuples (the identity where it has none)."""
    T = tf_mul_t(ld12(buf, r - KU, R_T, b), pre)
    qi, c, s = entered(buf, b, r, T, prismatic)
    st12(buf, r, R_T, b, tf_mul_t(joint_move(T, prismatic, qi, c, s), post))


@njit(cache=True, inline="always")
def outward_lane(buf, b, r, Pb, I, prismatic):
    """One lane of ``outward_step`` at the joint whose rows start at r: its twist S (over z
    and o), its link's wrench F and V, A (from the rows before); the reference point, the
    origin of frame {n}, is in rows 0..2 of ``Pb``."""
    P = (Pb[b], Pb[UB + b], Pb[np.uint64(2) * UB + b])
    S, T = at_point(
        ld3(buf, r, R_ZO, b), ld3(buf, r, R_ZO + 3, b), ld12(buf, r, R_T, b), P, prismatic
    )
    V, A, F = outward_step(ld6(buf, r - KU, R_VA, b), ld6(buf, r - KU, R_VA + 6, b), S, T, I,
                           ld(buf, r, R_QD, b), ld(buf, r, R_QDD, b))  # fmt: skip
    st6(buf, r, R_ZO, b, S)
    st6(buf, r, R_F, b, F)
    st6(buf, r, R_VA, b, V)
    st6(buf, r, R_VA + 6, b, A)


@njit(cache=True)
def walk_block(buf, geom, flags, n):
    """``walk`` for a block's lanes (q_i in the rows R_Q): each joint's cos and sin of q
    (R_CS), (z, o) before it moves (R_ZO) and frame {i+1} after it (R_T), from the base's
    frame in the rows before the first joint. One function for every batch kernel that
    walks the chain in lanes (RNEA, CRBA, forward dynamics, Coriolis), compiled once."""
    one = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    for i in range(n):
        f = flags[i]
        r = at((i + 1) * ROWS)
        prismatic = f & PRISMATIC != 0  # the same for every lane: LLVM moves the choice out
        if not prismatic:  # cos and sin of the block's q_i
            big = 0
            for b in range(UB):
                x = ld(buf, r, R_Q, b)
                c, s = cos_sin_near(x)
                st(buf, r, R_CS, b, c)
                st(buf, r, R_CS + 1, b, s)
                big += not abs(x) < REDUCE_BELOW
            if big:  # rare: a joint value of 1e5 rad or more, or not finite
                for b in range(UB):
                    c, s = cos_sin(ld(buf, r, R_Q, b))
                    st(buf, r, R_CS, b, c)
                    st(buf, r, R_CS + 1, b, s)
        if f & DH_STANDARD:
            p = dh_numbers(geom[2 + 2 * i])
            for b in range(UB):
                dh_lane(buf, b, r, prismatic, p)
        elif f & DH_MODIFIED:
            p = mdh_enter(geom[1 + 2 * i]) + mdh_turn(geom[1 + 2 * i])
            for b in range(UB):
                mdh_lane(buf, b, r, prismatic, p)
        else:
            pre = tf(geom[1 + 2 * i]) if f & HAS_PRE else one
            post = tf(geom[2 + 2 * i]) if f & HAS_POST else one
            for b in range(UB):
                general_lane(buf, b, r, prismatic, pre, post)


@njit(cache=True, inline="always")
def ref_point(buf, Pb, n):
    """The reference point P, the origin of frame {n}, into rows 0..2 of ``Pb``."""
    rn = at(n * ROWS)
    for b in range(UB):
        st3(Pb, np.uint64(0), 0, b, (ld(buf, rn, 3, b), ld(buf, rn, 7, b), ld(buf, rn, 11, b)))


@njit(cache=True, inline="always")
def rnea_lanes(buf, Pb, geom, flags, inertial, n):
    """The RNEA for a block's lanes after ``walk_block``: ``outward_lane`` and
    ``joint_torque`` at each joint; the torques go to the rows R_Q."""
    # outward: S, V, A and each link's wrench F, at the origin of frame {n}
    ref_point(buf, Pb, n)
    for i in range(n):
        I = inertial_row(inertial, i)
        r = at((i + 1) * ROWS)
        prismatic = flags[i] & PRISMATIC != 0
        for b in range(UB):
            outward_lane(buf, b, r, Pb, I, prismatic)
    # inward: the carried wrench and the torques (into the rows of q)
    t, r = tool_offset(geom, n), at((n + 1) * ROWS)
    for b in range(UB):
        T = ld12(buf, r - KU, R_T, b)
        st6(buf, r, R_VA, b, ee_wrench_at(T, t, ld6(buf, r, 0, b), (T[3], T[7], T[11])))
    for i in range(n - 1, -1, -1):
        I = inertial_row(inertial, i)
        r = at((i + 1) * ROWS)
        for b in range(UB):
            Fc, tau = joint_torque(ld6(buf, r + KU, R_VA, b), ld6(buf, r, R_F, b),
                                   ld6(buf, r, R_ZO, b), I, ld(buf, r, R_QD, b),
                                   ld(buf, r, R_QDD, b))  # fmt: skip
            st6(buf, r, R_VA, b, Fc)
            st(buf, r, R_Q, b, tau)


@njit(cache=True)
def lanes_in(dest, X, first, stride, lo, m):
    """Row lo + b of the batch X (N, n) into lane b of the rows ``first + i stride`` of
    ``dest`` (joint i; lanes past m: zeros). Returns False if some value is not finite."""
    nan = 0.0  # becomes NaN if some value is not finite (x * 0 is NaN for inf and NaN)
    for b in range(BLOCK):
        for i in range(X.shape[1]):
            x = X[lo + b, i] if b < m else 0.0
            nan += x * 0.0
            dest[(first + i * stride) * BLOCK + b] = x
    return nan == 0.0


@njit(cache=True)
def mark_not_finite(status, lo, m, A, B, C):
    """Status NOT_FINITE for the rows lo.. lo+m-1 where A, B or C holds a value that is not
    finite (a kernel with fewer inputs passes one twice)."""
    for b in range(m):
        if not (finite(A[lo + b]) and finite(B[lo + b]) and finite(C[lo + b])):
            status[lo + b] = NOT_FINITE


@njit(cache=True)
def wrench_in(buf, FEXT, n, lo, m):
    """The end-effector wrench of each lane, in the rows after the last joint's; ``FEXT``
    is (N, 6), or (1, 6) for one wrench for all rows."""
    step = 1 if FEXT.shape[0] > 1 else 0
    for b in range(BLOCK):
        for k in range(6):
            buf[((n + 1) * ROWS + k) * BLOCK + b] = FEXT[(lo + b) * step, k] if b < m else 0.0


@njit(cache=True)
def rnea_block(Q, QD, QDD, geom, flags, inertial, FEXT, out, status, lo, hi, buf, Pb):
    """``rnea_into`` for rows lo..hi-1 (at most BLOCK) of the batch, in SIMD lanes. ``buf``
    holds ``(n + 2) ROWS`` rows of BLOCK, the base's set by ``rnea_rows``; ``Pb`` 3 rows."""
    n = Q.shape[1]
    m = hi - lo
    ok = lanes_in(buf, Q, ROWS + R_Q, ROWS, lo, m)  # the block's inputs into rows
    ok &= lanes_in(buf, QD, ROWS + R_QD, ROWS, lo, m)
    ok &= lanes_in(buf, QDD, ROWS + R_QDD, ROWS, lo, m)
    wrench_in(buf, FEXT, n, lo, m)
    if not ok:
        mark_not_finite(status, lo, m, Q, QD, QDD)
    walk_block(buf, geom, flags, n)
    rnea_lanes(buf, Pb, geom, flags, inertial, n)
    for b in range(m):
        for i in range(n):
            out[lo + b, i] = buf[((i + 1) * ROWS + R_Q) * BLOCK + b]


@njit(cache=True, inline="always")
def base_rows(buf, geom, g):
    """The base's rows: its frame, V = 0 and gravity as an upward A_0."""
    T0, z = tf(geom[0]), np.uint64(0)
    for b in range(UB):
        st12(buf, z, R_T, b, T0)
        st6(buf, z, R_VA, b, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        st6(buf, z, R_VA + 6, b, (-g[0], -g[1], -g[2], 0.0, 0.0, 0.0))


@njit(cache=True)
def rnea_rows(Q, QD, QDD, geom, flags, inertial, g, FEXT, out, status, lo, hi):
    """Rows lo..hi-1 of inverse dynamics, BLOCK at a time (``rnea_block``)."""
    buf = np.empty((Q.shape[1] + 2) * ROWS * BLOCK)
    Pb = np.empty(3 * BLOCK)
    base_rows(buf, geom, g)
    for b in range(lo, hi, BLOCK):
        rnea_block(Q, QD, QDD, geom, flags, inertial, FEXT, out, status, b, min(hi, b + BLOCK),
                   buf, Pb)  # fmt: skip


# ---------------------------------------------------------------------- mass matrix (CRBA)
@njit(cache=True)
def crba_core(q, geom, flags, inertial, w, D):
    """``D(q)`` (with armature on the diagonal) into ``D (n, n)``; ``w (n, 22)`` is scratch
    that ends up holding ``S_i`` and the composite inertias ``Ic_i``."""
    outward(q, q, q, geom, flags, inertial, q, w, False, True)
    composite(w, inertial, D)


@njit(cache=True)
def crba_into(q, geom, flags, inertial, out, w):
    """``out = D(q)``, shape (n, n); ``w`` is scratch of at least (n, 22)."""
    if not finite(q):
        return NOT_FINITE
    crba_core(q, geom, flags, inertial, w, out)
    return 0


def crba_one(q, model, out):
    geom, flags, inertial, _, _, w = unpack(model)
    if not shapes_ok(flags.shape[0], q, q, out[0], out):
        return BAD_SHAPE
    return crba_into(q, geom, flags, inertial, out, w)


def crba_c(model, out, a, b, c, n):
    """``crba_one`` for the C caller."""
    geom, flags, inertial, _, _, w = unpack(carray(model, pack_size(n)))
    return crba_into(carray(a, n), geom, flags, inertial, carray(out, (n, n)), w)


# ----------------------------------------------------- mass matrix, a block of configurations
# The batch runs the CRBA on BLOCK configurations at a time, in the lanes and rows of the
# inverse dynamics' blocks (``walk_block``). Outward, each joint's rows R_ZO take its twist
# S_j and the rows R_IC (where the RNEA keeps V and A) its link's spatial inertia, both at
# the reference point. Inward, R_IC becomes the composite ``Ic_j = I_j + Ic_{j+1}`` and R_F
# takes ``F_j = Ic_j S_j``; then row j of D from the diagonal on, ``D_jj = S_j^T F_j +
# armature`` and ``D_jl = S_j^T F_l`` (l > j, from the F_l of the joints already passed),
# into the rows ``j n + l`` and ``l n + j`` of BLOCK in ``Db``, whence the configurations'
# matrices are copied at the end. The loops that write ``Db`` are apart from those that
# write ``buf``: LLVM vectorised the loop that wrote both to a quarter of the speed.
R_IC = R_VA  # 10 rows: the composite inertia Ic_j (m, h, I_O)


@njit(cache=True, inline="always")
def inertia_lane(buf, b, r, Pb, I, prismatic, moved):
    """One lane of ``outward`` without motion (``inertias``) at joint j+1 (its rows from r):
    ``S_j`` (over its (z, o)) into R_ZO and link j+1's spatial inertia into R_IC, both at the
    reference point in ``Pb``. ``moved``: R_ZO already holds S_j (``rnea_lanes``)."""
    P = (Pb[b], Pb[UB + b], Pb[np.uint64(2) * UB + b])
    S, T = at_point(
        ld3(buf, r, R_ZO, b), ld3(buf, r, R_ZO + 3, b), ld12(buf, r, R_T, b), P, prismatic
    )
    if not moved:
        st6(buf, r, R_ZO, b, S)
    st10(buf, r, R_IC, b, spatial_inertia(T, I))


@njit(cache=True, inline="always")
def composite_lane(buf, b, r, last):
    """One lane of ``composite`` at joint j+1: ``Ic_j`` (from its link's inertia and
    ``Ic_{j+1}`` in the rows after) into R_IC and ``F_j = Ic_j S_j`` into R_F."""
    Ic, F = composite_step(ld10(buf, r, R_IC, b), ld10(buf, r + KU, R_IC, b),
                           ld6(buf, r, R_ZO, b), last)  # fmt: skip
    st10(buf, r, R_IC, b, Ic)
    st6(buf, r, R_F, b, F)


@njit(cache=True, inline="always")
def ld10(buf, r, k, b):
    return ld6(buf, r, k, b) + ld3(buf, r, k + 6, b) + (ld(buf, r, k + 9, b),)


@njit(cache=True, inline="always")
def st10(buf, r, k, b, x):
    st6(buf, r, k, b, (x[0], x[1], x[2], x[3], x[4], x[5]))
    st3(buf, r, k + 6, b, (x[6], x[7], x[8]))
    st(buf, r, k + 9, b, x[9])


@njit(cache=True, inline="always")
def crba_lanes(buf, Pb, Db, flags, inertial, n, moved):
    """The CRBA for a block's lanes after ``walk_block`` (``moved``: and ``rnea_lanes``, which
    left S_i in the rows R_ZO): ``D`` into the rows of ``Db``, row ``k n + j`` for
    ``D_kj``."""
    ref_point(buf, Pb, n)
    for i in range(n):  # outward: S_i and the link inertias, at the origin of frame {n}
        I = inertial_row(inertial, i)
        r = at((i + 1) * ROWS)
        if flags[i] & PRISMATIC:
            for b in range(UB):
                inertia_lane(buf, b, r, Pb, I, True, moved)
        else:
            for b in range(UB):
                inertia_lane(buf, b, r, Pb, I, False, moved)
    for j in range(n - 1, -1, -1):  # inward: Ic_j, F_j, then row j of D from the diagonal
        r, d, armature = at((j + 1) * ROWS), at(j * n + j), inertial[j, 10]
        if j == n - 1:
            for b in range(UB):
                composite_lane(buf, b, r, True)
        else:
            for b in range(UB):
                composite_lane(buf, b, r, False)
        for b in range(UB):  # D_jj = S_j^T F_j + armature (a loop of its own: the lanes
            # of ``composite_lane`` write to one array only, which LLVM vectorises)
            st(Db, d, 0, b, diagonal(ld6(buf, r, R_F, b), ld6(buf, r, R_ZO, b), armature))
        for l in range(j + 1, n):  # D_jl = S_j^T F_l
            rl, d, e = at((l + 1) * ROWS), at(j * n + l), at(l * n + j)
            for b in range(UB):
                x = dot6(ld6(buf, r, R_ZO, b), ld6(buf, rl, R_F, b))
                st(Db, d, 0, b, x)
                st(Db, e, 0, b, x)


@njit(cache=True)
def crba_block(Q, geom, flags, inertial, out, status, lo, hi, buf, Pb, Db):
    """``crba_into`` for rows lo..hi-1 (at most BLOCK) of the batch, in SIMD lanes. ``buf``
    holds ``(n + 2) ROWS`` rows of BLOCK, the base's frame set by ``crba_rows``; ``Pb`` 3
    rows and ``Db`` n^2."""
    n = Q.shape[1]
    m = hi - lo
    if not lanes_in(buf, Q, ROWS + R_Q, ROWS, lo, m):  # the block's q into rows
        mark_not_finite(status, lo, m, Q, Q, Q)
    walk_block(buf, geom, flags, n)
    crba_lanes(buf, Pb, Db, flags, inertial, n, False)
    nn = n * n
    D = out.reshape((out.shape[0], nn))
    for b in range(m):
        for k in range(nn):
            D[lo + b, k] = Db[k * BLOCK + b]


@njit(cache=True)
def crba_rows(Q, geom, flags, inertial, out, bad, lo, hi):
    """Rows lo..hi-1 of the mass matrix, BLOCK at a time (``crba_block``)."""
    n = Q.shape[1]
    buf = np.empty((n + 2) * ROWS * BLOCK)
    Pb = np.empty(3 * BLOCK)
    Db = np.empty(n * n * BLOCK)
    T0, z = tf(geom[0]), np.uint64(0)
    for b in range(UB):  # the base's rows: its frame
        st12(buf, z, R_T, b, T0)
    for b in range(lo, hi, BLOCK):
        crba_block(Q, geom, flags, inertial, out, bad, b, min(hi, b + BLOCK), buf, Pb, Db)


@njit(cache=True, parallel=True)
def crba_batch(Q, geom, flags, inertial, out):
    N = Q.shape[0]
    bad = np.zeros(N, dtype=np.int64)
    chunks, size = chunking(N)
    if chunks == 1:
        crba_rows(Q, geom, flags, inertial, out, bad, 0, N)
    else:
        for c in prange(chunks):
            lo = c * size
            crba_rows(Q, geom, flags, inertial, out, bad, lo, min(N, lo + size))
    return first_bad(bad)


# -------------------------------------------------------- forward dynamics (CRBA + Cholesky)
@njit(cache=True)
def fd_into(q, qd, tau, geom, flags, inertial, g, fext, out, w):
    """``out = qdd = D^-1 (tau - C qd - g - friction - J^T fext)``.

    One outward pass gives both the bias ``C qd + g + ...`` (Newton-Euler with ``qdd = 0``)
    and, inward, ``D`` (CRBA); ``D = L L^T`` (Cholesky) is then solved for qdd. ``w`` is
    scratch of (n, 22 + n). Returns 2 when D is not positive definite (a joint that moves no
    inertia).
    """
    if not (finite(q) and finite(qd) and finite(tau)):
        return NOT_FINITE
    n = q.shape[0]
    out[:] = 0.0
    T, P = outward(q, qd, out, geom, flags, inertial, g, w, True, True)  # qdd = 0
    Fc = ee_wrench_at(T, tool_offset(geom, n), fext, P)
    for j in range(n - 1, -1, -1):
        F = (w[j, 6], w[j, 7], w[j, 8], w[j, 9], w[j, 10], w[j, 11])
        Fc, bias = joint_torque(Fc, F, row6(w, j), inertial_row(inertial, j), qd[j], 0.0)
        out[j] = tau[j] - bias  # the right side
    L = w[:, 22:]
    composite(w, inertial, L)
    # Cholesky D = L L^T in place (lower triangle), then two triangular solves.
    scale = 0.0
    for j in range(n):
        scale = max(scale, L[j, j])
    for j in range(n):
        s = L[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 1e-13 * scale:
            return SINGULAR
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = L[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):  # L y = rhs
        s = out[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):  # L^T qdd = y
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return 0


def fd_one(q, qd, tau, model, out):
    """``fd_into`` for the packed robot, without an external wrench."""
    geom, flags, inertial, g, no_wrench, w = unpack(model)
    if not shapes_ok(flags.shape[0], q, qd, tau, out):
        return BAD_SHAPE
    return fd_into(q, qd, tau, geom, flags, inertial, g, no_wrench, out, w)


def fd_c(model, out, a, b, c, n):
    """``fd_one`` for the C caller."""
    geom, flags, inertial, g, no_wrench, w = unpack(carray(model, pack_size(n)))
    q, qd, tau = carray(a, n), carray(b, n), carray(c, n)
    return fd_into(q, qd, tau, geom, flags, inertial, g, no_wrench, carray(out, n), w)


# ------------------------------------------------ forward dynamics, a block of configurations
# The batch runs ``fd_into`` on BLOCK configurations at a time: ``rnea_lanes`` with qdd = 0
# gives the bias, ``crba_lanes`` D (into rows of ``Db``, as the mass matrix's blocks), and
# the Cholesky factorisation and the two triangular solves run on those rows, every step a
# loop over the lanes: ``L`` overwrites D's lower triangle (row ``i n + j`` for ``L_ij``)
# and the right side, in the rows ``n^2 + i``, becomes qdd. The arithmetic is ``fd_into``'s
# in its order (each sum is carried in its row of ``Db``), so the results are its own.


@njit(cache=True, error_model="numpy")
def fd_block(Q, QD, TAU, geom, flags, inertial, FEXT, out, status, lo, hi, buf, Pb, Db):
    """``fd_into`` for rows lo..hi-1 (at most BLOCK) of the batch, in SIMD lanes. ``buf``
    holds ``(n + 2) ROWS`` rows of BLOCK (the base's set by ``base_rows``), ``Pb`` 3 and
    ``Db`` ``n^2 + n + 2``. A configuration whose D is not positive definite gets status 2;
    its lane runs on with a stand-in pivot."""
    n = Q.shape[1]
    m = hi - lo
    nn = n * n
    ok = lanes_in(buf, Q, ROWS + R_Q, ROWS, lo, m)  # the inputs into rows, qdd = 0
    ok &= lanes_in(buf, QD, ROWS + R_QD, ROWS, lo, m)
    ok &= lanes_in(Db, TAU, nn, 1, lo, m)  # tau in the rows after D's
    for i in range(n):
        r = at((i + 1) * ROWS)
        for b in range(UB):
            st(buf, r, R_QDD, b, 0.0)
    wrench_in(buf, FEXT, n, lo, m)
    if not ok:
        mark_not_finite(status, lo, m, Q, QD, TAU)
    walk_block(buf, geom, flags, n)
    rnea_lanes(buf, Pb, geom, flags, inertial, n)  # the bias, in the rows R_Q
    for i in range(n):  # the right side, tau - bias
        r, x = at((i + 1) * ROWS), at(nn + i)
        for b in range(UB):
            st(Db, x, 0, b, ld(Db, x, 0, b) - ld(buf, r, R_Q, b))
    crba_lanes(buf, Pb, Db, flags, inertial, n, True)
    cholesky_lanes(Db, n)
    for b in range(m):
        if Db[(nn + n + 1) * BLOCK + b] == 0.0 and status[lo + b] == 0:
            status[lo + b] = SINGULAR
        for i in range(n):
            out[lo + b, i] = Db[(nn + i) * BLOCK + b]


@njit(cache=True, inline="always")
def cholesky_lanes(Db, n):
    """``fd_into``'s Cholesky ``D = L L^T`` and solves ``L y = rhs``, ``L^T qdd = y`` on the
    lanes of ``Db`` (D in rows ``k n + j``, the right side in rows ``n^2 + i``). Row ``n^2 +
    n`` takes the scale (the largest diagonal entry), row ``n^2 + n + 1`` a 1 for a lane
    whose pivots all pass, a 0 otherwise."""
    nn = n * n
    sc, ok = at(nn + n), at(nn + n + 1)
    for b in range(UB):
        st(Db, sc, 0, b, 0.0)
        st(Db, ok, 0, b, 1.0)
    for j in range(n):
        d = at(j * n + j)
        for b in range(UB):
            st(Db, sc, 0, b, max(ld(Db, sc, 0, b), ld(Db, d, 0, b)))
    for j in range(n):
        d = at(j * n + j)
        for k in range(j):  # s = D_jj - sum_k L_jk^2
            e = at(j * n + k)
            for b in range(UB):
                st(Db, d, 0, b, ld(Db, d, 0, b) - ld(Db, e, 0, b) * ld(Db, e, 0, b))
        for b in range(UB):
            s = ld(Db, d, 0, b)
            good = s > 1e-13 * ld(Db, sc, 0, b)
            st(Db, ok, 0, b, ld(Db, ok, 0, b) * good)
            st(Db, d, 0, b, math.sqrt(s if good else 1.0))
        for i in range(j + 1, n):  # L_ij = (D_ij - sum_k L_ik L_jk) / L_jj
            e = at(i * n + j)
            for k in range(j):
                f, h = at(i * n + k), at(j * n + k)
                for b in range(UB):
                    st(Db, e, 0, b, ld(Db, e, 0, b) - ld(Db, f, 0, b) * ld(Db, h, 0, b))
            for b in range(UB):
                st(Db, e, 0, b, ld(Db, e, 0, b) / ld(Db, d, 0, b))
    for i in range(n):  # L y = rhs
        x = at(nn + i)
        for k in range(i):
            e, y = at(i * n + k), at(nn + k)
            for b in range(UB):
                st(Db, x, 0, b, ld(Db, x, 0, b) - ld(Db, e, 0, b) * ld(Db, y, 0, b))
        d = at(i * n + i)
        for b in range(UB):
            st(Db, x, 0, b, ld(Db, x, 0, b) / ld(Db, d, 0, b))
    for i in range(n - 1, -1, -1):  # L^T qdd = y
        x = at(nn + i)
        for k in range(i + 1, n):
            e, y = at(k * n + i), at(nn + k)
            for b in range(UB):
                st(Db, x, 0, b, ld(Db, x, 0, b) - ld(Db, e, 0, b) * ld(Db, y, 0, b))
        d = at(i * n + i)
        for b in range(UB):
            st(Db, x, 0, b, ld(Db, x, 0, b) / ld(Db, d, 0, b))


@njit(cache=True)
def fd_rows(Q, QD, TAU, geom, flags, inertial, g, FEXT, out, status, lo, hi):
    """Rows lo..hi-1 of forward dynamics, BLOCK at a time (``fd_block``)."""
    n = Q.shape[1]
    buf = np.empty((n + 2) * ROWS * BLOCK)
    Pb = np.empty(3 * BLOCK)
    Db = np.empty((n * n + n + 2) * BLOCK)
    base_rows(buf, geom, g)
    for b in range(lo, hi, BLOCK):
        fd_block(Q, QD, TAU, geom, flags, inertial, FEXT, out, status, b, min(hi, b + BLOCK),
                 buf, Pb, Db)  # fmt: skip


@njit(cache=True, parallel=True)
def rnea_batch(Q, QD, QDD, geom, flags, inertial, g, FEXT, out):
    """Inverse dynamics over the rows of ``(N, n)`` batches (``rnea_rows``, in chunks on the
    threads); ``FEXT`` is ``(N, 6)`` or ``(1, 6)`` (one wrench for all rows). Returns 1 + the
    index of the first failed row, 0 if none."""
    N = Q.shape[0]
    status = np.zeros(N, dtype=np.int64)
    chunks, size = chunking(N)
    if chunks == 1:  # a small batch, on the calling thread
        rnea_rows(Q, QD, QDD, geom, flags, inertial, g, FEXT, out, status, 0, N)
    else:
        for c in prange(chunks):
            lo, hi = c * size, min(N, (c + 1) * size)
            rnea_rows(Q, QD, QDD, geom, flags, inertial, g, FEXT, out, status, lo, hi)
    return first_bad(status)


@njit(cache=True, parallel=True)
def fd_batch(Q, QD, TAU, geom, flags, inertial, g, FEXT, out):
    """Forward dynamics over the rows of ``(N, n)`` batches (``fd_rows``), as ``rnea_batch``;
    a failed row is one whose ``D`` is not positive definite (the caller checks the inputs)."""
    N = Q.shape[0]
    status = np.zeros(N, dtype=np.int64)
    chunks, size = chunking(N)
    if chunks == 1:  # a small batch, on the calling thread
        fd_rows(Q, QD, TAU, geom, flags, inertial, g, FEXT, out, status, 0, N)
    else:
        for c in prange(chunks):
            lo, hi = c * size, min(N, (c + 1) * size)
            fd_rows(Q, QD, TAU, geom, flags, inertial, g, FEXT, out, status, lo, hi)
    return first_bad(status)


def newton_euler_batch(forward, Q, QD, X, geom, flags, inertial, g, FEXT, out):
    """``fd_batch`` (``forward``, ``X = tau``) or ``rnea_batch`` (``X = qdd``): two kernels,
    so that a program that only needs one compiles only that one."""
    kernel = fd_batch if forward else rnea_batch
    return kernel(Q, QD, X, geom, flags, inertial, g, FEXT, out)


# ----------------------------------------------------------- Christoffel symbols c_ijk
@njit(cache=True)
def christoffel_into(q, geom, flags, inertial, out):
    """``out[i, j, k] = c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)``, shape (n, n, n).

    The derivatives of ``D_kj = S_k^T Ic_j S_j`` (k <= j, ``Ic_j = I_j + ... + I_n``) are exact:
    moving joint i turns everything beyond it, ``dS_j/dq_i = S_i x S_j`` (i < j) and
    ``dIc/dq_i = S_i x* Ic - Ic (S_i x)``. For k <= j this gives

    - i <= k:      ``dD_kj/dq_i = 0`` (joint i carries links k.. rigidly)
    - k < i <= j:  ``-(S_i x S_k)^T Ic_j S_j``
    - j < i:       ``-(S_i x S_k)^T Ic_i S_j - (S_i x S_j)^T Ic_i S_k``
    """
    if not finite(q):
        return NOT_FINITE
    n = q.shape[0]
    si = np.empty((n, 22))
    D = np.empty((n, n))
    crba_core(q, geom, flags, inertial, si, D)  # S_i and the composite inertias Ic_i
    X = np.empty((n, n, 6))  # X[i, k] = S_i x S_k (i > k)
    G = np.empty((n, n, 6))  # G[i, j] = Ic_i S_j (j <= i); G[j, j] = Ic_j S_j
    for i in range(n):
        Si = row6(si, i)
        Ic = get10(si[:, 12:22], i)
        for k in range(i + 1):
            put6(G[i], k, inertia_apply(Ic, row6(si, k)))
            if k < i:
                put6(X[i], k, motion_cross(Si, row6(si, k)))
    dD = np.zeros((n, n, n))  # dD[i, k, j] = dD_kj / dq_i
    for k in range(n):
        for j in range(k, n):
            for i in range(k + 1, n):
                if i <= j:
                    v = -dot6(row6(X[i], k), row6(G[j], j))
                else:
                    v = -dot6(row6(X[i], k), row6(G[i], j)) - dot6(row6(X[i], j), row6(G[i], k))
                dD[i, k, j] = v
                dD[i, j, k] = v
    for i in range(n):
        for j in range(n):
            for k in range(n):
                out[i, j, k] = 0.5 * (dD[i, k, j] + dD[j, k, i] - dD[k, i, j])
    return 0


def christoffel_one(q, model, out):
    geom, flags, inertial, _, _, _ = unpack(model)
    if not shapes_ok(flags.shape[0], q, out[0], out[0, 0], out):
        return BAD_SHAPE
    return christoffel_into(q, geom, flags, inertial, out)


def christoffel_c(model, out, a, b, c, n):
    """``christoffel_one`` for the C caller."""
    geom, flags, inertial, _, _, _ = unpack(carray(model, pack_size(n)))
    return christoffel_into(carray(a, n), geom, flags, inertial, carray(out, (n, n, n)))


@njit(cache=True, parallel=True)
def christoffel_batch(Q, geom, flags, inertial, out):
    N = Q.shape[0]
    bad = np.zeros(N, dtype=np.int64)
    if N < SERIAL_BELOW:
        for b in range(N):
            bad[b] = christoffel_into(Q[b], geom, flags, inertial, out[b])
    else:
        for b in prange(N):
            bad[b] = christoffel_into(Q[b], geom, flags, inertial, out[b])
    return first_bad(bad)


# --------------------------------------------------------------------- Coriolis matrix C
@njit(cache=True, inline="always")
def rate_apply(P, X, transpose):
    """``B X`` (or ``B^T X``) for the composite Coriolis factor ``B = 1/2 (dI/dt + hbar)``
    stored in ``P = (dh (3), dI_O (6), p (3), L (3))``: ``dI/dt`` has the structure of a
    spatial inertia with zero mass (first moment rate ``dh``, ``dI_O``), ``hbar`` is the
    skew matrix with ``hbar V = V x* [p; L]`` (the momentum ``[p; L]``)."""
    sgn = -1.0 if transpose else 1.0
    xv0, xv1, xv2, xw0, xw1, xw2 = X[0], X[1], X[2], X[3], X[4], X[5]
    a = cross(P[0] + sgn * P[9], P[1] + sgn * P[10], P[2] + sgn * P[11], xw0, xw1, xw2)
    b = cross(P[0] - sgn * P[9], P[1] - sgn * P[10], P[2] - sgn * P[11], xv0, xv1, xv2)
    c = cross(P[12], P[13], P[14], xw0, xw1, xw2)
    return (
        -0.5 * a[0],
        -0.5 * a[1],
        -0.5 * a[2],
        0.5 * (b[0] + P[3] * xw0 + P[6] * xw1 + P[7] * xw2 - sgn * c[0]),
        0.5 * (b[1] + P[6] * xw0 + P[4] * xw1 + P[8] * xw2 - sgn * c[1]),
        0.5 * (b[2] + P[7] * xw0 + P[8] * xw1 + P[5] * xw2 - sgn * c[2]),
    )


@njit(cache=True, inline="always")
def link_rates(B, V):
    """What link l adds to the Coriolis factor ``P`` of ``rate_apply`` (15 numbers), from its
    spatial inertia ``B = (m, h, I_O)`` and twist ``V = [v; w]``, both at the reference point:
    ``dI/dt`` (the inertia is carried along by the link's motion), its first moment's rate
    ``m v + w x h`` and ``dI_O = [w]x I_O - I_O [w]x + 2 (h . v) 1 - v h^T - h v^T``, then the
    momentum ``[p; L] = I V``."""
    m, hx, hy, hz = B[0], B[1], B[2], B[3]
    vx, vy, vz, wx, wy, wz = V
    wh = cross(wx, wy, wz, hx, hy, hz)
    xx, yy, zz, xy, xz, yz = B[4], B[5], B[6], B[7], B[8], B[9]
    # K = [w]x I_O (row r of [w]x times the columns of I_O), dI_O = K + K^T + ...
    k00 = wy * xz - wz * xy
    k01 = wy * yz - wz * yy
    k02 = wy * zz - wz * yz
    k10 = wz * xx - wx * xz
    k11 = wz * xy - wx * yz
    k12 = wz * xz - wx * zz
    k20 = wx * xy - wy * xx
    k21 = wx * yy - wy * xy
    k22 = wx * yz - wy * xz
    hv = 2.0 * (hx * vx + hy * vy + hz * vz)
    p = inertia_apply(B, V)  # momentum [p; L] about the reference point
    return (
        m * vx + wh[0], m * vy + wh[1], m * vz + wh[2],
        2.0 * k00 + hv - 2.0 * vx * hx,
        2.0 * k11 + hv - 2.0 * vy * hy,
        2.0 * k22 + hv - 2.0 * vz * hz,
        k01 + k10 - vx * hy - hx * vy,
        k02 + k20 - vx * hz - hx * vz,
        k12 + k21 - vy * hz - hy * vz,
        p[0], p[1], p[2], p[3], p[4], p[5],
    )  # fmt: skip


@njit(cache=True, inline="always")
def coriolis_factors(Ic, P, S, Sd):
    """Column j's factors, from the composites ``Ic_j`` (10 numbers) and ``P_j`` (15, the
    Coriolis factor ``Bc_j``), ``S_j`` and ``dS_j/dt``: ``Phi_j = Ic_j dS_j + Bc_j S_j``,
    ``F_j = Ic_j S_j`` and ``Psi_j = Bc_j^T S_j``."""
    Phi = add6(inertia_apply(Ic, Sd), rate_apply(P, S, False))
    return Phi, inertia_apply(Ic, S), rate_apply(P, S, True)


@njit(cache=True, inline="always")
def coriolis_entries(Sk, Sdk, Phi, F, Psi):
    """``(C_kj, C_jk)`` for k <= j from ``S_k``, ``dS_k/dt`` and column j's factors
    (``coriolis_factors``): ``S_k^T Phi_j`` and ``F_j^T dS_k + Psi_j^T S_k``."""
    return dot6(Sk, Phi), dot6(F, Sdk) + dot6(Psi, Sk)


@njit(cache=True)
def coriolis_into(q, qd, geom, flags, inertial, out, w):
    """``out = C(q, qd)``, shape (n, n), the Christoffel form ``C_kj = sum_i c_ijk qd_i``.

    With ``K = 1/2 sum_l V_l^T I_l V_l``, ``C = sum_l J_l^T (I_l dJ_l/dt + B_l J_l)`` where
    ``B_l = 1/2 (dI_l/dt + hbar(I_l V_l))`` (symmetric part ``dI_l/dt / 2``, so that
    ``dD/dt - 2C`` is skew-symmetric). Summing over links as in the CRBA, with composite
    ``Ic_m`` and ``Bc_m`` and ``dS_j/dt = V_j x S_j``:

    - k <= j: ``C_kj = S_k^T (Ic_j dS_j + Bc_j S_j)``
    - k > j:  ``C_kj = (Ic_k S_k)^T dS_j + (Bc_k^T S_k)^T S_j``

    ``w`` (n, 37) holds, per joint, ``S``, ``dS/dt``, the link's inertia (12..21) and its
    ``link_rates`` (22..36); inward, 12..36 become the composites of links j.. n.
    """
    if not (finite(q) and finite(qd)):
        return NOT_FINITE
    n = q.shape[0]
    P = origin(walk(q, geom, flags, w))  # the reference point, as in ``outward``
    V = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(n):
        S, Ti = link_at(w, i, flags, P)
        B = link_inertia(Ti, inertial, i)
        V = axpy6(qd[i], S, V)
        L = link_rates(B, V)
        put6(w, i, S)
        put6(w, i, motion_cross(V, S), 6)
        put10(w, i, B, 12)
        put6(w, i, L[0:6], 22)
        put6(w, i, L[6:12], 28)
        w[i, 34], w[i, 35], w[i, 36] = L[12], L[13], L[14]
    for j in range(n - 1, -1, -1):
        if j < n - 1:  # composites of links j+1 .. n
            for r in range(12, 37):
                w[j, r] += w[j + 1, r]
        P = (
            w[j, 22], w[j, 23], w[j, 24], w[j, 25], w[j, 26], w[j, 27], w[j, 28],
            w[j, 29], w[j, 30], w[j, 31], w[j, 32], w[j, 33], w[j, 34], w[j, 35], w[j, 36],
        )  # fmt: skip
        Sd = (w[j, 6], w[j, 7], w[j, 8], w[j, 9], w[j, 10], w[j, 11])
        Phi, F, Psi = coriolis_factors(get10(w[:, 12:22], j), P, row6(w, j), Sd)
        for k in range(j + 1):
            Sdk = (w[k, 6], w[k, 7], w[k, 8], w[k, 9], w[k, 10], w[k, 11])
            c_kj, c_jk = coriolis_entries(row6(w, k), Sdk, Phi, F, Psi)
            if k < j:  # row j, column k < j
                out[j, k] = c_jk
            out[k, j] = c_kj
    return 0


def coriolis_one(q, qd, model, out):
    geom, flags, inertial, _, _, w = unpack(model)
    if not shapes_ok(flags.shape[0], q, qd, out[0], out):
        return BAD_SHAPE
    return coriolis_into(q, qd, geom, flags, inertial, out, w)


def coriolis_c(model, out, a, b, c, n):
    """``coriolis_one`` for the C caller."""
    geom, flags, inertial, _, _, w = unpack(carray(model, pack_size(n)))
    q, qd = carray(a, n), carray(b, n)
    return coriolis_into(q, qd, geom, flags, inertial, carray(out, (n, n)), w)


# The batch computes C for BLOCK configurations at a time in SIMD lanes, as the RNEA's
# (``rnea_block``): the same walk (``walk_block``, into rows of ``buf`` laid out as there),
# then ``coriolis_into``'s steps, each a loop over the lanes, into rows of a second scratch
# ``cb``: CROWS rows per joint, one block of them before the first joint (the base: V = 0)
# and one after the last (zero composites).
CROWS = 61
C_S, C_SD, C_B, C_P, C_V, C_PHI, C_F, C_PSI = 0, 6, 12, 22, 37, 43, 49, 55
# C_S: S_j (6); C_SD: dS_j/dt (6); C_B: the link's spatial inertia (10), inward the composite
# Ic_j; C_P: its ``link_rates`` (15), inward the composite; C_V: V_j (6); C_PHI, C_F, C_PSI:
# column j's factors (``coriolis_factors``). C_B..C_P+14 are the 25 rows that add up inward.
KC = np.uint64(CROWS) * UB  # from one joint's rows to the next joint's


@njit(cache=True, inline="always")
def coriolis_lane(buf, cb, b, r, rc, Pb, I, prismatic):
    """One lane of ``coriolis_into``'s outward step at joint i+1, its rows at r (``buf``) and
    rc (``cb``): S and the link's frame at the reference point (rows 0..2 of ``Pb``), its
    inertia, ``V_i = V_{i-1} + S_i qd_i``, ``dS_i/dt = V_i x S_i`` and its ``link_rates``."""
    P = (Pb[b], Pb[UB + b], Pb[np.uint64(2) * UB + b])
    S, T = at_point(
        ld3(buf, r, R_ZO, b), ld3(buf, r, R_ZO + 3, b), ld12(buf, r, R_T, b), P, prismatic
    )
    B = spatial_inertia(T, I)
    V = axpy6(ld(buf, r, R_QD, b), S, ld6(cb, rc - KC, C_V, b))
    L = link_rates(B, V)
    st6(cb, rc, C_S, b, S)
    st6(cb, rc, C_SD, b, motion_cross(V, S))
    st6(cb, rc, C_B, b, B[0:6])
    st3(cb, rc, C_B + 6, b, B[6:9])
    st(cb, rc, C_B + 9, b, B[9])
    st6(cb, rc, C_P, b, L[0:6])
    st6(cb, rc, C_P + 6, b, L[6:12])
    st3(cb, rc, C_P + 12, b, L[12:15])
    st6(cb, rc, C_V, b, V)


@njit(cache=True, inline="always")
def factors_lane(cb, b, rc):
    """One lane of the inward step at the joint whose rows start at rc: its 25 rows C_B..
    C_P+14 become the composites (plus the next joint's: those of links j+1.. n, zero after
    the last joint), then ``coriolis_factors``."""
    a = add6(ld6(cb, rc, C_B, b), ld6(cb, rc + KC, C_B, b))
    c = add6(ld6(cb, rc, C_B + 6, b), ld6(cb, rc + KC, C_B + 6, b))
    d = add6(ld6(cb, rc, C_B + 12, b), ld6(cb, rc + KC, C_B + 12, b))
    e = add6(ld6(cb, rc, C_B + 18, b), ld6(cb, rc + KC, C_B + 18, b))
    x = ld(cb, rc, C_B + 24, b) + ld(cb, rc + KC, C_B + 24, b)
    st6(cb, rc, C_B, b, a)
    st6(cb, rc, C_B + 6, b, c)
    st6(cb, rc, C_B + 12, b, d)
    st6(cb, rc, C_B + 18, b, e)
    st(cb, rc, C_B + 24, b, x)
    Ic, P = a + c[0:4], c[4:6] + d + e + (x,)
    Phi, F, Psi = coriolis_factors(Ic, P, ld6(cb, rc, C_S, b), ld6(cb, rc, C_SD, b))
    st6(cb, rc, C_PHI, b, Phi)
    st6(cb, rc, C_F, b, F)
    st6(cb, rc, C_PSI, b, Psi)


@njit(cache=True)
def coriolis_block(Q, QD, geom, flags, inertial, out, status, lo, hi, buf, cb, ob, Pb):
    """``coriolis_into`` for rows lo..hi-1 (at most BLOCK) of the batch, in SIMD lanes.
    ``buf`` holds ``(n + 1) ROWS`` rows of BLOCK and ``cb`` ``(n + 2) CROWS``, the base's
    and the zero composites after the last joint set by ``coriolis_rows``; ``ob`` n^2 rows
    (C, row-major), ``Pb`` 3."""
    n = Q.shape[1]
    m = hi - lo
    ok = lanes_in(buf, Q, ROWS + R_Q, ROWS, lo, m)  # the block's inputs into rows
    ok &= lanes_in(buf, QD, ROWS + R_QD, ROWS, lo, m)
    if not ok:
        mark_not_finite(status, lo, m, Q, QD, QD)
    walk_block(buf, geom, flags, n)
    ref_point(buf, Pb, n)
    for i in range(n):  # outward
        I = inertial_row(inertial, i)
        r, rc = at((i + 1) * ROWS), at((i + 1) * CROWS)
        prismatic = flags[i] & PRISMATIC != 0
        for b in range(UB):
            coriolis_lane(buf, cb, b, r, rc, Pb, I, prismatic)
    for j in range(n - 1, -1, -1):  # inward: the composites and column j's factors
        rc = at((j + 1) * CROWS)
        for b in range(UB):
            factors_lane(cb, b, rc)
    for j in range(n):  # the entries (k, j) and (j, k), k <= j, into the rows of ob
        rj = at((j + 1) * CROWS)
        for k in range(j + 1):
            rk, up, low = at((k + 1) * CROWS), at(k * n + j), at(j * n + k)
            for b in range(UB):
                c_kj, c_jk = coriolis_entries(ld6(cb, rk, C_S, b), ld6(cb, rk, C_SD, b),
                                              ld6(cb, rj, C_PHI, b), ld6(cb, rj, C_F, b),
                                              ld6(cb, rj, C_PSI, b))  # fmt: skip
                ob[low + b] = c_jk  # for k = j, overwritten by C_jj just below
                ob[up + b] = c_kj
    nn = np.uint64(n * n)
    flat = out.reshape(out.shape[0] * n * n)  # the rows of C, one after another
    for b in range(UB):
        if b < m:
            rb = (np.uint64(lo) + b) * nn
            for e in range(nn):
                flat[rb + e] = ob[e * UB + b]


@njit(cache=True)
def coriolis_rows(Q, QD, geom, flags, inertial, out, bad, lo, hi):
    """Rows lo..hi-1 of the Coriolis matrix, BLOCK at a time (``coriolis_block``)."""
    n = Q.shape[1]
    buf = np.empty((n + 1) * ROWS * BLOCK)
    cb = np.empty((n + 2) * CROWS * BLOCK)
    ob = np.empty(n * n * BLOCK)
    Pb = np.empty(3 * BLOCK)
    T0, z = tf(geom[0]), np.uint64(0)
    zero, last = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), at((n + 1) * CROWS)
    for b in range(UB):  # the base's rows: its frame and V = 0; no composite after link n
        st12(buf, z, R_T, b, T0)
        st6(cb, z, C_V, b, zero)
        for k in range(C_B, C_P + 15):
            st(cb, last, k, b, 0.0)
    for b in range(lo, hi, BLOCK):
        coriolis_block(Q, QD, geom, flags, inertial, out, bad, b, min(hi, b + BLOCK), buf, cb,
                       ob, Pb)  # fmt: skip


@njit(cache=True, parallel=True)
def coriolis_batch(Q, QD, geom, flags, inertial, out):
    N = Q.shape[0]
    bad = np.zeros(N, dtype=np.int64)
    chunks, size = chunking(N)
    if chunks == 1:
        coriolis_rows(Q, QD, geom, flags, inertial, out, bad, 0, N)
    else:
        for c in prange(chunks):
            lo = c * size
            coriolis_rows(Q, QD, geom, flags, inertial, out, bad, lo, min(N, lo + size))
    return first_bad(bad)


# ------------------------------------------------------------------------------ energies
@njit(cache=True)
def energy_into(q, qd, geom, flags, inertial, g, out):
    """``out = [K, P]``: kinetic energy ``1/2 sum_i (V_i^T I_i V_i + armature_i qd_i^2)`` and
    potential energy ``P = -sum_i m_i g . c_i`` (zero with every centre of mass at the world
    origin)."""
    if not (finite(q) and finite(qd)):
        return NOT_FINITE
    T = tf(geom[0])
    V = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    K = 0.0
    P = 0.0
    for i in range(q.shape[0]):
        T = enter_joint(T, geom, flags, i)
        S = joint_twist(T, flags[i] & PRISMATIC)
        T = leave_joint(T, geom, flags, i, q[i])
        V = axpy6(qd[i], S, V)
        B = link_inertia(T, inertial, i)
        K += 0.5 * (dot6(V, inertia_apply(B, V)) + inertial[i, 10] * qd[i] * qd[i])
        P -= B[1] * g[0] + B[2] * g[1] + B[3] * g[2]  # -m g . c, with h = m c
    out[0] = K
    out[1] = P
    return 0


@njit(cache=True, parallel=True)
def energy_batch(Q, QD, geom, flags, inertial, g, out):
    N = Q.shape[0]
    bad = np.zeros(N, dtype=np.int64)
    if N < SERIAL_BELOW:
        for b in range(N):
            bad[b] = energy_into(Q[b], QD[b], geom, flags, inertial, g, out[b])
    else:
        for b in prange(N):
            bad[b] = energy_into(Q[b], QD[b], geom, flags, inertial, g, out[b])
    return first_bad(bad)
