"""How long reading a URDF file takes: armkit beside Pinocchio's own parser.

    python benchmarks/urdf_load.py [--quick]

For each of the test suite's real files (tests/data/urdf), after checking that armkit's
model and Pinocchio's agree there (FK of the tip at random q):

- *armkit, first*: ``armkit.load(path, tip=...)`` once in a fresh interpreter, right after
  ``import armkit`` (so it includes importing the XML modules); median over fresh
  interpreters;
- *armkit*: ``armkit.load(path, tip=...)`` again and again (median seconds per call);
- *Pinocchio*: ``pinocchio.buildModelFromUrdf(path)`` the same way (its model of the whole
  tree, which armkit's lumping reduces to the chain).

Prints a table and writes ``results/urdf_load.json``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _report import environment, text_table, write  # noqa: E402
from _timing import per_call  # noqa: E402

DATA = HERE.parent / "tests" / "data" / "urdf"
FILES = [
    ("panda.urdf", "panda_hand_tcp"),
    ("kinova.urdf", "j2s6s200_end_effector"),
    ("ur5_robot.urdf", "tool0"),
    ("double_pendulum_continuous.urdf", None),
]
FIRST = """
import time, armkit
t = time.perf_counter()
armkit.load({path!r}, tip={tip!r})
print(time.perf_counter() - t)
"""


def check(path: Path, tip: str | None) -> int:
    """Refuse to time a wrong answer: armkit's tip FK equals Pinocchio's; returns n."""
    import pinocchio as pin

    import armkit

    robot = armkit.load(path, tip=tip)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    chain = armkit.read_urdf(path.read_bytes(), tip=tip)
    fid = model.getFrameId(chain.tip)
    locked = [j for j in range(1, model.njoints) if model.names[j] not in chain.joints]
    for q in robot.random_q(5, seed=0):
        qp = pin.neutral(model)
        for name, value in zip(chain.joints, q, strict=True):
            j = model.joints[model.getJointId(name)]
            qp[j.idx_q : j.idx_q + j.nq] = [np.cos(value), np.sin(value)] if j.nq == 2 else value
        assert all(model.joints[j].nq in (1, 2) for j in locked)
        pin.framesForwardKinematics(model, data, qp)
        err = np.abs(armkit.fk(robot, q) - data.oMf[fid].homogeneous).max()
        if err > 1e-10:
            raise SystemExit(f"{path.name}: armkit and Pinocchio disagree by {err:.1e}")
    return robot.n


def first_load(path: Path, tip: str | None, runs: int) -> float:
    code = FIRST.format(path=str(path), tip=tip)
    out = [
        float(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(runs)
    ]
    return statistics.median(out)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer runs")
    args = p.parse_args(argv)
    fresh, repeats = (3, 5) if args.quick else (9, 15)
    import pinocchio as pin

    import armkit

    info = environment(" ".join(["python benchmarks/urdf_load.py", *argv]))
    rows: list[dict[str, Any]] = []
    for name, tip in FILES:
        path = DATA / name
        n = check(path, tip)
        print(f"  {name} ...", file=sys.stderr)
        ours = (
            per_call(armkit.load, (path,), repeats=repeats)
            if tip is None
            else per_call(lambda path=path, tip=tip: armkit.load(path, tip=tip), repeats=repeats)
        )
        theirs = per_call(pin.buildModelFromUrdf, (str(path),), repeats=repeats)
        rows.append(
            {
                "file": name,
                "bytes": path.stat().st_size,
                "tip": tip,
                "joints": n,
                "armkit_first_s": first_load(path, tip, fresh),
                "armkit_s": ours.median,
                "pinocchio_s": theirs.median,
                "armkit": ours.as_dict(),
                "pinocchio": theirs.as_dict(),
            }
        )
    out = write("urdf_load", {"meta": info, "files": rows, "fresh_interpreters": fresh})
    m = info["machine"]
    print(
        f"\nurdf_load: {info['date']}, {m['cpu']}, {m['cores']} cores, "
        f"load {m['load_average_at_start']}"
    )
    table = [
        (
            r["file"],
            f"{r['bytes'] / 1024:.0f} kB",
            str(r["joints"]),
            f"{r['armkit_first_s'] * 1e3:.2f}",
            f"{r['armkit_s'] * 1e3:.2f}",
            f"{r['pinocchio_s'] * 1e3:.2f}",
        )
        for r in rows
    ]
    head = ("file", "size", "joints", "armkit first [ms]", "armkit [ms]", "Pinocchio [ms]")
    print("\n".join(text_table(head, table, right=(1, 2, 3, 4, 5))))
    print(
        f"armkit first: one load right after import armkit, median of {fresh} fresh "
        "interpreters; the others: medians per call of repeated loads. Pinocchio builds "
        f"the whole tree; armkit the chain to the tip.\nwrote {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
