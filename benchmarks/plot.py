"""Pictures: how long armkit.plot takes, beside the Robotics Toolbox's matplotlib plots.

    python benchmarks/plot.py [--quick] [--no-rtb]

Each library runs in its own fresh interpreter (so that the first picture pays what a
user's first picture pays), on the PUMA 560 at Corke's nominal pose, 480 x 480 pixels
(the Toolbox's own figure size where it has no option), written to PNG:

- *matplotlib import*: the first use of ``armkit.plot.arm`` (it imports matplotlib and
  mplot3d); ``import roboticstoolbox`` for the Toolbox.
- *first picture*: the first ``armkit.plot.arm(robot, q, out="arm.png")`` of the process,
  which also loads armkit's compiled FK kernels from numba's cache; *first picture after
  one armkit call*: the same with the kernels loaded (``armkit.fk_all`` called once
  before); *picture*: the median of repeated calls (what every later picture costs).
  The Toolbox: ``robot.plot(q, backend="pyplot", block=False)`` and ``savefig``.
- *movie*: a 2 s joint-space swing of all six joints, 60 frames of 400 x 400 written as
  a GIF (``armkit.plot.animate``); the Toolbox's ``robot.plot(qt, backend="pyplot",
  movie="x.gif")`` of the same 60 configurations (its size is fixed: 640 x 480).

Each time is wall-clock, with the process's CPU time beside it: on this shared machine a
busy neighbour stretches the wall time, while the CPU time of these single-threaded
drawings stays close to what an idle machine shows. Prints a table and writes
``results/plot.json``. Not a test: nothing fails on a timing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

Q_NOMINAL = [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
FRAMES = 60


def swing(k: int = FRAMES) -> tuple[Any, Any]:
    """``(t, q)``: every joint of the PUMA swinging by up to 0.6 rad over 2 s."""
    import numpy as np

    t = np.linspace(0.0, (k - 1) / 30.0, k)
    amp = np.array([0.6, 0.4, 0.5, 0.6, 0.5, 0.6])
    return t, np.array(Q_NOMINAL) + amp * np.sin(np.pi * t)[:, None]


def clock(f: Any) -> list[float]:
    """``[wall, cpu]`` seconds of one call of ``f``."""
    w, c = time.perf_counter(), time.process_time()
    f()
    return [time.perf_counter() - w, time.process_time() - c]


def median(f: Any, n: int) -> list[float]:
    """The median wall and CPU times of ``n`` calls."""
    runs = [clock(f) for _ in range(n)]
    return [statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)]


def worker_armkit(folder: Path, repeats: int) -> dict[str, Any]:
    import numpy as np

    out: dict[str, Any] = {}
    out["import armkit"] = clock(lambda: __import__("armkit"))
    import armkit

    robot, q = armkit.load("puma560"), np.array(Q_NOMINAL)
    out["matplotlib import"] = clock(lambda: armkit.plot.arm)
    arm = armkit.plot.arm
    out["first picture"] = clock(lambda: arm(robot, q, out=folder / "first.png"))

    out["picture"] = median(lambda: arm(robot, q, out=folder / "arm.png"), repeats)
    out["picture, ellipsoid and Jacobian columns"] = median(
        lambda: arm(robot, q, ellipsoid="velocity", jacobian_columns=True, out=folder / "e.png"),
        repeats,
    )
    planar = armkit.load("planar-2r")
    out["picture, planar-2r (2D)"] = median(
        lambda: arm(planar, [0.3, 0.9], out=folder / "p.png"), repeats
    )
    t, Q = swing()
    motion = type("Swing", (), {"t": t, "q": Q})()
    out["movie, 60 frames 400 x 400 GIF"] = median(
        lambda: armkit.plot.animate(motion, folder / "m.gif", robot=robot, size=(400, 400)),
        max(1, repeats // 3),
    )
    from PIL import Image

    out["movie frames"] = Image.open(folder / "m.gif").n_frames
    return out


def worker_first_after_call(folder: Path) -> dict[str, Any]:
    import numpy as np

    import armkit

    robot, q = armkit.load("puma560"), np.array(Q_NOMINAL)
    armkit.fk_all(robot, q)  # load the kernels
    arm = armkit.plot.arm  # (imports matplotlib)
    return {
        "first picture after one armkit call": clock(lambda: arm(robot, q, out=folder / "f.png"))
    }


def worker_rtb(folder: Path, repeats: int) -> dict[str, Any]:
    import numpy as np

    out: dict[str, Any] = {"matplotlib import": clock(lambda: __import__("roboticstoolbox"))}
    import matplotlib.pyplot as plt

    import armkit
    from _adapters import rtb_robot

    robot = rtb_robot(armkit.load("puma560"))
    q = np.array(Q_NOMINAL)

    def picture(name: str) -> None:
        env = robot.plot(q, backend="pyplot", block=False)
        env.fig.savefig(folder / name)
        plt.close("all")

    out["first picture"] = clock(lambda: picture("first.png"))
    out["picture"] = median(lambda: picture("arm.png"), repeats)
    _, Q = swing()
    out["movie, 60 frames 400 x 400 GIF"] = clock(
        lambda: robot.plot(Q, backend="pyplot", movie=str(folder / "m.gif"), dt=1 / 30, block=False)
    )
    plt.close("all")
    from PIL import Image

    im = Image.open(folder / "m.gif")
    out["movie frames"] = im.n_frames
    out["movie size"] = list(im.size)
    return out


def run_worker(name: str, repeats: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, MPLBACKEND="Agg")
        proc = subprocess.run(
            [sys.executable, __file__, "--worker", name, "--repeats", str(repeats), tmp],
            capture_output=True, text=True, env=env, check=False,
        )  # fmt: skip
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def seconds(x: float) -> str:
    return f"{x * 1e3:.0f} ms" if x < 1 else f"{x:.2f} s"


def fmt(x: Any) -> str:
    """``[wall, cpu]`` as ``"wall (cpu)"``; counts as they are."""
    if isinstance(x, list) and len(x) == 2 and all(isinstance(v, float) for v in x):
        return f"{seconds(x[0])} ({seconds(x[1])})"
    return "-" if x is None else str(x)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats")
    p.add_argument("--no-rtb", action="store_true", help="armkit only")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    p.add_argument("--repeats", type=int, default=9, help=argparse.SUPPRESS)
    p.add_argument("folder", nargs="?", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        folder = Path(args.folder)
        result = {
            "armkit": lambda: worker_armkit(folder, args.repeats),
            "armkit-after-call": lambda: worker_first_after_call(folder),
            "rtb": lambda: worker_rtb(folder, args.repeats),
        }[args.worker]()
        print(json.dumps(result))
        return 0

    from _report import environment, text_table, write

    repeats = 3 if args.quick else 9
    meta = environment(" ".join(["benchmarks/plot.py", *(argv or sys.argv[1:])]))
    armkit_ = run_worker("armkit", repeats)
    armkit_.update(run_worker("armkit-after-call", repeats))
    rtb = {} if args.no_rtb else run_worker("rtb", max(1, repeats // 3))
    rows = []
    keys = ["matplotlib import", "first picture", "first picture after one armkit call",
            "picture", "picture, ellipsoid and Jacobian columns", "picture, planar-2r (2D)",
            "movie, 60 frames 400 x 400 GIF", "movie frames"]  # fmt: skip
    for key in keys:
        a, r = armkit_.get(key), rtb.get(key)
        timed = isinstance(a, list) and isinstance(r, list)
        ratio = f"{r[0] / a[0]:.1f} ({r[1] / a[1]:.1f})" if timed else "-"
        rows.append([key, fmt(a), fmt(r), ratio])
    head = ["wall (cpu)", "armkit", "rtb", "rtb / armkit"]
    print("\n".join(text_table(head, rows, right=(1, 2, 3))))
    if "movie size" in rtb:
        print(f"(rtb's movie is {rtb['movie size'][0]} x {rtb['movie size'][1]}: its fixed size)")
    for name, res in (("armkit", armkit_), ("rtb", rtb)):
        if "error" in res:
            print(f"{name}: {res['error']}")
    path = write("plot", {"meta": meta, "armkit": armkit_, "rtb": rtb})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
