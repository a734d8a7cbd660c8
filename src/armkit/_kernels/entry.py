"""The kernels as C functions, for single configurations called through ``armkit._fastcall``.

``armkit._dispatch.TABLE`` is the one list of them, with the lengths of each one's inputs
and the shape of its result, from which the C caller's ``Kernel`` objects are made. Each
function below takes every array as a pointer with
its rows and columns (``SIGNATURE``, the same for all), views them with ``carray`` and calls
the kernel, which checks every shape against the robot (a view is made only with the
sizes the caller gave). Nothing here may raise: an exception in a cfunc is printed and
the call returns 0, which would pass for success; so every size is checked before it is
used, and the kernels are compiled with numpy's error model (a division by zero gives
inf, not an exception). Each is compiled as a numba ``cfunc`` on first use (``cfunc``) and
cached like every kernel.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
from numba import carray, cfunc, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic

from . import chain, dynamics, statics
from .chain import BAD_SHAPE, END_EFFECTOR, WORLD
from .compile import OPTIONS, jit

_P, _I = types.CPointer(types.float64), types.int64
SIGNATURE = _I(_P, _I, _I, _P, _I, _I, _P, _I, _I, _P, _I, _I, _P, _I, _I)


@intrinsic
def readonly(typingctx, a):
    """The same array, typed read-only: a robot's packed array is read-only, so the
    kernels are compiled for that type once, whether called from Python or from here."""
    ro = a.copy(readonly=True)

    def codegen(context, builder, signature, args):  # the same array; only its type changes
        return impl_ret_borrowed(context, builder, signature.return_type, args[0])

    return ro(a), codegen


@jit
def packed(m, mr, mc):
    """The packed robot behind a pointer."""
    return readonly(carray(m, (mr, mc)))


@jit
def _rows(m, mr, mc, a, ar, ac):
    """The packed robot and the joint values behind two pointers."""
    return packed(m, mr, mc), carray(a, (ar, ac))


def fk(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    if oc != 16:
        return BAD_SHAPE
    return chain.fk(packed(m, mr, mc), carray(a, (ar, ac)), carray(o, (orr, 4, 4)))


def jacobian(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    model = packed(m, mr, mc)
    n = chain.joints(model)
    if n < 0 or oc != 6 * n:
        return BAD_SHAPE
    J = carray(o, (orr, 6, n))
    Q = carray(a, (ar, ac))  # (also passed as the point, which END_EFFECTOR does not read)
    ee, world = np.int64(END_EFFECTOR), np.int64(WORLD)
    return chain.jacobian(model, Q, ee, Q, world, J)


def mass_matrix(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    if oc != n * n:
        return BAD_SHAPE
    D = carray(o, (orr, n, n))
    return dynamics.mass_matrix(packed(m, mr, mc), carray(a, (ar, ac)), D)


def christoffel(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    if oc != n * n * n:
        return BAD_SHAPE
    out = carray(o, (orr, n, n, n))
    return dynamics.christoffel(packed(m, mr, mc), carray(a, (ar, ac)), out)


def coriolis_matrix(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    n = mr - 1
    if oc != n * n:
        return BAD_SHAPE
    Q, QD = carray(a, (ar, ac)), carray(b, (br, bc))
    return dynamics.coriolis_matrix(packed(m, mr, mc), Q, QD, carray(o, (orr, n, n)))


def inverse_dynamics(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    Q, QD, QDD = carray(a, (ar, ac)), carray(b, (br, bc)), carray(c, (cr, cc))
    F = np.zeros((1, 6))
    return dynamics.inverse_dynamics(packed(m, mr, mc), Q, QD, QDD, F, carray(o, (orr, oc)))


def forward_dynamics(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    Q, QD, TAU = carray(a, (ar, ac)), carray(b, (br, bc)), carray(c, (cr, cc))
    F = np.zeros((1, 6))
    return dynamics.forward_dynamics(packed(m, mr, mc), Q, QD, TAU, F, carray(o, (orr, oc)))


def gravity_torques(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    return statics.gravity_torques(packed(m, mr, mc), carray(a, (ar, ac)), carray(o, (orr, oc)))


def joint_torques(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    model = packed(m, mr, mc)
    if chain.joints(model) < 0:
        return BAD_SHAPE
    Q, F = carray(a, (ar, ac)), carray(b, (br, bc))
    ee = np.int64(END_EFFECTOR)  # (Q passed as the point, which END_EFFECTOR does not read)
    return statics.joint_torques(model, Q, ee, Q, F, carray(o, (orr, oc)))


def kinetic_energy(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    if oc != 1:
        return BAD_SHAPE
    model, Q = _rows(m, mr, mc, a, ar, ac)
    return dynamics.kinetic_energy(model, Q, carray(b, (br, bc)), carray(o, (orr, oc)))


_compiled: dict[str, Any] = {}
_lock = threading.Lock()


def compiled(name: str) -> Any:
    """The entry ``name`` compiled as a cfunc (cached on disk like every kernel), once
    however many threads ask at a time."""
    with _lock:
        if name not in _compiled:
            _compiled[name] = cfunc(SIGNATURE, **OPTIONS)(globals()[name])
        return _compiled[name]


def potential_energy(m, mr, mc, a, ar, ac, b, br, bc, c, cr, cc, o, orr, oc):
    if oc != 1:
        return BAD_SHAPE
    model, Q = _rows(m, mr, mc, a, ar, ac)
    return dynamics.potential_energy(model, Q, carray(o, (orr, oc)))
