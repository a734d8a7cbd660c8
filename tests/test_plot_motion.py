"""``armkit.plot.animate``, ``timeseries``, ``workspace`` and ``singularities``.

The animations take anything with ``.t`` and ``.q``: a ``Motion`` from
``armkit.resolved_rate`` and a stand-in for the simulator's ``Trajectory`` (``t, q, qd,
tau, energy`` and its ``robot``), one or a batch.
"""

from __future__ import annotations

import os
import stat
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import armkit
import armkit.plot as plot
from pixels import gid_artists, line_points, picture


@dataclass
class Swing:
    """A stand-in for a simulation's Trajectory: what it will carry."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    energy: np.ndarray
    robot: armkit.Robot


def swing(robot, duration=2.0, k=401, batch=None, still_after=None):
    """q_j(t) = a_j sin(w t), held from ``still_after`` on; the other fields from it."""
    t = np.linspace(0.0, duration, k)
    a = np.linspace(0.6, 0.3, robot.n)
    ts = t if still_after is None else np.minimum(t, still_after)
    q = a * np.sin(2.0 * ts)[:, None]
    qd = np.where((t < (still_after or np.inf))[:, None], 2.0 * a * np.cos(2.0 * ts)[:, None], 0)
    tau = -4.0 * q
    energy = 0.5 * np.sum(qd**2, axis=-1) + 2.0 * np.sum(q**2, axis=-1)
    if batch is not None:
        q, qd, tau = (np.stack([x * f for f in batch]) for x in (q, qd, tau))
        energy = np.stack([energy * f**2 for f in batch])
    return Swing(t, q, qd, tau, energy, robot)


def gif_frames(path):
    gif = picture(path)
    return gif.frames, gif.durations


def test_a_resolved_rate_motion_becomes_a_gif(tmp_path):
    robot = armkit.load("puma560")
    q0 = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
    motion = armkit.resolved_rate(
        robot, q0, xdot=[0.1, 0, 0.05], rows="position", duration=2.0, dt=0.02
    )
    assert isinstance(motion, armkit.Motion) and motion.t[-1] == pytest.approx(2.0)
    out = plot.animate(motion, tmp_path / "swing.gif", robot=robot, fps=12, size=(240, 240))
    assert out == tmp_path / "swing.gif"
    frames, durations = gif_frames(out)
    assert len(frames) == 25  # 2 s at 12 frames/s, both ends: >= 20
    assert frames.shape[1:] == (240, 240, 3)
    assert all(d in (80, 90) for d in durations)  # 1/12 s in GIF's 1/100 s steps
    assert sum(durations) == 2080  # 25 frames of 1/12 s: 2.083 s, to GIF's 10 ms
    moved = [np.abs(frames[i + 1].astype(int) - frames[i]).sum() for i in range(24)]
    assert min(moved) > 0  # every frame shows the arm somewhere new (and a new time)
    mode = stat.S_IMODE(os.stat(out).st_mode)
    assert mode & 0o044  # readable like any file the user writes (no private temp mode)
    assert not [p for p in tmp_path.iterdir() if p.name != "swing.gif"]  # no leftovers


def test_gif_frames_last_what_the_docs_say(tmp_path):
    """Issue 21, item 8: at 30 frames per second every frame lasted 30 ms (the movie 10%
    short); the docs say 33: frames now end at their own times, rounded to 10 ms."""
    robot = armkit.load("planar-2r")
    motion = swing(robot, duration=1.0, k=101)
    out = plot.animate(motion, tmp_path / "s.gif", robot=robot, fps=30, size=(64, 64))
    frames, durations = gif_frames(out)
    assert len(frames) == 31 and set(durations) == {30, 40}
    assert sum(durations) == 1030 and abs(np.mean(durations) - 1000 / 30) < 0.5
    docs = (Path(__file__).parent.parent / "docs" / "pictures.md").read_text()
    assert "30 or 40 ms, 33.3 ms on average" in " ".join(docs.split())


def test_frames_follow_the_motion_in_time(tmp_path):
    """A 2 s swing that stops at t = 1 s: at 10 frames/s the frames after 1 s show the arm
    in one place (only the time label changes), the ones before do not."""
    robot = armkit.load("planar-2r")
    tr = swing(robot, still_after=1.0)
    out = plot.animate(tr, tmp_path / "swing.gif", fps=10, size=(200, 200))  # tr.robot
    frames, _ = gif_frames(out)
    assert len(frames) == 21
    body = frames[:, 30:, :, :].astype(int)  # below the time label
    change = [np.abs(body[i + 1] - body[i]).sum() for i in range(20)]
    assert all(c > 0 for c in change[:10]) and all(c == 0 for c in change[10:])
    label = frames[:, :20, :120, :].astype(int)
    assert all(np.abs(label[i + 1] - label[i]).sum() > 0 for i in range(20))  # t = ... s


def test_a_batch_side_by_side_or_overlaid(tmp_path):
    robot = armkit.load("planar-2r")
    tr = swing(robot, duration=1.0, k=51, batch=[1.0, -0.5])
    side = plot.animate(tr, tmp_path / "side.gif", fps=10, size=(400, 200))
    over = plot.animate(tr, tmp_path / "over.gif", fps=10, layout="overlay", size=(200, 200))
    f_side, _ = gif_frames(side)
    f_over, _ = gif_frames(over)
    assert f_side.shape == (11, 200, 400, 3) and f_over.shape == (11, 200, 200, 3)
    assert picture(plot.animate(tr, tmp_path / "auto.gif", fps=2)).size == (960, 480)
    # left and right halves differ: two members, each in its own panel
    assert np.abs(f_side[5, :, :200].astype(int) - f_side[5, :, 200:]).sum() > 0
    # a list of Motions is a batch too
    m = [armkit.resolved_rate(robot, q0, xdot=[0.2, 0], rows="x,y", duration=0.5)
         for q0 in ([0.3, 0.8], [0.5, 1.2])]  # fmt: skip
    two = plot.animate(m, tmp_path / "two.gif", robot=robot, fps=10, size=(320, 160))
    assert picture(two).n_frames == 6


def test_mp4_goes_through_ffmpeg(tmp_path, monkeypatch):
    """A stand-in ffmpeg on PATH records what armkit pipes to it: raw RGB frames of an even
    size at the frame rate asked for."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text(
        f"#!{sys.executable}\n"
        "import sys\n"
        "a = sys.argv[1:]\n"
        "w, h = map(int, a[a.index('-s') + 1].split('x'))\n"
        "data = sys.stdin.buffer.read()\n"
        "assert a[a.index('-pix_fmt') + 1] == 'rgb24' and a[a.index('-i') + 1] == '-'\n"
        "open(a[-1], 'w').write(f\"{w} {h} {a[a.index('-r') + 1]} {len(data) / (w * h * 3)}\")\n"
    )
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", str(bin_dir))
    robot = armkit.load("planar-2r")
    out = plot.animate(swing(robot, duration=1.0), tmp_path / "s.mp4", fps=8, size=(201, 150))
    w, h, fps, frames = out.read_text().split()
    assert (int(w), int(h), fps, float(frames)) == (202, 150, "8", 9.0)
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    with pytest.raises(armkit.InputError, match="needs ffmpeg on PATH"):
        plot.animate(swing(robot), tmp_path / "t.mp4")
    assert not (tmp_path / "t.mp4").exists()


def test_timeseries_of_a_trajectory_and_of_a_motion():
    robot = armkit.load("stanford")
    tr = swing(robot, k=101)
    fig = plot.timeseries(tr)  # what Trajectory.plot() will draw
    assert len(fig.axes) == 4
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "$q$ (rad, m)", r"$\dot q$ (rad/s, m/s)", r"$\tau$ (N m, N)", "K + P - E0 (J)"
    ]  # fmt: skip
    for name, arr in (("q", tr.q), ("qd", tr.qd), ("tau", tr.tau)):
        lines = gid_artists(fig, name)
        assert len(lines) == robot.n
        for j, line in enumerate(lines):
            np.testing.assert_array_equal(line_points(line), np.column_stack([tr.t, arr[:, j]]))
    (energy,) = gid_artists(fig, "energy")  # E - E0: a drift of 1e-9 J shows
    np.testing.assert_array_equal(line_points(energy)[:, 1], tr.energy - tr.energy[0])
    (e0,) = gid_artists(fig, "energy-E0")
    assert f"E0 = K + P at t = 0 s: {tr.energy[0]:.6g} J" == e0.get_text()
    batch = swing(robot, k=51, batch=[1.0, 0.5, 0.2])
    assert len(gid_artists(plot.timeseries(batch), "q")) == 3 * robot.n
    motion = armkit.resolved_rate(robot, robot.random_q(seed=1), xdot=[0.05, 0, 0],
                                  rows="x,y,z", duration=0.3)  # fmt: skip
    fig = plot.timeseries(motion, robot=robot, fields=("q", "qdot", "condition"))
    assert len(fig.axes) == 3 and fig.axes[2].get_yscale() == "log"
    # qdot is applied after each sample (the last row is 0, not a rate): steps, no last
    line = gid_artists(fig, "qdot")[2]
    assert line.get_drawstyle() == "steps-post"
    np.testing.assert_array_equal(line_points(line)[:, 1], motion.qdot[:-1, 2])


def test_the_workspace_is_coloured_by_manipulability():
    robot = armkit.load("planar-2r")  # a1 = a2 = 1: w = |det J| = |sin q2|
    fig = plot.workspace(robot, 300, seed=5)
    (dots,) = gid_artists(fig, "workspace")
    Q = robot.random_q(300, seed=5)
    np.testing.assert_allclose(dots.get_offsets(), armkit.fk(robot, Q)[:, :2, 3], atol=1e-12)
    np.testing.assert_allclose(dots.get_array(), np.abs(np.sin(Q[:, 1])), atol=1e-12)
    assert fig.axes[0].name != "3d"
    puma = armkit.load("puma560")
    fig = plot.workspace(puma, 200, seed=1, q=puma.random_q(seed=2))
    (dots,) = gid_artists(fig, "workspace")
    w = armkit.manipulability(puma, puma.random_q(200, seed=1), rows="position")
    np.testing.assert_allclose(dots.get_array(), w, rtol=1e-12)
    assert fig.axes[0].name == "3d" and gid_artists(fig, "link")


def test_singularities_along_a_path_through_the_stretched_elbow():
    robot = armkit.load("planar-2r")
    path = np.column_stack([np.full(41, 0.3), np.linspace(0.6, -0.6, 41)])  # q2 = 0 at 20
    fig = plot.singularities(robot, path, rows="x,y")
    (smin,) = gid_artists(fig, "sigma-min")
    s = np.linalg.svd(armkit.jacobian(robot, path)[:, :2], compute_uv=False)
    np.testing.assert_allclose(line_points(smin), np.column_stack([np.arange(41), s[:, -1]]))
    (star,) = gid_artists(fig, "nearest")
    x, sigma = line_points(star)[0]
    assert x == pytest.approx(20.0, abs=1e-6) and sigma < 1e-9
    (cond,) = gid_artists(fig, "condition")
    assert np.argmax(line_points(cond)[:, 1]) == 20
    # a Motion's own times on the horizontal axis
    motion = armkit.resolved_rate(robot, [0.3, 0.8], xdot=[0.3, 0.1], rows="x,y", duration=0.5)
    fig = plot.singularities(robot, motion, rows="x,y")
    np.testing.assert_array_equal(line_points(gid_artists(fig, "sigma-min")[0])[:, 0], motion.t)
