"""The view in a real browser: Debian's headless Chromium, driven by playwright, draws the
page with WebGL through SwiftShader.

The page connects and its scene holds a node per link and frame; a joint slider moved on
the page moves ``viewer.q`` and puts the end-effector frame where ``armkit.fk`` says; the
numbers on the page are armkit's; a screenshot shows the arm where its links project; a
URDF's meshes are drawn; what the page sends is checked; the end-effector handle solves IK.

Needs Debian's Chromium (``make test`` installs it where it can, as root with apt-get) and
the ``playwright`` package (the ``dev`` extra); never a browser of playwright's own. With
neither, these tests FAIL and say what to install. ``ARMKIT_VIEW_SCREENSHOT=FILE.png``
also saves the screenshot of the README.
"""

from __future__ import annotations

import io
import math
import os
import re
import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import armkit
from armkit.viewer import ViewerWarning

pytestmark = pytest.mark.xdist_group("browser")  # one browser for the module

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",  # WebGL in software (no GPU here)
    "--disable-background-networking",  # else its connections out are refused, many at a time
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]
WIDTH, HEIGHT = 1000, 640
DATA = Path(__file__).parent / "data" / "urdf"
Q = np.array([0.3, -0.6, 0.5, 0.2, 0.5, -0.4])  # within the PUMA's limits


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the browser test needs playwright: pip install -e '.[dev]' (make test does)")
    path = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    if path is None:
        pytest.fail(
            "the browser test needs Debian's Chromium: apt-get install -y chromium "
            "(make test does, as root)"
        )
    with sync_playwright() as p:
        # a fresh profile of its own (playwright makes a new empty --user-data-dir)
        b = p.chromium.launch(executable_path=path, args=FLAGS)
        yield b
        b.close()


def open_page(browser, viewer):
    page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
    page.goto(viewer.url)
    page.wait_for_function(
        "() => window.__viserMutable"
        " && window.__viserMutable.nodeRefFromName['/armkit/links/0/frame']"
        " && document.querySelector('[data-armkit=\"sigma_min\"]')",  # the scene, then the panel
        timeout=120_000,
        polling=100,
    )
    note = page.get_by_text("Software WebGL rendering detected")  # viser's toast: away
    try:
        note.wait_for(timeout=5_000)
        page.locator(".mantine-Notification-closeButton").first.click()
    except Exception:  # no toast: nothing to close
        pass
    return page


@pytest.fixture(scope="module")
def puma(browser):
    with armkit.view("puma560", Q, port=0) as v:
        page = open_page(browser, v)
        yield v, page
        page.close()


def names_in_page(page) -> list[str]:
    return page.evaluate("Object.keys(window.__viserMutable.nodeRefFromName)")


def pose_in_page(page, name: str) -> np.ndarray:
    """``T_world_node`` as the page holds it: the node's and its ancestors' positions and
    quaternions (float64 in the page) composed below viser's root."""
    chain = page.evaluate(
        """(name) => {
            const out = [];
            const parts = name.split('/').filter(s => s);
            for (let i = 1; i <= parts.length; i++) {
                const o = window.__viserMutable.nodeRefFromName['/' + parts.slice(0, i).join('/')];
                if (!o) return null;
                out.push([o.position.toArray(), o.quaternion.toArray()]);
            }
            return out;
        }""",
        name,
    )
    assert chain is not None, name
    T = np.eye(4)
    for p, (x, y, z, w) in chain:
        A = np.eye(4)
        A[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        A[:3, 3] = p
        T = T @ A
    return T


def numbers_in_page(page) -> dict[str, tuple[float, str]]:
    """``{name: (full value, the text shown)}`` of the panel's readouts."""
    rows = page.evaluate(
        "[...document.querySelectorAll('span[data-armkit]')]"
        ".map(e => [e.dataset.armkit, e.dataset.value, e.textContent])"
    )
    return {k: (float(v), text) for k, v, text in rows}


def wait_for(condition, what: str, timeout: float = 30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def visible_in_page(page, names: list[str], on: bool) -> None:
    """Wait until the page has shown (or hidden) each of ``names``."""
    wait_for(
        lambda: page.evaluate(
            "([names, on]) => names.every(n => window.__viserMutable.nodeRefFromName[n]"
            " && window.__viserMutable.nodeRefFromName[n].visible === on)",
            [names, on],
        ),
        f"{names[0]}... to be {'shown' if on else 'hidden'}",
    )


def at_q(page, v) -> None:
    """Wait until the page's arm is at ``v.q``."""
    T = armkit.fk_all(v.robot, v.q)[-1]
    name = f"/armkit/links/{v.robot.n}"
    wait_for(lambda: np.allclose(pose_in_page(page, name), T, atol=1e-9), "the arm at q")


def screenshot(page) -> np.ndarray:
    from PIL import Image

    page.wait_for_timeout(400)  # a frame or two after the last change
    with Image.open(io.BytesIO(page.screenshot())) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def project(page, points_world: np.ndarray) -> np.ndarray:
    """Pixels ``(N, 2)`` of world points in the page's camera (three.js's matrices)."""
    m = page.evaluate(
        """() => { const M = window.__viserMutable, c = M.camera;
            const r = M.canvas.getBoundingClientRect();
            return [Array.from(c.projectionMatrix.elements),
                    Array.from(c.matrixWorldInverse.elements),
                    Array.from(M.nodeRefFromName['/armkit'].matrixWorld.elements),
                    [r.left, r.top, r.width, r.height]]; }"""
    )
    P, V, root = (np.array(e).reshape(4, 4).T for e in m[:3])  # column-major in three.js
    left, top, w, h = m[3]
    X = np.c_[points_world, np.ones(len(points_world))] @ (P @ V @ root).T
    ndc = X[:, :2] / X[:, 3:4]
    return np.c_[left + (ndc[:, 0] + 1) / 2 * w, top + (1 - ndc[:, 1]) / 2 * h]


def test_the_page_connects_and_holds_a_node_per_link_and_frame(puma):
    v, page = puma
    names = names_in_page(page)
    n = v.robot.n
    links = sorted(int(m[1]) for m in (re.fullmatch(r"/armkit/links/(\d+)", s) for s in names) if m)
    frames = [s for s in names if re.fullmatch(r"/armkit/links/\d+/(frame|ee)", s)]
    assert links == list(range(n + 1))  # links 0 (the base) .. n
    assert sorted(frames) == sorted(
        [f"/armkit/links/{k}/frame" for k in range(n + 1)] + [f"/armkit/links/{n}/ee"]
    )
    assert (
        page.evaluate("window.__viserMutable.nodeRefFromName['/armkit/links/3'].children.length")
        > 0
    )
    assert len(v.server.get_clients()) >= 1


def test_a_slider_moved_on_the_page_moves_the_arm_to_fk(puma):
    v, page = puma
    v.q = Q
    before = v.q.copy()
    slider = page.get_by_role("slider").nth(1)  # q2, in degrees
    slider.focus()
    for _ in range(5):  # 5 steps of 0.1 degree, by the keyboard as a user would
        page.keyboard.press("ArrowRight")

    def moved() -> bool:
        now = float(slider.get_attribute("aria-valuenow"))
        return v.q[1] != before[1] and abs(v.q[1] - math.radians(now)) < 1e-12

    wait_for(moved, "q2 to follow its slider")
    time.sleep(0.3)
    wait_for(moved, "q2 to follow its slider")  # the last key's update in too
    assert math.degrees(v.q[1] - before[1]) == pytest.approx(0.5, abs=0.1)
    assert np.array_equal(v.q[[0, 2, 3, 4, 5]], before[[0, 2, 3, 4, 5]])
    T = armkit.fk(v.robot, v.q)
    wait_for(
        lambda: np.allclose(pose_in_page(page, "/armkit/links/6/ee"), T, rtol=0, atol=1e-9),
        "the page's end-effector frame at fk(q)",
    )
    assert np.max(np.abs(pose_in_page(page, "/armkit/links/6/ee") - T)) <= 1e-9
    F = armkit.fk_all(v.robot, v.q)
    for k in range(v.robot.n + 1):
        assert np.allclose(pose_in_page(page, f"/armkit/links/{k}"), F[k], rtol=0, atol=1e-9)


def test_the_numbers_on_the_page_are_armkits(puma):
    v, page = puma
    q = Q + np.array([0.05, 0.0, -0.1, 0.0, 0.2, 0.0])
    v.q = q
    F = np.array([2.0, 0.0, -5.0, 0.0, 0.3, 0.0])
    v.wrench = F
    J = armkit.jacobian(v.robot, q)
    want = {
        "det": np.linalg.det(J),
        "sigma_min": armkit.singular_values(v.robot, q)[-1],
        "condition": armkit.condition_number(v.robot, q),
        "manipulability": armkit.manipulability(v.robot, q),
        "rank": 6,
        **{f"gravity[{i}]": g for i, g in enumerate(armkit.gravity_torques(v.robot, q))},
        **{f"tau[{i}]": t for i, t in enumerate(armkit.joint_torques(v.robot, q, F))},
        **{
            f"T_world_ee[{i}][{j}]": armkit.fk(v.robot, q)[i, j] for i in range(4) for j in range(4)
        },
    }

    def shown() -> bool:  # every number of this q and this wrench arrived
        N = numbers_in_page(page)
        return all(k in N and abs(N[k][0] - x) <= 1e-12 * abs(x) + 1e-15 for k, x in want.items())

    wait_for(shown, "the page's readouts at q")
    got = numbers_in_page(page)
    for name, value in want.items():
        full, text = got[name]
        assert full == pytest.approx(value, rel=1e-12, abs=1e-15), name
        assert float(text) == pytest.approx(value, rel=1e-3, abs=1e-4), (name, text)
    explained = armkit.singularity(v.robot, q).explain().strip()
    words = page.locator("pre[data-armkit='explain']")
    wait_for(lambda: (words.text_content() or "").strip() == explained, "the page's explanation")
    v.wrench = np.zeros(6)


def test_a_screenshot_shows_the_arm_where_its_links_project(puma):
    v, page = puma
    v.q = Q
    v.show(frames=False)
    visible_in_page(page, [f"/armkit/links/{k}/frame" for k in range(v.robot.n + 1)], False)
    at_q(page, v)
    links = [v.server.scene.get_handle_by_name(f"/armkit/links/{k}") for k in range(v.robot.n + 1)]
    try:
        shown = screenshot(page)
        for h in links:
            h.visible = False
        visible_in_page(page, [h.name for h in links], False)
        empty = screenshot(page)  # the same page without the arm: its background
    finally:
        for h in links:
            h.visible = True
    visible_in_page(page, [h.name for h in links], True)
    # points on the arm: the middle of each bar and joint of its stick figure
    F = armkit.fk_all(v.robot, Q)
    points = np.array(
        [(F[p.frame] @ p.T_frame_part @ np.r_[p.vertices.mean(axis=0), 1.0])[:3] for p in v.parts]
    )
    px = project(page, points)
    panel = page.locator(".mantine-Paper-root").first.bounding_box()
    differs = np.abs(shown - empty).max(axis=2) > 40
    seen = 0
    for x, y in px.round().astype(int):
        if not (3 <= x < WIDTH - 3 and 3 <= y < HEIGHT - 3) or (panel and x >= panel["x"] - 3):
            continue
        assert differs[y - 2 : y + 3, x - 2 : x + 3].any(), f"no arm at pixel ({x}, {y})"
        seen += 1
    assert seen >= 6, f"only {seen} of the arm's points are in view"
    lo, hi = px.min(axis=0) - 60, px.max(axis=0) + 60  # the arm's box on the screen
    ys, xs = np.nonzero(differs)
    inside = (xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])
    assert inside.mean() > 0.97, "pixels changed away from the arm"
    # a slider moved on the page (to its lower end): the next screenshot differs
    slider = page.get_by_role("slider").nth(2)
    slider.focus()
    page.keyboard.press("Home")
    wait_for(lambda: v.q[2] == pytest.approx(v.robot.qlim[2, 0], abs=1e-9), "q3 to its lower limit")
    at_q(page, v)
    moved = screenshot(page)
    assert (np.abs(moved - shown).max(axis=2) > 40).sum() > 200
    v.show(frames=True)
    if os.environ.get("ARMKIT_VIEW_SCREENSHOT"):  # the README's picture
        v.q = Q
        v.show(jacobian=True, velocity_ellipsoid=True)
        page.evaluate("document.activeElement.blur()")  # no slider's tooltip
        page.mouse.move(5, HEIGHT - 5)
        page.wait_for_timeout(800)
        page.screenshot(path=os.environ["ARMKIT_VIEW_SCREENSHOT"])
        v.show(jacobian=False, velocity_ellipsoid=False)


def test_what_the_page_sends_is_checked(puma):
    v, page = puma
    v.q = Q
    v.wrench = np.zeros(6)
    send = "(m) => window.__viserMutable.sendMessage(m)"
    uuid = page.locator("label", has_text="q2 (deg)").get_attribute("for")
    for bad in (float("nan"), 1e6, float("inf")):
        page.evaluate(send, {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": bad}})
        wait_for(lambda: "left where it was" in v._panel.note.content, "the panel's note")
        assert np.array_equal(v.q, Q)
        v._panel.say("")
    fx = page.locator("label", has_text="fx (N)").get_attribute("for")
    page.evaluate(send, {"type": "GuiUpdateMessage", "uuid": fx, "updates": {"value": 1e300}})
    wait_for(lambda: "not a finite number" in v._panel.note.content, "the wrench's note")
    assert np.array_equal(v.wrench, np.zeros(6))
    page.evaluate(send, {"type": "ShareUrlRequest"})  # a public tunnel: refused
    time.sleep(0.5)
    assert v.server._share_tunnel is None
    assert page.locator("[aria-label='Share']").count() == 0


def test_the_end_effector_handle_solves_ik_or_says_it_cannot(puma):
    from viser.transforms import SO3

    v, page = puma
    v.q = Q
    v.show(ik=True)
    send = "(m) => window.__viserMutable.sendMessage(m)"
    target = armkit.fk(v.robot, Q + 0.15)

    def drag(T):
        for m in (
            {"type": "TransformControlsDragStartMessage", "name": "/armkit/ik_target"},
            {"type": "TransformControlsUpdateMessage", "name": "/armkit/ik_target",
             "wxyz": SO3.from_matrix(T[:3, :3]).wxyz.tolist(), "position": T[:3, 3].tolist()},
            {"type": "TransformControlsDragEndMessage", "name": "/armkit/ik_target"},
        ):  # fmt: skip
            page.evaluate(send, {**m, "owner": ""})

    drag(target)
    wait_for(lambda: "IK solved" in v._panel.status.content, "IK to solve")
    assert np.allclose(armkit.fk(v.robot, v.q), target, atol=1e-8)
    where = v.q.copy()
    far = np.eye(4)
    far[:3, 3] = [5.0, 0.0, 0.0]  # 5 m away: out of reach
    drag(far)
    wait_for(lambda: "IK failed" in v._panel.status.content, "IK to fail")
    assert np.array_equal(v.q, where)
    # the server's text changed; the page shows it once its update message arrives
    ik_text = page.locator("[data-armkit='ik']")
    wait_for(lambda: "IK failed" in (ik_text.text_content() or ""), "the page's IK note")
    assert "the arm stays where it was" in ik_text.text_content()
    v.show(ik=False)


def test_a_urdf_page_draws_its_meshes(browser):
    import trimesh

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ViewerWarning)  # base_link.stl, not vendored
        v = armkit.view(DATA / "double_pendulum_continuous.urdf", [0.4, 0.9], port=0)
    with v:
        page = open_page(browser, v)
        for k in (1, 2):
            stl = trimesh.load(DATA / "double_pendulum_description" / "meshes" / f"link{k}.stl")
            counts = page.evaluate(
                """(name) => { const out = [];
                    window.__viserMutable.nodeRefFromName[name].traverse(c => {
                        if (c.geometry) out.push([c.geometry.attributes.position.count,
                                                  c.geometry.index.count]); });
                    return out; }""",
                f"/armkit/links/{k}/mesh/{k}",
            )
            assert counts == [[len(stl.vertices), 3 * len(stl.faces)]]
            assert np.allclose(
                pose_in_page(page, f"/armkit/links/{k}"), armkit.fk_all(v.robot, v.q)[k], atol=1e-9
            )
        meshes = [v.server.scene.get_handle_by_name(f"/armkit/links/{k}/mesh/{k}") for k in (1, 2)]
        shown = screenshot(page)
        for h in meshes:
            h.visible = False
        visible_in_page(page, [h.name for h in meshes], False)
        empty = screenshot(page)
        F = armkit.fk_all(v.robot, v.q)
        centres = []
        for k in (1, 2):
            stl = trimesh.load(DATA / "double_pendulum_description" / "meshes" / f"link{k}.stl")
            inside = stl.vertices[
                np.argsort(np.linalg.norm(stl.vertices - stl.centroid, axis=1))[:5]
            ]
            centres += [(F[k] @ np.r_[p, 1.0])[:3] for p in inside]  # vertices near the middle
        differs = np.abs(shown - empty).max(axis=2) > 40
        for x, y in project(page, np.array(centres)).round().astype(int):
            assert differs[y - 3 : y + 4, x - 3 : x + 4].any(), f"no mesh at pixel ({x}, {y})"
        page.close()
