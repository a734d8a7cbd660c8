"""Simulations on a Dask cluster: ``armkit.simulate(robot, Q0, ...)`` with dask initial states.

:func:`armkit.simulate` hands a call whose ``q0``, ``qd0`` (or a per-run ``tau``) is a
dask array to :func:`simulate` here (two lines at its top, :mod:`armkit.scale.hook`):

1. ``simulate`` itself runs once here on a stand-in batch of two runs (configurations
   within the joint limits, the other arguments as given): every argument is checked as
   in-process, before any task runs, and the stand-in gives the sample times ``t`` (the
   same for every run of a batch: the fixed step's grid, ``t_eval``, or the batch's 1001
   samples) and which of the trajectory's arrays are per run.
2. Each block of runs (the chunks of ``q0`` along its first axis) is one task, the
   in-process ``simulate`` of those runs (their numbers are the in-process ones, bit for
   bit: each run's integration does not depend on the others).
3. The result is a :class:`LazyTrajectory`: a :class:`armkit.Trajectory` whose per-run
   arrays (``q``, ``qd``, ``qdd``, ``tau``, ``energy``, ``work``, ``dissipated``, ``count``,
   ``energy_balance.residual``) and ``status`` are dask arrays chunked by runs, and whose
   totals (the energy balance's drift, ``steps``, ``events``) are dask values.
   :meth:`LazyTrajectory.compute` gives the in-memory Trajectory (one pass over the
   runs), ``to_zarr(path)`` stores it without loading it whole.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import ArmkitError, InputError, brief
from ..trajectory import COMPLETED, EnergyBalance, Trajectory

#: The arguments split by runs when they are dask arrays (leading axis: the runs).
PER_RUN = ("q0", "qd0", "tau")


def simulate(given: dict[str, Any]) -> LazyTrajectory:
    """``armkit.simulate(**given)`` over blocks of runs (see the module docstring)."""
    given = dict(given)
    mapped, B = _split_inputs(given)
    given["progress"] = False  # a worker has no terminal
    static = {k: v for k, v in given.items() if k not in mapped}
    probe = _probe(static, mapped)
    fields = _per_run_fields(probe)

    from dask.array.core import Array
    from dask.highlevelgraph import HighLevelGraph

    runs, rows, blocks = _blocks(static, mapped)
    ones = (tuple(1 for _ in rows),)

    def leaf(name: str, task: Any, chunks: tuple, meta: np.ndarray) -> Any:
        core = (0,) * (meta.ndim - 1)
        lay = {(name, i, *core): (*task, (runs, i)) for i in range(len(rows))}
        g = HighLevelGraph.from_collections(name, lay, dependencies=[blocks])
        return Array(g, name, chunks=chunks, meta=meta)

    lazy = {
        path: leaf(f"{runs}-{'.'.join(path)}", (_field, path),
                   (rows, *((s,) for s in like.shape[1:])), np.empty((0,) * like.ndim, like.dtype))
        for path, like in fields.items()
    }  # fmt: skip
    summaries = leaf(f"{runs}-summary", (_summary,), ones, np.empty((0,), object))
    top = {p[0]: v for p, v in lazy.items() if len(p) == 1}
    bal = probe.energy_balance
    balance = replace(bal, residual=lazy[("energy_balance", "residual")])
    status = summaries.map_blocks(_status, chunks=(rows,), dtype=object)
    values = {f.name: getattr(probe, f.name) for f in dataclasses.fields(probe)}
    values.update(
        top, energy_balance=balance, status=status, events=(), steps=-1, elapsed=math.nan,
        message=f"{B} runs in {len(rows)} blocks on Dask, not computed yet: .compute() gives "
        "the Trajectory, .to_zarr(path) stores it",
    )  # fmt: skip
    return LazyTrajectory(**values, summaries=summaries, runs=B)


def _split_inputs(given: dict[str, Any]) -> tuple[dict[str, Any], int]:
    """The per-run inputs given as dask arrays ``(B, n)`` (and a NumPy ``qd0`` of runs, cut
    alongside ``q0``), checked, and the number of runs B."""
    import dask.array as da

    mapped = {}
    for name, value in given.items():
        if isinstance(value, da.Array):
            if name not in PER_RUN:
                raise InputError(
                    f"simulate: {name} is a dask array; armkit splits only the per-run "
                    f"inputs ({', '.join(PER_RUN)}) by runs: give {name} as a NumPy array"
                )
            if value.ndim != 2:
                raise InputError(f"simulate: {name} as a dask array must have shape (B, n) "
                                 f"(B runs); got shape {value.shape}")  # fmt: skip
            mapped[name] = value
    if any(math.isnan(c) for x in mapped.values() for c in x.chunks[0]):
        raise InputError("simulate: the runs' chunks are of unknown size: x.compute_chunk_sizes()")
    B = max(x.shape[0] for x in mapped.values())
    for name, x in mapped.items():
        if x.shape[0] not in (1, B):
            raise InputError(f"simulate: {name} has {x.shape[0]} runs and another input {B}")
    if isinstance(given.get("qd0"), np.ndarray) and np.ndim(given["qd0"]) == 2:
        mapped["qd0"] = da.from_array(given["qd0"], chunks=-1)  # cut alongside q0
    return mapped, B


def _probe(static: dict[str, Any], mapped: dict[str, Any]) -> Trajectory:
    """The call run on a stand-in batch of two runs, before any task: its mistakes said
    now, its result the template of the lazy one."""
    from ..simulate import simulate as run
    from .arrays import stand_in

    robot = static["robot"]
    stand = {}
    for name, x in mapped.items():
        stand[name] = stand_in(robot, "q" if name == "q0" else name, x, 1, (2,))
    try:
        return run(**static, **stand)
    except ArmkitError as e:
        shapes = ", ".join(f"{k} {x.shape}" for k, x in mapped.items())
        raise type(e)(
            f"{e} (armkit.scale checked the call with a stand-in batch of two runs for the dask "
            f"inputs, {shapes}, before running any task)"
        ) from None


def _blocks(static: dict[str, Any], mapped: dict[str, Any]) -> tuple[str, tuple, Any]:
    """The graph of the blocks of runs, a Trajectory each: its name, the runs of each
    block, and the dask array of the blocks."""
    from dask.array.core import Array, unify_chunks
    from dask.base import tokenize
    from dask.highlevelgraph import HighLevelGraph

    pairs: list[Any] = []
    for x in mapped.values():
        x = x if len(x.chunks[1]) == 1 else x.rechunk({1: -1})
        pairs += [x, ("run", f"j{len(pairs)}")]
    chunkss, arrays = unify_chunks(*pairs, warn=False)
    rows = chunkss["run"]
    names = tuple(mapped)
    runs = f"armkit.simulate-{tokenize(static, *arrays)}"
    layer: dict[Any, Any] = {}
    for i in range(len(rows)):
        keys = [(a.name, i if a.shape[0] > 1 else 0, 0) for a in arrays]
        layer[(runs, i)] = (_run_block, static, names, *keys)
    graph = HighLevelGraph.from_collections(runs, layer, dependencies=arrays)
    ones = (tuple(1 for _ in rows),)
    return runs, rows, Array(graph, runs, chunks=ones, meta=np.empty((0,), object))


def _per_run_fields(probe: Trajectory) -> dict[tuple[str, ...], np.ndarray]:
    """The arrays of a two-run trajectory that are per run (leading axis 2), by field path
    (``("q",)``, ``("energy_balance", "residual")``); ``t`` is shared by the runs."""
    out = {}
    for f in dataclasses.fields(probe):
        v = getattr(probe, f.name)
        if f.name == "t":
            continue
        if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == 2:
            out[(f.name,)] = v
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            for g in dataclasses.fields(v):
                w = getattr(v, g.name)
                if isinstance(w, np.ndarray) and w.ndim >= 1 and w.shape[0] == 2:
                    out[(f.name, g.name)] = w
    if ("energy_balance", "residual") not in out:  # pragma: no cover - Trajectory changed
        raise RuntimeError("armkit bug: a batch Trajectory without energy_balance.residual")
    return out


def _run_block(static: dict[str, Any], names: tuple[str, ...], *blocks: np.ndarray) -> Trajectory:
    """The runs of one block, in-process (run by a worker)."""
    from ..simulate import simulate as run

    rows = max(b.shape[0] for b in blocks)
    arrays = {n: (b if b.shape[0] == rows else np.broadcast_to(b, (rows, b.shape[1])))
              for n, b in zip(names, blocks, strict=True)}  # fmt: skip
    try:
        return run(**static, **arrays)
    except ArmkitError as e:
        raise type(e)(f"simulate: a block of {rows} runs failed: {e}") from None


def _field(path: tuple[str, ...], tr: Trajectory) -> np.ndarray:
    v: Any = tr
    for p in path:
        v = getattr(v, p)
    return np.asarray(v)


def _summary(tr: Trajectory) -> np.ndarray:
    """What a block adds to the totals, as a one-element object array."""
    bal = tr.energy_balance
    out = np.empty(1, object)
    out[0] = {
        "status": tuple(tr.status), "events": tuple(tr.events), "steps": int(tr.steps),
        "elapsed": float(tr.elapsed), "drift": float(bal.drift), "scale": float(bal.scale),
        "passive": bool(bal.passive), "message": tr.message, "runs": len(tr),
    }  # fmt: skip
    return out


def _status(block: np.ndarray) -> np.ndarray:
    return np.array(block[0]["status"], dtype=object)


def merge(summaries: list[dict], probe: LazyTrajectory) -> dict[str, Any]:
    """The totals of a batch from its blocks' summaries: status, events (members
    renumbered), steps, elapsed (the workers' seconds, summed), the energy balance's drift,
    scale and verdict, and a message."""
    status: list[str] = []
    events = []
    for s in summaries:
        events += [replace(e, member=e.member + len(status)) for e in s["events"]]
        status += s["status"]
    drift = max(s["drift"] for s in summaries)
    scale = max(s["scale"] for s in summaries)
    tol = probe.energy_balance.tolerance
    B = len(status)
    bad = [b for b, s in enumerate(status) if s != COMPLETED]
    if not bad:
        message = f"completed: all {B} runs reached {probe.duration:g} s"
    else:
        at, b = 0, bad[0]
        for s in summaries:  # the block of the first run that stopped, and its message
            if b < at + s["runs"]:
                first = s["message"]
                break
            at += s["runs"]
        message = f"{len(bad)} of {B} runs stopped early; the first, [{b}] (its block: {first})"
    return {
        "status": tuple(status),
        "events": tuple(sorted(events, key=lambda e: (e.t, e.member))),
        "steps": sum(s["steps"] for s in summaries),
        "elapsed": sum(s["elapsed"] for s in summaries),
        "message": message,
        "balance": {
            "drift": drift,
            "scale": scale,
            "relative": drift / scale,
            "ok": drift / scale <= tol,
            "passive": all(s["passive"] for s in summaries),
        },
    }


@dataclass(frozen=True, eq=False, repr=False)
class LazyTrajectory(Trajectory):
    """A :class:`armkit.Trajectory` of B runs not computed yet (from ``armkit.simulate``
    with dask initial states): its per-run arrays and ``status`` are dask arrays (chunked
    by runs); ``t``, ``method``, ``dt``, ``duration`` and the others that every run shares
    are as in-process. ``events`` and ``steps`` are known once computed: :meth:`compute`
    gives the in-memory Trajectory, ``to_zarr(path)`` writes it to a Zarr store as the
    workers finish (its arrays never pass through the client)."""

    summaries: Any = None
    runs: int = 0

    def compute(self, **options: Any) -> Trajectory:
        """The Trajectory in memory: every run computed (once), with the totals. Options go
        to ``dask.compute``."""
        import dask

        paths = _array_paths(self)
        values = dask.compute(*[_get(self, p) for p in paths], self.summaries, **options)
        arrays, summaries = values[:-1], list(values[-1])
        return self.assemble(dict(zip(paths, arrays, strict=True)), summaries)

    def assemble(self, arrays: dict[tuple[str, ...], Any], summaries: list[dict]) -> Trajectory:
        """A plain Trajectory from the per-run arrays (NumPy or dask, by field path) and the
        blocks' summaries."""
        totals = merge(summaries, self)
        bal = self.energy_balance
        residual = arrays.get(("energy_balance", "residual"), bal.residual)
        balance = EnergyBalance(
            passive=totals["balance"]["passive"], residual=residual,
            drift=totals["balance"]["drift"], scale=totals["balance"]["scale"],
            relative=totals["balance"]["relative"], tolerance=bal.tolerance,
            ok=totals["balance"]["ok"],
        )  # fmt: skip
        top = {p[0]: v for p, v in arrays.items() if len(p) == 1}  # the others stay lazy
        plain = {f.name: getattr(self, f.name) for f in dataclasses.fields(Trajectory)}
        plain.update(top, energy_balance=balance, status=totals["status"],
                     events=totals["events"], steps=totals["steps"],
                     elapsed=totals["elapsed"], message=totals["message"])  # fmt: skip
        return Trajectory(**plain)

    @property
    def batch(self) -> bool:
        return True

    def __len__(self) -> int:
        return self.runs

    def __getitem__(self, b: int) -> Trajectory:
        """Member b, computed (only its block's runs)."""
        B = self.runs
        if not isinstance(b, (int, np.integer)) or not -B <= int(b) < B:
            raise InputError(f"member must be an integer in [{-B}, {B}); got {brief(b)}")
        b = int(b) % B
        rows = self.q.chunks[0]
        i, at = 0, 0
        while b >= at + rows[i]:
            at, i = at + rows[i], i + 1
        import dask

        paths = _array_paths(self)
        parts = dask.compute(*[_get(self, p).blocks[i] for p in paths], self.summaries.blocks[i])
        block = self.assemble(dict(zip(paths, parts[:-1], strict=True)), list(parts[-1]))
        return block[b - at]

    def __repr__(self) -> str:
        name = self.robot.name if self.robot is not None else "robot"
        how = self.method + (f" dt={self.dt:g}" if self.dt is not None else f" rtol={self.rtol:g}")
        blocks = len(self.q.chunks[0])
        return (f"LazyTrajectory({self.runs} runs of {name} in {blocks} blocks, {how}, "
                f"{len(self.t)} samples over {self.duration:g} s: not computed yet)")  # fmt: skip

    def explain(self) -> str:
        return f"{self!r}\n{self.message}"

    def plot(self, **options: Any) -> Any:
        return self.compute().plot(**options)

    def to_csv(self, path: Any) -> Any:
        return self.compute().to_csv(path)

    def save(self, path: Any) -> Any:
        return self.compute().save(path)


def _array_paths(tr: LazyTrajectory) -> list[tuple[str, ...]]:
    import dask.array as da

    out = [(f.name,) for f in dataclasses.fields(Trajectory)
           if f.name != "status" and isinstance(getattr(tr, f.name), da.Array)]  # fmt: skip
    return [*out, ("energy_balance", "residual")]


def _get(tr: Any, path: tuple[str, ...]) -> Any:
    for p in path:
        tr = getattr(tr, p)
    return tr
