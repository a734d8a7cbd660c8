"""Compiled kinematics of a serial chain: forward kinematics and the geometric Jacobian.

Each joint of the packed chain is ``T_{i-1,i} = pre_i @ M_i(q_i) @ post_i`` (see
:mod:`armkit.model`). ``geom`` has shape ``(2n + 2, 4, 4)``: ``[base, pre_1, post_1, ...,
pre_n, post_n, tool]``; ``flags[i]`` holds the PRISMATIC, HAS_PRE and HAS_POST bits of
joint i+1, and DH_STANDARD or DH_MODIFIED when its factors are a DH row's. A DH joint takes
a fused step that reads its numbers off those factors (``leave_joint``): about half the
arithmetic of two general 4x4 products. Any other joint takes the general step.

Inside the kernels a rigid transform is a tuple of its top three rows,
``(r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz)``: LLVM keeps it in registers,
so walking the chain allocates nothing.

Each quantity has one implementation, ``*_into(q, ..., out)`` for one configuration; the
``*_batch`` kernels run it over the rows of a ``(N, n)`` batch, in parallel from
``PARALLEL_FROM`` rows on. Every kernel returns a status: 0 when all joint values were
finite, otherwise 1 + the index of the first configuration that was not.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit, prange, types
from numba.extending import intrinsic

PRISMATIC, HAS_PRE, HAS_POST, DH_STANDARD, DH_MODIFIED = 1, 2, 4, 8, 16
# A smaller batch runs on one thread: waking the thread pool costs about as much as 30-60
# configurations, and on a busy machine a parallel launch can wait for a thread that the
# system has descheduled. (A batch's status array is np.empty, not np.zeros: in a
# parallel kernel np.zeros is one more parallel launch.)
PARALLEL_FROM = 64
# Axes in which a Jacobian is expressed.
WORLD, LOCAL, EE = 0, 1, 2
F64_PTR, I64_PTR = types.CPointer(types.float64), types.CPointer(types.int64)


# ---------------------------------------------------------------- transform tuples
@njit(cache=True, inline="always")
def tf(A):
    """The tuple of a 4x4 array."""
    return (
        A[0, 0], A[0, 1], A[0, 2], A[0, 3],
        A[1, 0], A[1, 1], A[1, 2], A[1, 3],
        A[2, 0], A[2, 1], A[2, 2], A[2, 3],
    )  # fmt: skip


@njit(cache=True, inline="always")
def tf_store(T, out):
    """Write a transform tuple into a 4x4 array."""
    for r in range(3):
        for c in range(4):
            out[r, c] = T[4 * r + c]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True, inline="always")
def tf_mul_t(T, B):
    """``T @ B`` for two transform tuples."""
    r0 = (
        T[0] * B[0] + T[1] * B[4] + T[2] * B[8],
        T[0] * B[1] + T[1] * B[5] + T[2] * B[9],
        T[0] * B[2] + T[1] * B[6] + T[2] * B[10],
        T[0] * B[3] + T[1] * B[7] + T[2] * B[11] + T[3],
    )
    r1 = (
        T[4] * B[0] + T[5] * B[4] + T[6] * B[8],
        T[4] * B[1] + T[5] * B[5] + T[6] * B[9],
        T[4] * B[2] + T[5] * B[6] + T[6] * B[10],
        T[4] * B[3] + T[5] * B[7] + T[6] * B[11] + T[7],
    )
    r2 = (
        T[8] * B[0] + T[9] * B[4] + T[10] * B[8],
        T[8] * B[1] + T[9] * B[5] + T[10] * B[9],
        T[8] * B[2] + T[9] * B[6] + T[10] * B[10],
        T[8] * B[3] + T[9] * B[7] + T[10] * B[11] + T[11],
    )
    return r0 + r1 + r2


@njit(cache=True, inline="always")
def tf_mul(T, B):
    """``T @ B`` for a tuple T and a 4x4 array B."""
    return tf_mul_t(T, tf(B))


# ------------------------------------------------------------------------ cos, sin
# cos_sin(x) is the C library's cos and sin to within 1.5 units of 2^-52 |value| (tested),
# without a function call: an inline polynomial keeps the chain walk in registers (a call
# makes LLVM spill the transform around it) and costs half as much. x = k pi/2 + r with
# |r| <= pi/4; pi/2 is split in three parts (33 + 33 + 53 bits), so k * PIO2_1 and
# k * PIO2_2 are exact for |k| < 2^20; |x| >= REDUCE_BELOW goes to the C library.
PIO2_1, PIO2_2, PIO2_3 = 1.5707963267341256, 6.077100506303966e-11, 2.0222662487959506e-21
TWO_OVER_PI = 0.6366197723675814
REDUCE_BELOW = 1e5
# Taylor coefficients (-1)^k / (2k+1)! and (-1)^k / (2k)!: on |r| <= pi/4 the first term
# left out is below 1e-19.
S1, S2, S3, S4, S5, S6, S7, S8 = ((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9))
C2, C3, C4, C5, C6, C7, C8 = ((-1) ** k / math.factorial(2 * k) for k in range(2, 9))


@njit(cache=True, inline="always")
def cos_sin(x):
    """``(cos x, sin x)``."""
    if not abs(x) < REDUCE_BELOW:
        return math.cos(x), math.sin(x)
    return cos_sin_near(x)


@njit(cache=True, inline="always")
def cos_sin_near(x):
    """``(cos x, sin x)`` for ``|x| < REDUCE_BELOW``: no branch and no call, so a loop of
    them over a block of configurations runs in SIMD lanes."""
    k = math.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
    z = r * r
    s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * (S6 + z * (S7 + z * S8)))))))
    c = 1.0 - 0.5 * z + z * z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * (C6 + z * (C7 + z * C8))))))
    j = int(k) & 3  # the quadrant: (cos, sin) of x = (c, s), (-s, c), (-c, -s), (s, -c)
    ce, se = (s, c) if j & 1 else (c, s)
    return ce * (1 - ((j + 1) & 2)), se * (1 - (j & 2))


# ------------------------------------------------------------------ steps along the chain
@njit(cache=True, inline="always")
def tf_rotz(T, c, s):
    """``T @ Rz``: rotate T about its own z axis by the angle with cosine c and sine s."""
    return (
        c * T[0] + s * T[1], c * T[1] - s * T[0], T[2], T[3],
        c * T[4] + s * T[5], c * T[5] - s * T[4], T[6], T[7],
        c * T[8] + s * T[9], c * T[9] - s * T[8], T[10], T[11],
    )  # fmt: skip


@njit(cache=True, inline="always")
def tf_slidez(T, d):
    """``T @ Tz(d)``: translate T along its own z axis."""
    return (
        T[0], T[1], T[2], T[3] + d * T[2],
        T[4], T[5], T[6], T[7] + d * T[6],
        T[8], T[9], T[10], T[11] + d * T[10],
    )  # fmt: skip


@njit(cache=True, inline="always")
def dh_step(T, c, s, d, a, ca, sa):
    """``T @ Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (``c, s`` of theta; ``ca, sa`` of alpha), row
    by row: the new x axis is ``x' = c x + s y``; with ``u = c y - s x``, the new y and z axes
    are ``ca u + sa z`` and ``ca z - sa u``; the origin moves by ``d z + a x'``."""
    x0, u0 = c * T[0] + s * T[1], c * T[1] - s * T[0]
    x1, u1 = c * T[4] + s * T[5], c * T[5] - s * T[4]
    x2, u2 = c * T[8] + s * T[9], c * T[9] - s * T[8]
    return (
        x0, ca * u0 + sa * T[2], ca * T[2] - sa * u0, T[3] + d * T[2] + a * x0,
        x1, ca * u1 + sa * T[6], ca * T[6] - sa * u1, T[7] + d * T[6] + a * x1,
        x2, ca * u2 + sa * T[10], ca * T[10] - sa * u2, T[11] + d * T[10] + a * x2,
    )  # fmt: skip


@njit(cache=True, inline="always")
def mdh_step(T, a, ca, sa, py, pz):
    """``T @ Rx(alpha) Tx(a) Tz(d)`` (``ca, sa`` of alpha; ``(a, py, pz) = (a, -d sa, d ca)``
    its translation), row by row: x stays, y and z turn about it, the origin moves."""
    return (
        T[0], ca * T[1] + sa * T[2], ca * T[2] - sa * T[1],
        T[3] + a * T[0] + py * T[1] + pz * T[2],
        T[4], ca * T[5] + sa * T[6], ca * T[6] - sa * T[5],
        T[7] + a * T[4] + py * T[5] + pz * T[6],
        T[8], ca * T[9] + sa * T[10], ca * T[10] - sa * T[9],
        T[11] + a * T[8] + py * T[9] + pz * T[10],
    )  # fmt: skip


@njit(cache=True)
def general_factor(T, A):
    """``T @ A`` for a joint's general factor A, compiled once rather than inlined into every
    walk along the chain (DH robots never call it; it would only add compile time)."""
    return tf_mul(T, A)


@njit(cache=True, inline="always")
def mdh_enter(A):
    """A modified-DH joint's numbers for ``enter_joint``, read off ``pre = Rx(alpha) Tx(a)
    Rz(theta) Tz(d)``: ``(a, cos alpha, sin alpha, -d sin alpha, d cos alpha)``."""
    return A[0, 3], A[2, 2], -A[1, 2], A[1, 3], A[2, 3]


@njit(cache=True, inline="always")
def mdh_turn(A):
    """``(cos theta, sin theta) = pre[0, 0], -pre[0, 1]`` of a modified-DH joint."""
    return A[0, 0], -A[0, 1]


@njit(cache=True, inline="always")
def dh_numbers(A):
    """A standard-DH joint's numbers, read off ``post = Rz(theta) Tz(d) Tx(a) Rx(alpha)``:
    ``(cos theta, sin theta, d, a, cos alpha, sin alpha)`` with ``cos theta, sin theta =
    post[0, 0], post[1, 0]``, ``a = post[0, 3] cos theta + post[1, 3] sin theta``, ``d =
    post[2, 3]``, ``cos alpha, sin alpha = post[2, 2], post[2, 1]``."""
    ct, st = A[0, 0], A[1, 0]
    return ct, st, A[2, 3], A[0, 3] * ct + A[1, 3] * st, A[2, 2], A[2, 1]


@njit(cache=True, inline="always")
def dh_leave(T, p, prismatic, qi, c, s):
    """The standard-DH step ``dh_step`` for the numbers ``p = dh_numbers(post)``, with the
    angle ``q + theta`` (revolute; ``c, s`` of q) or the offset ``q + d`` (prismatic; ``c, s
    = 1, 0``): the angle-sum formulas give the turn by q + theta."""
    ct, st, d, a, ca, sa = p
    d = d + qi if prismatic else d
    return dh_step(T, c * ct - s * st, s * ct + c * st, d, a, ca, sa)


@njit(cache=True, inline="always")
def mdh_leave(T, p, prismatic, qi, c, s):
    """The step left of a modified-DH joint after ``enter_joint``: a turn by ``q + theta``
    (``p = (cos theta, sin theta)``), or a slide by q and a turn by theta."""
    ct, st = p
    T = tf_slidez(T, qi) if prismatic else T
    return tf_rotz(T, c * ct - s * st, s * ct + c * st)


@njit(cache=True, inline="always")
def joint_move(T, prismatic, qi, c, s):
    """``T @ M(q)``: a slide along z by q or a turn about z (``c, s`` of q)."""
    return tf_slidez(T, qi) if prismatic else tf_rotz(T, c, s)


@njit(cache=True, inline="always")
def enter_joint(T, geom, flags, i):
    """From frame {i} to joint i+1's frame, before it moves: ``T @ pre_{i+1}``. Its z axis
    and origin are the notes' ``z_i`` and ``o_i`` (standard DH, where pre = I).

    For a modified-DH joint, ``pre = Rx(alpha) Tx(a) Rz(theta) Tz(d)``, this is ``T @
    Rx(alpha) Tx(a) Tz(d)``: the same z axis and origin, and ``leave_joint`` turns it by
    ``theta`` together with the joint's own rotation (``Rz(theta)`` commutes with ``Tz`` and
    with ``M(q)``)."""
    f = flags[i]
    if f & DH_MODIFIED:
        a, ca, sa, py, pz = mdh_enter(geom[1 + 2 * i])
        return mdh_step(T, a, ca, sa, py, pz)
    if f & HAS_PRE:
        return general_factor(T, geom[1 + 2 * i])
    return T


@njit(cache=True, inline="always")
def leave_joint(T, geom, flags, i, qi):
    """Move joint i+1 and carry T (from ``enter_joint``) on to frame {i+1}: ``T @ M(q_{i+1})
    @ post_{i+1}``. A DH joint's numbers are read off its factors (``dh_numbers``,
    ``mdh_turn``) and it takes the fused step (``dh_leave``, ``mdh_leave``)."""
    f = flags[i]
    prismatic = f & PRISMATIC
    c, s = (1.0, 0.0) if prismatic else cos_sin(qi)  # the joint's own turn
    if f & DH_STANDARD:
        return dh_leave(T, dh_numbers(geom[2 + 2 * i]), prismatic, qi, c, s)
    if f & DH_MODIFIED:
        return mdh_leave(T, mdh_turn(geom[1 + 2 * i]), prismatic, qi, c, s)
    T = joint_move(T, prismatic, qi, c, s)
    if f & HAS_POST:
        return general_factor(T, geom[2 + 2 * i])
    return T


@njit(cache=True, inline="always")
def z_axis(T):
    return T[2], T[6], T[10]


@njit(cache=True, inline="always")
def origin(T):
    return T[3], T[7], T[11]


@njit(cache=True, inline="always")
def finite(q):
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    return True


@njit(cache=True)
def first_bad(bad):
    for b in range(bad.shape[0]):
        if bad[b]:
            return b + 1
    return 0


# ------------------------------------------- one configuration from Python: a packed chain
# A call from Python pays numba's dispatcher per array argument (~0.05 us each), so the
# ``*_one`` kernels take the chain packed in one array, ``[geom, flags (int64 bits), n]``
# (``robot._chain``, made with the robot), and read views of it (``unpack_chain``). They
# are compiled for exactly ``ONE_SIG`` (``armkit.kinematics`` does it on first use):
# numba's dispatcher then rejects anything else (a list, float32, a read-only or strided
# array) with a TypeError, and the API takes its general path, which validates the input
# and says what is wrong.
ONE_SIG = "int64(float64[::1], float64[::1], float64[:, ::1])"  # (q, packed chain, out)
ONE_SIGS = {"fk": ONE_SIG, "jacobian": ONE_SIG}  # see armkit._fast.bind
BAD_SHAPE = 3


@intrinsic
def f64_at(typingctx, address):
    """A float64 pointer to a byte address (for ``carray``)."""
    return F64_PTR(types.uintp), _pointer_to(F64_PTR)


@intrinsic
def i64_at(typingctx, address):
    """An int64 pointer to a byte address (for ``carray``)."""
    return I64_PTR(types.uintp), _pointer_to(I64_PTR)


def _pointer_to(ptr_type):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(ptr_type))

    return codegen


@njit(cache=True, inline="always")
def address(a, k):
    """The byte address of ``a[k]`` (a contiguous float64 array), unsigned throughout (an
    unsigned plus a signed integer is a float in numba)."""
    return a.ctypes.data + np.uint64(8) * np.uint64(k)


@njit(cache=True, inline="always")
def unpack_chain(model):
    """``(geom, flags)``: views of a packed chain, ``carray``s at addresses inside
    ``model`` (which the caller holds for the call; a ``reshape`` costs ~20 ns a view)."""
    n = int(model[model.shape[0] - 1])
    geom = carray(f64_at(address(model, 0)), (2 * n + 2, 4, 4))
    flags = carray(i64_at(address(model, 32 * (n + 1))), n)
    return geom, flags


def fk_one(q, model, out):
    """``fk_into`` for a packed chain; ``out`` (4, 4). Compiled for ``ONE_SIG``."""
    geom, flags = unpack_chain(model)
    if q.shape[0] != flags.shape[0] or out.shape[0] != 4 or out.shape[1] != 4:
        return BAD_SHAPE
    return fk_into(q, geom, flags, out)


def jacobian_one(q, model, out):
    """``jacobian_ee_into`` for a packed chain; ``out`` (6, n). Compiled for ``ONE_SIG``."""
    geom, flags = unpack_chain(model)
    n = flags.shape[0]
    if q.shape[0] != n or out.shape[0] != 6 or out.shape[1] != n:
        return BAD_SHAPE
    return jacobian_into(q, geom, flags, n, geom[2 * n + 1], WORLD, out)


# The same two for the C caller (``armkit._fast``, compiled as cfuncs there): every array
# comes as a data pointer, the chain's n as the last argument; the caller has checked that
# each input holds n float64s and made the result.
def fk_c(model, out, a, b, c, n):
    geom, flags = unpack_chain(carray(model, 32 * (n + 1) + n + 1))
    return fk_into(carray(a, n), geom, flags, carray(out, (4, 4)))


def jacobian_c(model, out, a, b, c, n):
    geom, flags = unpack_chain(carray(model, 32 * (n + 1) + n + 1))
    return jacobian_into(carray(a, n), geom, flags, n, geom[2 * n + 1], WORLD, carray(out, (6, n)))


# ----------------------------------------------------------------------------- FK
@njit(cache=True)
def fk_into(q, geom, flags, out):
    """``out = T_world_ee = base @ A_1 ... A_n @ tool``, shape (4, 4)."""
    if not finite(q):
        return 1
    n = q.shape[0]
    T = tf(geom[0])
    for i in range(n):
        T = leave_joint(enter_joint(T, geom, flags, i), geom, flags, i, q[i])
    tf_store(tf_mul(T, geom[2 * n + 1]), out)
    return 0


@njit(cache=True)
def fk_all_into(q, geom, flags, out):
    """``out[k] = T_world_k`` for frames {0} (the base) ... {n}; shape (n+1, 4, 4)."""
    if not finite(q):
        return 1
    T = tf(geom[0])
    tf_store(T, out[0])
    for i in range(q.shape[0]):
        T = leave_joint(enter_joint(T, geom, flags, i), geom, flags, i, q[i])
        tf_store(T, out[i + 1])
    return 0


@njit(cache=True, parallel=True)
def fk_batch(Q, geom, flags, out):
    N = Q.shape[0]
    bad = np.empty(N, dtype=np.int64)
    if N < PARALLEL_FROM:
        for b in range(N):
            bad[b] = fk_into(Q[b], geom, flags, out[b])
    else:
        for b in prange(N):
            bad[b] = fk_into(Q[b], geom, flags, out[b])
    return first_bad(bad)


@njit(cache=True, parallel=True)
def fk_all_batch(Q, geom, flags, out):
    N = Q.shape[0]
    bad = np.empty(N, dtype=np.int64)
    if N < PARALLEL_FROM:
        for b in range(N):
            bad[b] = fk_all_into(Q[b], geom, flags, out[b])
    else:
        for b in prange(N):
            bad[b] = fk_all_into(Q[b], geom, flags, out[b])
    return first_bad(bad)


# ----------------------------------------------------------------------- Jacobian
@njit(cache=True)
def jacobian_into(q, geom, flags, k, X, axes, J):
    """The geometric Jacobian of the point ``P = T_world_k @ X`` (notes §3), ``J (6, n)``.

    ``X`` is a transform fixed to link k (``k = n, X = tool`` for the end effector). Column
    i is the velocity ``[v; omega]`` of P when joint i alone moves at unit speed:

    - revolute:  ``J_v_i = z_prev x (p - o_prev)``, ``J_w_i = z_prev``
    - prismatic: ``J_v_i = z_prev``,                 ``J_w_i = 0``

    where ``z_prev``, ``o_prev`` are joint i's axis and origin in the world frame
    (``z_{i-1}``, ``o_{i-1}`` of the notes). Columns of joints beyond k are zero.
    ``axes`` picks the frame J is expressed in: WORLD, LOCAL (the axes of P) or EE.
    """
    if not finite(q):
        return 1
    n = q.shape[0]
    T = tf(geom[0])
    for i in range(k):
        T = enter_joint(T, geom, flags, i)
        z_prev, o_prev = z_axis(T), origin(T)
        # Stash z_prev and o_prev in column i until the point p is known.
        for r in range(3):
            J[r, i] = o_prev[r]
            J[3 + r, i] = z_prev[r]
        T = leave_joint(T, geom, flags, i, q[i])
    P = tf_mul(T, X)
    p = origin(P)
    for i in range(k):
        z_prev = (J[3, i], J[4, i], J[5, i])
        if flags[i] & PRISMATIC:
            for r in range(3):
                J[r, i] = z_prev[r]
                J[3 + r, i] = 0.0
        else:
            d = (p[0] - J[0, i], p[1] - J[1, i], p[2] - J[2, i])  # o_n - o_prev
            J[0, i] = z_prev[1] * d[2] - z_prev[2] * d[1]  # z_prev x (o_n - o_prev)
            J[1, i] = z_prev[2] * d[0] - z_prev[0] * d[2]
            J[2, i] = z_prev[0] * d[1] - z_prev[1] * d[0]
    for i in range(k, n):
        for r in range(6):
            J[r, i] = 0.0
    if axes == LOCAL:
        rotate_into(J, P, k)
    elif axes == EE:
        for i in range(k, n):
            T = leave_joint(enter_joint(T, geom, flags, i), geom, flags, i, q[i])
        rotate_into(J, tf_mul(T, geom[2 * n + 1]), k)
    return 0


@njit(cache=True)
def jacobian_ee_into(q, geom, flags, J):
    """The end-effector Jacobian in world axes: ``jacobian_into`` with k = n, X = tool
    (fewer arguments, so a faster call from Python)."""
    n = q.shape[0]
    return jacobian_into(q, geom, flags, n, geom[2 * n + 1], WORLD, J)


@njit(cache=True, inline="always")
def rotate_into(J, T, k):
    """Express the first k columns in T's axes: ``J[:3] = R^T J[:3]``, ``J[3:] = R^T J[3:]``."""
    for i in range(k):
        for blk in range(0, 6, 3):
            x, y, z = J[blk, i], J[blk + 1, i], J[blk + 2, i]
            for r in range(3):
                J[blk + r, i] = T[r] * x + T[4 + r] * y + T[8 + r] * z


@njit(cache=True, parallel=True)
def jacobian_batch(Q, geom, flags, k, X, axes, out):
    N = Q.shape[0]
    bad = np.empty(N, dtype=np.int64)
    if N < PARALLEL_FROM:
        for b in range(N):
            bad[b] = jacobian_into(Q[b], geom, flags, k, X, axes, out[b])
    else:
        for b in prange(N):
            bad[b] = jacobian_into(Q[b], geom, flags, k, X, axes, out[b])
    return first_bad(bad)
