"""``armkit.plot.arm``: one configuration of an arm, its frames, ellipsoids and Jacobian.

Overlays at the point of interest (the end effector, or ``point`` of ``link``):

- the **velocity ellipsoid** of the position rows, ``{J_v qdot : |qdot| <= 1}``: semi-axes
  ``sigma_i u_i`` (``armkit.singularity(robot, q, rows="position").ellipsoid_axes``);
- the **force ellipsoid**, ``{f : |J_v^T f| <= 1}``: radii ``1 / sigma_i`` along the same
  axes (``armkit.force_ellipsoid``), a dashed line where a radius is infinite (the
  structure holds any force along it);
- the **Jacobian columns**: column i's linear part as an arrow, the velocity of the point
  when joint i alone moves at unit speed (notes §3). They end on or inside the velocity
  ellipsoid, drawn with the same scale.

Velocities are drawn ``velocity_scale`` metres per m/s (default: a round number, 1, 2 or
5 times a power of ten, that draws the largest semi-axis at 16-40% of the arm's length),
forces ``force_scale`` metres per newton (the same rule); the legend says the
scale used, the manipulability ``w = sqrt(det(J_v J_v^T))``, and which colour is which
frame axis. (The velocity ellipsoid is also called the manipulability ellipsoid.)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError, brief
from ..kinematics import jacobian
from ..model import Robot
from ..singularity import manipulability, singularity
from ..statics import force_ellipsoid
from . import checks
from .artists import (
    AXIS_COLORS,
    LABEL_SIZE,
    ArmArtists,
    Flat,
    Space,
    add_axes,
    frame_choice,
    new_figure,
    place_label,
)
from .geometry import (
    ArmScene,
    Array,
    Plane,
    planarity_samples,
    plane_from_scene,
    plane_of,
    scene,
)

ELLIPSOID_COLORS = {"velocity": "#7b3294", "force": "#e66101"}
COLUMN_COLOR = "#c51b7d"
WHAT = "armkit.plot.arm"


def arm(
    robot: Robot,
    q: Any,
    *,
    ax: Any = None,
    frames: Any = True,
    axes_length: float | None = None,
    ellipsoid: str | None = None,
    jacobian_columns: bool = False,
    labels: bool = True,
    point: Any = None,
    link: int | str | None = None,
    view: str = "auto",
    velocity_scale: float | None = None,
    force_scale: float | None = None,
    title: str | bool | None = None,
    size: tuple[int, int] = (480, 480),
    dpi: float = 100,
    out: Any = None,
) -> Any:
    """Draw ``robot`` at ``q``: links, joints, DH frames, base and tool.

    Links are solid segments through the frame origins (and the corners of the DH
    common normals); revolute joints are circles on a dashed axis, prismatic joints
    squares on a grey guide spanning their travel; frames {0} ... {n} are x/y/z triads in
    red, green and blue (in 2D an axis normal to the picture is a ring with a dot when it
    points at you, a cross when away); the base is a grey disc (square in 2D), the end
    effector a diamond, and a base or tool transform adds a ``world`` or ``ee`` triad.

    A planar arm (all revolute axes parallel, prismatic ones perpendicular to them) is
    drawn in 2D in its plane, any other in 3D with equal scales on x, y and z.

    Args:
        robot: the arm.
        q: one configuration, ``(n,)``.
        ax: draw into this matplotlib axes (2D, or 3D with ``projection="3d"``) instead of
            a new figure.
        frames: triads for every frame (True), none (False), or a list of frame indices.
        axes_length: triad length in metres (default: 12% of the arm's length).
        ellipsoid: ``None``, ``"velocity"`` or ``"force"``, at the point.
        jacobian_columns: draw column i of ``J_v`` as an arrow at the point.
        labels: write ``{i}`` beside each triad and ``J_i`` beside each column.
        point, link: the point for the ellipsoid and columns, as in
            :func:`armkit.jacobian` (a point fixed to ``link``, in frame {link}; the end
            effector by default). Given alone it is marked.
        view: ``"auto"``, ``"2d"`` (planar arms only) or ``"3d"``.
        velocity_scale: metres drawn per m/s (velocity ellipsoid and columns).
        force_scale: metres drawn per newton (force ellipsoid).
        title: the title (default: robot name and q; False for none).
        size: ``(width, height)`` of a new figure in pixels; ``dpi`` its resolution.
        out: also save the picture to this file (.png, .svg, .pdf, .jpg), checked first.

    Returns:
        The matplotlib Figure (an :class:`~armkit.plot.artists.ArmkitFigure` when new).
        Every input is checked before anything is drawn; a mistake raises
        :class:`armkit.InputError`.
    """
    checks.check_robot(robot, WHAT)
    q = checks.check_q(robot, q, WHAT)
    checks.check_choice(ellipsoid, "ellipsoid", (None, *checks.ELLIPSOIDS), WHAT)
    checks.check_choice(view, "view", checks.VIEWS, WHAT)
    checks.check_positive(axes_length, "axes_length", WHAT)
    checks.check_positive(velocity_scale, "velocity_scale", WHAT)
    checks.check_positive(force_scale, "force_scale", WHAT)
    jacobian_columns = checks.check_flag(jacobian_columns, "jacobian_columns", WHAT)
    labels = checks.check_flag(labels, "labels", WHAT)
    if not isinstance(title, bool):
        checks.check_text(title, "title", WHAT)
    checks.check_positive(dpi, "dpi", WHAT, allow_none=False, maximum=1000)
    size = checks.check_size(size, WHAT)
    shown = check_frames(robot, frames, WHAT)
    path = None if out is None else checks.output_path(out, "picture", WHAT)

    at_point = point is not None or link is not None
    J = jacobian(robot, q, link=link, point=point) if (at_point or jacobian_columns) else None
    samples = scene(robot, planarity_samples(robot, q))  # one FK call: q first, then 3 more
    sc = samples.at(0)
    plane = choose_plane(robot, samples, view, ax, WHAT)
    p_world = point_world(robot, sc, link, point)

    fig, v = make_view(ax, plane, size, dpi)
    length = axes_length or 0.12 * sc.size()
    drawn = ArmArtists(v, robot, sc, frames=shown[0], extras=shown[1], length=length, labels=labels)
    points = [drawn.points(sc)]
    handles, texts = [], []
    if ellipsoid is not None:
        pts, handle = draw_ellipsoid(
            v, robot, q, ellipsoid, p_world, link, point, sc.size(), velocity_scale, force_scale
        )
        points.append(pts)
        handles.append(handle)
    if jacobian_columns:
        assert J is not None
        scale = velocity_scale or auto_velocity_scale(J[:3], sc.size())
        pts, handle, texts = draw_columns(v, J[:3], p_world, scale, labels, head=0.6 * length)
        points.append(pts)
        handles.append(handle)
    if at_point:
        v.line(p_world, ls="none", marker="*", ms=11, color=COLUMN_COLOR, zorder=6, gid="point")
    v.set_limits(np.concatenate(points), margin=0.5 * length)
    drawn.place_labels(sc)  # where a label goes depends on the limits and the view
    for text, anchor, avoid in texts:
        place_label(v, text, anchor, avoid, taken=drawn.taken)
    if shown[0] or shown[1]:
        handles.append(axis_key())
    if handles:
        legend(fig, v, handles, own=ax is None)
    if title is not False:
        qs = ", ".join(f"{x:.3g}" for x in q)
        v.ax.set_title(title or f"{robot.name} at q = [{qs}]", fontsize=LABEL_SIZE + 1)
    if path is not None:
        fig.savefig(path)
    return fig


def axis_key() -> Any:
    """The legend entry that says which colour is which axis of the frame triads: three
    short lines, red, green, blue, "frame axes x, y, z"."""
    from matplotlib.lines import Line2D

    lines = tuple(Line2D([], [], color=c, lw=2.0) for c in AXIS_COLORS)
    return lines, "frame axes x, y, z"


def legend(fig: Any, v: Flat | Space, entries: list[Any], own: bool) -> None:
    """The legend: below the picture, outside it, in a figure of armkit's own (so that it
    covers no part of the arm); inside, where it covers least, in axes of the caller's."""
    from matplotlib.legend_handler import HandlerTuple

    handles = [e[0] if isinstance(e, tuple) else e for e in entries]
    names = [e[1] if isinstance(e, tuple) else e.get_label() for e in entries]
    kw = dict(fontsize=LABEL_SIZE, handler_map={tuple: HandlerTuple(ndivide=None, pad=0.3)})
    if not own:
        v.ax.legend(handles, names, loc="best", framealpha=0.85, **kw)
        return
    height = fig.get_figheight() * fig.dpi
    lines = sum(name.count("\n") + 1 for name in names)
    rows = (lines * 1.35 + 0.6 * len(names)) * LABEL_SIZE * fig.dpi / 72  # pixels
    fig.legend(handles, names, loc="lower center", frameon=False, borderaxespad=0.3, **kw)
    bottom = (rows + (14 if v.three_d else 48)) / height  # and the x axis' label in 2D
    fig.subplots_adjust(bottom=min(bottom, 0.5))


def check_frames(robot: Robot, frames: Any, what: str) -> tuple[list[int], bool]:
    if frames is True or frames is False or isinstance(frames, np.bool_):
        return frame_choice(robot, bool(frames))
    try:
        if isinstance(frames, (str, bytes)):
            raise TypeError
        items = list(frames)
    except TypeError:
        raise InputError(
            f"{what}: frames must be True, False or a list of frame indices 0..{robot.n}; "
            f"got {frames!r}"
        ) from None
    for k in items:
        if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)):
            raise InputError(
                f"{what}: frames must be True, False or a list of frame indices 0..{robot.n}; "
                f"got {brief(frames)}"
            )
        if not 0 <= int(k) <= robot.n:
            raise InputError(
                f"{what}: frame {k} does not exist; {robot.name!r} has frames 0..{robot.n}"
            )
    return frame_choice(robot, items)


def choose_plane(robot: Robot, q: Array | ArmScene, view: str, ax: Any, what: str) -> Plane | None:
    """The plane for a 2D picture, or None for 3D; checks a given ``ax`` fits. ``q`` is
    configurations or the scene of :func:`~armkit.plot.geometry.planarity_samples`."""
    if view == "3d":
        plane = None
    elif isinstance(q, ArmScene):
        plane = plane_from_scene(robot, q)
    else:
        plane = plane_of(robot, q)
    if view == "2d" and plane is None:
        raise InputError(
            f"{what}: view='2d' needs a planar arm (all revolute axes parallel); "
            f"{robot.name!r} is not planar; use view='3d' or 'auto'"
        )
    if ax is not None:
        if not hasattr(ax, "figure") or not hasattr(ax, "plot"):
            raise InputError(f"{what}: ax must be a matplotlib Axes; got {type(ax).__name__}")
        if getattr(ax, "name", "") == "3d":
            return None
        if plane is None:
            raise InputError(
                f"{what}: {robot.name!r} is not planar and needs a 3D axes; pass "
                "ax=fig.add_subplot(projection='3d') (or leave ax out)"
            )
    return plane


def make_view(ax: Any, plane: Plane | None, size: tuple[int, int], dpi: float) -> tuple[Any, Any]:
    """The figure and a :class:`Flat` or :class:`Space` wrapper (on ``ax`` if given)."""
    if ax is None:
        fig = new_figure(size, dpi)
        ax = add_axes(fig, plane is None)
        if plane is None:
            fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.93)
        else:
            fig.subplots_adjust(left=0.15, right=0.96, bottom=0.1, top=0.92)
    return ax.figure, (Flat(ax, plane) if plane is not None else Space(ax))


def point_world(robot: Robot, sc: ArmScene, link: Any, point: Any) -> Array:
    """The world position of ``point`` of ``link`` (validated by armkit.jacobian)."""
    T = sc.ee if link is None else sc.frames[_link_number(robot, link)]
    p = np.zeros(3) if point is None else np.asarray(point, dtype=float).reshape(3)
    return T[:3, :3] @ p + T[:3, 3]


def _link_number(robot: Robot, link: Any) -> int:
    return robot.link_names.index(link) + 1 if isinstance(link, str) else int(link)


def nice(x: float) -> float:
    """``x`` rounded down to 1, 2 or 5 times a power of ten."""
    e = np.floor(np.log10(x))
    m = x / 10**e
    return float((5 if m >= 5 else 2 if m >= 2 else 1) * 10**e)


def auto_velocity_scale(J_v: Array, size: float) -> float:
    """Metres drawn per m/s: the round number (1, 2 or 5 times a power of ten) that draws
    the largest velocity (the largest semi-axis of the ellipsoid, ``s_max`` of J_v) at
    16-40% of the arm's size, so that the ellipsoid sits beside the arm, not over it."""
    s_max = float(np.linalg.norm(J_v, 2))
    if s_max <= 0:
        return 1.0
    return nice(0.4 * size / s_max)


def draw_ellipsoid(
    v: Flat | Space,
    robot: Robot,
    q: Array,
    kind: str,
    c: Array,
    link: Any,
    point: Any,
    size: float,
    velocity_scale: float | None,
    force_scale: float | None,
) -> tuple[Array, Any]:
    """Draw the velocity or force ellipsoid at ``c``; returns its points and legend handle."""
    from matplotlib.patches import Patch

    color = ELLIPSOID_COLORS[kind]
    J_v = jacobian(robot, q, link=link, point=point)[:3]
    if kind == "velocity":
        rep = singularity(robot, q, rows="position", link=link, point=point)
        s = rep.singular_values
        U = rep.ellipsoid_axes / np.where(s > 0, s, 1.0)  # (3, k) unit axes
        scale = velocity_scale or auto_velocity_scale(rep.ellipsoid_axes, size)
        radii = scale * s
        label = (
            f"velocity (manipulability) ellipsoid, $w$ = {_manipulability(v, J_v)}\n"
            rf"of $|\dot q| \leq 1$; 1 m/s drawn as {scale:g} m"
        )
    else:
        fe = force_ellipsoid(robot, q, link=link, point=point)
        U, r = fe.axes, fe.radii
        finite = r[np.isfinite(r)]
        scale = force_scale or (nice(0.4 * size / finite.max()) if finite.size else 1.0)
        radii = scale * r
        label = (
            f"force ellipsoid (manipulability $w$ = {_manipulability(v, J_v)})\n"
            rf"of $|\tau| \leq 1$; 1 N drawn as {scale:g} m"
        )
    pts = ellipsoid_artists(v, c, U, radii, color, reach=2.5 * size)
    return pts, Patch(facecolor=color, alpha=0.35, edgecolor=color, label=label)


def _manipulability(v: Flat | Space, J_v: Array) -> str:
    """``w = sqrt(det(J_v J_v^T))`` of the position rows, as text; of the rows in the
    picture's plane for a planar arm drawn in 2D (its J_v has a row that is 0 at every q,
    so the 3-row w would be 0 everywhere). Rounding at a singularity shows as 0."""
    M = J_v if v.three_d else v.plane.basis @ J_v  # type: ignore[union-attr]
    s = np.linalg.svd(M, compute_uv=False)
    w = float(manipulability(M))
    if s.size and w <= 1e-12 * float(s[0]) ** len(s):
        return "0 (singular)"
    return f"{w:.3g}"


def ellipsoid_artists(
    v: Flat | Space, c: Array, U: Array, radii: Array, color: str, reach: float
) -> Array:
    """The ellipsoid ``c + sum_i r_i t_i u_i`` (``|t| <= 1``) drawn at ``c``: its principal
    semi-axes as lines (gid ``ellipsoid-axis``, data ``[c - r u, c + r u]``), infinite ones
    dashed (``ellipsoid-axis-unbounded``, ``reach`` long each way), and the surface (3D)
    or outline (2D) of its finite part (gid ``ellipsoid``). Returns the points to keep in
    view (the unbounded lines excluded)."""
    big = float(np.max(radii, initial=0.0, where=np.isfinite(radii)))
    finite = np.isfinite(radii) & (radii > 1e-10 * big)  # a collapsed axis is not drawn
    unbounded = U[:, ~np.isfinite(radii)]  # (3, k): a basis of the directions of no bound
    if not v.three_d:  # a planar arm's ellipsoid, in its plane
        basis = v.plane.basis  # type: ignore[union-attr]  # (2, 3)
        finite &= np.linalg.norm(basis @ U, axis=0) > 0.5  # not the normal's axis
        if unbounded.size:  # the part of that subspace in the plane (its basis is any)
            W, cosines, _ = np.linalg.svd(basis @ unbounded, full_matrices=False)
            unbounded = basis.T @ W[:, cosines > 1 - 1e-9]
    for i in np.flatnonzero(finite):
        v.line(
            np.stack([c - radii[i] * U[:, i], c + radii[i] * U[:, i]]),
            color=color,
            lw=1.4,
            zorder=2.6,
            gid="ellipsoid-axis",
        )
    for u in unbounded.T:
        v.line(
            np.stack([c - reach * u, c + reach * u]),
            color=color,
            lw=1.2,
            ls="--",
            zorder=2.6,
            gid="ellipsoid-axis-unbounded",
        )
    E = U[:, finite] * radii[finite]  # (3, m) semi-axes of the finite part
    m = E.shape[1]
    if m == 0:
        return c[None]
    t = np.linspace(0, 2 * np.pi, 49)  # includes 0, pi/2, pi, 3pi/2: the axis ends
    if not v.three_d:
        M = v.plane.project(E.T).T  # type: ignore[union-attr]  # (2, m)
        W, sv, _ = np.linalg.svd(M, full_matrices=False)
        ring = (W @ (sv[:, None] * np.stack([np.cos(t), np.sin(t)])[: len(sv)])).T
        basis = v.plane.basis  # type: ignore[union-attr]
        P = c + ring @ basis  # back to world points in the plane through c
        v.fill(P, color=color, alpha=0.18, zorder=2.4, gid="ellipsoid")
        v.line(P, color=color, lw=1.2, zorder=2.5, gid="ellipsoid")
        return P
    if m == 1:
        return np.stack([c - E[:, 0], c + E[:, 0]])
    if m == 2:
        P = c + (E @ np.stack([np.cos(t), np.sin(t)])).T
        v.fill(P, color=color, alpha=0.18, zorder=2.4, gid="ellipsoid")
        v.line(P, color=color, lw=1.0, zorder=2.5, gid="ellipsoid")
        return P
    u, w = np.meshgrid(t[::2], np.linspace(0, np.pi, 13))  # 25 x 13 points of a sphere
    sphere = np.stack([np.cos(u) * np.sin(w), np.sin(u) * np.sin(w), np.cos(w)])
    X = c[:, None, None] + np.einsum("im,mab->iab", E, sphere)  # (3, 13, 25)
    v.ax.plot_surface(
        X[0],
        X[1],
        X[2],
        color=color,
        alpha=0.16,
        linewidth=0.3,
        edgecolor=color,
        shade=False,
        zorder=2.4,
        gid="ellipsoid",
    )
    return X.reshape(3, -1).T


def draw_columns(
    v: Flat | Space, J_v: Array, c: Array, scale: float, labels: bool, head: float
) -> tuple[Array, Any, list[tuple[Any, Array, Array]]]:
    """Column i of ``J_v`` as an arrow from ``c`` (gid ``jacobian-column``; the line's
    first two vertices are ``c`` and ``c + scale * J_v[:, i]``, then a head at most
    ``head`` long). Returns the points, the legend entry, and the labels with the point
    each names and the directions it must keep clear of (placed once the limits are set)."""
    from matplotlib.lines import Line2D

    tips, zero = [], []
    texts: list[tuple[Any, Array, Array]] = []
    tiny = 1e-12 * max(1.0, float(np.abs(J_v).max()))
    for i in range(J_v.shape[1]):
        d = scale * J_v[:, i]
        tip = c + d
        tips.append(tip)
        n = float(np.linalg.norm(d))
        if np.abs(J_v[:, i]).max() <= tiny:  # joint i does not move the point: no arrow
            v.line(np.stack([c, tip]), color=COLUMN_COLOR, lw=1.6, zorder=5, gid="jacobian-column")
            zero.append(i)
            continue
        side = np.cross(d, v.eye() if v.three_d else v.plane.normal)  # type: ignore[union-attr]
        h = min(0.25 * n, head)  # the head's length
        side = side / max(float(np.linalg.norm(side)), 1e-300) * 0.35 * h
        back = tip - h * d / n
        v.line(
            np.stack([c, tip, back + side, tip, back - side]),
            color=COLUMN_COLOR,
            lw=1.6,
            solid_joinstyle="miter",
            zorder=5,
            gid="jacobian-column",
        )
        if labels:  # beyond the arrowhead, clear of it
            t = v.text(tip, f"J{i + 1}", fontsize=LABEL_SIZE, color=COLUMN_COLOR, zorder=6,
                       gid="jacobian-label")  # fmt: skip
            texts.append((t, tip, np.stack([-d, -d + 2 * side, -d - 2 * side, -side, side])))
    if labels and zero:  # one label for the joints that do not move the point
        text = ", ".join(f"J{i + 1}" for i in zero) + " = 0"
        t = v.text(c, text, fontsize=LABEL_SIZE, color=COLUMN_COLOR, zorder=6,
                   gid="jacobian-label")  # fmt: skip
        moving = [scale * J_v[:, i] for i in range(J_v.shape[1]) if i not in zero]
        texts.append((t, c, np.array(moving).reshape(-1, 3)))
    handle = Line2D(
        [],
        [],
        color=COLUMN_COLOR,
        lw=1.6,
        label=f"Jacobian columns $J_{{v,i}}$: 1 m/s drawn as {scale:g} m",
    )
    return np.concatenate([c[None], np.array(tips)]), handle, texts


def save(fig: Any, path: Any, *, close: bool = True, what: str = "armkit.plot.save") -> Any:
    """Save ``fig`` to ``path`` (.png, .svg, .pdf, .jpg; checked first) and, with ``close``
    (the default), close it if pyplot manages it (an armkit figure needs no closing).
    Returns the path written, a ``Path``."""
    checks.check_figure(fig, what if isinstance(what, str) else "armkit.plot.save")
    close = checks.check_flag(close, "close", what if isinstance(what, str) else "armkit.plot.save")
    p = checks.output_path(path, "picture", what)
    fig.savefig(p)
    if close:
        release(fig)
    return p


def release(fig: Any) -> None:
    """Close a figure pyplot manages. An :class:`ArmkitFigure` is tracked by nothing:
    the last reference dropped frees it, so there is nothing to close."""
    import sys

    manager = getattr(fig.canvas, "manager", None)
    if manager is not None and "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close(fig)
