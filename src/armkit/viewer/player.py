"""A simulation played in a view: a time slider, play/pause and speed, and the joint and
energy curves (uPlot charts in the panel).

Playing shows the samples of the :class:`~armkit.Trajectory` as they are (the last sample
at or before the time reached, never an interpolation), :data:`FPS` times a second of
wall-clock time at most, so that ``speed`` 1 is real time whatever the sample spacing.
"""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from ..trajectory import Trajectory

if TYPE_CHECKING:
    from .app import Viewer

FPS = 60.0
SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x", "4x")
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f", "#bcbd22", "#17becf")  # fmt: skip


class Player:
    """Plays ``trajectory`` in ``viewer``; :attr:`playing`, :meth:`play`, :meth:`pause`,
    :meth:`seek`."""

    def __init__(self, viewer: Viewer, trajectory: Trajectory):
        import viser.uplot as uplot

        self.viewer, self.tr = viewer, trajectory
        self.t = np.asarray(trajectory.t, dtype=float)
        self.k = 0
        self.speed = 1.0
        self.frames = 0  # shown while playing (for the benchmark)
        self._restart = True
        self._stop = threading.Event()
        self._playing = threading.Event()
        self._thread: threading.Thread | None = None
        gui = viewer.server.gui
        end = float(self.t[-1])
        step = float(np.min(np.diff(self.t))) if len(self.t) > 1 else 1.0
        with gui.add_folder("Simulation", order=-1):
            gui.add_html(f"<div style='font-size:0.75em'>{trajectory.message} "
                         f"({len(self.t)} samples over {end:.4g} s)</div>")  # fmt: skip
            self.time = gui.add_slider("t (s)", 0.0, max(end, step), step=step, initial_value=0.0)
            self.time.on_update(self._seek_from_page)
            self.button = gui.add_button("play")
            self.button.on_click(lambda _: self.pause() if self.playing else self.play())
            self.speed_box = gui.add_dropdown("speed", SPEEDS, initial_value="1x")
            self.speed_box.on_update(self._speed_from_page)
            self.loop = gui.add_checkbox("loop", False)
            n = trajectory.q.shape[-1]
            gui.add_uplot(
                (self.t, *[trajectory.q[:, i] for i in range(n)]),
                (uplot.Series(label="t (s)"),
                 *[uplot.Series(label=f"q{i + 1}", stroke=COLORS[i % len(COLORS)], width=1.5)
                   for i in range(n)]),
                title="joint values q(t) (rad, m)", aspect=1.6,
                legend=uplot.Legend(show=True),
            )  # fmt: skip
            gui.add_uplot(
                (self.t, trajectory.energy, trajectory.work, trajectory.dissipated),
                (uplot.Series(label="t (s)"),
                 uplot.Series(label="K + P", stroke="#d62728", width=1.5),
                 uplot.Series(label="work of tau", stroke="#1f77b4", width=1.5),
                 uplot.Series(label="dissipated", stroke="#7f7f7f", width=1.5)),
                title="energy (J)", aspect=1.6, legend=uplot.Legend(show=True),
            )  # fmt: skip

    @property
    def playing(self) -> bool:
        return self._playing.is_set()

    def play(self) -> None:
        if self._stop.is_set():
            return
        if self.k >= len(self.t) - 1:
            self.seek(0)
        self._restart = True
        self._playing.set()
        self.button.label = "pause"
        if self._thread is None or not self._thread.is_alive():
            self._thread = threading.Thread(target=self._run, daemon=True, name="armkit-player")
            self._thread.start()

    def pause(self) -> None:
        self._playing.clear()
        self.button.label = "play"

    def stop(self) -> None:
        self._stop.set()
        self._playing.clear()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def seek(self, k: int) -> None:
        """Show sample k."""
        self.k = int(np.clip(k, 0, len(self.t) - 1))
        self.viewer.set_q(self.tr.q[self.k])
        self.time.value = float(self.t[self.k])

    def _run(self) -> None:
        period = 1.0 / FPS
        while not self._stop.is_set():
            if not self._playing.wait(0.1):
                continue
            if self._restart:  # (re)started, sought or sped up: time runs from here
                self._restart = False
                wall0, t0 = time.perf_counter(), float(self.t[self.k])
                next_frame = wall0
            now = time.perf_counter()
            k = int(np.searchsorted(self.t, t0 + (now - wall0) * self.speed, side="right")) - 1
            if k >= len(self.t) - 1 and self.loop.value:
                wall0, t0, k = now, 0.0, 0
            if k != self.k:
                self.seek(k)
                self.frames += 1
            if self.k >= len(self.t) - 1:
                self.pause()
                continue
            next_frame += period
            delay = next_frame - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                next_frame = time.perf_counter()  # behind: no catching up in a burst

    def _seek_from_page(self, event: Any) -> None:
        if event.client_id is None:
            return
        v = event.target.value
        if not isinstance(v, (int, float)) or not np.isfinite(v):
            self.time.value = float(self.t[self.k])
            return
        self.seek(int(np.argmin(np.abs(self.t - float(v)))))
        self._restart = True

    def _speed_from_page(self, event: Any) -> None:
        text = str(self.speed_box.value)
        if text not in SPEEDS:  # the page sent something of its own
            self.speed_box.value = f"{self.speed:g}x"
            return
        self.speed = float(text[:-1])
        self._restart = True
