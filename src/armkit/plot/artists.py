"""matplotlib artists for an arm: made once, moved for every frame of an animation.

A :class:`Flat` (2D, a planar arm drawn in its plane) or :class:`Space` (3D) axes wrapper
turns world points into artists and moves them; :class:`ArmArtists` draws one
configuration of an :class:`~armkit.plot.geometry.ArmScene` on it and :meth:`~ArmArtists.
update` moves it to another. Every artist carries a ``gid`` naming what it shows (also the
element ids of an SVG): ``link``, ``joint-revolute``, ``joint-prismatic``, ``axis-revolute``,
``axis-prismatic``, ``frames`` (the triads), ``frame-label``, ``base``, ``ee``, ``trace``.
"""

from __future__ import annotations

from collections.abc import Sequence
from io import BytesIO
from typing import Any

import mpl_toolkits.mplot3d  # noqa: F401  (registers the "3d" projection)
import numpy as np
from matplotlib.figure import Figure

from ..model import Robot
from .geometry import ArmScene, Array, Plane

#: Frame triads: x, y, z in the usual red, green, blue.
AXIS_COLORS = ("#e41a1c", "#2ca02c", "#1f5fd6")
#: Labels (frames, Jacobian columns, legends), in points: legible in a printed report.
LABEL_SIZE = 9
#: Points between a label and the point it names (a joint's circle reaches 4.7 pt from
#: its centre, the base's square 9 pt along a diagonal).
LABEL_GAP = 8.0
#: The eight directions a label may sit in from its point, screen coordinates.
_COMPASS = np.array([[np.cos(a), np.sin(a)] for a in np.radians(np.arange(0, 360, 45))])
LINK_COLOR = "#3a3a3a"
JOINT_FACE = "white"
GUIDE_COLOR = "#b0b0b0"
BASE_COLOR = "#7a7a7a"


class ArmkitFigure(Figure):
    """A matplotlib :class:`~matplotlib.figure.Figure` that pyplot does not track.

    Nothing accumulates in a loop of drawings (it is freed like any object), drawing never
    opens a window or blocks, and it saves through Agg on a machine without a screen. In
    a notebook it shows inline (as PNG). ``plt.figure(fig)`` hands it to pyplot
    (matplotlib 3.10 and later) for ``plt.show()``; or draw into axes of your own with
    ``ax=``.
    """

    def _repr_png_(self) -> bytes:
        buf = BytesIO()
        self.savefig(buf, format="png")
        return buf.getvalue()


def new_figure(size: tuple[int, int], dpi: float) -> ArmkitFigure:
    """A figure of ``size`` pixels at ``dpi``."""
    return ArmkitFigure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)


def add_axes(fig: Figure, three_d: bool, *args: Any) -> Any:
    """A 2D or 3D axes in ``fig`` (``fig.add_subplot(*args)``, default one panel)."""
    if three_d:
        ax = fig.add_subplot(*(args or (1, 1, 1)), projection="3d")
        ax.set_proj_type("ortho")
        ax.computed_zorder = False  # draw by zorder: triads over links over ellipsoids
        ax.view_init(elev=22, azim=-58)
        return ax
    return fig.add_subplot(*(args or (1, 1, 1)))


class Flat:
    """A 2D axes showing world points projected onto a :class:`Plane`."""

    three_d = False

    def __init__(self, ax: Any, plane: Plane) -> None:
        self.ax, self.plane = ax, plane

    def uv(self, P: Array) -> Array:
        return self.plane.project(np.asarray(P, dtype=float).reshape(-1, 3))

    def line(self, P: Array, **kw: Any) -> Any:
        u = self.uv(P)
        (artist,) = self.ax.plot(u[:, 0], u[:, 1], **kw)
        return artist

    def move_line(self, artist: Any, P: Array) -> None:
        u = self.uv(P)
        artist.set_data(u[:, 0], u[:, 1])

    def segments(self, S: Array, colors: Sequence[str], **kw: Any) -> Any:
        from matplotlib.collections import LineCollection

        coll = LineCollection(self._segs(S), colors=list(colors), **kw)
        self.ax.add_collection(coll, autolim=False)
        return coll

    def move_segments(self, coll: Any, S: Array) -> None:
        coll.set_segments(self._segs(S))

    def _segs(self, S: Array) -> Array:
        S = np.asarray(S, dtype=float).reshape(-1, 2, 3)
        return self.plane.project(S)

    def text(self, p: Array, s: str, **kw: Any) -> Any:
        u = self.uv(p)[0]
        return self.ax.text(u[0], u[1], s, **kw)

    def screen(self, P: Array) -> Array:
        """World points ``(m, 3)`` -> display coordinates ``(m, 2)`` (pixels)."""
        return self.ax.transData.transform(self.uv(P))

    def move_text(self, t: Any, p: Array) -> None:
        t.set_position(tuple(self.uv(p)[0]))

    def fill(self, P: Array, **kw: Any) -> Any:
        u = self.uv(P)
        (patch,) = self.ax.fill(u[:, 0], u[:, 1], **kw)
        return patch

    def set_limits(self, P: Array, margin: float) -> None:
        u = self.uv(P)
        lo, hi = u.min(axis=0), u.max(axis=0)
        c, half = (lo + hi) / 2, (hi - lo).max() / 2 + margin
        self.ax.set_xlim(c[0] - half, c[0] + half)
        self.ax.set_ylim(c[1] - half, c[1] + half)
        self.ax.set_aspect("equal")
        self.ax.set_xlabel(self.plane.labels[0])
        self.ax.set_ylabel(self.plane.labels[1])
        self.ax.grid(True, color="#e6e6e6", lw=0.6, zorder=0)
        self.ax.set_axisbelow(True)


class Space:
    """A 3D axes (orthographic, equal scales on x, y and z)."""

    three_d = True

    def __init__(self, ax: Any) -> None:
        self.ax = ax

    def line(self, P: Array, **kw: Any) -> Any:
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        (artist,) = self.ax.plot(P[:, 0], P[:, 1], P[:, 2], **kw)
        return artist

    def move_line(self, artist: Any, P: Array) -> None:
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        artist.set_data_3d(P[:, 0], P[:, 1], P[:, 2])

    def segments(self, S: Array, colors: Sequence[str], **kw: Any) -> Any:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        S = np.asarray(S, dtype=float).reshape(-1, 2, 3)
        coll = Line3DCollection(S, colors=list(colors), **kw)
        self.ax.add_collection3d(coll, autolim=False)
        return coll

    def move_segments(self, coll: Any, S: Array) -> None:
        coll.set_segments(np.asarray(S, dtype=float).reshape(-1, 2, 3))

    def text(self, p: Array, s: str, **kw: Any) -> Any:
        p = np.ravel(p)
        return self.ax.text(p[0], p[1], p[2], s, **kw)

    def screen(self, P: Array) -> Array:
        """World points ``(m, 3)`` -> display coordinates ``(m, 2)`` (pixels), with the
        axes' current limits and view."""
        from mpl_toolkits.mplot3d import proj3d

        P = np.asarray(P, dtype=float).reshape(-1, 3)
        x, y, _ = proj3d.proj_transform(P[:, 0], P[:, 1], P[:, 2], self.ax.get_proj())
        return self.ax.transData.transform(np.column_stack([x, y]))

    def move_text(self, t: Any, p: Array) -> None:
        t.set_position_3d(tuple(np.ravel(p)))

    def fill(self, P: Array, **kw: Any) -> Any:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        poly = Poly3DCollection([np.asarray(P, dtype=float).reshape(-1, 3)], **kw)
        self.ax.add_collection3d(poly, autolim=False)
        return poly

    def eye(self) -> Array:
        """Unit vector from the scene toward the viewer."""
        e, a = np.radians(self.ax.elev), np.radians(self.ax.azim)
        return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])

    def set_limits(self, P: Array, margin: float) -> None:
        P = np.asarray(P, dtype=float).reshape(-1, 3)
        lo, hi = P.min(axis=0), P.max(axis=0)
        c, half = (lo + hi) / 2, (hi - lo).max() / 2 + margin
        self.ax.set_xlim(c[0] - half, c[0] + half)
        self.ax.set_ylim(c[1] - half, c[1] + half)
        self.ax.set_zlim(c[2] - half, c[2] + half)
        self.ax.set_box_aspect((1, 1, 1))
        from matplotlib.ticker import MaxNLocator

        for axis in (self.ax.xaxis, self.ax.yaxis, self.ax.zaxis):
            axis.set_major_locator(MaxNLocator(5))  # few ticks: legible, and quicker drawn
        for set_label, name in zip(
            (self.ax.set_xlabel, self.ax.set_ylabel, self.ax.set_zlabel), "xyz", strict=True
        ):
            set_label(f"{name} (m)", labelpad=-2, fontsize=9)
        self.ax.tick_params(labelsize=8, pad=0)


def place_label(
    view: Flat | Space,
    text: Any,
    anchor: Array,
    avoid: Array,
    gap: float = LABEL_GAP,
    taken: list[Array] | None = None,
) -> None:
    """Put ``text`` ``gap`` points from its point ``anchor (3,)``, its near edge toward
    the point (so that it covers neither the point's marker nor what leaves it), in the
    one of eight directions farthest in angle from the directions ``avoid (m, 3)`` (world
    vectors from the anchor: the triad's axes, the links) whose box stays clear of the
    boxes in ``taken`` (pixels ``[x0, y0, x1, y1]``: the labels placed before, the
    markers); its box is added to ``taken``. The label keeps its offset, in points, when
    the point moves (an animation)."""
    from matplotlib.transforms import offset_copy

    o = view.screen(anchor[None])[0]
    d = view.screen(anchor + np.asarray(avoid).reshape(-1, 3)) - o  # (m, 2) on the screen
    keep = np.linalg.norm(d, axis=1) > 1e-6 * (1 + np.abs(o).max())
    d = d[keep] / np.linalg.norm(d[keep], axis=1, keepdims=True)
    clear = (
        np.array([float(np.min(np.arccos(np.clip(d @ c, -1, 1)))) for c in _COMPASS])
        if d.size
        else -np.abs(np.arange(8) - 5.0)  # down and to the left first, as a caption
    )
    px = view.ax.figure.dpi / 72
    choice, box = None, None
    for scale in (1.0, 1.6, 2.4):  # farther out only when every direction is taken
        for k in np.argsort(-clear, kind="stable"):
            if clear[k] < np.radians(40) and choice is not None:
                break  # a direction along a line drawn from the point: not worth it
            b = _box(text, o, _COMPASS[k], scale * gap * px)
            if not any(_overlap(b, t) for t in taken or ()):
                choice, box = (_COMPASS[k], scale * gap), b
                break
        if box is not None:
            break
    if choice is None:
        k = int(np.argmax(clear))
        choice, box = (_COMPASS[k], gap), _box(text, o, _COMPASS[k], gap * px)
    c, g = choice
    text.set_transform(offset_copy(view.ax.transData, fig=view.ax.figure, x=g * c[0],
                                   y=g * c[1], units="points"))  # fmt: skip
    text.set_ha("left" if c[0] > 0.3 else "right" if c[0] < -0.3 else "center")
    text.set_va("bottom" if c[1] > 0.3 else "top" if c[1] < -0.3 else "center")
    if taken is not None:
        taken.append(box)


def _box(text: Any, o: Array, c: Array, gap: float) -> Array:
    """The pixel box ``[x0, y0, x1, y1]`` a label takes, its near edge ``gap`` pixels from
    ``o`` in direction ``c`` (its size estimated from its characters and font size)."""
    px = text.figure.dpi / 72 if text.figure is not None else 100 / 72
    w = 0.62 * text.get_fontsize() * px * max(len(text.get_text()), 1)
    h = 1.25 * text.get_fontsize() * px
    x, y = o + gap * c
    x0 = x if c[0] > 0.3 else x - w if c[0] < -0.3 else x - w / 2
    y0 = y if c[1] > 0.3 else y - h if c[1] < -0.3 else y - h / 2
    return np.array([x0, y0, x0 + w, y0 + h])


def _overlap(a: Array, b: Array) -> bool:
    return bool(a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3])


def marker_boxes(view: Flat | Space, points: Array, radius: float) -> list[Array]:
    """Pixel boxes of round markers ``radius`` points across their centre at ``points``."""
    r = radius * view.ax.figure.dpi / 72
    return [np.array([x - r, y - r, x + r, y + r]) for x, y in view.screen(points)]


def frame_choice(robot: Robot, frames: Any) -> tuple[list[int], bool]:
    """Which frames {0} ... {n} get triads, and whether the world and ee frames do."""
    if frames is True:
        return list(range(robot.n + 1)), True
    if frames is False or frames is None:
        return [], False
    return sorted({int(k) for k in frames}), False


class ArmArtists:
    """One arm drawn on a :class:`Flat` or :class:`Space` axes, movable with :meth:`update`.

    Args:
        view: the axes wrapper.
        robot: the arm (joint limits give the travel drawn for prismatic joints).
        sc: the scene of one configuration.
        frames: frame indices with triads; ``extras`` adds the world frame (when the base
            moves it) and the end-effector frame (when the tool moves it).
        length: triad length (m).
        labels: write ``{i}`` beside each triad.
        color: link colour; ``alpha``: transparency of the whole arm.
    """

    def __init__(
        self,
        view: Flat | Space,
        robot: Robot,
        sc: ArmScene,
        *,
        frames: list[int],
        extras: bool,
        length: float,
        labels: bool,
        color: str = LINK_COLOR,
        alpha: float = 1.0,
        trace: bool = False,
    ) -> None:
        self.view, self.robot, self.length = view, robot, length
        self.taken: list[Array] = []  # pixel boxes of the labels placed, and the markers
        self.frames, self.extras = frames, extras
        self.revolute = np.array([t == "revolute" for t in sc.joint_types])
        lim = robot.qlim
        half = 2.5 * length  # the guide of a prismatic joint without limits
        self.travel = np.where(np.isfinite(lim), lim, [[-half, half]] * robot.n)[~self.revolute]
        v = view
        a = alpha
        self.guides = v.segments(
            self._guides(sc),
            [GUIDE_COLOR],
            linewidths=7,
            alpha=0.7 * a,
            zorder=1,
            gid="axis-prismatic",
            capstyle="butt",
        )
        self.axes = v.segments(
            self._axes(sc),
            ["#6a6a6a"],
            linewidths=0.9,
            linestyles="--",
            alpha=a,
            zorder=1.5,
            gid="axis-revolute",
        )
        self.base = self._base(sc, alpha)
        self._draw_chain(sc, color, a)
        poses, names = self._poses(sc)
        self.triads = v.segments(
            self._triads(poses),
            list(AXIS_COLORS) * len(poses),
            linewidths=2.0,
            alpha=a,
            zorder=4,
            gid="frames",
            capstyle="butt",
        )
        # in 2D an axis along the normal is a ring, with a dot (toward you) or a cross
        self.rings = self._draw_rings(a) if not v.three_d and poses else []
        if self.rings:
            self._move_rings(poses)
        # frames at one point (the PUMA's {0} and {1}, its wrist's {4} {5} {6}) share a label
        self.groups = self._groups(poses, names) if labels else []
        self.labels = [
            v.text(
                poses[members[0]][:3, 3],
                text,
                fontsize=LABEL_SIZE,
                color="#222222",
                ha="center",
                va="center",
                alpha=a,
                zorder=5,
                gid="frame-label",
            )
            for members, text in self.groups
        ]
        self.trace = (
            v.line(sc.ee[None, :3, 3], color=color, lw=1.0, alpha=0.55 * a, zorder=1.8, gid="trace")
            if trace
            else None
        )

    def _draw_chain(self, sc: ArmScene, color: str, a: float) -> None:
        """The links, the revolute and prismatic joints and the end effector."""
        v = self.view
        self.link = v.line(
            sc.path,
            color=color,
            lw=3.2,
            solid_capstyle="round",
            solid_joinstyle="round",
            alpha=a,
            zorder=2,
            gid="link",
        )
        self.rjoints = self._joints(sc.joints[self.revolute, :3, 3], "o", color, a, "revolute")
        self.pjoints = self._joints(sc.sliders[~self.revolute], "s", color, a, "prismatic")
        self.ee = v.line(
            sc.ee[:3, 3],
            ls="none",
            marker="D",
            ms=5.5,
            color=color,
            alpha=a,
            zorder=3.5,
            gid="ee",
        )

    def _joints(self, P: Array, marker: str, color: str, a: float, kind: str) -> Any:
        """The markers of the joints of one kind at the points ``P``."""
        return self.view.line(
            P,
            ls="none",
            marker=marker,
            ms=7.5,
            mfc=JOINT_FACE,
            mec=color,
            mew=1.8,
            alpha=a,
            zorder=3,
            gid=f"joint-{kind}",
        )

    def _draw_rings(self, a: float) -> list[tuple[Any, Any, Any]]:
        """For each axis colour, the 2D marks of an axis along the plane's normal: a ring,
        with a dot (toward you) or a cross (away), empty until moved."""
        v = self.view
        rings = []
        for c in AXIS_COLORS:
            none = np.zeros((0, 3))
            ring = v.line(none, ls="none", marker="o", ms=7, mfc="none", mec=c, mew=1.5,
                          alpha=a, zorder=4.1, gid="frames")  # fmt: skip
            dot = v.line(none, ls="none", marker=".", ms=4, color=c, alpha=a, zorder=4.2,
                         gid="frames")  # fmt: skip
            cross = v.line(none, ls="none", marker="x", ms=4.5, mew=1.3, color=c, alpha=a,
                           zorder=4.2, gid="frames")  # fmt: skip
            rings.append((ring, dot, cross))
        return rings

    # ---------------------------------------------------------------- geometry
    def _poses(self, sc: ArmScene) -> tuple[list[Array], list[str]]:
        poses = [sc.frames[k] for k in self.frames]
        names = [f"{{{k}}}" for k in self.frames]
        if self.extras and sc.base_moved:
            poses.append(np.eye(4))
            names.append("world")
        if self.extras and sc.tool_moved:
            poses.append(sc.ee)
            names.append("ee")
        return poses, names

    def _triads(self, poses: list[Array]) -> Array:
        if not poses:
            return np.zeros((0, 2, 3))
        T = np.stack(poses)  # (F, 4, 4)
        o = T[:, None, :3, 3]  # (F, 1, 3)
        tips = o + self.length * np.swapaxes(T[:, :3, :3], 1, 2)  # (F, 3, 3): x, y, z tips
        return np.stack([np.broadcast_to(o, tips.shape), tips], axis=2).reshape(-1, 2, 3)

    def _groups(self, poses: list[Array], names: list[str]) -> list[tuple[list[int], str]]:
        """Frames whose origins lie within a third of a triad of each other, one label each:
        ``([indices], "{4, 5, 6}")``."""
        groups: list[list[int]] = []
        for i, T in enumerate(poses):
            for g in groups:
                if np.linalg.norm(poses[g[0]][:3, 3] - T[:3, 3]) < self.length / 3:
                    g.append(i)
                    break
            else:
                groups.append([i])
        out = []
        for g in groups:
            inner = [names[i].strip("{}") for i in g]
            braced = all(names[i].startswith("{") for i in g)
            out.append(
                (g, "{" + ", ".join(inner) + "}" if braced else ", ".join(names[i] for i in g))
            )
        return out

    def place_labels(self, sc: ArmScene) -> None:
        """Put each frame label beside its origin, clear of its triad and the links there
        (after the axes' limits are set: where the label goes depends on the view)."""
        if not self.labels:
            return
        poses, _ = self._poses(sc)
        path = sc.path
        points = np.concatenate([sc.joints[:, :3, 3], sc.sliders, sc.ee[None, :3, 3]])
        self.taken = marker_boxes(self.view, points, 5.0) + marker_boxes(
            self.view, sc.frames[:1, :3, 3], 9.5
        )  # the joints' circles, the hand's diamond, the base's square
        for text, (members, _) in zip(self.labels, self.groups, strict=True):
            o = poses[members[0]][:3, 3]
            # the triad's axes, and z both ways: a revolute joint's dashed axis runs along it
            avoid = [self.length * poses[i][:3, k] for i in members for k in range(3)]
            avoid += [-self.length * poses[i][:3, 2] for i in members]
            near = np.linalg.norm(path - o, axis=1)
            for j in np.flatnonzero(near < 1e-9 * (1 + np.abs(o).max()) + self.length / 3):
                for k in (j - 1, j + 1):  # the links that leave this point
                    if 0 <= k < len(path) and near[k] > self.length / 3:
                        avoid.append(path[k] - o)
            base = 0 in members and self.frames[:1] == [0]  # its marker is larger
            gap = 1.75 * LABEL_GAP if base else LABEL_GAP
            place_label(self.view, text, o, np.array(avoid), gap, self.taken)

    def _guides(self, sc: ArmScene) -> Array:
        J = sc.joints[~self.revolute]  # (k, 4, 4)
        p, z = J[:, :3, 3], J[:, :3, 2]
        return np.stack([p + self.travel[:, :1] * z, p + self.travel[:, 1:] * z], axis=1)

    def _axes(self, sc: ArmScene) -> Array:
        if not self.view.three_d:  # a revolute axis is normal to the plane: the ring shows it
            return np.zeros((0, 2, 3))
        J = sc.joints[self.revolute]
        p, z = J[:, :3, 3], J[:, :3, 2]
        h = 0.75 * self.length
        return np.stack([p - h * z, p + h * z], axis=1)

    def _base(self, sc: ArmScene, alpha: float) -> Any:
        T0 = sc.frames[0]
        if not self.view.three_d:
            return self.view.line(
                T0[:3, 3],
                ls="none",
                marker="s",
                ms=13,
                color=BASE_COLOR,
                alpha=0.8 * alpha,
                zorder=1.2,
                gid="base",
            )
        t = np.linspace(0, 2 * np.pi, 33)
        r = 0.6 * self.length
        disc = T0[:3, 3] + r * (np.outer(np.cos(t), T0[:3, 0]) + np.outer(np.sin(t), T0[:3, 1]))
        return self.view.fill(disc, color=BASE_COLOR, alpha=0.35 * alpha, zorder=0.5, gid="base")

    def _move_rings(self, poses: list[Array]) -> None:
        normal = self.view.plane.normal  # type: ignore[union-attr]
        T = np.stack(poses) if poses else np.zeros((0, 4, 4))
        for c, (ring, dot, cross) in enumerate(self.rings):
            along = T[:, :3, c] @ normal if len(T) else np.zeros(0)  # axis c . normal
            o = T[:, :3, 3]
            self.view.move_line(ring, o[np.abs(along) > 0.5])
            self.view.move_line(dot, o[along > 0.5])
            self.view.move_line(cross, o[along < -0.5])

    # ---------------------------------------------------------------- public
    def points(self, sc: ArmScene) -> Array:
        """Every point this arm puts in the picture at ``sc``, ``(m, 3)`` (for limits)."""
        poses, _ = self._poses(sc)
        parts = [
            sc.path,
            sc.ee[None, :3, 3],
            self._triads(poses).reshape(-1, 3),
            self._guides(sc).reshape(-1, 3),
            self._axes(sc).reshape(-1, 3),
        ]
        return np.concatenate(parts)

    def update(self, sc: ArmScene, trace: Array | None = None) -> None:
        """Move every artist to the configuration of ``sc`` (and the trace to ``trace``)."""
        v = self.view
        v.move_segments(self.guides, self._guides(sc))
        v.move_segments(self.axes, self._axes(sc))
        v.move_line(self.link, sc.path)
        v.move_line(self.rjoints, sc.joints[self.revolute, :3, 3])
        v.move_line(self.pjoints, sc.sliders[~self.revolute])
        v.move_line(self.ee, sc.ee[:3, 3])
        poses, _ = self._poses(sc)
        v.move_segments(self.triads, self._triads(poses))
        if self.rings:
            self._move_rings(poses)
        if self.labels:
            for t, (members, _) in zip(self.labels, self.groups, strict=True):
                v.move_text(t, poses[members[0]][:3, 3])
        if self.trace is not None and trace is not None:
            v.move_line(self.trace, trace)
