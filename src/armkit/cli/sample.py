"""``armkit sample``: a workspace and dexterity map on a Dask cluster, into a Zarr store."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

from ._common import Command, UsageError, robot_arg

SAMPLE = Command(
    "sample",
    help="a workspace and dexterity map of COUNT random configurations into a Zarr store (on a "
    "Dask cluster; needs armkit[dask])",
    description="Draw COUNT configurations within the joint limits and compute, for each, the "
    "end-effector position, the manipulability and the condition number of the Jacobian, in "
    "chunks on Dask workers (a LocalCluster of this machine, or the cluster at --scheduler), "
    "written into the Zarr store --out beside the configurations (q). Run again with the same "
    "arguments, it skips the chunks already written. armkit.plot.workspace_map(OUT) draws the "
    "result.",
    options=(
        ("--count", dict(required=True, metavar="N", help="configurations, e.g. 1e9")),
        ("--out", dict(required=True, metavar="PATH", help="the Zarr store, e.g. ws.zarr")),
        ("--what", dict(default="position,manipulability,condition", metavar="LIST",
                        help="quantities: position, manipulability, condition (default all "
                        "three)")),
        ("--chunk", dict(default="1e6", metavar="N", help="rows per task (default 1e6)")),
        ("--seed", dict(default="0", metavar="S", help="the sample's seed (default 0)")),
        ("--scheduler", dict(metavar="ADDRESS", help="a running Dask scheduler, e.g. "
                             "tcp://10.0.0.5:8786 (default: a LocalCluster of this machine, one "
                             "worker per CPU)")),
        ("--workers", dict(metavar="N", help="LocalCluster: worker processes (default: CPUs)")),
        ("--timeout", dict(default="10", metavar="S", help="seconds to wait for --scheduler "
                           "(default 10)")),
        ("--no-progress", dict(action="store_true", help="no progress bar")),
    ),
)  # fmt: skip


def register(sub: Any) -> None:
    SAMPLE.add(sub, cmd_sample)


def _number(text: str, what: str, minimum: float = 1.0, maximum: float = math.inf) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):  # (argparse gives "--count=--" as a list)
        raise UsageError(f"{what} must be a number such as 1e6; got {text!r}") from None
    if not math.isfinite(v) or v < minimum:
        raise UsageError(f"{what} must be a number >= {minimum:g}; got {text!r}")
    if v > maximum:
        raise UsageError(f"{what} must be at most {maximum:g}; got {text!r}")
    return v


def _whole(text: str, what: str, minimum: int = 1) -> int:
    v = _number(text, what, minimum)
    if v != int(v):
        raise UsageError(f"{what} must be a whole number; got {text!r}")
    return int(v)


def cmd_sample(args: argparse.Namespace) -> int:
    count = _whole(args.count, "--count")
    chunk = _whole(args.chunk, "--chunk")
    seed = _whole(args.seed, "--seed", 0)
    timeout = _number(args.timeout, "--timeout", 0.1, 3600)
    workers = None if args.workers is None else _whole(args.workers, "--workers")
    if args.scheduler is not None and workers is not None:
        raise UsageError(
            "--workers sizes the LocalCluster; with --scheduler the cluster has its own"
        )
    robot = robot_arg(args)
    from ..scale.hook import MissingExtraError

    try:
        from ..scale.sample import prepare
        from ..scale.workers import connect
    except MissingExtraError as e:
        raise UsageError(str(e)) from None
    start = time.perf_counter()
    plan = prepare(robot, count, out=args.out, what=args.what, chunk=chunk, seed=seed)
    where = "no cluster needed"
    if plan.todo:
        client = connect(args.scheduler, timeout=timeout, n_workers=workers,
                         groups=("kinematics", "velocity"))  # fmt: skip
        try:
            size = len(client.scheduler_info()["workers"])
            where = f"on {args.scheduler or 'a LocalCluster'} ({size} workers)"
            store = plan.run(client, progress=not args.no_progress)
        finally:
            client.close()
    else:
        store = plan.run(None, progress=False)
    seconds = time.perf_counter() - start
    print(
        f"armkit: {store.count:,} configurations of {store.robot.name} in {args.out} "
        f"({', '.join(store.arrays)}): {len(plan.todo)} of {plan.chunks} chunks of "
        f"{plan.chunk:,} computed {where}, the others already there; {seconds:.1f} s"
    )
    return 0
