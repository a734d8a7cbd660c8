"""The browser view's speed, on the server side (the page's drawing is the browser's).

    python benchmarks/view.py [--moves 200] [--starts 5]

- *slider move*: a joint slider's value arriving from the page (the panel's handler, as
  viser calls it) to the scene posed and the panel's readouts written, for the Panda
  (7 joints) with every toggle on (frames, Jacobian columns, both ellipsoids, workspace);
  the median over ``--moves`` moves, and what it is made of (the numbers, the scene, the
  panel). Goal: <= 30 ms.
- *trajectory*: a 10 s simulation of the Panda sampled at 60 per second (rk4) played at
  speed 1: the wall time it takes, the frames shown and the time per frame. Goal: real
  time (10 s, 600 frames).
- *start*: ``armkit view puma560`` to a page served (the URL printed and the page
  fetched over HTTP), wall time of a fresh process with numba's cache warm, the median of
  ``--starts``. Goal: <= 2 s.

Prints a table and writes ``results/view.json``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import armkit  # noqa: E402
from _report import environment, text_table, write  # noqa: E402
from armkit.viewer.readouts import readouts  # noqa: E402

ALL_ON = dict(frames=True, jacobian=True, velocity_ellipsoid=True, force_ellipsoid=True,
              workspace=True)  # fmt: skip


def slider_moves(moves: int) -> dict[str, float]:
    robot = armkit.load("panda")
    rng = np.random.default_rng(1)
    with armkit.view(robot, port=0) as v:
        v.show(**ALL_ON)
        panel, scene = v._panel, v._scene
        slider = panel.sliders[3]
        lo, hi = panel._range(3)
        total, numbers, posing, writing = [], [], [], []
        for _ in range(moves):
            slider._impl.value = float(rng.uniform(lo, hi))  # as viser sets it from the page
            event = SimpleNamespace(client_id=1, client=None, target=slider)
            t0 = time.perf_counter()
            panel._slider_moved(event)  # -> readouts, scene, panel
            total.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            r = readouts(robot, v.q, v.wrench)
            t1 = time.perf_counter()
            with v.server.atomic():
                scene.update(r)
            t2 = time.perf_counter()
            panel.show(r)
            t3 = time.perf_counter()
            numbers.append(t1 - t0)
            posing.append(t2 - t1)
            writing.append(t3 - t2)
    ms = lambda x: 1e3 * statistics.median(x)  # noqa: E731
    return {"move_ms": ms(total), "numbers_ms": ms(numbers), "scene_ms": ms(posing),
            "panel_ms": ms(writing), "p95_ms": 1e3 * float(np.percentile(total, 95))}  # fmt: skip


def trajectory() -> dict[str, float]:
    robot = armkit.load("panda")
    tr = armkit.simulate(robot, robot.random_q(seed=3), duration=10.0, method="rk4", dt=1 / 60,
                         friction=False, joint_limits="ignore")  # fmt: skip
    with tr.view(port=0) as v:
        v.show(**ALL_ON)
        p = v._player
        t0 = time.perf_counter()
        p.play()
        while p.playing:
            time.sleep(0.01)
        wall = time.perf_counter() - t0
    return {"samples": len(tr.t), "wall_s": wall, "frames": p.frames,
            "ms_per_frame": 1e3 * wall / max(p.frames, 1)}  # fmt: skip


def start_to_page(starts: int) -> dict[str, float]:
    """``armkit view puma560`` to its page fetched, interleaved with ``armkit fk puma560``
    (the floor: any command's first kernel call; on a loaded machine both stretch)."""
    armkit_cmd = str(Path(sys.executable).with_name("armkit"))
    view_s, fk_s = [], []
    for _ in range(starts):
        t0 = time.perf_counter()
        cmd = [armkit_cmd, "view", "puma560", "--port", "0"]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        url = proc.stdout.readline().strip()
        with urllib.request.urlopen(url, timeout=30) as page:
            page.read()
        view_s.append(time.perf_counter() - t0)
        proc.terminate()
        proc.wait(timeout=30)
        t0 = time.perf_counter()
        subprocess.run([armkit_cmd, "fk", "puma560", "--q=0,0,0,0,0,0"], check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip
        fk_s.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(view_s), "best_s": min(view_s),
            "fk_median_s": statistics.median(fk_s), "fk_best_s": min(fk_s)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--moves", type=int, default=200)
    ap.add_argument("--starts", type=int, default=5)
    a = ap.parse_args()
    move = slider_moves(a.moves)
    play = trajectory()
    start = start_to_page(a.starts)
    rows = [
        ["slider move, Panda, every toggle on (median)", f"{move['move_ms']:.2f} ms", "<= 30 ms"],
        ["  of which the numbers / scene / panel",
         f"{move['numbers_ms']:.2f} / {move['scene_ms']:.2f} / {move['panel_ms']:.2f} ms", ""],
        ["  95th percentile", f"{move['p95_ms']:.2f} ms", ""],
        [f"10 s trajectory ({play['samples']} samples) at speed 1",
         f"{play['wall_s']:.2f} s, {play['frames']} frames, {play['ms_per_frame']:.1f} ms each",
         "10 s, 600 frames"],
        ["armkit view puma560 to a served page (median, best)",
         f"{start['median_s']:.2f} s, {start['best_s']:.2f} s", "<= 2 s"],
        ["  armkit fk puma560 beside it (median, best)",
         f"{start['fk_median_s']:.2f} s, {start['fk_best_s']:.2f} s", ""],
    ]  # fmt: skip
    print("\n".join(text_table(["what", "measured", "goal"], rows)))
    path = write("view", {"meta": environment("benchmarks/view.py"), "slider": move,
                          "trajectory": play, "start": start})  # fmt: skip
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
