"""Where numba's compile time goes: ``armkit warm`` tasks run in one process, in order, with
an empty cache, and numba's ``numba:compile`` events summed per function for the last task.

    NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python benchmarks/compile_events.py \\
        "newton_euler,simulate (rk4)" [--top 25]

Give the tasks the one you look at builds on first, as its lane in ``armkit._warm.LANES``
runs them (the earlier tasks' compile is not counted). Prints the task's wall time, and per
function: its exclusive time (what compiling it took, without what it compiled inside it),
its inclusive time and how many times it was compiled (once per set of argument types: a
function compiled for plain arrays and for lanes shows 2). The cache must be empty, or the
figures are of loading, not compiling: set ``NUMBA_CACHE_DIR`` to a new folder.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from typing import Any

from numba.core import event


class _Listener(event.Listener):
    """Exclusive and inclusive seconds and a count per compiled function, while ``on``."""

    def __init__(self) -> None:
        self.stack: list[list[Any]] = []
        self.exclusive: collections.Counter[str] = collections.Counter()
        self.inclusive: collections.Counter[str] = collections.Counter()
        self.count: collections.Counter[str] = collections.Counter()
        self.on = False

    def on_start(self, ev: event.Event) -> None:
        fn = getattr(ev.data.get("dispatcher"), "py_func", None)
        name = f"{str(fn.__module__).rsplit('.', 1)[-1]}.{fn.__qualname__}" if fn else "?"
        self.stack.append([name, time.perf_counter(), 0.0])

    def on_end(self, ev: event.Event) -> None:
        if not self.stack:
            return
        name, t0, inside = self.stack.pop()
        dt = time.perf_counter() - t0
        if self.on:
            self.exclusive[name] += dt - inside
            self.inclusive[name] += dt
            self.count[name] += 1
        if self.stack:
            self.stack[-1][2] += dt


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("tasks", help="warm tasks, comma-separated; the last one is measured")
    p.add_argument("--top", type=int, default=25)
    a = p.parse_args(argv)
    from armkit import _warm

    tasks = [t.strip() for t in a.tasks.split(",")]
    unknown = [t for t in tasks if t not in _warm.TASKS]
    if unknown:
        print(f"unknown task {unknown[0]!r}; the tasks: {', '.join(_warm.TASKS)}", file=sys.stderr)
        return 2
    if "NUMBA_CACHE_DIR" not in os.environ:
        print("note: NUMBA_CACHE_DIR is not set; with a warm cache this measures loading",
              file=sys.stderr)  # fmt: skip
    listener = _Listener()
    event.register("numba:compile", listener)
    for name in tasks[:-1]:
        t0 = time.perf_counter()
        _warm.TASKS[name]()
        print(f"{name}: {time.perf_counter() - t0:.1f} s (not counted)")
    listener.on = True
    t0 = time.perf_counter()
    _warm.TASKS[tasks[-1]]()
    total = time.perf_counter() - t0
    print(f"{tasks[-1]}: {total:.1f} s; compile events {sum(listener.exclusive.values()):.1f} s")
    for name, seconds in listener.exclusive.most_common(a.top):
        print(f"  {name:50s} {seconds:6.1f} s exclusive {listener.inclusive[name]:6.1f} s "
              f"inclusive  x{listener.count[name]}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
