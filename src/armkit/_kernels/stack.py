"""Scratch arrays in the calling kernel's stack frame.

A kernel's work arrays (the joint twists, link inertias and frames of one walk along the
chain: ``dynamics.scratch``) are small, but ``np.empty`` puts them on the heap: an
allocation, and reference counting on every call that passes them, about 0.1 µs of a
single configuration's 0.5 µs mass matrix. ``frame_empty(shape)`` makes the array in the
stack frame of the kernel that asks for it instead (LLVM ``alloca``): gone when that kernel
returns, no allocation, no reference count (its meminfo is null). Above ``STACK_MAX``
numbers it is ``np.empty``.

It may only be called where a kernel makes its scratch once, at its top, never inside a
loop (each call grows the frame until the kernel returns); it is only used through
``inline="always"`` helpers that kernels call there (``dynamics.scratch``,
``dynamics.forward_scratch``).
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.extending import intrinsic

from .compile import jit

STACK_MAX = 4096  # float64 numbers (32 KB) a kernel may put in its frame


def _extents(context, builder, value, shape):
    """The dimensions of the tuple ``value`` (numba type ``shape``) as intp, and their
    product."""
    intp = context.get_value_type(types.intp)
    dims = [builder.extract_value(value, i) for i in range(shape.count)]
    if shape.dtype.bitwidth < 64:
        dims = [builder.sext(d, intp) for d in dims]
    count = context.get_constant(types.intp, 1)
    for d in dims:
        count = builder.mul(count, d)
    return dims, count


def _int_shape(shape) -> bool:
    return isinstance(shape, types.UniTuple) and isinstance(shape.dtype, types.Integer)


@intrinsic
def _frame_array(typingctx, shape):
    """A C-ordered float64 array of ``shape`` (a tuple of ints) in the caller's frame."""
    if not _int_shape(shape):
        return None
    array = types.Array(types.float64, shape.count, "C")

    def codegen(context, builder, signature, args):
        dims, count = _extents(context, builder, args[0], shape)
        data = builder.alloca(context.get_value_type(types.float64), size=count)
        itemsize = context.get_constant(types.intp, 8)
        strides, step = [], itemsize
        for d in reversed(dims):
            strides.insert(0, step)
            step = builder.mul(step, d)
        out = context.make_array(array)(context, builder)
        context.populate_array(
            out, data=data, shape=dims, strides=strides, itemsize=itemsize, meminfo=None
        )
        return out._getvalue()

    return array(shape), codegen


@intrinsic
def _fits(typingctx, shape):
    """Whether an array of ``shape`` has at most STACK_MAX numbers (no loop in the inlined
    code: numba's inliner warns about a loop's variables)."""
    if not _int_shape(shape):
        return None

    def codegen(context, builder, signature, args):
        _, count = _extents(context, builder, args[0], shape)
        return builder.icmp_signed("<=", count, context.get_constant(types.intp, STACK_MAX))

    return types.boolean(shape), codegen


@jit(inline="always")
def frame_empty(shape):
    """``np.empty(shape)`` (float64), in the calling kernel's frame when it is small."""
    if _fits(shape):
        return _frame_array(shape)
    return np.empty(shape)


@jit(inline="always")
def frame_zeros(shape):
    """``np.zeros(shape)``, as ``frame_empty``."""
    out = frame_empty(shape)
    out.fill(0.0)
    return out
