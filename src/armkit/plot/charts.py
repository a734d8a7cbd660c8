"""Charts: a motion over time, the workspace by manipulability, singularities along a path.

- :func:`timeseries` -- q, qd, tau and energy (or any fields) of anything with ``.t``:
  what ``Trajectory.plot()`` draws; a ``Motion`` gives q and qdot (and its error and
  condition when asked).
- :func:`workspace` -- the points a robot reaches (random configurations within its joint
  limits), coloured by the manipulability of the position rows ``w = sqrt(det(J_v
  J_v^T))`` (in its plane for a planar arm): where w is small, the arm is near singular.
- :func:`singularities` -- the singular values of J along a joint path, the smallest in
  bold, the condition number below, and the nearest singularity
  (:func:`armkit.nearest_singularity`, refined between samples) marked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, brief
from ..kinematics import jacobian
from ..model import Robot
from ..singularity import condition_number, manipulability, nearest_singularity, singular_values
from . import checks
from .artists import ArmArtists, new_figure
from .density import workspace_map
from .geometry import Array, scene
from .picture import choose_plane, make_view, point_world

JOINT_COLORS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)

#: Known fields of a motion: (symbol, unit of a revolute joint, unit of a prismatic joint,
#: per joint). Units of a field not per joint stand alone.
FIELDS = {
    "q": ("q", "rad", "m", True),
    "qd": (r"\dot q", "rad/s", "m/s", True),
    "qdot": (r"\dot q", "rad/s", "m/s", True),
    "qdd": (r"\ddot q", "rad/s²", "m/s²", True),
    "tau": (r"\tau", "N m", "N", True),
    "energy": ("K + P - E0", "J", "J", False),
    "error": ("task error |e|", "m, rad", "m, rad", False),
    "condition": ("condition of J", "", "", False),
}
DEFAULT_FIELDS = ("q", "qd", "qdot", "tau", "energy")


# ----------------------------------------------------------------------------- time series
def timeseries(
    trajectory: Any,
    *,
    fields: Any = None,
    robot: Robot | None = None,
    title: str | None = None,
    size: tuple[int, int] | None = None,
    dpi: float = 100,
    out: Any = None,
) -> Any:
    """Each field of ``trajectory`` against its time ``.t``, one panel per field.

    Args:
        trajectory: an object with ``.t (k,)`` and fields ``(k,)`` or ``(k, n)``, or a
            batch (``(B, k)``, ``(B, k, n)``; each member drawn, lighter). A
            ``Trajectory`` (``q, qd, tau, energy``) or a ``Motion`` (``q, qdot``).
        fields: names of the fields to draw (default: those of ``q, qd, qdot, tau,
            energy`` it has). Known names get symbols and units (``q`` in rad or m).
        robot: for the units of mixed joints (default ``trajectory.robot``, if any).
        title, size (pixels, default 640 x 200 per panel), dpi, out: as in
            :func:`armkit.plot.arm`.

    Returns:
        The Figure. Joint j has the same colour in every panel; a condition number is
        drawn on a log scale. Every line's gid is ``"<field>"``.
    """
    what = "armkit.plot.timeseries"
    if not hasattr(trajectory, "t"):
        raise InputError(
            f"{what}: expected a trajectory with .t (times, s); got {type(trajectory).__name__}"
        )
    t = checks.float_array(trajectory.t, "t", what)
    if t.ndim != 1 or t.size < 1:
        raise InputError(f"{what}: t must have shape (k,); got {t.shape}")
    checks.check_finite(t, "t", what)
    names = _field_names(trajectory, fields, what)
    data = {}
    for name in names:
        if not isinstance(name, str) or getattr(trajectory, name, None) is None:
            raise InputError(
                f"{what}: the {type(trajectory).__name__} has no field {name!r} to draw"
            )
        arr = checks.float_array(getattr(trajectory, name), name, what)
        data[name] = _as_series(arr, t.size, name, what)
    notes, E0 = _prepare(data, names, fields is None)
    robot = robot if robot is not None else getattr(trajectory, "robot", None)
    size = checks.check_size(size or (640, 60 + 190 * len(names)), what)
    checks.check_positive(dpi, "dpi", what, allow_none=False, maximum=1000)
    checks.check_text(title, "title", what)
    path = None if out is None else checks.output_path(out, "picture", what)

    fig = new_figure(size, dpi)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    legends = False
    for ax, name in zip(axes, names, strict=True):
        legends |= _panel(ax, name, t, data[name], robot, E0)
    axes[-1].set_xlabel("t (s)", fontsize=9)
    head = title or _title(trajectory, robot, names)
    fig.suptitle(head + (f" ({'; '.join(notes)}: not drawn)" if notes and not title else ""),
                 fontsize=10)  # fmt: skip
    right = 1 - 70 / size[0] if legends else 0.97  # room for the legends beside the panels
    fig.subplots_adjust(
        left=0.11, right=right, top=1 - 40 / size[1], bottom=45 / size[1], hspace=0.15
    )
    if path is not None:
        fig.savefig(path)
    return fig


def _field_names(trajectory: Any, fields: Any, what: str) -> list[str]:
    """The names of the fields to draw: ``fields`` checked, or those of the defaults the
    trajectory has (``qd`` rather than ``qdot`` when it has both)."""
    if fields is None:
        names = [f for f in DEFAULT_FIELDS if getattr(trajectory, f, None) is not None]
        if "qd" in names and "qdot" in names:
            names.remove("qdot")
    elif isinstance(fields, str):
        names = [fields]
    elif not isinstance(fields, (list, tuple)) or not all(isinstance(f, str) for f in fields):
        raise InputError(f"{what}: fields must be a field's name or a list of names (such as "
                         f"['q', 'qd']); got {brief(fields, 60)}")  # fmt: skip
    else:
        names = list(fields)
    if not names:
        raise InputError(f"{what}: nothing to draw: no field q, qd, tau or energy; pass fields=")
    return names


def _panel(ax: Any, name: str, t: Array, Y: Array, robot: Any, E0: Any) -> bool:
    """One field's panel: each member's curve per joint (``Y`` is ``(B, k, c)``), its label,
    E0 beside the energy; returns whether it has a legend."""
    per_joint = Y.shape[-1] > 1
    # a Motion's qdot is the rate applied after each sample (its last row is 0, not a
    # rate): drawn as steps, without the last
    steps = name == "qdot" and Y.shape[1] > 1
    tt, Y = (t[:-1], Y[:, :-1]) if steps else (t, Y)
    for b in range(Y.shape[0]):
        for j in range(Y.shape[-1]):
            color = JOINT_COLORS[j % len(JOINT_COLORS)] if per_joint else "#333333"
            label = f"${_symbol(name)}_{{{j + 1}}}$" if per_joint and b == 0 else None
            ax.plot(
                tt,
                Y[b, :, j],
                color=color,
                lw=1.3,
                alpha=1.0 if b == 0 else 0.45,
                label=label,
                gid=name,
                drawstyle="steps-post" if steps else "default",
            )
    ax.set_ylabel(_label(name, robot), fontsize=9)
    if name == "energy" and E0 is not None:
        e0 = ", ".join(f"{x:.6g}" for x in E0[:3, 0, 0]) + (" ..." if E0.shape[0] > 3 else "")
        # above the panel's frame: inside it, it covered the curve's start
        ax.text(0.0, 1.02, f"E0 = K + P at t = {t[0]:g} s: {e0} J", transform=ax.transAxes,
                fontsize=9, va="bottom", ha="left", gid="energy-E0")  # fmt: skip
    if name == "condition":
        ax.set_yscale("log")
    ax.grid(True, color="#e6e6e6", lw=0.6)
    ax.tick_params(labelsize=9)
    if per_joint and Y.shape[-1] <= 10:  # beside the panel: it covers no curve
        ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0,
                  frameon=False, handlelength=1.5)  # fmt: skip
        return True
    return False


def _prepare(data: dict, names: list[str], default: bool) -> tuple[list[str], Any]:
    """Leave out a tau panel that is 0 throughout (a passive run: a flat panel of zeros
    says less than a word) among the default fields, and draw the energy as ``E - E0``
    (a drift of 1e-9 J shows beside 18.5 J). Returns the notes for the title and E0
    ``(B, 1, 1)``, or None."""
    notes = []
    if default and "tau" in data and not np.any(data["tau"]) and len(data) > 1:
        del data["tau"]
        names.remove("tau")
        notes.append("tau = 0 throughout")
    E0 = None
    if "energy" in data:
        E0 = data["energy"][:, :1, :].copy()
        data["energy"] = data["energy"] - E0
    return notes, E0


def _as_series(arr: Array, k: int, name: str, what: str) -> Array:
    """A field as ``(B, k, c)``: ``(k,)``, ``(k, n)``, ``(B, k)`` or ``(B, k, n)``."""
    if arr.ndim == 1 and arr.shape[0] == k:
        out = arr[None, :, None]
    elif arr.ndim == 2 and arr.shape[0] == k:
        out = arr[None]
    elif arr.ndim == 2 and arr.shape[1] == k:
        out = arr[:, :, None]
    elif arr.ndim == 3 and arr.shape[1] == k:
        out = arr
    else:
        raise InputError(
            f"{what}: {name} must have shape (k,), (k, n), (B, k) or (B, k, n) with k = "
            f"{k} samples (the length of t); got {arr.shape}"
        )
    checks.check_finite(out, name, what)
    return out


def _symbol(name: str) -> str:
    """A field's symbol in mathtext (``\\dot q``), or its name."""
    return FIELDS[name][0] if name in FIELDS and FIELDS[name][3] else rf"\mathrm{{{name}}}"


def _label(name: str, robot: Any) -> str:
    if name not in FIELDS:
        return name
    _, rev, pri, per_joint = FIELDS[name]
    symbol = f"${_symbol(name)}$" if per_joint else FIELDS[name][0]
    if not per_joint:
        return f"{symbol} ({rev})" if rev else symbol
    kinds = set(robot.joint_types) if isinstance(robot, Robot) else {"revolute"}
    units = [u for k, u in (("revolute", rev), ("prismatic", pri)) if k in kinds]
    if not isinstance(robot, Robot):
        units = [f"{rev} or {pri}"]
    return f"{symbol} ({', '.join(units)})"


def _title(trajectory: Any, robot: Any, names: list[str]) -> str:
    name = robot.name if isinstance(robot, Robot) else type(trajectory).__name__
    return f"{name}: {', '.join(names)} over time"


# ----------------------------------------------------------------------------- workspace
def workspace(
    robot: Robot,
    samples: int = 3000,
    *,
    seed: Any = 0,
    q: Any = None,
    link: int | str | None = None,
    point: Any = None,
    ax: Any = None,
    view: str = "auto",
    cmap: str = "viridis",
    title: str | bool | None = None,
    size: tuple[int, int] = (520, 480),
    dpi: float = 100,
    out: Any = None,
) -> Any:
    """The reachable points of the end effector (or ``point`` of ``link``) at ``samples``
    random configurations within the joint limits (``robot.random_q(samples, seed)``),
    coloured by the manipulability of the position rows of J at each; ``q`` also draws the
    arm there. 2D in its plane for a planar arm (manipulability of the in-plane rows).

    Returns the Figure; the scatter's gid is ``"workspace"``, its colours the
    manipulability values (``scatter.get_array()``), in the order of the samples.
    """
    if isinstance(robot, (str, Path)):  # a sample's Zarr store (armkit sample): its map
        return workspace_map(robot, cmap=cmap, dpi=dpi, out=out)
    what = "armkit.plot.workspace"
    checks.check_robot(robot, what)
    samples = checks.check_count(samples, "samples", what, 1, 1_000_000)
    checks.check_choice(view, "view", checks.VIEWS, what)
    checks.check_positive(dpi, "dpi", what, allow_none=False, maximum=1000)
    checks.check_colormap(cmap, what)
    if not isinstance(title, bool):
        checks.check_text(title, "title", what)
    size = checks.check_size(size, what)
    q_arm = None if q is None else checks.check_q(robot, q, what)
    path = None if out is None else checks.output_path(out, "picture", what)
    Q = robot.random_q(samples, seed=seed)
    J_v = jacobian(robot, Q, link=link, point=point)[:, :3, :]  # (S, 3, n); checks link, point
    plane = choose_plane(robot, Q, view, ax, what)
    sc = scene(robot, Q)
    P = (
        np.stack([point_world(robot, sc.at(i), link, point) for i in range(samples)])
        if (link is not None or point is not None)
        else sc.ee[:, :3, 3]
    )
    if plane is not None:
        w = manipulability(plane.basis @ J_v)  # (S,): the in-plane rows
        wlabel = r"manipulability $w$ of the in-plane rows of $J_v$"
    else:
        w = manipulability(robot, Q, rows="position", link=link, point=point)
        wlabel = r"manipulability $w = \sqrt{\det(J_v J_v^T)}$"

    fig, v = make_view(ax, plane, size, dpi)
    dots = _scatter(v, plane, P, w, cmap)
    pts = [P]
    if q_arm is not None:
        sq = scene(robot, q_arm)
        drawn = ArmArtists(
            v, robot, sq, frames=[0], extras=False, length=0.08 * sq.size(), labels=False
        )
        pts.append(drawn.points(sq))
    v.set_limits(np.concatenate(pts), margin=0.04 * float(np.ptp(P, axis=0).max() + 1e-3))
    bar = fig.colorbar(dots, ax=v.ax, shrink=0.75, pad=0.02 if plane is not None else 0.08)
    bar.set_label(wlabel, fontsize=9)
    bar.ax.tick_params(labelsize=8)
    if title is not False:
        where = "the end effector" if link is None and point is None else "the point"
        v.ax.set_title(title or f"{robot.name}: {samples} positions of {where}", fontsize=10)
    if path is not None:
        fig.savefig(path)
    return fig


def _scatter(v: Any, plane: Any, P: Array, w: Array, cmap: str) -> Any:
    """The points ``P`` coloured by ``w``: in the plane (2D), or in space."""
    if plane is not None:
        u = plane.project(P)
        return v.ax.scatter(
            u[:, 0], u[:, 1], c=w, s=5, cmap=cmap, linewidths=0, zorder=1, gid="workspace"
        )
    return v.ax.scatter(
        P[:, 0],
        P[:, 1],
        P[:, 2],
        c=w,
        s=3,
        cmap=cmap,
        linewidths=0,
        depthshade=False,
        zorder=1,
        gid="workspace",
    )


# ----------------------------------------------------------------------------- singularities
def singularities(
    robot: Robot,
    path: Any,
    *,
    t: Any = None,
    rows: Any = None,
    link: int | str | None = None,
    point: Any = None,
    title: str | None = None,
    size: tuple[int, int] = (640, 480),
    dpi: float = 100,
    out: Any = None,
) -> Any:
    """The singular values of J (rows as in :func:`armkit.singularity`) along a joint
    path, the smallest one bold, the condition number below (log scale), and the nearest
    singularity marked.

    Args:
        robot: the arm.
        path: configurations ``(N, n)``, or an object with ``.q`` (and ``.t``), such as a
            ``Motion``.
        t: a value per configuration for the horizontal axis (default ``path.t``, else
            the sample index).
        rows, link, point: which Jacobian, as in :func:`armkit.singular_values`.
        title, size, dpi, out: as in :func:`armkit.plot.arm`.

    Returns:
        The Figure; lines with gid ``"sigma-min"`` (its data: ``(t, sigma_min)``),
        ``"sigma"`` (the others), ``"condition"``, and the marker ``"nearest"`` at the
        refined minimum of :func:`armkit.nearest_singularity`.
    """
    what = "armkit.plot.singularities"
    checks.check_robot(robot, what)
    Q, x, xlabel = _path_and_axis(robot, path, t, what)
    size = checks.check_size(size, what)
    checks.check_positive(dpi, "dpi", what, allow_none=False, maximum=1000)
    checks.check_text(title, "title", what)
    out_path = None if out is None else checks.output_path(out, "picture", what)
    s = singular_values(robot, Q, rows=rows, link=link, point=point)  # (N, k)
    cond = condition_number(robot, Q, rows=rows, link=link, point=point)  # (N,)
    scan = nearest_singularity(robot, Q, rows=rows, link=link, point=point)
    x_star = float(np.interp(scan.t, np.arange(Q.shape[0]), x))

    fig = new_figure(size, dpi)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for i in range(s.shape[1] - 1):
        top.plot(
            x,
            s[:, i],
            color="#9a9a9a",
            lw=1.0,
            gid="sigma",
            label="other singular values" if i == 0 else None,
        )
    top.plot(x, s[:, -1], color="#c51b7d", lw=2.0, gid="sigma-min", label="σ_min")
    rep = scan.report
    top.plot(
        [x_star],
        [scan.sigma],
        ls="none",
        marker="*",
        ms=12,
        color="#111111",
        gid="nearest",
        label=f"nearest singularity: σ_min = {scan.sigma:.3g}, rank "
        f"{rep.rank} of {len(rep.singular_values)}",
    )
    top.set_ylabel("singular values of J", fontsize=9)
    top.set_ylim(bottom=0)
    top.legend(fontsize=9, loc="best", framealpha=0.8)
    bottom.semilogy(x, cond, color="#333333", lw=1.4, gid="condition")
    bottom.axvline(x_star, color="#111111", lw=0.8, ls=":")
    bottom.set_ylabel("condition σ_max/σ_min", fontsize=9)
    bottom.set_xlabel(xlabel, fontsize=9)
    for ax in (top, bottom):
        ax.grid(True, color="#e6e6e6", lw=0.6)
        ax.tick_params(labelsize=8)
    fig.suptitle(title or f"{robot.name}: how close to singular along the path", fontsize=10)
    fig.subplots_adjust(left=0.12, right=0.97, top=0.92, bottom=0.1, hspace=0.08)
    if out_path is not None:
        fig.savefig(out_path)
    return fig


def _path_and_axis(robot: Robot, path: Any, t: Any, what: str) -> tuple[Array, Array, str]:
    """The configurations of ``path`` ``(N, n)``, checked, and the horizontal axis: its
    values (``t``, ``path.t`` or the sample index) and label."""
    if t is None and hasattr(path, "q"):
        t = getattr(path, "t", None)
    Q = checks.float_array(path.q if hasattr(path, "q") else path, "path", what)
    if Q.ndim != 2 or Q.shape[1] != robot.n or Q.shape[0] < 2:
        raise InputError(
            f"{what}: path must be configurations of shape (N, {robot.n}) with N >= 2 "
            f"for {robot.name!r}; got shape {Q.shape}"
        )
    checks.check_finite(Q, "path", what)
    if t is None:
        return Q, np.arange(Q.shape[0], dtype=float), "path sample"
    x = checks.float_array(t, "t", what)
    if x.shape != (Q.shape[0],):
        raise InputError(
            f"{what}: t must have shape ({Q.shape[0]},), one value per configuration; got {x.shape}"
        )
    checks.check_finite(x, "t", what)
    return Q, x, "t (s)"
