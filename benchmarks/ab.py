"""Two versions of armkit on the same workloads, in one run: A B A B ..., medians and ratios.

    python benchmarks/ab.py A B [--pairs 4] [--env-b NAME=VALUE] [-- workloads.py options]

A and B are each a source folder holding the ``armkit`` package (a checkout's ``src``, as
``git worktree add /tmp/old <commit>`` makes one: its numba cache must be warm, e.g. by
one run of this script beforehand) or ``.`` for this checkout; ``--env-b`` sets a variable
for B only (``ARMKIT_KEEP_MB=0``: the memory pool off). Each of the ``--pairs`` pairs
runs ``workloads.py --json`` once with A and once with B (in turn, A first in even pairs,
B first in odd ones, so that a drift of the shared machine's load favours neither), each
in a fresh process. Prints per workload the median over the pairs of A's and of B's
figure and the median of the pairwise ratios B / A (above 1: B is slower), and the load
average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def once(src: str, env_extra: dict[str, str], args: list[str]) -> dict[str, float]:
    env = dict(os.environ, ARMKIT_QUIET="1", **env_extra)
    if src != ".":
        env["PYTHONPATH"] = str(Path(src).resolve())
    out = subprocess.run(
        [sys.executable, str(HERE / "workloads.py"), "--json", *args],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--pairs", type=int, default=4)
    p.add_argument("--env-b", action="append", default=[], metavar="NAME=VALUE")
    argv = sys.argv[1:] if argv is None else argv
    cut = argv.index("--") if "--" in argv else len(argv)
    a, rest = p.parse_args(argv[:cut]), argv[cut + 1 :]
    env_b = dict(kv.split("=", 1) for kv in a.env_b)
    load0 = os.getloadavg()
    A: list[dict[str, float]] = []
    B: list[dict[str, float]] = []
    for k in range(a.pairs):
        order = [(a.a, {}, A), (a.b, env_b, B)]
        for src, env, into in order if k % 2 == 0 else order[::-1]:
            into.append(once(src, env, rest))
    load1 = os.getloadavg()
    print(f"load {load0[0]:.1f} -> {load1[0]:.1f}; {a.pairs} pairs; A = {a.a}, B = {a.b} {env_b}")
    print(f"{'workload':40s} {'A':>10s} {'B':>10s} {'B/A':>7s}")
    for key in A[0]:
        ra = statistics.median(r[key] for r in A)
        rb = statistics.median(r[key] for r in B)
        ratio = statistics.median(y[key] / x[key] for x, y in zip(A, B, strict=True))
        print(f"{key:40s} {ra:10.3f} {rb:10.3f} {ratio:7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
