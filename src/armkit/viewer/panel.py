"""The panel of a view: a slider per joint, the toggles, the readouts, the wrench and the
inverse-kinematics handle's status.

Everything the page sends is checked before use, whatever the page is: a joint value must
be a finite number within the joint's limits (the limits armkit holds, not the slider's,
which the page can change), a wrench component a finite number of at most
:data:`MAX_WRENCH`; anything else puts the control back and says so. No value from the
page is evaluated or used as a file name.
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import Robot
from .readouts import WRENCH_NAMES, Readouts, tau_html
from .readouts import html as readouts_html
from .scene import TOGGLES, Scales

Array = NDArray[np.float64]

#: The largest wrench component accepted (N, N m).
MAX_WRENCH = 1e9

TOGGLE_LABELS = {
    "frames": "frames {0}..{n} and the tool frame",
    "jacobian": "Jacobian columns (arrows)",
    "velocity_ellipsoid": "velocity ellipsoid",
    "force_ellipsoid": "force ellipsoid",
    "workspace": "workspace (points)",
    "meshes": "meshes (else a stick figure)",
}


def slider_range(robot: Robot, q: Array, size: float) -> Array:
    """Each joint's slider range ``(n, 2)`` in radians and metres: its limits, or
    ``[-pi, pi]`` for a revolute joint without them and ``[-size, size]`` for a prismatic
    one; widened to hold ``q``."""
    lim = np.array(robot.qlim, dtype=float)
    out = np.empty((robot.n, 2))
    for i, t in enumerate(robot.joint_types):
        lo, hi = lim[i]
        span = math.pi if t == "revolute" else size
        out[i] = (lo if math.isfinite(lo) else -span, hi if math.isfinite(hi) else span)
    out[:, 0] = np.minimum(out[:, 0], q)
    out[:, 1] = np.maximum(out[:, 1], q)
    return out


class Panel:
    """The GUI of a view; ``on_*`` are the viewer's handlers, called with checked values."""

    def __init__(
        self,
        server: Any,
        robot: Robot,
        q: Array,
        scales: Scales,
        *,
        degrees: bool,
        has_meshes: bool,
        shown: dict[str, bool],
        on_q: Callable[[Array], None],
        on_toggle: Callable[[str, bool], None],
        on_wrench: Callable[[Array], None],
        on_ik: Callable[[bool], None],
    ):
        gui = server.gui
        self.robot, self.on_q = robot, on_q
        self.limits = slider_range(robot, q, scales.size)
        self.revolute = np.array([t == "revolute" for t in robot.joint_types])
        self.degrees = degrees
        self.q = np.array(q, dtype=float)  # the joint values shown (rad, m)
        self.names = tuple(f"q{i + 1} ({lk.name})" if lk.name else f"q{i + 1}"
                           for i, lk in enumerate(robot.links))  # fmt: skip
        self.tau_units = tuple("N m" if r else "N" for r in self.revolute)
        with gui.add_folder("Joints"):
            self.units = gui.add_dropdown(
                "angles in",
                ("degrees", "radians"),
                initial_value="degrees" if degrees else "radians",
                visible=bool(self.revolute.any()),
            )
            self.sliders = []
            for i in range(robot.n):
                s = gui.add_slider(self._label(i), *self._range(i), step=self._step(i),
                                   initial_value=self._shown(i, q[i]),
                                   hint=self._hint(i))  # fmt: skip
                s.precision = self._precision(i)
                s.on_update(self._slider_moved)
                self.sliders.append(s)
            self.zero = gui.add_button("q = 0")
            self.zero.on_click(self._zero)
        self.units.on_update(self._units_changed)
        with gui.add_folder("Show"):
            self.toggles = {}
            for name in TOGGLES:
                if name == "meshes" and not has_meshes:
                    continue
                label = TOGGLE_LABELS[name].replace("{n}", f"{{{robot.n}}}")
                box = gui.add_checkbox(label, shown[name])
                box.on_update(lambda e, name=name: on_toggle(name, bool(e.target.value)))
                self.toggles[name] = box
            gui.add_html(self._scales_html(scales))
        with gui.add_folder("At this q"):
            self.readouts = gui.add_html("")
        with gui.add_folder("Wrench F = [f; n] at the end effector"):
            gui.add_html(
                "<div style='font-size:0.75em'>world axes; what the arm exerts on its "
                "environment (notes §4.1)</div>"
            )
            self.wrench = [gui.add_number(f"{w} ({'N' if w[0] == 'f' else 'N m'})", 0.0,
                                          step=0.1) for w in WRENCH_NAMES]  # fmt: skip
            self.wrench_values = np.zeros(6)
            for box in self.wrench:
                box.on_update(self._wrench_changed)
            self.tau = gui.add_html("")
        with gui.add_folder("Inverse kinematics"):
            self.ik_box = gui.add_checkbox("drag the end effector", False)
            self.ik_box.on_update(lambda e: on_ik(bool(e.target.value)))
            self.status = gui.add_html("")
        self.on_wrench = on_wrench
        self.note = gui.add_html("")

    # ------------------------------------------------------------------ slider units
    def _unit(self, i: int) -> str:
        if not self.revolute[i]:
            return "m"
        return "deg" if self.degrees else "rad"

    def _shown(self, i: int, v: float) -> float:
        """Joint value ``v`` (rad or m) as slider i shows it."""
        return math.degrees(v) if self.revolute[i] and self.degrees else float(v)

    def _model(self, i: int, v: float) -> float:
        """Slider i's value ``v`` as a joint value (rad or m)."""
        return math.radians(v) if self.revolute[i] and self.degrees else float(v)

    def _range(self, i: int) -> tuple[float, float]:
        return self._shown(i, self.limits[i, 0]), self._shown(i, self.limits[i, 1])

    def _step(self, i: int) -> float:
        if self.revolute[i]:
            return 0.1 if self.degrees else 0.001
        return float(self.limits[i, 1] - self.limits[i, 0]) / 1000

    def _precision(self, i: int) -> int:
        """Decimals shown: 0.1 degree, 0.001 rad, or the step of a prismatic joint."""
        return max(0, -math.floor(math.log10(self._step(i) * (1 + 1e-9))))

    def _label(self, i: int) -> str:
        return f"q{i + 1} ({self._unit(i)})"

    def _hint(self, i: int) -> str:
        lk = self.robot.links[i]
        lo, hi = self._range(i)
        return (f"{lk.joint} joint {i + 1}{' (' + lk.name + ')' if lk.name else ''}, "
                f"{lo:.4g} .. {hi:.4g} {self._unit(i)}")  # fmt: skip

    def _units_changed(self, event: Any) -> None:
        degrees = self.units.value == "degrees"
        if degrees == self.degrees:
            return
        q = self.q
        self.degrees = degrees
        for i, s in enumerate(self.sliders):
            lo, hi = self._range(i)
            s.min, s.max, s.step = min(lo, s.min), max(hi, s.max), self._step(i)
            s.value = self._shown(i, q[i])
            s.min, s.max = lo, hi
            s.label, s.hint, s.precision = self._label(i), self._hint(i), self._precision(i)

    # ----------------------------------------------------------------- from the page
    def _slider_moved(self, event: Any) -> None:
        if event.client_id is None:  # set from Python (set_q): nothing to do
            return
        i = self.sliders.index(event.target)
        v = event.target.value
        lo, hi = self.limits[i]
        value = self._model(i, v) if isinstance(v, (int, float)) and math.isfinite(v) else None
        if value is None or not lo - 1e-12 <= value <= hi + 1e-12:
            self.say(
                f"q{i + 1}: {html.escape(str(v)[:40])} is not a value within the joint's "
                f"limits ({self._range(i)[0]:.4g} .. {self._range(i)[1]:.4g} "
                f"{self._unit(i)}); left where it was"
            )
            self.on_q(None)  # puts the sliders back
            return
        q = self.q.copy()  # the others as they are (not through degrees and back)
        q[i] = value
        self.q = q
        self.on_q(q)

    def _zero(self, event: Any) -> None:
        q = np.clip(np.zeros(self.robot.n), *self.limits.T)  # 0, or the nearer limit
        self.set_q(q)  # the sliders follow
        self.on_q(q)

    def _wrench_changed(self, event: Any) -> None:
        if event.client_id is None:
            return
        values = []
        for name, box in zip(WRENCH_NAMES, self.wrench, strict=True):
            v = box.value
            if not (isinstance(v, (int, float)) and math.isfinite(v) and abs(v) <= MAX_WRENCH):
                self.say(f"{name}: {html.escape(str(v)[:40])} is not a finite number of at "
                         f"most {MAX_WRENCH:g}; left at the last value")  # fmt: skip
                self.set_wrench(self.wrench_values)
                return
            values.append(float(v))
        self.wrench_values = np.array(values)
        self.on_wrench(self.wrench_values)

    # ------------------------------------------------------------------ to the page
    def set_q(self, q: Array) -> None:
        """The sliders to ``q`` (their range widened if it is outside)."""
        self.q = np.array(q, dtype=float)
        for i, s in enumerate(self.sliders):
            v = self._shown(i, q[i])
            if not s.min <= v <= s.max:
                s.min, s.max = min(s.min, v), max(s.max, v)
            s.value = v

    def set_wrench(self, F: Array) -> None:
        self.wrench_values = np.array(F, dtype=float)
        for box, v in zip(self.wrench, self.wrench_values, strict=True):
            box.value = float(v)

    def show(self, r: Readouts) -> None:
        self.readouts.content = readouts_html(r, self.names, self.tau_units)
        self.tau.content = tau_html(r, self.names, self.tau_units)

    def say(self, text: str) -> None:
        """A one-line note under the panel (HTML; escape what came from elsewhere)."""
        self.note.content = f"<div data-armkit='note' style='font-size:0.8em'>{text}</div>"

    def _scales_html(self, s: Scales) -> str:
        return (
            "<div style='font-size:0.75em'>arrows: J_v columns (magenta) 1 m/s as "
            f"{s.velocity:g} m, J_ω columns (teal) 1 rad/s as {s.angular:g} m; "
            f"velocity ellipsoid 1 m/s as {s.velocity:g} m; force ellipsoid 1 N as "
            f"{s.force:g} m (|τ| ≤ 1)</div>"
        )
