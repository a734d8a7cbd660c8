"""The regressor ``tau = Y(q, qd, qdd) pi`` in symbols: the equations of motion of a robot
whose every link's inertial parameters are symbols, differentiated by each parameter.

Link i's parameters are those of :func:`armkit.inertial_parameters`, in frame {i} about its
origin: the mass ``m_i``, the first moment ``h_i = m_i c_i`` and the inertia tensor ``I_i``
about the origin. The links are given ``c_i = h_i / m_i`` and the tensor about the centre
of mass ``I_i - (|h_i|^2 1 - h_i h_i^T) / m_i``, the equations of motion are derived as
always (:func:`armkit.symbolic.equations_of_motion`), and as they are linear in ``pi``,
column j of Y is the coefficient of ``pi_j`` in the expanded torques (free of every
parameter: the 1 / m_i cancel).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import sympy as sp

from ..errors import InputError, brief
from ..identification.parameters import INERTIAL_NAMES
from .dynamics import equations_of_motion
from .model import SymbolicRobot, symbolic_robot

__all__ = ["inertial_symbols", "regressor"]


def inertial_symbols(n: int) -> list[list[sp.Symbol]]:
    """Per link, the ten symbols of its parameters, named as in
    :func:`armkit.inertial_parameters` (``m1``, ``mc1_x`` .. ``I1_zz``); the masses are
    positive."""
    out = []
    for i in range(1, n + 1):
        names = [k.format(i=i) for k in INERTIAL_NAMES]
        mass = sp.Symbol(names[0], positive=True)
        out.append([mass, *(sp.Symbol(k, real=True) for k in names[1:])])
    return out


def _with_symbols(robot: SymbolicRobot, pi: list[list[sp.Symbol]]) -> SymbolicRobot:
    links = []
    for lk, (m, hx, hy, hz, xx, xy, xz, yy, yz, zz) in zip(robot.links, pi, strict=True):
        h = sp.Matrix([hx, hy, hz])
        I_O = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        I_c = I_O - ((h.T * h)[0] * sp.eye(3) - h * h.T) / m
        com, inertia = sp.ImmutableMatrix(h / m), sp.ImmutableMatrix(I_c)
        links.append(dataclasses.replace(lk, mass=m, com=com, inertia=inertia, armature=sp.S.Zero))
    return dataclasses.replace(robot, links=tuple(links), _cache={})


def regressor(robot: Any) -> tuple[sp.Matrix, list[sp.Symbol]]:
    """``(Y, pi)``: the ``n x 10 n`` regressor of ``robot``'s rigid links in the joint
    symbols ``q``, ``qd``, ``qdd``, and the parameter symbols in its column order, so that
    ``Y * pi`` is ``tau`` of :func:`armkit.symbolic.equations_of_motion` with those
    parameters (friction and armature are not in it: their columns are ``qd_j``,
    ``sign(qd_j)`` and ``qdd_j`` in joint j's row). Meant for small arms (a planar 2R, an
    RPR): each entry is the expanded coefficient."""
    srobot = symbolic_robot(robot)
    if srobot.n > 4:
        raise InputError(
            f"symbolic regressor: robot {brief(srobot.name, 40)} has {srobot.n} joints; the "
            "derivation is meant for arms of up to 4 (armkit.regressor is the numeric one)"
        )
    pi = inertial_symbols(srobot.n)
    tau = equations_of_motion(_with_symbols(srobot, pi), simplify=False, armature=False).tau
    flat = [s for block in pi for s in block]
    rows = []
    for k in range(srobot.n):
        expr = sp.expand(sp.cancel(sp.expand(tau[k])))
        rows.append([sp.trigsimp(expr.coeff(s)) for s in flat])
    Y = sp.Matrix(rows)
    if Y.free_symbols & set(flat):
        raise RuntimeError("armkit bug: the symbolic regressor depends on the parameters")
    return Y, flat
