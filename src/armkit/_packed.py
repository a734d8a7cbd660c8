"""The one packed form of a :class:`~armkit.model.Robot`: what every compiled kernel reads.

A robot of n joints packs into one float64 array of shape ``(n + 1, WIDTH)``, made once
when the robot is made (``Robot.packed``) and never changed. Row 0 describes the robot,
row i (1..n) joint i and the link it moves. The column offsets below are the only place
the layout is written down; the kernels import them, and the C caller (``armkit._fastcall``)
knows nothing of it: it passes the array's rows and columns, and the kernels check them
(``valid_model`` in :mod:`armkit._kernels.chain`).

Row 0: ``N_JOINTS`` (n, as a float), ``BASE`` and ``TOOL`` (12 numbers each: the top three
rows of ``T_world_0`` and ``T_n_ee``), ``GRAVITY`` (3, world axes), ``INERTIAL`` (1 when every
link has inertial parameters: the dynamics kernels refuse a robot without).

Row i: joint i's step ``T_{i-1,i} = pre_i @ M_i(q_i) @ post_i`` (see armkit.model): ``KIND``
(0 revolute, 1 prismatic), ``PRE`` and ``POST`` (12 each), ``HAS_PRE`` and ``HAS_POST`` (1
when the factor is not the identity, which the kernels then skip); ``DH`` (``STANDARD_DH``
or ``MODIFIED_DH`` when the step is a DH row's, 0 otherwise) and the row's numbers
``DH_A``, ``DH_D``, ``DH_THETA``, ``DH_COS_ALPHA``, ``DH_SIN_ALPHA`` (the kernels then take
the DH step itself, ``A_i = Rz Tz Tx Rx`` or ``Rx Tx Rz Tz``: less arithmetic than the two
general factors); link i's ``MASS``,
``COM`` (3, frame {i}), ``INERTIA`` (6: xx, yy, zz, xy, xz, yz about the centre of mass,
frame {i} axes); the joint's ``ARMATURE``, ``VISCOUS`` and ``COULOMB`` friction; its limits
``QLIM`` (2: lower, upper; -inf/inf for none).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import Robot

# row 0
N_JOINTS, BASE, TOOL, GRAVITY, INERTIAL = 0, 1, 13, 25, 28
# rows 1..n
KIND, PRE, POST, HAS_PRE, HAS_POST = 0, 1, 13, 25, 26
MASS, COM, INERTIA, ARMATURE, VISCOUS, COULOMB, QLIM = 27, 28, 31, 37, 38, 39, 40
DH, DH_A, DH_D, DH_THETA, DH_COS_ALPHA, DH_SIN_ALPHA = 42, 43, 44, 45, 46, 47
WIDTH = 48
REVOLUTE, PRISMATIC = 0.0, 1.0
STANDARD_DH, MODIFIED_DH = 1.0, 2.0


def top_rows(T: np.ndarray) -> np.ndarray:
    """The 12 numbers of a 4x4 rigid transform the kernels keep (its top three rows)."""
    return np.asarray(T, dtype=float)[:3].ravel()


def pack(robot: Robot) -> np.ndarray:
    """The packed array of a robot (see the module docstring).

    It stays writable for numba (which compiles a second version of every kernel for a
    read-only array), but nothing writes it: the robot is immutable, and a call that needs
    other numbers (a payload, friction off) packs a copy (:func:`with_changes`).
    """
    n = robot.n
    pre, post = robot.joint_placements
    eye = np.eye(4)
    model = np.zeros((n + 1, WIDTH))
    head = model[0]
    head[N_JOINTS] = n
    head[BASE : BASE + 12] = top_rows(robot.base)
    head[TOOL : TOOL + 12] = top_rows(robot.tool)
    head[GRAVITY : GRAVITY + 3] = robot.gravity
    head[INERTIAL] = 1.0 if all(link.mass is not None for link in robot.links) else 0.0
    for i, link in enumerate(robot.links):
        row = model[1 + i]
        row[KIND] = PRISMATIC if link.joint == "prismatic" else REVOLUTE
        row[PRE : PRE + 12] = top_rows(pre[i])
        row[POST : POST + 12] = top_rows(post[i])
        row[HAS_PRE] = 0.0 if np.array_equal(pre[i], eye) else 1.0
        row[HAS_POST] = 0.0 if np.array_equal(post[i], eye) else 1.0
        row[MASS] = link.mass or 0.0
        row[COM : COM + 3] = link.com
        I = link.inertia
        row[INERTIA : INERTIA + 6] = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
        row[ARMATURE], row[VISCOUS], row[COULOMB] = link.armature, link.viscous, link.coulomb
        row[QLIM : QLIM + 2] = link.qlim if link.qlim is not None else (-np.inf, np.inf)
        if robot.convention != "general":
            row[DH] = STANDARD_DH if robot.convention == "standard" else MODIFIED_DH
            row[DH_A], row[DH_D], row[DH_THETA] = link.a, link.d, link.theta
            row[DH_COS_ALPHA], row[DH_SIN_ALPHA] = np.cos(link.alpha), np.sin(link.alpha)
    return model


def with_changes(
    model: np.ndarray,
    *,
    armature: bool = True,
    friction: bool = True,
    joint_limits: bool = True,
    link_inertia: tuple[int, float, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """A copy of a packed robot for one call: without armature, friction or joint limits,
    or with link k's inertial parameters replaced (``(k, mass, com (3,), inertia (3,
    3))``). It is read-only, as the robot's own."""
    model = model.copy()
    if not joint_limits:
        model[1:, QLIM] = -np.inf
        model[1:, QLIM + 1] = np.inf
    if not armature:
        model[1:, ARMATURE] = 0.0
    if not friction:
        model[1:, VISCOUS] = 0.0
        model[1:, COULOMB] = 0.0
    if link_inertia is not None:
        k, m, c, I = link_inertia
        row = model[k]
        row[MASS] = m
        row[COM : COM + 3] = c
        row[INERTIA : INERTIA + 6] = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    model.setflags(write=False)
    return model


def sub_chain(model: np.ndarray, k: int, tool: np.ndarray) -> np.ndarray:
    """A packed robot of the first k joints of ``model`` (1 <= k <= n) with ``tool (4, 4)``
    as its tool: the chain that moves a frame fixed to link k (read-only)."""
    out = model[: k + 1].copy()
    out[0, N_JOINTS] = k
    out[0, TOOL : TOOL + 12] = top_rows(tool)
    out.setflags(write=False)
    return out


def link_inertial(model: np.ndarray, k: int) -> tuple[float, np.ndarray, np.ndarray]:
    """``(mass, com (3,), inertia (3, 3))`` of link k (1..n) in a packed robot."""
    row = model[k]
    xx, yy, zz, xy, xz, yz = row[INERTIA : INERTIA + 6]
    I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return float(row[MASS]), row[COM : COM + 3].copy(), I
