"""``armkit.plot.animate``: a GIF or MP4 of a motion, one arm or a batch of them.

Anything with ``.t`` (times, ``(k,)`` s) and ``.q`` (``(k, n)``, or ``(B, k, n)`` for a
batch) can be animated: a ``Motion`` from :func:`armkit.resolved_rate`, a ``Trajectory``
from a simulation, or a small object of your own; a list of them is a batch too. The
motion is resampled at the movie's frame times (linear interpolation of q), so a
trajectory of 2,000 samples and one of 20 both play at their real speed (``speed``
scales it).

Frames are drawn once and moved (no new figure per frame), rendered by Agg, and written by
Pillow (GIF, one palette for the whole movie) or piped to ffmpeg (MP4, when ``ffmpeg`` is
on PATH). The file appears only when every frame is done.
"""

from __future__ import annotations

import itertools
import math
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArmkitError, InputError
from ..model import Robot
from . import checks
from .artists import ArmArtists, Flat, Space, add_axes, new_figure
from .geometry import Array, scene
from .picture import check_frames, choose_plane

WHAT = "armkit.plot.animate"
#: Colours of the members of an overlaid batch.
MEMBER_COLORS = (
    "#3a3a3a",
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#ff7f0e",
)


def motion_arrays(trajectory: Any, what: str) -> list[tuple[Array, Array]]:
    """``[(t_b (k_b,), q_b (k_b, n))]`` from an object with ``.t`` and ``.q``, a batch of
    them (``q (B, k, n)``, ``t (k,)`` or ``(B, k)``), or a list of such objects."""
    if isinstance(trajectory, (list, tuple)):
        if not trajectory:
            raise InputError(f"{what}: the list of trajectories is empty")
        out = []
        for i, tr in enumerate(trajectory):
            members = motion_arrays(tr, f"{what}: trajectory [{i}]")
            out.extend(members)
        return out
    if not (hasattr(trajectory, "t") and hasattr(trajectory, "q")):
        raise InputError(
            f"{what}: expected a trajectory with .t (times, s) and .q (joint values), such "
            f"as a Motion from armkit.resolved_rate; got {type(trajectory).__name__}"
        )
    t = checks.float_array(trajectory.t, "t", what)
    q = checks.float_array(trajectory.q, "q", what)
    if q.ndim not in (2, 3) or q.shape[-2] < 1:
        raise InputError(
            f"{what}: q must have shape (k, n), or (B, k, n) for a batch; got {q.shape}"
        )
    k = q.shape[-2]
    Q = q if q.ndim == 3 else q[None]
    if t.shape == (k,):
        T = np.broadcast_to(t, Q.shape[:2])
    elif q.ndim == 3 and t.shape == Q.shape[:2]:
        T = t
    else:
        expected = f"({k},)" + (f" or {Q.shape[:2]}" if q.ndim == 3 else "")
        raise InputError(
            f"{what}: t must have shape {expected} to match q {q.shape}; got {t.shape}"
        )
    checks.check_finite(T, "t", what)
    checks.check_finite(Q, "q", what)
    if np.any(np.diff(T, axis=-1) < 0):
        raise InputError(f"{what}: t must not decrease")
    return [(T[b], Q[b]) for b in range(Q.shape[0])]


def frame_times(
    members: list[tuple[Array, Array]], fps: float, speed: float, max_frames: int, what: str
) -> Array:
    """The movie's frame times: every ``speed / fps`` seconds of motion time from the first
    sample to the last (the last frame shows the end)."""
    t0 = min(float(t[0]) for t, _ in members)
    t1 = max(float(t[-1]) for t, _ in members)
    step = speed / fps
    count = math.ceil((t1 - t0) / step - 1e-9) + 1
    if count > max_frames:
        raise InputError(
            f"{what}: {t1 - t0:.3g} s at {fps:g} frames/s (speed {speed:g}) would be {count} "
            f"frames, more than max_frames={max_frames}; lower fps, raise speed or max_frames"
        )
    return np.minimum(t0 + step * np.arange(count), t1)


def resample(t: Array, q: Array, times: Array) -> Array:
    """``q (k, n)`` sampled at ``t`` -> at ``times`` (linear; held before and after)."""
    return np.stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])], axis=-1)


def animate(
    trajectory: Any,
    path: Any,
    *,
    robot: Robot | None = None,
    fps: float = 30,
    speed: float = 1.0,
    size: tuple[int, int] | None = None,
    dpi: float = 100,
    layout: str = "auto",
    frames: Any = True,
    axes_length: float | None = None,
    labels: bool = False,
    view: str = "auto",
    trace: bool = True,
    title: str | None = None,
    max_frames: int = 1000,
) -> Path:
    """Write a movie of ``trajectory`` to ``path`` (.gif; .mp4 when ffmpeg is installed).

    Args:
        trajectory: an object with ``.t (k,)`` and ``.q (k, n)`` (a ``Motion``, a
            ``Trajectory``), a batch (``.q (B, k, n)``) or a list of them.
        path: the output file; checked (extension, folder) before anything is drawn.
        robot: the arm; default ``trajectory.robot`` when it has one.
        fps: frames per second of the movie; ``speed``: motion seconds per movie second.
        size: ``(width, height)`` in pixels (default 480 x 480 per panel); ``dpi``.
        layout: for a batch, ``"side"`` (a panel each, up to 16), ``"overlay"`` (one
            panel, a colour each, triads on the first only) or ``"auto"`` (side by side up
            to 4, else overlaid).
        frames, axes_length, labels, view: as in :func:`armkit.plot.arm` (labels off by
            default here).
        trace: draw the path of the end effector so far.
        title: a title over each panel (default: the robot's name, and the member's index
            in a batch).
        max_frames: refuse a movie longer than this (each GIF frame is kept in memory).

    Returns:
        The file written, a ``Path``. The time ``t = ... s`` is written on every frame.
    """
    out = checks.output_path(path, "animation", WHAT)
    members = motion_arrays(trajectory, WHAT)
    robot = robot if robot is not None else _robot_of(trajectory)
    checks.check_robot(robot, WHAT)
    _check_joints(members, robot)
    fps = checks.check_positive(fps, "fps", WHAT, allow_none=False)  # type: ignore[assignment]
    speed = checks.check_positive(speed, "speed", WHAT, allow_none=False)  # type: ignore[assignment]
    checks.check_positive(dpi, "dpi", WHAT, allow_none=False, maximum=1000)
    checks.check_positive(axes_length, "axes_length", WHAT)
    checks.check_choice(layout, "layout", ("auto", "side", "overlay"), WHAT)
    checks.check_text(title, "title", WHAT)
    labels = checks.check_flag(labels, "labels", WHAT)
    trace = checks.check_flag(trace, "trace", WHAT)
    checks.check_choice(view, "view", checks.VIEWS, WHAT)
    max_frames = checks.check_count(max_frames, "max_frames", WHAT, 1, 100_000)
    shown = check_frames(robot, frames, WHAT)
    B = len(members)
    side, nrows, ncols = _layout(B, layout)
    size = checks.check_size(size or (480 * ncols, 480 * nrows), WHAT)
    times = frame_times(members, fps, speed, max_frames, WHAT)

    Q = np.stack([resample(t, q, times) for t, q in members])  # (B, N, n)
    sc = scene(robot, Q)
    plane = choose_plane(robot, Q, view, None, WHAT)
    length = axes_length or 0.12 * sc.size()

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    w, h = (size[0] + size[0] % 2, size[1] + size[1] % 2) if out.suffix.lower() == ".mp4" else size
    fig = new_figure((w, h), dpi)
    canvas = FigureCanvasAgg(fig)
    grid = (nrows, ncols) if side else None
    panels = []
    for b in range(B):
        if side or b == 0:
            ax = add_axes(fig, plane is None, nrows, ncols, b + 1)
            view_b = Flat(ax, plane) if plane is not None else Space(ax)
            name = title or (robot.name if B == 1 or not side else f"{robot.name} [{b}]")
            ax.set_title(name, fontsize=9)
        drawn = _member(view_b, robot, sc.at((b, 0)), b, B, grid, shown, length, labels, trace)
        panels.append((b, view_b, drawn))
    _lay_out(fig, panels, sc, len(times), plane is None, side, length)
    clock = fig.text(0.02, 0.975, "", fontsize=9, va="top", family="monospace", gid="time-label")
    ee = sc.ee[..., :3, 3]  # (B, N, 3)
    writer = _GifWriter(out, fps) if out.suffix.lower() == ".gif" else _Mp4Writer(out, fps, w, h)
    try:
        for j, tj in enumerate(times):
            for b, _, drawn in panels:
                drawn.update(sc.at((b, j)), ee[b, : j + 1])
            clock.set_text(f"t = {tj:.3f} s")
            canvas.draw()
            writer.add(np.asarray(canvas.buffer_rgba())[:h, :w, :3])
        writer.finish()
    finally:
        writer.abort()
        fig.clear()
    return out


def _check_joints(members: list[tuple[Array, Array]], robot: Robot) -> None:
    """Every member's q has one value per joint of the robot."""
    for b, (_, q) in enumerate(members):
        if q.shape[-1] != robot.n:
            who = f" (member {b})" if len(members) > 1 else ""
            raise InputError(
                f"{WHAT}: q{who} has {q.shape[-1]} joint values per sample; {robot.name!r} "
                f"has {robot.n} joints ({robot.structure})"
            )


def _layout(B: int, layout: str) -> tuple[bool, int, int]:
    """Whether ``B`` members go side by side, and the rows and columns of panels."""
    side = B > 1 and (layout == "side" or (layout == "auto" and B <= 4))
    if side and B > 16:
        raise InputError(f"{WHAT}: layout='side' draws at most 16 panels; got {B} (use 'overlay')")
    ncols = min(B, 4) if side else 1
    return side, (math.ceil(B / ncols) if side else 1), ncols


def _member(
    view: Any,
    robot: Robot,
    sc: Any,
    b: int,
    B: int,
    grid: tuple[int, int] | None,
    shown: Any,
    length: float,
    labels: bool,
    trace: bool,
) -> ArmArtists:
    """Member ``b`` of ``B`` drawn at its first frame: in its own panel (``grid`` given:
    side by side), or overlaid in a colour of its own (triads and labels on the first
    only)."""
    side = grid is not None
    color = MEMBER_COLORS[b % len(MEMBER_COLORS)] if not side else MEMBER_COLORS[0]
    first_only = side or b == 0
    return ArmArtists(
        view,
        robot,
        sc,
        frames=shown[0] if first_only else [],
        extras=shown[1] and first_only,
        length=length,
        labels=labels and first_only,
        color=color,
        alpha=1.0 if side or B == 1 else 0.85,
        trace=trace,
    )


def _lay_out(
    fig: Any, panels: list, sc: Any, frames: int, three_d: bool, side: bool, length: float
) -> None:
    """One set of limits over every member and frame, the same in every panel; the labels
    placed, the margins set, and the key of the colours when members are overlaid."""
    pts = np.concatenate([d.points(sc.at((b, j))) for b, _, d in panels for j in range(frames)])
    for b, view_b, drawn in panels:
        if side or b == 0:
            view_b.set_limits(pts, margin=0.5 * length)
        drawn.place_labels(sc.at((b, 0)))
    if three_d:
        fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.9, wspace=0.05, hspace=0.1)
    else:
        fig.subplots_adjust(left=0.1, right=0.97, bottom=0.1, top=0.88, wspace=0.25, hspace=0.3)
    B = len(panels)
    if B > 1 and not side:  # overlaid: which colour is which member
        from matplotlib.lines import Line2D

        keys = [
            Line2D([], [], color=MEMBER_COLORS[b % len(MEMBER_COLORS)], lw=3, label=f"[{b}]")
            for b in range(min(B, 10))
        ]
        panels[0][1].ax.legend(handles=keys, loc="upper right", fontsize=9, ncol=min(B, 5))


def _robot_of(trajectory: Any) -> Any:
    first = trajectory[0] if isinstance(trajectory, (list, tuple)) else trajectory
    robot = getattr(first, "robot", None)
    if robot is None:
        raise InputError(
            f"{WHAT}: pass robot=...: this {type(first).__name__} does not carry its robot"
        )
    return robot


def temporary_name(path: Path) -> str:
    """A file name beside ``path`` for writing it whole before it takes the name."""
    return str(path.with_name(f".{path.name}.{os.getpid()}.part{path.suffix}"))


def gif_durations(count: int, fps: float) -> list[int]:
    """Each frame's duration in ms for a GIF, which counts time in 1/100 s: frame k ends at
    ``k / fps`` rounded to 10 ms, so that the frames average ``1000 / fps`` ms (30 frames
    per second: 30, 40, 30, 30, 40, 30 ... ms, 33.3 on average) and the movie lasts
    ``count / fps`` seconds, not 10% less (every frame cut to 30 ms)."""
    ends = [round(100 * k / fps) * 10 for k in range(count + 1)]
    return [max(b - a, 10) for a, b in itertools.pairwise(ends)]


class _GifWriter:
    """Frames kept as palette images (one palette, from the first frame), written by
    Pillow at the end into a temporary file that then takes the output's name."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps = path, fps
        self.images: list[Any] = []
        self.palette: Any = None

    def add(self, rgb: Array) -> None:
        from PIL import Image

        im = Image.fromarray(np.ascontiguousarray(rgb))
        if self.palette is None:
            self.palette = im.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
            self.images.append(self.palette)
        else:
            self.images.append(im.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def finish(self) -> None:
        tmp = temporary_name(self.path)
        try:
            first, *rest = self.images
            first.save(
                tmp,
                save_all=True,
                append_images=rest,
                duration=gif_durations(len(self.images), self.fps),
                loop=0,
                optimize=False,
            )
            os.replace(tmp, self.path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        self.images = []

    def abort(self) -> None:
        self.images = []


class _Mp4Writer:
    """Raw RGB frames piped to ``ffmpeg`` (H.264, yuv420p), into a temporary file that
    takes the output's name when ffmpeg succeeds."""

    def __init__(self, path: Path, fps: float, w: int, h: int) -> None:
        ffmpeg = shutil.which("ffmpeg")
        if ffmpeg is None:  # checked by output_path; PATH may have changed since
            raise InputError(f"{WHAT}: writing .mp4 needs ffmpeg on PATH; write a .gif instead")
        self.path, self.tmp = path, temporary_name(path)
        cmd = [
            ffmpeg,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            f"{fps:g}",
            "-i",
            "-",
            "-an",
            "-vcodec",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            self.tmp,
        ]
        self.proc: Any = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )

    def add(self, rgb: Array) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(np.ascontiguousarray(rgb).tobytes())

    def finish(self) -> None:
        _, err = self.proc.communicate()
        if self.proc.returncode != 0:
            last = (err or b"").decode(errors="replace").strip().splitlines()[-1:] or ["?"]
            raise ArmkitError(f"{WHAT}: ffmpeg could not write {self.path}: {last[0]}")
        os.replace(self.tmp, self.path)
        self.proc = None

    def abort(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None
        if os.path.exists(self.tmp):
            os.remove(self.tmp)
