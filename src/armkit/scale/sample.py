"""A workspace and dexterity map on a Dask cluster: ``armkit sample`` and :func:`sample`.

``count`` configurations drawn uniformly within the joint limits (``Robot.random_q``), in
chunks of ``chunk`` rows; for each, the quantities asked for (:data:`QUANTITIES`), written
into a Zarr store beside the configurations themselves::

    ws.zarr/  q (count, n)  position (count, 3)  manipulability (count,)  condition (count,)
              done (chunks,)  and the arguments in the group's attributes ("armkit")

Each chunk is one task: a worker draws its rows, computes them with armkit's public
functions (``fk``, ``manipulability``, ``condition_number``) and writes them straight into
the store (no data passes through the client), then marks the chunk done. So:

- **Determinism.** Chunk i draws from ``SeedSequence(seed, spawn_key=(i,))``: the same
  rows whoever computes it, whenever; the map does not depend on the number of workers.
- **Resumable.** A run with the same arguments on an existing store skips the chunks
  marked done (a run cut short, by Ctrl-C or a lost client, goes on where it stopped);
  a store made with other arguments is refused, naming the difference.
- **Faults.** A worker that dies mid-chunk: Dask runs the chunk again elsewhere (up to
  ``distributed.scheduler.allowed-failures`` times). Zarr writes each chunk file
  atomically, a chunk covers whole Zarr chunks, and a chunk is marked done only after its
  rows are written: a chunk is in the store whole or marked not done, never twice, never
  half. A chunk whose computation fails for its input names the chunk.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, brief
from ..model import Robot
from .hook import require

require("armkit.scale.sample")

import zarr  # noqa: E402

#: What a sample can hold: name -> (core shape, meaning).
QUANTITIES = {
    "position": ((3,), "end-effector position p_world_ee (m): fk(robot, q)[..., :3, 3]"),
    "manipulability": ((), "sqrt(det(J J^T)) of the geometric Jacobian: manipulability(robot, q)"),
    "condition": ((), "s_max / s_min of the geometric Jacobian: condition_number(robot, q)"),
}
#: Format of the store's attributes.
FORMAT = "armkit-sample-1"
#: The most configurations one sample holds.
MAX_COUNT = 10**13
#: At most this many chunks: each has its own done mark (a Zarr chunk, so that workers
#: mark theirs apart), and opening a store reads every mark (10^5: about 20 s, 0.3 GB).
MAX_CHUNKS = 10**5


@dataclass(frozen=True)
class SampleStore:
    """A sample in a Zarr store (:func:`open_sample`): the arrays as dask arrays read from
    it a chunk at a time, and the arguments that made it."""

    path: str
    robot: Robot
    count: int
    chunk: int
    seed: int
    what: tuple[str, ...]
    arrays: dict[str, Any]
    done: int  # chunks written

    @property
    def complete(self) -> bool:
        return self.done == math.ceil(self.count / self.chunk)

    def __getitem__(self, name: str) -> Any:
        if name not in self.arrays:
            raise InputError(f"{self.path} holds {', '.join(self.arrays)}; not {brief(name)}")
        return self.arrays[name]

    def __repr__(self) -> str:
        chunks = math.ceil(self.count / self.chunk)
        return (
            f"SampleStore({self.path}: {self.count:,} configurations of {self.robot.name}, "
            f"{', '.join(self.arrays)}; {self.done}/{chunks} chunks of {self.chunk:,} written)"
        )


def check_what(what: str | Sequence[str]) -> tuple[str, ...]:
    """The quantities asked for, in order, each once; an InputError naming a wrong one."""
    items = [w.strip() for w in what.split(",")] if isinstance(what, str) else list(what)
    if not items or any(not isinstance(w, str) or not w for w in items):
        raise InputError(f"what must name quantities among {', '.join(QUANTITIES)}; got "
                         f"{brief(what)}")  # fmt: skip
    for w in items:
        if w not in QUANTITIES:
            raise InputError(f"what: no quantity {brief(w)}; armkit samples "
                             f"{', '.join(QUANTITIES)}")  # fmt: skip
    if len(set(items)) != len(items):
        raise InputError(f"what: a quantity is named twice: {brief(what)}")
    return tuple(items)


def _whole(x: Any, name: str, lo: int, hi: int) -> int:
    """A whole number in [lo, hi] given as an int or a float such as 1e9."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a whole number; got {brief(x)}")
    if isinstance(x, (float, np.floating)) and not (math.isfinite(x) and x == int(x)):
        raise InputError(f"{name} must be a whole number (1e6 is); got {brief(x)}")
    v = int(x)
    if not lo <= v <= hi:
        raise InputError(f"{name} must be between {lo:,} and {hi:,}; got {v:,}")
    return v


def sample(
    robot: Robot,
    count: int | float,
    *,
    out: str | Path,
    what: str | Sequence[str] = tuple(QUANTITIES),
    chunk: int | float = 10**6,
    seed: int = 0,
    client: Any = None,
    progress: bool | Callable[[int, int], None] = True,
) -> SampleStore:
    """Sample ``count`` configurations of ``robot`` and the quantities ``what`` into the
    Zarr store ``out``, chunk by chunk on the workers of ``client`` (default:
    :func:`armkit.scale.connect`, a LocalCluster of this machine). See the module docstring.

    Args:
        robot: the manipulator.
        count: configurations (a whole number; ``1e9`` is one).
        out: the store's path (or a URL Zarr opens); every worker must be able to write it
            (on a cluster of several machines: a shared file system or an object store).
        what: ``"position,manipulability,condition"`` or a sequence of those names.
        chunk: rows per task (default 10**6: about 0.5 s of work for a 7-joint arm).
        seed: the sample's seed (chunk i draws from ``SeedSequence(seed, spawn_key=(i,))``).
        client: a ``distributed.Client``; its workers should carry
            :class:`armkit.scale.Workers` (``connect`` registers it).
        progress: a progress bar on stderr (tqdm), or a function called with
            ``(rows done, count)`` after each chunk.

    Returns:
        The :class:`SampleStore`, complete.
    """
    plan = prepare(robot, count, out=out, what=what, chunk=chunk, seed=seed)
    return plan.run(client, progress)


@dataclass(frozen=True)
class Plan:
    """A sample's arguments, checked, its store made (or opened: the same arguments), and
    the chunks still to compute (:func:`prepare`; then :meth:`run`)."""

    out: str
    robot: Robot
    count: int
    chunk: int
    seed: int
    what: tuple[str, ...]
    todo: tuple[int, ...]

    @property
    def chunks(self) -> int:
        return math.ceil(self.count / self.chunk)

    def rows(self, i: int) -> tuple[int, int]:
        return i * self.chunk, min(self.count, (i + 1) * self.chunk)

    def run(self, client: Any = None, progress: Any = True) -> SampleStore:
        """Compute the chunks to do on ``client``'s workers (a LocalCluster of this machine
        when None and there is anything to do) and return the store, complete."""
        done = self.count - sum(hi - lo for lo, hi in map(self.rows, self.todo))
        report = _progress(progress, self.count, done)
        try:
            if self.todo:
                own = client is None
                if own:
                    from .workers import connect

                    client = connect(groups=("kinematics", "velocity"))
                try:
                    _run(client, self, report)
                finally:
                    if own:
                        client.close()
        finally:
            report(None)
        store = open_sample(self.out)
        if not store.complete:  # pragma: no cover - every future finished without error
            raise RuntimeError(f"armkit bug: {store.done} of {self.chunks} chunks are done")
        return store


def prepare(
    robot: Robot,
    count: int | float,
    *,
    out: str | Path,
    what: str | Sequence[str] = tuple(QUANTITIES),
    chunk: int | float = 10**6,
    seed: int = 0,
) -> Plan:
    """Check the arguments of :func:`sample`, make its store (or open it, when it holds a
    sample of the same arguments) and find the chunks to do, before any cluster is
    reached: every mistake is refused here."""
    from .._inputs import check_robot

    check_robot(robot)
    count = _whole(count, "count", 1, MAX_COUNT)
    chunk = min(_whole(chunk, "chunk", 1, 2**31 // max(robot.n, 3)), count)
    if -(-count // chunk) > MAX_CHUNKS:
        raise InputError(
            f"chunk: {count:,} configurations in chunks of {chunk:,} make "
            f"{-(-count // chunk):,} chunks; armkit keeps a done mark per chunk and reads them "
            f"all to resume, so at most {MAX_CHUNKS:,}: give a chunk of at least "
            f"{-(-count // MAX_CHUNKS):,}"
        )
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a whole number >= 0; got {brief(seed)}")
    names = check_what(what)
    if not isinstance(out, (str, Path)) or not str(out):
        raise InputError(f"out must be the path of a Zarr store; got {brief(out)}")
    group = _create(str(out), robot, count, chunk, int(seed), names)
    todo = tuple(int(i) for i in np.flatnonzero(~group["done"][:]))
    return Plan(str(out), robot, count, chunk, int(seed), names, todo)


def _attrs(robot: Robot, count: int, chunk: int, seed: int, names: tuple[str, ...]) -> dict:
    from ..files import dumps

    return {"format": FORMAT, "robot": dumps(robot), "count": count, "chunk": chunk,
            "seed": seed, "what": list(names)}  # fmt: skip


def _create(out: str, robot: Robot, count: int, chunk: int, seed: int,
            names: tuple[str, ...]) -> Any:  # fmt: skip
    """The store's group, made, or opened when it holds a sample of the same arguments."""
    want = _attrs(robot, count, chunk, seed, names)
    try:
        group = zarr.open_group(out, mode="a")
    except Exception as e:
        raise InputError(f"cannot open or make the Zarr store {brief(out)}: {e}") from None
    have = group.attrs.get("armkit")
    if have is not None or len(list(group.keys())):
        if have is None or have.get("format") != FORMAT:
            raise InputError(f"{brief(out)} is a Zarr store that holds something else than an "
                             "armkit sample; give another --out")  # fmt: skip
        differ = [k for k in want if have.get(k) != want[k]]
        if differ:
            said = "; ".join(
                f"{k}: {_show(have.get(k))} there, {_show(want[k])} asked" for k in differ
            )
            raise InputError(
                f"{brief(out)} holds a sample made with other arguments ({said}): rerun with "
                "the same ones to finish it, or give another --out"
            )
        return group
    n = robot.n
    chunks = math.ceil(count / chunk)
    group.create_array("q", shape=(count, n), chunks=(chunk, n), dtype="float64",
                       fill_value=np.nan, dimension_names=("sample", "joint"))  # fmt: skip
    for name in names:
        core = QUANTITIES[name][0]
        group.create_array(name, shape=(count, *core), chunks=(chunk, *core), dtype="float64",
                           fill_value=np.nan, attributes={"meaning": QUANTITIES[name][1]},
                           dimension_names=("sample", *(("xyz",) if core else ())))  # fmt: skip
    group.create_array("done", shape=(chunks,), chunks=(1,), dtype="bool", fill_value=False)
    group.attrs["armkit"] = want  # last: a store with attributes has every array
    return group


def _show(v: Any) -> str:
    if isinstance(v, str) and "\n" in v:
        return "another robot"
    return brief(v, 60)


def _progress(progress: Any, count: int, done: int) -> Callable[[int | None], None]:
    """``report(rows)`` after each chunk, ``report(None)`` at the end."""
    if callable(progress):
        state = [done]

        def call(rows: int | None) -> None:
            if rows is not None:
                state[0] += rows
                progress(state[0], count)

        return call
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        bar = tqdm(total=count, initial=done, unit="rows", unit_scale=True, desc="armkit sample",
                   file=sys.stderr, disable=None)  # fmt: skip

    def tick(rows: int | None) -> None:
        if bar is not None:
            bar.close() if rows is None else bar.update(rows)

    return tick


def _run(client: Any, plan: Plan, report: Callable) -> None:
    from dask.base import tokenize
    from distributed import as_completed

    p = plan
    token = tokenize(p.out, _attrs(p.robot, p.count, p.chunk, p.seed, p.what))
    futures = [
        client.submit(sample_chunk, p.out, p.robot, i, *p.rows(i), p.seed, p.what,
                      key=f"armkit-sample-{token}-{i}", retries=0, pure=False)
        for i in p.todo
    ]  # fmt: skip
    try:
        for future in as_completed(futures):
            report(future.result())
    except BaseException:
        client.cancel(futures)
        raise


def sample_chunk(out: str, robot: Robot, i: int, lo: int, hi: int, seed: int,
                 names: tuple[str, ...]) -> int:  # fmt: skip
    """Chunk i (rows lo:hi) of a sample, computed and written into the store (run by a
    worker). Returns its number of rows."""
    import armkit

    try:
        q = robot.random_q(hi - lo, seed=np.random.SeedSequence(seed, spawn_key=(i,)))
        values = {"q": q}
        for name in names:
            if name == "position":
                values[name] = armkit.fk(robot, q)[:, :3, 3]
            elif name == "manipulability":
                values[name] = armkit.manipulability(robot, q)
            else:
                values[name] = armkit.condition_number(robot, q)
    except armkit.ArmkitError as e:
        raise type(e)(f"sample chunk {i} (rows {lo}:{hi}) failed: {e}") from None
    group = zarr.open_group(out, mode="r+")
    for name, v in values.items():
        group[name][lo:hi] = v
    group["done"][i] = True  # after its rows: a chunk marked done is whole
    return hi - lo


def chunks_done(path: str | Path) -> int:
    """How many chunks of a sample the store at ``path`` holds (0 when there is none)."""
    try:
        return int(np.count_nonzero(zarr.open_group(str(path), mode="r")["done"][:]))
    except Exception:
        return 0


def open_sample(path: str | Path) -> SampleStore:
    """A sample written by :func:`sample` (``armkit sample``), its arrays read lazily."""
    import dask.array as da

    from ..files import loads
    from .stores import armkit_group

    group, a = armkit_group(path, FORMAT, "a sample written by armkit sample")
    names = ("q", *a["what"])
    arrays = {name: da.from_zarr(group[name]) for name in names}
    return SampleStore(
        path=str(path), robot=loads(a["robot"], str(path)), count=int(a["count"]),
        chunk=int(a["chunk"]), seed=int(a["seed"]), what=tuple(a["what"]), arrays=arrays,
        done=int(np.count_nonzero(group["done"][:])),
    )  # fmt: skip
