"""What a fresh result array costs: writing a new 39 MB array (the size of 100,000 Panda mass
matrices) right after the previous one was freed, and after a pause.

On a virtual machine that hands freed memory back to its host (Linux's free page
reporting, as on the Firecracker VM these benchmarks run on: ``page_reporting`` on the
kernel command line), memory freed for a couple of seconds has to be backed by the host
again when it is next touched. A benchmark that interleaves a batched call with seconds of
other work pays that on every run; a Python loop of small calls, which reuses the same
small blocks, does not. ``out=`` avoids it (docs/benchmarks.md, "Fresh memory").

    .venv/bin/python benchmarks/fresh_memory.py [--mb 39] [--pause 3]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def touch(nbytes: int) -> float:
    """ms to fill a new array of nbytes (its first touch: the page faults)."""
    a = np.empty(nbytes // 8)
    t0 = time.perf_counter()
    a.fill(1.0)
    return (time.perf_counter() - t0) * 1e3


def reused(nbytes: int) -> float:
    """ms to fill an array that was written before (no page faults)."""
    a = np.empty(nbytes // 8)
    a.fill(0.0)
    t0 = time.perf_counter()
    a.fill(1.0)
    return (time.perf_counter() - t0) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mb", type=float, default=39.2, help="array size in MB (default 39.2)")
    ap.add_argument("--pause", type=float, default=3.0, help="seconds between (default 3)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    nbytes = int(args.mb * 1e6)
    cmdline = Path("/proc/cmdline")
    reporting = cmdline.exists() and "page_reporting" in cmdline.read_text()
    print(f"free page reporting on the kernel command line: {'yes' if reporting else 'no'}")
    touch(nbytes)  # the process's first big array
    back_to_back = [touch(nbytes) for _ in range(args.rounds)]
    after_pause = []
    for _ in range(args.rounds):
        time.sleep(args.pause)
        after_pause.append(touch(nbytes))
    same = [reused(nbytes) for _ in range(args.rounds)]
    for label, ms in (
        ("a new array, right after the last was freed", back_to_back),
        (f"a new array, {args.pause:g} s after the last was freed", after_pause),
        ("the same array again (out=)", same),
    ):
        print(f"{label:<52} {' '.join(f'{t:6.1f}' for t in ms)} ms")


if __name__ == "__main__":
    main()
