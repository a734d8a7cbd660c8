"""``armkit.plot.arm``: pictures read back pixel by pixel and artist by artist.

Where the frames, links, ellipsoids and Jacobian arrows are drawn is checked against
numbers computed here independently of the drawing code: FK from ``armkit.fk_all``, the DH
table's own ``a`` and ``d``, velocities by central differences of FK, singular values by
NumPy, and pixels through the figure's own transforms.
"""

from __future__ import annotations

import gc
import re
import subprocess
import sys
import weakref
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # pyplot in these tests: no window, wherever they run

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
import armkit.plot as plot
from conftest import random_chain, random_transform
from pixels import (
    blue,
    dark,
    gid_artists,
    green,
    line_points,
    near,
    picture,
    pixel_of,
    purple,
    red,
    render,
)

Q_PUMA = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
Q_STANFORD = np.array([0.2, 0.9, 0.6, 0.3, 0.5, 0.1])
Q_PANDA = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, np.pi / 4])


def frame_names(fig) -> set[str]:
    """The frames the labels name: "{0, 1}" (frames at one point share a label) is {0} and
    {1}; "world, {0}" is world and {0}."""
    out = set()
    for t in gid_artists(fig, "frame-label"):
        text = t.get_text()
        if text.startswith("{") and text.endswith("}"):
            out |= {f"{{{x.strip()}}}" for x in text[1:-1].split(",")}
        else:
            out |= {x.strip() for x in text.split(",")}
    return out


def legend_texts(fig) -> list[str]:
    """The legend's entries (below the picture, in the figure)."""
    (legend,) = fig.legends
    return [t.get_text() for t in legend.get_texts()]


def fd_velocities(robot, q, h=1e-6):
    """Column i: the end effector's velocity when joint i alone moves at unit speed,
    by central differences of FK (the notes' "important fact")."""
    cols = []
    for i in range(robot.n):
        e = np.zeros(robot.n)
        e[i] = h
        cols.append((armkit.fk(robot, q + e)[:3, 3] - armkit.fk(robot, q - e)[:3, 3]) / (2 * h))
    return np.array(cols).T  # (3, n)


def test_import_armkit_does_not_load_matplotlib():
    code = (
        "import sys, armkit, armkit.plot; assert 'matplotlib' not in sys.modules; "
        "armkit.plot.output_path('a.png'); assert 'matplotlib' not in sys.modules; "
        "f = armkit.plot.arm; assert 'matplotlib' in sys.modules; print(f.__module__)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "armkit.plot.picture"


def test_a_puma_png_is_a_real_picture(tmp_path):
    robot = armkit.load("puma560")
    plot.arm(robot, Q_PUMA, out=tmp_path / "puma.png")
    img = picture(tmp_path / "puma.png").rgb
    assert img.shape == (480, 480, 3)
    ink = np.any(img < 200, axis=-1).mean()  # not background, panes or grid
    assert 0.01 < ink < 0.4, ink
    assert red(img).sum() > 40 and green(img).sum() > 40 and blue(img).sum() > 40  # triads
    assert dark(img).sum() > 300  # the links


@pytest.mark.parametrize("k", [0, 2, 3, 6])
def test_3d_triads_are_where_fk_puts_the_frames(k):
    """Frame {k}'s x, y and z axes end at o_k + L R[:, c], projected with the axes' own
    projection; the red, green and blue lines stop there."""
    robot = armkit.load("puma560")
    L = 0.1
    fig = plot.arm(robot, Q_PUMA, frames=[k], labels=False, title=False, axes_length=L)
    img = render(fig)
    ax = fig.axes[0]
    T = armkit.fk_all(robot, Q_PUMA)[k]
    o = pixel_of(ax, T[:3, 3], img.shape[0])
    checked = 0
    for c, mask in enumerate((red(img), green(img), blue(img))):
        tip = pixel_of(ax, T[:3, 3] + L * T[:3, c], img.shape[0])
        if np.hypot(*(tip - o)) < 8:  # this axis points (nearly) at the viewer
            continue
        beyond = pixel_of(ax, T[:3, 3] + 1.6 * L * T[:3, c], img.shape[0])
        assert near(mask, tip, 2.5), (k, c, tip)
        assert not near(mask, beyond, 2.0), (k, c, beyond)
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize("k", [0, 1, 3])
def test_2d_triads_and_axes_normal_to_the_picture(k):
    """planar-3r lies in the x-y plane: x and y axes end at o + L x, o + L y; every z
    axis points at the viewer (+z): a blue ring around the origin with a dot inside."""
    robot = armkit.load("planar-3r")
    q = np.array([0.4, 0.9, -0.7])
    L = 0.25
    fig = plot.arm(robot, q, frames=[k], labels=False, title=False, axes_length=L)
    img = render(fig)
    ax = fig.axes[0]
    T = armkit.fk_all(robot, q)[k]
    H = img.shape[0]
    for c, mask in enumerate((red(img), green(img))):
        assert near(mask, pixel_of(ax, T[:2, 3] + L * T[:2, c], H), 2.5)
        assert not near(mask, pixel_of(ax, T[:2, 3] + 1.6 * L * T[:2, c], H), 2.0)
    o = pixel_of(ax, T[:2, 3], H)
    b = blue(img)
    rows, cols = np.nonzero(b)
    d = np.hypot(cols + 0.5 - o[0], rows + 0.5 - o[1])
    assert np.sum((d > 3) & (d < 7)) > 10  # the ring
    assert np.sum(d < 2) >= 1  # the dot: toward the viewer


@pytest.mark.parametrize(
    "name, expected",
    [("planar-2r", "2d"), ("planar-3r", "2d"), ("puma560", "3d"), ("scara", "3d"),
     ("stanford", "3d"), ("cylindrical", "3d"), ("ur5", "3d"), ("panda", "3d")],
)  # fmt: skip
def test_planar_arms_are_drawn_in_2d_and_the_others_in_3d(name, expected):
    robot = armkit.load(name)
    fig = plot.arm(robot, robot.random_q(seed=2), labels=False)
    ax = fig.axes[0]
    assert ("3d" if ax.name == "3d" else "2d") == expected
    if expected == "2d":
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")


def test_a_planar_arm_in_another_plane_is_drawn_in_that_plane():
    base = np.eye(4)
    base[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # z_0 along -y: the arm moves in x-z
    robot = armkit.load("planar-2r").replace(base=base)
    q = np.array([0.3, 0.8])
    fig = plot.arm(robot, q)
    ax = fig.axes[0]
    assert ax.name != "3d" and (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "z (m)")
    link = gid_artists(fig, "link")[0]
    p_ee = armkit.fk(robot, q)[:3, 3]
    np.testing.assert_allclose(line_points(link)[-1], p_ee[[0, 2]], atol=1e-12)
    # a general chain whose parallel axes are tilted: 2D, in the plane normal to them
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    P1, P2 = np.eye(4), np.eye(4)
    P2[:3, 3] = [0.0, 0.0, 0.7]  # along z, perpendicular to the axes
    tilted = armkit.Robot.from_placements([P1, P2], axes=[axis, axis])
    plane = plot.plane_of(tilted)
    assert plane is not None and abs(abs(plane.normal @ axis) - 1) < 1e-12
    assert plot.arm(tilted, [0.2, 0.4]).axes[0].name != "3d"
    skew = armkit.Robot.from_placements([P1, P2], axes=[axis, [0, 0, 1.0]])
    assert plot.plane_of(skew) is None and plot.arm(skew, [0.2, 0.4]).axes[0].name == "3d"


def test_3d_pictures_have_equal_scales():
    fig = plot.arm(armkit.load("stanford"), Q_STANFORD)
    ax = fig.axes[0]
    spans = [np.ptp(lim) for lim in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-12)
    box = ax.get_box_aspect()
    np.testing.assert_allclose(box / box[0], 1.0, rtol=1e-12)


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda", "random-standard"])
def test_links_pass_through_the_frames_and_the_dh_corners(name):
    """The link line goes through every frame origin and, for a DH robot, the corner of
    each common normal: standard DH o_{i-1} + d_i z_{i-1} (d_i = q_i + d for a prismatic
    joint), modified DH o_{i-1} + a_{i-1} x_{i-1}, both from the table itself."""
    from conftest import make_robot

    robot = make_robot(name)
    q = {"puma560": Q_PUMA, "stanford": Q_STANFORD, "panda": Q_PANDA}.get(
        name, robot.random_q(seed=4)
    )
    fig = plot.arm(robot, q)
    P = line_points(gid_artists(fig, "link")[0])
    F = armkit.fk_all(robot, q)

    def on_path(p):
        return np.min(np.linalg.norm(P - p, axis=1)) < 1e-12

    for k in range(robot.n + 1):
        assert on_path(F[k, :3, 3]), k
    for i, lk in enumerate(robot.links):  # joint i+1, frame {i} before it
        o, x, z = F[i, :3, 3], F[i, :3, 0], F[i, :3, 2]
        if robot.convention == "standard":
            d = lk.d + (q[i] if lk.joint == "prismatic" else 0.0)
            assert on_path(o + d * z), i
        else:
            assert on_path(o + lk.a * x), i
    assert on_path(armkit.fk(robot, q)[:3, 3])  # and the tool point
    if name == "random-standard":  # base moved: the line starts at the world origin
        assert np.allclose(P[0], 0.0)
        assert {"world", "ee", "{0}", f"{{{robot.n}}}"} <= frame_names(fig)


def test_revolute_and_prismatic_joints_are_drawn_differently():
    robot = armkit.load("stanford")  # RRPRRR
    fig = plot.arm(robot, Q_STANFORD)
    F = armkit.fk_all(robot, Q_STANFORD)
    (rev,) = gid_artists(fig, "joint-revolute")
    (pri,) = gid_artists(fig, "joint-prismatic")
    assert rev.get_marker() == "o" and pri.get_marker() == "s"
    # standard DH: joint i turns about z_{i-1} through o_{i-1}; joint 3 slides q_3 along z_2
    np.testing.assert_allclose(line_points(rev), F[[0, 1, 3, 4, 5], :3, 3], atol=1e-12)
    np.testing.assert_allclose(
        line_points(pri), [F[2, :3, 3] + Q_STANFORD[2] * F[2, :3, 2]], atol=1e-12
    )
    assert gid_artists(fig, "axis-prismatic") and gid_artists(fig, "axis-revolute")


def test_the_tool_frame_and_end_effector_of_the_panda():
    robot = armkit.load("panda")  # a tool transform (the flange, d = 0.107 m)
    fig = plot.arm(robot, Q_PANDA)
    (ee,) = gid_artists(fig, "ee")
    p_ee = armkit.fk(robot, Q_PANDA)[:3, 3]
    np.testing.assert_allclose(line_points(ee), [p_ee], atol=1e-12)
    assert np.linalg.norm(p_ee - armkit.fk_all(robot, Q_PANDA)[-1, :3, 3]) > 0.1
    assert "ee" in frame_names(fig)


def test_the_velocity_ellipse_of_the_planar_arm_has_the_singular_values():
    robot = armkit.load("planar-2r")
    q = np.array([0.3, 0.9])
    s_drawn = 0.5  # m per m/s
    fig = plot.arm(robot, q, ellipsoid="velocity", velocity_scale=s_drawn, frames=False)
    U, s, _ = np.linalg.svd(fd_velocities(robot, q)[:2])  # J_v in the plane, by FK
    c = armkit.fk(robot, q)[:2, 3]
    axes = sorted(
        (line_points(a) for a in gid_artists(fig, "ellipsoid-axis")),
        key=lambda P: -np.linalg.norm(P[1] - P[0]),
    )
    assert len(axes) == 2
    for i, P in enumerate(axes):  # the semi-axes s_i u_i, drawn s_drawn m per m/s
        np.testing.assert_allclose(P.mean(axis=0), c, atol=1e-12)
        half = (P[1] - P[0]) / 2
        np.testing.assert_allclose(np.linalg.norm(half), s_drawn * s[i], rtol=1e-8)
        assert abs(abs(half @ U[:, i]) / np.linalg.norm(half) - 1) < 1e-8
    outline = next(a for a in gid_artists(fig, "ellipsoid") if hasattr(a, "get_xydata"))
    r = np.linalg.norm(line_points(outline) - c, axis=1)
    np.testing.assert_allclose([r.max(), r.min()], s_drawn * s, rtol=1e-8)
    img = render(fig)
    tip = pixel_of(fig.axes[0], c + s_drawn * s[0] * U[:, 0], img.shape[0])
    assert near(purple(img), tip, 2.0)
    assert "1 m/s drawn as 0.5 m" in legend_texts(fig)[0]


def test_the_velocity_ellipsoid_of_the_puma_has_the_singular_values():
    robot = armkit.load("puma560")
    fig = plot.arm(robot, Q_PUMA, ellipsoid="velocity")  # default: 0.5 m per m/s here
    s = np.linalg.svd(fd_velocities(robot, Q_PUMA), compute_uv=False)
    c = armkit.fk(robot, Q_PUMA)[:3, 3]
    lines = [line_points(a) for a in gid_artists(fig, "ellipsoid-axis")]
    halves = sorted((np.linalg.norm(P[1] - P[0]) / 2 for P in lines), reverse=True)
    np.testing.assert_allclose(halves, 0.5 * s, rtol=1e-7)
    for P in lines:
        np.testing.assert_allclose(P.mean(axis=0), c, atol=1e-12)
    assert "1 m/s drawn as 0.5 m" in legend_texts(fig)[0]
    assert gid_artists(fig, "ellipsoid")  # the surface


def test_the_force_ellipse_has_inverse_radii_and_is_unbounded_along_a_stretched_arm():
    robot = armkit.load("planar-2r")
    q = np.array([0.3, 0.9])
    scale = 0.2
    fig = plot.arm(robot, q, ellipsoid="force", force_scale=scale)
    s = np.linalg.svd(fd_velocities(robot, q)[:2], compute_uv=False)
    lines = gid_artists(fig, "ellipsoid-axis")
    halves = sorted(np.linalg.norm(np.diff(line_points(a), axis=0)) / 2 for a in lines)[::-1]
    np.testing.assert_allclose(halves, scale / s[::-1], rtol=1e-8)
    assert not gid_artists(fig, "ellipsoid-axis-unbounded")
    q_stretched = np.array([0.4, 0.0])  # singular: any force along the arm is held
    fig = plot.arm(robot, q_stretched, ellipsoid="force", force_scale=scale)
    (unbounded,) = gid_artists(fig, "ellipsoid-axis-unbounded")
    d = np.diff(line_points(unbounded), axis=0)[0]
    assert abs(abs(d @ [np.cos(0.4), np.sin(0.4)]) / np.linalg.norm(d) - 1) < 1e-12
    assert unbounded.get_linestyle() == "--"
    assert len(gid_artists(fig, "ellipsoid-axis")) == 1
    # there the velocity ellipse collapses to a segment: one axis (across the arm) drawn
    fig = plot.arm(robot, q_stretched, ellipsoid="velocity", velocity_scale=scale)
    (axis,) = gid_artists(fig, "ellipsoid-axis")
    d = np.diff(line_points(axis), axis=0)[0]
    assert abs(d @ [np.cos(0.4), np.sin(0.4)]) < 1e-12


@pytest.mark.parametrize("name, q", [("stanford", Q_STANFORD), ("planar-3r", [0.4, 0.9, -0.7])])
def test_jacobian_arrows_are_the_velocities_of_joints_moving_alone(name, q):
    robot = armkit.load(name)
    q = np.asarray(q)
    scale = 0.3
    fig = plot.arm(robot, q, jacobian_columns=True, velocity_scale=scale)
    arrows = gid_artists(fig, "jacobian-column")
    assert len(arrows) == robot.n
    V = fd_velocities(robot, q)
    p = armkit.fk(robot, q)[:3, 3]
    planar = fig.axes[0].name != "3d"
    for i, a in enumerate(arrows):
        P = line_points(a)
        want = np.stack([p, p + scale * V[:, i]])
        np.testing.assert_allclose(P[:2], want[:, :2] if planar else want, atol=1e-8)
    if name == "stanford":  # the prismatic column is the unit axis z_2
        assert abs(np.linalg.norm(V[:, 2]) - 1) < 1e-8
    labels = [t.get_text() for t in gid_artists(fig, "jacobian-label")]
    moving = [f"J{i + 1}" for i in range(robot.n) if np.linalg.norm(V[:, i]) > 1e-9]
    still = [f"J{i + 1}" for i in range(robot.n) if np.linalg.norm(V[:, i]) <= 1e-9]
    assert labels == moving + ([", ".join(still) + " = 0"] if still else [])
    assert (name == "stanford") == (still == ["J6"])  # the last joint turns about the point


def test_jacobian_arrows_of_a_point_on_a_link():
    robot = armkit.load("puma560")
    point = np.array([0.1, 0.0, 0.05])
    fig = plot.arm(robot, Q_PUMA, jacobian_columns=True, link=2, point=point, velocity_scale=1)
    T2 = armkit.fk_all(robot, Q_PUMA)[2]
    p = T2[:3, :3] @ point + T2[:3, 3]
    (star,) = gid_artists(fig, "point")
    np.testing.assert_allclose(line_points(star), [p], atol=1e-12)
    J = armkit.jacobian(robot, Q_PUMA, link=2, point=point)
    arrows = [line_points(a) for a in gid_artists(fig, "jacobian-column")]
    for i, P in enumerate(arrows):
        np.testing.assert_allclose(P[1] - P[0], J[:3, i], atol=1e-12)
    assert all(np.allclose(P[1], P[0]) for P in arrows[2:])  # joints beyond link 2


def test_drawing_into_your_own_axes_and_closing_pyplot_figures(tmp_path):
    robot = armkit.load("puma560")
    fig, ax = plt.subplots()
    with pytest.raises(armkit.InputError, match="needs a 3D axes"):
        plot.arm(robot, Q_PUMA, ax=ax)
    ax3 = fig.add_subplot(122, projection="3d")
    assert plot.arm(robot, Q_PUMA, ax=ax3) is fig
    assert gid_artists(fig, "link")
    assert plt.get_fignums() == [fig.number]
    plot.save(fig, tmp_path / "mine.pdf")
    assert (tmp_path / "mine.pdf").read_bytes()[:5] == b"%PDF-"
    assert plt.get_fignums() == []  # saved and closed


def test_no_figure_survives_a_loop_of_200_drawings(tmp_path):
    robot = armkit.load("planar-2r")
    refs = []
    for i in range(200):
        fig = plot.arm(robot, [0.01 * i, 0.5], frames=False, labels=False, title=False,
                       size=(64, 64), dpi=32)  # fmt: skip
        plot.save(fig, tmp_path / "loop.png")
        refs.append(weakref.ref(fig))
        del fig
    gc.collect()
    assert sum(r() is not None for r in refs) == 0
    assert plt.get_fignums() == []  # pyplot never saw them
    assert picture(tmp_path / "loop.png").size == (64, 64)


def test_figures_show_inline_and_write_svg_with_named_parts(tmp_path):
    robot = armkit.load("planar-2r")
    fig = plot.arm(robot, [0.3, 0.9], ellipsoid="velocity", out=tmp_path / "a.svg")
    png = fig._repr_png_()  # what a notebook shows
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    svg = (tmp_path / "a.svg").read_text()
    for gid in ("link", "frames", "joint-revolute", "ellipsoid-axis", "base", "ee"):
        assert f'id="{gid}' in svg, gid
    assert matplotlib.get_backend()  # nothing chose a backend for us...
    assert plt.get_fignums() == []  # ...nor registered the figure with pyplot


def test_a_random_modified_chain_with_prismatic_joints_draws():
    robot = random_chain(5, n=5, convention="modified")
    q = robot.random_q(seed=1)
    fig = plot.arm(robot, q, ellipsoid="force", jacobian_columns=True)
    img = render(fig)
    assert dark(img).sum() > 100
    assert len(gid_artists(fig, "jacobian-column")) == robot.n


def any_chain(seed: int, n: int, convention: str) -> armkit.Robot:
    if convention != "general":
        return random_chain(seed, n=n, convention=convention, inertia=False)
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    return armkit.Robot.from_placements(
        [random_transform(rng) for _ in range(n)], axes=axes,
        joints="".join(rng.choice(["R", "P"], n)), base=random_transform(rng),
        tool=random_transform(rng),
    )  # fmt: skip


@settings(max_examples=12)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(1, 7),
    convention=st.sampled_from(["standard", "modified", "general"]),
)
def test_any_chain_is_drawn_through_its_frames_with_its_columns(seed, n, convention):
    robot = any_chain(seed, n, convention)
    q = robot.random_q(seed=seed)
    fig = plot.arm(robot, q, ellipsoid="force", jacobian_columns=True, velocity_scale=0.4)
    three_d = fig.axes[0].name == "3d"
    F = armkit.fk_all(robot, q)
    plane = None if three_d else plot.plane_of(robot)

    def drawn(p):  # a world point where the picture has it
        return p if three_d else plane.project(p)

    P = line_points(gid_artists(fig, "link")[0])
    for k in range(robot.n + 1):
        assert np.min(np.linalg.norm(P - drawn(F[k, :3, 3]), axis=1)) < 1e-9
    p_ee = armkit.fk(robot, q)[:3, 3]
    V = fd_velocities(robot, q)
    arrows = gid_artists(fig, "jacobian-column")
    assert len(arrows) == robot.n
    for i, a in enumerate(arrows):
        P = line_points(a)
        np.testing.assert_allclose(P[1] - P[0], 0.4 * drawn(V[:, i]), atol=1e-6)
    np.testing.assert_allclose(line_points(gid_artists(fig, "ee")[0])[0], drawn(p_ee), atol=1e-12)


# ------------------------------------------ issue 21, item 8: pictures for a lab report
def screen_points(ax, P):
    """World points (m, 3) (or in-plane (m, 2)) -> pixels, as the axes draws them."""
    P = np.asarray(P, dtype=float)
    if getattr(ax, "name", "") == "3d":
        from mpl_toolkits.mplot3d import proj3d

        x, y, _ = proj3d.proj_transform(P[:, 0], P[:, 1], P[:, 2], ax.get_proj())
        P = np.column_stack([x, y])
    return ax.transData.transform(P[:, :2])


def marker_discs(fig):
    """(centre, radius) in pixels of every joint, base and end-effector marker."""
    ax = fig.axes[0]
    out = []
    for gid in ("joint-revolute", "joint-prismatic", "ee", "base"):
        for line in gid_artists(fig, gid):
            if not hasattr(line, "get_marker") or line.get_marker() in (None, "None", ""):
                continue
            data = (
                np.array(line.get_data_3d()).T
                if hasattr(line, "get_data_3d")
                else line.get_xydata()
            )
            r = (line.get_markersize() / 2 + line.get_markeredgewidth()) * fig.dpi / 72
            out += [(c, r * (1.42 if line.get_marker() in ("s", "D") else 1.0))
                    for c in screen_points(ax, data)]  # fmt: skip
    return out


def text_box(t, renderer):
    """A label's box in pixels as drawn (a 3D label's position is projected when drawn)."""
    ax = t.axes
    if getattr(ax, "name", "") != "3d":
        return t.get_window_extent(renderer)
    from mpl_toolkits.mplot3d import proj3d

    x, y, z = t.get_position_3d()
    x2, y2, _ = proj3d.proj_transform(x, y, z, ax.get_proj())
    t.set_position((x2, y2))
    try:
        return t.get_window_extent(renderer)
    finally:
        t.set_position_3d((x, y, z))


def overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def disc_hits_box(c, r, box) -> bool:
    nearest = np.clip(c, [box.x0, box.y0], [box.x1, box.y1])
    return float(np.linalg.norm(nearest - c)) < r


EXAMPLE_PICTURES = [  # the pictures of examples/pictures.py, and the force one
    ("planar-2r", [0.3, 1.2], dict(ellipsoid="velocity", jacobian_columns=True)),
    ("planar-2r", [0.3, 1.2], dict(ellipsoid="force", jacobian_columns=True)),
    ("planar-2r", [0.3, 0.0], dict(ellipsoid="velocity")),
    ("puma560", list(Q_PUMA), dict(ellipsoid="velocity")),
    ("stanford", list(Q_STANFORD), dict(jacobian_columns=True)),
]


@pytest.mark.parametrize("name, q, kw", EXAMPLE_PICTURES)
def test_labels_are_legible_apart_and_clear_of_the_markers(name, q, kw):
    """Labels of 9 pt or more; no two overlap, none covers a joint, base or hand marker,
    none leaves the figure (the frame labels were 7 pt, under the joint markers and on top
    of each other in 3D; the column labels on the arrowheads)."""
    fig = plot.arm(armkit.load(name), q, **kw)
    render(fig)
    renderer = fig.canvas.get_renderer()
    texts = gid_artists(fig, "frame-label") + gid_artists(fig, "jacobian-label")
    assert texts and all(t.get_fontsize() >= 9 for t in texts)
    (legend,) = fig.legends
    assert all(t.get_fontsize() >= 9 for t in legend.get_texts())
    boxes = [text_box(t, renderer) for t in texts]
    width, height = fig.get_figwidth() * fig.dpi, fig.get_figheight() * fig.dpi
    for i, (t, box) in enumerate(zip(texts, boxes, strict=True)):
        assert 0 <= box.x0 and box.x1 <= width and 0 <= box.y0 and box.y1 <= height, t.get_text()
        for other, b in zip(texts[i + 1 :], boxes[i + 1 :], strict=True):
            assert not overlaps(box, b), (t.get_text(), other.get_text())
        for c, r in marker_discs(fig):
            assert not disc_hits_box(c, r, box), (t.get_text(), c)
        assert not overlaps(box, legend.get_window_extent(renderer)), t.get_text()


def test_frames_at_one_point_share_a_label():
    fig = plot.arm(armkit.load("puma560"), Q_PUMA)
    texts = sorted(t.get_text() for t in gid_artists(fig, "frame-label"))
    assert "{0, 1}" in texts and "{4, 5, 6}" in texts  # the shoulder and the wrist centre
    assert frame_names(fig) == {f"{{{k}}}" for k in range(7)}


def test_ellipsoids_are_scaled_to_the_arm_with_the_scale_and_w_in_the_legend():
    """The velocity ellipse of the planar arm was drawn 1 m per m/s, 3.7 m long beside a
    2 m arm: its largest semi-axis is now 16-40% of the arm's length, at a round scale the
    legend states, with the manipulability w; the legend says which colour is which axis."""
    robot = armkit.load("planar-2r")
    for q in ([0.3, 1.2], [0.3, 0.6], [1.0, 2.5]):
        fig = plot.arm(robot, q, ellipsoid="velocity")
        texts = legend_texts(fig)
        scale = float(re.search(r"1 m/s drawn as ([0-9.e-]+) m", texts[0]).group(1))
        s = np.linalg.svd(fd_velocities(robot, np.array(q))[:2], compute_uv=False)
        length = 2.0  # the two unit links
        assert 0.16 * length <= scale * s[0] <= 0.4 * length
        assert scale in (0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
        halves = [np.linalg.norm(np.ptp(line_points(a), axis=0)) / 2
                  for a in gid_artists(fig, "ellipsoid-axis")]  # fmt: skip
        assert max(halves) == pytest.approx(scale * s[0], rel=1e-9)
        w = abs(np.sin(q[1]))  # Spong's arm, l1 = l2 = 1: w = |det J| = |sin q2|
        assert f"$w$ = {w:.3g}" in texts[0] and "manipulability" in texts[0]
        assert texts[-1] == "frame axes x, y, z"
    singular = legend_texts(plot.arm(robot, [0.3, 0.0], ellipsoid="velocity"))[0]
    assert "$w$ = 0 (singular)" in singular
    docs = (Path(__file__).parent.parent / "docs" / "pictures.md").read_text()
    assert "manipulability ellipsoid" in docs


def test_energy_is_drawn_from_e0_and_a_passive_run_has_no_tau_panel():
    robot = armkit.load("planar-2r")
    tr = armkit.simulate(robot, [1.0, 0.5], duration=0.3, progress=False)  # tau = 0
    fig = plot.timeseries(tr)
    assert [ax.get_ylabel() for ax in fig.axes][-1] == "K + P - E0 (J)" and len(fig.axes) == 3
    assert not gid_artists(fig, "tau")  # a flat panel of zeros: left out, and said
    assert "tau = 0 throughout: not drawn" in fig.texts[-1].get_text()
    (energy,) = gid_artists(fig, "energy")
    np.testing.assert_array_equal(line_points(energy)[:, 1], tr.energy - tr.energy[0])
    (e0,) = gid_artists(fig, "energy-E0")
    assert f"{tr.energy[0]:.6g} J" in e0.get_text()
    assert len(plot.timeseries(tr, fields=("q", "tau")).axes) == 2  # asked for: drawn
