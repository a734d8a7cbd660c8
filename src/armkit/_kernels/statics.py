"""Compiled statics (notes §4): joint torques for a wrench, and for the arm's own weight.

``joint_torques`` is ``tau = J^T F`` row by row, as §4.2 derives it joint by joint: with the
other joints rigid, joint i holds the wrench ``F = [f; n]`` acting at the point p by

- revolute:  ``tau_i = z_prev^T (n + (p - o_prev) x f)``  (the moment about its axis)
- prismatic: ``tau_i = z_prev^T f``                       (the force along it)

``gravity_torques`` is the same balance for the weight of everything beyond each joint: links
i..n, of total mass ``M_i`` and centre of mass ``C_i``, weigh ``M_i g``, which pulls on the
robot at ``C_i``; holding it still takes ``tau_i = z_prev^T ((C_i - o_prev) x (-M_i g))``
(revolute) or ``z_prev^T (-M_i g)`` (prismatic). This is ``g(q) = dP/dq`` of the equations of
motion (notes §5).
"""

from __future__ import annotations

import numpy as np

from .._boundary import BAD_SHAPE, END_EFFECTOR
from .._packed import COM, GRAVITY, MASS
from .chain import (
    base,
    dynamic_joints,
    enter_joint,
    is_prismatic,
    joint_axes,
    joints,
    leave_joint,
    row,
    rows_fit,
    target_frame,
)
from .compile import jit
from .entry import N, entry, packed, rows
from .lanes import empty_for
from .spatial import (
    add,
    apply,
    compose,
    cross,
    dot,
    origin,
    put,
    scale,
    sub,
    vec3,
    z_axis,
)


@jit(nogil=True)
def joint_torques(model, Q, k, X, F, out):
    """``out[b] = J^T F`` for the point ``p = T_world_k @ X`` (as ``chain.jacobian``: ``k =
    END_EFFECTOR`` for the end effector) and the world wrench ``F (N or 1, 6)`` about p;
    joints beyond link k feel nothing."""
    n = joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or not rows_fit(F, N, 6) or out.shape[0] != N:
        return BAD_SHAPE
    if out.shape[1] != n:
        return BAD_SHAPE
    k, X_k, fits = target_frame(model, n, k, X)
    if not fits:
        return BAD_SHAPE
    axes = np.empty((n, 6))  # z_prev, o_prev of each joint
    for b in range(N):
        p = origin(compose(joint_axes(model, Q, b, k, axes), X_k))
        r = row(F, b)
        f, m = vec3(F, r, 0), vec3(F, r, 3)
        for i in range(n):
            if i >= k:
                out[b, i] = 0.0
                continue
            z_prev, o_prev = vec3(axes, i, 0), vec3(axes, i, 3)
            if is_prismatic(model, i):
                out[b, i] = dot(z_prev, f)
            else:
                out[b, i] = dot(z_prev, add(m, cross(sub(p, o_prev), f)))
    return 0


@jit(nogil=True)
def gravity_torques(model, Q, out):
    """``out[b] = g(q)`` (N, n): the torques (forces) that hold the arm against gravity."""
    n = dynamic_joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != n:
        return BAD_SHAPE
    g = vec3(model, 0, GRAVITY)
    axes = empty_for(Q, (n, 9))  # per joint: z_prev, o_prev and m c (its link's mass moment)
    for b in range(N):
        T = base(model)
        for i in range(n):
            T = enter_joint(T, model, i)
            put(axes, i, 0, z_axis(T))
            put(axes, i, 3, origin(T))
            T = leave_joint(T, model, i, Q[b, i])
            m = model[1 + i, MASS]
            put(axes, i, 6, scale(m, apply(T, vec3(model, 1 + i, COM))))
        M_i = 0.0  # the mass beyond joint i
        S_i = (0.0, 0.0, 0.0)  # sum of m c beyond joint i, so C_i = S_i / M_i
        for i in range(n - 1, -1, -1):
            M_i += model[1 + i, MASS]
            S_i = add(S_i, vec3(axes, i, 6))
            z_prev, o_prev = vec3(axes, i, 0), vec3(axes, i, 3)
            weight = scale(-M_i, g)  # -M_i g, what holds links i..n up
            if is_prismatic(model, i):
                out[b, i] = dot(z_prev, weight)
            else:
                arm = sub(S_i, scale(M_i, o_prev))  # M_i (C_i - o_prev)
                out[b, i] = dot(z_prev, cross(arm, scale(-1.0, g)))
    return 0


# ------------------------------------------------------------- one configuration, from C
@entry("gravity_torques", inputs=(N,), out=(N,))
def one_gravity_torques(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return gravity_torques(packed(m, mr, mc), rows(a, ar, ac), rows(o, orr, oc))


@entry("joint_torques", inputs=(N, 6), out=(N,))
def one_joint_torques(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    Q, F = rows(a, ar, ac), rows(b, br, bc)
    ee = np.int64(END_EFFECTOR)  # (Q passed as the point, which END_EFFECTOR does not read)
    return joint_torques(packed(m, mr, mc), Q, ee, Q, F, rows(o, orr, oc))
