"""Compiled kinematics of a serial chain (notes §1-§3): forward kinematics and the
geometric Jacobian, for a batch of configurations ``Q (N, n)``.

Every joint is the same step (armkit.model): ``T_{i-1,i} = pre_i @ M_i(q_i) @ post_i``, with
``M_i`` a turn about, or a slide along, the joint frame's z axis. ``enter_joint`` takes frame
{i-1} to joint i's frame (``@ pre_i``), whose z axis and origin are the notes' ``z_{i-1}`` and
``o_{i-1}``; ``leave_joint`` moves the joint and goes on to frame {i} (``@ M_i(q_i) @ post_i``).

Kernels take the packed robot (armkit._packed) and return a status: 0, or ``BAD_SHAPE``
when an array does not fit the robot (nothing is then written), or ``1 + b`` when row b
has no answer (forward dynamics: a singular mass matrix). Inputs are checked finite
before a kernel runs (by the API, or by the C caller).
"""

from __future__ import annotations

import numpy as np

from .._boundary import BAD_SHAPE, EE, END_EFFECTOR, WORLD
from .._packed import (
    BASE,
    DH,
    DH_A,
    DH_COS_ALPHA,
    DH_D,
    DH_SIN_ALPHA,
    DH_THETA,
    HAS_POST,
    HAS_PRE,
    INERTIAL,
    KIND,
    MODIFIED_DH,
    N_JOINTS,
    POST,
    PRE,
    PRISMATIC,
    STANDARD_DH,
    TOOL,
    WIDTH,
)
from .compile import jit
from .entry import N, entry, matrices, packed, rows
from .spatial import (
    compose,
    cross,
    dh_step,
    mdh_enter,
    origin,
    put,
    rotate_back,
    slide_along_z,
    store,
    sub,
    transform,
    turn_about_z,
    z_axis,
)
from .trig import cos_sin


@jit(inline="always")
def joints(model):
    """n, the number of joints of a packed robot, or -1 when the array is not one."""
    n = model.shape[0] - 1
    if model.shape[1] != WIDTH or n < 1 or model[0, N_JOINTS] != n:
        return -1
    return n


@jit
def dynamic_joints(model):
    """n, for a packed robot whose every link has inertial parameters; else -1."""
    n = joints(model)
    return n if n > 0 and model[0, INERTIAL] == 1.0 else -1


@jit(inline="always")
def rows_fit(X, N, width):
    """X holds N rows (or 1, shared by all) of ``width`` numbers."""
    return X.shape[1] == width and (X.shape[0] == N or X.shape[0] == 1)


@jit(inline="always")
def row(X, b):
    """The index of row b of X: b, or 0 when X has one row for all."""
    return b if X.shape[0] > 1 else 0


@jit
def base(model):
    return transform(model, 0, BASE)


@jit
def tool(model):
    return transform(model, 0, TOOL)


@jit
def target_frame(model, n, k, X):
    """``(k, X_k, fits)``: the link whose frame carries the point and the point's frame in
    it, for ``k = END_EFFECTOR`` (link n and the tool) or ``0 <= k <= n`` with ``X`` the
    (1, 12) transform from frame {k}; ``fits`` is False for anything else."""
    if k == END_EFFECTOR:
        return n, tool(model), True
    if 0 <= k <= n and X.shape[0] == 1 and X.shape[1] == 12:
        return k, transform(X, 0, 0), True
    return k, tool(model), False


@jit(inline="always")
def column(J, i, r):
    """``J[r:r + 3, i]`` as a 3-vector."""
    return J[r, i], J[r + 1, i], J[r + 2, i]


@jit(inline="always")
def put_column(J, i, r, v):
    """``J[r:r + 3, i] = v``."""
    J[r, i], J[r + 1, i], J[r + 2, i] = v[0], v[1], v[2]


@jit(inline="always")
def is_prismatic(model, i):
    """Joint i+1 (row i+1 of the packed robot) slides."""
    return model[1 + i, KIND] == PRISMATIC


@jit(inline="always")
def enter_joint(T, model, i):
    """From frame {i} to joint i+1's frame before it moves: ``T @ pre_{i+1}``. Its z axis
    and origin are the notes' ``z_i`` and ``o_i``.

    A modified-DH joint (``pre = Rx(alpha) Tx(a) Rz(theta) Tz(d)``) gets ``T @ Rx(alpha)
    Tx(a) Tz(d)``: the same z axis and origin; its turn by theta is left to ``leave_joint``
    (``Rz(theta)`` commutes with ``Tz`` and with the joint's own motion)."""
    j = 1 + i  # its row of the packed robot
    if model[j, DH] == MODIFIED_DH:
        ca, sa = model[j, DH_COS_ALPHA], model[j, DH_SIN_ALPHA]
        return mdh_enter(T, model[j, DH_A], ca, sa, model[j, DH_D])
    return compose(T, transform(model, j, PRE)) if model[j, HAS_PRE] else T


@jit(inline="always")
def leave_joint(T, model, i, q):
    """Move joint i+1 by q and go on to frame {i+1}: ``T @ M(q) @ post_{i+1}``; a DH joint
    takes its DH step: ``T @ Rz(q + theta) Tz(d) Tx(a) Rx(alpha)`` (standard, revolute),
    ``T @ Rz(theta) Tz(q + d) ...`` (standard, prismatic), ``T @ Rz(q + theta)`` or ``T @
    Tz(q) Rz(theta)`` (modified, after ``enter_joint``)."""
    j = 1 + i
    prismatic = model[j, KIND] == PRISMATIC
    # the turn by theta, plus q for a revolute joint (a general joint's theta is 0)
    c, s = cos_sin(model[j, DH_THETA] if prismatic else model[j, DH_THETA] + q)
    if model[j, DH] == STANDARD_DH:
        d = model[j, DH_D] + q if prismatic else model[j, DH_D]
        ca, sa = model[j, DH_COS_ALPHA], model[j, DH_SIN_ALPHA]
        return dh_step(T, c, s, d, model[j, DH_A], ca, sa)
    if model[j, DH] == MODIFIED_DH:
        T = slide_along_z(T, q) if prismatic else T
        return turn_about_z(T, c, s)
    T = slide_along_z(T, q) if prismatic else turn_about_z(T, c, s)
    return compose(T, transform(model, j, POST)) if model[j, HAS_POST] else T


@jit(inline="always")
def joint_axes(model, Q, b, k, axes):
    """Walk to frame {k} at the configuration ``Q[b]``, keeping joint i+1's axis and origin
    (the notes' ``z_i`` and ``o_i``, world frame) in ``axes[i, 0:3]`` and ``axes[i, 3:6]``
    for i < k; returns ``T_world_k``."""
    T = base(model)
    for i in range(k):
        T = enter_joint(T, model, i)
        put(axes, i, 0, z_axis(T))
        put(axes, i, 3, origin(T))
        T = leave_joint(T, model, i, Q[b, i])
    return T


@jit
def frame(model, Q, b, k):
    """``T_world_k``, the world pose of frame {k} (k = 0 .. n) at the configuration ``Q[b]``."""
    T = base(model)
    for i in range(k):
        T = leave_joint(enter_joint(T, model, i), model, i, Q[b, i])
    return T


# ----------------------------------------------------------------------------------- FK
@jit(nogil=True)
def fk(model, Q, out):
    """``out[b] = T_world_ee = base @ A_1(q_1) ... A_n(q_n) @ tool`` for each row q of Q;
    ``out (N, 4, 4)``."""
    n = joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != 4 or out.shape[2] != 4:
        return BAD_SHAPE
    for b in range(N):
        store(compose(frame(model, Q, b, n), tool(model)), out, b)
    return 0


@jit(nogil=True)
def fk_all(model, Q, out):
    """``out[b, k] = T_world_k`` for the frames {0} (the base) ... {n}; ``out (N, n+1, 4, 4)``."""
    n = joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != n + 1:
        return BAD_SHAPE
    if out.shape[2] != 4 or out.shape[3] != 4:
        return BAD_SHAPE
    for b in range(N):
        frames = out[b]  # (n + 1, 4, 4)
        T = base(model)
        store(T, frames, 0)
        for i in range(n):
            T = leave_joint(enter_joint(T, model, i), model, i, Q[b, i])
            store(T, frames, i + 1)
    return 0


# ------------------------------------------------------------------------------ Jacobian
@jit(nogil=True)
def jacobian(model, Q, k, X, axes, out):
    """The geometric Jacobian (notes §3) of the point ``p = T_world_k @ X``, X a transform
    fixed to link k (``X (1, 12)``, top rows), for each row of Q; ``out (N, 6, n)``. ``k =
    END_EFFECTOR`` is the end effector, frame {n} with the tool (X is then not read).

    Column i is the velocity ``[v; omega]`` of p when joint i alone moves at unit speed:

    - revolute:  ``J_v_i = z_prev x (p - o_prev)``,  ``J_w_i = z_prev``
    - prismatic: ``J_v_i = z_prev``,                  ``J_w_i = 0``

    where ``z_prev`` and ``o_prev`` are joint i's axis and origin in the world frame (the
    notes' ``z_{i-1}`` and ``o_{i-1}``). Columns of joints beyond link k are zero. ``axes``
    is the frame J is expressed in: WORLD, LOCAL (the axes of X) or EE (the end effector's).
    """
    n = joints(model)
    N = Q.shape[0]
    if n < 0 or Q.shape[1] != n or out.shape[0] != N or out.shape[1] != 6 or out.shape[2] != n:
        return BAD_SHAPE
    k, X_k, fits = target_frame(model, n, k, X)
    if not fits:
        return BAD_SHAPE
    for b in range(N):
        J = out[b]
        T = joint_axes(model, Q, b, k, J.T)  # column i: z_prev, o_prev until p is known
        P = compose(T, X_k)  # the point's frame
        p = origin(P)
        # the axes J is expressed in (for LOCAL, the point's; for EE, the end effector's)
        R = compose(frame(model, Q, b, n), tool(model)) if axes == EE else P
        for i in range(n):
            if i >= k:
                v, w = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            else:
                z_prev, o_prev = column(J, i, 0), column(J, i, 3)
                if is_prismatic(model, i):
                    v, w = z_prev, (0.0, 0.0, 0.0)
                else:
                    v, w = cross(z_prev, sub(p, o_prev)), z_prev
            if axes != WORLD:
                v, w = rotate_back(R, v), rotate_back(R, w)
            put_column(J, i, 0, v)
            put_column(J, i, 3, w)
    return 0


# ------------------------------------------------------------- one configuration, from C
@entry("fk", inputs=(N,), out=(4, 4))
def one_fk(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return fk(packed(m, mr, mc), rows(a, ar, ac), matrices(o, orr, oc, 4, 4))


@entry("jacobian", inputs=(N,), out=(6, N))
def one_jacobian(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    model = packed(m, mr, mc)
    J = matrices(o, orr, oc, 6, joints(model))
    Q = rows(a, ar, ac)  # (also passed as the point, which END_EFFECTOR does not read)
    return jacobian(model, Q, np.int64(END_EFFECTOR), Q, np.int64(WORLD), J)
