"""``armkit warm``: compile every kernel now, on every core."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import Command, UsageError

TOUR_HELP = "only what `armkit demo` runs (make demo runs this); the rest compiles at first use"
WARM = Command(
    "warm",
    help="compile armkit's kernels now, on every core (once after an install)",
    description="numba compiles each of armkit's kernels the first time it is used and caches "
    "it; this compiles them all now, in two processes where there are two CPUs, so that no "
    "later call waits (make demo and make test run it first). Run again, it only loads them.",
    options=(
        ("--jobs", dict(metavar="N", help="processes to use (default: the CPUs)")),
        ("--tour", dict(action="store_true", help=TOUR_HELP)),
    ),
    robot=False,
)


def register(sub: Any) -> None:
    WARM.add(sub, cmd_warm)


def cmd_warm(args: argparse.Namespace) -> int:
    from .._warm import TASKS, TOUR, warm

    jobs = None
    if args.jobs is not None:
        if not args.jobs.isdigit() or int(args.jobs) < 1:
            raise UsageError(f"--jobs must be a whole number >= 1; got {args.jobs!r}")
        jobs = int(args.jobs)
    tasks = TOUR if args.tour else tuple(TASKS)
    what = "the tour's" if args.tour else "the"
    print(f"armkit: compiling (or loading) {what} kernels of {len(tasks)} groups of functions...")
    seconds = warm(jobs, say=print, tasks=tasks)
    print(f"armkit: kernels ready in {seconds:.1f} s")
    return 0
