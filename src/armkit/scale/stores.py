"""A :class:`armkit.Trajectory` in a Zarr store: ``Trajectory.to_zarr(path)`` and
``armkit.Trajectory.from_zarr(path)`` (two thin methods of Trajectory call these).

The store is a Zarr group: one array per sampled quantity (``t (k,)``; ``q``, ``qd``,
``qdd``, ``tau`` ``(B, k, n)``; ``energy``, ``work``, ``dissipated``, ``residual`` (the
energy balance's) ``(B, k)``; ``count``, ``status`` ``(B,)``; without the B axis for one
run), chunked by runs, and the rest (method, dt, the balance's verdict, the events, the
robot's file) in the group's attributes under ``"armkit"``.

- Written from a :class:`~armkit.scale.simulation.LazyTrajectory` (``armkit.simulate``
  with dask inputs), each block of runs goes from the worker that computed it straight
  into the store (Zarr chunks aligned with the blocks: no two tasks write one chunk), and
  only the blocks' small summaries come back to the client; the runs are computed once.
  From a Trajectory in memory (or one whose arrays are dask arrays) the same layout.
- Read back, the per-run arrays are dask arrays reading the store a chunk at a time; the
  rest is as it was: ``repr``, ``status``, ``events`` work without loading anything big.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, brief
from ..trajectory import EnergyBalance, Event, Trajectory
from .hook import require

require("Trajectory.to_zarr / from_zarr")

import dask  # noqa: E402
import dask.array as da  # noqa: E402
import zarr  # noqa: E402

FORMAT = "armkit-trajectory-1"
#: Per-run arrays by field path, and their names in the store.
ARRAYS = {
    ("q",): "q", ("qd",): "qd", ("qdd",): "qdd", ("tau",): "tau", ("energy",): "energy",
    ("work",): "work", ("dissipated",): "dissipated", ("count",): "count",
    ("energy_balance", "residual"): "residual",
}  # fmt: skip
#: A chunk's size when the runs come in memory (bytes of the largest array).
CHUNK_BYTES = 64 * 2**20


def _get(tr: Any, path: tuple[str, ...]) -> Any:
    for p in path:
        tr = getattr(tr, p)
    return tr


def to_zarr(tr: Trajectory, path: str | Path) -> Path:
    """Write ``tr`` into a new Zarr store at ``path`` (see the module docstring)."""
    from .simulation import LazyTrajectory

    path = Path(path)
    if path.exists():
        raise InputError(f"{brief(str(path))} exists: Trajectory.to_zarr writes a new store "
                         "(remove it first, or give another path)")  # fmt: skip
    lazy = isinstance(tr, LazyTrajectory)
    sources = {name: _get(tr, p) for p, name in ARRAYS.items()}
    runs = _run_chunks(tr, sources)
    group = zarr.open_group(str(path), mode="w-")
    group.create_array("t", data=np.asarray(tr.t))
    stores, targets = [], []
    for name, x in sources.items():
        batch = tr.batch and np.ndim(x) >= 1
        shape, dtype = tuple(x.shape), np.dtype(x.dtype)
        chunks = (runs, *shape[1:]) if batch else shape
        z = group.create_array(name, shape=shape, chunks=chunks or (1,), dtype=dtype,
                               fill_value=np.nan if dtype.kind == "f" else 0)  # fmt: skip
        if isinstance(x, da.Array):
            stores.append(x.rechunk({0: runs}) if batch else x)
            targets.append(z)
        else:
            z[...] = x
    summaries = tr.summaries if lazy else None
    if stores or lazy:
        stored = da.store(stores, targets, lock=False, compute=False) if stores else None
        done = dask.compute(stored, summaries)
        summaries = done[1]
    full = tr.assemble({}, list(summaries)) if lazy else tr
    status = np.asarray(full.status, dtype=str)
    group.create_array("status", shape=status.shape or (1,), dtype=str)[...] = (
        status if status.shape else status[None]
    )
    group.attrs["armkit"] = _attributes(full)
    return path


def _run_chunks(tr: Trajectory, sources: dict[str, Any]) -> int:
    """Runs per chunk: a dask source's (its largest block), else about CHUNK_BYTES."""
    for x in sources.values():
        if isinstance(x, da.Array) and tr.batch:
            return int(max(x.chunks[0]))
    q = sources["q"]
    per_run = max(1, int(np.prod(q.shape[1:])) * 8) if tr.batch else 1
    return max(1, min(int(q.shape[0]) if tr.batch else 1, CHUNK_BYTES // per_run))


def _attributes(tr: Trajectory) -> dict[str, Any]:
    from ..files import dumps

    robot = ""
    if tr.robot is not None:
        try:
            robot = dumps(tr.robot)
        except Exception:  # a robot no robot file can hold: stored without it
            robot = ""
    bal = tr.energy_balance
    return {
        "format": FORMAT, "batch": bool(tr.batch), "message": tr.message,
        "method": tr.method, "dt": tr.dt, "rtol": tr.rtol, "atol": tr.atol,
        "joint_limits": tr.joint_limits, "duration": tr.duration, "steps": int(tr.steps),
        "elapsed": float(tr.elapsed),
        "events": [dataclasses.asdict(e) for e in tr.events],
        "balance": {k: _plain(getattr(bal, k))
                    for k in ("passive", "drift", "scale", "relative", "tolerance", "ok")},
        "robot": robot,
    }  # fmt: skip


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def armkit_group(path: str | Path, form: str, what: str) -> tuple[Any, dict[str, Any]]:
    """The Zarr group at ``path`` and its ``"armkit"`` attributes, which must be of format
    ``form``; an InputError saying the store is not ``what`` otherwise."""
    try:
        group = zarr.open_group(str(path), mode="r")
    except Exception as e:
        raise InputError(f"{brief(str(path))} is not a Zarr store ({type(e).__name__}: "
                         f"{brief(str(e), 200)})") from None  # fmt: skip
    a = group.attrs.get("armkit")
    if not isinstance(a, dict) or a.get("format") != form:
        raise InputError(f"{brief(str(path))} is not {what}")
    return group, a


def from_zarr(path: str | Path) -> Trajectory:
    """The Trajectory in the Zarr store at ``path`` (written by ``Trajectory.to_zarr``),
    its per-run arrays dask arrays read from the store a chunk at a time."""
    group, a = armkit_group(path, FORMAT, "a Trajectory written by Trajectory.to_zarr")
    if a["batch"]:
        arrays = {name: da.from_zarr(group[name]) for name in ARRAYS.values()}
    else:  # one run: small, and read as NumPy arrays (as Trajectory.load gives them)
        arrays = {name: np.asarray(group[name][...]) for name in ARRAYS.values()}
    status = np.asarray(group["status"][...]).tolist()
    if not a["batch"]:
        status = status[:1]
    robot = None
    if a["robot"]:
        from ..files import loads

        robot = loads(a["robot"], str(path))
    b = a["balance"]
    balance = EnergyBalance(residual=arrays["residual"], **b)
    values = {p[0]: arrays[name] for p, name in ARRAYS.items() if len(p) == 1}
    values["count"] = np.asarray(group["count"][...])  # small; indexed per member
    return Trajectory(
        t=np.asarray(group["t"][...]), **values, energy_balance=balance,
        status=tuple(str(s) for s in status), message=a["message"],
        events=tuple(Event(**e) for e in a["events"]), method=a["method"], dt=a["dt"],
        rtol=a["rtol"], atol=a["atol"], joint_limits=a["joint_limits"],
        duration=a["duration"], steps=a["steps"], elapsed=a["elapsed"], robot=robot,
    )  # fmt: skip
