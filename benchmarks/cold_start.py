"""How long armkit takes before its first answer, on this machine.

    python benchmarks/cold_start.py [--functions [--only GLOB] [--python PY]] [--demo] [--test]

- ``--functions``: the first call of each public function in a fresh process with an empty
  numba cache (a fresh ``NUMBA_CACHE_DIR``: numba's user-provided cache directory comes
  before the one beside the sources), one configuration of the PUMA 560, wall time of the
  call alone (``import armkit`` and loading the robot are timed apart), then the same
  again with that cache filled (warm).
- ``--demo``: ``git clone`` of this repository into an empty folder, then ``make demo``
  there, wall time of the whole (venv, install, one-time compile, the tour); then
  ``make demo`` again.
- ``--test``: ``make test`` in that clone twice, cold (empty cache: the clone's own
  ``__pycache__``) and warm.

Prints a table and writes ``results/cold_start.json``.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from _report import environment, write  # noqa: E402

CALLS = {
    "fk": "armkit.fk(r, q)",
    "fk_all": "armkit.fk_all(r, q)",
    "jacobian": "armkit.jacobian(r, q)",
    "jacobian (batch)": "armkit.jacobian(r, Q)",
    "jacobian_numeric": "armkit.jacobian_numeric(r, q)",
    "solve_velocity": "armkit.solve_velocity(armkit.jacobian(r, q), np.ones(6))",
    "singularity": "armkit.singularity(r, q)",
    "ik": "armkit.ik(r, armkit.fk(r, q))",
    "resolved_rate": "armkit.resolved_rate(r, q, xdot=[0.01, 0, 0, 0, 0, 0], duration=0.1)",
    "joint_torques": "armkit.joint_torques(r, q, np.ones(6))",
    "gravity_torques": "armkit.gravity_torques(r, q)",
    "wrench_from_torques": "armkit.wrench_from_torques(r, q, np.ones(6))",
    "kinetic_energy": "armkit.kinetic_energy(r, q, qd)",
    "potential_energy": "armkit.potential_energy(r, q)",
    "mass_matrix": "armkit.mass_matrix(r, q)",
    "mass_matrix (batch)": "armkit.mass_matrix(r, Q)",
    "christoffel": "armkit.christoffel(r, q)",
    "coriolis_matrix": "armkit.coriolis_matrix(r, q, qd)",
    "inverse_dynamics": "armkit.inverse_dynamics(r, q, qd, qd)",
    "inverse_dynamics (batch)": "armkit.inverse_dynamics(r, Q, qd, qd)",
    "forward_dynamics": "armkit.forward_dynamics(r, q, qd, qd)",
    "forward_dynamics (batch)": "armkit.forward_dynamics(r, Q, qd, qd)",
    "simulate (RK45)": "armkit.simulate(r, q, duration=0.01, joint_limits='ignore')",
    "simulate (rk4)": "armkit.simulate(r, q, duration=0.01, method='rk4', joint_limits='ignore')",
    "simulate (rk4, batch)": "armkit.simulate(r, Q[:8], duration=0.01, method='rk4', "
    "joint_limits='ignore')",
}

PROGRAM = """
import time
t0 = time.perf_counter()
import numpy as np
import armkit
r = armkit.load("puma560")
q = r.random_q(seed=1); qd = np.ones(6); Q = r.random_q(100, seed=2)
t1 = time.perf_counter()
{call}
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def first_calls(python: str, only: str | None = None) -> list[dict]:
    rows = []
    for name, call in CALLS.items():
        if only and not fnmatch.fnmatch(name, only):
            continue
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, ARMKIT_QUIET="1")
            times = []
            for _ in range(2):  # cold, then warm
                out = subprocess.run([python, "-c", PROGRAM.format(call=call)], env=env,
                                     capture_output=True, text=True, check=True)  # fmt: skip
                times.append([float(x) for x in out.stdout.split()])
        rows.append({"function": name, "import": times[0][0], "cold": times[0][1],
                     "warm": times[1][1]})  # fmt: skip
        print(f"  {name:26s} cold {times[0][1]:6.2f} s   warm {times[1][1]:6.3f} s", flush=True)
    return rows


def timed(cmd: list[str], cwd: Path) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    return time.perf_counter() - t


def fresh_clone() -> Path:
    where = Path(tempfile.mkdtemp(prefix="armkit-cold-"))
    subprocess.run(["git", "clone", "-q", str(ROOT), str(where / "armkit")], check=True)
    return where / "armkit"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--functions", action="store_true")
    ap.add_argument("--demo", action="store_true")
    ap.add_argument("--test", action="store_true")
    ap.add_argument("--all", action="store_true")
    ap.add_argument("--only", metavar="PATTERN", help="--functions: only these (a glob)")
    ap.add_argument("--python", default=sys.executable,
                    help="--functions: the interpreter (another checkout's venv)")  # fmt: skip
    a = ap.parse_args()
    if a.all or not (a.functions or a.demo or a.test):
        a.functions = a.demo = a.test = True
    result: dict = {"meta": environment(" ".join(["benchmarks/cold_start.py", *sys.argv[1:]]))}
    if a.functions:
        print("first call of each function in a fresh process (PUMA 560), empty cache:")
        result["first_calls"] = first_calls(a.python, a.only)
    clone = None
    if a.demo or a.test:
        clone = fresh_clone()
        print(f"fresh clone in {clone}")
    if a.demo:
        result["demo_cold"] = timed(["make", "demo"], clone)
        result["demo_warm"] = timed(["make", "demo"], clone)
        print(f"  make demo on a fresh clone: {result['demo_cold']:.1f} s "
              f"(venv, install, compile, tour); again: {result['demo_warm']:.1f} s")  # fmt: skip
    if a.test:
        result["test_cold"] = timed(["make", "test"], clone)
        result["test_warm"] = timed(["make", "test"], clone)
        print(f"  make test: {result['test_cold']:.1f} s cold, {result['test_warm']:.1f} s warm")
    if clone is not None:
        shutil.rmtree(clone.parent, ignore_errors=True)
    path = write("cold_start", result)
    print(f"(written to {path})")


if __name__ == "__main__":
    main()
