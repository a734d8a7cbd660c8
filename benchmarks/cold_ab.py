"""The first call of each public function with an empty cache, two checkouts side by side.

    python benchmarks/cold_ab.py PYTHON_A PYTHON_B [--only NAME,...]

For each function of ``cold_start.CALLS`` in turn: a fresh process of A's Python, then
one of B's, each with an empty numba cache (a fresh ``NUMBA_CACHE_DIR``), the call alone
timed (``import armkit`` and loading the robot apart), as ``cold_start.py --functions``
does for one checkout. Prints both and B / A per function, and the load average.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cold_start import CALLS, PROGRAM


def first_call(python: str, call: str) -> float:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, ARMKIT_QUIET="1")
        out = subprocess.run([python, "-c", PROGRAM.format(call=call)], env=env,
                             capture_output=True, text=True, check=True)  # fmt: skip
    return float(out.stdout.split()[1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--only", default="")
    a = p.parse_args()
    names = [n for n in CALLS if not a.only or n in a.only.split(",")]
    print(f"load {os.getloadavg()[0]:.1f}; A = {a.a}, B = {a.b}")
    for name in names:
        ta, tb = first_call(a.a, CALLS[name]), first_call(a.b, CALLS[name])
        print(f"  {name:26s} A {ta:6.2f} s   B {tb:6.2f} s   B/A {tb / ta:5.2f}", flush=True)
    print(f"load {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
