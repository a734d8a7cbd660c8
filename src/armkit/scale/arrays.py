"""Dask arrays in, dask arrays out: a public batched function of armkit mapped over the
blocks of its dask inputs, the function itself called on each block.

:func:`over_blocks` (reached from the function's general path, see
:mod:`armkit.scale.hook`) does, before any task runs:

1. **Inputs.** The configuration inputs (:data:`CORE_AXES`: ``q``, ``qd``, ``qdd``,
   ``tau``, ``F``, ``wrench``, ``xdot``, ``z``, ``q0`` have one core axis, ``J``,
   ``T_target``, ``T`` two) that are dask arrays, or NumPy arrays with batch axes (cut
   alongside), are mapped; every other argument goes to each block as it is. A dask array
   anywhere else is refused, naming it.
2. **The check.** The function is called once here on stand-ins of the mapped inputs:
   two rows per batch axis (``robot.random_q`` for a configuration, zeros for a rate or a
   torque, the identity for a matrix or a target), of each input's dtype and core shape.
   So every argument is checked as the in-process call checks it, bad input is refused
   before any task runs (with the message the in-process call gives, and the dask array's
   shape), and the stand-in's result gives the shape and dtype of every output: an array,
   a tuple of arrays, or a result object (a dataclass such as ``VelocitySolution``) whose
   array fields with the batch axes in front are the outputs, the others kept as they are.
3. **Chunks.** The batch axes keep the chunks of the first dask input (``q``, usually):
   the other inputs are cut as it is; the core axes are put in one chunk each. A chunk of an
   input or output that would then be larger than :data:`CHUNK_LIMIT` is refused with
   the chunking to use instead.
4. **The map.** ``dask.array.blockwise`` calls the same public function on each block:
   its rows are computed by the very code of the in-process call, so ``.compute()`` equals
   it bit for bit. A block whose call fails (a NaN among the rows) raises the same error
   class, naming the chunk, its rows and the original message.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable
from functools import cache, partial
from operator import getitem
from typing import Any

import numpy as np

from ..errors import ArmkitError, InputError, brief

#: Core axes of each configuration input, by parameter name (one when not listed).
CORE_AXES = {"J": 2, "T_target": 2, "T": 2, "source": 2}
#: The parameters mapped over blocks (those of armkit's batched functions).
MAPPED = frozenset({"q", "qd", "qdd", "tau", "F", "wrench", "xdot", "z", "q0", *CORE_AXES})
#: The largest chunk (bytes) of an input or an output: a block's call holds its inputs
#: and results in a worker's memory at once.
CHUNK_LIMIT = 2**30
#: The chunk size suggested when one is refused (dask's own default target).
SUGGESTED_BYTES = 128 * 2**20
#: Parameters whose stand-in is a configuration within the joint limits.
CONFIGURATIONS = frozenset({"q", "q0"})


@cache
def _parameters(fn: Callable[..., Any]) -> tuple[inspect.Parameter, ...]:
    return tuple(inspect.signature(fn).parameters.values())


def over_blocks(fn: Callable[..., Any], given: dict[str, Any]) -> Any:
    """``fn(**given)`` with its dask inputs mapped over their blocks: dask arrays (or a
    result object of them) of the shapes ``fn`` gives, chunked along the batch axes."""
    import dask.array as da

    what = fn.__name__
    params = _parameters(fn)
    args = {p.name: given[p.name] for p in params if given[p.name] is not p.default}
    mapped: dict[str, Any] = {}
    cut: dict[str, Any] = {}  # NumPy batches, cut alongside
    for name, value in args.items():
        if isinstance(value, da.Array):
            if name not in MAPPED:
                raise InputError(
                    f"{what}: {name} is a dask array; armkit maps only the configuration "
                    f"inputs over dask blocks ({', '.join(sorted(MAPPED & set(args)))}): give "
                    f"{name} as a NumPy array (small: {name}.compute())"
                )
            mapped[name] = value
        elif name in MAPPED and _has_batch(value, CORE_AXES.get(name, 1)):
            cut[name] = da.from_array(np.asarray(value), chunks=-1)
    mapped.update(cut)  # after the dask inputs: the first of those chunks the batch
    if args.get("out") is not None:
        raise InputError(
            f"{what}: out= takes a NumPy array, and with dask inputs the result is a lazy "
            "dask array: leave out out= (result.store(...) or da.to_zarr write it)"
        )
    static = {k: v for k, v in args.items() if k not in mapped}
    core = {name: CORE_AXES.get(name, 1) for name in mapped}
    for name, x in mapped.items():
        if any(math.isnan(c) for axis in x.chunks for c in axis):
            raise InputError(
                f"{what}: {name} has chunks of unknown size (after a selection by a mask?): "
                f"{name}.compute_chunk_sizes() first"
            )
        if x.ndim < core[name]:
            _probe(fn, static, {name: x}, core)  # the function's own message for the shape
            raise InputError(f"{what}: {name} must have at least {core[name]} axes; got shape "
                             f"{x.shape}")  # fmt: skip
    squeeze = all(x.ndim == core[name] for name, x in mapped.items())
    if squeeze:  # one configuration: a batch of one, taken apart at the end
        mapped = {name: x[None] for name, x in mapped.items()}
    result, batch_ndim = _probe(fn, static, mapped, core)
    outputs, rebuild = _outputs(what, result, batch_ndim)

    loop = tuple(f"b{i}" for i in range(batch_ndim))
    pairs: list[Any] = []
    lead = None  # the first dask input (q, say) chunks the batch: the others follow it
    for name, x in mapped.items():
        x = _whole_core(what, name, x, core[name])
        nb = x.ndim - core[name]
        if lead is None:
            lead = {batch_ndim - nb + a: (x.shape[a], x.chunks[a]) for a in range(nb)}
        else:
            x = x.rechunk({
                a: lead[batch_ndim - nb + a][1] for a in range(nb)
                if batch_ndim - nb + a in lead and lead[batch_ndim - nb + a][0] == x.shape[a] != 1
            })  # fmt: skip
        pairs += [x, loop[batch_ndim - nb :] + tuple(f"{name}.{j}" for j in range(core[name]))]
    chunkss, arrays = _unify(*pairs)
    pairs[::2] = arrays
    chunks = tuple(chunkss[i] for i in loop)
    for name, (shape, dtype) in outputs.items():
        _check_output(what, name, chunks, shape, dtype)
    block = partial(_block, fn, tuple(mapped), static, tuple(outputs), chunks)
    arrays_out = _blockwise(block, loop, chunks, pairs, outputs, f"armkit.{what}")
    if squeeze:
        arrays_out = {name: a[0] for name, a in arrays_out.items()}
    return rebuild(arrays_out)


def _has_batch(value: Any, core: int) -> bool:
    """A NumPy array (or nested list) with axes in front of its core axes."""
    if value is None or isinstance(value, (str, bytes)):
        return False
    try:
        return np.ndim(value) > core
    except Exception:  # not array-like: the function says what it takes
        return False


def stand_in(robot: Any, name: str, x: Any, core: int, batch: tuple[int, ...]) -> np.ndarray:
    """A value of ``name`` of ``x``'s dtype and core shape with batch shape ``batch``: valid
    when that dtype is a number's (else the function refuses it, as it would the blocks)."""
    from ..model import Robot

    shape = tuple(batch) + tuple(x.shape[max(0, x.ndim - core) :])
    if x.dtype.kind not in "fiu":
        return np.zeros(shape, dtype=x.dtype)
    if name in CONFIGURATIONS and isinstance(robot, Robot) and shape[-1:] == (robot.n,):
        return robot.random_q(math.prod(shape[:-1]), seed=0).reshape(shape).astype(x.dtype)
    if core == 2 and len(shape) >= 2:
        return np.broadcast_to(np.eye(shape[-2], shape[-1]), shape).astype(x.dtype)
    return np.zeros(shape, dtype=x.dtype)


def _probe(
    fn: Callable[..., Any], static: dict[str, Any], mapped: dict[str, Any], core: dict[str, int]
) -> tuple[Any, int]:
    """``fn`` called on stand-ins of the mapped inputs (two rows per batch axis, one where
    an input broadcasts along it): its result and the number of batch axes."""
    batches = {name: x.shape[: max(0, x.ndim - core[name])] for name, x in mapped.items()}
    ndim = max((len(b) for b in batches.values()), default=0)
    try:
        full = np.broadcast_shapes(*batches.values())
    except ValueError:
        shapes = ", ".join(f"{name}: {x.shape}" for name, x in mapped.items())
        raise InputError(f"{fn.__name__}: batch shapes do not broadcast ({shapes})") from None
    robot = static.get("robot", static.get("source"))
    stand = {}
    for name, x in mapped.items():
        b = batches[name]
        small = tuple(1 if d == 1 and full[ndim - len(b) + i] != 1 else 2 for i, d in enumerate(b))
        stand[name] = stand_in(robot, name, x, core[name], small)
    try:
        result = fn(**static, **stand)
    except ArmkitError as e:
        text = str(e)
        for name, x in mapped.items():
            text = text.replace(f"got shape {stand[name].shape}", f"got shape {x.shape}")
        shapes = ", ".join(f"{name} {x.shape}" for name, x in mapped.items())
        raise type(e)(
            f"{text} (armkit.scale checked the call with stand-ins for the dask inputs, "
            f"{shapes}, before running any task)"
        ) from None
    return result, ndim


def _outputs(what: str, result: Any, L: int) -> tuple[dict[Any, tuple], Callable]:
    """The outputs of a call with L batch axes, ``{key: (core shape, dtype)}``, and how to
    put the result back together from dask arrays by key."""

    def spec(a: np.ndarray) -> tuple:
        return a.shape[L:], a.dtype

    if isinstance(result, np.ndarray):
        return {0: spec(result)}, lambda arrays: arrays[0]
    if isinstance(result, tuple) and all(isinstance(a, np.ndarray) for a in result):
        outs = {i: spec(a) for i, a in enumerate(result)}
        return outs, lambda arrays: tuple(arrays[i] for i in range(len(result)))
    if dataclasses.is_dataclass(result) and not isinstance(result, type):
        batch = None
        outs = {}
        for f in dataclasses.fields(result):
            v = getattr(result, f.name)
            if isinstance(v, np.ndarray) and v.ndim >= L:
                batch = v.shape[:L] if batch is None else batch
                if v.shape[:L] == batch:
                    outs[f.name] = spec(v)
        if outs:
            return outs, lambda arrays: dataclasses.replace(result, **arrays)
    raise InputError(f"{what} gives a {type(result).__name__}, which armkit cannot map over "
                     "dask blocks; call it on NumPy arrays")  # fmt: skip


def _whole_core(what: str, name: str, x: Any, core: int) -> Any:
    """``x`` with its core axes in one chunk each, or an InputError when a chunk would then
    be larger than CHUNK_LIMIT."""
    axes = range(x.ndim - core, x.ndim)
    if all(len(x.chunks[a]) == 1 for a in axes):
        return x
    row = math.prod(x.shape[a] for a in axes) * x.dtype.itemsize
    rows = math.prod(max(c, default=0) for c in x.chunks[: x.ndim - core])
    if rows * row > CHUNK_LIMIT:
        raise InputError(
            f"{what}: {name} is split along its core axes {tuple(axes)} (chunks "
            f"{brief(x.chunks, 120)}); each row of {name} must be one chunk wide, and joined "
            f"so a chunk would be {rows * row / 2**20:,.0f} MB (the limit is "
            f"{CHUNK_LIMIT / 2**20:,.0f} MB): {name}.rechunk({_rechunk_hint(x, core, row)})"
        )
    return x.rechunk({a: -1 for a in axes})


def _rechunk_hint(x: Any, core: int, row_bytes: int) -> str:
    rows = max(1, SUGGESTED_BYTES // max(1, row_bytes))
    nb = x.ndim - core
    return (
        "{" + ", ".join([f"0: {rows}"] * (nb > 0) + [f"{a}: -1" for a in range(nb, x.ndim)]) + "}"
    )


def _check_output(what: str, name: Any, chunks: tuple, shape: tuple, dtype: np.dtype) -> None:
    row = math.prod(shape) * dtype.itemsize
    rows = math.prod(max(c, default=0) for c in chunks)
    if rows * row > CHUNK_LIMIT:
        field = "" if isinstance(name, int) else f" {name}"
        per = max(1, SUGGESTED_BYTES // max(1, row))
        raise InputError(
            f"{what}: a chunk of{field} the result would be {rows * row / 2**20:,.0f} MB "
            f"({rows:,} rows of {row:,} bytes; the limit is {CHUNK_LIMIT / 2**20:,.0f} MB): "
            f"give the inputs chunks of at most about {per:,} rows (x.rechunk({{0: {per}}}))"
        )


def _unify(*pairs: Any) -> tuple[dict, list]:
    from dask.array.core import unify_chunks

    return unify_chunks(*pairs, warn=False)


def _blockwise(
    block: Callable[..., Any],
    loop: tuple[str, ...],
    chunks: tuple,
    pairs: list[Any],
    outputs: dict[Any, tuple],
    token: str,
) -> dict[Any, Any]:
    """One task per block calling ``block(block_id, *blocks)``, and each output a dask
    array of its own (for several, taken from the block's tuple as apply_gufunc does)."""
    from dask.array.core import Array, blockwise
    from dask.highlevelgraph import HighLevelGraph
    from dask.layers import ArrayBlockIdDep

    ids = (ArrayBlockIdDep(chunks), loop)
    if len(outputs) == 1:
        ((key, (shape, dtype)),) = outputs.items()
        new = {f"out.{j}": s for j, s in enumerate(shape)}
        arr = blockwise(block, loop + tuple(new), *ids, *pairs, new_axes=new, concatenate=True,
                        align_arrays=False, token=token,
                        meta=np.empty((0,) * (len(loop) + len(shape)), dtype))  # fmt: skip
        return {key: arr}
    tmp = blockwise(block, loop, *ids, *pairs, concatenate=True, align_arrays=False, token=token,
                    meta=np.empty((0,) * len(loop), object))  # fmt: skip
    keys = [k for k in _flat(tmp.__dask_keys__())]
    out = {}
    for i, (key, (shape, dtype)) in enumerate(outputs.items()):
        name = f"{tmp.name}-{key}"
        core = (0,) * len(shape)
        layer = {(name, *k[1:], *core): (getitem, k, i) for k in keys}
        graph = HighLevelGraph.from_collections(name, layer, dependencies=[tmp])
        meta = np.empty((0,) * (len(loop) + len(shape)), dtype)
        out[key] = Array(graph, name, chunks=chunks + tuple((s,) for s in shape), meta=meta)
    return out


def _flat(keys: Any) -> list[Any]:
    if isinstance(keys, list):
        return [k for sub in keys for k in _flat(sub)]
    return [keys]


def _block(
    fn: Callable[..., Any],
    names: tuple[str, ...],
    static: dict[str, Any],
    outputs: tuple[Any, ...],
    chunks: tuple,
    block_id: tuple[int, ...],
    *blocks: np.ndarray,
) -> Any:
    """``fn`` on one block (run by a worker): the outputs, one array or a tuple of them."""
    try:
        result = fn(**static, **dict(zip(names, blocks, strict=True)))
    except ArmkitError as e:
        starts = [sum(c[:i]) for c, i in zip(chunks, block_id, strict=True)]
        rows = ", ".join(f"{s}:{s + c[i]}" for s, c, i in zip(starts, chunks, block_id,
                                                              strict=True))  # fmt: skip
        where = f"rows {rows}" if len(chunks) == 1 else f"[{rows}]"
        raise type(e)(
            f"{fn.__name__}: chunk {block_id} ({where} of {', '.join(names)}) failed: {e}"
        ) from None
    if isinstance(result, np.ndarray):
        return result
    if isinstance(result, tuple):
        return result if len(outputs) > 1 else result[0]
    values = tuple(np.asarray(getattr(result, f)) for f in outputs)
    return values if len(values) > 1 else values[0]
