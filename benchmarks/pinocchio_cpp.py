"""One RK4 trajectory three ways (issue 12's single-trajectory target): armkit's compiled
``"rk4"``, classic RK4 in C++ over ``pinocchio::aba`` (benchmarks/cpp/rk4_pinocchio.cpp,
built here with g++ against the headers of the installed ``pin`` and ``cmeel-eigen``), and
the same RK4 in Python over ``pinocchio.aba``.

The C++ loop is what Pinocchio's own compiled forward dynamics gives when no Python runs per
step: it says how far "10x the Python loop" is from what compiled code over Pinocchio
reaches on this machine. The same trajectory as benchmarks/simulate.py (the PUMA 560 from
rest at its nominal pose, 1 s at dt = 1 ms, no friction, no torque); the three final states
are checked equal first. The build (about a minute: Pinocchio's headers) is kept in
benchmarks/.build. Writes benchmarks/results/pinocchio_cpp.json.

    .venv/bin/python benchmarks/pinocchio_cpp.py [--rounds 30]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import armkit
from armkit.interop import to_pinocchio

HERE = Path(__file__).parent
SOURCE = HERE / "cpp" / "rk4_pinocchio.cpp"
BUILD = HERE / ".build"
RESULTS = HERE / "results" / "pinocchio_cpp.json"
Q_NOMINAL = np.array([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
# Pinocchio's exported compile definitions (its CMake target's INTERFACE_COMPILE_DEFINITIONS)
DEFINES = [
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
]
FLAGS = ["-O3", "-march=native", "-DNDEBUG", "-std=c++17"]


def prefix() -> Path:
    """The cmeel prefix the ``pin`` wheel installs into (headers and libraries)."""
    import pinocchio

    for parent in Path(pinocchio.__file__).resolve().parents:
        if parent.name == "cmeel.prefix":
            return parent
    sys.exit("pinocchio_cpp: cannot find the pin wheel's cmeel.prefix (include/pinocchio)")


def build() -> Path:
    """The compiled benchmark, built once per source and flags."""
    root = prefix()
    eigen = root / "include" / "eigen3"
    if not (eigen / "Eigen").is_dir():
        sys.exit(
            "pinocchio_cpp: Eigen's headers are missing: pip install cmeel-eigen (armkit[bench])"
        )
    cxx = shutil.which(os.environ.get("CXX", "g++"))
    if cxx is None:
        sys.exit("pinocchio_cpp: no C++ compiler (g++, or set CXX)")
    cmd = [cxx, *FLAGS, *DEFINES, f"-I{eigen}", f"-I{root / 'include'}", str(SOURCE),
           f"-L{root / 'lib'}", "-lpinocchio_default", f"-Wl,-rpath,{root / 'lib'}"]  # fmt: skip
    key = hashlib.sha256((SOURCE.read_text() + " ".join(cmd)).encode()).hexdigest()[:12]
    exe = BUILD / f"rk4_pinocchio-{key}"
    if not exe.exists():
        BUILD.mkdir(exist_ok=True)
        print("building benchmarks/cpp/rk4_pinocchio.cpp (about a minute) ...", flush=True)
        t0 = time.perf_counter()
        done = subprocess.run([*cmd, "-o", str(exe)], capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"pinocchio_cpp: the build failed:\n{done.stderr[-3000:]}")
        print(f"  built in {time.perf_counter() - t0:.0f} s", flush=True)
    return exe


def model_file(robot: armkit.Robot, q0: np.ndarray, h: float, steps: int, rounds: int) -> Path:
    """The robot as the C++ program reads it (its header comment), from ``to_pinocchio``."""
    m = to_pinocchio(robot).model
    lines = [" ".join(map(repr, [robot.n, *map(float, robot.gravity), h, steps, rounds]))]
    lines.append(" ".join(repr(float(x)) for x in [*q0, *np.zeros(robot.n)]))
    for j in range(1, m.njoints):
        P, inertia = m.jointPlacements[j], m.inertias[j]
        kind = 0 if m.joints[j].shortname() == "JointModelRZ" else 1
        values = [*P.rotation.ravel(), *P.translation, inertia.mass, *inertia.lever,
                  *inertia.inertia.ravel(), m.armature[j - 1]]  # fmt: skip
        lines.append(" ".join([str(kind), *(repr(float(v)) for v in values)]))
    BUILD.mkdir(exist_ok=True)
    path = BUILD / f"{robot.name}.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=30)
    args = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from simulate import pinocchio_rk4

    puma = armkit.load("puma560")
    h, steps, n = 1e-3, 1000, puma.n
    exe = build()
    out = subprocess.run([str(exe), str(model_file(puma, Q_NOMINAL, h, steps, args.rounds))],
                         check=True, capture_output=True, text=True).stdout.split("\n")  # fmt: skip
    y_cpp = np.array(out[0].split(), dtype=float)
    cpp_median, cpp_best, cpp_aba = map(float, out[1].split())

    opts = dict(method="rk4", dt=h, friction=False, joint_limits="ignore", progress=False)
    tr = armkit.simulate(puma, Q_NOMINAL, duration=1.0, **opts)
    pin_run = pinocchio_rk4(puma)
    y_py = pin_run(Q_NOMINAL, np.zeros(n), h, steps)
    ours = np.concatenate([tr.q[-1], tr.qd[-1]])
    gap = max(np.abs(ours - y_cpp).max(), np.abs(ours - y_py[: 2 * n]).max())
    assert gap < 1e-9, gap

    def median_time(fn, rounds):
        ts = []
        for _ in range(rounds):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return float(np.median(ts))

    t_armkit = median_time(lambda: armkit.simulate(puma, Q_NOMINAL, duration=1.0, **opts),
                           args.rounds)  # fmt: skip
    t_python = median_time(
        lambda: pin_run(Q_NOMINAL, np.zeros(n), h, steps), max(5, args.rounds // 5)
    )
    res = {
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}",
        "final_state_gap": float(gap),
        "median_seconds": {
            "armkit_rk4": t_armkit,
            "cpp_rk4_over_pinocchio_aba": cpp_median,
            "python_rk4_over_pinocchio_aba": t_python,
        },
        "cpp_best_seconds": cpp_best,
        "one_pinocchio_aba_in_cpp_ns": cpp_aba * 1e9,
    }
    print(f"\nPUMA 560, 1 s by RK4 at 1 ms ({steps} steps), medians of {args.rounds} runs:")
    for label, t in (("armkit simulate(method='rk4'), the whole call", t_armkit),
                     ("C++ RK4 over pinocchio::aba (-O3 -march=native)", cpp_median),
                     ("Python RK4 over pinocchio.aba", t_python)):  # fmt: skip
        print(f"  {label:50s} {t * 1e3:7.2f} ms   {t_python / t:5.1f}x the Python loop")
    print(f"  one pinocchio::aba call in C++: {cpp_aba * 1e9:.0f} ns")
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(res, indent=2))
    print(f"\nwritten to {RESULTS}")


if __name__ == "__main__":
    main()
