"""The inertial-parameter regressor: ``tau = Y(q, qd, qdd) pi`` (notes §5: the equations of
motion are linear in each link's mass, first moment and inertia).

Link i's parameters are taken **in its own frame {i}**, about its origin (what does not
change as the arm moves): ``pi_i = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz,
I_zz)``, with ``c`` the centre of mass in frame {i} and ``I`` the inertia tensor about the
origin of frame {i} in its axes (``I = I_c + m (|c|^2 1 - c c^T)``); then, when asked for,
joint i's viscous and Coulomb friction and its armature.

The walk is Newton-Euler's (armkit._kernels.dynamics): ``chain_at_point`` gives every
joint's twist ``S_j`` about P (the origin of frame {n}, world axes) and every link frame;
the outward pass (``outward_step``) gives each link's twist ``V_i`` and acceleration ``A_i``
(gravity as the base's upward acceleration). Moved to frame {i} (about its origin, in its
axes: ``w``, ``alpha`` and the classical acceleration ``a`` of the origin), the wrench link
i needs is linear in ``pi_i``:

    f = m a + alpha x h + w x (w x h)
    n = h x a + I alpha + w x (I w)                     (h = m c)

and joint j <= i carries it: ``tau_j += s_j^T [f; n]`` with ``s_j`` joint j's twist taken
about the same origin in the same axes (a wrench's power on a twist does not depend on
the point or the axes). So row j of link i's ten columns is ``s_j^T`` times the ten
columns of the wrench: written out below, each column as the notes would take the
partial derivative of ``s_j^T [f; n]``.
"""

from __future__ import annotations

from numba import carray

from .._boundary import BAD_SHAPE, RG_ARMATURE, RG_FRICTION, RG_INERTIAL
from .chain import joints, row, rows_fit
from .compile import jit
from .dynamics import base_acceleration, chain_at_point, outward_step, scratch
from .entry import N, entry, packed, rows
from .lanes import sign
from .spatial import (
    add,
    angular,
    cross,
    dot,
    linear,
    origin,
    put,
    rotate_back,
    scale,
    sub,
    transform,
    vec6,
)

#: The widths of a result's last axis: a link's inertial columns, with its joint's
#: armature, its friction, or both (armkit._boundary).
WITH_ARMATURE, WITH_FRICTION = RG_INERTIAL + RG_ARMATURE, RG_INERTIAL + RG_FRICTION
WITH_BOTH = RG_INERTIAL + RG_FRICTION + RG_ARMATURE
ZERO6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@jit(inline="always")
def in_link(T, o, X):
    """A twist X (about P, world axes) about the link frame T's origin and in its axes:
    ``[R^T (v + omega x o); R^T omega]``, o the origin from P."""
    return rotate_back(T, add(linear(X), cross(angular(X), o))), rotate_back(T, angular(X))


@jit(inline="always")
def link_motion(T, P, V, A):
    """``(o, w, alpha, a)`` of the link with frame T (world pose), twist V and acceleration
    A (about P): its origin from P, and in its own axes its angular velocity w and
    acceleration alpha and the classical acceleration a of its origin (the spatial one
    plus ``w x v``)."""
    o = sub(origin(T), P)
    v, w = in_link(T, o, V)
    a, alpha = in_link(T, o, A)
    return o, w, alpha, add(a, cross(w, v))


@jit(inline="always")
def parameter_columns(s_lin, s_ang, w, alpha, a):
    """``d(s^T [f; n]) / d pi_i``: the ten numbers of one joint's row for one link, from the
    joint's twist ``[s_lin; s_ang]`` and the link's motion, all in the link's frame."""
    # m: s_lin . a
    # h: s_lin . (alpha x h + w x (w x h)) + s_ang . (h x a)
    h = add(add(cross(s_lin, alpha), scale(dot(s_lin, w), w)),
            sub(cross(a, s_ang), scale(dot(w, w), s_lin)))  # fmt: skip
    # I: s_ang . (I alpha + w x (I w)) = s_ang^T I alpha + r^T I w, r = s_ang x w
    u, r = s_ang, cross(s_ang, w)
    return (
        dot(s_lin, a), h[0], h[1], h[2],
        u[0] * alpha[0] + r[0] * w[0],                                        # I_xx
        u[0] * alpha[1] + u[1] * alpha[0] + r[0] * w[1] + r[1] * w[0],        # I_xy
        u[0] * alpha[2] + u[2] * alpha[0] + r[0] * w[2] + r[2] * w[0],        # I_xz
        u[1] * alpha[1] + r[1] * w[1],                                        # I_yy
        u[1] * alpha[2] + u[2] * alpha[1] + r[1] * w[2] + r[2] * w[1],        # I_yz
        u[2] * alpha[2] + r[2] * w[2],                                        # I_zz
    )  # fmt: skip


@jit(inline="always")
def regressor_shapes(model, Q, QD, QDD, out):
    """``(n, N, width)`` when rows Q (N, n), QD and QDD (N or 1 rows) and ``out`` (N, n, n,
    width), width one of 10..13, fit the robot; n is -1 otherwise."""
    n = joints(model)  # the masses are not read: a robot of geometry alone has a regressor
    N = Q.shape[0]
    width = out.shape[3]
    if n < 0 or Q.shape[1] != n or not (rows_fit(QD, N, n) and rows_fit(QDD, N, n)):
        return -1, N, width
    if out.shape[0] != N or out.shape[1] != n or out.shape[2] != n:
        return -1, N, width
    if width < RG_INERTIAL or width > WITH_BOTH:
        return -1, N, width
    return n, N, width


@jit
def regressor_row(model, Q, QD, QDD, b, Y, S, M, frames):
    """``Y[j, i] = d tau_j / d pi_i`` (Y: (n, n, width)) at row b: the walk, the outward
    pass, and for every link i the rows of the joints j <= i that carry it (the module
    docstring); then joint i's friction (``qd_i``, ``sign(qd_i)``) and armature (``qdd_i``)
    columns, in its own row."""
    n, width = Y.shape[0], Y.shape[2]
    for j in range(n):
        for i in range(n):
            for k in range(width):
                Y[j, i, k] = 0.0
    _, P = chain_at_point(model, Q, b, S, M, frames)
    qd, qdd = row(QD, b), row(QDD, b)
    V, A = ZERO6, base_acceleration(model)
    for i in range(n):
        V, A = outward_step(V, A, vec6(S, i), QD[qd, i], QDD[qdd, i])
        T = transform(frames, i, 0)
        o, w, alpha, a = link_motion(T, P, V, A)
        for j in range(i + 1):
            s_lin, s_ang = in_link(T, o, vec6(S, j))
            put(Y[j], i, 0, parameter_columns(s_lin, s_ang, w, alpha, a))
        if width >= WITH_FRICTION:
            Y[i, i, RG_INERTIAL] = QD[qd, i]
            Y[i, i, RG_INERTIAL + 1] = sign(QD[qd, i])
        if width == WITH_ARMATURE or width == WITH_BOTH:
            Y[i, i, width - 1] = QDD[qdd, i]


@jit(nogil=True)
def regressor(model, Q, QD, QDD, out):
    """``out[b] = Y`` (N, n, n, width) for rows of Q, QD, QDD (N, n); QD, QDD may have one
    row for all. ``out[b, j, i]`` are joint j's coefficients of link i's parameters, so
    ``out[b].reshape(n, n * width) @ pi = tau``."""
    n, N, _ = regressor_shapes(model, Q, QD, QDD, out)
    if n < 0:
        return BAD_SHAPE
    S, M, frames = scratch(Q, n)
    for b in range(N):
        regressor_row(model, Q, QD, QDD, b, out[b], S, M, frames)
    return 0


# ------------------------------------------------------------- one configuration, from C
@jit(inline="always")
def one_regressor(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc, width):
    n = mr - 1
    fits = n >= 1 and oc == n * n * width
    Y = carray(o, (orr if fits else 0, max(n, 0), max(n, 0), width))
    Q, QD, QDD = rows(a, ar, ac), rows(b, br, bc), rows(c, cr, cc)
    return regressor(packed(m, mr, mc), Q, QD, QDD, Y)


@entry("regressor", inputs=(N, N, N), out=(N, N, RG_INERTIAL))
def one_regressor_rigid(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return one_regressor(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc, RG_INERTIAL)


@entry("regressor_armature", inputs=(N, N, N), out=(N, N, WITH_ARMATURE))
def one_regressor_armature(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return one_regressor(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc, WITH_ARMATURE)


@entry("regressor_friction", inputs=(N, N, N), out=(N, N, WITH_FRICTION))
def one_regressor_friction(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return one_regressor(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc, WITH_FRICTION)


@entry("regressor_friction_armature", inputs=(N, N, N), out=(N, N, WITH_BOTH))
def one_regressor_all(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return one_regressor(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc, WITH_BOTH)
