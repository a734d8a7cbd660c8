"""Small vectors for the kernels: 3-vectors, rigid transforms, twists, wrenches, inertias.

Inside a kernel every one of these is a tuple of floats, so that LLVM keeps it in
registers and a walk along the chain allocates nothing:

- a 3-vector ``(x, y, z)``;
- a rigid transform ``T = [[R, p], [0, 1]]`` as its top three rows, 12 numbers
  ``(r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz)``;
- a twist ``V = [v; omega]`` and a wrench ``F = [f; n]``, 6 numbers each (linear part
  first, as in the notes), both taken about one reference point in world axes;
- a spatial inertia about that point, ``(m, h, I_O)``: 10 numbers, mass ``m``, first moment
  ``h = m c`` (``c`` the centre of mass from the point) and the rotational inertia about
  the point ``I_O = I_c + m (|c|^2 1 - c c^T)``, stored as ``xx, yy, zz, xy, xz, yz``.

The names follow Featherstone's spatial algebra: ``V x X`` (motion cross product, how a
twist X fixed in a body moving with twist V changes) and ``V x* F`` (force cross product).
"""

from __future__ import annotations

from numba.extending import overload

from .compile import jit

# ----------------------------------------------------------------------------- 3-vectors


@jit(inline="always")
def add(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


@jit(inline="always")
def sub(a, b):
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


@jit(inline="always")
def scale(s, a):
    return s * a[0], s * a[1], s * a[2]


@jit(inline="always")
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit(inline="always")
def cross(a, b):
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@jit(inline="always")
def vec3(a, r, i):
    """``a[r, i:i + 3]``, as a 3-vector (reading a 2-d array by row and column, rather than
    through a view of the row: a view costs a reference count in and out)."""
    return a[r, i], a[r, i + 1], a[r, i + 2]


# ---------------------------------------------------------------------- rigid transforms


@jit(inline="always")
def transform(a, r, i):
    """The transform stored in ``a[r, i:i + 12]`` (top three rows, row by row)."""
    return (
        a[r, i], a[r, i + 1], a[r, i + 2], a[r, i + 3],
        a[r, i + 4], a[r, i + 5], a[r, i + 6], a[r, i + 7],
        a[r, i + 8], a[r, i + 9], a[r, i + 10], a[r, i + 11],
    )  # fmt: skip


@jit
def compose(A, B):
    """``A @ B``."""
    return (
        A[0] * B[0] + A[1] * B[4] + A[2] * B[8],
        A[0] * B[1] + A[1] * B[5] + A[2] * B[9],
        A[0] * B[2] + A[1] * B[6] + A[2] * B[10],
        A[0] * B[3] + A[1] * B[7] + A[2] * B[11] + A[3],
        A[4] * B[0] + A[5] * B[4] + A[6] * B[8],
        A[4] * B[1] + A[5] * B[5] + A[6] * B[9],
        A[4] * B[2] + A[5] * B[6] + A[6] * B[10],
        A[4] * B[3] + A[5] * B[7] + A[6] * B[11] + A[7],
        A[8] * B[0] + A[9] * B[4] + A[10] * B[8],
        A[8] * B[1] + A[9] * B[5] + A[10] * B[9],
        A[8] * B[2] + A[9] * B[6] + A[10] * B[10],
        A[8] * B[3] + A[9] * B[7] + A[10] * B[11] + A[11],
    )


@jit
def turn_about_z(T, c, s):
    """``T @ Rz(angle)`` for the angle with cosine c and sine s: x and y turn, z stays."""
    return (
        c * T[0] + s * T[1], c * T[1] - s * T[0], T[2], T[3],
        c * T[4] + s * T[5], c * T[5] - s * T[4], T[6], T[7],
        c * T[8] + s * T[9], c * T[9] - s * T[8], T[10], T[11],
    )  # fmt: skip


@jit
def slide_along_z(T, d):
    """``T @ Tz(d)``: the origin moves by d along T's own z axis."""
    return (
        T[0], T[1], T[2], T[3] + d * T[2],
        T[4], T[5], T[6], T[7] + d * T[6],
        T[8], T[9], T[10], T[11] + d * T[10],
    )  # fmt: skip


@jit
def dh_step(T, c, s, d, a, ca, sa):
    """``T @ Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (standard DH; ``c, s`` of theta, ``ca, sa`` of
    alpha): the new x axis is ``c x + s y``; with ``u = c y - s x`` the new y and z axes are
    ``ca u + sa z`` and ``ca z - sa u``; the origin moves by ``d z + a x'``."""
    x = (c * T[0] + s * T[1], c * T[4] + s * T[5], c * T[8] + s * T[9])
    u = (c * T[1] - s * T[0], c * T[5] - s * T[4], c * T[9] - s * T[8])
    z = (T[2], T[6], T[10])
    return (
        x[0], ca * u[0] + sa * z[0], ca * z[0] - sa * u[0], T[3] + d * z[0] + a * x[0],
        x[1], ca * u[1] + sa * z[1], ca * z[1] - sa * u[1], T[7] + d * z[1] + a * x[1],
        x[2], ca * u[2] + sa * z[2], ca * z[2] - sa * u[2], T[11] + d * z[2] + a * x[2],
    )  # fmt: skip


@jit
def mdh_enter(T, a, ca, sa, d):
    """``T @ Rx(alpha) Tx(a) Tz(d)`` (modified DH, before the turn about the new z; ``ca, sa``
    of alpha): x stays, y and z turn about it, the origin moves by ``a x + d z'``."""
    y = (ca * T[1] + sa * T[2], ca * T[5] + sa * T[6], ca * T[9] + sa * T[10])
    z = (ca * T[2] - sa * T[1], ca * T[6] - sa * T[5], ca * T[10] - sa * T[9])
    return (
        T[0], y[0], z[0], T[3] + a * T[0] + d * z[0],
        T[4], y[1], z[1], T[7] + a * T[4] + d * z[1],
        T[8], y[2], z[2], T[11] + a * T[8] + d * z[2],
    )  # fmt: skip


@jit(inline="always")
def x_axis(T):
    return T[0], T[4], T[8]


@jit(inline="always")
def y_axis(T):
    return T[1], T[5], T[9]


@jit(inline="always")
def z_axis(T):
    return T[2], T[6], T[10]


@jit(inline="always")
def origin(T):
    return T[3], T[7], T[11]


@jit
def rotate(T, v):
    """``R v``: a free vector from T's axes to the axes on its left."""
    return (
        T[0] * v[0] + T[1] * v[1] + T[2] * v[2],
        T[4] * v[0] + T[5] * v[1] + T[6] * v[2],
        T[8] * v[0] + T[9] * v[1] + T[10] * v[2],
    )


@jit
def rotate_back(T, v):
    """``R^T v``: a free vector into T's axes."""
    return (
        T[0] * v[0] + T[4] * v[1] + T[8] * v[2],
        T[1] * v[0] + T[5] * v[1] + T[9] * v[2],
        T[2] * v[0] + T[6] * v[1] + T[10] * v[2],
    )


@jit
def apply(T, p):
    """``R p + o``: a point from T's frame to the frame on its left."""
    return add(rotate(T, p), origin(T))


@jit(inline="always")
def store(T, out, b):
    """Write T into the 4x4 array ``out[b]`` (``out (N, 4, 4)``)."""
    for r in range(3):
        for c in range(4):
            out[b, r, c] = T[4 * r + c]
    out[b, 3, 0] = 0.0
    out[b, 3, 1] = 0.0
    out[b, 3, 2] = 0.0
    out[b, 3, 3] = 1.0


# -------------------------------------------------------------------- twists and wrenches


@jit(inline="always")
def six(a, b):
    """``[a; b]`` from two 3-vectors."""
    return a[0], a[1], a[2], b[0], b[1], b[2]


@jit(inline="always")
def linear(X):
    return X[0], X[1], X[2]


@jit(inline="always")
def angular(X):
    return X[3], X[4], X[5]


@jit(inline="always")
def add6(a, b):
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]


@jit(inline="always")
def axpy6(s, a, b):
    """``s a + b``."""
    return (
        s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2],
        s * a[3] + b[3], s * a[4] + b[4], s * a[5] + b[5],
    )  # fmt: skip


@jit(inline="always")
def dot6(a, b):
    """``a^T b``: the power of a wrench on a twist, ``f . v + n . omega``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@jit
def joint_twist(z, o, P, prismatic):
    """``S``, the twist of everything beyond a joint with axis z through o when the joint
    moves at unit speed, about the point P: the notes' §3 column for that point,
    ``[z x (P - o); z]`` (revolute) or ``[z; 0]`` (prismatic)."""
    if prismatic:
        return six(z, (0.0, 0.0, 0.0))
    return six(cross(z, sub(P, o)), z)


@jit
def motion_cross(V, X):
    """``V x X = [omega x v_X + v x omega_X; omega x omega_X]``."""
    v, w = linear(V), angular(V)
    return six(add(cross(w, linear(X)), cross(v, angular(X))), cross(w, angular(X)))


@jit
def force_cross(V, F):
    """``V x* F = [omega x f; omega x n + v x f]``."""
    v, w = linear(V), angular(V)
    f, n = linear(F), angular(F)
    return six(cross(w, f), add(cross(w, n), cross(v, f)))


# ---------------------------------------------------------------------- spatial inertias


@jit(inline="always")
def spatial_inertia(T, m, c_local, I_local, P):
    """``(m, h, I_O)`` of a body with frame T (world pose), mass m, centre of mass
    ``c_local`` and inertia tensor ``I_local = (xx, yy, zz, xy, xz, yz)`` about it in T's
    axes, taken about the world point P: ``c = R c_local + o - P``,
    ``I_O = R I_local R^T + m (|c|^2 1 - c c^T)``."""
    c = sub(apply(T, c_local), P)
    xx, yy, zz, xy, xz, yz = I_local
    # columns of R I_local, then rows of (R I_local) R^T
    a = rotate(T, (xx, xy, xz))
    b = rotate(T, (xy, yy, yz))
    e = rotate(T, (xz, yz, zz))
    r0, r1, r2 = (T[0], T[4], T[8]), (T[1], T[5], T[9]), (T[2], T[6], T[10])  # R^T rows

    def world(i, j):  # (R I R^T)_ij = sum_k (R I)_ik R_jk
        return a[i] * r0[j] + b[i] * r1[j] + e[i] * r2[j]

    c2 = dot(c, c)
    return (
        m, m * c[0], m * c[1], m * c[2],
        world(0, 0) + m * (c2 - c[0] * c[0]),
        world(1, 1) + m * (c2 - c[1] * c[1]),
        world(2, 2) + m * (c2 - c[2] * c[2]),
        world(0, 1) - m * c[0] * c[1],
        world(0, 2) - m * c[0] * c[2],
        world(1, 2) - m * c[1] * c[2],
    )  # fmt: skip


@jit(inline="always")
def add_inertia(A, B):
    return (
        A[0] + B[0], A[1] + B[1], A[2] + B[2], A[3] + B[3], A[4] + B[4],
        A[5] + B[5], A[6] + B[6], A[7] + B[7], A[8] + B[8], A[9] + B[9],
    )  # fmt: skip


@jit(inline="always")
def inertia_times(M, V):
    """``M V``: the momentum ``[m v - h x omega; h x v + I_O omega]`` of a body with spatial
    inertia M moving with twist V (or the wrench ``M A`` for an acceleration A)."""
    m, h = M[0], (M[1], M[2], M[3])
    v, w = linear(V), angular(V)
    Iw = (
        M[4] * w[0] + M[7] * w[1] + M[8] * w[2],
        M[7] * w[0] + M[5] * w[1] + M[9] * w[2],
        M[8] * w[0] + M[9] * w[1] + M[6] * w[2],
    )
    return six(sub(scale(m, v), cross(h, w)), add(cross(h, v), Iw))


@jit(inline="always")
def inertia_row(a, r):
    """The spatial inertia stored in ``a[r, 0:10]``."""
    return (
        a[r, 0], a[r, 1], a[r, 2], a[r, 3], a[r, 4],
        a[r, 5], a[r, 6], a[r, 7], a[r, 8], a[r, 9],
    )  # fmt: skip


def put(a, r, i, x):
    """``a[r, i:i + len(x)] = x`` for a tuple x: ``a[r, i] = x[0]``, ``a[r, i + 1] = x[1]``
    ... (written out for each length, so that the entries need not have one type: a
    spatial inertia's mass is a float where its other entries are Lanes)."""
    for k in range(len(x)):
        a[r, i + k] = x[k]


@overload(put, inline="always")
def _put(a, r, i, x):
    lines = [f"    a[r, i + {k}] = x[{k}]" for k in range(len(x))]
    namespace: dict = {}
    exec("def put(a, r, i, x):\n" + "\n".join(lines), namespace)
    return namespace["put"]


@jit(inline="always")
def vec6(a, r, i=0):
    """The twist or wrench stored in ``a[r, i:i + 6]``."""
    return a[r, i], a[r, i + 1], a[r, i + 2], a[r, i + 3], a[r, i + 4], a[r, i + 5]
