"""Lanes: ``LANES`` configurations in one number, so that the plain kernels' own steps run on
several configurations at once in the processor's vector registers.

A ``Lanes`` value is an LLVM vector of ``LANES`` doubles, lane l belonging to configuration l
of a block. It has ``+ - * /``, unary minus, ``abs``, ``max``, ``min``, ``math.sqrt``,
``np.floor``, ``math.sin``, ``math.cos`` and ``math.tanh``, each lane by lane (the same IEEE
operation a float gets, or the same libm call for each lane, so a lane gives the bits the
plain kernel gives its configuration), and a float used with it counts for every lane.

**The safety rule, by construction.** A comparison of Lanes (``<``, ``<=``, ``>``, ``>=``,
``math.isfinite``) is a ``LaneMask``: one truth value per lane, and no truth value of its
own. An ``if``, ``not``, ``and`` or ``or`` on one does not compile (numba's TypingError), so
a step shared by floats and lanes cannot branch on a configuration's numbers by accident
(and silently take one branch for a whole block). It says which it means:

- ``every(mask)``: it holds in every lane, as the good case (``if not every(d > floor):
  return False`` in the Cholesky factorisation): a block where any lane fails gives up, and
  the batch kernel computes it again one configuration at a time;
- ``where(mask, a, b)``: a choice lane by lane (``sign``, cos and sin beyond their
  polynomial's range).

For a float, a comparison is a bool, ``every(b)`` is b and ``where(b, a, c)`` is ``a if b
else c``: a step calls them the same way for both (tests/test_lanes.py compiles a branch on
lanes and sees it refused).

A ``LaneArray`` holds an array whose last axis has ``LANES`` entries, one per lane;
indexing it by all but that axis reads or writes a ``Lanes`` (``S[i, k]``), by fewer gives
another ``LaneArray`` (``D[0]``), and ``.shape`` leaves the lane axis out. So a step
written for ``S[i, k]`` floats runs unchanged on lane scratch, which it makes with
``empty_for(X, shape)`` (a LaneArray when the rows X it works on are one). ``gather`` and
the ``scatter`` functions move a block's rows in and out of lanes.

This is numba's extension API (a type, its data model, typing and lowering); the kernels
themselves are written once, for floats.
"""

from __future__ import annotations

import math
import operator

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.imputils import lower_builtin, lower_cast
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import (
    intrinsic,
    make_attribute_wrapper,
    models,
    overload,
    overload_attribute,
    register_model,
)

from .compile import jit

LANES = 8  # doubles per vector: one AVX-512 register, two AVX2 ones


class LanesType(types.Type):
    """``LANES`` doubles, one per configuration of a block."""

    def __init__(self) -> None:
        super().__init__(name=f"Lanes{LANES}")

    def unify(self, typingctx, other):  # a float and Lanes meet as Lanes (loop variables)
        if isinstance(other, (types.Float, types.Integer)) or other == self:
            return self
        return None

    def can_convert_from(self, typingctx, other):
        if isinstance(other, (types.Float, types.Integer)):
            from numba.core.typeconv import Conversion

            return Conversion.promote
        return None


lanes = LanesType()
_VEC = ir.VectorType(ir.DoubleType(), LANES)


@register_model(LanesType)
class _LanesModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VEC)


def _splat(builder, x):
    """A float in every lane."""
    v = builder.insert_element(ir.Constant(_VEC, ir.Undefined), x, ir.Constant(ir.IntType(32), 0))
    zeros = ir.Constant(ir.VectorType(ir.IntType(32), LANES), [0] * LANES)
    return builder.shuffle_vector(v, v, zeros)


def _as_lanes(context, builder, ty, val):
    if isinstance(ty, LanesType):
        return val
    return _splat(builder, context.cast(builder, val, ty, types.float64))


@lower_cast(types.Float, LanesType)
@lower_cast(types.Integer, LanesType)
def _float_to_lanes(context, builder, fromty, toty, val):
    return _as_lanes(context, builder, fromty, val)


def _is_number(t) -> bool:
    return isinstance(t, (LanesType, types.Float, types.Integer))


_MIXES = (
    (LanesType, LanesType),
    (LanesType, types.Float),
    (types.Float, LanesType),
    (LanesType, types.Integer),
    (types.Integer, LanesType),
)


def _type_pairs(fn, result):
    """Type ``fn(a, b)`` as ``result`` when a and b are numbers and one of them Lanes."""

    @infer_global(fn)
    class _Template(AbstractTemplate):
        def generic(self, args, kws):
            if len(args) == 2 and all(_is_number(a) for a in args):
                if any(isinstance(a, LanesType) for a in args):
                    return signature(result, *args)
            return None


def _binary(op, emit):
    _type_pairs(op, lanes)

    def lower(context, builder, sig, args):
        a = _as_lanes(context, builder, sig.args[0], args[0])
        b = _as_lanes(context, builder, sig.args[1], args[1])
        return emit(builder, a, b)

    for x, y in _MIXES:
        lower_builtin(op, x, y)(lower)


for _op, _emit in (
    (operator.add, lambda b, x, y: b.fadd(x, y)),
    (operator.iadd, lambda b, x, y: b.fadd(x, y)),
    (operator.sub, lambda b, x, y: b.fsub(x, y)),
    (operator.isub, lambda b, x, y: b.fsub(x, y)),
    (operator.mul, lambda b, x, y: b.fmul(x, y)),
    (operator.imul, lambda b, x, y: b.fmul(x, y)),
    (operator.truediv, lambda b, x, y: b.fdiv(x, y)),
    (operator.itruediv, lambda b, x, y: b.fdiv(x, y)),
):
    _binary(_op, _emit)


class LaneMaskType(types.Type):
    """``LANES`` truth values, one per lane: a comparison of Lanes. No truth value of its own
    (``every``, ``where``)."""

    def __init__(self) -> None:
        super().__init__(name=f"LaneMask{LANES}")


mask = LaneMaskType()
_MASK = ir.VectorType(ir.IntType(1), LANES)


@register_model(LaneMaskType)
class _LaneMaskModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _MASK)


def _compare(op, code):
    _type_pairs(op, mask)

    def lower(context, builder, sig, args):  # lane by lane
        a = _as_lanes(context, builder, sig.args[0], args[0])
        b = _as_lanes(context, builder, sig.args[1], args[1])
        return builder.fcmp_ordered(code, a, b)

    for x, y in _MIXES:
        lower_builtin(op, x, y)(lower)


for _op, _code in (
    (operator.gt, ">"),
    (operator.ge, ">="),
    (operator.lt, "<"),
    (operator.le, "<="),
):
    _compare(_op, _code)


def _vector_intrinsic(builder, name, arity):
    """LLVM's intrinsic ``name`` on vectors of LANES doubles (``llvm.sqrt.v8f64`` ...)."""
    fnty = ir.FunctionType(_VEC, [_VEC] * arity)
    return cgutils.get_or_insert_function(builder.module, fnty, f"{name}.v{LANES}f64")


def _unary_intrinsic(name):
    def lower(context, builder, sig, args):
        return builder.call(_vector_intrinsic(builder, name, 1), [args[0]])

    return lower


def _unary_function(fn, lower, result=lanes):
    """Type ``fn(x)`` of Lanes as ``result`` (Lanes, or a LaneMask), lowered by ``lower``."""

    @infer_global(fn)
    class _Template(AbstractTemplate):
        def generic(self, args, kws):
            if len(args) == 1 and isinstance(args[0], LanesType):
                return signature(result, lanes)
            return None

    lower_builtin(fn, LanesType)(lower)


_unary_function(operator.neg, lambda context, builder, sig, args: builder.fneg(args[0]))
_unary_function(math.sqrt, _unary_intrinsic("llvm.sqrt"))
_unary_function(abs, _unary_intrinsic("llvm.fabs"))
_unary_function(np.floor, _unary_intrinsic("llvm.floor"))


def _lane_by_lane(scalar):
    """A libm function applied to each lane in turn (the same call the plain kernel makes)."""

    def lower(context, builder, sig, args):
        fn = context.get_function(scalar, signature(types.float64, types.float64))
        out = ir.Constant(_VEC, ir.Undefined)
        for lane in range(LANES):
            k = ir.Constant(ir.IntType(32), lane)
            out = builder.insert_element(out, fn(builder, [builder.extract_element(args[0], k)]), k)
        return out

    return lower


_unary_function(math.sin, _lane_by_lane(math.sin))
_unary_function(math.cos, _lane_by_lane(math.cos))
_unary_function(math.tanh, _lane_by_lane(math.tanh))


def _isfinite(context, builder, sig, args):  # |x| < inf lane by lane (NaN compares false)
    inf = _splat(builder, ir.Constant(ir.DoubleType(), math.inf))
    fabs = _vector_intrinsic(builder, "llvm.fabs", 1)
    return builder.fcmp_ordered("<", builder.call(fabs, [args[0]]), inf)


_unary_function(math.isfinite, _isfinite, mask)


def _minmax(fn, name):
    _type_pairs(fn, lanes)

    def lower(context, builder, sig, args):
        a = _as_lanes(context, builder, sig.args[0], args[0])
        b = _as_lanes(context, builder, sig.args[1], args[1])
        return builder.call(_vector_intrinsic(builder, name, 2), [a, b])

    lower_builtin(fn, LanesType, LanesType)(lower)
    lower_builtin(fn, types.Float, LanesType)(lower)
    lower_builtin(fn, LanesType, types.Float)(lower)


_minmax(max, "llvm.maxnum")
_minmax(min, "llvm.minnum")


# ------------------------------------------------------------------ every and where
def every(m):
    """The comparison ``m`` holds in every lane (for a float's comparison: ``m``)."""
    return m


def where(m, a, b):
    """``a`` in the lanes where ``m`` holds, ``b`` in the others (``a if m else b`` for a
    float's comparison)."""
    return a if m else b


@overload(every)
def _every(m):
    if isinstance(m, LaneMaskType):
        return lambda m: _every_lane(m)
    if isinstance(m, types.Boolean):
        return lambda m: m
    return None


@intrinsic
def _every_lane(typingctx, m):
    def codegen(context, builder, sig, args):
        bits = builder.bitcast(args[0], ir.IntType(LANES))
        return builder.icmp_unsigned("==", bits, ir.Constant(ir.IntType(LANES), (1 << LANES) - 1))

    return signature(types.boolean, mask), codegen


@overload(where)
def _where(m, a, b):
    if isinstance(m, LaneMaskType) and _is_number(a) and _is_number(b):
        return lambda m, a, b: _where_lanes(m, a, b)
    if isinstance(m, types.Boolean):
        return lambda m, a, b: a if m else b
    return None


@intrinsic
def _where_lanes(typingctx, m, a, b):
    def codegen(context, builder, sig, args):
        x = _as_lanes(context, builder, sig.args[1], args[1])
        y = _as_lanes(context, builder, sig.args[2], args[2])
        return builder.select(args[0], x, y)

    return signature(lanes, m, a, b), codegen


@jit(inline="always")
def sign(x):
    """1, -1 or 0 as x is positive, negative or zero (lane by lane for Lanes)."""
    return where(x > 0.0, 1.0, where(x < 0.0, -1.0, 0.0))


# ------------------------------------------------------------------------ lane arrays
class LaneArrayType(types.Type):
    """An array whose last axis holds the lanes, indexed by the others."""

    def __init__(self, array: types.Array) -> None:
        self.array = array
        self.ndim = array.ndim - 1
        super().__init__(name=f"LaneArray({array})")


@register_model(LaneArrayType)
class _LaneArrayModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("data", fe_type.array)])


make_attribute_wrapper(LaneArrayType, "data", "data")


@intrinsic
def lane_array(typingctx, a):
    """``a`` (``(..., LANES)``, C-contiguous) seen as a LaneArray."""
    if not (isinstance(a, types.Array) and a.layout == "C" and a.ndim >= 2):
        return None
    ty = LaneArrayType(a)

    def codegen(context, builder, sig, args):
        out = cgutils.create_struct_proxy(ty)(context, builder)
        out.data = args[0]
        context.nrt.incref(builder, a, args[0])
        return out._getvalue()

    return ty(a), codegen


@overload_attribute(LaneArrayType, "shape")
def _shape(a):
    k = a.ndim

    def impl(a):
        return a.data.shape[:k]

    return impl


def _indices(idx):
    if isinstance(idx, types.Integer):
        return 1
    if isinstance(idx, types.BaseTuple) and all(isinstance(t, types.Integer) for t in idx):
        return len(idx)
    return None


def _pointer(context, builder, aryty, ary, idxty, idx):
    """The address of ``ary[idx..., 0]``."""
    arr = context.make_array(aryty)(context, builder, ary)
    if isinstance(idxty, types.Integer):
        inds = [context.cast(builder, idx, idxty, types.intp)]
    else:
        inds = [
            context.cast(builder, builder.extract_value(idx, k), t, types.intp)
            for k, t in enumerate(idxty)
        ]
    inds += [context.get_constant(types.intp, 0)]
    shapes = cgutils.unpack_tuple(builder, arr.shape, aryty.ndim)
    strides = cgutils.unpack_tuple(builder, arr.strides, aryty.ndim)
    return cgutils.get_item_pointer2(
        context, builder, arr.data, shapes, strides, aryty.layout, inds, wraparound=False
    )


@intrinsic
def _load(typingctx, a, idx):
    def codegen(context, builder, sig, args):
        ptr = _pointer(context, builder, sig.args[0], args[0], sig.args[1], args[1])
        return builder.load(builder.bitcast(ptr, _VEC.as_pointer()), align=8)

    return signature(lanes, a, idx), codegen


@intrinsic
def _store(typingctx, a, idx, value):
    def codegen(context, builder, sig, args):
        ptr = _pointer(context, builder, sig.args[0], args[0], sig.args[1], args[1])
        v = _as_lanes(context, builder, sig.args[2], args[2])
        builder.store(v, builder.bitcast(ptr, _VEC.as_pointer()), align=8)
        return context.get_dummy_value()

    return signature(types.none, a, idx, value), codegen


@overload(operator.getitem)
def _getitem(a, idx):
    if not isinstance(a, LaneArrayType):
        return None
    k = _indices(idx)
    if k is None or k > a.ndim:
        return None
    if k == a.ndim:
        return lambda a, idx: _load(a.data, idx)
    return lambda a, idx: lane_array(a.data[idx])


@overload(operator.setitem)
def _setitem(a, idx, value):
    if not isinstance(a, LaneArrayType) or _indices(idx) != a.ndim:
        return None
    if not _is_number(value):
        return None
    return lambda a, idx, value: _store(a.data, idx, value)


def empty_for(X, shape):
    """``np.empty(shape)``: scratch for a step that works on the rows X, with a lane axis
    (a LaneArray) when X is a LaneArray."""
    return np.empty(shape)


def zeros_for(X, shape):
    """``np.zeros(shape)``, as ``empty_for``."""
    return np.zeros(shape)


@overload(empty_for)
def _empty_for(X, shape):
    if isinstance(X, LaneArrayType):
        return lambda X, shape: lane_array(np.empty(shape + (LANES,)))
    return lambda X, shape: np.empty(shape)


@overload(zeros_for)
def _zeros_for(X, shape):
    if isinstance(X, LaneArrayType):
        return lambda X, shape: lane_array(np.zeros(shape + (LANES,)))
    return lambda X, shape: np.zeros(shape)


# ------------------------------------------------------- moving rows in and out of lanes
@jit(inline="always")
def gather(X, b, x):
    """``x[0, i, l] = X[b + l, i]`` (rows b .. b + LANES - 1 of X (N, n), or its one row
    LANES times when X has one row for all), so that ``lane_array(x)[0, i]`` is column i
    of the block."""
    shared = X.shape[0] == 1
    for lane in range(LANES):
        r = 0 if shared else b + lane
        for i in range(X.shape[1]):
            x[0, i, lane] = X[r, i]


@jit(inline="always")
def scatter_rows(x, b, out):
    """``out[b + l, i] = x[0, i, l]``: a block's rows back."""
    for lane in range(LANES):
        for i in range(out.shape[1]):
            out[b + lane, i] = x[0, i, lane]


@jit(inline="always")
def scatter_matrices(x, b, out):
    """``out[b + l, i, j] = x[0, i, j, l]``. (Through flat views, a row of ``out`` at a
    time: half the time of three indices per entry, 0.036 against 0.074 us for a state's
    three 6 x 6 matrices.)"""
    m = out.shape[1] * out.shape[2]
    x2, out2 = x.reshape((m, LANES)), out.reshape((out.shape[0], m))
    for lane in range(LANES):
        o = out2[b + lane]
        for k in range(m):
            o[k] = x2[k, lane]
